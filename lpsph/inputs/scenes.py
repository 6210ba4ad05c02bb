"""Scenes: pure functions from geometry parameters to initial particles (docs/physics.md, scenes).

Conventions (recorded in every run's attributes):
* y is up; gravity points along -y.
* Fluid particles sit on a square/cubic lattice of spacing dx at cell centres, so a column
  of n particles fills exactly n dx.
* Solid walls are boundary particles on the same lattice continued outside the wall face
  (the first layer half a spacing outside, so the fluid-wall particle distance is dx).
  ``boundary = "filled"`` (default) uses the layers that fill the kernel support and one more with
  V_b = dx^d; ``boundary = "akinci"`` one layer with Akinci et al. (2012) volumes
  V_b = 1 / sum_k W_bk. Measured here (2D dam break, h = dx): a resting fluid row next to a
  one-layer Akinci wall is 7.5 % too dense (corner 12.8 %; 15.7 % at h = 1.2 dx), which makes
  PCISPH diverge in its first step, while filled layers give the lattice density to 0.1 %.
  Walls exist only where the fluid can reach: no lid.
* ``resolution`` is a linear factor: dx = dx_default / resolution, so particle counts scale
  as resolution^d. Scenes may define named resolutions (e.g. "33k").
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from lpsph import LpsphError
from lpsph.inputs.geometry import box_walls, lattice, wall_layers
from lpsph.inputs.params import Param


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
    # (n,) [m^2/s^2] initial pressure over the rest density (the state's p is rho0 times
    # it, rho0 the run's); None: p = 0
    p_over_rho0: np.ndarray | None = None
    boundary_model: str = "filled"  # "filled" (V_b = dx^d) or "akinci" (V_b = 1/sum W)
    attrs: dict = field(default_factory=dict)  # geometry in metres, for the NetCDF
    # [m/s] the sound speed of the artificial viscosity and the Tait stiffness; None: from the
    # gravity, c_s = sqrt(2 g H / eta) (a scene without gravity gives its own)
    sound_speed: float | None = None
    gravity: bool = True  # False: the scene has no gravity (g = 0 whatever the run's gravity)
    # True: fluid may leave over the walls' top (a splash out of an open tank), so only the
    # losses through a wall or the floor count towards max_lost_fraction; False (every scene
    # now): a loss by any route counts
    open_domain: bool = False
    # (dim,) [m] periodic box length per axis, 0: not periodic; None: no periodic axis. A
    # periodic axis k wraps the box [period_lo_k, period_lo_k + period_k) (lpsph.core.periodic)
    period: np.ndarray | None = None
    period_lo: np.ndarray | None = None  # (dim,) [m] lower corner of the periodic box
    # (nb, dim) [m/s] the prescribed velocity of each wall particle (a wall sliding along
    # itself, the particles stay where they are); None: every wall at rest (docs/walls.md)
    v_boundary: np.ndarray | None = None
    # (nb,) bool: True where a wall particle is no-slip (the viscous term sees its ghost
    # velocity), False free-slip (no viscous wall term); None: every wall free-slip
    boundary_no_slip: np.ndarray | None = None
    # (k, dim) [m] pressure sensors on a wall face, recorded by every run of the scene as
    # sensor_pressure_<k> (lpsph.run.probes.WallSensors); None: no sensors
    wall_sensors: np.ndarray | None = None
    wall_sensor_normal: np.ndarray | None = None  # (dim,) unit normal of that wall, into the fluid
    sensor_offset: float = 0.5  # [dx] the sensors' probe points lie this far into the fluid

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
    # the scene's own defaults of run parameters: (scene parameters, run parameters) ->
    # {name: value}, applied by ``config.resolve`` to the parameters a run does not set
    # (a verification case's viscosity from its Reynolds number, its signed pressure)
    run_defaults: Callable[[dict, dict], dict] | None = None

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

    def estimate(self, resolution, params: dict) -> tuple[float, float]:
        """(fluid, boundary) particles of the scene at ``resolution`` with ``params`` (the
        scene parameters), without allocating them: built exactly at a factor up to 1,
        beyond it the build at 1 scaled by factor^dim (fluid) and factor^(dim-1) (walls)."""
        f = self.resolution_factor(resolution)
        kw = {k: p.default for k, p in self.params.items()}
        kw.update(params)
        nf, nb = _counts(self.build, min(f, 1.0), tuple(sorted(kw.items())))
        if f > 1:
            nf, nb = nf * f**self.dim, nb * f ** (self.dim - 1)
        return nf, nb

    def check_particles(self, resolution, params: dict) -> None:
        """Refuse a resolution that leaves fewer than MIN_FLUID fluid particles (of a scene
        that has that many at resolution 1: a stress scene of one particle is what it is),
        or gives more particles than this machine's memory holds at BYTES_PER_PARTICLE each
        (before any allocation)."""
        nf, nb = self.estimate(resolution, params)
        if nf < MIN_FLUID and self.estimate("1", params)[0] >= MIN_FLUID:
            raise LpsphError(f"resolution {resolution} gives too few fluid particles "
                             f"({nf:.0f}) in {self.name}; a run needs at least {MIN_FLUID}")
        need = (nf + nb) * BYTES_PER_PARTICLE
        mem = _memory_bytes()
        if mem is not None and need > mem:
            raise LpsphError(f"resolution {resolution} gives too many particles for "
                             f"{self.name} (about {nf + nb:.3g}: at least {_size(need)} at "
                             f"{BYTES_PER_PARTICLE} bytes each; this machine has "
                             f"{_size(mem)} of memory)")

    def make(self, resolution="1", **overrides) -> Scene:
        kw = {k: p.default for k, p in self.params.items()}
        kw.update(overrides)
        return self.build(self.resolution_factor(resolution), **kw)


MIN_FLUID = 10  # the fewest fluid particles of a run (fewer is no fluid: no neighbourhood)
BYTES_PER_PARTICLE = 1024  # [bytes] a low estimate of a run's memory per particle: state,
# neighbour lists, solver arrays (the 1M-particle 3D runs of docs/benchmarks.md use more)


@functools.lru_cache(maxsize=256)
def _counts(build, factor: float, params: tuple) -> tuple[int, int]:
    """(fluid, boundary) particle counts of the scene ``build`` makes at ``factor``."""
    try:
        sc = build(factor, **dict(params))
    except MemoryError:
        raise LpsphError("the scene is too large to build with these parameters (out of "
                         "memory)") from None
    return sc.n_fluid, sc.n_boundary


def _memory_bytes() -> int | None:
    """This machine's physical memory [bytes], or None when it cannot be told."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return None


