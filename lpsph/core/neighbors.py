"""Uniform-grid neighbour search (numba), 2D and 3D from one code path.

Positions are stored with three components; 2D problems keep z = 0 and the grid has a
single cell layer in z, so the same loops serve both dimensions.

* ``build_grid`` bins the points of a target set into cells of edge ``cell_size`` (at least
  the search radius) with a counting sort and returns the permutation that sorts them by
  cell (x fastest, then y, then z: a row-major space-filling order). The caller reorders its
  arrays with that permutation so every cell is a contiguous index range, and the three
  cells of a row in x form one contiguous range too (9 ranges per query in 3D, 3 in 2D).
* ``query`` finds, for every query point, the target points closer than ``radius``. The lists
  are fixed-capacity rows (``idx[i, :cnt[i]]``, a CSR layout with a fixed stride): one scan of
  the candidates fills them; if a row overflows, the capacity is doubled and the query
  repeated, up to ``MAX_CAPACITY`` (beyond that a clear error, never silent truncation).
* The grid covers the bounding box of the target points. If that box would need more than
  ``max(4 n, 2^16)`` cells (a huge domain with few particles), the cell edge is enlarged
  until it does not: the search stays correct (more candidates per cell) and memory bounded.

Every loop is gather-style: iteration i writes only row i, so 1 and N threads give
identical lists in identical order.

``Grid``, ``Neighbors`` and ``CSRNeighbors`` are named tuples: the kernels take them whole
(``lpsph.core.bundles`` says why and how).
"""

from typing import NamedTuple

import numpy as np
from numba import prange

from lpsph import LpsphError
from lpsph._jit import njit, pjit

MAX_CAPACITY = 4096


class Grid(NamedTuple):
    """Cells are boxes of a global lattice: particle x lies in global cell floor(x / cell);
    this grid covers global cells lo_cell .. lo_cell + dims - 1 (local index = global - lo_cell).
    Two grids with the same ``cell`` therefore align exactly (the same floating-point formula
    bins both), which the per-cell query between the fluid and the wall grid relies on."""

    lo_cell: np.ndarray  # (3,) int64 global index of the first cell
    cell: float  # cell edge [m]
    inv_cell: float  # 1 / cell [1/m], the factor every kernel bins with
    dims: np.ndarray  # (3,) int64 number of cells per axis
    cell_start: np.ndarray  # (ncells + 1,) int64 start of each cell in the sorted order
    order: np.ndarray  # (n,) int64 permutation: sorted[k] = original[order[k]]

    @property
    def n_cells(self) -> int:
        return int(self.dims.prod())

    @property
    def origin(self) -> np.ndarray:
        """Lower corner of the first cell [m]."""
        return self.lo_cell * self.cell


class Neighbors(NamedTuple):
    """Fixed-stride rows: the neighbours of query point i are ``idx[i, :cnt[i]]`` (the
    fluid-fluid lists of the kernels), in ascending index order (``query_sorted``).

    ``k0`` serves the passes that visit each pair once: for the lists of a point set against
    itself (``query_sorted`` with the same points and grid), row i's entries from ``k0[i]`` on
    are its neighbours j > i (i itself is entry k0[i] - 1); other lists leave it 0."""

    idx: np.ndarray  # (n, capacity) int32 neighbour indices into the target set
    cnt: np.ndarray  # (n,) int32 number of neighbours of each query point
    k0: np.ndarray  # (n,) int32 first entry j > i of row i (lists of a set against itself)

    @property
    def capacity(self) -> int:
        return self.idx.shape[1]

    def pairs(self) -> int:
        return int(self.cnt.sum())


class CSRNeighbors(NamedTuple):
    """Compressed rows: the neighbours of query point i are ``idx[start[i]:start[i] + cnt[i]]``.
    Used for the fluid-wall lists, where most fluid particles have no wall neighbour, so fixed
    rows would waste memory (measured: 128 B per fluid particle at capacity 32)."""

    start: np.ndarray  # (n,) int64
    idx: np.ndarray  # (>= nnz,) int32
    cnt: np.ndarray  # (n,) int32

    def pairs(self) -> int:
        return int(self.cnt.sum())


