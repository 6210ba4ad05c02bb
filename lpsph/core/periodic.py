"""Periodic boundaries: the minimum image of a pair vector, the wrap of positions into the
box and the neighbour search on a cell grid that wraps (docs/physics.md, periodic
boundaries).

A periodic axis k has a box [lo_k, lo_k + L_k) (L_k [m] the period, 0 on the other axes).

* ``min_image(d0, d1, d2, consts)``: the pair vector x_i - x_j reduced to its nearest image,
  d_k - L_k rint(d_k / L_k) on the periodic axes. Every pair term forms x_i - x_j through
  ``sph.pair_offset``, which calls it with the kernel's constants bundle: with
  ``bundles.Constants`` (no periodic axis) the call compiles to nothing (the overload below
  returns d unchanged, chosen by the bundle's type at compile time), so non-periodic kernels
  are the same machine code as without periodic support; with ``bundles.PeriodicConstants``
  it compiles to the reduction (1/L_k = 0 on the other axes leaves them unchanged). The
  reduction holds for any offset, so a predicted position outside the box (x* = x + dt v*)
  needs no wrap.
* ``wrap_positions``: x_k -> lo_k + (x_k - lo_k) mod L_k on the periodic axes, once per step
  (``State.update_neighbors``).
* ``build_periodic_grid``, ``query_periodic`` and ``query_periodic_csr``: the neighbour
  search of a periodic scene. On a periodic axis the grid covers the box with n_k =
  floor(L_k / r) >= 3 cells of edge L_k / n_k >= r (r the search radius), and the 3 cells
  around a cell wrap (cell -1 is cell n_k - 1); on the other axes it covers the points'
  bounding box with cells of edge r, as ``neighbors.build_grid``. A point set against
  itself (the fluid lists, the walls' volumes) is searched per cell, as
  ``neighbors.query_sorted``: the points of the 27 cells around a cell go once into a
  candidate buffer, a wrapped cell's points shifted by L_k (its image next to the cell), so
  the distances are plain differences (``_query_periodic_cells``); another query set goes per
  point with the minimum image (``_query_periodic``). The rows are in ascending index order
  (that of ``neighbors.query_sorted``'s rows, which ``Neighbors.k0`` relies on). It is a
  search of its own, not a branch in the non-periodic one, so that one is unchanged.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import prange
from numba.extending import overload

from lpsph import LpsphError
from lpsph._jit import njit, pjit
from lpsph.core.bundles import PeriodicConstants
from lpsph.core.neighbors import (
    CSRNeighbors,
    GridWork,
    Neighbors,
    candidate_count,
    cell_chunks,
    csr_rows,
    csr_view,
    fixed_rows_search,
    squared_distances,
)


def min_image(d0, d1, d2, consts):
    """The pair vector (d0, d1, d2) = x_i - x_j [m] reduced to its nearest periodic image
    (module docstring): d_k - L_k rint(d_k / L_k) with L_k = ``consts.period_x`` ... and
    1/L_k = ``consts.inv_period_x`` ... (0 on non-periodic axes) of a ``PeriodicConstants``; a
    ``Constants`` bundle leaves d unchanged. This Python form is the reference of the
    compiled one (the overload below)."""
    if not isinstance(consts, PeriodicConstants):
        return d0, d1, d2
    p0, p1, p2 = consts.period
    i0, i1, i2 = consts.inv_period
    return (d0 - p0 * np.rint(d0 * i0), d1 - p1 * np.rint(d1 * i1),
            d2 - p2 * np.rint(d2 * i2))


@overload(min_image, inline="always")
def _min_image_compiled(d0, d1, d2, consts):
    """The compiled ``min_image``, chosen by the type of ``consts`` when a kernel compiles."""
    if getattr(consts, "instance_class", None) is PeriodicConstants:
        def periodic(d0, d1, d2, consts):
            return (d0 - consts.period_x * np.rint(d0 * consts.inv_period_x),
                    d1 - consts.period_y * np.rint(d1 * consts.inv_period_y),
                    d2 - consts.period_z * np.rint(d2 * consts.inv_period_z))
        return periodic

    def plain(d0, d1, d2, consts):
        return d0, d1, d2
    return plain


def image(d, k, consts):
    """One component d = (x_i - x_j)_k [m] of a pair vector, axis k (0, 1 or 2), reduced as
    in ``min_image``; for the passes that use each component once in an expression of its
    own (``lpsph.solvers.pairs``), where it keeps their non-periodic code as it was."""
    if not isinstance(consts, PeriodicConstants):
        return d
    return d - consts.period[k] * np.rint(d * consts.inv_period[k])


@overload(image, inline="always")
def _image_compiled(d, k, consts):
    """The compiled ``image``, chosen by the type of ``consts`` (``_min_image_compiled``)."""
    if getattr(consts, "instance_class", None) is PeriodicConstants:
        def periodic(d, k, consts):
            if k == 0:
                return d - consts.period_x * np.rint(d * consts.inv_period_x)
            if k == 1:
                return d - consts.period_y * np.rint(d * consts.inv_period_y)
            return d - consts.period_z * np.rint(d * consts.inv_period_z)
        return periodic

    def plain(d, k, consts):
        return d
    return plain


@pjit
def wrap_positions(x, lo, period):
    """x_k -> lo_k + (x_k - lo_k) mod L_k [m] in place on the axes with L_k = period[k] > 0
    (x (n, 3), lo and period (3,) [m]); the other axes are left alone."""
    for i in prange(x.shape[0]):
        for k in range(3):
            L = period[k]
            if L > 0.0:
                s = x[i, k] - lo[k]
                s -= L * np.floor(s / L)
                if s >= L:  # (s a few ulps below 0 rounds to L)
                    s -= L
                x[i, k] = lo[k] + s


class PeriodicGrid(NamedTuple):
    """A cell grid that wraps on the periodic axes (module docstring): point x lies in cell
    floor((x_k - lo_k) inv_cell_k) on axis k, taken modulo dims_k on a periodic axis and
    clamped to the grid on the others. The fields ``dims``, ``cell_start`` and ``order``
    mean what they mean in ``neighbors.Grid``."""

    lo: np.ndarray  # (3,) lower corner of cell (0, 0, 0) [m]
    inv_cell: np.ndarray  # (3,) 1 / cell edge per axis [1/m]
    dims: np.ndarray  # (3,) int64 number of cells per axis
    period: np.ndarray  # (3,) period L_k [m], 0: not periodic
    inv_period: np.ndarray  # (3,) 1 / L_k [1/m], 0: not periodic
    cell_start: np.ndarray  # (ncells + 1,) int64 start of each cell in the sorted order
    order: np.ndarray  # (n,) int64 permutation: sorted[k] = original[order[k]]
    cell: float  # the smallest cell edge [m] (at least the search radius)

    @property
    def n_cells(self) -> int:
        return int(self.dims.prod())


@pjit
def _periodic_keys(x, grid, keys):
    """The cell key (z ny + y) nx + x of every point of x (n, 3) in ``grid``
    (``PeriodicGrid``; its cell_start and order are not read): cell floor((x_k - lo_k)
    inv_cell_k) clamped to [0, n_k - 1] on every axis (the positions are wrapped into the
    box first, ``wrap_positions``)."""
    lo, inv, dims = grid.lo, grid.inv_cell, grid.dims
    for i in prange(x.shape[0]):
        key = 0
        for k in range(2, -1, -1):
            c = int(np.floor((x[i, k] - lo[k]) * inv[k]))
            # clamped on every axis: a wrapped position (lo_k <= x_k < lo_k + L_k) rounds at
            # most to cell -1 or n_k, and clamped it stays in the cell whose frame its
            # coordinate is in (``_query_periodic_cells`` shifts whole cells by L_k)
            c = min(max(c, 0), dims[k] - 1)
            key = key * dims[k] + c
        keys[i] = key


def build_periodic_grid(x: np.ndarray, radius: float, period: np.ndarray, lo: np.ndarray,
                        work: GridWork | None = None) -> PeriodicGrid:
    """Bin points x (n, 3) [m] into a ``PeriodicGrid`` for search radius ``radius`` [m]:
    periodic axes (period[k] = L_k > 0, box from lo[k]) get floor(L_k / radius) cells, at
    least 3 (a box shorter than 3 radii is refused), the others the bounding box of x in
    cells of edge radius. With ``work`` the grid's arrays are views of its buffers."""
    if not radius > 0:
        raise LpsphError(f"grid cell size must be positive, got {radius}")
    period = np.asarray(period, dtype=np.float64)
    n = x.shape[0]
    if n:
        if not np.isfinite(x).all():
            raise LpsphError("non-finite particle position in neighbour search")
        pmin, pmax = x.min(axis=0), x.max(axis=0)
    else:
        pmin = pmax = np.zeros(3)
    glo = np.zeros(3)
    inv = np.zeros(3)
    dims = np.ones(3, np.int64)
    # the smallest cell edge, as the searches check it against the radius: the edges
    # themselves (L_k / n_k >= radius, radius), not 1 / inv, which can round below radius
    cell = radius
    for k in range(3):
        if period[k] > 0.0:
            cells = int(np.floor(period[k] / radius))
            if cells > 0 and period[k] / cells < radius:  # L / r rounded up to a whole number
                cells -= 1
            if cells < 3:
                raise LpsphError(
                    f"periodic box length {period[k]:g} m along axis {'xyz'[k]} is shorter than "
                    f"3 search radii ({3 * radius:g} m)")
            glo[k] = float(lo[k])
            inv[k] = cells / period[k]
            dims[k] = cells
            cell = min(cell, period[k] / cells)
        else:
            glo[k] = pmin[k]
            inv[k] = 1.0 / radius
            dims[k] = int(np.floor((pmax[k] - pmin[k]) * inv[k])) + 1
    inv_period = np.where(period > 0.0, 1.0 / np.where(period > 0.0, period, 1.0), 0.0)
    ncells = int(dims.prod())
    if work is None:
        keys, order, start = np.empty(n, np.int64), np.empty(n, np.int64), np.empty(ncells + 1, np.int64)
    else:
        keys, order, start = work.get(n, ncells)
    g = PeriodicGrid(glo, inv, dims, period, inv_period, start, order, cell)
    if n:
        _periodic_keys(x, g, keys)
    # the stable sort by cell and the cells' starts (neighbors.build_grid's counting sort)
    order[:] = np.argsort(keys, kind="stable")
    start[0] = 0
    np.cumsum(np.bincount(keys, minlength=ncells), out=start[1:])
    return g


