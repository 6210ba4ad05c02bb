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
configuration to its thread count. PYTHONPATH picks the tree only where no lpsph is installed
in the interpreter's environment (the project's .venv has an editable one, which wins): use a
venv with lpsph's dependencies and not lpsph, and run from outside both trees (the workers run
``python -m``, which puts the working directory first).

    python benchmarks/bench_ab.py --render RECORD.jsonl [--baseline LABEL]

``--control`` first times a compute-bound parallel loop at 1 and 2 threads (``CONTROL``) and
writes its ratio as a row of its own; ``--render`` lists those ratios under the table: a pass
whose control is well below 2 ran while this process did not have two whole cores.

prints the record as a table: per scene, solver and thread count the fastest step of each
tree over the passes (the machine's noise only ever slows a step) and its ratio to the
baseline tree (the first label in the record unless given).
"""

import argparse
import json
import subprocess
from pathlib import Path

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


def render(path: Path, baseline: str | None = None) -> str:
    """The markdown table of an A/B record (module docstring)."""
    rows = [json.loads(ln) for ln in path.read_text().splitlines() if ln.strip()]
    labels = list(dict.fromkeys(r["label"] for r in rows))
    commits = {r["label"]: r["commit"] for r in rows}
    base = baseline or labels[0]
    best: dict = {}
    n: dict = {}
    controls = [r["speedup_2"] for r in rows if r.get("control") and "speedup_2" in r]
    for r in rows:
        if r.get("status") != "complete" or r.get("ms_per_step") is None:
            continue
        k = (r.get("scene", "dam_break_2d"), r["solver"], r.get("threads", 1), r["label"])
        best[k] = min(best.get(k, float("inf")), r["ms_per_step"])
        n[k] = n.get(k, 0) + 1
    keys = sorted({k[:3] for k in best})
    name = {lb: lb if lb == commits[lb] else f"{lb} ({commits[lb]})" for lb in labels}
    head = (["scene", "solver", "threads"] + [f"{name[lb]} ms/step" for lb in labels]
            + [f"{name[lb]} / {name[base]}" for lb in labels if lb != base])
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for sc, s, t in keys:
        ms = [best.get((sc, s, t, lb)) for lb in labels]
        b = best.get((sc, s, t, base))
        cells = [sc, s, str(t)] + [f"{m:.3g}" if m else "-" for m in ms]
        cells += [f"{best[(sc, s, t, lb)] / b:.2f}" if b and (sc, s, t, lb) in best else "-"
                  for lb in labels if lb != base]
        out.append("| " + " | ".join(cells) + " |")
    passes = max(n.values()) if n else 0
    out.append("")
    out.append(f"`{path.name}`: the fastest step of up to {passes} passes per tree, trees run "
               "alternately, back to back, each configuration in a fresh process.")
    if controls:
        out.append("")
        out.append("Control (a compute-bound loop, 2 threads against 1; 2.0 = two whole cores), "
                   "in the order run: " + ", ".join(f"{c:.2f}" for c in controls) + ".")
    return "\n".join(out) + "\n"


# a compute-bound parallel loop (no memory traffic) timed at 1 and 2 threads in a fresh
# process: 2.0 when the machine gives this process two whole cores, less when the second is
# shared (another process, or a virtual machine's second CPU on the host's other hyperthread)
CONTROL = """
import json, math, time
import numba
import numpy as np
from numba import prange

@numba.njit(parallel=True, fastmath=True)
def f(a, out):
    for i in prange(a.shape[0]):
        s = 0.0
        for k in range(200):
            s += math.sqrt(a[i] + k)
        out[i] = s

a = np.random.default_rng(0).random(200000)
o = np.zeros_like(a)
best = {}
for t in (1, 2, 1, 2):
    numba.set_num_threads(t)
    f(a, o)
    for _ in range(10):
        t0 = time.perf_counter()
        f(a, o)
        best[t] = min(best.get(t, 1e9), time.perf_counter() - t0)
print(json.dumps({"ms_1": 1e3 * best[1], "ms_2": 1e3 * best[2]}))
"""


def control() -> dict:
    """The CONTROL loop's fastest call at 1 and 2 threads [ms] and their ratio."""
    import os
    import sys

    env = {**os.environ, "NUMBA_NUM_THREADS": "2"}
    p = subprocess.run([sys.executable, "-c", CONTROL], capture_output=True, text=True, env=env)
    try:
        r = json.loads(p.stdout.strip().splitlines()[-1])
    except (IndexError, ValueError):
        return {"control_status": "failed"}
    return {**r, "speedup_2": r["ms_1"] / r["ms_2"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--label", default="", help="a name for this tree's rows")
    ap.add_argument("--scene", default="dam_break_2d")
    ap.add_argument("--resolution", default="1")
    ap.add_argument("--solver", action="append", help="repeatable (default: all)")
    ap.add_argument("--threads", type=int, action="append", help="repeatable (default 1)")
    ap.add_argument("--steps", type=int, default=200, help="timed steps (default 200)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--render", type=Path, default=None, help="print this record as a table")
    ap.add_argument("--baseline", default=None, help="--render: the label to compare with")
    ap.add_argument("--control", action="store_true",
                    help="first time a compute-bound loop at 1 and 2 threads (CONTROL)")
    a = ap.parse_args()
    if a.render is not None:
        print(render(a.render, a.baseline), end="")
        return
    import lpsph
    from lpsph.studies.bench import run_isolated

    src = Path(lpsph.__file__).resolve().parent
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=src, capture_output=True,
                            text=True).stdout.strip() or "unknown"
    over = dict(kv.split("=", 1) for kv in a.set)
    if a.control:
        print(json.dumps({"label": a.label, "commit": commit, "control": True, **control()}),
              flush=True)
    for s in a.solver or _solvers():
        for t in a.threads or [1]:
            r = run_isolated(a.scene, s, t, a.resolution, a.steps, 2, over, timeout=3600)
            print(json.dumps({"label": a.label, "commit": commit, "scene": a.scene,
                              **{k: r.get(k) for k in FIELDS}}), flush=True)


if __name__ == "__main__":
    main()
