"""What `make paper` costs: every full-size run of the paper's specs, measured or extrapolated.

    .venv/bin/python benchmarks/paper_cost.py segments SPEC --until T [--results results]
    .venv/bin/python benchmarks/paper_cost.py summary [--results results] [--name NAME]
    .venv/bin/python benchmarks/paper_cost.py render RECORD.jsonl [--out docs/paper-cost.md]

segments runs every run of experiments/SPEC.toml that has not finished, one after another,
as the sweep would (same run ids and files, a checkpoint every 0.1 s of simulated time), but
stops each at simulated time T [s] (status interrupted, checkpoint kept): a measured segment
of each long run. `make paper` (or `lpsph sweep`) later resumes each from its checkpoint.

summary reads the runs of each spec that `make paper` sweeps (results/runs/<spec>/*.nc, full
size only: quick runs are skipped) and writes one row per run of the spec: status, fluid
particles, simulated time reached against t_end, steps, threads, wall seconds. A run that
ended complete or diverged is measured. A run that was stopped part way (status interrupted;
its checkpoint lets the sweep resume it) is extrapolated to its t_end at its own measured
cost per simulated second, and labelled so; the row says how much simulated time the
measurement covered, which must reach past the scene's impact to be representative. A run of
the spec with no file is listed as not run. The rows, with the machine, versions and commit,
go to benchmarks/records/paper-cost-<name>-<date>-<commit>.jsonl; render turns records into
the markdown of docs/paper-cost.md (per spec: runs, measured and extrapolated hours).
"""

from __future__ import annotations

import argparse
import datetime
import json
import platform
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
# the specs `make paper` sweeps (Makefile PAPER_SPECS), in its order
PAPER_SPECS = ["table1", "table2", "table2_3d", "fig5", "fig5_2d", "fig6", "fig2", "fig3", "fig7",
               "fig8", "fig9"]


def _commit() -> str:
    r = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                       text=True)
    return r.stdout.strip() if r.returncode == 0 else "unknown"


def _row(spec: str, rs, nc: Path) -> dict:
    import xarray as xr

    row = {"spec": spec, "run_id": rs.run_id, "label": rs.label,
           "t_end": float(rs.config.get("t_end"))}
    if not nc.exists():
        return {**row, "status": "not run", "basis": "not run"}
    with xr.open_dataset(nc, decode_timedelta=False) as ds:
        a = ds.attrs
        row.update(status=str(a.get("status")), n_fluid=int(a.get("n_fluid", 0)),
                   t_final=float(a.get("t_final", 0.0)), steps=int(a.get("steps", 0)),
                   threads=int(a.get("threads", 1)), threads_mode=str(a.get("threads_mode", "")),
                   wall_seconds=float(a.get("wall_seconds", 0.0)),
                   lpsph_commit=str(a.get("lpsph_commit", "")))
        if "iterations" in ds and ds.sizes.get("step", 0):
            row["iterations_mean"] = float(ds["iterations"].mean())
    if row["status"] == "interrupted" and row["t_final"] > 0:
        row["basis"] = f"extrapolated from t = 0..{row['t_final']:.3g} s"
        row["cost_seconds"] = row["wall_seconds"] * row["t_end"] / row["t_final"]
    else:
        row["basis"] = "measured"
        row["cost_seconds"] = row["wall_seconds"]
    return row


