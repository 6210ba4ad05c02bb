"""Run parameters: one table with type, default, unit and help for every option.

``COMMON_PARAMS`` are the parameters of every run; each solver adds its own options in its
registry record (``lpsph.inputs.registry``, which joins both into the whole table). The CLI
builds its options from that table, ``--set KEY=VALUE`` and the experiment specs validate
against it, so a parameter has one name, one unit and one default everywhere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from lpsph import LpsphError


@dataclass(frozen=True)
class Param:
    name: str
    kind: type  # float, int, bool or str
    default: object
    unit: str
    help: str
    choices: tuple | None = None
    positive: bool = False  # must be > 0
    nonneg: bool = False  # must be >= 0
    optional: bool = False  # None allowed (meaning "automatic")
    multi: bool = False  # a repeatable CLI option; the values are joined with ";"
    normalize: object = None  # optional callable (value, name) -> canonical value or LpsphError
    maximum: float | None = None  # must be <= maximum
    below: float | None = None  # must be < below

    def describe(self) -> str:
        d = "auto" if self.default is None else self.default
        if d == "":
            d = "none"
        if isinstance(d, bool):
            d = "yes" if d else "no"
        unit = f"[{self.unit}] " if self.unit else ""
        return f"{unit}{self.help} (default: {d})"

    def parse(self, value, where: str = "") -> object:
        """Convert a string (or TOML value) to this parameter's type, or raise LpsphError."""
        loc = f"{where}: " if where else ""
        if self._is_missing(value):
            return self._missing(loc)
        out = self._convert(value, loc)
        self._check(out, value, loc)
        if self.normalize is not None:
            try:
                out = self.normalize(out, self.name)
            except LpsphError as e:
                raise LpsphError(f"{loc}{e}") from None
        return out

    def _is_missing(self, value) -> bool:
        """None, or "auto"/"none" where that is not one of the choices."""
        named = self.choices and isinstance(value, str) and value.lower() in self.choices
        return value is None or (not named and isinstance(value, str)
                                 and value.lower() in ("auto", "none"))

    def _missing(self, loc: str) -> object:
        if self.default == "":  # an empty list (e.g. no probes)
            return ""
        if self.optional:
            return None
        raise LpsphError(f"{loc}{self.name} needs a value")

    def _convert(self, value, loc: str) -> object:
        try:
            return _CONVERT.get(self.kind, _to_str)(value)
        except (TypeError, ValueError):
            raise LpsphError(
                f"{loc}{self.name} must be {self.kind.__name__}, got {value!r}") from None

    def _check(self, out, value, loc: str) -> None:
        """The value's range: finite (a float), one of the choices, positive, non-negative, at most
        ``maximum``, below ``below``."""
        if self.kind is float and not math.isfinite(out):
            raise LpsphError(f"{loc}{self.name} must be finite, got {value!r}")
        if self.choices is not None and out not in self.choices:
            raise LpsphError(
                f"{loc}{self.name} must be one of {', '.join(map(str, self.choices))}, "
                f"got {value!r}")
        if self.positive and not out > 0:
            raise LpsphError(f"{loc}{self.name} must be positive, got {value!r}")
        if self.nonneg and not out >= 0:
            raise LpsphError(f"{loc}{self.name} must be non-negative, got {value!r}")
        if self.maximum is not None and not out <= self.maximum:
            raise LpsphError(f"{loc}{self.name} must be at most {self.maximum:g}, got {value!r}")
        if self.below is not None and not out < self.below:
            raise LpsphError(f"{loc}{self.name} must be below {self.below:g}, got {value!r}")


# the conversions of Param.parse, by kind (any other kind: a string); ValueError: not that kind
def _to_bool(value) -> bool:
    if isinstance(value, bool):
        return value
    if str(value).lower() in ("1", "true", "yes", "on"):
        return True
    if str(value).lower() in ("0", "false", "no", "off"):
        return False
    raise ValueError


