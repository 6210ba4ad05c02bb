"""The named bundles the numba kernels take in place of long argument lists.

A pair kernel reads ``density_summation(x, nf, walls, consts, out)``: its neighbour lists, its
wall data and its constants each travel as one named tuple, so two swapped arrays cannot go
unnoticed and no kernel takes more than 10 arguments. The bundles:

* ``Neighbors`` (``lpsph.core.neighbors``): the fluid-fluid lists, fixed-stride rows
  ``idx[i, :cnt[i]]`` (``State.nf``); ``CSRNeighbors``: compressed rows (the fluid-wall lists
  ``State.nb``, the wall-fluid lists of the Adami wall model); ``Grid``: the cell lattice;
* ``Walls``: the fluid-wall lists with the wall particles' positions, volumes and pressures
  and the wall model's two coefficients (``State.walls``);
* ``Constants``: particle mass, smoothing length, 1/h, the kernel normalisation and the
  dimension (``Fluid.consts``); ``PeriodicConstants`` the same with the periodic box of a
  periodic scene, whose type makes every pair term take the minimum image
  (``lpsph.core.periodic``);
* ``Viscosity``: the artificial and Laplacian viscosity parameters;
* ``PairData``: the kernel gradients of a step's fixed pairs, computed once per step for the
  solvers that iterate at fixed positions (IISPH and DFSPH, ``lpsph.solvers.pairs``).

They are ``typing.NamedTuple`` classes at module level: numba types them by their fields
(one compiled specialisation per field-type combination), caches the compiled kernels with
``cache=True`` (the class pickles by its importable name), and passes tuples to the
``parallel=True`` loops element by element. One restriction, seen with numba 0.68: an array
written inside a ``prange`` loop through a tuple argument (``rows.cnt[i] = k``) loses the
write (a serial loop keeps it). So the bundles carry inputs; outputs are separate
arguments, and a kernel that fills a bundle's arrays binds them to local names before its
``prange`` loop (``idx, cnt = rows.idx, rows.cnt``), where writes land. Every kernel's
reference test would see a lost write.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Walls(NamedTuple):
    """The wall particles as a fluid particle's neighbours: fluid particle i's wall
    neighbours are ``idx[start[i]:start[i] + cnt[i]]`` (indices into the wall arrays).

    The wall term of the pressure force (``sph.pressure_accel``) is
    - sum_b psi_b (bfac p_i/rho_i^2 + pw_b inv_rho_w2) grad W_ib; ``bfac`` and ``inv_rho_w2``
    are the wall model's (``lpsph.solvers.walls``), ``pw`` its wall pressures (zeros for the
    models without)."""

    start: np.ndarray  # (n,) int64 first wall neighbour of each fluid particle
    idx: np.ndarray  # (>= nnz,) int32 wall particle indices
    cnt: np.ndarray  # (n,) int32 number of wall neighbours of each fluid particle
    xb: np.ndarray  # (n_wall, 3) wall positions [m]
    psi: np.ndarray  # (n_wall,) wall masses Psi_b = rho0 V_b [kg] (2D: kg per metre)
    pw: np.ndarray  # (n_wall,) wall pressures p_b [Pa]
    inv_rho_w2: float  # 1 / rho_w^2 [m^6/kg^2] of the wall pressures (0: none)
    bfac: float  # [1] factor on the fluid particle's own p_i/rho_i^2 in the wall term


class Constants(NamedTuple):
    """The constants of the kernel sums (``lpsph.core.kernels``)."""

    m: float  # particle mass [kg] (2D: kg per metre of depth)
    h: float  # smoothing length [m]
    inv_h: float  # 1/h [1/m]
    sig: float  # cubic spline normalisation sigma_d [m^-d]
    dim: int  # 2 or 3


class PeriodicConstants(NamedTuple):
    """``Constants`` of a periodic scene: the same fields, then the period per axis. A kernel
    reads its constants by name, so it takes either; ``sph.pair_offset`` takes the minimum
    image (``lpsph.core.periodic.min_image``) with this one and compiles to the plain
    difference with ``Constants`` (chosen by the type when the kernel compiles)."""

    m: float  # particle mass [kg] (2D: kg per metre of depth)
    h: float  # smoothing length [m]
    inv_h: float  # 1/h [1/m]
    sig: float  # cubic spline normalisation sigma_d [m^-d]
    dim: int  # 2 or 3
    # box length L_k per axis [m] and 1/L_k [1/m], 0: not periodic (scalars, not tuples:
    # numba's parallel loops do not take a tuple nested in a bundle, measured with 0.68)
    period_x: float
    period_y: float
    period_z: float
    inv_period_x: float
    inv_period_y: float
    inv_period_z: float

    @property
    def period(self) -> tuple[float, float, float]:
        return self.period_x, self.period_y, self.period_z

    @property
    def inv_period(self) -> tuple[float, float, float]:
        return self.inv_period_x, self.inv_period_y, self.inv_period_z


class Viscosity(NamedTuple):
    """Viscosity parameters of ``sph.viscosity_accel`` and ``solvers.wcsph.wcsph_accel``."""

    alpha: float  # artificial viscosity (Monaghan 1992) [1]
    c_s: float  # sound speed of the artificial viscosity [m/s]
    mu: float  # dynamic viscosity of the Laplacian term [Pa s]


class PairData(NamedTuple):
    """The kernel gradients of a step's pairs at the positions x(t) they were computed at
    (``lpsph.solvers.pairs``), as F(r) with grad_i W_ij = F(r_ij) (x_i - x_j): the fluid
    pairs in the order of the fixed-stride rows, packed without their rows' unused slots, the
    wall pairs in the walls' compressed rows.

    Fluid particle i's k-th fluid neighbour ``nf.idx[i, k]`` has F(r_ij) at ``f[off[i] + k]``;
    its wall neighbour ``walls.idx[k]`` has Psi_b F(r_ib) at ``fw[k]``. ``f`` and ``fw`` are
    float32 or float64 (the ``pair_data`` option). ``gb`` is the wall sum G_b,i = sum_b Psi_b
    grad_i W_ib in float64.

    The passes that visit each fluid pair once (``lpsph.solvers.pairs.rate_pairs``) read row i
    from ``nf.k0[i]`` on, its neighbours j > i (``neighbors.Neighbors``). ``slabs`` are the
    first particles of the grid's slabs, one cell thick across the slowest axis of the cell
    order, so every such j lies in i's slab or the next; ``slab_wrap`` is 1 where that axis
    is periodic (a j > i of the first slab may then lie in the last), 0 otherwise."""

    off: np.ndarray  # (n,) int64 first entry of particle i's fluid pairs in f
    f: np.ndarray  # (>= pairs,) F(r_ij) [m^-(d+2)]
    fw: np.ndarray  # (>= wall pairs,) Psi_b F(r_ib) [kg m^-(d+2)] (2D: per metre)
    gb: np.ndarray  # (n, 3) float64 G_b,i [kg m^-(d+1)]
    slabs: np.ndarray  # (slabs + 1,) int64 first particle of each slab, then n
    slab_wrap: int  # 1: the slab axis is periodic (``pairs.slab_starts``), 0: it is not


class Predictor(NamedTuple):
    """The symplectic Euler predictor a pressure pass ends with (``lpsph.solvers.pairs``):
    v* = v + dt (a + a_p), x* = x + dt v* for the pass's pressure acceleration a_p."""

    x: np.ndarray  # (n, 3) positions x(t) [m]
    v: np.ndarray  # (n, 3) velocities v(t) [m/s]
    a: np.ndarray  # (n, 3) the other accelerations [m/s^2], or (0, 3): none
    dt: float  # time step [s]


def constants(m: float, h: float, sig: float, dim: int,
              period=None) -> Constants | PeriodicConstants:
    """``Constants`` with the types every kernel is compiled for (floats and an int); with a
    ``period`` (3,) [m] that has a periodic axis (L_k > 0), ``PeriodicConstants``."""
    if period is None or not any(float(p) > 0.0 for p in period):
        return Constants(float(m), float(h), 1.0 / float(h), float(sig), int(dim))
    box = tuple(float(p) for p in period)
    inv = tuple(1.0 / p if p > 0.0 else 0.0 for p in box)
    return PeriodicConstants(float(m), float(h), 1.0 / float(h), float(sig), int(dim), *box, *inv)


def no_walls(n: int) -> Walls:
    """A ``Walls`` bundle without wall particles for n fluid particles (free fluid)."""
    return Walls(np.zeros(n, np.int64), np.zeros(1, np.int32), np.zeros(n, np.int32),
                 np.zeros((0, 3)), np.zeros(0), np.zeros(0), 0.0, 1.0)