@pjit
def _cell_keys(x, lo_cell, inv_cell, dims, keys):
    nx, ny, nz = dims[0], dims[1], dims[2]
    for i in prange(x.shape[0]):
        cx = int(np.floor(x[i, 0] * inv_cell)) - lo_cell[0]
        cy = int(np.floor(x[i, 1] * inv_cell)) - lo_cell[1]
        cz = int(np.floor(x[i, 2] * inv_cell)) - lo_cell[2]
        cx = min(max(cx, 0), nx - 1)
        cy = min(max(cy, 0), ny - 1)
        cz = min(max(cz, 0), nz - 1)
        keys[i] = (cz * ny + cy) * nx + cx


@njit
def _counting_sort(keys, ncells, start, order):
    """Stable counting sort of cell keys: fills order (n,) and start (ncells + 1,)."""
    n = keys.shape[0]
    for c in range(ncells + 1):
        start[c] = 0
    for i in range(n):
        start[keys[i] + 1] += 1
    for c in range(ncells):
        start[c + 1] += start[c]
    for i in range(n):  # start[k] walks through cell k; afterwards it is cell k's end
        k = keys[i]
        order[start[k]] = i
        start[k] += 1
    for c in range(ncells, 0, -1):  # shift the ends back into starts
        start[c] = start[c - 1]
    start[0] = 0


@pjit
def _bounds(x):
    """Per-axis min and max of x (n, 3), in parallel chunks (deterministic: min/max exact)."""
    n = x.shape[0]
    nch = 64
    lo = np.empty((nch, 3))
    hi = np.empty((nch, 3))
    for c in prange(nch):
        a = c * n // nch
        b = (c + 1) * n // nch
        for k in range(3):
            lo[c, k] = np.inf
            hi[c, k] = -np.inf
        for i in range(a, b):
            for k in range(3):
                v = x[i, k]
                if v < lo[c, k]:
                    lo[c, k] = v
                if v > hi[c, k]:
                    hi[c, k] = v
    out_lo = np.empty(3)
    out_hi = np.empty(3)
    for k in range(3):
        out_lo[k] = lo[:, k].min()
        out_hi[k] = hi[:, k].max()
    return out_lo, out_hi


class GridWork:
    """Reusable buffers for ``build_grid`` (no allocation per step once sizes settle)."""

    def __init__(self):
        self.keys = np.empty(0, np.int64)
        self.order = np.empty(0, np.int64)
        self.start = np.empty(0, np.int64)

    def get(self, n: int, ncells: int):
        if self.keys.shape[0] < n:
            self.keys = np.empty(int(n * 1.1) + 16, np.int64)
            self.order = np.empty(int(n * 1.1) + 16, np.int64)
        if self.start.shape[0] < ncells + 1:
            self.start = np.empty(int(ncells * 1.2) + 16, np.int64)
        return self.keys[:n], self.order[:n], self.start[: ncells + 1]


def build_grid(x: np.ndarray, cell_size: float, max_cells: int | None = None,
               work: GridWork | None = None) -> Grid:
    """Bin points x (n, 3) [m] into a uniform grid of edge >= cell_size [m].

    With ``work`` the returned grid's arrays are views of its buffers, valid until the next
    call with the same ``work``."""
    n = x.shape[0]
    if not cell_size > 0:
        raise LpsphError(f"grid cell size must be positive, got {cell_size}")
    # the cell edge equals the search radius: rounding in floor(x / cell) could only separate
    # two points by two cells within a few ulps of the radius, where the kernel is zero
    cell = float(cell_size)
    if n == 0:
        return Grid(np.zeros(3, np.int64), cell, 1.0 / cell, np.ones(3, np.int64),
                    np.zeros(2, np.int64), np.zeros(0, np.int64))
    lo, hi = _bounds(x)
    if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
        raise LpsphError("non-finite particle position in neighbour search")
    limit = max(4 * n, 1 << 16) if max_cells is None else max_cells
    while True:
        inv = 1.0 / cell
        lo_cell = np.floor(lo * inv).astype(np.int64)
        dims = np.floor(hi * inv).astype(np.int64) - lo_cell + 1
        if dims.prod() <= limit:
            break
        cell *= 1.5
    ncells = int(dims.prod())
    if work is None:
        keys, order, start = np.empty(n, np.int64), np.empty(n, np.int64), np.empty(ncells + 1, np.int64)
    else:
        keys, order, start = work.get(n, ncells)
    _cell_keys(x, lo_cell, 1.0 / cell, dims, keys)
    _counting_sort(keys, ncells, start, order)
    return Grid(lo_cell, cell, 1.0 / cell, dims, start, order)


