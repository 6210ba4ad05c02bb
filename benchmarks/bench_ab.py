"""Per-step cost of every solver (the 2D standard set) in the tree on PYTHONPATH: run it from two trees,
alternately, to compare two commits on one machine (each configuration in a fresh process,
1 thread, 200 steps from rest after 2 warm-up steps, lpsph.studies.bench.run_isolated).

    git worktree add /tmp/before <rev>
    for t in /tmp/before . /tmp/before .; do
        PYTHONPATH=$t NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/bench_ab.py --label $t
    done >> record.jsonl
"""

import argparse
import json
import subprocess
from pathlib import Path

from lpsph.studies.bench import run_isolated

FIELDS = ("solver", "status", "ms_per_step", "iterations_mean", "us_per_particle_iteration")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--label", default="", help="a name for this tree's rows")
    ap.add_argument("--steps", type=int, default=200, help="timed steps (default 200)")
    a = ap.parse_args()
    import lpsph

    src = Path(lpsph.__file__).resolve().parent
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=src, capture_output=True,
                            text=True).stdout.strip() or "unknown"
    try:  # every registered solver; a tree from before the registry: the 2D standard four
        from lpsph.inputs.registry import names

        solvers = names()
    except ImportError:
        solvers = ("wcsph", "pcisph", "ilpsph", "lpsph")
    for s in solvers:
        r = run_isolated("dam_break_2d", s, 1, "1", a.steps, 2, {}, timeout=600)
        print(json.dumps({"label": a.label, "commit": commit, **{k: r.get(k) for k in FIELDS}}))


if __name__ == "__main__":
    main()