def _to_int(value) -> int:
    if isinstance(value, bool) or (isinstance(value, float) and not value.is_integer()):
        raise ValueError
    return int(value)


def _to_float(value) -> float:
    if isinstance(value, bool):
        raise ValueError
    return float(value)


def _to_str(value) -> str:
    if not isinstance(value, str | int | float) or isinstance(value, bool):
        raise ValueError
    return str(value)


_CONVERT = {bool: _to_bool, int: _to_int, float: _to_float}


def parse_points(text: str, ncoord: int | None, name: str) -> list[tuple[float, ...]]:
    """'X,Y; X,Y' -> [(X, Y), ...]: points separated by ';', coordinates by ','; each point
    has exactly ``ncoord`` finite coordinates [m] (None: 1 to 3). Empty text: no points."""
    out = []
    for item in str(text).split(";"):
        item = item.strip()
        if not item:
            continue
        try:
            vals = tuple(float(v) for v in item.split(","))
        except ValueError:
            raise LpsphError(f"{name}: expected numbers separated by ',', got {item!r}") from None
        ok = len(vals) == ncoord if ncoord is not None else 1 <= len(vals) <= 3
        if not ok or not all(math.isfinite(v) for v in vals):
            need = f"{ncoord}" if ncoord is not None else "1 to 3"
            raise LpsphError(f"{name}: each point needs {need} finite coordinates in metres"
                             f"{' for this scene' if ncoord is not None else ''}, got {item!r}")
        out.append(vals)
    return out


def normalize_points(text: str, name: str) -> str:
    """Check a point list's syntax and return the canonical 'x,y;x,y' text (the number of
    coordinates is checked against the scene in ``resolve``)."""
    pts = parse_points(text, None, name)
    return ";".join(",".join(f"{v:.9g}" for v in p) for p in pts)


