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
"""

from dataclasses import dataclass

import numpy as np
from numba import prange

from . import LpsphError
from ._jit import njit, pjit

MAX_CAPACITY = 4096


@dataclass
class Grid:
    origin: np.ndarray  # (3,) lower corner [m]
    cell: float  # cell edge [m]
    dims: np.ndarray  # (3,) int64 number of cells per axis
    cell_start: np.ndarray  # (ncells + 1,) int64 start of each cell in the sorted order
    order: np.ndarray  # (n,) int64 permutation: sorted[k] = original[order[k]]

    @property
    def n_cells(self) -> int:
        return int(self.dims.prod())


@dataclass
class Neighbors:
    idx: np.ndarray  # (n, capacity) int32 neighbour indices into the target set
    cnt: np.ndarray  # (n,) int32 number of neighbours of each query point

    @property
    def capacity(self) -> int:
        return self.idx.shape[1]

    def pairs(self) -> int:
        return int(self.cnt.sum())


@pjit
def _cell_keys(x, origin, inv_cell, dims, keys):
    nx, ny, nz = dims[0], dims[1], dims[2]
    for i in prange(x.shape[0]):
        cx = int(np.floor((x[i, 0] - origin[0]) * inv_cell))
        cy = int(np.floor((x[i, 1] - origin[1]) * inv_cell))
        cz = int(np.floor((x[i, 2] - origin[2]) * inv_cell))
        cx = min(max(cx, 0), nx - 1)
        cy = min(max(cy, 0), ny - 1)
        cz = min(max(cz, 0), nz - 1)
        keys[i] = (cz * ny + cy) * nx + cx


@njit
def _counting_sort(keys, ncells):
    """Stable counting sort: returns (order, cell_start)."""
    n = keys.shape[0]
    start = np.zeros(ncells + 1, dtype=np.int64)
    for i in range(n):
        start[keys[i] + 1] += 1
    for c in range(ncells):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        k = keys[i]
        order[fill[k]] = i
        fill[k] += 1
    return order, start


def build_grid(x: np.ndarray, cell_size: float, max_cells: int | None = None) -> Grid:
    """Bin points x (n, 3) [m] into a uniform grid of edge >= cell_size [m]."""
    n = x.shape[0]
    if not cell_size > 0:
        raise LpsphError(f"grid cell size must be positive, got {cell_size}")
    if n == 0:
        return Grid(np.zeros(3), cell_size, np.ones(3, np.int64), np.zeros(2, np.int64),
                    np.zeros(0, np.int64))
    if not np.isfinite(x).all():
        raise LpsphError("non-finite particle position in neighbour search")
    lo = x.min(axis=0)
    hi = x.max(axis=0)
    limit = max(4 * n, 1 << 16) if max_cells is None else max_cells
    cell = float(cell_size)
    while True:
        dims = np.floor((hi - lo) / cell).astype(np.int64) + 1
        if dims.prod() <= limit:
            break
        cell *= 1.5
    keys = np.empty(n, dtype=np.int64)
    _cell_keys(x, lo, 1.0 / cell, dims, keys)
    order, start = _counting_sort(keys, int(dims.prod()))
    return Grid(lo.copy(), cell, dims, start, order)


@pjit
def _query(xq, xt, cell_start, origin, inv_cell, dims, r2, idx, cnt):
    nx, ny, nz = dims[0], dims[1], dims[2]
    cap = idx.shape[1]
    for i in prange(xq.shape[0]):
        xi0 = xq[i, 0]
        xi1 = xq[i, 1]
        xi2 = xq[i, 2]
        cx = int(np.floor((xi0 - origin[0]) * inv_cell))
        cy = int(np.floor((xi1 - origin[1]) * inv_cell))
        cz = int(np.floor((xi2 - origin[2]) * inv_cell))
        xlo = max(cx - 1, 0)
        xhi = min(cx + 1, nx - 1)
        c = 0
        if xlo <= xhi:
            for z in range(max(cz - 1, 0), min(cz + 1, nz - 1) + 1):
                for y in range(max(cy - 1, 0), min(cy + 1, ny - 1) + 1):
                    base = (z * ny + y) * nx
                    for j in range(cell_start[base + xlo], cell_start[base + xhi + 1]):
                        d0 = xi0 - xt[j, 0]
                        d1 = xi1 - xt[j, 1]
                        d2 = xi2 - xt[j, 2]
                        if d0 * d0 + d1 * d1 + d2 * d2 < r2:
                            if c < cap:
                                idx[i, c] = j
                            c += 1
        cnt[i] = c


def query(xq: np.ndarray, xt_sorted: np.ndarray, grid: Grid, radius: float,
          capacity: int = 32, out: Neighbors | None = None) -> Neighbors:
    """Target points (already sorted by ``grid``) within ``radius`` [m] of each query point.

    ``radius`` must not exceed ``grid.cell``. ``out`` is reused when its shape fits (no
    allocation in the time loop); rows regrow on overflow.
    """
    if radius > grid.cell * (1 + 1e-12):
        raise LpsphError(f"search radius {radius} exceeds grid cell {grid.cell}")
    n = xq.shape[0]
    if out is not None and out.idx.shape[0] == n:
        nb = out
    else:
        cap = max(capacity, out.capacity if out is not None else 0)
        nb = Neighbors(np.empty((n, cap), np.int32), np.zeros(n, np.int32))
    if n == 0 or xt_sorted.shape[0] == 0:
        nb.cnt[:] = 0
        return nb
    r2 = float(radius) ** 2
    inv = 1.0 / grid.cell
    while True:
        _query(xq, xt_sorted, grid.cell_start, grid.origin, inv, grid.dims, r2, nb.idx, nb.cnt)
        need = int(nb.cnt.max())
        if need <= nb.capacity:
            return nb
        cap = nb.capacity
        while cap < need:
            cap *= 2
        if cap > MAX_CAPACITY:
            raise LpsphError(
                f"neighbour count {need} exceeds the list capacity limit {MAX_CAPACITY}: "
                "particles are collapsing onto each other (the run is unstable)")
        nb = Neighbors(np.empty((n, cap), np.int32), nb.cnt)


def neighbor_lists(x: np.ndarray, radius: float):
    """Convenience for tests: sort x by cell, return (sorted x, order, Neighbors)."""
    x = np.ascontiguousarray(x, dtype=np.float64)
    if x.shape[1] == 2:
        x = np.concatenate([x, np.zeros((x.shape[0], 1))], axis=1)
    g = build_grid(x, radius)
    xs = np.ascontiguousarray(x[g.order])
    return xs, g.order, query(xs, xs, g, radius)
