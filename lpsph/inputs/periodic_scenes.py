"""Periodic scenes: a box of fluid at rest, periodic on the axes its ``periodic`` parameter
names (docs/periodic.md). Registered in ``scenes.SCENES`` when ``lpsph.inputs`` is imported.
"""

from __future__ import annotations

import numpy as np

from lpsph import LpsphError
from lpsph.inputs.params import Param
from lpsph.inputs.scenes import Scene, SceneDef, lattice, register

PERIODIC_2D = ("none", "x", "y", "xy")
PERIODIC_3D = ("none", "x", "y", "z", "xy", "xz", "yz", "xyz")


def periodic_axes(text: str, dim: int) -> np.ndarray:
    """The periodic axes of a ``periodic`` parameter ("none", "x", "xy", ...) as (dim,)
    flags; LpsphError for an axis the dimension does not have."""
    s = str(text).strip().lower()
    flags = np.zeros(dim, bool)
    if s == "none":
        return flags
    for a in s:
        k = "xyz".find(a)
        if k < 0 or k >= dim:
            raise LpsphError(f"periodic axes must be letters of {'xyz'[:dim]!r} or none, got {text!r}")
        flags[k] = True
    return flags


def periodic_box(name: str, dim: int, res: float, length: float, dx: float,
                 h_over_dx: float, periodic: str) -> Scene:
    """A box of resting fluid, ``length`` [m] on every side, on the cell-centred lattice of
    spacing about dx / res [m] (a whole number of spacings across), h = ``h_over_dx`` dx,
    without walls and without gravity, periodic on the axes named by ``periodic``. Along a
    periodic axis the lattice continues across the seam unchanged, so every particle has
    the lattice's full neighbourhood and the fluid stays at rest at the lattice density;
    along the other axes it has a free surface. The sound speed of the Tait stiffness and
    the artificial viscosity is 10 m/s (no gravity to size it)."""
    for key, val in (("length", length), ("dx", dx), ("h_over_dx", h_over_dx)):
        if not val > 0:
            raise LpsphError(f"{key} must be positive, got {val}")
    flags = periodic_axes(periodic, dim)
    n = max(1, int(round(length * res / dx)))
    d = length / n
    xf = lattice((0.0,) * dim, (n,) * dim, d)
    per = flags.any()
    return Scene(name, dim, d, h_over_dx * d, xf, np.zeros((0, dim)), height=length,
                 domain_lo=np.zeros(dim), domain_hi=np.full(dim, n * d), sound_speed=10.0,
                 gravity=False, period=np.where(flags, n * d, 0.0) if per else None,
                 period_lo=np.zeros(dim) if per else None,
                 attrs=dict(box_length=n * d, periodic=str(periodic)))


def periodic_box_2d(res: float, length: float, dx: float, h_over_dx: float,
                    periodic: str) -> Scene:
    """``periodic_box`` in 2D (a square)."""
    return periodic_box("periodic_box_2d", 2, res, length, dx, h_over_dx, periodic)


def periodic_box_3d(res: float, length: float, dx: float, h_over_dx: float,
                    periodic: str) -> Scene:
    """``periodic_box`` in 3D (a cube)."""
    return periodic_box("periodic_box_3d", 3, res, length, dx, h_over_dx, periodic)


def _params(dx: float, choices: tuple, default: str) -> dict:
    return {
        "length": Param("length", float, 0.3, "m", "box side length", positive=True),
        "dx": Param("dx", float, dx, "m", "particle spacing at resolution 1", positive=True),
        "h_over_dx": Param("h_over_dx", float, 1.2, "1", "smoothing length over particle "
                           "spacing (kernel support 2h)", positive=True),
        "periodic": Param("periodic", str, default, "", "periodic axes: none or the axis "
                          f"letters ({', '.join(choices)})", choices=choices),
    }


register(SceneDef(
    "periodic_box_2d", 2, periodic_box_2d, _params(0.01, PERIODIC_2D, "xy"),
    "2D box of fluid at rest, no walls or gravity, periodic on the chosen axes",
))
register(SceneDef(
    "periodic_box_3d", 3, periodic_box_3d, _params(0.02, PERIODIC_3D, "xyz"),
    "3D box of fluid at rest, no walls or gravity, periodic on the chosen axes",
))
