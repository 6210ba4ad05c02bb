"""The two forms of IISPH's and DFSPH's pair data (lpsph.solvers.pairs), and the passes that
visit each pair once, timed beside the floors of benchmarks/floor_probe.py (docs/floors.md,
Pair data).

    .venv/bin/python benchmarks/experiments/pair_layouts/pair_layouts.py [--scene dam_break_3d]
        [--resolution 1] [--threads 1] [--record benchmarks/records/floor-probe-DATE-COMMIT.jsonl]

On floor_probe's state (the scene after two steps, its lists, particles sorted by cell), per
thread count and in --rounds rounds (the fastest kept), the minimum of --repeats calls of:

* F(r) per pair (what the solvers store) against the gradient vector per pair (three float32
  arrays): the opening pass that stores them, and the pressure and divergence passes that read
  them;
* the density, force and divergence passes that visit each pair once (the neighbours j > i of
  each row), add its term to both ends and run the cell layers of one parity at a time in
  parallel (the form of ``pairs.rate_pairs``).

Their ns per pair is per listed pair, as for the floors (printed with them), so a pass that
halves its work at no extra cost per term shows half its full-row figure. The rows are those
of floor_probe's records (``layout: <name>``), which ``floor_probe.py --render`` prints.

The kernels repeat the solvers' loop skeletons on purpose: the cheapest form of each layout,
so that the study measures the form, not the library.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from numba import prange

from lpsph._jit import pjit, set_threads
from lpsph.core.kernels import f_cubic_r2, w_cubic_r2
from lpsph.solvers.pairs import slab_starts

ROOT = Path(__file__).resolve().parents[3]
if str(ROOT) not in sys.path:  # the repository root, for benchmarks.harness and floor_probe
    sys.path.insert(0, str(ROOT))
from benchmarks.floor_probe import fastest, floors, markdown, probe_state, store_f  # noqa: E402
from benchmarks.harness import fastest_call, scene_options  # noqa: E402


@pjit
def _store_vector(x, idx, cnt, off, inv_h, sig, g0, g1, g2):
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
            f = f_cubic_r2(d0 * d0 + d1 * d1 + d2 * d2, inv_h, sig)
            g0[o + k] = f * d0
            g1[o + k] = f * d1
            g2[o + k] = f * d2


@pjit
def _force_vector(q, idx, cnt, off, m, g0, g1, g2, out):
    for i in prange(q.shape[0]):
        qi = q[i]
        o = off[i]
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        for k in range(cnt[i]):
            c = -m * (qi + q[idx[i, k]])
            a0 += c * g0[o + k]
            a1 += c * g1[o + k]
            a2 += c * g2[o + k]
        out[i, 0] = a0
        out[i, 1] = a1
        out[i, 2] = a2


@pjit
def _force_f(x, q, idx, cnt, off, m, fp, out):
    for i in prange(q.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        qi = q[i]
        o = off[i]
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        for k in range(cnt[i]):
            j = idx[i, k]
            c = -m * (qi + q[j]) * fp[o + k]
            a0 += c * (xi0 - x[j, 0])
            a1 += c * (xi1 - x[j, 1])
            a2 += c * (xi2 - x[j, 2])
        out[i, 0] = a0
        out[i, 1] = a1
        out[i, 2] = a2


@pjit
def _rate_vector(u, idx, cnt, off, m, g0, g1, g2, out):
    for i in prange(u.shape[0]):
        ui0 = u[i, 0]
        ui1 = u[i, 1]
        ui2 = u[i, 2]
        o = off[i]
        acc = 0.0
        for k in range(cnt[i]):
            j = idx[i, k]
            acc += ((ui0 - u[j, 0]) * g0[o + k] + (ui1 - u[j, 1]) * g1[o + k]
                    + (ui2 - u[j, 2]) * g2[o + k])
        out[i] = m * acc


@pjit
def _rate_f(x, u, idx, cnt, off, m, fp, out):
    for i in prange(u.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        ui0 = u[i, 0]
        ui1 = u[i, 1]
        ui2 = u[i, 2]
        o = off[i]
        acc = 0.0
        for k in range(cnt[i]):
            j = idx[i, k]
            acc += fp[o + k] * ((ui0 - u[j, 0]) * (xi0 - x[j, 0]) + (ui1 - u[j, 1]) * (xi1 - x[j, 1])
                                + (ui2 - u[j, 2]) * (xi2 - x[j, 2]))
        out[i] = m * acc


# each pair once as lpsph.solvers.pairs does it (k0: the first entry j > i of each ascending
# row; slabs: the first particle of each cell layer across the slowest axis; the slabs of one
# parity at a time, in parallel), timed beside the full rows
# (floor-probe-2026-12-22-056181a.jsonl): a copy, so the study measures the form, not the library
@pjit
def density_once(x, idx, cnt, k0, slabs, inv_h, sig, out):
    out[:] = 0.0
    w0 = w_cubic_r2(0.0, inv_h, sig)  # the row's own entry i, before k0[i]
    ns = slabs.shape[0] - 1
    for parity in range(2):
        for h in prange((ns - parity + 1) // 2):
            z = 2 * h + parity
            buf = np.empty(idx.shape[1])
            for i in range(slabs[z], slabs[z + 1]):
                xi0 = x[i, 0]
                xi1 = x[i, 1]
                xi2 = x[i, 2]
                a = k0[i]
                s = 0.0
                for k in range(a, cnt[i]):  # the terms (a SIMD loop), then their scatter
                    j = idx[i, k]
                    d0 = xi0 - x[j, 0]
                    d1 = xi1 - x[j, 1]
                    d2 = xi2 - x[j, 2]
                    w = w_cubic_r2(d0 * d0 + d1 * d1 + d2 * d2, inv_h, sig)
                    buf[k - a] = w
                    s += w
                for k in range(a, cnt[i]):
                    out[idx[i, k]] += buf[k - a]
                out[i] += s + w0


@pjit
def force_f_once(x, q, idx, cnt, off, k0, slabs, m, fp, out):
    out[:] = 0.0
    ns = slabs.shape[0] - 1
    for parity in range(2):
        for h in prange((ns - parity + 1) // 2):
            z = 2 * h + parity
            for i in range(slabs[z], slabs[z + 1]):
                xi0 = x[i, 0]
                xi1 = x[i, 1]
                xi2 = x[i, 2]
                qi = q[i]
                o = off[i]
                a0 = 0.0
                a1 = 0.0
                a2 = 0.0
                for k in range(k0[i], cnt[i]):
                    j = idx[i, k]
                    c = -m * (qi + q[j]) * fp[o + k]
                    t0 = c * (xi0 - x[j, 0])
                    t1 = c * (xi1 - x[j, 1])
                    t2 = c * (xi2 - x[j, 2])
                    a0 += t0
                    a1 += t1
                    a2 += t2
                    out[j, 0] -= t0
                    out[j, 1] -= t1
                    out[j, 2] -= t2
                out[i, 0] += a0
                out[i, 1] += a1
                out[i, 2] += a2


@pjit
def rate_f_once(x, u, idx, cnt, off, k0, slabs, m, fp, out):
    out[:] = 0.0
    ns = slabs.shape[0] - 1
    for parity in range(2):
        for h in prange((ns - parity + 1) // 2):
            z = 2 * h + parity
            for i in range(slabs[z], slabs[z + 1]):
                xi0 = x[i, 0]
                xi1 = x[i, 1]
                xi2 = x[i, 2]
                ui0 = u[i, 0]
                ui1 = u[i, 1]
                ui2 = u[i, 2]
                o = off[i]
                acc = 0.0
                for k in range(k0[i], cnt[i]):
                    j = idx[i, k]
                    t = fp[o + k] * ((ui0 - u[j, 0]) * (xi0 - x[j, 0]) + (ui1 - u[j, 1]) * (xi1 - x[j, 1])
                                     + (ui2 - u[j, 2]) * (xi2 - x[j, 2]))
                    acc += t
                    out[j] += t
                out[i] += acc
    for i in prange(out.shape[0]):
        out[i] *= m



def layouts(run, threads: int, repeats: int) -> list[dict]:
    """The layout rows (``layout: <name>``, ns per listed pair) on the run's state."""
    set_threads(threads)
    st, c = run.state, run.fluid.consts
    x, n = st.x, st.n
    idx, cnt = st.nf.idx, st.nf.cnt
    pairs = int(cnt.sum())
    off = np.zeros(n, np.int64)
    off[1:] = np.cumsum(cnt)[:-1]
    rng = np.random.default_rng(0)
    q = rng.uniform(1e-4, 2e-3, n)
    u = rng.normal(size=(n, 3))
    f32 = np.zeros(pairs, np.float32)
    store_f(x, idx, cnt, off, c.inv_h, c.sig, f32)
    out1, out3 = np.zeros(n), np.zeros((n, 3))
    g = [np.zeros(pairs, np.float32) for _ in range(3)]
    cases = {
        "store F": lambda: store_f(x, idx, cnt, off, c.inv_h, c.sig, f32),
        "store vector": lambda: _store_vector(x, idx, cnt, off, c.inv_h, c.sig, *g),
        "force from F": lambda: _force_f(x, q, idx, cnt, off, c.m, f32, out3),
        "force from vector": lambda: _force_vector(q, idx, cnt, off, c.m, *g, out3),
        "divergence from F": lambda: _rate_f(x, u, idx, cnt, off, c.m, f32, out1),
        "divergence from vector": lambda: _rate_vector(u, idx, cnt, off, c.m, *g, out1),
    }
    st.mark_lists()  # (k0 of the state's lists, as the solvers that read it have)
    k0, slabs = st.nf.k0, slab_starts(st.grid)
    cases.update({
        "density, each pair once": lambda: density_once(x, idx, cnt, k0, slabs, c.inv_h, c.sig,
                                                        out1),
        "force from F, each pair once": lambda: force_f_once(x, q, idx, cnt, off, k0, slabs, c.m,
                                                             f32, out3),
        "divergence from F, each pair once": lambda: rate_f_once(x, u, idx, cnt, off, k0, slabs,
                                                                 c.m, f32, out1),
    })
    return [{"kind": "floor", "name": f"layout: {name}", "threads": threads, "n_fluid": n,
             "pairs": pairs, "ns_per_pair": fastest_call(call, repeats) / pairs * 1e9}
            for name, call in cases.items()]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    scene_options(ap)
    ap.add_argument("--repeats", type=int, default=15, help="calls per pass, the fastest kept (default 15)")
    ap.add_argument("--rounds", type=int, default=3,
                    help="rounds of every pass at every thread count in turn, the fastest kept (default 3)")
    ap.add_argument("--record", default="", help="also write the rows (JSON lines) here")
    a = ap.parse_args()
    threads = a.threads or [1]
    run = probe_state(a.scene, a.resolution)
    rows = fastest([r for _ in range(max(1, a.rounds)) for t in threads
                    for r in floors(run, t, a.repeats) + layouts(run, t, a.repeats)])
    for r in rows:
        r.update(scene=a.scene, resolution=a.resolution)
    print(markdown(rows))
    if a.record:
        from lpsph.studies.bench import write_rows

        write_rows(rows, a.record)


if __name__ == "__main__":
    main()
