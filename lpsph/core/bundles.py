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
  dimension (``Fluid.consts``);
* ``Viscosity``: the artificial and Laplacian viscosity parameters.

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


class Viscosity(NamedTuple):
    """Viscosity parameters of ``sph.viscosity_accel`` and ``sph.wcsph_accel``."""

    alpha: float  # artificial viscosity (Monaghan 1992) [1]
    c_s: float  # sound speed of the artificial viscosity [m/s]
    mu: float  # dynamic viscosity of the Laplacian term [Pa s]


def constants(m: float, h: float, sig: float, dim: int) -> Constants:
    """``Constants`` with the types every kernel is compiled for (floats and an int)."""
    return Constants(float(m), float(h), 1.0 / float(h), float(sig), int(dim))


def no_walls(n: int) -> Walls:
    """A ``Walls`` bundle without wall particles for n fluid particles (free fluid)."""
    return Walls(np.zeros(n, np.int64), np.zeros(1, np.int32), np.zeros(n, np.int32),
                 np.zeros((0, 3)), np.zeros(0), np.zeros(0), 0.0, 1.0)
