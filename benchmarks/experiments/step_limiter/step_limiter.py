"""The time-step limiter on the 2D dam break: the velocity factor C (``cfl_velocity``), the
force term on the non-pressure acceleration (``cfl_force_on``), SPlisHSPlasH's rule
(``cfl_rule``) and its iteration-driven shrink and growth (``cfl_iterations``), for PCISPH,
IISPH and DFSPH at their defaults (docs/step-limiter.md).

    nice .venv/bin/python benchmarks/experiments/step_limiter/step_limiter.py run
        [--case dam_break] [--solvers pcisph,iisph,dfsph] [--variants c0.3,ssph,...]
        [--t-end 4] [--jobs 1] [--record benchmarks/records/NAME.jsonl]
    .venv/bin/python benchmarks/experiments/step_limiter/step_limiter.py page [--check]
        (the tables on docs/step-limiter.md, from the records named in TABLES)

One line per run (JSON), each run at 1 thread: status, steps, mean and smallest dt, the
histogram of the ``dt_limited`` codes, iterations per step (mean) and in all (the
machine-independent cost), the recorded (measured) density error of the steps (the time
means of its per-step mean and max over the particles, and the largest max), the wall clamp
events, the wall penetrations and the particles lost (in all, and of those through a wall or
the floor: the robustness criteria; the dam break's tank is open, a splash over its walls'
top leaves the domain), the pair terms of every pass (``Solver.count_pass``: the whole
step's machine-independent work, the list build aside) and the wall time (a rough figure on
a shared machine; the first run of each worker process includes numba's compiling).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[3]
RECORDS = ROOT / "benchmarks" / "records"
PAGE = ROOT / "docs" / "step-limiter.md"

# the 2D dam break at the paper's resolution and eta; the robustness specs' two scenes
CASES = {
    "dam_break": ("dam_break_2d", {"eta": 0.01}),
    "water_drop": ("water_drop_3d", {"eta": 0.01, "resolution": "0.5"}),
}
VARIANTS = {
    "c0.2": {"cfl_velocity": 0.2},
    "c0.3": {},  # the default: cfl_velocity auto (0.3), every option at its default
    "c0.4": {"cfl_velocity": 0.4},
    "c0.5": {"cfl_velocity": 0.5},
    "non_pressure": {"cfl_force_on": "non_pressure"},
    "splishsplash": {"cfl_rule": "splishsplash"},
    "splishsplash_iter": {"cfl_rule": "splishsplash", "cfl_iterations": "on"},
}


def run_one(job: tuple) -> dict:
    from lpsph._jit import set_threads
    from lpsph.inputs.config import resolve
    from lpsph.run.simulate import simulate
    from lpsph.solvers.base import DT_LIMIT_NAMES

    case, solver, variant, t_end, extra = job
    scene, base = CASES[case]
    set_threads(1)
    opts = {**base, "t_end": t_end, "solver": solver, **VARIANTS[variant], **extra}
    cfg = resolve(scene, opts)
    t0 = time.perf_counter()
    r = simulate(cfg, None, threads=1)
    wall = time.perf_counter() - t0
    ds = r.dataset
    dt = ds["dt"].values
    codes = ds["dt_limited"].values
    it = ds["iterations"].values
    mx = ds["density_error_max"].values
    mean = ds["density_error_mean"].values
    steps = int(ds.sizes["step"])
    body = dt[:-1] if steps > 1 else dt  # (the last step is cut to end at t_end)
    return {
        "case": case, "scene": scene, "solver": solver, "variant": variant,
        "options": {k: v for k, v in opts.items() if k not in ("solver",)},
        "dt_max_s": float(cfg.get("dt") or r.solver.default_dt()),
        "status": r.status, "reason": r.reason, "t": float(r.t), "steps": steps,
        "dt_mean_s": float(dt.mean()), "dt_min_s": float(body.min()),
        "dt_limited": {DT_LIMIT_NAMES[k]: int((codes == k).sum()) for k in np.unique(codes)},
        "iterations_mean": float(it.mean()), "iterations_total": int(it.sum()),
        "iterations_divergence_total": int(ds["iterations_divergence"].values.sum()),
        "error_mean_time_mean": float(mean.mean()), "error_max_time_mean": float(mx.mean()),
        "error_max_largest": float(mx.max()),
        "steps_stalled": int(ds["stalled"].values.sum()),
        "steps_at_max_iterations": int(ds["hit_max_iterations"].values.sum()),
        "wall_clamps": int(ds["wall_clamps"].values[-1]),
        "wall_penetrations": int(ds["wall_penetrations"].values[-1]),
        "particles_lost": int(ds["particles_lost"].values[-1]),
        "particles_lost_through_wall": int(ds["particles_lost_through_wall"].values[-1]),
        "pair_terms": int(sum(r.solver.pair_terms.values())) if r.solver is not None else 0,
        "wall_seconds": wall,
    }


def _limits(d: dict) -> str:
    return ", ".join(f"{k} {v}" for k, v in d.items())


def render_table(record: Path) -> str:
    """The markdown table of a record (one row per run)."""
    rows = [json.loads(ln) for ln in record.read_text().splitlines() if ln.strip()]
    head = ("| case | solver | variant | status | steps | dt mean [s] | dt min [s] | "
            "dt_limited (steps) | it/step | it total | mean err | max err | max err, largest "
            "| clamps | lost (through wall) | pair terms | wall [s] |")
    out = [f"Record: `{record.name}` (commit {rows[0]['environment']['commit']})", "", head,
           "|" + "---|" * 17]
    for r in rows:
        status = r["status"] if r["status"] == "complete" else f"{r['status']} at {r['t']:.3g} s"
        out.append(
            f"| {r['case']} | {r['solver']} | {r['variant']} | {status} | {r['steps']} | "
            f"{r['dt_mean_s']:.3g} | {r['dt_min_s']:.3g} | {_limits(r['dt_limited'])} | "
            f"{r['iterations_mean']:.2f} | {r['iterations_total']} | "
            f"{100 * r['error_mean_time_mean']:.3f} % | {100 * r['error_max_time_mean']:.3f} % | "
            f"{100 * r['error_max_largest']:.2f} % | {r['wall_clamps']} | "
            f"{r['particles_lost']} ({r['particles_lost_through_wall']}) | "
            f"{r['pair_terms'] / 1e9:.2f} G | {r.get('wall_seconds', float('nan')):.0f} |")
    return "\n".join(out)


# the page's tables: the marker line and the record it shows
TABLES = {
    "<!-- table step-limiter -->": "step-limiter-2026-12-25-1993d76.jsonl",
    "<!-- table step-limiter-ilpsph -->": "step-limiter-ilpsph-2026-12-25-7106085.jsonl",
    "<!-- table step-limiter-water-drop -->": "step-limiter-water-drop-2026-12-25-7106085.jsonl",
}


def render_page(text: str, records: dict[str, Path] | None = None) -> str:
    """The page with each table (between its marker line of ``TABLES`` and
    ``<!-- end table -->``) rendered from its record."""
    records = {m: RECORDS / n for m, n in TABLES.items()} if records is None else records
    lines = text.splitlines()
    out, i = [], 0
    while i < len(lines):
        out.append(lines[i])
        if lines[i] in records:
            j = lines.index("<!-- end table -->", i)
            out += render_table(records[lines[i]]).splitlines()
            i = j
            out.append(lines[i])
        i += 1
    return "\n".join(out) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run the variants, one JSON line per run")
    r.add_argument("--case", default="dam_break", choices=sorted(CASES))
    r.add_argument("--solvers", default="pcisph,iisph,dfsph")
    r.add_argument("--variants", default=",".join(VARIANTS))
    r.add_argument("--t-end", type=float, default=4.0, help="simulated time [s]")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="a further option of every run (e.g. resolution=0.5)")
    r.add_argument("--jobs", type=int, default=1)
    r.add_argument("--record", default="", help="also write the lines to this file")
    pg = sub.add_parser("page", help="render the records' tables into docs/step-limiter.md")
    pg.add_argument("--check", action="store_true", help="only check that the page is current")
    a = ap.parse_args()
    if a.cmd == "page":
        text = PAGE.read_text()
        new = render_page(text)
        if a.check:
            return 0 if new == text else 1
        PAGE.write_text(new)
        return 0
    extra = dict(kv.split("=", 1) for kv in a.set)
    jobs = [(a.case, s, v, a.t_end, extra) for s in a.solvers.split(",")
            for v in a.variants.split(",")]
    rows = []
    with ProcessPoolExecutor(a.jobs) as ex:
        for row in ex.map(run_one, jobs):
            print(json.dumps(row), flush=True)
            rows.append(row)
            if a.record:
                from lpsph.studies.bench import write_rows

                write_rows(rows, a.record)  # (all so far: a partial study is kept)
    return 0


if __name__ == "__main__":
    sys.exit(main())