def _size(nbytes: float) -> str:
    for unit, k in (("EiB", 60), ("PiB", 50), ("TiB", 40), ("GiB", 30), ("MiB", 20)):
        if nbytes >= 2**k:
            return f"{nbytes / 2**k:.3g} {unit}"
    return f"{nbytes / 1024:.3g} KiB"


def _check_fits(scene: str, **kw):
    """A tank smaller than its water column would be widened to the column in silence:
    refuse it (kw: name=(value, the column's value, what it is))."""
    for k, (v, column, what) in kw.items():
        if v < column * (1 - 1e-9):
            raise LpsphError(f"{scene}: {k} {v:g} m is less than the {what} {column:g} m "
                             "(the water would not fit)")


def check_positive(**kw):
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
    check_positive(column_width=column_width, column_height=column_height,
                    tank_width=tank_width, tank_height=tank_height, h_over_dx=h_over_dx)
    _check_fits("dam_break_2d", tank_width=(tank_width, column_width, "column's width"),
                tank_height=(tank_height, column_height, "column's height"))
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
                   h_over_dx: float, boundary: str, walls: str = "free_slip") -> Scene:
    """2D resting tank: fluid of the given depth filling a tank of the given width.
    The pressure at depth z must approach rho0 g z. ``walls``: the wall type of the whole
    tank (``WALL_TYPES``)."""
    check_positive(width=width, depth=depth, tank_height=tank_height, dx=dx)
    d = dx / res
    nx = max(1, int(round(width / d)))
    ny = max(1, int(round(depth / d)))
    nh = max(ny, int(round(tank_height / d)))
    xf = lattice((0.0, 0.0), (nx, ny), d)
    xb = box_walls((0.0, 0.0), (nx, nh), d, nh, wall_layers(h_over_dx, boundary))
    return Scene("hydrostatic_2d", 2, d, h_over_dx * d, xf, xb, height=ny * d,
                 domain_lo=np.array([0.0, 0.0]), domain_hi=np.array([nx * d, 2 * nh * d]),
                 boundary_model=boundary, attrs=dict(tank_width=nx * d, fluid_depth=ny * d, tank_height=nh * d),
                 boundary_no_slip=no_slip_flags(xb, walls))


