"""Particle state (structure of arrays) and the per-step neighbour update shared by solvers."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numba import prange

from lpsph import LpsphError
from lpsph._jit import pjit
from lpsph.core.bundles import Constants, Walls, constants
from lpsph.core.kernels import sigma
from lpsph.core.neighbors import (
    CSRNeighbors,
    Grid,
    GridWork,
    Neighbors,
    build_grid,
    query,
    query_sorted,
    query_sorted_csr,
)
from lpsph.core.periodic import (
    PeriodicGrid,
    build_periodic_grid,
    query_periodic,
    query_periodic_csr,
    wrap_positions,
)
from lpsph.core.sph import boundary_psi
from lpsph.inputs.scenes import Scene


@pjit
def max_displacement2(x, x_ref):
    """max_i |x_i - x_ref_i|^2 [m^2] over (n, 3) arrays, in parallel chunks (max is exact, so
    the result does not depend on the thread count)."""
    n = x.shape[0]
    nch = 64
    part = np.zeros(nch)
    for c in prange(nch):
        m = 0.0
        for i in range(c * n // nch, (c + 1) * n // nch):
            d0 = x[i, 0] - x_ref[i, 0]
            d1 = x[i, 1] - x_ref[i, 1]
            d2 = x[i, 2] - x_ref[i, 2]
            d = d0 * d0 + d1 * d1 + d2 * d2
            if d > m:
                m = d
        part[c] = m
    return part.max()


@pjit
def _permute_inplace(arr, order, scratch):
    """arr[:] = arr[order] through ``scratch`` (same shape and dtype), in parallel."""
    for k in prange(order.shape[0]):
        scratch[k] = arr[order[k]]
    for k in prange(order.shape[0]):
        arr[k] = scratch[k]


def pad3(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] not in (2, 3):
        raise LpsphError(f"positions must be (n, 2) or (n, 3), got {x.shape}")
    out = np.zeros((x.shape[0], 3))
    out[:, : x.shape[1]] = x
    return out


@dataclass
class Fluid:
    """Constant parameters of the fluid and its discretisation."""

    dim: int
    dx: float  # [m]
    h: float  # smoothing length [m]
    rho0: float  # [kg/m^3]
    gravity: np.ndarray  # (3,) [m/s^2]
    # (3,) [m] periodic box length per axis (0: not periodic) and (3,) [m] its lower
    # corner; None: no periodic axis (lpsph.core.periodic)
    period: np.ndarray | None = None
    period_lo: np.ndarray | None = None

    @property
    def mass(self) -> float:
        """Particle mass rho0 dx^d [kg] (2D: kg per metre of depth)."""
        return self.rho0 * self.dx**self.dim

    @property
    def support(self) -> float:
        return 2.0 * self.h

    @property
    def inv_h(self) -> float:
        return 1.0 / self.h

    @property
    def sig(self) -> float:
        return sigma(self.h, self.dim)

    @property
    def consts_inv_period(self) -> np.ndarray:
        """(3,) 1 / period [1/m], 0 on the non-periodic axes (periodic fluids only)."""
        return np.asarray(self.consts.inv_period)

    # (computed once: the fields of a Fluid do not change after it is made)
    @cached_property
    def consts(self) -> Constants:
        """The kernel constants bundle (m, h, 1/h, sigma_d, dim) of ``lpsph.core.bundles``;
        ``PeriodicConstants`` (with the period) for a periodic fluid."""
        return constants(self.mass, self.h, self.sig, self.dim, self.period)

    @cached_property
    def g(self) -> tuple[float, float, float]:
        """The gravity (g0, g1, g2) [m/s^2] as the kernels take it."""
        return float(self.gravity[0]), float(self.gravity[1]), float(self.gravity[2])


class State:
    """Fluid particles (sorted by grid cell after every neighbour update) and static walls.

    Per-particle arrays are (n, 3) or (n,). ``ids`` keeps each particle's original index, so
    outputs can be written in a stable order. Arrays in ``persistent`` (e.g. the LPSPH local
    radius) are permuted with the particles.

    The kernels' bundles (``lpsph.core.bundles``): ``nf`` the fluid-fluid lists, ``nb`` the
    fluid-wall lists, ``walls(...)`` those with the wall data, ``grid`` the fluid grid.
    ``lists_version`` counts the list builds and never goes back (a cache of something
    derived from the lists, such as the wall-to-fluid lists of the Adami wall model, is
    current while it was built at this version).
    """

    def __init__(self, scene: Scene, fluid: Fluid):
        self.scene = scene
        self.fluid = fluid
        n = scene.n_fluid
        self.x = pad3(scene.x_fluid)
        self.v = np.zeros((n, 3)) if scene.v_fluid is None else pad3(scene.v_fluid)
        self.ids = np.arange(n, dtype=np.int64)
        self.rho = np.full(n, fluid.rho0)
        self.p = (np.zeros(n) if scene.p_over_rho0 is None
                  else fluid.rho0 * np.asarray(scene.p_over_rho0, dtype=np.float64))
        self.t = 0.0
        self.step = 0
        self.persistent: dict[str, np.ndarray] = {}
        # Verlet skin [1, fraction of the support 2h]: lists reach support * (1 + skin) and are
        # reused until a particle has moved skin * support / 2 since they were built
        self.skin = 0.0
        self.x_ref = np.empty((0, 3))  # positions when the lists were built
        self.rebuilds = 0  # neighbour-list builds so far
        self.lists_version = 0  # every list build adds one (not checkpointed, never reset)
        self._pairs = (-1, 0, 0)  # (lists_version, fluid pairs, wall pairs) of pair_counts
        self.reuses = 0  # steps that reused the lists
        self._stale = True
        # rho holds the density of x computed with the current lists (set by the solvers
        # after a step's final density pass; any list rebuild clears it)
        self.density_current = False
        self.grid: Grid | None = None
        # the fluid lists carry each row's first entry j > i (Neighbors.k0) once a solver
        # asks for it (``mark_lists``: the passes that visit each pair once)
        self.mark_self = False
        self.lists_marked = False
        self.nf: Neighbors | None = None
        self.nb: CSRNeighbors | None = None
        # static boundary: sorted once, Akinci volumes once
        xb = pad3(scene.x_boundary)
        self.periodic = fluid.period is not None
        if self.periodic:  # (walls of a periodic scene wrap too: Poiseuille's plates)
            wrap_positions(self.x, fluid.period_lo, fluid.period)
            wrap_positions(xb, fluid.period_lo, fluid.period)
        # the wall grid may cover a box with more cells than walls: allow as many cells as the
        # fluid grid would, so both keep the same cell size (aligned per-cell queries)
        nb_cells = max(4 * (xb.shape[0] + scene.n_fluid), 1 << 16)
        self.grid_b = self._wall_grid(xb, fluid.support, nb_cells) if xb.shape[0] else None
        if self.grid_b is not None:
            xb = np.ascontiguousarray(xb[self.grid_b.order])
        self.xb = xb
        self.psi = np.full(xb.shape[0], fluid.mass)  # filled layers: Psi_b = rho0 dx^d
        # the walls' prescribed velocities (n_wall, 3) [m/s] and types (n_wall,) [1]: 1.0
        # no-slip, 0.0 free-slip (lpsph.core.wall_velocity), in the walls' sorted order
        self.vb = np.zeros((xb.shape[0], 3))
        self.wall_no_slip = np.zeros(xb.shape[0])
        if scene.v_boundary is not None:
            self.vb[:] = pad3(scene.v_boundary)
        if scene.boundary_no_slip is not None:
            self.wall_no_slip[:] = np.asarray(scene.boundary_no_slip, dtype=bool)
        if self.grid_b is not None:
            self.vb = np.ascontiguousarray(self.vb[self.grid_b.order])
            self.wall_no_slip = np.ascontiguousarray(self.wall_no_slip[self.grid_b.order])
        self.walls_move = bool(np.any(self.vb != 0.0))  # a wall with u_b != 0
        self.has_no_slip = bool(np.any(self.wall_no_slip != 0.0))
        if xb.shape[0] and scene.boundary_model == "akinci":
            if self.periodic:
                bb = query_periodic(xb, xb, self.grid_b, fluid.support, capacity=32)
            else:
                bb = query(xb, xb, self.grid_b, fluid.support, capacity=32)
            boundary_psi(xb, bb, fluid.rho0, fluid.consts, self.psi)
        self._no_pw = np.zeros(xb.shape[0])  # the wall pressures of ``walls()`` without any
        self._scratch = np.empty((0, 3))
        self._grid_work = GridWork()

    def _wall_grid(self, xb: np.ndarray, r: float, nb_cells: int) -> Grid | PeriodicGrid:
        if self.periodic:
            return build_periodic_grid(xb, r, self.fluid.period, self.fluid.period_lo)
        return build_grid(xb, r, max_cells=nb_cells)

    def _fluid_grid(self, x: np.ndarray, r: float, work: GridWork | None = None) -> Grid | PeriodicGrid:
        if self.periodic:
            return build_periodic_grid(x, r, self.fluid.period, self.fluid.period_lo, work=work)
        return build_grid(x, r, work=work)

    def wrap(self) -> None:
        """Wrap the fluid positions into the periodic box (``periodic.wrap_positions``; no
        periodic axis: nothing)."""
        if self.periodic:
            wrap_positions(self.x, self.fluid.period_lo, self.fluid.period)

    @property
    def n(self) -> int:
        return self.x.shape[0]

    @property
    def n_wall(self) -> int:
        return self.xb.shape[0]

    def walls(self, pw: np.ndarray | None = None, inv_rho_w2: float = 0.0,
              bfac: float = 1.0) -> Walls:
        """The wall bundle of the kernels: the fluid-wall lists ``nb`` with the wall
        positions and masses, the wall pressures pw (n_wall,) [Pa] (None: zero) and the wall
        model's coefficients 1/rho_w^2 [m^6/kg^2] and bfac [1] (``lpsph.solvers.walls``)."""
        if pw is None:
            if self._no_pw.shape[0] != self.n_wall:
                self._no_pw = np.zeros(self.n_wall)
            pw = self._no_pw
        nb = self.nb
        return Walls(nb.start, nb.idx, nb.cnt, self.xb, self.psi, pw, float(inv_rho_w2),
                     float(bfac))

    def _permute(self, arr: np.ndarray, order: np.ndarray) -> None:
        """Reorder arr in place (one shared scratch buffer of n x 3 floats: no allocation
        per step, and arrays keep their identity)."""
        n = order.shape[0]
        if self._scratch.shape[0] < n:
            self._scratch = np.empty((n, 3))
        flat = self._scratch.reshape(-1)
        if arr.ndim == 2 and arr.shape[1] == 3 and arr.dtype == np.float64:
            _permute_inplace(arr, order, self._scratch[:n])
        elif arr.ndim == 1 and arr.dtype.itemsize == 8:
            _permute_inplace(arr, order, flat[:n].view(arr.dtype))
        else:
            arr[:] = arr[order]

    def mark_lists(self) -> None:
        """From now on every list build gives ``nf.k0`` (``neighbors.query_sorted``); lists
        already built get it here (NumPy, once), so they need no rebuild."""
        self.mark_self = True
        if self.nf is not None and not self.lists_marked:
            idx, cnt = self.nf.idx, self.nf.cnt
            live = np.arange(idx.shape[1])[None, :] < cnt[:, None]
            self.nf.k0[:] = ((idx <= np.arange(self.n)[:, None]) & live).sum(1)
            self.lists_marked = True

    def invalidate_lists(self) -> None:
        """Make the next ``update_neighbors`` rebuild (particles removed, state replaced)."""
        self._stale = True

    def lists_valid(self) -> bool:
        """True when the lists of the last build still hold every pair closer than the
        support: skin > 0 and no particle has moved skin * support / 2 or more since then
        (two particles closing in on each other cover at most twice that; walls are static).
        """
        if self.skin <= 0.0 or self._stale or self.nf is None:
            return False
        if self.x_ref.shape != self.x.shape or self.nf.cnt.shape[0] != self.n:
            return False
        half = 0.5 * self.skin * self.fluid.support
        if self.periodic:  # (a wrapped particle moved by the minimum image, not by L)
            d = self.x - self.x_ref
            d -= self.fluid.period * np.rint(d * self.fluid.consts_inv_period)
            return float((d * d).sum(axis=1).max(initial=0.0)) < half * half
        return max_displacement2(self.x, self.x_ref) < half * half

    def list_reference(self) -> np.ndarray | None:
        """Positions the current Verlet lists were built from (None: no reusable lists)."""
        if self.skin > 0.0 and not self._stale and self.nf is not None \
                and self.x_ref.shape == self.x.shape:
            return self.x_ref
        return None

    def restore_lists(self, x_ref: np.ndarray) -> None:
        """Rebuild the lists exactly as they were built from x_ref (a checkpoint's), without
        reordering the particles: x_ref is already in cell order, so the stable counting sort
        returns the identity and the lists come out identical. Anything else: rebuild."""
        if self.skin <= 0.0 or x_ref.shape != self.x.shape:
            return
        x_ref = np.ascontiguousarray(x_ref, dtype=np.float64)
        g = self._fluid_grid(x_ref, self.fluid.support * (1.0 + self.skin))
        if not np.array_equal(g.order, np.arange(self.n)):
            return  # not a list reference of these particles: the next step rebuilds
        saved = self.x
        self.x = x_ref
        counts = (self.rebuilds, self.reuses)
        try:
            self._build()  # identity permutation: the other arrays keep their order
        finally:
            self.x = saved
        self.rebuilds, self.reuses = counts

    def update_neighbors(self) -> None:
        """Rebuild the fluid grid, reorder the particles by cell, rebuild both lists; or,
        with a Verlet skin, keep the lists while ``lists_valid`` (no reorder then).

        The fluid grid and the (static) wall grid share the global cell lattice, so both
        lists come from the per-cell candidate search (``neighbors.query_sorted``). In a
        periodic scene the positions are wrapped into the box first (once per step: the
        solvers call this at the start of every step) and the lists come from the periodic
        search (``periodic.query_periodic``)."""
        self.wrap()
        if self.lists_valid():
            self.reuses += 1
            return
        self._build()

    def _build(self) -> None:
        f = self.fluid
        r = f.support * (1.0 + self.skin)
        if self.grid_b is not None and self.grid_b.cell < r:
            self._regrid_walls(r)
        g = self._fluid_grid(self.x, r, work=self._grid_work)
        o = g.order
        for arr in (self.x, self.v, self.ids, self.rho, self.p, *self.persistent.values()):
            self._permute(arr, o)
        self.grid = g
        if self.nf is None:  # first rows: the lattice count in the support plus 30 %
            full = (4.0 / 3.0 * math.pi if f.dim == 3 else math.pi) * (r / f.dx) ** f.dim
            cap0 = max(8, -(-int(1.3 * full) // 8) * 8)
        else:
            cap0 = self.nf.capacity
        if self.periodic:
            self.nf = query_periodic(self.x, self.x, g, r, capacity=cap0, out=self.nf,
                                     mark_self=self.mark_self)
        else:
            self.nf = query_sorted(self.x, g, self.x, g, r, capacity=cap0, out=self.nf,
                                   mark_self=self.mark_self)
        self.lists_marked = self.mark_self
        if self.grid_b is not None and self.periodic:
            self.nb = query_periodic_csr(self.x, self.xb, self.grid_b, r, out=self.nb)
        elif self.grid_b is not None:
            self.nb = query_sorted_csr(self.x, g, self.xb, self.grid_b, r, out=self.nb)
        elif self.nb is None or self.nb.cnt.shape[0] != self.n:
            self.nb = CSRNeighbors(np.zeros(self.n, np.int64), np.zeros(1, np.int32),
                                   np.zeros(self.n, np.int32))
        self.rebuilds += 1
        self.lists_version += 1
        self._stale = False
        self.density_current = False
        if self.skin > 0.0:
            if self.x_ref.shape != self.x.shape:
                self.x_ref = np.empty_like(self.x)
            self.x_ref[:] = self.x

    def _regrid_walls(self, r: float) -> None:
        """Re-bin the static walls into cells of edge r (a skin widened the search radius);
        the wall arrays (positions, Psi, velocities, types) are reordered together. (A wall model's per-wall
        arrays follow: they are derived from the lists, rebuilt at the next list version.)"""
        nb_cells = max(4 * (self.xb.shape[0] + self.scene.n_fluid), 1 << 16)
        gb = self._wall_grid(self.xb, r, nb_cells)
        self.xb = np.ascontiguousarray(self.xb[gb.order])
        self.psi = np.ascontiguousarray(self.psi[gb.order])
        self.vb = np.ascontiguousarray(self.vb[gb.order])
        self.wall_no_slip = np.ascontiguousarray(self.wall_no_slip[gb.order])
        self.grid_b = gb
        self.nb = None

    def remove(self, keep: np.ndarray) -> int:
        """Drop the fluid particles where keep is False (they left the domain). Returns the
        number removed; neighbour lists are invalid until the next update."""
        lost = int(keep.size - np.count_nonzero(keep))
        if lost:
            self.x = np.ascontiguousarray(self.x[keep])
            self.v = np.ascontiguousarray(self.v[keep])
            self.ids = self.ids[keep]
            self.rho = self.rho[keep]
            self.p = self.p[keep]
            for k, arr in self.persistent.items():
                self.persistent[k] = arr[keep]
            self.nf = self.nb = None
            self._stale = True
        return lost

    def in_original_order(self, arr: np.ndarray, fill=np.nan) -> np.ndarray:
        """Per-particle values in the scene's original particle order (lost ones: fill)."""
        out = np.full((self.scene.n_fluid,) + arr.shape[1:], fill, dtype=np.float64)
        out[self.ids] = arr
        return out

    def pair_counts(self) -> tuple[int, int]:
        """(fluid-fluid, fluid-wall) pairs of the current lists, the self pairs included
        (counted once per list build)."""
        if self._pairs[0] != self.lists_version:
            nb = 0 if self.nb is None else self.nb.pairs()
            self._pairs = (self.lists_version, self.nf.pairs(), nb)
        return self._pairs[1], self._pairs[2]

    def nbytes(self) -> int:
        total = 0
        for a in (self.x, self.v, self.ids, self.rho, self.p, self.xb, self.psi, self.vb,
                  self.wall_no_slip, self.x_ref):
            total += a.nbytes
        for a in self.persistent.values():
            total += a.nbytes
        for nb in (self.nf, self.nb):
            if nb is not None:
                total += nb.idx.nbytes + nb.cnt.nbytes + getattr(nb, "start", nb.cnt[:0]).nbytes
        if self.grid is not None:
            total += self.grid.cell_start.nbytes + self.grid.order.nbytes
        total += self._scratch.nbytes
        return total


class PhaseTimer:
    """Accumulates wall time per named phase (neighbour search, density, ...)."""

    def __init__(self):
        self.seconds: dict[str, float] = {}
        self._t = 0.0
        self._name = None

    def start(self, name: str) -> None:
        now = time.perf_counter()
        if self._name is not None:
            self.seconds[self._name] = self.seconds.get(self._name, 0.0) + now - self._t
        self._name = name
        self._t = now

    def stop(self) -> None:
        if self._name is not None:
            self.start("_")
            self.seconds.pop("_", None)
            self._name = None

    @property
    def current(self) -> str:
        """The running phase ("other" between phases)."""
        return self._name or "other"


def make_fluid(scene: Scene, rho0: float, gravity: float,
               body_force: tuple[float, ...] | None = None) -> Fluid:
    """The fluid constants of a scene: gravity [m/s^2] along -y, none in a scene without
    gravity (``Scene.gravity`` False, whatever the run's value), plus the body force per
    unit mass ``body_force`` [m/s^2] (dim components; None or zero: none, the gravity
    vector exactly as without it)."""
    g = np.zeros(3)
    if scene.gravity:
        g[1] = -gravity
    if body_force is not None and any(body_force):
        g[: len(body_force)] += np.asarray(body_force, dtype=np.float64)
    if not (scene.dx > 0 and scene.h > 0 and math.isfinite(scene.h)):
        raise LpsphError("scene has a non-positive spacing or smoothing length")
    if scene.period is None:
        return Fluid(scene.dim, scene.dx, scene.h, rho0, g)
    period = np.zeros(3)
    period[: scene.dim] = scene.period
    lo = np.zeros(3)
    if scene.period_lo is not None:
        lo[: scene.dim] = scene.period_lo
    return Fluid(scene.dim, scene.dx, scene.h, rho0, g, period, lo)
