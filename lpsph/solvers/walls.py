"""Wall models: how the wall particles enter the pressure force, one type per model.

The wall term of the symmetric pressure force (``sph.pressure_accel``) is

    a_i += - sum_b Psi_b (bfac p_i/rho_i^2 + p_b/rho_w^2) grad W_ib     [m/s^2]

over the wall neighbours b of fluid particle i (Psi_b [kg] the wall masses, p_b [Pa] the
wall pressures, rho_w [kg/m^3] their density). A wall model decides bfac and p_b:

* ``adami`` (Adami, Hu & Adams 2012, J. Comput. Phys. 231, 7057, eq. 27): p_b extrapolated
  from the fluid with the hydrostatic head (``wall_pressure_adami``), rho_w = rho0,
  bfac = 1: the wall pushes back as fluid would;
* ``akinci`` (Akinci et al. 2012): p_b = 0, bfac = 1, the fluid particle's own pressure
  counted once (the term derivable from the SPH Lagrangian, energy-conserving);
* ``mirrored``: p_b = 0, bfac = 2 (p_b = p_i, rho_b = rho_i in the symmetric form).

Each model is a type with its own state and cache, chosen by name from ``WALL_MODELS``, in
the spirit of TrixiParticles.jl's boundary models (a boundary model carries its own
pressure rule and the cache that rule needs). A solver holds one (``Solver.walls``) and
never asks which: it calls ``prepare`` after every neighbour update, ``update`` before every
pressure pass and hands ``bundle(state)`` to the kernels. The Adami model keeps its
extrapolated wall pressures and the wall-to-fluid lists it extrapolates over (the transpose
of the state's fluid-to-wall lists, rebuilt when those change); the other two keep the zero
wall pressures of their term.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from lpsph._jit import njit, pjit
from lpsph.core.bundles import Viscosity, Walls
from lpsph.core.kernels import w_cubic
from lpsph.core.neighbors import CSRNeighbors
from lpsph.core.sph import pair_offset
from lpsph.core.state import Fluid, State
from lpsph.core.wall_velocity import (
    viscosity_wall_morris,
    wall_ghost_velocity,
    wall_velocity_divergence,
)


@pjit
def wall_pressure_adami(xb, wf, x, rho, p, g, consts, out):
    """Extrapolated wall pressure of Adami, Hu & Adams 2012 (J. Comput. Phys. 231, 7057,
    eq. 27) for static walls (wall acceleration a_w = 0), clamped at 0 [Pa]:

        p_w = (sum_f p_f W_wf + g . sum_f rho_f (x_w - x_f) W_wf) / sum_f W_wf

    over the fluid neighbours f of wall particle w (wall-to-fluid lists ``wf``, compressed
    rows); g = (g0, g1, g2) [m/s^2]. A wall particle below the fluid (x_w - x_f along g)
    carries the fluid's pressure plus the hydrostatic head between them. No fluid neighbour:
    p_w = 0.
    """
    wf_start, wf_idx, wf_cnt = wf.start, wf.idx, wf.cnt
    g0, g1, g2 = g
    inv_h, sig = consts.inv_h, consts.sig
    s2 = 4.0 / (inv_h * inv_h)
    for w in prange(xb.shape[0]):
        sw = 0.0
        sp = 0.0
        xw0 = xb[w, 0]
        xw1 = xb[w, 1]
        xw2 = xb[w, 2]
        for k in range(wf_start[w], wf_start[w] + wf_cnt[w]):
            f = wf_idx[k]
            d0, d1, d2, r2 = pair_offset(xw0, xw1, xw2, x, f, consts)
            if r2 < s2:
                wk = w_cubic(math.sqrt(r2), inv_h, sig)
                sw += wk
                sp += (p[f] + rho[f] * (g0 * d0 + g1 * d1 + g2 * d2)) * wk
        q = sp / sw if sw > 0.0 else 0.0
        out[w] = q if q > 0.0 else 0.0


@njit
def transpose_csr(rows, n_cols, out):
    """The transpose of compressed rows ``rows`` (row i -> columns idx[start[i]:start[i] +
    cnt[i]]): for each column c, the rows that hold it, in increasing row order, into the
    compressed rows ``out`` (start, cnt (n_cols,) and idx (>= sum cnt), filled in place;
    serial, O(pairs))."""
    start, idx, cnt = rows.start, rows.idx, rows.cnt
    t_start, t_idx, t_cnt = out.start, out.idx, out.cnt
    for c in range(n_cols):
        t_cnt[c] = 0
    for i in range(start.shape[0]):
        for k in range(start[i], start[i] + cnt[i]):
            t_cnt[idx[k]] += 1
    s = 0
    for c in range(n_cols):
        t_start[c] = s
        s += t_cnt[c]
        t_cnt[c] = 0
    for i in range(start.shape[0]):
        for k in range(start[i], start[i] + cnt[i]):
            c = idx[k]
            t_idx[t_start[c] + t_cnt[c]] = i
            t_cnt[c] += 1


def wall_fluid_lists(state: State, wf: CSRNeighbors | None) -> CSRNeighbors:
    """For each wall particle its fluid neighbours (compressed rows: the transpose of the
    state's fluid-to-wall lists ``state.nb``, same pairs), into wf where it is large enough
    (else new arrays)."""
    nw = state.n_wall
    nnz = int(state.nb.cnt.sum())
    if wf is None or wf.cnt.shape[0] != nw or wf.idx.shape[0] < nnz:
        wf = CSRNeighbors(np.zeros(nw, np.int64), np.zeros(max(nnz, 1) + nnz // 4, np.int32),
                          np.zeros(nw, np.int32))
    transpose_csr(state.nb, nw, wf)
    return wf


class WallModel:
    """A wall model without wall pressures (p_b = 0); ``bfac`` [1] its factor on p_i."""

    name = ""
    bfac = 1.0

    def __init__(self, fluid: Fluid):
        self.fluid = fluid
        self.inv_rho_w2 = 0.0  # 1/rho_w^2 [m^6/kg^2]: 0, the term has no wall pressure
        self.pw = np.zeros(0)  # wall pressures p_b [Pa]: zero for this model

    def initialize(self, state: State) -> None:
        """The model's arrays for the walls of this state."""
        if self.pw.shape[0] != state.n_wall:
            self.pw = np.zeros(state.n_wall)

    def prepare(self, state: State) -> None:
        """After a neighbour update: what the model derives from the lists (nothing here)."""

    def update(self, state: State, x: np.ndarray, rho: np.ndarray, p: np.ndarray,
               gravity: bool = True) -> None:
        """Before a pressure pass from the fluid pressures p [Pa] at x [m] with densities rho
        [kg/m^3]: the wall pressures (none here). gravity False: leave out the hydrostatic
        part (for pressure increments)."""

    def bundle(self, state: State) -> Walls:
        """The kernels' wall bundle: the state's fluid-wall data with this model's wall
        pressures and coefficients (one pressure per wall particle: the kernels read them
        without bounds checks)."""
        if self.pw.shape[0] != state.n_wall:
            self.initialize(state)
        return state.walls(self.pw, self.inv_rho_w2, self.bfac)

    def nbytes(self) -> int:
        return self.pw.nbytes

    def attrs(self) -> dict:
        return {"wall_pressure": self.name, "wall_pressure_bfac": self.bfac}


class Akinci(WallModel):
    """Akinci et al. (2012): the fluid particle's own pressure, counted once (bfac = 1)."""

    name = "akinci"
    bfac = 1.0


class Mirrored(WallModel):
    """The wall mirrors the fluid particle (p_b = p_i, rho_b = rho_i): bfac = 2."""

    name = "mirrored"
    bfac = 2.0


class Adami(WallModel):
    """Adami, Hu & Adams (2012): wall pressures extrapolated from the fluid (module
    docstring), rho_w = rho0, bfac = 1. Its cache: the wall pressures ``pw`` [Pa] and the
    wall-to-fluid lists ``wf`` (for each wall particle its fluid neighbours, compressed rows:
    the transpose of ``state.nb``, same pairs), rebuilt when the state's lists change."""

    name = "adami"
    bfac = 1.0

    def __init__(self, fluid: Fluid):
        super().__init__(fluid)
        self.inv_rho_w2 = 1.0 / fluid.rho0**2  # wall density rho_w = rho0
        self.wf: CSRNeighbors | None = None
        self._version = -1  # state.lists_version the lists wf were built at

    def initialize(self, state: State) -> None:
        super().initialize(state)
        self._version = -1

    def prepare(self, state: State) -> None:
        """The wall-to-fluid lists of the current fluid-to-wall lists (when those changed)."""
        if self._version == state.lists_version or state.nb is None:
            return
        self.wf = wall_fluid_lists(state, self.wf)
        self._version = state.lists_version

    def update(self, state, x, rho, p, gravity=True):
        if self.pw.shape[0] != state.n_wall:
            self.initialize(state)
        self.prepare(state)  # (done already after the neighbour update of a step)
        if self.wf is None:
            return
        f = self.fluid
        g = f.g if gravity else (0.0, 0.0, 0.0)
        wall_pressure_adami(state.xb, self.wf, x, rho, p, g, f.consts, self.pw)

    def nbytes(self) -> int:
        wf = self.wf
        lists = 0 if wf is None else wf.start.nbytes + wf.idx.nbytes + wf.cnt.nbytes
        return super().nbytes() + lists


# the wall models by the names of the ``wall_pressure`` parameter
WALL_MODELS: dict[str, type[WallModel]] = {"adami": Adami, "akinci": Akinci, "mirrored": Mirrored}


def make_wall_model(name: str, fluid: Fluid) -> WallModel:
    """The wall model ``name`` (a key of WALL_MODELS) for this fluid."""
    return WALL_MODELS[name](fluid)


class WallVelocity:
    """The walls' velocities in the viscous and continuity terms (``lpsph.core.wall_velocity``,
    docs/walls.md): for the no-slip walls the ghost velocities v_b = 2 u_b - v~_b
    (Adami, Hu & Adams 2012, eq. 22-23) and the fluid-wall viscous term in Morris's form;
    for the moving walls (u_b != 0) their part of the velocity divergence. Its cache: the
    ghost velocities ``vg`` (n_wall, 3) [m/s] and the wall-to-fluid lists ``wf`` (rebuilt
    when the state's lists change). A state without no-slip or moving walls never gets here
    (``Solver.nonpressure`` and the IISPH/DFSPH divergence ask ``state.has_no_slip`` and
    ``state.walls_move`` first)."""

    def __init__(self, fluid: Fluid):
        self.fluid = fluid
        self.vg = np.zeros((0, 3))
        self.wf: CSRNeighbors | None = None
        self._version = -1

    def ghost_velocities(self, state: State) -> np.ndarray:
        """The ghost velocities [m/s] of the state's walls from the fluid velocities v(t)."""
        if self._version != state.lists_version or self.wf is None:
            self.wf = wall_fluid_lists(state, self.wf)
            self._version = state.lists_version
        if self.vg.shape[0] != state.n_wall:
            self.vg = np.zeros((state.n_wall, 3))
        wall_ghost_velocity(state.xb, self.wf, state.x, state.v, state.vb, state.wall_no_slip,
                            self.fluid.consts, self.vg)
        return self.vg

    def add_viscosity(self, state: State, walls: Walls, visc: Viscosity, out: np.ndarray) -> None:
        """out += the no-slip walls' viscous term of x, v, rho (time t) [m/s^2]
        (``viscosity_wall_morris``; visc the solver's viscosity bundle)."""
        vg = self.ghost_velocities(state)
        f = self.fluid
        viscosity_wall_morris(state.x, state.v, state.rho, walls, vg, state.wall_no_slip,
                              f.consts, visc, float(f.rho0), out)

    def divergence(self, state: State, walls: Walls, out: np.ndarray) -> None:
        """out_i = sum_b Psi_b u_b . grad W_ib at x(t) [kg/(m^3 s)]
        (``wall_velocity_divergence``): what the moving walls take off D rho_i / Dt."""
        wall_velocity_divergence(state.x, walls, state.vb, self.fluid.consts, out)

    def nbytes(self) -> int:
        wf = self.wf
        lists = 0 if wf is None else wf.start.nbytes + wf.idx.nbytes + wf.cnt.nbytes
        return self.vg.nbytes + lists
