"""`lpsph bench`: per-step cost, phases and memory (lpsph/studies/bench.py does the measuring)."""

from __future__ import annotations

import json
from pathlib import Path

import click
from lpsph.cli.options import parse_sets

from lpsph import LpsphError
from lpsph.inputs import registry


@click.command("bench")
@click.argument("scene", required=False)
@click.option("--solver", "solvers", multiple=True,
              type=click.Choice(("all",) + registry.names()),
              help="solver to measure (repeatable; all: every registered solver; default: "
                   "wcsph)")
@click.option("--threads", "threads", multiple=True, type=click.IntRange(min=1),
              help="[1] numba threads (repeatable; default: 1)")
@click.option("--resolution", "resolutions", multiple=True,
              help="[1] linear resolution factor or named resolution (repeatable; default: 1)")
@click.option("--lmax", "lmaxes", multiple=True,
              help="[m or 0/h/2h/3h/inf] local-domain radius (repeatable; the solvers that "
                   "take an lmax only: " + ", ".join(registry.names(takes_lmax=True))
                   + "; default: the run default 0)")
@click.option("--eta", default=None, metavar="FLOAT",
              help="[1] density-error tolerance (default: the run default 0.01)")
@click.option("--dt", default=None, metavar="FLOAT",
              help="[s] largest time step (default: the solver's default; --set fixed_dt=true keeps it fixed)")
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE",
              help="any other run or scene parameter (repeatable; see `lpsph run --help`)")
@click.option("--steps", type=click.IntRange(min=1), default=20, show_default=True,
              help="[steps] timed steps per configuration")
@click.option("--warmup", type=click.IntRange(min=0), default=2, show_default=True,
              help="[steps] untimed steps on the measured scene before timing")
@click.option("--format", "fmt", type=click.Choice(["table", "json"]), default="table",
              show_default=True, help="table: markdown on stdout; json: one object per line")
@click.option("--results", type=click.Path(file_okay=False), default="results", show_default=True,
              help="results directory; the CSV goes to RESULTS/bench/TAG.csv")
@click.option("--tag", default="bench", show_default=True,
              help="name of the CSV (and markdown) file under RESULTS/bench/")
@click.option("--timeout", type=click.FloatRange(min=1), default=3600, show_default=True,
              help="[s] wall-time limit per configuration (recorded as failed when hit)")
@click.option("--record", "record_dir", type=click.Path(file_okay=False), default=None,
              help="also write a record, RECORD/bench-TAG-<date>-<commit>.jsonl, with the machine "
                   "and versions (default: none; benchmarks/records is the committed place)")
@click.option("--to-solution", is_flag=True,
              help="time to solution: SCENE (dam_break_3d or dam_break_2d; default dam_break_3d) "
                   "run to its end by lpsph and by SPlisHSPlasH, each at its own adaptive step "
                   "and tolerance, the density error measured the same way for both "
                   "(docs/time-to-solution.md); CSV to RESULTS/bench/time_to_solution.csv")
@click.option("--t-end", type=click.FloatRange(min=0, min_open=True), default=None,
              help="[s] --to-solution: simulated end time (default: dam_break_3d 1, "
                   "dam_break_2d 4, --quick 0.05)")
@click.option("--quick", is_flag=True,
              help="--to-solution: tiny smoke run (dam_break_3d at 8^3 fluid particles, 0.05 s)")
@click.option("--samples", type=click.IntRange(min=1), default=50, show_default=True,
              help="--to-solution: density samples per run, one per t_end/SAMPLES of "
                   "simulated time")
@click.option("--match-error", is_flag=True,
              help="--to-solution: rerun ours with eta (see --match-on) from a secant on "
                   "log(error) against log(eta) until its measured mean error is SPlisHSPlasH's "
                   "(at the first thread count; the others at the values found)")
@click.option("--match-on", "match_param", type=click.Choice(["eta", "dt"]), default="eta",
              show_default=True,
              help="--to-solution --match-error: the parameter of ours to vary: eta (then dt "
                   "where eta does not move the error, every step at its minimum iterations), "
                   "or dt alone (our largest step; our CFL rule still applies)")
@click.option("--match-runs", type=click.IntRange(min=1), default=5, show_default=True,
              help="--to-solution --match-error: at most this many runs of ours per solver "
                   "(eta and dt together)")
@click.option("--peer-max-error", type=click.FloatRange(min=0, min_open=True), default=0.1,
              show_default=True,
              help="[%] --to-solution: SPlisHSPlasH's maxError (a mean density error)")
@click.option("--peer-cfl-factor", type=click.FloatRange(min=0, min_open=True), default=None,
              help="[1] --to-solution: SPlisHSPlasH's cflFactor (default: theirs)")
@click.option("--peer-max-dt", type=click.FloatRange(min=0, min_open=True), default=None,
              help="[s] --to-solution: SPlisHSPlasH's cflMaxTimeStepSize (default: theirs)")
@click.option("--peer-venv", type=click.Path(file_okay=False), default=None,
              help="--to-solution: the peers' environment (default $LPSPH_PEER_VENV or "
                   "benchmarks/peers/.venv)")
