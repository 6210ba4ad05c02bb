r"""Local Poisson SPH (He et al. 2012) and its iterative form i-LPSPH.

Pressure Poisson equation with the small gradient term dropped (paper eq. 12):

    -lap p = f,   f_j = (rho*_j - rho0) rho*_j / (rho0 dt^2)      [Pa/m^2]

solved by the integral with the fundamental solution Phi over a local ball Omega_i of
radius l_i around x_i, with rho* constant over each particle's ball of radius r_j
(V_j = m / rho*_j):

    p_i = sum_{j in Omega_i} f_j \int_{ball_j} Phi(x_i - x') dx'.

Near term (j = i, or |x_ij| <= eps_j, the particle's own ball centred on x_i) and far term
(the integrand taken at the centre, times V_j):

3D, Phi(x) = 1 / (4 pi |x|):
    near_j = f_j r_j^2 / 2                     [int_0^r (1/(4 pi s)) 4 pi s^2 ds = r^2 / 2]
    far_j  = m (rho*_j - rho0) / (4 pi rho0 dt^2 |x_ij|)
    r_j = (3 V_j / (4 pi))^(1/3), eps_j = 2 r_j / 3 (near = far for a reference particle)

2D, Phi(x) = -ln|x| / (2 pi). Derivation from eq. 9 (polar coordinates):
    near_j = f_j int_0^r (-ln s / (2 pi)) 2 pi s ds = -f_j [s^2 ln s / 2 - s^2 / 4]_0^r
           = f_j (r_j^2 / 4) (1 - 2 ln r_j)
    far_j  = f_j V_j (-ln|x_ij| / (2 pi)) = - m (rho*_j - rho0) ln|x_ij| / (2 pi rho0 dt^2)
    r_j = sqrt(V_j / pi), eps_j = r_j e^(-1/2) (near = far for a reference particle)
The paper prints (section 4.1, "listed below without derivation")
    near_j = (2 log r_j - 1) f_j r_j^2 / 2,
    far_j  = m_j (rho*_j - rho0) rho*_j log|x_ij| / (rho0 dt^2):
near is -2 times the derived one; far is -2 pi rho*_j times it, with a factor rho*_j
[kg/m^3] that the 3D far term (eq. 16) does not have. For r_j, |x_ij| < 1 m both are
negative under compression: a compressed fluid gets negative pressure (clamped to 0 by
default). The derived form is the default; ``lp_form_2d = printed`` takes the printed terms
literally (free Green's function only), to show what they do.

Particle radius readings (``particle_radius``): ball (r_j of the ball or disc of volume
m / rho*_j, the radius the paper's eps = 2 r_0 / 3 is derived with; default), rest (volume
m / rho0), and the fixed lengths half_dx (dx / 2), h and support (2h). eps_j follows r_j, so
with r_j of h or 2h, neighbours within eps_j take the near form.

Dirichlet option (``green = dirichlet``): Phi_D(x) = Phi(x) - Phi(l_i), the Green's function
of the ball at its centre with p = 0 on the sphere |x - x_i| = l_i:
    3D: near_j = f_j (r_j^2 / 2 - r_j^3 / (3 l_i)),  far_j *= (1 - |x_ij| / l_i)
    2D: near_j = f_j (r_j^2 / 4) (1 - 2 ln(r_j / l_i)),  far_j = -m (rho*_j - rho0)
        ln(|x_ij| / l_i) / (2 pi rho0 dt^2)
with l_i >= r_i (the domain is at least the particle's own ball). In 2D the free-space form
depends on the length unit (ln r_j changes sign between metres and millimetres); the
Dirichlet form does not.

Local domain: l_i = min(distance to the free surface, l_max) when redistancing (every
``redistance_every`` steps), else l_i = l_max; ``domain = global`` sums over the whole fluid.
With l_max <= eps only the self term remains: no neighbour scan, no redistancing.

Non-iterative LPSPH (Table 1) applies one correction per step; i-LPSPH (Algorithm i-LPSPH,
lines 9-21) repeats it until the density error meets eta. Each correction computes p from
the current predicted density and applies its acceleration as an increment:
    v* += dt a_p,  x* += dt^2 a_p.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import prange

from lpsph import LpsphError
from lpsph._jit import njit, pjit
from lpsph.core.surface import surface_distance
from lpsph.inputs.params import parse_lmax
from lpsph.solvers.iterative import IterativeSolver

INV_4PI = 1.0 / (4.0 * math.pi)
INV_2PI = 1.0 / (2.0 * math.pi)
# near/far boundary eps_j / r_j where near = far for a reference particle: 3D 2/3,
# 2D e^(-1/2) (module docstring)
EPS_3D = 2.0 / 3.0
EPS_2D = math.exp(-0.5)


# particle_radius readings -> _radii mode: the volume of the ball, or a fixed length
RADIUS_MODES = {"ball": 0, "rest": 1, "half_dx": 2, "h": 2, "support": 2}


class LocalPoisson(NamedTuple):
    """The constants of the Local Poisson pressure (``lp_pressure``), one bundle."""

    m: float  # particle mass [kg] (2D: kg per metre of depth)
    rho0: float  # rest density [kg/m^3]
    dt: float  # time step [s]
    dim: int  # 2 or 3
    dirichlet: bool  # the Dirichlet Green's function of the ball (else the free one)
    clamp: bool  # negative pressures to 0
    printed: bool  # the paper's printed 2D terms (2D, free form only)


def local_poisson(m: float, rho0: float, dt: float, dim: int, dirichlet: bool, clamp: bool,
                  printed: bool) -> LocalPoisson:
    """``LocalPoisson`` with the types the kernel is compiled for."""
    return LocalPoisson(float(m), float(rho0), float(dt), int(dim), bool(dirichlet), bool(clamp),
                        bool(printed))


def fixed_radius(reading: str, dx: float, h: float) -> float:
    """The fixed particle radius r [m] of a particle_radius reading (half_dx: dx / 2, h: h,
    support: the kernel support 2h); 0 for the volume readings (ball, rest)."""
    return {"half_dx": 0.5 * dx, "h": h, "support": 2.0 * h}.get(reading, 0.0)


@pjit
def _radii(rho, m, dim, mode, rho0, fixed, out):
    """Particle radii r_i [m]: mode 0 the ball (3D) or disc (2D) of volume V = m / rho_i,
    r = (3 V / (4 pi))^(1/3) or sqrt(V / pi); mode 1 the same with V = m / rho0; mode 2 the
    fixed length ``fixed`` [m] (rho [kg/m^3], m [kg])."""
    for i in prange(rho.shape[0]):
        if mode == 2:
            out[i] = fixed
        else:
            V = m / (rho0 if mode == 1 else rho[i])
            if dim == 3:
                out[i] = (3.0 * V / (4.0 * math.pi)) ** (1.0 / 3.0)
            else:
                out[i] = math.sqrt(V / math.pi)


# one loop body on purpose: the far-field sum is the hot loop of LPSPH (a branchless block, measured faster)
@njit(inline="always")
def _ball_sum(q0, q1, q2, skip, li, src, grid, lp, c):  # noqa: C901
    """sum_j f_j G(q - x_j) over the fluid particles j != skip within l_i of the point q [Pa]
    (module docstring: the near term for |q - x_j| <= eps_j, the far term beyond); src =
    (x, rho, rad) of the sources, sorted by ``grid``; c = 1 / (rho0 dt^2)."""
    x, rho, rad = src
    cell_start, lo_cell, inv_cell = grid.cell_start, grid.lo_cell, grid.inv_cell
    nx, ny, nz = grid.dims[0], grid.dims[1], grid.dims[2]
    m, rho0, dim, dirichlet, printed = lp.m, lp.rho0, lp.dim, lp.dirichlet, lp.printed
    p = 0.0
    cx = int(np.floor(q0 * inv_cell)) - lo_cell[0]
    cy = int(np.floor(q1 * inv_cell)) - lo_cell[1]
    cz = int(np.floor(q2 * inv_cell)) - lo_cell[2]
    if li * inv_cell < 1e9:
        reach = int(math.ceil(li * inv_cell))
    else:
        reach = 1 << 30
    xlo = min(max(cx - reach, 0), nx - 1)
    xhi = max(min(cx + reach, nx - 1), 0)
    l2 = li * li
    inv_l = 1.0 / li
    for z in range(max(cz - reach, 0), min(cz + reach, nz - 1) + 1):
        for y in range(max(cy - reach, 0), min(cy + reach, ny - 1) + 1):
            base = (z * ny + y) * nx
            for j in range(cell_start[base + xlo], cell_start[base + xhi + 1]):
                d0 = q0 - x[j, 0]
                d1 = q1 - x[j, 1]
                d2 = q2 - x[j, 2]
                r2 = d0 * d0 + d1 * d1 + d2 * d2
                if j != skip and r2 <= l2:  # one block, no `continue` (faster, measured)
                    r = math.sqrt(r2)
                    rj = rad[j]
                    eps_j = EPS_3D * rj if dim == 3 else EPS_2D * rj
                    if r <= eps_j:
                        fj = (rho[j] - rho0) * rho[j] * c
                        if dim == 3:
                            g = 0.5 * rj * rj
                            if dirichlet:
                                g -= rj * rj * rj * inv_l / 3.0
                        else:
                            if dirichlet:
                                g = 0.25 * rj * rj * (1.0 - 2.0 * math.log(rj * inv_l))
                            elif printed:
                                g = 0.5 * rj * rj * (2.0 * math.log(rj) - 1.0)
                            else:
                                g = 0.25 * rj * rj * (1.0 - 2.0 * math.log(rj))
                        p += fj * g
                    else:
                        sj = m * (rho[j] - rho0) * c
                        if dim == 3:
                            g = INV_4PI / r
                            if dirichlet:
                                g -= INV_4PI * inv_l
                        else:
                            if dirichlet:
                                g = -INV_2PI * math.log(r * inv_l)
                            elif printed:  # as printed, with its factor rho*_j
                                g = rho[j] * math.log(r)
                            else:
                                g = -INV_2PI * math.log(r)
                        p += sj * g
    return p


@pjit
def _lp_pressure(x, rho, rad, lrad, grid, lp, planes, out):
    """``lp_pressure``'s kernel: p_i [Pa] of every particle into out."""
    rho0, dt, dim = lp.rho0, lp.dt, lp.dim
    dirichlet, clamp, printed = lp.dirichlet, lp.clamp, lp.printed
    c = 1.0 / (rho0 * dt * dt)
    src = (x, rho, rad)
    for i in prange(x.shape[0]):
        ri = rad[i]
        li = lrad[i]
        fi = (rho[i] - rho0) * rho[i] * c
        if dirichlet:
            le = li if li > ri else ri
            if dim == 3:
                p = fi * (0.5 * ri * ri - ri * ri * ri / (3.0 * le))
            else:
                p = fi * 0.25 * ri * ri * (1.0 - 2.0 * math.log(ri / le))
        else:
            if dim == 3:
                p = fi * 0.5 * ri * ri
            elif printed:
                p = fi * 0.5 * ri * ri * (2.0 * math.log(ri) - 1.0)
            else:
                p = fi * 0.25 * ri * ri * (1.0 - 2.0 * math.log(ri))
        eps_i = EPS_3D * ri if dim == 3 else EPS_2D * ri
        if li > eps_i:
            xi0 = x[i, 0]
            xi1 = x[i, 1]
            xi2 = x[i, 2]
            p += _ball_sum(xi0, xi1, xi2, i, li, src, grid, lp, c)
            # the walls' images: the sources mirrored across each wall plane within l_i of
            # x_i, summed as the sources around the mirrored point (|x_i - x_j'| = |x_i' - x_j|)
            for k in range(planes.shape[0]):
                a = int(planes[k, 0])
                w = planes[k, 1]
                if abs(x[i, a] - w) < li:
                    q0 = 2.0 * w - xi0 if a == 0 else xi0
                    q1 = 2.0 * w - xi1 if a == 1 else xi1
                    q2 = 2.0 * w - xi2 if a == 2 else xi2
                    p += _ball_sum(q0, q1, q2, -1, li, src, grid, lp, c)
        if clamp and p < 0.0:
            p = 0.0
        out[i] = p


