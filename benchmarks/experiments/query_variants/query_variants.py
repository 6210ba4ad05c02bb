"""The fluid-fluid list query against the designs it was measured against and did not take.

    python benchmarks/experiments/query_variants/query_variants.py [--threads 1] [--record FILE] [--render RECORD]

On the state of ``--scene`` (default the 3D dam break, 110,592 fluid particles) after two
PCISPH steps from rest, the per-cell query of ``lpsph.core.neighbors`` (``query_sorted``:
one candidate buffer per cell of edge r = 2h, the 3^d cells around it, all squared distances
of a point first, then the compaction) and these alternatives, each checked to find the same
pairs:

* ``count only``: the library's loops without writing the lists (the distances and a count):
  what the candidate scan costs before any list is written;
* ``half stencil, slabs of S layers``: every pair inside a slab of S cell layers (across the
  slowest axis of the cell order) found once, from the cell earlier in the cell order, and
  written to both rows (the later one by a scatter); pairs across a slab's end found from
  both sides; each slab one parallel task that writes only its own rows. It gives the
  library's rows entry for entry (k0 too): the gain it is after is half the distances;
* ``cells of r/2``: a grid of half the edge, the 5^d cells around each cell (fewer
  candidates, 1 point per cell in 3D at h = dx, so a buffer per point);
* ``x windows``: every cell sorted by x inside, so each (y, z) row of 3 cells is sorted by
  x, and per point and row only the x window that the row's y and z gap leave (two binary
  searches per row): fewer candidates for more work per row.

A line per variant and thread count: the fastest of ``--repeats`` calls in each of
``--rounds`` rounds (every variant in turn in each round) [ms], its ratio to the library's
fastest at the same thread count, and whether the lists hold the same pairs (and, for the
half stencil, the same rows in the same order).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numba
import numpy as np
from numba import prange

from lpsph._jit import njit, pjit, set_threads
from lpsph.core import neighbors as nbm
from lpsph.pipeline.markdown import markdown_table

ROOT = Path(__file__).resolve().parents[3]
if str(ROOT) not in sys.path:  # the repository root, for benchmarks.harness
    sys.path.insert(0, str(ROOT))
from benchmarks.harness import fastest_call, scene_options  # noqa: E402


@njit(inline="always")
def _row(t_start, nx, ny, x, y, z, rs, re, nr):
    """Append cells x-1..x+1 (clipped) of the row (y, z) as one range to rs, re."""
    return nbm.append_row(t_start, (z * ny + y) * nx, max(x - 1, 0), min(x + 1, nx - 1), rs, re, nr)


@njit(inline="always")
def _fill(xs, rs, re, nr, bx, by, bz, bj):
    m = 0
    for q in range(nr):
        for j in range(rs[q], re[q]):
            bx[m] = xs[j, 0]
            by[m] = xs[j, 1]
            bz[m] = xs[j, 2]
            bj[m] = j
            m += 1
    return m


@pjit
def _half_slabs(xs, g_start, dims, slabs, r2, idx, cnt, k0):
    """Half-stencil query per slab of cell layers [slabs[s], slabs[s + 1]) (module
    docstring). Rows in ascending index order: a slab's first layer first gets its
    neighbours in the layer before (gathered), then the cells run in order, each point
    appending its neighbours j >= i inside the slab to its own row and itself to theirs,
    and those in the next slab's first layer to its own row only."""
    nx, ny, nz = dims[0], dims[1], dims[2]
    three = nz > 1
    lay = nx * ny if three else nx
    cap = idx.shape[1]
    for sl in prange(slabs.shape[0] - 1):
        l0 = slabs[sl]
        l1 = slabs[sl + 1]
        c0 = l0 * lay
        c1 = l1 * lay
        for i in range(g_start[c0], g_start[c1]):
            cnt[i] = 0
        rs = np.empty(6, np.int64)
        re = np.empty(6, np.int64)
        size = 1
        for c in range(c0, c1):  # the buffers: the largest candidate count of the slab
            if g_start[c + 1] == g_start[c]:
                continue
            m = 0
            cx, cy, cz = _cell_xyz(c, nx, ny)
            for z in range(max(cz - 1, 0), min(cz + 1, nz - 1) + 1):
                for y in range(max(cy - 1, 0), min(cy + 1, ny - 1) + 1):
                    base = (z * ny + y) * nx
                    m += g_start[base + min(cx + 1, nx - 1) + 1] - g_start[base + max(cx - 1, 0)]
            size = max(size, m)
        bx, by, bz, bj, dd = _buffers(size)
        if l0 > 0:  # the first layer's rows begin with the layer before
            for c in range(c0, c0 + lay):
                qs = g_start[c]
                qe = g_start[c + 1]
                if qs == qe:
                    continue
                cx, cy, cz = _cell_xyz(c, nx, ny)
                nr = 0
                if three:
                    for y in range(max(cy - 1, 0), min(cy + 1, ny - 1) + 1):
                        nr = _row(g_start, nx, ny, cx, y, cz - 1, rs, re, nr)
                else:
                    nr = _row(g_start, nx, ny, cx, cy - 1, cz, rs, re, nr)
                m = _fill(xs, rs, re, nr, bx, by, bz, bj)
                for i in range(qs, qe):
                    _distances(xs, i, bx, by, bz, m, dd)
                    k = 0
                    for a in range(m):
                        if dd[a] < r2:
                            if k < cap:
                                idx[i, k] = bj[a]
                            k += 1
                    cnt[i] = k
        for c in range(c0, c1):
            qs = g_start[c]
            qe = g_start[c + 1]
            if qs == qe:
                continue
            cx, cy, cz = _cell_xyz(c, nx, ny)
            layer = cz if three else cy
            rs[0] = qs  # the cell itself and the next one in x
            re[0] = g_start[c - cx + min(cx + 1, nx - 1) + 1]
            nr = 1
            if three and cy + 1 < ny:
                nr = _row(g_start, nx, ny, cx, cy + 1, cz, rs, re, nr)
            n_in = nr
            if (cz + 1 < nz) if three else (cy + 1 < ny):
                if three:
                    for y in range(max(cy - 1, 0), min(cy + 1, ny - 1) + 1):
                        nr = _row(g_start, nx, ny, cx, y, cz + 1, rs, re, nr)
                else:
                    nr = _row(g_start, nx, ny, cx, cy + 1, cz, rs, re, nr)
            m = 0
            m_scatter = 0
            for q in range(nr):
                for j in range(rs[q], re[q]):
                    bx[m] = xs[j, 0]
                    by[m] = xs[j, 1]
                    bz[m] = xs[j, 2]
                    bj[m] = j
                    m += 1
                if q < n_in or layer + 1 < l1:
                    m_scatter = m
            for i in range(qs, qe):
                x0 = xs[i, 0]
                x1 = xs[i, 1]
                x2 = xs[i, 2]
                a0 = i - qs
                for a in range(a0, m):
                    d0 = x0 - bx[a]
                    d1 = x1 - by[a]
                    d2 = x2 - bz[a]
                    dd[a] = d0 * d0 + d1 * d1 + d2 * d2
                k = cnt[i]
                k0[i] = k + 1
                if k < cap:
                    idx[i, k] = i
                k += 1
                for a in range(a0 + 1, m_scatter):
                    if dd[a] < r2:
                        j = bj[a]
                        if k < cap:
                            idx[i, k] = j
                        k += 1
                        kj = cnt[j]
                        if kj < cap:
                            idx[j, kj] = i
                        cnt[j] = kj + 1
                for a in range(m_scatter, m):
                    if dd[a] < r2:
                        if k < cap:
                            idx[i, k] = bj[a]
                        k += 1
                cnt[i] = k


