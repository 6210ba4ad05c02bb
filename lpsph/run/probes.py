"""Probes: point measurements recorded in the NetCDF time series of a run.

An *observer* measures one or more scalars of the particle state after every step. Each has
``variables`` (name -> (units, long_name)), ``sample(state) -> {name: float}`` and
``attrs()`` (NetCDF global attributes describing it). ``make_observers(cfg, scene, fluid)``
builds the observers a run asks for:

* ``probe_pressure`` = "X,Y[,Z]; ..." (one point per probe, scene coordinates in metres, as
  many coordinates as the scene has dimensions): variables ``probe_pressure_<k>`` [Pa],
  the Shepard-normalised SPH interpolation of the particle pressures at the point::

      p(x) = sum_j (m / rho_j) p_j W(x - x_j, h) / sum_j (m / rho_j) W(x - x_j, h)

  over the fluid particles j (cubic spline, support 2h; Shepard 1968, the normalisation of
  Randles & Libersky 1996), NaN when no fluid particle is within 2h. The normalisation
  removes the kernel deficiency next to walls and the free surface (no wall particles enter:
  their pressure is the mirrored fluid pressure).
* ``probe_height`` = "X[,Z]; ..." (a horizontal position; y is up): variables
  ``probe_height_<k>`` [m], the free-surface height above the floor y = 0: the highest fluid
  particle centre within horizontal distance h of the position, plus dx/2 (a particle
  centre sits half a spacing below the surface it represents, so a resting column of n
  particles reads n dx), NaN when the column is empty. A drop or spray particle above the
  bulk inside the column counts as surface.
* ``sensor_pressure_<k>`` [Pa], automatically for a scene with wall sensors
  (``Scene.wall_sensors``: the experiment scenes, ``lpsph.inputs.experiment_scenes``): a
  sensor sits on a wall face, where the fluid fills only half of a kernel support, and the
  wall particles carry a pressure only with the Adami wall model (the others give p_b = 0).
  So the sensor reads the fluid: the Shepard-normalised pressure above at the sensor moved
  ``Scene.sensor_offset`` dx (0.5) along the wall's normal into the fluid, onto the centre
  line of the first fluid row. The normalisation makes the half-empty support a weighted
  mean of the fluid particles within 2h of that point (for every solver and wall model
  alike); a mean taken up to 2h from the wall reads a little less than the face's pressure
  while the pressure falls away from the wall (at an impact), which is part of what the
  probe's radius 2h does to a peak (docs/validation.md).
* ``front_position`` [m], automatically for the dam-break scenes (dam_break_2d,
  dam_break_3d): the distance of the surge front from the wall the column starts against
  (x = ``wall_x``, the fluid flows towards +x). The particles in the floor band
  y < 2h (those that interact with the floor) are sorted by x and walked from the wall
  outward; the walk stops at the first gap wider than the kernel support 2h (particles that
  far apart do not interact, so what lies beyond is detached spray, not the surge). The
  front is the last particle reached plus dx/2, minus wall_x; initially it is the column
  width. A few stray particles ahead of the front therefore do not move it.

The pressure, density and positions are those at the end of the step (WCSPH's pressure is
the one evaluated at the start of the step, an O(dt) lag).
"""

from __future__ import annotations

import math

import numpy as np

from lpsph import LpsphError
from lpsph._jit import njit
from lpsph.core.kernels import w_cubic
from lpsph.inputs.params import parse_points

DAM_BREAK_SCENES = ("dam_break_2d", "dam_break_3d", "dam_break_buchner_2d",
                    "dam_break_lobovsky_3d")


# -- numba kernels ------------------------------------------------------------------------


@njit
def shepard_pressure(x, rho, p, m, points, inv_h, sig, support, out):
    """Shepard-normalised SPH pressure [Pa] at each row of ``points`` (k, 3) [m]:
    out_k = sum_j (m/rho_j) p_j W_kj / sum_j (m/rho_j) W_kj over fluid particles j, NaN when
    no particle is within ``support`` = 2h. Serial loop, fixed summation order."""
    s2 = support * support
    for k in range(points.shape[0]):
        num = 0.0
        den = 0.0
        for j in range(x.shape[0]):
            d0 = points[k, 0] - x[j, 0]
            d1 = points[k, 1] - x[j, 1]
            d2 = points[k, 2] - x[j, 2]
            r2 = d0 * d0 + d1 * d1 + d2 * d2
            if r2 < s2:
                vw = m / rho[j] * w_cubic(math.sqrt(r2), inv_h, sig)
                num += vw * p[j]
                den += vw
        out[k] = num / den if den > 0.0 else np.nan