# one loop nest on purpose: the cell loops, the distance test and the row sort of one point
@pjit
def _query_periodic(xq, xt, grid, r2, rows, fill, cap, k0):  # noqa: C901
    """Per query point: the target points (xt sorted by ``grid``, a ``PeriodicGrid``) whose
    minimum-image distance from it is below sqrt(r2), over the 3 cells around its cell on
    every axis (wrapping on the periodic ones). ``rows`` (start, idx, cnt) as in
    ``neighbors._query_csr``: writes idx[start[i] + k] for k < cap when ``fill``, counts all
    in cnt; a filled row is then sorted into ascending index order. ``k0`` None, or (xq is
    xt) the array that gets each row's count of entries j <= i (``Neighbors.k0``)."""
    cell_start, lo, inv, dims = grid.cell_start, grid.lo, grid.inv_cell, grid.dims
    period, inv_period = grid.period, grid.inv_period
    nx, ny, nz = dims[0], dims[1], dims[2]
    px, py, pz = period[0] > 0.0, period[1] > 0.0, period[2] > 0.0
    p0, p1, p2 = period[0], period[1], period[2]
    i0, i1, i2 = inv_period[0], inv_period[1], inv_period[2]
    start, flat, cnt = rows.start, rows.idx, rows.cnt  # (written in prange: bundles.py)
    for i in prange(xq.shape[0]):
        xi0 = xq[i, 0]
        xi1 = xq[i, 1]
        xi2 = xq[i, 2]
        cx = int(np.floor((xi0 - lo[0]) * inv[0]))
        cy = int(np.floor((xi1 - lo[1]) * inv[1]))
        cz = int(np.floor((xi2 - lo[2]) * inv[2]))
        s0 = start[i]
        c = 0
        # the three axes' wrap or clip written out alike on purpose: the search's hot loop
        for oz in range(-1, 2):
            z = cz + oz
            if pz:
                z = z % nz
            elif z < 0 or z >= nz:
                continue
            for oy in range(-1, 2):
                y = cy + oy
                if py:
                    y = y % ny
                elif y < 0 or y >= ny:
                    continue
                for ox in range(-1, 2):
                    xc = cx + ox
                    if px:
                        xc = xc % nx
                    elif xc < 0 or xc >= nx:
                        continue
                    cell = (z * ny + y) * nx + xc
                    for j in range(cell_start[cell], cell_start[cell + 1]):
                        d0 = xi0 - xt[j, 0]
                        d1 = xi1 - xt[j, 1]
                        d2 = xi2 - xt[j, 2]
                        d0 -= p0 * np.rint(d0 * i0)
                        d1 -= p1 * np.rint(d1 * i1)
                        d2 -= p2 * np.rint(d2 * i2)
                        if d0 * d0 + d1 * d1 + d2 * d2 < r2:
                            if fill and c < cap:
                                flat[s0 + c] = j
                            c += 1
        cnt[i] = c
        if fill:
            m = min(c, cap)
            for a in range(1, m):  # insertion sort: rows hold tens of entries
                v = flat[s0 + a]
                b = a - 1
                while b >= 0 and flat[s0 + b] > v:
                    flat[s0 + b + 1] = flat[s0 + b]
                    b -= 1
                flat[s0 + b + 1] = v
            if k0 is not None:
                low = 0
                for a in range(m):
                    low += flat[s0 + a] <= i
                k0[i] = low