P = Param
COMMON_PARAMS: tuple[Param, ...] = (
    P("solver", str, "wcsph", "", "pressure solver (`lpsph solvers` lists them with their options)"),
    P("t_end", float, 1.0, "s", "simulated time", positive=True),
    P("dt", float, None, "s",
      "largest time step (with fixed_dt: the time step)", positive=True, optional=True),
    P("fixed_dt", bool, False, "", "keep dt fixed at the dt option instead of adapting it"),
    P("cfl_velocity", float, None, "1", "velocity time-step limit of the solvers other than "
      "wcsph: dt <= cfl_velocity h / |v|max; auto: 0.1 for lpsph, 0.3 for the others (with "
      "cfl_rule splishsplash: the factor of that rule, auto 0.5)",
      positive=True, optional=True),
    P("cfl_rule", str, "lpsph", "", "time-step rule of the solvers other than wcsph: lpsph "
      "(the velocity limit cfl_velocity h / |v|max and the force limit) or splishsplash "
      "(SPlisHSPlasH's cflMethod 1 in place of both: dt <= cfl_velocity 0.4 dx / "
      "max|v + dt_prev a_np|, dx the particle diameter, dt_prev the last step's dt, a_np its "
      "non-pressure acceleration); dt_max and the viscous limit apply to both "
      "(docs/step-limiter.md)", choices=("lpsph", "splishsplash")),
    P("cfl_force_on", str, "total", "", "acceleration of the force time-step limit (cfl_rule "
      "lpsph): total (|a|max of the last step's non-pressure plus pressure acceleration) or "
      "non_pressure (of its non-pressure part alone, gravity and viscosity)",
      choices=("total", "non_pressure")),
    P("cfl_iterations", str, "off", "", "on: SPlisHSPlasH's cflMethod 2 on top of the time-step "
      "rule, dt <= f dt_prev with f = 0.9 after more than 10 pressure iterations in the last "
      "step, 1.1 after fewer than 5, 1 otherwise (it can only lower dt; dt_limited code 5); "
      "solvers other than wcsph", choices=("off", "on")),
    P("eta", float, 0.01, "1",
      "allowed density error (fraction); sets the Tait B of wcsph and the iteration stop",
      positive=True),
    P("resolution", str, "1", "1",
      "linear resolution factor (dx = dx_default / factor) or a named resolution of the scene"),
    P("rho0", float, 1000.0, "kg/m^3", "rest density", positive=True),
    P("gravity", float, 9.81, "m/s^2", "gravitational acceleration (along -y)", nonneg=True),
    P("body_force", str, "", "m/s^2", "uniform body force per unit mass FX,FY (3D: FX,FY,FZ) "
      "added to the gravity in every fluid particle's acceleration, also in scenes without "
      "gravity (none: 0)", normalize=normalize_points),
    P("pressure_clamp", str, "on", "", "on: negative pressures set to 0 and the stop tests "
      "and density errors count compression only (a free surface cannot pull); off: signed "
      "pressure, two-sided stop tests |rho/rho0 - 1|, for closed and periodic domains without "
      "a free surface (docs/periodic.md)", choices=("on", "off")),
    P("shifting", str, "off", "", "particle shifting after each step: off, or lind (Lind et "
      "al. 2012: x -= A h |v| dt grad C, C the particle concentration, off within 2h of a "
      "free surface; docs/periodic.md)", choices=("off", "lind")),
    P("shifting_velocity", str, "taylor", "", "shifting = lind: the velocities at the shifted "
      "positions, taylor (v + (dr . grad) v, first order, as Lind et al.) or none (v kept)",
      choices=("taylor", "none")),
    P("shifting_coef", float, 2.0, "1", "shifting = lind: the coefficient A of the shift "
      "A h |v| dt grad C (Lind et al. 2012: 2)", positive=True),
    P("alpha", float, 0.0, "1", "Monaghan artificial viscosity coefficient (0: off)",
      nonneg=True),
    P("mu", float, 0.0, "Pa s", "dynamic viscosity of the Laplacian term, paper eq. 6 (0: off, or "
      "the scene's own; walls free-slip unless the scene's walls are no_slip); mu > 0 adds the time-step limit "
      "dt <= 0.125 h^2 rho0 / mu", nonneg=True),
    P("viscosity_form", str, "morris", "", "SPH form of the mu term: morris (Morris, Fox & Zhu "
      "1997, the Laplacian) or monaghan (Monaghan 2005, 2 (d + 2) sum (v_ij . x_ij) grad W / r^2, "
      "whose continuum limit is lap v + 2 grad div v)", choices=("morris", "monaghan")),
    P("density", str, "summation", "", "density estimate: summation or shepard (Randles-Libersky "
      "1996 normalisation, volumes from the summation)", choices=("summation", "shepard")),
    P("wall_pressure", str, "auto", "", "wall model: adami (pressure extrapolated to the walls, "
      "Adami et al. 2012), akinci (the fluid particle's own pressure, counted once), mirrored "
      "(counted twice); auto: adami, except akinci for wcsph with alpha = 0",
      choices=("auto", "adami", "akinci", "mirrored")),
    P("wall_collision", str, "clamp", "", "solid walls' no-penetration condition: clamp (a fluid "
      "particle found past the outer layer of wall particles, below the walls' top, would "
      "leave through the wall: it is put back on the wall face and loses its velocity into the "
      "wall, counted in wall_clamps) or none (it may pass through, and is lost through a wall "
      "once it leaves the domain)", choices=("clamp", "none")),
    P("B", float, None, "Pa", "Tait stiffness of wcsph; auto: rho0 c_s^2 / gamma with "
      "c_s = sqrt(2 g H / eta), H the scene height", positive=True, optional=True),
    P("gamma", float, 7.0, "1", "Tait exponent", positive=True),
    P("cfl_force", float, 0.25, "1", "force time-step factor: dt <= cfl_force sqrt(h / |a|max), "
      "|a|max of the last step", positive=True),
    P("neighbor_skin", float, None, "1", "Verlet skin, a fraction of the kernel support 2h: "
      "neighbour lists reach 2h (1 + skin) and are rebuilt only once a particle has moved "
      "skin h; auto: wcsph 0.4 in 2D and 0.1 in 3D (small steps), the others 0 (rebuild every "
      "step)",
      nonneg=True, optional=True),
    P("max_density_error", float, 0.5, "1", "divergence: stop when the max density error exceeds "
      "this", positive=True),
    P("min_dt_fraction", float, 1e-3, "1", "divergence: stop when an adaptive time step falls below "
      "this fraction of the run's first step (a collapsing time step)", positive=True,
      below=1.0),
    P("cap_streak", int, 200, "steps", "divergence: stop after this many consecutive steps at "
      "max_iterations (stalled steps leave the count as it is; a converged step resets it)",
      positive=True),
    P("stall_streak", int, 200, "steps", "divergence: stop after this many consecutive stalled "
      "steps (the pressure iteration stopped because its error had stopped falling; steps at "
      "max_iterations leave the count as it is, a converged step resets it)", positive=True),
    P("domain_margin", float, 0.1, "m", "fluid particles farther than this outside the scene "
      "domain are removed (counted in particles_lost)", nonneg=True),
    P("max_lost_fraction", float, 0.01, "1", "divergence: stop when more than this fraction of "
      "the fluid particles has left the domain by any route (through a wall or the floor, or "
      "over a wall's top); a scene that declares an open domain counts only the losses through "
      "a wall or the floor",
      nonneg=True),
    P("max_clamp_fraction", float, 0.01, "1", "divergence: stop when the wall clamp events so "
      "far (particles that would have left through a wall) exceed this fraction of the fluid "
      "particles (wall_collision clamp; the same bound as max_lost_fraction)", nonneg=True),
    P("probe_pressure", str, "", "m", "pressure probes: points X,Y (3D: X,Y,Z), several separated "
      "by ';' or the option repeated; records probe_pressure_<k> [Pa], the Shepard-normalised "
      "SPH pressure at the point", multi=True, normalize=normalize_points),
    P("probe_height", str, "", "m", "free-surface height probes: horizontal positions X (3D: X,Z), "
      "several separated by ';' or the option repeated; records probe_height_<k> [m]",
      multi=True, normalize=normalize_points),
)

