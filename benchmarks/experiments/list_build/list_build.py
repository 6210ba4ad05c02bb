"""The list build alone, from the tree on PYTHONPATH (run it from two trees alternately, as
benchmarks/bench_ab.py: a Python environment with lpsph's dependencies and not lpsph, from outside both
trees):

    PYTHONPATH=TREE python benchmarks/experiments/list_build/list_build.py --label NAME \
        --threads 1 --threads 2 >> R.jsonl

The 3D dam break at 110,592 fluid particles (184,160 wall particles), after 5 DFSPH steps
from rest (dt 1e-3 s): ``State._build`` (the fluid grid, the permutation of the particle
arrays by cell, the fluid-fluid and fluid-wall lists) called 15 times, the fastest and the
median call [ms], one line of JSON per thread count (each in a fresh process)."""

import argparse
import json
import os
import subprocess
import sys
import time

WORKER = """
import json, sys, time
import numpy as np
from lpsph._jit import set_threads
set_threads(int(sys.argv[1]))
from lpsph.core.state import State, make_fluid
from lpsph.inputs.config import resolve
from lpsph.inputs.scenes import build_scene
from lpsph.solvers import make_solver
scene = build_scene("dam_break_3d", "1", particles_across=48)
cfg = resolve("dam_break_3d", {"solver": "dfsph", "particles_across": 48, "min_iterations": 2})
fl = make_fluid(scene, cfg.get("rho0"), cfg.get("gravity"))
st = State(scene, fl)
s = make_solver(cfg, fl, scene)
s.initialize(st)
for _ in range(5):
    s.step(st, 1e-3)
    st.t += 1e-3
    st.step += 1
ts = []
for _ in range(15):
    t0 = time.perf_counter()
    st._build()
    ts.append(time.perf_counter() - t0)
print(json.dumps({"n_fluid": st.n, "n_wall": int(st.xb.shape[0]), "build_ms": 1e3 * min(ts),
                  "median_ms": 1e3 * float(np.median(ts))}))
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--label", default="tree", help="a name for this tree's rows (default: tree)")
    ap.add_argument("--threads", type=int, action="append", help="numba threads, repeatable "
                    "(default: 1)")
    a = ap.parse_args()
    import lpsph

    tree = os.path.dirname(os.path.dirname(os.path.abspath(lpsph.__file__)))
    r = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=tree, capture_output=True,
                       text=True)
    commit = r.stdout.strip() or "unknown"
    for n in a.threads or [1]:
        env = {**os.environ, "NUMBA_NUM_THREADS": str(max(n, 2))}
        out = subprocess.run([sys.executable, "-c", WORKER, str(n)], env=env,
                             capture_output=True, text=True)
        if out.returncode != 0:
            print(f"list_build: worker failed: {out.stderr.strip().splitlines()[-1:]}",
                  file=sys.stderr)
            return 1
        row = json.loads(out.stdout.strip().splitlines()[-1])
        print(json.dumps({"label": a.label, "commit": commit, "threads": n, **row,
                          "date": time.strftime("%Y-%m-%dT%H:%M:%S")}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
