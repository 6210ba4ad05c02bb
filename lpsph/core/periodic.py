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
  bounding box with cells of edge r, as ``neighbors.build_grid``. The search goes per query
  point and measures distances by the minimum image; each row is sorted into ascending index
  order (the order of ``neighbors.query_sorted``'s rows, which ``Neighbors.k0`` relies on).
  It is a search of its own, not a branch in the non-periodic one, so that one is unchanged.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import prange
from numba.extending import overload

from lpsph import LpsphError
from lpsph._jit import pjit
from lpsph.core.bundles import PeriodicConstants
from lpsph.core.neighbors import (
    CSRNeighbors,
    GridWork,
    Neighbors,
    csr_rows,
    csr_view,
    fixed_rows_search,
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
    (``PeriodicGrid``; its cell_start and order are not read)."""
    lo, inv, dims, period = grid.lo, grid.inv_cell, grid.dims, grid.period
    for i in prange(x.shape[0]):
        key = 0
        for k in range(2, -1, -1):
            c = int(np.floor((x[i, k] - lo[k]) * inv[k]))
            if period[k] > 0.0:
                c = c % dims[k]
            else:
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