# the stop test of the iterative solvers (lpsph.solvers.base.StopTest): part of each iterative
# solver's own options (its registry record)
ITERATION_PARAMS: tuple[Param, ...] = (
    P("error_norm", str, "max", "", "density-error norm that stops the iteration (compression "
      "only; two-sided with pressure_clamp off): max, mean, or mean_max (mean <= eta and "
      "max <= max_error_factor eta)",
      choices=("max", "mean", "mean_max")),
    P("max_error_factor", float, 10.0, "1", "error_norm mean_max: the max error bound in units of "
      "eta", positive=True),
    P("stall_iterations", int, 10, "1", "stop the pressure iteration (marking the step stalled) "
      "when the error has not fallen for this many iterations; 0: off", nonneg=True),
    P("min_iterations", int, 1, "1", "minimum pressure iterations per step (SP09 use 3)",
      positive=True),
    P("max_iterations", int, 100, "1", "maximum pressure iterations per step (dfsph: per solve)",
      positive=True),
)


def parse_lmax(text: str, h: float) -> float:
    """l_max from '0', 'h', '2h', '3h', 'inf' or a length in metres -> metres (inf allowed)."""
    s = str(text).strip().lower()
    if s in ("inf", "infinity"):
        return math.inf
    try:
        if s.endswith("h"):
            k = float(s[:-1]) if s[:-1] else 1.0
            val = k * h
        else:
            val = float(s)
    except ValueError:
        raise LpsphError(
            f"lmax must be 0, h, 2h, 3h, inf or a positive length in metres, got {text!r}"
        ) from None
    if not val >= 0 or not math.isfinite(val):
        raise LpsphError(
            f"lmax must be 0, h, 2h, 3h, inf or a positive length in metres, got {text!r}")
    return val


def check_lmax_text(text: str) -> str:
    parse_lmax(text, 1.0)
    return str(text).strip().lower()