@njit(inline="always")
def append_row(t_start, base, xlo, xhi, rs, re, nr):
    """Append cells xlo..xhi of the row whose first cell is ``base`` (cell starts
    ``t_start``) as one index range [rs[nr], re[nr]) if it holds any point; returns the new
    number of ranges."""
    s = t_start[base + xlo]
    e = t_start[base + xhi + 1]
    if e > s:
        rs[nr] = s
        re[nr] = e
        nr += 1
    return nr


@njit(inline="always")
def _cell_ranges(cx, cy, cz, t_start, tdims, rs, re):
    """The target points of the 3^d cells around target cell (cx, cy, cz) of the target grid
    (cell starts ``t_start``, cells per axis ``tdims``) as index ranges [rs[q], re[q]), one per
    (z, y) row of up to 3 x-contiguous cells, empty rows left out, in (z, y) order; rs and re
    hold 9. Returns the number of ranges."""
    tnx, tny, tnz = tdims[0], tdims[1], tdims[2]
    xlo = max(cx - 1, 0)
    xhi = min(cx + 1, tnx - 1)
    nr = 0
    if xlo > xhi:
        return nr
    for z in range(max(cz - 1, 0), min(cz + 1, tnz - 1) + 1):
        for y in range(max(cy - 1, 0), min(cy + 1, tny - 1) + 1):
            nr = append_row(t_start, (z * tny + y) * tnx, xlo, xhi, rs, re, nr)
    return nr


@njit(inline="always")
def candidate_count(rs, re, nr):
    """The number of target points in the first nr ranges of ``_cell_ranges``."""
    m = 0
    for q in range(nr):
        m += re[q] - rs[q]
    return m


@njit(inline="always")
def _gather(xt, rs, re, nr, bx, by, bz, bj):
    """Copy the target points of the first nr ranges of ``_cell_ranges`` into the buffers bx,
    by, bz (coordinates) and bj (indices), which hold at least ``candidate_count(rs, re, nr)``.
    Returns the count."""
    m = 0
    for q in range(nr):
        for j in range(rs[q], re[q]):
            bx[m] = xt[j, 0]
            by[m] = xt[j, 1]
            bz[m] = xt[j, 2]
            bj[m] = j
            m += 1
    return m


@njit(inline="always")
def squared_distances(xi0, xi1, xi2, m, bx, by, bz, dd):
    for a in range(m):  # all squared distances first: a loop the compiler vectorises
        d0 = xi0 - bx[a]
        d1 = xi1 - by[a]
        d2 = xi2 - bz[a]
        dd[a] = d0 * d0 + d1 * d1 + d2 * d2


@njit(inline="always")
def _position(rs, re, nr, j):
    """The position of target point j in the candidate buffer of the ranges (``_gather``),
    -1 if no range holds it."""
    p = 0
    for q in range(nr):
        if rs[q] <= j < re[q]:
            return p + j - rs[q]
        p += re[q] - rs[q]
    return -1