NO_PLANES = np.zeros((0, 2))


def wall_planes(scene) -> np.ndarray:
    """The wall planes of a scene (k, 2): (axis, coordinate [m]) of each face of the fluid
    domain with wall particles just behind it (within dx), e.g. the floor and the side walls
    of an open tank, not its open top."""
    xb = scene.x_boundary
    out = []
    for a in range(scene.dim):
        for face, sign in ((scene.domain_lo[a], -1.0), (scene.domain_hi[a], 1.0)):
            d = sign * (xb[:, a] - face) if xb.shape[0] else np.zeros(0)
            if np.any((d > 0.0) & (d < scene.dx)):
                out.append((float(a), float(face)))
    return np.array(out, dtype=np.float64).reshape(-1, 2)


def lp_pressure(x, rho, rad, lrad, grid, lp, out, planes=NO_PLANES):
    """Local Poisson pressure p_i [Pa] (module docstring), gathering over the fluid grid.

    x (n, 3) [m] positions sorted by ``grid`` (``neighbors.Grid``); rho (n,) predicted
    densities [kg/m^3]; rad (n,) particle radii r_j [m]; lrad (n,) local-domain radii l_i [m]
    (inf allowed); lp the ``LocalPoisson`` constants (mass, rho0, dt, dimension, Green's
    function, clamp, printed: the paper's printed 2D terms, 2D free form only).

    planes (k, 2): the wall planes (axis 0/1/2, coordinate [m]) whose images enter the
    integral (``lp_walls = mirror``): a wall is a zero-flux (Neumann) boundary of the
    pressure Poisson problem, and for a plane the method of images gives it by adding, for
    every source f_j, its mirror image across the plane. Without them (``lp_walls = none``,
    the paper's integral and the default) the part of the ball Omega_i behind a wall holds no
    sources, and a particle near the wall gets a lower pressure than one farther in: on a
    uniformly compressed lattice, the first row above the floor reaches 0.91 of the bulk
    value at lmax = h and 0.56 at 8h (tests/solvers/test_lpsph.py), a pressure gradient that pushes
    the fluid into the wall. One image per plane (no corner images). The images fix that
    static deficit, but the non-iterative step with them is less stable at the walls: the
    Table 1 rows lmax 2h and 3h then lose particles through the walls at t = 0.62 and 0.48 s
    (docs/robustness.md), so they are an option, not the default.
    """
    n = x.shape[0]
    for name, a in (("rho", rho), ("rad", rad), ("lrad", lrad), ("out", out)):
        if a.shape != (n,):
            raise ValueError(f"{name} has shape {a.shape}; expected ({n},)")
    _lp_pressure(x, rho, rad, lrad, grid, lp, np.ascontiguousarray(planes, dtype=np.float64), out)


