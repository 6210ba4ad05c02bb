"""Scenes built to the geometry of an experiment, with the experiment's pressure sensors
(docs/validation.md, wall pressure). Registered in ``scenes.SCENES`` when ``lpsph.inputs``
is imported.

A scene's sensors sit on a wall face (``Scene.wall_sensors``, with the unit normal into
the fluid ``Scene.wall_sensor_normal``); every run of the scene records them as
``sensor_pressure_<k>`` [Pa] (``lpsph.run.probes.WallSensors``): the Shepard-normalised
fluid pressure at the sensor moved ``sensor_offset`` dx into the fluid. ``sensor_heights``
[m] (heights above the floor y = 0, separated by ';') sets them, so further sensors on the
same wall are ``--set sensor_heights=...``; ``probe_pressure`` adds points anywhere.
"""

from __future__ import annotations

import numpy as np

from lpsph import LpsphError
from lpsph.inputs.geometry import box_walls, lattice, wall_layers
from lpsph.inputs.params import Param, parse_points
from lpsph.inputs.scenes import Scene, SceneDef, boundary_param, cell_count, check_positive, h_param, register


def parse_heights(text: str, name: str, wall_height: float) -> list[float]:
    """'y1; y2; ...' [m] -> heights above the floor, each in [0, wall_height]."""
    ys = [p[0] for p in parse_points(text, 1, "sensor_heights")]
    for y in ys:
        if not 0.0 <= y <= wall_height:
            raise LpsphError(f"{name}: sensor height {y:g} m is outside the wall (0 to "
                             f"{wall_height:g} m)")
    return ys


def _fits(name: str, column_length: float, column_height: float, tank_length: float,
          tank_height: float) -> None:
    if tank_length < column_length * (1 - 1e-9) or tank_height < column_height * (1 - 1e-9):
        raise LpsphError(f"{name}: the tank ({tank_length:g} x {tank_height:g} m) is smaller "
                         f"than the column ({column_length:g} x {column_height:g} m)")


def dam_break_buchner_2d(res: float, column_height: float, column_width: float,
                         tank_length: float, tank_height: float, particles_high: int,
                         sensor_heights: str, sensor_offset: float, h_over_dx: float,
                         boundary: str) -> Scene:
    """2D dam break of Buchner (2002; B. Buchner, Green water on ship-type offshore
    structures, PhD thesis, TU Delft; the set-up of Zhou et al. 1999 and Colagrossi &
    Landrini 2003): a column 2H wide (x) and H high (y), H = 0.6 m, at rest against the left
    wall x = 0 of a tank 5.366H = 3.22 m long; no lid. Sensor on the right wall x = W at
    height 0.2H = 0.12 m (data: ``lpsph/data/buchner_2002_wall_pressure_2d.csv``).

    Measured quantity: P = p / (rho0 g H) against T = t sqrt(g / H) at the sensor.

    Lattice: dx = H / (particles_high res) (30 at resolution 1: dx = 0.02 m, 60 x 30 = 1,800
    fluid particles), h = h_over_dx dx (1.2, as dam_break_2d). The wall height (default 3H
    = 1.8 m) is not the experiment's: it is high enough that the run-up on the far wall
    stays in the tank. The scene height for the Tait stiffness is H."""
    check_positive(column_height=column_height, column_width=column_width,
                   tank_length=tank_length, tank_height=tank_height,
                   particles_high=particles_high, h_over_dx=h_over_dx)
    _fits("dam_break_buchner_2d", column_width, column_height, tank_length, tank_height)
    ny = max(1, int(round(particles_high * res)))
    dx = column_height / ny
    nx = cell_count(column_width, dx)
    nt = max(nx, cell_count(tank_length, dx))
    nh = max(ny, cell_count(tank_height, dx))
    W = nt * dx
    ys = parse_heights(sensor_heights, "dam_break_buchner_2d", nh * dx)
    xf = lattice((0.0, 0.0), (nx, ny), dx)
    xb = box_walls((0.0, 0.0), (nt, nh), dx, nh, wall_layers(h_over_dx, boundary))
    return Scene("dam_break_buchner_2d", 2, dx, h_over_dx * dx, xf, xb, height=ny * dx,
                 domain_lo=np.array([0.0, 0.0]), domain_hi=np.array([W, 2 * nh * dx]),
                 boundary_model=boundary,
                 wall_sensors=np.array([[W, y] for y in ys]).reshape(-1, 2),
                 wall_sensor_normal=np.array([-1.0, 0.0]), sensor_offset=sensor_offset,
                 attrs=dict(column_width=nx * dx, column_height=ny * dx, tank_length=W,
                            tank_height=nh * dx, wall_x=0.0, sensor_wall_x=W))