# one loop nest on purpose: the neighbour search's hot loop keeps its candidate buffer in registers and cache
@pjit
def _query_cells(xq, gq, chunks, xt, gt, off, r2, rows, k0):  # noqa: C901
    """Per query cell: copy the candidates of its 3^d neighbour cells once into a contiguous
    buffer (structure of arrays), then test every query point of the cell against it: all
    squared distances first (a SIMD loop), then the compaction (about 1.25x faster than the
    fused test, 1 thread, 48^3 lattice, h = dx). Each chunk sizes its buffers once, to its
    largest candidate count (``_cell_ranges``, ``candidate_count``), so the gather never
    reallocates; the helpers are inlined into the loop. Fills the fixed-stride ``rows``
    (``Neighbors``: ``idx[i, :cnt[i]]``).

    ``xq`` is sorted by the query grid ``gq``, ``xt`` by the target grid ``gt``; query cell
    (cx, cy, cz) is target cell (cx, cy, cz) + off. ``chunks`` splits the query cells into
    runs holding about equal numbers of query points (load balance for prange). Candidates
    come in the same (z, y, x) order as in ``_query_csr``, so both give identical lists, in
    ascending index order (the cells' order). ``k0`` None, or (xq is xt with the same grid)
    ``rows.k0``, into which each row's count of entries j <= i goes (``Neighbors``): a kernel
    of its own (numba prunes the ``k0 is None`` lines by the argument's type): the count
    costs the list build about 2 % (110k 3D dam break, 1 thread), which solvers that do not
    read k0 do not pay.
    """
    q_start, qnx, qny = gq.cell_start, gq.dims[0], gq.dims[1]
    t_start, tdims = gt.cell_start, gt.dims
    idx, cnt = rows.idx, rows.cnt  # bound to names: a write through a tuple in prange is lost
    cap = idx.shape[1]
    for ch in prange(chunks.shape[0] - 1):
        rs = np.empty(9, np.int64)
        re = np.empty(9, np.int64)
        size = 1  # the chunk's largest candidate count: buffers that never grow
        for c in range(chunks[ch], chunks[ch + 1]):
            if q_start[c + 1] > q_start[c]:
                nr = _cell_ranges(c % qnx + off[0], (c // qnx) % qny + off[1],
                                  c // (qnx * qny) + off[2], t_start, tdims, rs, re)
                size = max(size, candidate_count(rs, re, nr))
        bx = np.empty(size)
        by = np.empty(size)
        bz = np.empty(size)
        bj = np.empty(size, np.int32)
        dd = np.empty(size)
        for c in range(chunks[ch], chunks[ch + 1]):
            qs = q_start[c]
            qe = q_start[c + 1]
            if qs == qe:
                continue
            nr = _cell_ranges(c % qnx + off[0], (c // qnx) % qny + off[1],
                              c // (qnx * qny) + off[2], t_start, tdims, rs, re)
            m = _gather(xt, rs, re, nr, bx, by, bz, bj)
            first = 0
            if k0 is not None:
                first = _position(rs, re, nr, qs)  # the buffer entry of point qs itself
            for i in range(qs, qe):
                squared_distances(xq[i, 0], xq[i, 1], xq[i, 2], m, bx, by, bz, dd)
                last = first + (i - qs)  # the entry of point i itself
                k = 0
                low = 0
                for a in range(m):
                    if dd[a] < r2:
                        if k < cap:
                            idx[i, k] = bj[a]
                        k += 1
                        if k0 is not None:
                            low += a <= last
                cnt[i] = k
                if k0 is not None:
                    k0[i] = low


@pjit
def _query_csr(xq, xt, grid, r2, rows, fill, cap):
    """Per query point (any order, any position): scan the 3 x-contiguous cell rows of each
    (y, z) neighbour row of the target grid ``grid`` (``xt`` sorted by it). Writes
    ``rows.idx[rows.start[i] + k]`` for k < cap and counts all in ``rows.cnt``: compressed
    rows (a count pass with fill False, the caller's prefix sum into start, a fill pass; cap
    unlimited) or fixed rows (start[i] = i cap, idx = the fixed rows raveled). Measured
    faster than the per-cell search for fluid-wall lists, where most cells have no candidate
    (3D block of 103,823: 0.13 against 0.28 us per particle for both passes, 1 thread)."""
    cell_start, lo_cell, inv_cell = grid.cell_start, grid.lo_cell, grid.inv_cell
    nx, ny, nz = grid.dims[0], grid.dims[1], grid.dims[2]
    start, flat, cnt = rows.start, rows.idx, rows.cnt  # (written in prange: bundles.py)
    for i in prange(xq.shape[0]):
        xi0 = xq[i, 0]
        xi1 = xq[i, 1]
        xi2 = xq[i, 2]
        cx = int(np.floor(xi0 * inv_cell)) - lo_cell[0]
        cy = int(np.floor(xi1 * inv_cell)) - lo_cell[1]
        cz = int(np.floor(xi2 * inv_cell)) - lo_cell[2]
        xlo = max(cx - 1, 0)
        xhi = min(cx + 1, nx - 1)
        c = 0
        s0 = start[i]
        if xlo <= xhi:
            for z in range(max(cz - 1, 0), min(cz + 1, nz - 1) + 1):
                for y in range(max(cy - 1, 0), min(cy + 1, ny - 1) + 1):
                    base = (z * ny + y) * nx
                    for j in range(cell_start[base + xlo], cell_start[base + xhi + 1]):
                        d0 = xi0 - xt[j, 0]
                        d1 = xi1 - xt[j, 1]
                        d2 = xi2 - xt[j, 2]
                        if d0 * d0 + d1 * d1 + d2 * d2 < r2:
                            if fill and c < cap:
                                flat[s0 + c] = j
                            c += 1
        cnt[i] = c


@pjit
def _query_cells_csr(xq, gq, chunks, xt, gt, off, r2, rows, fill):
    """``_query_csr`` per query cell, for query points sorted by their own grid ``gq`` on the
    lattice of the target grid ``gt`` (query cell (cx, cy, cz) is target cell (cx, cy, cz) +
    off): the target ranges of the 3^d cells around a query cell are looked up once for all
    its points, and a cell with no target around it is passed over. The fluid-wall lists,
    where most fluid cells have no wall near: 2.6 against 7.4 ms for both passes (3D dam
    break, 110,592 fluid particles, 1 thread). Candidates come in the same (z, y, x) order
    as in ``_query_csr``, so both give identical rows; ``rows``, ``fill`` as there (cap
    unlimited)."""
    q_start, qnx, qny = gq.cell_start, gq.dims[0], gq.dims[1]
    t_start, tdims = gt.cell_start, gt.dims
    start, flat, cnt = rows.start, rows.idx, rows.cnt  # (written in prange: bundles.py)
    for ch in prange(chunks.shape[0] - 1):
        rs = np.empty(9, np.int64)
        re = np.empty(9, np.int64)
        for c in range(chunks[ch], chunks[ch + 1]):
            qs = q_start[c]
            qe = q_start[c + 1]
            if qs == qe:
                continue
            nr = _cell_ranges(c % qnx + off[0], (c // qnx) % qny + off[1],
                              c // (qnx * qny) + off[2], t_start, tdims, rs, re)
            for i in range(qs, qe):
                xi0 = xq[i, 0]
                xi1 = xq[i, 1]
                xi2 = xq[i, 2]
                k = 0
                s0 = start[i]
                for q in range(nr):
                    for j in range(rs[q], re[q]):
                        d0 = xi0 - xt[j, 0]
                        d1 = xi1 - xt[j, 1]
                        d2 = xi2 - xt[j, 2]
                        if d0 * d0 + d1 * d1 + d2 * d2 < r2:
                            if fill:
                                flat[s0 + k] = j
                            k += 1
                cnt[i] = k


@njit
def _max(a):
    m = 0
    for i in range(a.shape[0]):
        if a[i] > m:
            m = a[i]
    return m


CHUNK_POINTS = 512  # query points per prange chunk of the per-cell query


def cell_chunks(cell_start: np.ndarray) -> np.ndarray:
    n = int(cell_start[-1])
    ncell = cell_start.shape[0] - 1
    k = max(1, -(-n // CHUNK_POINTS))
    first = np.searchsorted(cell_start, np.arange(k) * CHUNK_POINTS, side="right") - 1
    return np.unique(np.concatenate([np.maximum(first, 0), [ncell]])).astype(np.int64)


def _rows(n: int, capacity: int, out: Neighbors | None) -> Neighbors:
    if out is not None and out.idx.shape[0] == n:
        return out
    cap = max(capacity, out.capacity if out is not None else 0)
    return Neighbors(np.empty((n, cap), np.int32), np.zeros(n, np.int32), np.zeros(n, np.int32))


def _regrow(nb: Neighbors, n: int) -> Neighbors | None:
    need = int(_max(nb.cnt))
    if need <= nb.capacity:
        return None
    cap = -(-int(need * 1.25) // 8) * 8  # 25 % slack, multiple of 8
    if need > MAX_CAPACITY:
        raise LpsphError(
            f"neighbour count {need} exceeds the list capacity limit {MAX_CAPACITY}: "
            "particles are collapsing onto each other (the run is unstable)")
    return Neighbors(np.empty((n, min(cap, MAX_CAPACITY)), np.int32), nb.cnt, nb.k0)


def csr_view(nb: Neighbors) -> CSRNeighbors:
    """Fixed rows seen as compressed rows (row i starts at i * capacity), for a CSR kernel."""
    n = nb.cnt.shape[0]
    return CSRNeighbors(np.arange(n, dtype=np.int64) * nb.capacity, nb.idx.reshape(-1), nb.cnt)


def fixed_rows_search(n: int, n_targets: int, radius: float, cell: float, capacity: int,
                      out: Neighbors | None, fill, zero_k0: bool) -> Neighbors:
    """Fixed rows of at least ``capacity`` for n query points (``out`` reused when it has n
    rows), filled by ``fill(rows)`` and regrown until none overflows; empty without points,
    k0 zeroed first if ``zero_k0``; radius [m] <= cell [m]. Every fixed-row search uses it."""
    if radius > cell:
        raise LpsphError(f"search radius {radius} exceeds grid cell {cell}")
    nb = _rows(n, capacity, out)
    if n == 0 or n_targets == 0:
        nb.cnt[:] = 0
        nb.k0[:] = 0
        return nb
    if zero_k0:
        nb.k0[:] = 0
    while True:
        fill(nb)
        bigger = _regrow(nb, n)
        if bigger is None:
            return nb
        nb = bigger


def query(xq: np.ndarray, xt_sorted: np.ndarray, grid: Grid, radius: float,
          capacity: int = 32, out: Neighbors | None = None) -> Neighbors:
    """Target points (already sorted by ``grid``) within ``radius`` [m] of each query point
    (any order, any position). Per-point scan; ``query_sorted`` is faster when the query
    points are sorted by a grid aligned with ``grid``.

    ``radius`` must not exceed ``grid.cell``. ``out`` is reused when its shape fits (no
    allocation in the time loop); rows regrow on overflow.
    """
    r2 = float(radius) ** 2
    return fixed_rows_search(xq.shape[0], xt_sorted.shape[0], radius, grid.cell, capacity, out,
                             lambda nb: _query_csr(xq, xt_sorted, grid, r2, csr_view(nb), True,
                                                   nb.capacity), zero_k0=True)


def query_sorted(xq_sorted: np.ndarray, gq: Grid, xt_sorted: np.ndarray, gt: Grid,
                 radius: float, capacity: int = 32, out: Neighbors | None = None,
                 mark_self: bool = False) -> Neighbors:
    """Like ``query`` for query points sorted by their own grid ``gq``: the per-cell
    candidate-buffer search (about 2x faster than the per-point scan in 3D). Falls back to
    ``query`` when the two grids' cells differ (one was enlarged for a huge domain).
    ``mark_self``: the lists of a set against itself (the same arrays and grid), with each
    row's first entry j > i in ``k0`` (``Neighbors``); otherwise k0 is 0."""
    same = xq_sorted is xt_sorted and gq is gt
    if mark_self and not same:
        raise LpsphError("mark_self needs the lists of a point set against itself")
    if gq.cell != gt.cell:
        return query(xq_sorted, xt_sorted, gt, radius, capacity, out)
    r2 = float(radius) ** 2
    off = (gq.lo_cell - gt.lo_cell).astype(np.int64)
    chunks = cell_chunks(gq.cell_start) if xq_sorted.shape[0] and xt_sorted.shape[0] else None
    return fixed_rows_search(xq_sorted.shape[0], xt_sorted.shape[0], radius, gt.cell, capacity,
                             out, lambda nb: _query_cells(xq_sorted, gq, chunks, xt_sorted, gt,
                                                          off, r2, nb, nb.k0 if mark_self else None),
                             zero_k0=not mark_self)


def csr_rows(n: int, n_targets: int, radius: float, cell: float,
             out: CSRNeighbors | None = None) -> CSRNeighbors:
    """The compressed rows a CSR search of n query points fills (``out`` when it has n rows,
    else new ones; all empty without query or target points); radius [m] <= cell [m]."""
    if radius > cell:
        raise LpsphError(f"search radius {radius} exceeds grid cell {cell}")
    if out is not None and out.cnt.shape[0] == n:
        nb = out
    else:
        nb = CSRNeighbors(np.zeros(n, np.int64), np.empty(max(n, 16), np.int32),
                          np.zeros(n, np.int32))
    if n == 0 or n_targets == 0:
        nb.cnt[:] = 0
        nb.start[:] = 0
    return nb


def query_sorted_csr(xq: np.ndarray, gq: Grid, xt_sorted: np.ndarray, gt: Grid,
                     radius: float, out: CSRNeighbors | None = None) -> CSRNeighbors:
    """Target points (sorted by ``gt``) within ``radius`` [m] of each query point, into
    compressed rows (count pass, prefix sum, fill pass). With the query points sorted by
    ``gq`` on the lattice of ``gt`` (equal cells, as the fluid and wall grids of a state) the
    search goes per query cell (``_query_cells_csr``), otherwise per point (``_query_csr``;
    ``gq`` may then be any grid: it is not read). ``out`` is reused when large enough."""
    nb = csr_rows(xq.shape[0], xt_sorted.shape[0], radius, gt.cell, out)
    n = xq.shape[0]
    if n == 0 or xt_sorted.shape[0] == 0:
        return nb
    r2 = float(radius) ** 2
    unlimited = np.iinfo(np.int64).max
    per_cell = gq.cell == gt.cell and gq.cell_start.shape[0] - 1 == int(np.prod(gq.dims)) \
        and int(gq.cell_start[-1]) == n
    if per_cell:
        off = (gq.lo_cell - gt.lo_cell).astype(np.int64)
        chunks = cell_chunks(gq.cell_start)

    def search(rows, fill):
        if per_cell:
            _query_cells_csr(xq, gq, chunks, xt_sorted, gt, off, r2, rows, fill)
        else:
            _query_csr(xq, xt_sorted, gt, r2, rows, fill, unlimited)

    search(nb, False)
    nnz = _exclusive_scan(nb.cnt, nb.start)
    if nnz > nb.idx.shape[0]:
        nb = nb._replace(idx=np.empty(int(nnz * 1.25) + 16, np.int32))
    search(nb, True)
    return nb


@njit
def _exclusive_scan(cnt, start):
    s = 0
    for i in range(cnt.shape[0]):
        start[i] = s
        s += cnt[i]
    return s


def neighbor_lists(x: np.ndarray, radius: float):
    """Convenience for tests: sort x by cell, return (sorted x, order, Neighbors)."""
    x = np.ascontiguousarray(x, dtype=np.float64)
    if x.shape[1] == 2:
        x = np.concatenate([x, np.zeros((x.shape[0], 1))], axis=1)
    g = build_grid(x, radius)
    xs = np.ascontiguousarray(x[g.order])
    return xs, g.order, query_sorted(xs, g, xs, g, radius)
