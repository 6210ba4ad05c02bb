"""PCISPH's two passes in single precision: how much faster, and what it does to the measured
density error (the bar for a ``precision = float32`` option: at least 1.3 times faster at the
same measured error, to 0.01 %).

    .venv/bin/python benchmarks/experiments/pcisph_float32/pcisph_float32.py [--rounds 3] [--t-end 1.0]
        [--record FILE]

1. The passes: PCISPH's density pass and pressure-force pass at the predicted positions
   (``sph.density_summation``, ``sph.pressure_accel``, walls included, adami wall pressures),
   and the same two passes with every array, constant and sum in float32 (below), on the 3D
   dam break at 110,592 fluid particles after 5 PCISPH steps; each the minimum of 15 calls,
   float64 and float32 alternately over --rounds rounds; one thread and (with --threads 2)
   two.
2. The error: the 2D dam break over --t-end s with PCISPH at its defaults, once as it is and
   once with its two passes in float32 (the iteration's positions, densities and pressures
   rounded to float32 before each pass, the results widened back): iterations per step and
   the recorded mean and max density errors (time averages), and the run time.

One JSON line per measurement; --record keeps them (with the commit and the machine).

The float32 passes repeat the float64 ones line for line, on purpose: the comparison needs the
same arithmetic in both precisions.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from numba import prange

from lpsph._jit import pjit, set_threads

ROOT = Path(__file__).resolve().parents[3]
if str(ROOT) not in sys.path:  # the repository root, for benchmarks.harness
    sys.path.insert(0, str(ROOT))
from benchmarks.harness import fastest_call  # noqa: E402

F32 = np.float32


@pjit
# sph.density_summation in float32 line for line, on purpose: the comparison of
# pcisph-float32-2026-12-18-255828d.jsonl needs the same arithmetic in both precisions
def density32(x, nf, xb, nb_start, nb_idx, nb_cnt, psi, m, inv_h, sig, out):
    """sph.density_summation in float32 (x, xb, psi float32; m, inv_h, sig float32)."""
    nf_idx, nf_cnt = nf.idx, nf.cnt
    one, two, c15, c075, c025 = F32(1.0), F32(2.0), F32(1.5), F32(0.75), F32(0.25)
    zero = F32(0.0)
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        s = zero
        for k in range(nf_cnt[i]):
            j = nf_idx[i, k]
            d0 = xi0 - x[j, 0]
            d1 = xi1 - x[j, 1]
            d2 = xi2 - x[j, 2]
            q = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2) * inv_h
            t = max(two - q, zero)
            s += sig * (one - c15 * q * q + c075 * q * q * q) if q < one else c025 * sig * t * t * t
        s *= m
        for k in range(nb_start[i], nb_start[i] + nb_cnt[i]):
            j = nb_idx[k]
            d0 = xi0 - xb[j, 0]
            d1 = xi1 - xb[j, 1]
            d2 = xi2 - xb[j, 2]
            q = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2) * inv_h
            t = max(two - q, zero)
            w = sig * (one - c15 * q * q + c075 * q * q * q) if q < one else c025 * sig * t * t * t
            s += psi[j] * w
        out[i] = s


@pjit
# sph.pressure_accel in float32 line for line (pcisph-float32-2026-12-18-255828d.jsonl); its
# loop heads repeat density32's, as the float64 passes repeat each other
def pressure32(x, rho, p, nf, xb, nb_start, nb_idx, nb_cnt, psi, pw, consts32, out):
    """sph.pressure_accel in float32 (adami walls: bfac 1, consts32 = (m, inv_h, sig,
    1/rho_w^2) as float32)."""
    nf_idx, nf_cnt = nf.idx, nf.cnt
    m, inv_h, sig, irw2 = consts32
    zero, two, c3, c225, c075 = F32(0.0), F32(2.0), F32(3.0), F32(2.25), F32(0.75)
    cc = sig * inv_h * inv_h
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        pi = p[i] / (rho[i] * rho[i])
        a0 = zero
        a1 = zero
        a2 = zero
        for k in range(nf_cnt[i]):
            j = nf_idx[i, k]
            d0 = xi0 - x[j, 0]
            d1 = xi1 - x[j, 1]
            d2 = xi2 - x[j, 2]
            q = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2) * inv_h
            t = max(two - q, zero)
            f = cc * (-c3 + c225 * q) if q < F32(1.0) else -c075 * cc * t * t / q
            c = -m * (pi + p[j] / (rho[j] * rho[j])) * f
            a0 += c * d0
            a1 += c * d1
            a2 += c * d2
        for k in range(nb_start[i], nb_start[i] + nb_cnt[i]):
            j = nb_idx[k]
            d0 = xi0 - xb[j, 0]
            d1 = xi1 - xb[j, 1]
            d2 = xi2 - xb[j, 2]
            q = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2) * inv_h
            t = max(two - q, zero)
            f = cc * (-c3 + c225 * q) if q < F32(1.0) else -c075 * cc * t * t / q
            c = -psi[j] * (pi + pw[j] * irw2) * f
            a0 += c * d0
            a1 += c * d1
            a2 += c * d2
        out[i, 0] = a0
        out[i, 1] = a1
        out[i, 2] = a2


class Single:
    """The float32 copies of the wall arrays and constants of one state."""

    def __init__(self, state, fluid, walls_model):
        self.state, self.fluid, self.walls = state, fluid, walls_model
        c = fluid.consts
        self.m, self.inv_h, self.sig = F32(c.m), F32(c.inv_h), F32(c.sig)
        self.consts = (self.m, self.inv_h, self.sig, F32(walls_model.inv_rho_w2))
        self.xb = state.xb.astype(F32)
        self.psi = state.psi.astype(F32)

    def density(self, x, out):
        nb = self.state.nb
        r = np.empty(out.shape[0], F32)
        density32(x.astype(F32), self.state.nf, self.xb, nb.start, nb.idx, nb.cnt, self.psi,
                  self.m, self.inv_h, self.sig, r)
        out[:] = r

    def pressure(self, x, rho, p, out):
        nb = self.state.nb
        pw = self.walls.pw.astype(F32) if self.walls.pw.shape[0] else np.zeros(self.xb.shape[0], F32)
        r = np.empty((out.shape[0], 3), F32)
        pressure32(x.astype(F32), rho.astype(F32), p.astype(F32), self.state.nf, self.xb, nb.start,
                   nb.idx, nb.cnt, self.psi, pw, self.consts, r)
        out[:] = r


def passes(rounds: int, threads: int) -> list[dict]:
    """Part 1 of the module docstring."""
    from lpsph.core import sph
    from lpsph.inputs.config import resolve
    from lpsph.run.loop import StepLoop, setup

    set_threads(threads)
    run = setup(resolve("dam_break_3d", {"solver": "pcisph", "resolution": "1"}))
    loop = StepLoop(run)
    for _ in range(5):
        loop.advance()
    st, s, fl = run.state, run.solver, run.fluid
    st.update_neighbors()
    s.walls.prepare(st)
    x, rho = st.x, st.rho
    p = np.abs(st.p) + 100.0
    s.walls.update(st, x, rho, p, True)
    w = s.walls.bundle(st)
    one = Single(st, fl, s.walls)
    x32, rho32, p32 = x.astype(F32), rho.astype(F32), p.astype(F32)
    pw32 = s.walls.pw.astype(F32)
    nb = st.nb
    out1, out3 = np.zeros(st.n), np.zeros((st.n, 3))
    o1, o3 = np.zeros(st.n, F32), np.zeros((st.n, 3), F32)
    pairs = st.nf.pairs() + nb.pairs()
    rows = []
    for r in range(rounds):
        t = {
            "density64": fastest_call(lambda: sph.density_summation(x, st.nf, w, fl.consts, out1)),
            "density32": fastest_call(lambda: density32(x32, st.nf, one.xb, nb.start, nb.idx, nb.cnt,
                                                 one.psi, one.m, one.inv_h, one.sig, o1)),
            "pressure64": fastest_call(lambda: sph.pressure_accel(x, rho, p, st.nf, w, fl.consts, out3)),
            "pressure32": fastest_call(lambda: pressure32(x32, rho32, p32, st.nf, one.xb, nb.start,
                                                   nb.idx, nb.cnt, one.psi, pw32, one.consts, o3)),
        }
        rows.append({"kind": "passes", "round": r, "threads": threads, "n_fluid": st.n,
                     "pair_terms": pairs,
                     **{f"{k}_ns_per_pair": v / pairs * 1e9 for k, v in t.items()},
                     "density_speedup": t["density64"] / t["density32"],
                     "pressure_speedup": t["pressure64"] / t["pressure32"],
                     "density_rel_diff": float(np.abs(o1 - out1).max() / np.abs(out1).max()),
                     "pressure_rel_diff": float(np.abs(o3 - out3).max() / np.abs(out3).max())})
    return rows


def error_runs(t_end: float) -> list[dict]:
    """Part 2 of the module docstring."""
    from lpsph.inputs.config import resolve
    from lpsph.run.simulate import simulate
    from lpsph.solvers.pcisph import PCISPH

    set_threads(1)
    rows = []
    original = PCISPH._correct

    def single(self, state, dt, p):
        if not hasattr(self, "_single") or self._single.state is not state:
            self._single = Single(state, self.fluid, self.walls)
        self.wall_pressure(state, self.x_star, self.rho_star, p)
        self._single.pressure(self.x_star, self.rho_star, p, self.a_p)
        self.predict_state(state, dt, self.a_np, self.a_p)
        self._single.density(self.x_star, self.rho_star)

    for name, corr in (("float64", original), ("float32", single)):
        PCISPH._correct = corr
        try:
            t0 = time.perf_counter()
            r = simulate(resolve("dam_break_2d", {"solver": "pcisph", "t_end": t_end}), None,
                         threads=1)
            wall = time.perf_counter() - t0
        finally:
            PCISPH._correct = original
        ds = r.dataset
        rows.append({"kind": "error", "precision": name, "status": r.status, "steps": r.steps,
                     "iterations_mean": float(ds["iterations"].values.mean()),
                     "error_mean": float(ds["density_error_mean"].values.mean()),
                     "error_max": float(ds["density_error_max"].values.mean()),
                     "wall_seconds": wall})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--threads", type=int, action="append", help="repeatable (default 1)")
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--record", default="")
    a = ap.parse_args()
    rows = []
    for t in a.threads or [1]:
        rows += passes(a.rounds, t)
    rows += error_runs(a.t_end)
    for r in rows:
        print(json.dumps(r), flush=True)
    if a.record:
        from lpsph.studies.bench import write_rows

        write_rows(rows, a.record)


if __name__ == "__main__":
    main()