@njit
def column_height(x, points, radius, half_dx, out):
    """Free-surface height [m] above y = 0 at each horizontal position (points[k, 0] = x,
    points[k, 2] = z): the highest particle centre within horizontal distance ``radius`` plus
    ``half_dx``; NaN for an empty column."""
    r2max = radius * radius
    for k in range(points.shape[0]):
        top = 0.0
        found = False  # no infinities: the kernels are compiled with fastmath
        for j in range(x.shape[0]):
            d0 = x[j, 0] - points[k, 0]
            d2 = x[j, 2] - points[k, 2]
            if d0 * d0 + d2 * d2 < r2max and (not found or x[j, 1] > top):
                top = x[j, 1]
                found = True
        out[k] = top + half_dx if found else np.nan


@njit
def connected_front(x, wall_x, floor_y, band, gap, half_dx):
    """Surge-front distance [m] from the wall x = wall_x (flow towards +x): the floor-band
    particles (y - floor_y < band) sorted by x, walked from the wall until the first gap
    wider than ``gap``; the last one reached plus ``half_dx``, minus wall_x. NaN when the
    band is empty."""
    n = 0
    xs = np.empty(x.shape[0])
    for j in range(x.shape[0]):
        if x[j, 1] - floor_y < band:
            xs[n] = x[j, 0]
            n += 1
    if n == 0:
        return np.nan
    xs = np.sort(xs[:n])
    front = xs[0]
    for i in range(1, n):
        if xs[i] - front > gap:
            break
        front = xs[i]
    return front + half_dx - wall_x


# -- point lists --------------------------------------------------------------------------


def _fmt(pt) -> str:
    return "(" + ", ".join(f"{v:g}" for v in pt) + ")"


# -- observers ----------------------------------------------------------------------------


class PressureProbes:
    def __init__(self, points, scene, fluid):
        self.points2 = points
        self.pts = np.zeros((len(points), 3))
        self.pts[:, : scene.dim] = np.asarray(points)
        self.fluid = fluid
        axes = "x, y" if scene.dim == 2 else "x, y, z"
        self.variables = {
            f"probe_pressure_{k}": ("Pa", f"pressure at ({axes}) = {_fmt(pt)} m: Shepard-"
                                    "normalised SPH interpolation of the fluid particles' "
                                    "pressure (NaN: no fluid within 2h)")
            for k, pt in enumerate(points)}
        self._out = np.empty(len(points))

    def sample(self, state) -> dict:
        f = self.fluid
        shepard_pressure(state.x, state.rho, state.p, f.mass, self.pts, f.inv_h, f.sig,
                         f.support, self._out)
        return {name: float(v) for name, v in zip(self.variables, self._out, strict=True)}

    def attrs(self) -> dict:
        return {f"{name}_position": ",".join(f"{v:g}" for v in pt)
                for name, pt in zip(self.variables, self.points2, strict=True)}


class WallSensors(PressureProbes):
    """The scene's wall sensors (module docstring): the Shepard pressure at each sensor moved
    ``scene.sensor_offset`` dx into the fluid along ``scene.wall_sensor_normal``."""

    def __init__(self, scene, fluid):
        self.sensors = [tuple(float(v) for v in pt) for pt in scene.wall_sensors]
        normal = np.asarray(scene.wall_sensor_normal, dtype=np.float64)
        shift = float(scene.sensor_offset) * scene.dx * normal
        points = [tuple(float(v) for v in np.asarray(pt) + shift) for pt in self.sensors]
        super().__init__(points, scene, fluid)
        self.offset = float(scene.sensor_offset)
        self.variables = {
            f"sensor_pressure_{k}": ("Pa", f"pressure sensor on the wall at {_fmt(pt)} m: "
                                     "Shepard-normalised SPH pressure of the fluid particles at "
                                     f"{_fmt(q)} m, {self.offset:g} dx into the fluid (NaN: no "
                                     "fluid within 2h)")
            for k, (pt, q) in enumerate(zip(self.sensors, points, strict=True))}

    def attrs(self) -> dict:
        out = {}
        for name, pt, q in zip(self.variables, self.sensors, self.points2, strict=True):
            out[f"{name}_position"] = ",".join(f"{v:g}" for v in pt)
            out[f"{name}_probe_point"] = ",".join(f"{v:.9g}" for v in q)
        out["sensor_method"] = (f"Shepard-normalised fluid pressure within 2h of the sensor "
                                f"moved {self.offset:g} dx into the fluid")
        return out