# ---------------------------------------------------------------------------------------------
# 3D scenes. The tank is centred at x = z = 0 with its floor at y = 0 (y is up); h = dx.


def _ball(centre, radius, dx) -> np.ndarray:
    """Points of a cubic lattice of spacing dx, symmetric about ``centre``, inside the ball."""
    m = int(math.floor(radius / dx - 1e-9))
    k = np.arange(-m, m + 1) * dx
    mesh = np.meshgrid(k, k, k, indexing="ij")
    off = np.stack([g.ravel() for g in mesh], axis=1)
    off = off[(off**2).sum(axis=1) <= radius**2 * (1 + 1e-12)]
    return np.asarray(centre, dtype=np.float64)[None, :] + off


def cell_count(length: float, dx: float) -> int:
    return max(1, int(round(length / dx)))


def _centred_cells(length: float, dx: float, inner: int) -> int:
    """Cells across a tank of about ``length`` that holds ``inner`` centred cells on the same
    lattice (the tank count has the parity of ``inner``)."""
    return inner + 2 * max(0, int(round((length / dx - inner) / 2)))


def _pool_tank(name, res, dx0, width, depth, wall_height, h_over_dx, boundary):
    """A square tank width x width centred at x = z = 0, filled to ``depth``: returns
    (dx, n cells across, fluid cells deep, wall cells high, lo, pool particles, walls)."""
    dx = dx0 / res
    n = cell_count(width, dx)
    nd = cell_count(depth, dx)
    nh = max(nd, cell_count(wall_height, dx))
    lo = (-0.5 * n * dx, 0.0, -0.5 * n * dx)
    xf = lattice(lo, (n, nd, n), dx)
    xb = box_walls(lo, (n, nh, n), dx, nh, wall_layers(h_over_dx, boundary))
    return dx, n, nd, nh, lo, xf, xb


def _drop_scene(name, res, dx0, tank_width, pool_depth, wall_height, drop_radius, drop_top,
                h_over_dx, boundary) -> Scene:
    check_positive(tank_width=tank_width, pool_depth=pool_depth, wall_height=wall_height,
                    drop_radius=drop_radius, drop_top=drop_top, dx=dx0, h_over_dx=h_over_dx)
    dx, n, nd, nh, lo, xpool, xb = _pool_tank(name, res, dx0, tank_width, pool_depth,
                                              wall_height, h_over_dx, boundary)
    W = n * dx
    if 2 * drop_radius > W - 2 * dx:
        raise LpsphError(f"{name}: drop diameter {2 * drop_radius:g} m does not fit the tank "
                         f"({W:g} m)")
    yc = drop_top - drop_radius
    if yc - drop_radius < nd * dx + dx:
        raise LpsphError(f"{name}: the drop (bottom at {yc - drop_radius:g} m) must start above "
                         f"the pool surface ({nd * dx:g} m)")
    xdrop = _ball((0.0, yc, 0.0), drop_radius, dx)
    xf = np.concatenate([xpool, xdrop])
    top = max(drop_top, nh * dx)
    return Scene(name, 3, dx, h_over_dx * dx, xf, xb, height=drop_top,
                 domain_lo=np.array([lo[0], 0.0, lo[2]]),
                 domain_hi=np.array([-lo[0], 2 * top, -lo[2]]),
                 boundary_model=boundary,
                 attrs=dict(tank_width=W, tank_depth_z=W, wall_height=nh * dx,
                            pool_depth=nd * dx, drop_radius=drop_radius,
                            drop_centre_y=yc, drop_top=drop_top,
                            n_pool=int(xpool.shape[0]), n_drop=int(xdrop.shape[0])))