@njit(inline="always")
def _neighbour_cell(c, o, n, period):
    """(index, image shift [m]) of the neighbour cell c + o (o in -1, 0, 1) on one axis of n
    cells: on a periodic axis (period L > 0) cell -1 is cell n - 1 seen L below, cell n is
    cell 0 seen L above (shift -L, +L); on the other axes a cell off the grid is (-1, 0)."""
    z = c + o
    if period > 0.0:
        if z < 0:
            return z + n, -period
        if z >= n:
            return z - n, period
        return z, 0.0
    if z < 0 or z >= n:
        return -1, 0.0
    return z, 0.0


@njit(inline="always")
def _periodic_ranges(cx, cy, cz, grid, rs, re, sh):
    """The points of the 3^d cells around cell (cx, cy, cz) of ``grid`` as index ranges
    [rs[q], re[q]), one per non-empty cell, with the image shift sh[q] (3,) [m] that puts the
    cell's points next to (cx, cy, cz) (``_neighbour_cell``), in ascending order of rs (the
    cells are disjoint blocks of the sorted points, so their points then come in ascending
    index order); rs, re hold 27, sh (27, 3). Returns the number of ranges."""
    dims, period, cell_start = grid.dims, grid.period, grid.cell_start
    nx, ny, nz = dims[0], dims[1], dims[2]
    nr = 0
    for oz in range(-1, 2):
        z, sz = _neighbour_cell(cz, oz, nz, period[2])
        if z < 0:
            continue
        for oy in range(-1, 2):
            y, sy = _neighbour_cell(cy, oy, ny, period[1])
            if y < 0:
                continue
            for ox in range(-1, 2):
                xc, sx = _neighbour_cell(cx, ox, nx, period[0])
                if xc < 0:
                    continue
                cell = (z * ny + y) * nx + xc
                a = cell_start[cell]
                b = cell_start[cell + 1]
                if b == a:
                    continue
                q = nr  # insertion by rs
                while q > 0 and rs[q - 1] > a:
                    rs[q] = rs[q - 1]
                    re[q] = re[q - 1]
                    sh[q, 0] = sh[q - 1, 0]
                    sh[q, 1] = sh[q - 1, 1]
                    sh[q, 2] = sh[q - 1, 2]
                    q -= 1
                rs[q] = a
                re[q] = b
                sh[q, 0] = sx
                sh[q, 1] = sy
                sh[q, 2] = sz
                nr += 1
    return nr


