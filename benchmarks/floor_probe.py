"""This machine's floors for the passes over the neighbour lists, and each solver's cost per
pair term beside them.

    .venv/bin/python benchmarks/floor_probe.py [--scene dam_break_3d] [--resolution 1]
        [--threads 1 --threads 2] [--solver wcsph --solver iisph ...] [--steps 10]
        [--record benchmarks/records/floors-DATE-COMMIT.jsonl]
    .venv/bin/python benchmarks/floor_probe.py --render RECORD    (its tables, nothing measured)

The floors are measured on the scene's state after two steps (its lists, particles sorted by
cell), each the minimum of --repeats calls, per thread count, in --rounds rounds over every
floor and thread count in turn (the fastest round kept: a spell of noise on a shared machine
outlasts one round's calls):

* ``memory``: a contiguous read of a large float64 array [GB/s, ns per 8 bytes]: the bandwidth
  one pass can have;
* ``stream``: a pass reading one float32 per listed pair in the lists' order (stored pair
  data) and the row counts [ns per pair, GB/s]: the streaming floor of a pass over pair data;
* ``gather``: a pass reading each pair's neighbour index and gathering one float64 of that
  neighbour, nothing else [ns per pair]: what a pass over the lists pays for its indirection;
* ``density``: the cheapest density sum over the stored lists, recomputing the kernel
  (sum_j W(r_ij) over the fluid rows, no walls) [ns per pair]: the arithmetic floor of a
  density pass;
* ``force``: the cheapest symmetric pressure-force pass over the stored lists, recomputing the
  kernel (-m sum_j (q_i + q_j) F(r_ij) x_ij, no walls) [ns per pair]: the arithmetic floor of
  a force pass.

The two forms of IISPH's and DFSPH's pair data and the passes that visit each pair once are
timed by benchmarks/experiments/pair_layouts/ on the same state (``probe_state``, ``floors``).

With ``--solver``, ``lpsph bench`` of each solver on the same scene (a fresh process each,
lpsph.studies.bench.run_isolated) at each thread count, ``--solver-runs`` times, and per solver
and phase its lowest ns per pair term over those runs (``ns_per_pair_term``: the phase's time
over the pair terms its passes evaluated; the lowest, as each floor is its fastest call) with
its ratio to the floor of its kind (density and monitor phases against ``density``, the
others against ``force``). A ratio near 1 means the pass runs at the floor; the floors'
ratio between 2 threads and 1 shows what a second core can give a pass of that kind.

The probe's kernels repeat the solvers' loop skeletons on purpose: each is the cheapest form of
one kind of pass (one quantity, no walls), the floor the solvers' own passes are measured
against, so they share no code with those passes.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numba
import numpy as np
from numba import prange

from lpsph._jit import pjit, set_threads
from lpsph.core.kernels import f_cubic_r2, w_cubic_r2

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # the repository root, for benchmarks.harness
    sys.path.insert(0, str(ROOT))
from benchmarks.harness import fastest_call, scene_options  # noqa: E402

FLOORS = ("memory", "stream", "gather", "density", "force")
DENSITY_PHASES = ("density", "monitor")


@pjit
def _memory(a):
    s = 0.0
    for i in prange(a.shape[0]):
        s += a[i]
    return s


@pjit
def _stream(cnt, off, f, out):
    for i in prange(cnt.shape[0]):
        o = off[i]
        s = 0.0
        for k in range(cnt[i]):
            s += f[o + k]
        out[i] = s


@pjit
def _gather(idx, cnt, q, out):
    for i in prange(cnt.shape[0]):
        s = 0.0
        for k in range(cnt[i]):
            s += q[idx[i, k]]
        out[i] = s


# the floors repeat the solvers' loop skeletons on purpose (the module docstring): the cheapest
# form of each kind of pass, measured in the floor-probe-*.jsonl records, shares no code with them
@pjit
def _density(x, idx, cnt, inv_h, sig, out):
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        s = 0.0
        for k in range(cnt[i]):
            j = idx[i, k]
            d0 = xi0 - x[j, 0]
            d1 = xi1 - x[j, 1]
            d2 = xi2 - x[j, 2]
            s += w_cubic_r2(d0 * d0 + d1 * d1 + d2 * d2, inv_h, sig)
        out[i] = s


@pjit
def _force(x, q, idx, cnt, m, inv_h, sig, out):
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        qi = q[i]
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        for k in range(cnt[i]):
            j = idx[i, k]
            d0 = xi0 - x[j, 0]
            d1 = xi1 - x[j, 1]
            d2 = xi2 - x[j, 2]
            c = -m * (qi + q[j]) * f_cubic_r2(d0 * d0 + d1 * d1 + d2 * d2, inv_h, sig)
            a0 += c * d0
            a1 += c * d1
            a2 += c * d2
        out[i, 0] = a0
        out[i, 1] = a1
        out[i, 2] = a2


@pjit
def store_f(x, idx, cnt, off, inv_h, sig, fp):
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        o = off[i]
        for k in range(cnt[i]):
            j = idx[i, k]
            d0 = xi0 - x[j, 0]
            d1 = xi1 - x[j, 1]
            d2 = xi2 - x[j, 2]
            fp[o + k] = f_cubic_r2(d0 * d0 + d1 * d1 + d2 * d2, inv_h, sig)


def probe_state(scene: str, resolution: str):
    from lpsph.inputs.config import resolve
    from lpsph.run.loop import StepLoop, setup

    run = setup(resolve(scene, {"solver": "pcisph", "resolution": resolution}))
    loop = StepLoop(run)
    for _ in range(2):
        loop.advance()
    run.state.update_neighbors()
    return run


def floors(run, threads: int, repeats: int) -> list[dict]:
    """The floors of the module docstring on the run's state with ``threads`` threads."""
    set_threads(threads)
    st, c = run.state, run.fluid.consts
    x, n = st.x, st.n
    idx, cnt = st.nf.idx, st.nf.cnt
    pairs = int(cnt.sum())
    off = np.zeros(n, np.int64)
    off[1:] = np.cumsum(cnt)[:-1]
    rng = np.random.default_rng(0)
    q = rng.uniform(1e-4, 2e-3, n)
    f32 = np.zeros(pairs, np.float32)
    store_f(x, idx, cnt, off, c.inv_h, c.sig, f32)
    out1, out3 = np.zeros(n), np.zeros((n, 3))
    big = np.ones(max(64 * 2**20 // 8, 4 * pairs))
    rows = []

    def add(name, seconds, per, nbytes=None):
        row = {"kind": "floor", "name": name, "threads": threads, "n_fluid": n, "pairs": pairs,
               "ns_per_pair": seconds / per * 1e9}
        if nbytes is not None:
            row["gb_per_s"] = nbytes / seconds / 1e9
        rows.append(row)

    t = fastest_call(lambda: _memory(big), repeats)
    add("memory", t, big.shape[0], big.nbytes)
    rows[-1]["ns_per_pair"] = None  # (a contiguous read: per 8 bytes, not per pair)
    rows[-1]["ns_per_8_bytes"] = t / big.shape[0] * 1e9
    add("stream", fastest_call(lambda: _stream(cnt, off, f32, out1), repeats), pairs,
        f32.nbytes + cnt.nbytes + off.nbytes + out1.nbytes)
    add("gather", fastest_call(lambda: _gather(idx, cnt, q, out1), repeats), pairs)
    add("density", fastest_call(lambda: _density(x, idx, cnt, c.inv_h, c.sig, out1), repeats), pairs)
    add("force", fastest_call(lambda: _force(x, q, idx, cnt, c.m, c.inv_h, c.sig, out3), repeats),
        pairs)
    return rows


def fastest(rows: list[dict]) -> list[dict]:
    """One row per floor and thread count from the rows of several rounds: the fastest (the
    machine's noise only ever slows a pass, and on a shared machine it comes in spells that
    a single round of calls can fall into)."""
    best: dict = {}
    for r in rows:
        k = (r["name"], r["threads"])
        t = r["ns_per_8_bytes"] if r["ns_per_pair"] is None else r["ns_per_pair"]
        if k not in best or t < best[k][0]:
            best[k] = (t, r)
    out = [r for _, r in best.values()]
    rounds = len(rows) // max(len(out), 1)
    for r in out:
        r["rounds"] = rounds
    return out


def solver_rows(scene, resolution, solver, threads, steps, floor_rows, runs=3) -> list[dict]:
    """``lpsph bench`` of one solver ``runs`` times (each in a fresh process), per phase its
    lowest ns per pair term over the runs (as a floor is the fastest of its calls: the
    machine's noise only ever slows a pass) and the ratio to its floor (measured at the same
    thread count)."""
    from lpsph.studies.bench import run_isolated

    results = [run_isolated(scene, solver, threads, resolution, steps, 2, {}, timeout=3600)
               for _ in range(max(1, runs))]
    done = [r for r in results if r.get("status") == "complete"] or results[:1]
    r = min(done, key=lambda x: x.get("ms_per_step") or float("inf"))
    best: dict = {}
    for x in done:
        for phase, ns in x.get("ns_per_pair_term", {}).items():
            best[phase] = min(best.get(phase, float("inf")), ns)
    fl = {f["name"]: f["ns_per_pair"] for f in floor_rows
          if f["kind"] == "floor" and f["threads"] == threads}
    out = []
    for phase, ns in sorted(best.items()):
        kind = "density" if phase in DENSITY_PHASES else "force"
        out.append({"kind": "solver", "solver": solver, "threads": threads, "phase": phase,
                    "status": r.get("status"), "ms_per_step": r.get("ms_per_step"),
                    "iterations_mean": r.get("iterations_mean"),
                    "pair_terms_per_step": r.get("pair_terms_per_step"), "runs": len(done),
                    "ns_per_pair_term": ns, "floor": kind, "ratio_to_floor": ns / fl[kind]})
    if not out:
        out.append({"kind": "solver", "solver": solver, "threads": threads, "phase": "",
                    "status": r.get("status"), "reason": r.get("reason", "")})
    return out


def markdown(rows: list[dict]) -> str:
    lines = ["| floor | threads | ns per pair | GB/s |", "|---|---|---|---|"]
    for r in rows:
        if r["kind"] == "floor":
            ns = r["ns_per_pair"]
            ns = f"{ns:.2f}" if ns is not None else f"{r['ns_per_8_bytes']:.3f} per 8 B"
            gb = f"{r['gb_per_s']:.1f}" if "gb_per_s" in r else ""
            lines.append(f"| {r['name']} | {r['threads']} | {ns} | {gb} |")
    sol = [r for r in rows if r["kind"] == "solver"]
    if sol:
        lines += ["", "| solver | threads | phase | ns per pair term | floor | ratio |",
                  "|---|---|---|---|---|---|"]
        for r in sol:
            if not r["phase"]:
                lines.append(f"| {r['solver']} | {r['threads']} | {r['status']}: "
                             f"{r.get('reason', '')} | | | |")
                continue
            lines.append(f"| {r['solver']} | {r['threads']} | {r['phase']} | "
                         f"{r['ns_per_pair_term']:.2f} | {r['floor']} | "
                         f"{r['ratio_to_floor']:.2f} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    scene_options(ap)
    ap.add_argument("--solver", action="append", default=[], help="repeatable (default none)")
    ap.add_argument("--steps", type=int, default=10, help="timed steps of each solver's bench (default 10)")
    ap.add_argument("--solver-runs", type=int, default=3,
                    help="benches per solver and thread count, the fastest phase of each kept (default 3)")
    ap.add_argument("--repeats", type=int, default=15, help="calls per floor, the fastest kept (default 15)")
    ap.add_argument("--rounds", type=int, default=3,
                    help="rounds of every floor at every thread count in turn, the fastest kept (default 3)")
    ap.add_argument("--record", default="", help="also write the rows (JSON lines) here")
    ap.add_argument("--render", default="", metavar="RECORD",
                    help="print the tables of a record written by --record, measure nothing")
    a = ap.parse_args()
    if a.render:
        import json

        with open(a.render) as fh:
            print(markdown([json.loads(ln) for ln in fh if ln.strip()]))
        return
    threads = a.threads or [1]
    if max(threads) > numba.config.NUMBA_NUM_THREADS:
        raise SystemExit(f"Error: {max(threads)} threads asked, NUMBA_NUM_THREADS is "
                         f"{numba.config.NUMBA_NUM_THREADS}")
    run = probe_state(a.scene, a.resolution)
    rows = fastest([r for _ in range(max(1, a.rounds)) for t in threads
                    for r in floors(run, t, a.repeats)])
    for s in a.solver:
        for t in threads:
            rows += solver_rows(a.scene, a.resolution, s, t, a.steps, rows, a.solver_runs)
    for r in rows:
        r.update(scene=a.scene, resolution=a.resolution)
    print(markdown(rows))
    if a.record:
        from lpsph.studies.bench import write_rows

        write_rows(rows, a.record)


if __name__ == "__main__":
    main()
