"""`lpsph bench`: per-step cost, phases and memory (lpsph/studies/bench.py does the measuring)."""

from __future__ import annotations

import json
from pathlib import Path

import click
from lpsph.cli.options import parse_sets

from lpsph import LpsphError
from lpsph.inputs import registry


@click.command("bench")
@click.argument("scene")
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
@click.pass_obj
def bench_cmd(obj, scene, solvers, threads, resolutions, lmaxes, eta, dt, sets, steps, warmup,
              fmt, results, tag, timeout, record_dir):
    """Measure the per-step cost of SOLVERs on SCENE: numba compile excluded (reported as
    compile_seconds), phases, iterations, density error, peak memory. Each configuration runs
    in a fresh process."""
    from lpsph.studies.bench import markdown, write_csv, write_record

    over = parse_sets(sets)
    if eta is not None:
        over["eta"] = eta
    if dt is not None:
        over["dt"] = dt
    jobs = _bench_jobs(scene, over, solvers, lmaxes, resolutions or ("1",), threads or (1,))
    rows = _run_jobs(obj, scene, jobs, steps, warmup, timeout, fmt)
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


def _bench_jobs(scene, over, solvers, lmaxes, resolutions, threads) -> list:
    """(solver, threads, resolution, overrides) of every configuration, each checked now
    (bad input: before any measuring; a --set option of another of the solvers is left out
    here)."""
    from lpsph.inputs.config import resolve

    solvers = solvers or ("wcsph",)
    if "all" in solvers:
        solvers = registry.names()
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


def _run_jobs(obj, scene, jobs, steps, warmup, timeout, fmt) -> list:
    """Measure each configuration in a fresh process; json: print each row as it ends."""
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