def segments(spec: str, until: float, results: Path, threads) -> None:
    from lpsph.run.checkpoint import checkpoint_path
    from lpsph.run.loop import Stop
    from lpsph.run.simulate import Outputs, simulate
    from lpsph.sweep.runner import DONE_STATUSES, read_status, run_path
    from lpsph.sweep.spec import load_runs

    for rs in load_runs(ROOT / "experiments" / f"{spec}.toml"):
        nc = run_path(results, rs)
        st = read_status(nc) or {}
        t_end = float(rs.config.get("t_end"))
        stop = until if until < t_end * (1 - 1e-12) else None
        if st.get("status") in DONE_STATUSES:
            print(f"{spec} {rs.run_id} {rs.label}: {st['status']} already", flush=True)
            continue
        ck = checkpoint_path(nc)
        if st.get("status") == "interrupted" and stop is not None and ck.exists():
            with __import__("xarray").open_dataset(nc) as ds:
                if float(ds.attrs.get("t_final", 0.0)) >= stop * (1 - 1e-9):
                    print(f"{spec} {rs.run_id} {rs.label}: segment to {stop:g} s already",
                          flush=True)
                    continue
        outs = Outputs(nc, overwrite=True, attrs=rs.attrs(), snapshot_every=rs.snapshot_every,
                       checkpoint_every=0.1, resume=ck.exists())
        res = simulate(rs.config, outs, threads=threads, progress=False,
                       convergence_at=rs.convergence_at, stop=Stop(time=stop))
        print(f"{spec} {rs.run_id} {rs.label}: {res.status} at t = {res.t:.4g} s, "
              f"{res.steps} steps, {res.wall_seconds:.0f} s", flush=True)


def _cpu() -> str:
    """The processor's model name (Linux /proc/cpuinfo; else platform.processor())."""
    try:
        for ln in open("/proc/cpuinfo"):
            if ln.startswith("model name"):
                return ln.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


HOW = "two runs at a time, one numba thread each (make paper's --jobs 2)"


def summary(results: Path, name: str, how: str = HOW, compare: Path | None = None) -> Path:
    from lpsph.sweep.runner import run_path
    from lpsph.sweep.spec import load_runs

    rows = []
    for spec in PAPER_SPECS:
        for rs in load_runs(ROOT / "experiments" / f"{spec}.toml"):
            rows.append(_row(spec, rs, run_path(results, rs)))
    import numba

    meta = {"study": "paper-cost", "name": name, "commit": _commit(),
            "date": datetime.date.today().isoformat(), "machine": platform.machine(),
            "cpus": __import__("os").cpu_count(), "python": platform.python_version(),
            "numba": numba.__version__, "cpu": _cpu(), "how": how, "results": str(results)}
    out = HERE / "records" / f"paper-cost-{name}-{meta['date']}-{meta['commit']}.jsonl"
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out, "w") as fh:
        fh.write(json.dumps({"meta": meta}) + "\n")
        for r in rows:
            fh.write(json.dumps(r) + "\n")
    print(render([out], compare))
    print(f"wrote {out}", file=sys.stderr)
    return out


HEADER = """# What `make paper` costs

`make paper` sweeps every full-size spec (`table1`, `table2`, `table2_3d`, `fig5`, `fig5_2d`,
`fig6`, `fig2`, `fig3`, `fig7`, `fig8`, `fig9`), then writes the tables, figures and report. Every
run checkpoints every 0.1 s of simulated time, so an interrupted `make paper` resumes where it
stopped, and each finished run prints the time elapsed and an estimate of the time left.

The table below is the cost of each run on this project's 2-core machine, run as the record
line says (two runs at a time: each beside another run, so the times are those of a shared
machine). A run that reached its `t_end` (complete) or stopped as diverged is measured.

This page is generated: `python benchmarks/paper_cost.py summary --name full-size [--compare
OLD_RECORD]` reads the results directory and writes the record named below, and `python
benchmarks/paper_cost.py render RECORD [--compare OLD_RECORD] --out docs/paper-cost.md` writes
this page from it. With `--compare`, each run's cost stands beside its cost in the older record
(the same spec and run id: the same run); the ratio is new over old, and where the two records
were made on different processors (named on each record line) it mixes the code's change with
the machine's.

"""

SEGMENTS = """Some runs were run in segments (`python benchmarks/paper_cost.py segments SPEC --until T`:
each run stops at simulated time T with a checkpoint, and `make paper` resumes it), or were
stopped part way: a run that stopped part way is extrapolated to its `t_end` at its own cost
per simulated second, and labelled "extrapolated". A segment should reach past the scene's
impact (the water drop meets the pool at about 0.24 s, the splash drop at 0.23 s), so that the
extrapolation carries the costlier part of the run at its measured rate, not the cheap fall.

"""