@click.pass_obj
def bench_cmd(obj, scene, solvers, threads, resolutions, lmaxes, eta, dt, sets, steps, warmup,
              fmt, results, tag, timeout, record_dir, to_solution, t_end, quick, samples,
              match_error, match_param, match_runs, peer_max_error, peer_cfl_factor, peer_max_dt,
              peer_venv):
    """Measure the per-step cost of SOLVERs on SCENE: numba compile excluded (reported as
    compile_seconds), phases, iterations, density error, peak memory. Each configuration runs
    in a fresh process. With --to-solution: the time to solution against SPlisHSPlasH."""
    from lpsph.studies.bench import markdown, write_csv, write_record

    over = parse_sets(sets)
    if to_solution:
        _to_solution(obj, scene, solvers, threads, resolutions, eta, dt, over, results,
                     timeout, record_dir, t_end, quick, samples, match_error, match_param,
                     match_runs, peer_max_error, peer_cfl_factor, peer_max_dt, peer_venv)
        return
    if scene is None:
        raise click.UsageError("missing argument SCENE (optional only with --to-solution)")
    if eta is not None:
        over["eta"] = eta
    if dt is not None:
        over["dt"] = dt
    solvers = solvers or ("wcsph",)
    if "all" in solvers:
        solvers = registry.names()
    jobs = _jobs(scene, solvers, threads or (1,), resolutions or ("1",), lmaxes, over)
    rows = _measure(obj, scene, jobs, steps, warmup, timeout, fmt)
    if fmt == "table":
        click.echo(markdown(rows))
    if not rows:
        raise LpsphError("nothing to measure")
    out = write_csv(rows, Path(results) / "bench" / f"{tag}.csv")
    out.with_suffix(".md").write_text(markdown(rows) + "\n")
    out.with_suffix(".jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    obj.log(f"wrote {out} (and .md, .jsonl)")
    if record_dir is not None:
        obj.log(f"wrote {write_record(rows, Path(record_dir), tag)}")


def _to_solution(obj, scene, solvers, threads, resolutions, eta, dt, over, results, timeout,
                 record_dir, t_end, quick, samples, match_error, match_param, match_runs,
                 peer_max_error, peer_cfl_factor, peer_max_dt, peer_venv) -> None:
    """``lpsph bench --to-solution``: lpsph.studies.solution runs both codes; the CSV goes to
    RESULTS/bench/time_to_solution.csv (a record: RECORD/time_to_solution-<date>-<commit>.csv)."""
    from lpsph.studies.solution import markdown, record_path, time_to_solution, write_csv

    if len(resolutions) > 1:
        raise LpsphError("--to-solution takes one --resolution")
    if dt is not None:
        over["dt"] = dt
    solvers = solvers or ("dfsph",)
    if "all" in solvers:
        solvers = tuple(n for n in registry.names()
                        if registry.record(n).peers.get("splishsplash"))
    rows, settings = time_to_solution(
        case=scene or "dam_break_3d", solvers=solvers, threads=threads or (1, 2), t_end=t_end,
        eta=None if eta is None else float(eta), quick=quick,
        resolution=resolutions[0] if resolutions else None, overrides=over, samples=samples,
        max_error_percent=peer_max_error, cfl_factor=peer_cfl_factor, cfl_max_dt=peer_max_dt,
        match_error=match_error, match_param=match_param, match_runs=match_runs,
        peer_venv=peer_venv, timeout=timeout, log=obj.log)
    click.echo(markdown(rows))
    stem = "time_to_solution-quick" if quick else "time_to_solution"
    out = write_csv(rows, Path(results) / "bench" / f"{stem}.csv", settings)
    out.with_suffix(".md").write_text(markdown(rows) + "\n")
    obj.log(f"wrote {out} (and .md)")
    if record_dir is not None and quick:
        obj.log("--quick: no record written (a smoke run, not a measurement)")
    elif record_dir is not None:
        obj.log(f"wrote {write_csv(rows, record_path(record_dir), settings)}")


def _jobs(scene, solvers, threads, resolutions, lmaxes, over) -> list[tuple]:
    """(solver, threads, resolution, overrides) of every configuration, each resolved once
    first so that bad input fails before any measuring (a --set option of another of the
    solvers is left out of a solver's configuration)."""
    from lpsph.inputs.config import resolve

    jobs = []
    for s in solvers:
        takes = registry.record(s).takes_lmax
        for lm in (lmaxes or (None,)) if takes else (None,):
            o = dict(over)
            if lm is not None:
                o["lmax"] = lm
            for r in resolutions:
                resolve(scene, {**o, "solver": s, "resolution": r}, where="bench",
                        foreign="drop")
                jobs.extend((s, t, r, o) for t in threads)
    return jobs


def _measure(obj, scene, jobs, steps, warmup, timeout, fmt) -> list[dict]:
    """Each configuration in a fresh process; json: each row on stdout as it comes, else a
    failed one said on stderr."""
    from lpsph.studies.bench import run_isolated

    rows = []
    for s, t, r, o in jobs:
        obj.log(f"bench {scene} {s} resolution {r} threads {t} ...", 2)
        row = run_isolated(scene, s, t, r, steps, warmup, o, timeout=timeout)
        rows.append(row)
        if fmt == "json":
            click.echo(json.dumps(row))
        elif row.get("status") != "complete":
            obj.log(f"{scene} {s} threads {t}: {row['status']}: {row.get('reason', '')}")
    return rows


@click.command("bench-records")
@click.argument("records", nargs=-1, required=True, type=click.Path(exists=True, dir_okay=False))
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="write the markdown here (default: stdout)")
@click.pass_obj
def bench_records_cmd(obj, records, out):
    """Render benchmark RECORDS (`lpsph bench --record`) as markdown: each record under its
    commit, machine and versions, then ms per step record against record."""
    from lpsph.studies.bench import render_records

    text = render_records([Path(r) for r in records])
    if out is None:
        click.echo(text)
    else:
        Path(out).write_text("<!-- generated by: lpsph bench-records " + " ".join(records)
                             + " -->\n\n" + text)
        obj.log(f"wrote {out}")
