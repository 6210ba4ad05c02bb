"""Per-step cost of a standard set in the tree on PYTHONPATH: run it from two trees,
alternately and back to back, to compare two commits on one machine (each configuration in a
fresh process, lpsph.studies.bench.run_isolated, the steps from rest after 2 warm-up steps).

    git worktree add /tmp/before <rev>
    for t in /tmp/before . /tmp/before .; do
        PYTHONPATH=$t .venv/bin/python benchmarks/bench_ab.py --label $t --threads 1 --threads 2
        PYTHONPATH=$t .venv/bin/python benchmarks/bench_ab.py --label $t --scene dam_break_3d \
            --steps 20 --set fixed_dt=true --threads 1 --threads 2
    done >> record.jsonl

Defaults: dam_break_2d, every solver of the tree's registry, 1 thread, 200 steps; overrides
(--set KEY=VALUE) must be parameters both trees know. NUMBA_NUM_THREADS is set per
configuration to its thread count.
"""

import argparse
import json
import subprocess
from pathlib import Path

from lpsph.studies.bench import run_isolated

FIELDS = ("solver", "threads", "status", "ms_per_step", "iterations_mean",
          "iterations_divergence_mean", "us_per_particle_iteration", "density_error_mean",
          "density_error_max", "bytes_per_particle", "pair_terms_per_step",
          "ns_per_pair_term_pressure")


def _solvers() -> tuple:
    """Every solver of the tree's registry; a tree from before the registry: its six."""
    try:
        from lpsph.inputs import registry
    except ImportError:
        return ("wcsph", "pcisph", "lpsph", "ilpsph", "iisph", "dfsph")
    return registry.names()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--label", default="", help="a name for this tree's rows")
    ap.add_argument("--scene", default="dam_break_2d")
    ap.add_argument("--resolution", default="1")
    ap.add_argument("--solver", action="append", help="repeatable (default: all)")
    ap.add_argument("--threads", type=int, action="append", help="repeatable (default 1)")
    ap.add_argument("--steps", type=int, default=200, help="timed steps (default 200)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    a = ap.parse_args()
    import lpsph

    src = Path(lpsph.__file__).resolve().parent
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=src, capture_output=True,
                            text=True).stdout.strip() or "unknown"
    over = dict(kv.split("=", 1) for kv in a.set)
    for s in a.solver or _solvers():
        for t in a.threads or [1]:
            r = run_isolated(a.scene, s, t, a.resolution, a.steps, 2, over, timeout=3600)
            print(json.dumps({"label": a.label, "commit": commit, "scene": a.scene,
                              **{k: r.get(k) for k in FIELDS}}), flush=True)


if __name__ == "__main__":
    main()