def _h(seconds: float) -> str:
    return f"{seconds / 3600:.2f}"


def _read(rec: Path) -> tuple[dict, list[dict]]:
    rows = [json.loads(ln) for ln in open(rec) if ln.strip()]
    return rows[0]["meta"], rows[1:]


def _name(rec: Path) -> str:
    rec = Path(rec)
    try:
        return str(rec.resolve().relative_to(ROOT))
    except ValueError:
        return str(rec)


def _record_line(rec: Path, meta: dict, rows: list[dict]) -> str:
    """The record's name, where it was made and, from its rows, the commits of the runs."""
    cpu = f", {meta['cpu']}" if meta.get("cpu") else ""
    how = f"; {meta['how']}" if meta.get("how") else ""
    runs = sorted({r["lpsph_commit"] for r in rows if r.get("lpsph_commit")})
    made = f"; runs made at {', '.join(runs)}" if runs else ""
    return (f"`{_name(rec)}`: summarised at commit {meta['commit']}, {meta['date']}, "
            f"{meta['machine']}{cpu}, {meta['cpus']} CPUs, Python {meta['python']}, numba "
            f"{meta['numba']}{made}{how}.")


def _costed(r: dict) -> bool:
    return r.get("status") != "not run" and "cost_seconds" in r


def render(records: list[Path], compare: Path | None = None) -> str:
    """The markdown tables of ``records`` (a run table and a per-spec table each); with
    ``compare`` (an older record) each run's and spec's cost beside the older one and the
    ratio new / old, runs matched by spec and run id (two specs may hold the same run)."""
    old = {}
    lines = []
    if compare is not None:
        cmeta, crows = _read(compare)
        old = {(r["spec"], r["run_id"]): r for r in crows if _costed(r) and "run_id" in r}
        lines += [f"Compared with {_record_line(compare, cmeta, crows)}", ""]
    for rec in records:
        meta, rows = _read(rec)
        cmp_cols = " before [s] | after / before |" if old else ""
        lines += [_record_line(rec, meta, rows), "",
                  "| spec | run | status | fluid particles | t reached / t_end [s] | steps | "
                  "iterations/step | threads | wall [s] | cost to t_end [s] | basis |" + cmp_cols,
                  "|---|---|---|---|---|---|---|---|---|---|---|" + ("---|---|" if old else "")]
        for r in rows:
            o = old.get((r["spec"], r.get("run_id")))
            if r["status"] == "not run":
                extra = (f" {o['cost_seconds']:.0f} | |" if o else " | |") if old else ""
                lines.append(f"| {r['spec']} | {r['label']} | not run | | / {r['t_end']:g} | | | "
                             "| | | not run |" + extra)
                continue
            it = r.get("iterations_mean")
            extra = ""
            if old:
                extra = " | |"
                if o:
                    ratio = (f"{r['cost_seconds'] / o['cost_seconds']:.2f}"
                             if o["cost_seconds"] > 0 else "")
                    extra = f" {o['cost_seconds']:.0f} | {ratio} |"
            lines.append(
                f"| {r['spec']} | {r['label']} | {r['status']} | {r['n_fluid']:,} | "
                f"{r['t_final']:.3g} / {r['t_end']:g} | {r['steps']:,} | "
                f"{'' if it is None else f'{it:.2f}'} | {r['threads']} | "
                f"{r['wall_seconds']:.0f} | {r['cost_seconds']:.0f} | {r['basis']} |" + extra)
        head = "| spec | runs | measured [h] | extrapolated [h] | not run | total known [h] |"
        lines += ["", head + (" before, same runs [h] | after / before |" if old else ""),
                  "|---|---|---|---|---|---|" + ("---|---|" if old else "")]
        tot_m = tot_e = tot_new = tot_old = 0.0

        def both(rr):  # (new, old) seconds over the runs costed in both records
            pairs = [(r["cost_seconds"], old[(r["spec"], r["run_id"])]["cost_seconds"])
                     for r in rr if _costed(r) and (r["spec"], r.get("run_id")) in old]
            return sum(p[0] for p in pairs), sum(p[1] for p in pairs)

        def cmp_cells(new_s, old_s):
            if not old:
                return ""
            if old_s <= 0:
                return " | |"
            return f" {_h(old_s)} | {new_s / old_s:.2f} |"

        for spec in dict.fromkeys(r["spec"] for r in rows):
            rr = [r for r in rows if r["spec"] == spec]
            m = sum(r["cost_seconds"] for r in rr if r.get("basis") == "measured")
            e = sum(r["cost_seconds"] for r in rr if str(r.get("basis", "")).startswith("extra"))
            nr = sum(r["status"] == "not run" for r in rr)
            tot_m, tot_e = tot_m + m, tot_e + e
            bn, bo = both(rr)
            tot_new, tot_old = tot_new + bn, tot_old + bo
            lines.append(f"| {spec} | {len(rr)} | {_h(m)} | {_h(e)} | {nr} | {_h(m + e)} |"
                         + cmp_cells(bn, bo))
        nr_all = sum(r["status"] == "not run" for r in rows)
        lines += [f"| all | {len(rows)} | {_h(tot_m)} | {_h(tot_e)} | {nr_all} | "
                  f"{_h(tot_m + tot_e)} |" + cmp_cells(tot_new, tot_old), ""]
        if old:
            lines += ["\"before, same runs\" sums the older record's cost over the runs that both "
                      "records cost (measured or extrapolated); the ratio sets this record's cost "
                      "of the same runs against it.", ""]
    return "\n".join(lines)