# one loop nest on purpose, as neighbors._query_cells: the candidate buffer stays in cache
@pjit
def _query_periodic_cells(x, grid, chunks, r2, rows, k0):  # noqa: C901
    """The lists of points x (n, 3) [m] against themselves, x sorted by ``grid`` (a
    ``PeriodicGrid``) and wrapped into the box: per cell, the points of its 3^d neighbour
    cells are copied once into a candidate buffer, each shifted by its cell's image shift
    (``_periodic_ranges``: a wrapped cell is the image L_k away), so the distances are plain
    differences, without a minimum image per candidate; then every point of the cell is
    tested against the buffer (all squared distances first, then the compaction), as
    ``neighbors._query_cells``. The buffer is in ascending index order, so the rows are too.
    Fills the fixed rows (``Neighbors``); ``k0`` None, or the array that gets each row's
    count of entries j <= i. ``chunks``: runs of cells with about equal numbers of points
    (``neighbors.cell_chunks``), the prange's tasks."""
    cell_start, dims = grid.cell_start, grid.dims
    nx, ny = dims[0], dims[1]
    idx, cnt = rows.idx, rows.cnt  # bound to names: a write through a tuple in prange is lost
    cap = idx.shape[1]
    for ch in prange(chunks.shape[0] - 1):
        rs = np.empty(27, np.int64)
        re = np.empty(27, np.int64)
        sh = np.empty((27, 3))
        size = 1  # the chunk's largest candidate count: buffers that never grow
        for c in range(chunks[ch], chunks[ch + 1]):
            if cell_start[c + 1] > cell_start[c]:
                nr = _periodic_ranges(c % nx, (c // nx) % ny, c // (nx * ny), grid, rs, re, sh)
                size = max(size, candidate_count(rs, re, nr))
        bx = np.empty(size)
        by = np.empty(size)
        bz = np.empty(size)
        bj = np.empty(size, np.int32)
        dd = np.empty(size)
        for c in range(chunks[ch], chunks[ch + 1]):
            qs = cell_start[c]
            qe = cell_start[c + 1]
            if qs == qe:
                continue
            nr = _periodic_ranges(c % nx, (c // nx) % ny, c // (nx * ny), grid, rs, re, sh)
            m = 0
            for q in range(nr):
                s0 = sh[q, 0]
                s1 = sh[q, 1]
                s2 = sh[q, 2]
                for j in range(rs[q], re[q]):
                    bx[m] = x[j, 0] + s0
                    by[m] = x[j, 1] + s1
                    bz[m] = x[j, 2] + s2
                    bj[m] = j
                    m += 1
            for i in range(qs, qe):
                squared_distances(x[i, 0], x[i, 1], x[i, 2], m, bx, by, bz, dd)
                k = 0
                low = 0
                for a in range(m):
                    if dd[a] < r2:
                        if k < cap:
                            idx[i, k] = bj[a]
                        k += 1
                        if k0 is not None:
                            low += bj[a] <= i
                cnt[i] = k
                if k0 is not None:
                    k0[i] = low


def query_periodic(xq: np.ndarray, xt_sorted: np.ndarray, grid: PeriodicGrid, radius: float,
                   capacity: int = 32, out: Neighbors | None = None,
                   mark_self: bool = False) -> Neighbors:
    """``neighbors.query_sorted`` for a periodic scene: the target points (sorted by
    ``grid``) within minimum-image distance ``radius`` [m] of each query point, in fixed
    rows (ascending index order, regrown on overflow). ``mark_self``: xq is xt_sorted, and
    each row's first entry j > i goes into ``k0``; otherwise k0 is 0."""
    if mark_self and xq is not xt_sorted:
        raise LpsphError("mark_self needs the lists of a point set against itself")
    r2 = float(radius) ** 2
    if xq is xt_sorted and xq.shape[0]:  # the per-cell search (``_query_periodic_cells``)
        chunks = cell_chunks(grid.cell_start)
        return fixed_rows_search(
            xq.shape[0], xq.shape[0], radius, grid.cell, capacity, out,
            lambda nb: _query_periodic_cells(xq, grid, chunks, r2, nb,
                                             nb.k0 if mark_self else None), zero_k0=True)
    return fixed_rows_search(
        xq.shape[0], xt_sorted.shape[0], radius, grid.cell, capacity, out,
        lambda nb: _query_periodic(xq, xt_sorted, grid, r2, csr_view(nb), True, nb.capacity,
                                   nb.k0 if mark_self else None), zero_k0=True)


def query_periodic_csr(xq: np.ndarray, xt_sorted: np.ndarray, grid: PeriodicGrid,
                       radius: float, out: CSRNeighbors | None = None) -> CSRNeighbors:
    """``neighbors.query_sorted_csr`` for a periodic scene (the fluid-wall lists): compressed
    rows, each in ascending index order (count pass, prefix sum, fill pass)."""
    nb = csr_rows(xq.shape[0], xt_sorted.shape[0], radius, grid.cell, out)
    if xq.shape[0] == 0 or xt_sorted.shape[0] == 0:
        return nb
    r2 = float(radius) ** 2
    unlimited = np.iinfo(np.int64).max
    _query_periodic(xq, xt_sorted, grid, r2, nb, False, unlimited, None)
    nb.start[1:] = np.cumsum(nb.cnt[:-1])
    nb.start[0] = 0
    nnz = int(nb.cnt.sum())
    if nnz > nb.idx.shape[0]:
        nb = nb._replace(idx=np.empty(int(nnz * 1.25) + 16, np.int32))
    _query_periodic(xq, xt_sorted, grid, r2, nb, True, unlimited, None)
    return nb