@njit(inline="always")
def _cell_xyz(c, nx, ny):
    """The (x, y, z) cell coordinates of the flat cell index c of an nx x ny x nz grid."""
    return c % nx, (c // nx) % ny, c // (nx * ny)


@njit(inline="always")
def _distances(xs, i, bx, by, bz, m, dd):
    """dd[a] = |x_i - b_a|^2 for the first m buffer entries (the SIMD loop of every variant)."""
    x0 = xs[i, 0]
    x1 = xs[i, 1]
    x2 = xs[i, 2]
    for a in range(m):
        d0 = x0 - bx[a]
        d1 = x1 - by[a]
        d2 = x2 - bz[a]
        dd[a] = d0 * d0 + d1 * d1 + d2 * d2


@njit(inline="always")
def _buffers(size):
    """A chunk's candidate buffer of ``size`` entries: x, y, z, index, squared distance."""
    return np.empty(size), np.empty(size), np.empty(size), np.empty(size, np.int32), np.empty(size)


@njit(inline="always")
def _chunk_size(start, c0, c1, nx, ny, nz, reach):
    """The largest number of points in the (2 reach + 1)^d cells around any cell c0..c1-1 of a
    grid with cell starts ``start`` (at least 1): the size of a chunk's candidate buffer."""
    size = 1
    for c in range(c0, c1):
        cx, cy, cz = _cell_xyz(c, nx, ny)
        m = 0
        for z in range(max(cz - reach, 0), min(cz + reach, nz - 1) + 1):
            for y in range(max(cy - reach, 0), min(cy + reach, ny - 1) + 1):
                base = (z * ny + y) * nx
                m += start[base + min(cx + reach, nx - 1) + 1] - start[base + max(cx - reach, 0)]
        size = max(size, m)
    return size


@pjit
# the cell loop of _x_windows below at a reach of its own (the sizing is shared: _chunk_size); each
# keeps its loop inlined (query-variants-2026-12-22-ec1dbb4.jsonl)
def _fine_cells(xs, q_start, dims, chunks, reach, r2, idx, cnt, count_only):
    """The library's per-cell query on a grid whose cells have edge r / reach: the
    (2 reach + 1)^d cells around each cell (reach 1: the library's loops; ``count_only``:
    the distances and the count, no list written)."""
    nx, ny, nz = dims[0], dims[1], dims[2]
    cap = idx.shape[1]
    nmax = (2 * reach + 1) ** 2
    for ch in prange(chunks.shape[0] - 1):
        rs = np.empty(nmax, np.int64)
        re = np.empty(nmax, np.int64)
        size = _chunk_size(q_start, chunks[ch], chunks[ch + 1], nx, ny, nz, reach)
        bx, by, bz, bj, dd = _buffers(size)
        for c in range(chunks[ch], chunks[ch + 1]):
            qs = q_start[c]
            qe = q_start[c + 1]
            if qs == qe:
                continue
            cx, cy, cz = _cell_xyz(c, nx, ny)
            nr = 0
            for z in range(max(cz - reach, 0), min(cz + reach, nz - 1) + 1):
                for y in range(max(cy - reach, 0), min(cy + reach, ny - 1) + 1):
                    base = (z * ny + y) * nx
                    s = q_start[base + max(cx - reach, 0)]
                    e = q_start[base + min(cx + reach, nx - 1) + 1]
                    if e > s:
                        rs[nr] = s
                        re[nr] = e
                        nr += 1
            m = _fill(xs, rs, re, nr, bx, by, bz, bj)
            for i in range(qs, qe):
                _distances(xs, i, bx, by, bz, m, dd)
                k = 0
                if count_only:
                    for a in range(m):
                        k += dd[a] < r2
                else:
                    for a in range(m):
                        if dd[a] < r2:
                            if k < cap:
                                idx[i, k] = bj[a]
                            k += 1
                cnt[i] = k


@njit
def _sort_cells_by_x(x, start, order):
    """Insertion sort of each cell's entries of ``order`` by x (cells hold a few points)."""
    for c in range(start.shape[0] - 1):
        for a in range(start[c] + 1, start[c + 1]):
            o = order[a]
            v = x[o, 0]
            b = a - 1
            while b >= start[c] and x[order[b], 0] > v:
                order[b + 1] = order[b]
                b -= 1
            order[b + 1] = o


@njit(inline="always")
def _lower(bx, lo, hi, v):
    """The first index in [lo, hi) with bx >= v (bx sorted there)."""
    while lo < hi:
        mid = (lo + hi) >> 1
        if bx[mid] < v:
            lo = mid + 1
        else:
            hi = mid
    return lo


@pjit
def _x_windows(xs, g_start, dims, lo_cell, cell, chunks, r2, idx, cnt):
    """Per cell the library's candidate buffer (cells sorted by x inside, ``_sort_cells_by_x``,
    so each row of 3 cells is sorted by x); per point and row only the entries within
    sqrt(r^2 - gy^2 - gz^2) of the point in x, gy and gz the gaps between the point and the
    row's cells in y and z."""
    nx, ny, nz = dims[0], dims[1], dims[2]
    cap = idx.shape[1]
    for ch in prange(chunks.shape[0] - 1):
        rs = np.empty(9, np.int64)
        re = np.empty(9, np.int64)
        rb = np.empty(10, np.int64)
        ylo = np.empty(9)
        yhi = np.empty(9)
        zlo = np.empty(9)
        zhi = np.empty(9)
        size = _chunk_size(g_start, chunks[ch], chunks[ch + 1], nx, ny, nz, 1)
        bx, by, bz, bj, dd = _buffers(size)
        for c in range(chunks[ch], chunks[ch + 1]):
            qs = g_start[c]
            qe = g_start[c + 1]
            if qs == qe:
                continue
            cx, cy, cz = _cell_xyz(c, nx, ny)
            nr = 0
            m = 0
            for z in range(max(cz - 1, 0), min(cz + 1, nz - 1) + 1):
                for y in range(max(cy - 1, 0), min(cy + 1, ny - 1) + 1):
                    base = (z * ny + y) * nx
                    s = g_start[base + max(cx - 1, 0)]
                    e = g_start[base + min(cx + 1, nx - 1) + 1]
                    if e > s:
                        rb[nr] = m
                        ylo[nr] = (y + lo_cell[1]) * cell if y != cy else -np.inf
                        yhi[nr] = (y + 1 + lo_cell[1]) * cell if y != cy else np.inf
                        zlo[nr] = (z + lo_cell[2]) * cell if z != cz else -np.inf
                        zhi[nr] = (z + 1 + lo_cell[2]) * cell if z != cz else np.inf
                        rs[0] = s
                        re[0] = e
                        m += _fill(xs, rs, re, 1, bx[m:], by[m:], bz[m:], bj[m:])
                        nr += 1
            rb[nr] = m
            for i in range(qs, qe):
                x0 = xs[i, 0]
                x1 = xs[i, 1]
                x2 = xs[i, 2]
                k = 0
                for q in range(nr):
                    gy = max(ylo[q] - x1, x1 - yhi[q], 0.0)
                    gz = max(zlo[q] - x2, x2 - zhi[q], 0.0)
                    w2 = r2 - gy * gy - gz * gz
                    if w2 <= 0.0:
                        continue
                    w = np.sqrt(w2)
                    a0 = _lower(bx, rb[q], rb[q + 1], x0 - w)
                    a1 = _lower(bx, a0, rb[q + 1], x0 + w)
                    for a in range(a0, a1):
                        d0 = x0 - bx[a]
                        d1 = x1 - by[a]
                        d2 = x2 - bz[a]
                        dd[a] = d0 * d0 + d1 * d1 + d2 * d2
                    for a in range(a0, a1):
                        if dd[a] < r2:
                            if k < cap:
                                idx[i, k] = bj[a]
                            k += 1
                cnt[i] = k


def layer_slabs(dims, thickness: int) -> np.ndarray:
    """Slab boundaries [layers] across the slowest axis of the cell order (z in 3D, y in 2D)."""
    nl = int(dims[2] if dims[2] > 1 else dims[1])
    return np.unique(np.r_[np.arange(0, nl, max(1, thickness)), nl]).astype(np.int64)


def pair_set(order: np.ndarray, idx: np.ndarray, cnt: np.ndarray) -> np.ndarray:
    """The pairs (original index of i, of j) of rows idx[i, :cnt[i]] of points sorted by
    ``order``, as sorted int64 keys."""
    n = cnt.shape[0]
    i = np.repeat(np.arange(n), cnt)
    live = np.arange(idx.shape[1])[None, :] < cnt[:, None]
    j = idx[live]
    return np.sort(order[i].astype(np.int64) * n + order[j])


def variants(x: np.ndarray, radius: float, capacity: int):
    """(name, setup) of every variant on points x (n, 3): setup() returns (call, check),
    call() runs the variant once, check() says whether its last lists hold the library's
    pairs ("same rows" when also entry for entry in the library's order)."""
    g = nbm.build_grid(x, radius)
    xs = np.ascontiguousarray(x[g.order])
    ref = nbm.query_sorted(xs, g, xs, g, radius, capacity=capacity, mark_self=True)
    ref_pairs = pair_set(g.order, ref.idx, ref.cnt)
    n, cap = x.shape[0], ref.capacity
    r2 = radius * radius

    def rows():
        return np.full((n, cap), -1, np.int32), np.zeros(n, np.int32), np.zeros(n, np.int32)

    def library():
        out = nbm.query_sorted(xs, g, xs, g, radius, capacity=cap)
        return (lambda: nbm.query_sorted(xs, g, xs, g, radius, capacity=cap, out=out),
                lambda: "same rows")

    def count_only():
        idx, cnt, _ = rows()
        ch = nbm._chunks(g.cell_start)
        return (lambda: _fine_cells(xs, g.cell_start, g.dims, ch, 1, r2, idx, cnt, True),
                lambda: "same count" if cnt.sum() == ref.cnt.sum() else "DIFFERENT")

    def half(thickness):
        def setup():
            idx, cnt, k0 = rows()
            slabs = layer_slabs(g.dims, thickness)

            def check():
                same = (np.array_equal(cnt, ref.cnt) and np.array_equal(k0, ref.k0)
                        and all(np.array_equal(idx[i, :cnt[i]], ref.idx[i, :cnt[i]])
                                for i in range(n)))
                return "same rows" if same else "DIFFERENT"
            return (lambda: _half_slabs(xs, g.cell_start, g.dims, slabs, r2, idx, cnt, k0),
                    check)
        return setup

    def fine():
        gf = nbm.build_grid(x, radius / 2.0)
        xf = np.ascontiguousarray(x[gf.order])
        idx, cnt, _ = rows()
        ch = nbm._chunks(gf.cell_start)
        return (lambda: _fine_cells(xf, gf.cell_start, gf.dims, ch, 2, r2, idx, cnt, False),
                lambda: "same pairs" if np.array_equal(pair_set(gf.order, idx, cnt), ref_pairs)
                else "DIFFERENT")

    def windows():
        order = g.order.copy()
        _sort_cells_by_x(x, g.cell_start, order)
        xw = np.ascontiguousarray(x[order])
        idx, cnt, _ = rows()
        ch = nbm._chunks(g.cell_start)
        return (lambda: _x_windows(xw, g.cell_start, g.dims, g.lo_cell, g.cell, ch, r2, idx, cnt),
                lambda: "same pairs" if np.array_equal(pair_set(order, idx, cnt), ref_pairs)
                else "DIFFERENT")

    return [("library per-cell query", library), ("count only", count_only),
            ("half stencil, slabs of 2 layers", half(2)),
            ("half stencil, slabs of 4 layers", half(4)),
            ("half stencil, one slab (serial)", half(1 << 30)),
            ("cells of r/2", fine), ("x windows", windows)], int(ref.cnt.sum())


def _state(scene: str, resolution: str):
    from lpsph.inputs.config import resolve
    from lpsph.run.loop import StepLoop, setup

    run = setup(resolve(scene, {"solver": "pcisph", "resolution": resolution}))
    loop = StepLoop(run)
    for _ in range(2):
        loop.advance()
    return run.state


def measure(x, radius, capacity, threads, repeats, rounds) -> list[dict]:
    cases, pairs = variants(x, radius, capacity)
    made = [(name, setup()) for name, setup in cases]
    best: dict = {}
    for _ in range(max(1, rounds)):  # every variant in turn, each round: noise spreads evenly
        for t in threads:
            set_threads(t)
            for name, (call, _) in made:
                s = fastest_call(call, repeats)
                best[(name, t)] = min(best.get((name, t), s), s)
    rows = []
    for name, (call, check) in made:
        call()
        verdict = check()
        for t in threads:
            s = best[(name, t)]
            rows.append({"kind": "query", "name": name, "threads": t, "n_fluid": x.shape[0],
                         "pairs": pairs, "ms": 1e3 * s,
                         "ratio_to_library": s / best[(made[0][0], t)],
                         "lists": verdict})
    return rows


def markdown(rows: list[dict]) -> str:
    return "\n".join(markdown_table(
        [[r["name"], r["threads"], f"{r['ms']:.1f}", f"{r['ratio_to_library']:.2f}", r["lists"]]
         for r in rows], ["variant", "threads", "ms", "/ library", "lists"]))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    scene_options(ap)
    ap.add_argument("--repeats", type=int, default=9,
                    help="calls per variant and round, the fastest kept (default 9)")
    ap.add_argument("--rounds", type=int, default=3,
                    help="rounds of every variant at every thread count (default 3)")
    ap.add_argument("--record", default="", help="also write the rows (JSON lines) here")
    ap.add_argument("--render", default="", metavar="RECORD",
                    help="print the table of a record written by --record, measure nothing")
    a = ap.parse_args()
    if a.render:
        with open(a.render) as fh:
            print(markdown([json.loads(ln) for ln in fh if ln.strip() and
                            json.loads(ln).get("kind") == "query"]))
        return 0
    threads = a.threads or [1]
    if max(threads) > numba.config.NUMBA_NUM_THREADS:
        print(f"Error: {max(threads)} threads asked, NUMBA_NUM_THREADS is "
              f"{numba.config.NUMBA_NUM_THREADS}", file=sys.stderr)
        return 2
    st = _state(a.scene, a.resolution)
    r = st.fluid.support
    rows = measure(np.ascontiguousarray(st.x), r, st.nf.capacity, threads, a.repeats, a.rounds)
    for row in rows:
        row.update(scene=a.scene, resolution=a.resolution)
    print(markdown(rows))
    if a.record:
        from lpsph.studies.bench import write_rows

        write_rows(rows, a.record)
    return 0


if __name__ == "__main__":
    sys.exit(main())