@pjit
def _increment(xs, vs, a, dt, p_acc, p_inc):
    """Correction increment (Algorithm i-LPSPH, lines 15-19): v* += dt a_p, x* += dt^2 a_p;
    the pressure applied so far accumulates, p_acc += p_inc [Pa]."""
    for i in prange(xs.shape[0]):
        for k in range(3):
            vs[i, k] += dt * a[i, k]
            xs[i, k] += dt * dt * a[i, k]
        p_acc[i] += p_inc[i]


class LPSPH(IterativeSolver):
    """LPSPH (non-iterative, one correction per step) or i-LPSPH (iterative)."""

    def __init__(self, cfg, fluid, scene, iterative: bool):
        super().__init__(cfg, fluid, scene, name="ilpsph" if iterative else "lpsph",
                         iterative=iterative)
        self.lmax_text = cfg.get("lmax")
        self.lmax = parse_lmax(self.lmax_text, fluid.h)
        self.global_domain = cfg.get("domain") == "global"
        self.redistance = bool(cfg.get("redistance")) and self.lmax > 0 and not self.global_domain
        green = cfg.get("green")
        if cfg.get("lp_form_2d") == "printed" and fluid.dim == 2:
            if green == "dirichlet":
                raise LpsphError("lp_form_2d = printed is the paper's free-space form; use green = "
                                 "free or auto")
            green = "free"
        if green == "auto":
            # Dirichlet once the local domain reaches beyond the particle: the free form's
            # jump Phi(l) at |x| = l makes the correction indefinite (lpsph.solvers.stability); free
            # where the Dirichlet form has no finite radius (2D, lmax inf, no redistancing)
            bounded = math.isfinite(self.lmax) or self.redistance or fluid.dim == 3
            green = "dirichlet" if self.lmax > 0 and not self.global_domain and bounded else "free"
        self.green = green
        self.dirichlet = green == "dirichlet"
        self.every = cfg.get("redistance_every")
        # (pressure_clamp off: signed pressure whatever clamp_negative says, as every solver)
        self.clamp = bool(cfg.get("clamp_negative")) and not self.signed
        self.radius_reading = cfg.get("particle_radius")
        self.radius_mode = RADIUS_MODES[self.radius_reading]
        self.radius_fixed = fixed_radius(self.radius_reading, scene.dx, fluid.h)
        self.printed = cfg.get("lp_form_2d") == "printed" and fluid.dim == 2
        self.lp_walls = cfg.get("lp_walls")
        self.planes = wall_planes(scene) if self.lp_walls == "mirror" else NO_PLANES
        self.threshold = cfg.get("surface_threshold")
        if self.dirichlet and fluid.dim == 2 and (self.global_domain or
                                                  (math.isinf(self.lmax) and not self.redistance)):
            raise LpsphError("green = dirichlet in 2D needs a finite local radius "
                             "(domain = local with a finite lmax or redistancing)")
        if self.skin > 0 and (self.lmax > 0 or self.global_domain):
            raise LpsphError("neighbor_skin > 0 needs lmax = 0 for lpsph/ilpsph (the far-field "
                             "sum scans the grid of the current positions)")
        if scene.period is not None:
            raise LpsphError("lpsph/ilpsph do not run periodic scenes: the ball sums over l_i and "
                             "the surface distance scan the grid without periodic images")
        self._steps = 0
        self._first = True
        self._dt = None
        self.a_sum = np.zeros((0, 3))

    def default_cfl_velocity(self):
        # non-iterative LPSPH at lmax 0 acts as an equation of state with c_eff dt / h of
        # about 0.82 (2D), whatever dt: the velocity limit is tighter (docs/robustness.md)
        return 0.3 if self.iterative else 0.1

    def attrs(self):
        return {**super().attrs(), "lmax_m": self.lmax if math.isfinite(self.lmax) else -1.0,
                "domain": "global" if self.global_domain else "local",
                "redistance": int(self.redistance), "redistance_every": self.every,
                "clamp_negative": int(self.clamp),
                "particle_radius": self.radius_reading, "green": self.green,
                "lp_form_2d": "printed" if self.printed else "derived", "lp_walls": self.lp_walls,
                "lp_wall_planes": len(self.planes)}

    def initialize(self, state):
        super().initialize(state)
        self.rad = np.zeros(state.n)
        self.rad_current = False  # the radii of a fixed-radius reading are computed once
        self.p_inc = np.zeros(state.n)  # the pressure of one correction [Pa]
        lr = np.inf if self.global_domain else self.lmax
        if state.persistent.get("lrad", np.zeros(0)).shape[0] != state.n:
            state.persistent["lrad"] = np.full(state.n, lr)

    def _update_radius(self, state):
        if not self.redistance or self._steps % self.every:
            return
        self.timer.start("redistance")
        self.passes.add("redistance")
        d = surface_distance(state, self.threshold, cutoff=self.lmax)
        if math.isinf(self.lmax):
            # no free surface in reach (a particle or clump cut off from the surface, e.g. a
            # thin film on the floor): it is at a surface of its own, l_i = 0. An infinite l_i
            # would make the 2D Dirichlet form ln(r / l) infinite and the pressure NaN.
            d[np.isinf(d)] = 0.0
        state.persistent["lrad"] = np.minimum(d, self.lmax)

    def pressure(self, state, rho, out):
        f = self.fluid
        if self.radius_mode == 0 or not self.rad_current:  # 0: the radii follow rho*
            _radii(rho, f.mass, f.dim, self.radius_mode, f.rho0, self.radius_fixed, self.rad)
            self.rad_current = True
        lrad = state.persistent["lrad"]
        if self.lmax > 0 or self.global_domain:
            self.passes.add("far_field")
        lp = local_poisson(f.mass, f.rho0, self._dt, f.dim, self.dirichlet, self.clamp,
                           self.printed)
        lp_pressure(state.x, rho, self.rad, lrad, state.grid, lp, out, self.planes)

    def begin_step(self, state, dt):
        self._dt = dt
        self.prepare(state)
        self._update_radius(state)

    def begin_pressure(self, state, dt):
        """state.p = 0: it ends as the sum of the step's corrections (the pressure applied)."""
        state.p[:] = 0.0
        self.a_p[:] = 0.0
        if self.iterative:  # the corrections' total acceleration, for the time-step limit
            if self.a_sum.shape[0] != state.n:
                self.a_sum = np.zeros((state.n, 3))
            self.a_sum[:] = 0.0
        self._first = True  # the first correction adds the walls' hydrostatic head

    def best_iterate(self, state):
        if not self.iterative:
            return ()  # one correction: nothing to go back to
        return (*super().best_iterate(state), self.a_sum)

    def correct(self, state, dt):
        """One correction: p_inc from rho* (``pressure``), its acceleration a_p at x*, then
        v* += dt a_p, x* += dt^2 a_p, p += p_inc (``_increment``) and rho* = rho(x*)."""
        self.pressure(state, self.rho_star, self.p_inc)
        # walls: the increment's extrapolation, the hydrostatic head once (first correction)
        self.pressure_accel(state, self.x_star, self.rho_star, self.p_inc, self.a_p,
                            gravity=self._first)
        self._first = False
        _increment(self.x_star, self.v_star, self.a_p, dt, state.p, self.p_inc)
        if self.iterative:
            self.a_sum += self.a_p
        else:
            self.timer.start("monitor")
        self.density(state, self.x_star, self.rho_star)

    def finish_pressure(self, state, dt, mean, mx):
        self._steps += 1
        return mean, mx

    def correction_accel(self):
        return self.a_sum if self.iterative else self.a_p