def water_drop_3d(res: float, tank_width: float, pool_depth: float, wall_height: float,
                  drop_radius: float, drop_top: float, dx: float, h_over_dx: float,
                  boundary: str) -> Scene:
    """3D water drop (paper Fig. 6): a sphere of water of radius 0.11 m, its top at 0.792 m,
    released at rest above the centre of a pool 0.3 m deep in a tank 0.6 x 0.6 m (x, z;
    walls 0.6 m high, no lid). dx = 0.01 m: pool 60 x 30 x 60 = 108,000 + sphere 5,569 =
    113,569 fluid particles. H = 0.792 m gives the paper's B = 2.22e5 Pa at eta = 1 %."""
    return _drop_scene("water_drop_3d", res, dx, tank_width, pool_depth, wall_height,
                       drop_radius, drop_top, h_over_dx, boundary)


def drop_splash_3d(res: float, tank_width: float, pool_depth: float, wall_height: float,
                   drop_radius: float, drop_top: float, dx: float, h_over_dx: float,
                   boundary: str) -> Scene:
    """3D drop splash (water crown): a sphere of radius 0.1 m, its top at 0.85 m (it falls
    0.25 m onto the surface, about 2.2 m/s at impact), into a deep pool 0.4 m deep in a tank
    0.68 x 0.68 m (walls 0.8 m high, no lid). dx = 0.01 m: pool 68 x 40 x 68 = 184,960 +
    sphere 4,163 = 189,123 fluid particles."""
    return _drop_scene("drop_splash_3d", res, dx, tank_width, pool_depth, wall_height,
                       drop_radius, drop_top, h_over_dx, boundary)


def double_dam_break_3d(res: float, tank_width: float, column_width: float,
                        column_height: float, wall_height: float, dx: float, h_over_dx: float,
                        boundary: str) -> Scene:
    """3D double dam break: two columns 0.3 x 0.48 x 0.3 m (x, y, z) in opposite corners
    (-x, -z) and (+x, +z) of a tank 1 x 1 m (walls 0.96 m high, no lid). dx = 0.01 m:
    2 x 30 x 48 x 30 = 86,400 fluid particles; H = 0.48 m."""
    check_positive(tank_width=tank_width, column_width=column_width,
                    column_height=column_height, wall_height=wall_height, dx=dx,
                    h_over_dx=h_over_dx)
    d = dx / res
    n = cell_count(tank_width, d)
    c = cell_count(column_width, d)
    ch = cell_count(column_height, d)
    if 2 * c > n:
        raise LpsphError("double_dam_break_3d: two columns do not fit across the tank")
    nh = max(ch, cell_count(wall_height, d))
    lo = (-0.5 * n * d, 0.0, -0.5 * n * d)
    a = lattice(lo, (c, ch, c), d)
    b = lattice((lo[0] + (n - c) * d, 0.0, lo[2] + (n - c) * d), (c, ch, c), d)
    xf = np.concatenate([a, b])
    xb = box_walls(lo, (n, nh, n), d, nh, wall_layers(h_over_dx, boundary))
    W = n * d
    return Scene("double_dam_break_3d", 3, d, h_over_dx * d, xf, xb, height=ch * d,
                 domain_lo=np.array([lo[0], 0.0, lo[2]]),
                 domain_hi=np.array([-lo[0], 2 * nh * d, -lo[2]]), boundary_model=boundary,
                 attrs=dict(tank_width=W, tank_depth_z=W, wall_height=nh * d,
                            column_width=c * d, column_height=ch * d))