def dam_break_lobovsky_3d(res: float, column_height: float, column_length: float,
                          tank_length: float, tank_width: float, tank_height: float,
                          particles_high: int, sensor_heights: str, sensor_offset: float,
                          h_over_dx: float, boundary: str) -> Scene:
    """3D dam break of Lobovsky, Botia-Vera, Castellana, Mas-Soler & Souto-Iglesias (2014,
    J. Fluids Struct. 48, 407, doi:10.1016/j.jfluidstructs.2014.03.009; the SPHERIC
    benchmark 10 tank): a column H = 0.3 m high and 0.6 m long (x), filling the tank's
    0.15 m width (z), at rest against the wall x = 0 of a tank 1.61 m long and 0.6 m high
    (no lid); the floor at y = 0 (y up), the tank centred at z = 0. The paper's four sensors
    sit on the downstream wall x = L on its centre line z = 0 at heights 3, 15, 30 and 80 mm
    (data of the sensor at 3 mm: ``lpsph/data/lobovsky_2014_wall_pressure_3mm.csv``).

    Measured quantity: P = p / (rho0 g H) against T = t sqrt(g / H) at each sensor.

    Lattice: dx = H / (particles_high res) (20 at resolution 1: dx = 0.015 m, 40 x 20 x 10
    = 8,000 fluid particles), h = h_over_dx dx (1.0, as the other 3D scenes). The width and
    the tank length are whole numbers of spacings (the nearest to the given sizes). The
    scene height for the Tait stiffness is H."""
    check_positive(column_height=column_height, column_length=column_length,
                   tank_length=tank_length, tank_width=tank_width, tank_height=tank_height,
                   particles_high=particles_high, h_over_dx=h_over_dx)
    _fits("dam_break_lobovsky_3d", column_length, column_height, tank_length, tank_height)
    ny = max(1, int(round(particles_high * res)))
    dx = column_height / ny
    nx = cell_count(column_length, dx)
    nt = max(nx, cell_count(tank_length, dx))
    nz = cell_count(tank_width, dx)
    nh = max(ny, cell_count(tank_height, dx))
    L, B = nt * dx, nz * dx
    lo = (0.0, 0.0, -0.5 * B)
    ys = parse_heights(sensor_heights, "dam_break_lobovsky_3d", nh * dx)
    xf = lattice(lo, (nx, ny, nz), dx)
    xb = box_walls(lo, (nt, nh, nz), dx, nh, wall_layers(h_over_dx, boundary))
    return Scene("dam_break_lobovsky_3d", 3, dx, h_over_dx * dx, xf, xb, height=ny * dx,
                 domain_lo=np.array([0.0, 0.0, lo[2]]),
                 domain_hi=np.array([L, 2 * nh * dx, -lo[2]]), boundary_model=boundary,
                 wall_sensors=np.array([[L, y, 0.0] for y in ys]).reshape(-1, 3),
                 wall_sensor_normal=np.array([-1.0, 0.0, 0.0]), sensor_offset=sensor_offset,
                 attrs=dict(column_length=nx * dx, column_height=ny * dx, tank_length=L,
                            tank_width=B, tank_height=nh * dx, wall_x=0.0, sensor_wall_x=L))


def _sensor_params(heights: str, where: str) -> dict:
    return {
        "sensor_heights": Param("sensor_heights", str, heights, "m", "heights above the "
                                  f"floor of the pressure sensors on {where}, separated by ';' "
                                  "(recorded as sensor_pressure_<k>)"),
        "sensor_offset": Param("sensor_offset", float, 0.5, "dx", "the sensors' probe points "
                               "lie this many particle spacings from the wall face into the "
                               "fluid (0: on the face)", nonneg=True),
    }


register(SceneDef(
    "dam_break_buchner_2d", 2, dam_break_buchner_2d,
    {
        "column_height": Param("column_height", float, 0.6, "m", "water column height H",
                               positive=True),
        "column_width": Param("column_width", float, 1.2, "m", "water column width (2H)",
                              positive=True),
        "tank_length": Param("tank_length", float, 3.2196, "m", "tank length (5.366H)",
                             positive=True),
        "tank_height": Param("tank_height", float, 1.8, "m", "side-wall height (3H; not the "
                             "experiment's)", positive=True),
        "particles_high": Param("particles_high", int, 30, "1",
                                "particles across the column height at resolution 1",
                                positive=True),
        **_sensor_params("0.12", "the right wall (default 0.2H)"),
        "h_over_dx": h_param(),
        "boundary": boundary_param(),
    },
    "2D dam break of Buchner (2002): column 2H x H, H = 0.6 m, tank 5.366H; pressure at 0.2H "
    "on the far wall",
))
register(SceneDef(
    "dam_break_lobovsky_3d", 3, dam_break_lobovsky_3d,
    {
        "column_height": Param("column_height", float, 0.3, "m", "water column height H",
                               positive=True),
        "column_length": Param("column_length", float, 0.6, "m", "water column length in x",
                               positive=True),
        "tank_length": Param("tank_length", float, 1.61, "m", "tank length in x",
                             positive=True),
        "tank_width": Param("tank_width", float, 0.15, "m", "tank width in z (the column fills "
                            "it)", positive=True),
        "tank_height": Param("tank_height", float, 0.6, "m", "side-wall height", positive=True),
        "particles_high": Param("particles_high", int, 20, "1",
                                "particles across the column height at resolution 1",
                                positive=True),
        **_sensor_params("0.003;0.015;0.03;0.08", "the downstream wall's centre line"),
        "h_over_dx": h_param(1.0),
        "boundary": boundary_param(),
    },
    "3D dam break of Lobovsky et al. (2014): column 0.6 x 0.3 m across a 0.15 m wide tank "
    "1.61 m long; sensors at 3, 15, 30, 80 mm on the downstream wall",
))