def page(records: list[Path], compare: Path | None = None) -> str:
    """docs/paper-cost.md: the header, the segments paragraph when a run is extrapolated,
    and the tables of ``render``."""
    extrapolated = any(str(r.get("basis", "")).startswith("extra")
                       for rec in records for r in _read(rec)[1])
    return HEADER + (SEGMENTS if extrapolated else "") + render(records, compare)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    g = sub.add_parser("segments", help="run a spec's runs up to a simulated time each")
    g.add_argument("spec")
    g.add_argument("--until", type=float, required=True, help="[s] simulated time of each segment")
    g.add_argument("--results", default=str(ROOT / "results"), help="results directory "
                   "(default: results)")
    g.add_argument("--threads", default=None, help="numba threads (default: auto)")
    s = sub.add_parser("summary", help="one row per run of make paper's specs -> a record")
    s.add_argument("--results", default=str(ROOT / "results"), help="results directory "
                   "(default: results)")
    s.add_argument("--name", default="full-size", help="record name (default: full-size)")
    s.add_argument("--how", default=HOW, help=f"how the runs were made, kept in the record "
                   f"(default: {HOW})")
    s.add_argument("--compare", default=None, help="an older record to set beside it "
                   "(default: none)")
    r = sub.add_parser("render", help="records -> markdown")
    r.add_argument("records", nargs="+")
    r.add_argument("--compare", default=None, help="an older record to set beside it "
                   "(default: none)")
    r.add_argument("--out", default="", help="write the markdown here (default: print)")
    a = ap.parse_args(argv)
    if a.cmd == "segments":
        segments(a.spec, a.until, Path(a.results), a.threads)
        return 0
    if a.cmd == "summary":
        summary(Path(a.results), a.name, a.how, Path(a.compare) if a.compare else None)
        return 0
    recs = [Path(p).resolve() for p in a.records]
    cmp = Path(a.compare).resolve() if a.compare else None
    if a.out:
        Path(a.out).write_text(page(recs, cmp))
    else:
        print(render(recs, cmp))
    return 0


if __name__ == "__main__":
    sys.exit(main())