def dam_break_3d(res: float, tank_length: float, tank_height: float, tank_width: float,
                 column_size: float, particles_across: int, h_over_dx: float, boundary: str,
                 lid: bool) -> Scene:
    """3D dam break: a tank 4 x 3 x 1.5 m (x in [-2, 2], y in [0, 3], z in [-0.75, 0.75])
    with a 1 m cube of water on the floor against the wall x = -2 m, centred in z.
    48^3 = 110,592 fluid particles at resolution 1 (dx = 1/48 m); "small" is 31^3 = 29,791
    (dx = 1/31 m; the tank is then 47 cells = 1.516 m across z so that the cube stays on
    the wall lattice and centred). Walls 3 m high, no lid unless ``lid``. H = 1 m."""
    check_positive(tank_length=tank_length, tank_height=tank_height, tank_width=tank_width,
                    column_size=column_size, h_over_dx=h_over_dx)
    _check_fits("dam_break_3d", **{k: (v, column_size, "column_size") for k, v in
                                   (("tank_length", tank_length), ("tank_height", tank_height),
                                    ("tank_width", tank_width))})
    c = max(1, int(round(particles_across * res)))
    d = column_size / c
    nx = max(c, cell_count(tank_length, d))
    ny = max(c, cell_count(tank_height, d))
    nz = max(c, _centred_cells(tank_width, d, c))
    lo = (-0.5 * nx * d, 0.0, -0.5 * nz * d)
    xf = lattice((lo[0], 0.0, -0.5 * c * d), (c, c, c), d)
    xb = box_walls(lo, (nx, ny, nz), d, ny, wall_layers(h_over_dx, boundary), lid=lid)
    return Scene("dam_break_3d", 3, d, h_over_dx * d, xf, xb, height=c * d,
                 domain_lo=np.array([lo[0], 0.0, lo[2]]),
                 domain_hi=np.array([-lo[0], (ny if lid else 2 * ny) * d, -lo[2]]),
                 boundary_model=boundary,
                 attrs=dict(tank_length=nx * d, tank_height=ny * d, tank_width=nz * d,
                            column_size=c * d, wall_x=lo[0], lid=int(lid)))


def hydrostatic_3d(res: float, width: float, depth: float, tank_height: float, dx: float,
                   h_over_dx: float, boundary: str, walls: str = "free_slip") -> Scene:
    """3D resting tank: water ``depth`` deep filling a square tank ``width`` across
    (default 0.2 x 0.2 x 0.2 m at dx = 0.01 m: 8,000 fluid particles). The pressure at
    depth z must approach rho0 g z. ``walls``: the wall type of the whole tank."""
    check_positive(width=width, depth=depth, tank_height=tank_height, dx=dx,
                    h_over_dx=h_over_dx)
    d, n, nd, nh, lo, xf, xb = _pool_tank("hydrostatic_3d", res, dx, width, depth, tank_height,
                                          h_over_dx, boundary)
    return Scene("hydrostatic_3d", 3, d, h_over_dx * d, xf, xb, height=nd * d,
                 domain_lo=np.array([lo[0], 0.0, lo[2]]),
                 domain_hi=np.array([-lo[0], 2 * nh * d, -lo[2]]), boundary_model=boundary,
                 attrs=dict(tank_width=n * d, fluid_depth=nd * d, tank_height=nh * d),
                 boundary_no_slip=no_slip_flags(xb, walls))


# the wall types of the viscous term (docs/walls.md): free_slip adds no viscous wall term
# (every wall before wall types existed), no_slip the ghost velocity of Adami et al. 2012
WALL_TYPES = ("free_slip", "no_slip")


def no_slip_flags(xb: np.ndarray, walls: str) -> np.ndarray | None:
    """``Scene.boundary_no_slip`` for walls of one type: True for every wall particle of xb
    with walls = no_slip; None (every wall free-slip) with free_slip."""
    if walls not in WALL_TYPES:
        raise LpsphError(f"walls must be one of {', '.join(WALL_TYPES)}, got {walls!r}")
    return np.ones(xb.shape[0], bool) if walls == "no_slip" else None


def walls_param(default="free_slip"):
    return Param("walls", str, default, "", "wall type of the viscous term: free_slip (no "
                 "viscous wall term) or no_slip (Adami et al. 2012 ghost velocity; needs mu > 0 "
                 "to act, viscosity_form = morris)", choices=WALL_TYPES)


