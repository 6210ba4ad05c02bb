"""The measurements behind the defaults of IISPH's and DFSPH's options: ``stop_density``
(predicted or measured) and DFSPH's ``dfsph_relaxation`` (1 or 0.5), on the 2D dam break
(defaults, 1 s) and the 14k-particle 3D water drop (resolution 0.5, 0.5 s, through the
impact at about 0.24 s).

    .venv/bin/python benchmarks/experiments/iisph_dfsph_options/iisph_dfsph_options.py run
        [--cases dam_break,water_drop] [--jobs 2] [--record benchmarks/records/NAME.jsonl]
    .venv/bin/python benchmarks/experiments/iisph_dfsph_options/iisph_dfsph_options.py page [--check]
        (docs/iisph-dfsph.md)

One line per run (JSON): status, steps, iterations per step (density solve; DFSPH's
divergence solve beside it), the recorded (measured) density error of the steps, its mean
and max over particles, each as a time average and as the largest step; the steps whose max
error exceeds eta; stalled steps and steps at max_iterations; the pair terms per step (the
pair passes' work, machine-independent: lpsph.solvers.base.Solver.count_pass) and the wall
time (on a shared machine a rough figure: the record keeps the pair terms, not the time,
unless --with-time).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[3]
RECORDS = ROOT / "benchmarks" / "records"
PAGE = ROOT / "docs" / "iisph-dfsph.md"
# the record docs/iisph-dfsph.md shows (its table: ``page``)
PAGE_RECORD = "iisph-dfsph-options-2026-12-18-9699e75.jsonl"

CASES = {
    "dam_break": ("dam_break_2d", {"t_end": 1.0}),
    "water_drop": ("water_drop_3d", {"t_end": 0.5, "resolution": "0.5"}),
}
VARIANTS = (
    ("iisph", {"stop_density": "predicted"}),
    ("iisph", {"stop_density": "measured"}),
    ("dfsph", {"stop_density": "predicted", "dfsph_relaxation": 1.0}),
    ("dfsph", {"stop_density": "measured", "dfsph_relaxation": 1.0}),
    ("dfsph", {"stop_density": "predicted", "dfsph_relaxation": 0.5}),
    ("dfsph", {"stop_density": "measured", "dfsph_relaxation": 0.5}),
)


def run_one(job: tuple) -> dict:
    from lpsph._jit import set_threads
    from lpsph.inputs.config import resolve
    from lpsph.run.simulate import simulate

    case, solver, opts = job
    scene, base = CASES[case]
    set_threads(1)
    cfg = resolve(scene, {**base, "solver": solver, **opts})
    t0 = time.perf_counter()
    r = simulate(cfg, None, threads=1)
    wall = time.perf_counter() - t0
    ds = r.dataset
    eta = cfg.get("eta")
    mx = ds["density_error_max"].values
    mean = ds["density_error_mean"].values
    steps = int(ds.sizes["step"])
    terms = sum(r.solver.pair_terms.values()) if r.solver is not None else 0
    return {
        "case": case, "scene": scene, "solver": solver, **opts, "status": r.status,
        "reason": r.reason, "t": float(r.t), "steps": steps,
        "iterations_mean": float(ds["iterations"].values.mean()),
        "iterations_divergence_mean": float(ds["iterations_divergence"].values.mean()),
        "error_max_time_mean": float(mx.mean()), "error_max_largest": float(mx.max()),
        "error_mean_time_mean": float(mean.mean()), "error_mean_largest": float(mean.max()),
        "steps_max_above_eta": int(np.count_nonzero(mx > eta * (1 + 1e-9))),
        "steps_stalled": int(ds["stalled"].values.sum()),
        "steps_at_max_iterations": int(ds["hit_max_iterations"].values.sum()),
        "pair_terms_per_step": terms / max(steps, 1),
        "wall_seconds": wall,
    }


def render_table(record: Path) -> str:
    """The markdown table of a record (one row per run)."""
    rows = [json.loads(ln) for ln in record.read_text().splitlines() if ln.strip()]
    head = ("| case | solver | stop_density | relaxation | status | steps | it/step | "
            "div it/step | mean err, step mean | max err, step mean | max err, largest | "
            "steps > eta | stalled | pair terms/step |")
    out = [f"Record: `{record.name}` (commit {rows[0]['environment']['commit']})", "", head,
           "|" + "---|" * 14]
    for r in rows:
        relax = r.get("dfsph_relaxation", "")
        status = r["status"] if r["status"] == "complete" else f"{r['status']} at {r['t']:.3g} s"
        out.append(
            f"| {r['case']} | {r['solver']} | {r['stop_density']} | {relax} | {status} | "
            f"{r['steps']} | {r['iterations_mean']:.2f} | {r['iterations_divergence_mean']:.2f} | "
            f"{100 * r['error_mean_time_mean']:.3f} % | "
            f"{100 * r['error_max_time_mean']:.3f} % | {100 * r['error_max_largest']:.3f} % | "
            f"{r['steps_max_above_eta']} | {r['steps_stalled']} | "
            f"{r['pair_terms_per_step'] / 1e6:.2f} M |")
    return "\n".join(out)


_BEGIN = re.compile(r"^<!-- table options -->$")


def render_page(text: str, record: Path | None = None) -> str:
    """The page with its table (between ``<!-- table options -->`` and ``<!-- end table -->``)
    rendered from the record."""
    record = RECORDS / PAGE_RECORD if record is None else record
    lines = text.splitlines()
    out, i = [], 0
    while i < len(lines):
        out.append(lines[i])
        if _BEGIN.match(lines[i]):
            j = lines.index("<!-- end table -->", i)
            out += render_table(record).splitlines()
            i = j
            out.append(lines[i])
        i += 1
    return "\n".join(out) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run the cases, one JSON line per run")
    r.add_argument("--cases", default="dam_break,water_drop")
    r.add_argument("--jobs", type=int, default=2)
    r.add_argument("--record", default="", help="also write the lines to this file")
    r.add_argument("--with-time", action="store_true", help="keep wall_seconds in the record")
    pg = sub.add_parser("page", help="render the record's table into docs/iisph-dfsph.md")
    pg.add_argument("--check", action="store_true", help="only check that the page is current")
    a = ap.parse_args()
    if a.cmd == "page":
        text = PAGE.read_text()
        new = render_page(text)
        if a.check:
            return 0 if new == text else 1
        PAGE.write_text(new)
        return 0
    jobs = [(c, s, o) for c in a.cases.split(",") for s, o in VARIANTS]
    rows = []
    with ProcessPoolExecutor(a.jobs) as ex:
        for row in ex.map(run_one, jobs):
            print(json.dumps(row), flush=True)
            rows.append(row)
    if a.record:
        from lpsph.studies.bench import write_rows

        write_rows([row if a.with_time else {k: v for k, v in row.items() if k != "wall_seconds"}
                    for row in rows], a.record)
    return 0


if __name__ == "__main__":
    sys.exit(main())
