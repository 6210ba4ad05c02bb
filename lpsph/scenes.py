"""Scenes: pure functions from geometry parameters to initial particles (PHYSICS.md section 6).

Conventions (recorded in every run's attributes):
* y is up; gravity points along -y.
* Fluid particles sit on a square/cubic lattice of spacing dx at cell centres, so a column
  of n particles fills exactly n dx.
* Solid walls are boundary particles on the same lattice continued outside the wall face
  (the first layer half a spacing outside, so the fluid-wall particle distance is dx).
  ``boundary = "filled"`` (default) uses enough layers to fill the kernel support with
  V_b = dx^d; ``boundary = "akinci"`` one layer with Akinci et al. (2012) volumes
  V_b = 1 / sum_k W_bk. Measured here (2D dam break, h = dx): a resting fluid row next to a
  one-layer Akinci wall is 7.5 % too dense (corner 12.8 %; 15.7 % at h = 1.2 dx), which makes
  PCISPH diverge in its first step, while filled layers give the lattice density to 0.1 %.
  Walls exist only where the fluid can reach: no lid.
* ``resolution`` is a linear factor: dx = dx_default / resolution, so particle counts scale
  as resolution^d. Scenes may define named resolutions (e.g. "33k").
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import LpsphError
from .params import Param


@dataclass
class Scene:
    name: str
    dim: int
    dx: float  # initial particle spacing [m]
    h: float  # smoothing length [m]
    x_fluid: np.ndarray  # (n, dim) [m]
    x_boundary: np.ndarray  # (nb, dim) [m]
    height: float  # scene height H for the Tait stiffness [m]
    domain_lo: np.ndarray  # (dim,) fluid must stay inside [lo, hi] (+ margin) [m]
    domain_hi: np.ndarray
    v_fluid: np.ndarray | None = None  # (n, dim) [m/s]
    boundary_model: str = "filled"  # "filled" (V_b = dx^d) or "akinci" (V_b = 1/sum W)
    attrs: dict = field(default_factory=dict)  # geometry in metres, for the NetCDF

    @property
    def n_fluid(self) -> int:
        return self.x_fluid.shape[0]

    @property
    def n_boundary(self) -> int:
        return self.x_boundary.shape[0]


@dataclass
class SceneDef:
    name: str
    dim: int
    build: Callable[..., Scene]
    params: dict[str, Param]
    description: str
    named_resolutions: dict[str, float] = field(default_factory=dict)

    def resolution_factor(self, text) -> float:
        s = str(text).strip()
        if s in self.named_resolutions:
            return self.named_resolutions[s]
        try:
            f = float(s)
        except ValueError:
            names = ", ".join(self.named_resolutions) or "none"
            raise LpsphError(
                f"resolution must be a positive number or a named resolution of {self.name} "
                f"({names}), got {text!r}") from None
        if not (f > 0 and math.isfinite(f)):
            raise LpsphError(f"resolution must be positive, got {text!r}")
        return f

    def check_resolution(self, text) -> None:
        self.resolution_factor(text)

    def make(self, resolution="1", **overrides) -> Scene:
        kw = {k: p.default for k, p in self.params.items()}
        kw.update(overrides)
        return self.build(self.resolution_factor(resolution), **kw)


def lattice(lo, counts, dx) -> np.ndarray:
    """Cell-centred lattice points lo + (i + 1/2) dx, i < counts, in len(lo) dimensions."""
    axes = [lo[k] + (np.arange(counts[k]) + 0.5) * dx for k in range(len(lo))]
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1)


def wall_layers(h_over_dx: float, model: str) -> int:
    """Boundary layers: ``filled`` uses enough layers to fill the kernel support seen from
    the first fluid row (layer k sits k dx from it; W vanishes at 2h); ``akinci`` one."""
    if model == "akinci":
        return 1
    return max(1, int(math.ceil(2.0 * h_over_dx - 1e-9)) - 1)


def box_walls(lo, counts, dx, wall_height_cells, layers=1, lid=False) -> np.ndarray:
    """Boundary particles in ``layers`` layers around a box of counts[k] cells of size dx
    from lo, at the cell centres just outside the box (indices -layers..-1 and
    counts[k]..counts[k]+layers-1, corners filled). The side walls rise wall_height_cells
    cells above the floor (axis 1 is up); no lid unless asked.
    """
    dim = len(lo)
    ranges = []
    for k in range(dim):
        top = wall_height_cells if k == 1 else counts[k]
        extra = layers if (k != 1 or lid) else 0
        ranges.append(np.arange(-layers, top + extra))
    mesh = np.meshgrid(*ranges, indexing="ij")
    idx = np.stack([m.ravel() for m in mesh], axis=1)
    on = np.zeros(idx.shape[0], bool)
    for k in range(dim):
        hi = wall_height_cells if k == 1 else counts[k]
        on |= idx[:, k] < 0
        if k != 1 or lid:
            on |= idx[:, k] >= hi
    idx = idx[on]
    return np.asarray(lo)[None, :] + (idx + 0.5) * dx


def _check_positive(**kw):
    for k, v in kw.items():
        if not v > 0:
            raise LpsphError(f"scene parameter {k} must be positive, got {v}")


def dam_break_2d(res: float, column_width: float, column_height: float, tank_width: float,
                 tank_height: float, particles_across: int, h_over_dx: float,
                 boundary: str) -> Scene:
    """2D dam break: a column a wide and 2a high (n^2 = 2, Martin & Moyce 1952; Koshizuka &
    Oka 1996) against the left wall x = 0 of a tank 4a wide. Defaults a = 0.323 m so that the
    scene height H = 2a = 0.646 m reproduces the paper's B = 1.81e5 Pa at eta = 1 %; 48 x 96 =
    4,608 fluid particles (the paper: 4,639; the aspect ratio 2 admits no closer count)."""
    _check_positive(column_width=column_width, column_height=column_height,
                    tank_width=tank_width, tank_height=tank_height, h_over_dx=h_over_dx)
    nx = max(1, int(round(particles_across * res)))
    dx = column_width / nx
    ny = max(1, int(round(column_height / dx)))
    nt = max(nx, int(round(tank_width / dx)))
    nh = max(ny, int(round(tank_height / dx)))
    xf = lattice((0.0, 0.0), (nx, ny), dx)
    xb = box_walls((0.0, 0.0), (nt, nh), dx, nh, wall_layers(h_over_dx, boundary))
    W = nt * dx
    return Scene("dam_break_2d", 2, dx, h_over_dx * dx, xf, xb, height=ny * dx,
                 domain_lo=np.array([0.0, 0.0]), domain_hi=np.array([W, 2 * nh * dx]),
                 boundary_model=boundary,
                 attrs=dict(column_width=nx * dx, column_height=ny * dx, tank_width=W,
                            tank_height=nh * dx, wall_x=0.0))


def hydrostatic_2d(res: float, width: float, depth: float, tank_height: float, dx: float,
                   h_over_dx: float, boundary: str) -> Scene:
    """2D resting tank: fluid of the given depth filling a tank of the given width.
    The pressure at depth z must approach rho0 g z."""
    _check_positive(width=width, depth=depth, tank_height=tank_height, dx=dx)
    d = dx / res
    nx = max(1, int(round(width / d)))
    ny = max(1, int(round(depth / d)))
    nh = max(ny, int(round(tank_height / d)))
    xf = lattice((0.0, 0.0), (nx, ny), d)
    xb = box_walls((0.0, 0.0), (nx, nh), d, nh, wall_layers(h_over_dx, boundary))
    return Scene("hydrostatic_2d", 2, d, h_over_dx * d, xf, xb, height=ny * d,
                 domain_lo=np.array([0.0, 0.0]), domain_hi=np.array([nx * d, 2 * nh * d]),
                 boundary_model=boundary, attrs=dict(tank_width=nx * d, fluid_depth=ny * d, tank_height=nh * d))


def _h(default=1.2):
    return Param("h_over_dx", float, default, "1", "smoothing length over particle spacing "
                 "(kernel support 2h)", positive=True)


def _bnd():
    return Param("boundary", str, "filled", "", "wall model: filled (layers filling the "
                 "support, V_b = dx^d) or akinci (one layer, V_b = 1/sum W)",
                 choices=("filled", "akinci"))


SCENES: dict[str, SceneDef] = {}


def register(sdef: SceneDef) -> SceneDef:
    SCENES[sdef.name] = sdef
    return sdef


register(SceneDef(
    "dam_break_2d", 2, dam_break_2d,
    {
        "column_width": Param("column_width", float, 0.323, "m", "water column width a",
                              positive=True),
        "column_height": Param("column_height", float, 0.646, "m", "water column height (2a)",
                               positive=True),
        "tank_width": Param("tank_width", float, 1.292, "m", "tank width (4a)", positive=True),
        "tank_height": Param("tank_height", float, 1.292, "m", "side-wall height",
                             positive=True),
        "particles_across": Param("particles_across", int, 48, "1",
                                  "particles across the column at resolution 1", positive=True),
        "h_over_dx": _h(),
        "boundary": _bnd(),
    },
    "2D dam break, column a x 2a in a tank 4a wide (paper Table 1, Table 2)",
))
register(SceneDef(
    "hydrostatic_2d", 2, hydrostatic_2d,
    {
        "width": Param("width", float, 0.6, "m", "tank width", positive=True),
        "depth": Param("depth", float, 0.2, "m", "water depth", positive=True),
        "tank_height": Param("tank_height", float, 0.3, "m", "side-wall height", positive=True),
        "dx": Param("dx", float, 0.01, "m", "particle spacing at resolution 1", positive=True),
        "h_over_dx": _h(),
        "boundary": _bnd(),
    },
    "2D resting tank (hydrostatic pressure check)",
))


def build_scene(name: str, resolution="1", **params) -> Scene:
    if name not in SCENES:
        raise LpsphError(f"unknown scene {name!r}; choose from {', '.join(SCENES)}")
    return SCENES[name].make(resolution, **params)