def h_param(default=1.2):
    return Param("h_over_dx", float, default, "1", "smoothing length over particle spacing "
                 "(kernel support 2h)", positive=True)


def boundary_param():
    return Param("boundary", str, "filled", "", "wall model: filled (layers filling the "
                 "support, V_b = dx^d) or akinci (one layer, V_b = 1/sum W)",
                 choices=("filled", "akinci"))


def _resting_tank(width: float, width_help: str, h_over_dx: Param) -> dict:
    """The parameters of a resting tank (hydrostatic_2d, hydrostatic_3d): width [m] its
    default tank width, 0.2 m of water, 0.3 m walls, dx 0.01 m at resolution 1."""
    return {
        "width": Param("width", float, width, "m", width_help, positive=True),
        "depth": Param("depth", float, 0.2, "m", "water depth", positive=True),
        "tank_height": Param("tank_height", float, 0.3, "m", "side-wall height", positive=True),
        "dx": Param("dx", float, 0.01, "m", "particle spacing at resolution 1", positive=True),
        "h_over_dx": h_over_dx,
        "boundary": boundary_param(),
        "walls": walls_param(),
    }


# the scene registry: one parameter table per scene (name, unit, default, help). The tables
# are data and repeat the same shape (tank sizes, dx, h/dx, boundary) by design.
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
        "h_over_dx": h_param(),
        "boundary": boundary_param(),
    },
    "2D dam break, column a x 2a in a tank 4a wide (paper Table 1, Table 2)",
))
register(SceneDef(
    "hydrostatic_2d", 2, hydrostatic_2d,
    _resting_tank(0.6, "tank width", h_param()),
    "2D resting tank (hydrostatic pressure check)",
))


# [m/s^2] the gravity a scene uses to size itself (the jet's Tait height); the run's own
# gravity is the run parameter ``gravity``
G_SIZING = 9.81


def jet_2d(res: float, jet_width: float, jet_height: float, speed: float, gap: float, dx: float,
           h_over_dx: float, boundary: str) -> Scene:
    """2D fast jet against a wall (stress test): a block jet_width x jet_height on the floor
    of a tank, moving at ``speed`` [m/s] in +x towards the right wall ``gap`` away. The scene
    height for the Tait stiffness is H = max(jet_height, speed^2 / (2 g0)), g0 = 9.81 m/s^2,
    so c_s = sqrt(2 g0 H / eta) >= speed / sqrt(eta) (10 x speed at eta = 1 %)."""
    check_positive(jet_width=jet_width, jet_height=jet_height, speed=speed, gap=gap, dx=dx)
    d = dx / res
    nx, ny, ng = cell_count(jet_width, d), cell_count(jet_height, d), cell_count(gap, d)
    nt, nh = nx + ng, max(4 * ny, cell_count(2 * jet_height, d))
    xf = lattice((0.0, 0.0), (nx, ny), d)
    v = np.zeros_like(xf)
    v[:, 0] = speed
    xb = box_walls((0.0, 0.0), (nt, nh), d, nh, wall_layers(h_over_dx, boundary))
    return Scene("jet_2d", 2, d, h_over_dx * d, xf, xb,
                 height=max(ny * d, speed**2 / (2 * G_SIZING)), domain_lo=np.array([0.0, 0.0]),
                 domain_hi=np.array([nt * d, 2 * nh * d]), v_fluid=v, boundary_model=boundary,
                 attrs=dict(jet_width=nx * d, jet_height=ny * d, jet_speed=speed,
                            wall_x=nt * d, tank_height=nh * d))


register(SceneDef(
    "jet_2d", 2, jet_2d,
    {
        "jet_width": Param("jet_width", float, 0.1, "m", "jet block width", positive=True),
        "jet_height": Param("jet_height", float, 0.05, "m", "jet block height", positive=True),
        "speed": Param("speed", float, 5.0, "m/s", "initial jet speed towards the wall",
                       positive=True),
        "gap": Param("gap", float, 0.15, "m", "distance from the jet front to the wall",
                     positive=True),
        "dx": Param("dx", float, 0.005, "m", "particle spacing at resolution 1", positive=True),
        "h_over_dx": h_param(),
        "boundary": boundary_param(),
    },
    "2D fast jet (block at 5 m/s) hitting a wall (stress test)",
))