class HeightProbes:
    def __init__(self, points, scene, fluid):
        self.points2 = points
        self.pts = np.zeros((len(points), 3))
        for k, pt in enumerate(points):
            self.pts[k, 0] = pt[0]
            if scene.dim == 3:
                self.pts[k, 2] = pt[1]
        self.fluid = fluid
        where = "x" if scene.dim == 2 else "(x, z)"
        self.variables = {
            f"probe_height_{k}": ("m", f"free-surface height above the floor at {where} = "
                                  f"{_fmt(pt) if len(pt) > 1 else f'{pt[0]:g}'} m: highest fluid "
                                  "particle within horizontal distance h, plus dx/2 (NaN: none)")
            for k, pt in enumerate(points)}
        self._out = np.empty(len(points))

    def sample(self, state) -> dict:
        f = self.fluid
        column_height(state.x, self.pts, f.h, 0.5 * f.dx, self._out)
        return {name: float(v) for name, v in zip(self.variables, self._out, strict=True)}

    def attrs(self) -> dict:
        return {f"{name}_position": ",".join(f"{v:g}" for v in pt)
                for name, pt in zip(self.variables, self.points2, strict=True)}


class FrontPosition:
    """Dam-break surge front (module docstring): distance from the wall x = wall_x."""

    variables = {"front_position": ("m", "surge-front distance from the wall the column starts "
                                    "against: farthest floor-band particle (y < 2h) connected "
                                    "to the wall by gaps below 2h, plus dx/2")}

    def __init__(self, scene, fluid):
        self.wall_x = float(scene.attrs.get("wall_x", 0.0))
        self.fluid = fluid

    def sample(self, state) -> dict:
        f = self.fluid
        return {"front_position": float(connected_front(state.x, self.wall_x, 0.0, f.support,
                                                        f.support, 0.5 * f.dx))}

    def attrs(self) -> dict:
        return {"front_wall_x": self.wall_x,
                "front_method": "floor band y < 2h, walked from the wall in x until a gap > 2h; "
                                "last particle + dx/2 - wall_x"}


def warm_observers(state, scene, fluid) -> None:
    """Sample every kind of observer once on this state (a warm-up's tiny scene), so that
    their kernels are compiled, or loaded from numba's cache, before a timed run: the run's
    own observers depend on its scene and options (the dam-break front, the probes it asks
    for), and their kernels have the same signatures whatever the points. The samples are
    discarded."""
    x0 = state.x[0]
    pt = tuple(float(v) for v in x0[: scene.dim])
    for obs in (PressureProbes([pt], scene, fluid), HeightProbes([pt[::2]], scene, fluid),
                FrontPosition(scene, fluid)):
        obs.sample(state)


def _check_inside(points, axes, scene, name) -> None:
    """A probe outside the scene's domain would record NaN at every step: refuse it
    (``axes``: the domain axes of the point's coordinates)."""
    lo, hi = scene.domain_lo, scene.domain_hi
    for pt in points:
        if not all(lo[a] <= v <= hi[a] for v, a in zip(pt, axes, strict=True)):
            box = " x ".join(f"[{lo[a]:g}, {hi[a]:g}]" for a in axes)
            raise LpsphError(f"{name} point {','.join(f'{v:g}' for v in pt)} is outside the "
                             f"scene's domain ({box} m): it would record nothing but NaN")


def make_observers(cfg, scene, fluid) -> list:
    """The observers a run asks for (probe_pressure, probe_height) plus the scene's wall
    sensors and the dam-break front."""
    obs = []
    pp = parse_points(cfg.get("probe_pressure"), scene.dim, "probe_pressure")
    _check_inside(pp, range(scene.dim), scene, "probe_pressure")
    if pp:
        obs.append(PressureProbes(pp, scene, fluid))
    ph = parse_points(cfg.get("probe_height"), scene.dim - 1, "probe_height")
    _check_inside(ph, (0, 2)[: scene.dim - 1], scene, "probe_height")
    if ph:
        obs.append(HeightProbes(ph, scene, fluid))
    if getattr(scene, "wall_sensors", None) is not None and len(scene.wall_sensors):
        obs.append(WallSensors(scene, fluid))
    if scene.name in DAM_BREAK_SCENES:
        obs.append(FrontPosition(scene, fluid))
    return obs


class ObserverSeries:
    """Collects the observers' samples into time series for ``recorder.build_dataset``."""

    def __init__(self, observers):
        self.observers = list(observers)
        self.values = {n: [] for o in self.observers for n in o.variables}

    def sample(self, state) -> None:
        for o in self.observers:
            for name, v in o.sample(state).items():
                self.values[name].append(v)

    def series(self, n: int) -> dict:
        """{name: (values, units, long_name)} of length n (an interrupted step: NaN-padded)."""
        out = {}
        for o in self.observers:
            for name, (units, long_name) in o.variables.items():
                v = np.full(n, np.nan)
                vals = np.asarray(self.values[name][:n], dtype=np.float64)
                v[: vals.size] = vals
                out[name] = (v, units, long_name)
        return out

    def attrs(self) -> dict:
        out = {}
        for o in self.observers:
            out.update(o.attrs())
        return out