def _drop_params(width, depth, wall, radius, top):
    return {
        "tank_width": Param("tank_width", float, width, "m", "tank width in x and z",
                            positive=True),
        "pool_depth": Param("pool_depth", float, depth, "m", "pool water depth", positive=True),
        "wall_height": Param("wall_height", float, wall, "m", "side-wall height", positive=True),
        "drop_radius": Param("drop_radius", float, radius, "m", "drop (sphere) radius",
                             positive=True),
        "drop_top": Param("drop_top", float, top, "m",
                          "height of the top of the drop (also the scene height H)",
                          positive=True),
        "dx": Param("dx", float, 0.01, "m", "particle spacing at resolution 1", positive=True),
        "h_over_dx": h_param(1.0),
        "boundary": boundary_param(),
    }


# named resolutions: linear factors giving about the named fluid count
register(SceneDef(
    "water_drop_3d", 3, water_drop_3d, _drop_params(0.6, 0.3, 0.6, 0.11, 0.792),
    "3D water drop: sphere r = 0.11 m falling into a 0.3 m pool, tank 0.6 x 0.6 m (Fig. 6)",
    named_resolutions={"33k": 2 / 3, "74k": 0.8667, "113k": 1.0},
))
register(SceneDef(
    "double_dam_break_3d", 3, double_dam_break_3d,
    {
        "tank_width": Param("tank_width", float, 1.0, "m", "tank width in x and z",
                            positive=True),
        "column_width": Param("column_width", float, 0.3, "m", "column width in x and z",
                              positive=True),
        "column_height": Param("column_height", float, 0.48, "m", "column height",
                               positive=True),
        "wall_height": Param("wall_height", float, 0.96, "m", "side-wall height", positive=True),
        "dx": Param("dx", float, 0.01, "m", "particle spacing at resolution 1", positive=True),
        "h_over_dx": h_param(1.0),
        "boundary": boundary_param(),
    },
    "3D double dam break: two columns 0.3 x 0.48 x 0.3 m in opposite corners of a 1 x 1 m tank",
))
register(SceneDef(
    "drop_splash_3d", 3, drop_splash_3d, _drop_params(0.68, 0.4, 0.8, 0.1, 0.85),
    "3D drop splash: sphere r = 0.1 m into a deep 0.4 m pool, tank 0.68 x 0.68 m (water crown)",
))
register(SceneDef(
    "hydrostatic_3d", 3, hydrostatic_3d,
    _resting_tank(0.2, "tank width in x and z", h_param(1.0)),
    "3D resting tank 0.2 x 0.2 x 0.2 m (hydrostatic pressure check)",
))
register(SceneDef(
    "dam_break_3d", 3, dam_break_3d,
    {
        "tank_length": Param("tank_length", float, 4.0, "m", "tank length in x", positive=True),
        "tank_height": Param("tank_height", float, 3.0, "m", "side-wall height", positive=True),
        "tank_width": Param("tank_width", float, 1.5, "m", "tank width in z", positive=True),
        "column_size": Param("column_size", float, 1.0, "m", "edge of the water cube",
                             positive=True),
        "particles_across": Param("particles_across", int, 48, "1",
                                  "particles along the cube edge at resolution 1", positive=True),
        "h_over_dx": h_param(1.0),
        "boundary": boundary_param(),
        "lid": Param("lid", bool, False, "", "close the tank with a lid at tank_height"),
    },
    "3D dam break: 1 m cube against the wall x = -2 m of a 4 x 3 x 1.5 m tank",
    named_resolutions={"small": 31 / 48},
))


def build_scene(name: str, resolution="1", **params) -> Scene:
    if name not in SCENES:
        raise LpsphError(f"unknown scene {name!r}; choose from {', '.join(SCENES)}")
    return SCENES[name].make(resolution, **params)
