"""Weakly compressible SPH (Monaghan 1994; Becker & Teschner 2007), the baseline."""

from __future__ import annotations

import math

from numba import prange

from lpsph import LpsphError
from lpsph._jit import pjit
from lpsph.core.kernels import f_cubic_r2
from lpsph.core.sph import (
    artificial_viscosity_coef,
    over_rho2,
    pair_offset,
    pressure_coef,
    wall_pressure_term,
)
from lpsph.solvers.base import DT_FORCE, DT_MAX, DT_VELOCITY, Solver, StepInfo

# [1] default Verlet skin by dimension, the fastest measured over whole dam-break runs
# (docs/benchmarks.md): 2D 0.4 of {0, 0.25, 0.4, 0.6}, 3D 0.1 of {0, 0.1, 0.2, 0.3}
WCSPH_SKIN = {2: 0.4, 3: 0.1}


# the largest integral gamma that ``tait`` raises by repeated multiplication
TAIT_INTEGRAL_MAX = 16


@pjit
def tait(rho, rho0, B, gamma, out):
    """Tait equation of state, clamped at 0 [Pa]: p = B ((rho/rho0)^gamma - 1).

    An integral gamma from 1 to TAIT_INTEGRAL_MAX (the default 7) is raised by repeated
    multiplication, about 5x faster than the power function (110,592 particles, 1 thread),
    and equal to it to a few units of the last place of (rho/rho0)^gamma."""
    ig = int(gamma)
    if ig == gamma and 1 <= ig <= TAIT_INTEGRAL_MAX:
        for i in prange(rho.shape[0]):
            r = rho[i] / rho0
            y = r
            for _ in range(ig - 1):
                y *= r
            p = B * (y - 1.0)
            out[i] = p if p > 0.0 else 0.0
    else:
        for i in prange(rho.shape[0]):
            p = B * ((rho[i] / rho0) ** gamma - 1.0)
            out[i] = p if p > 0.0 else 0.0


@pjit
def tait_signed(rho, rho0, B, gamma, out):
    """The Tait equation of state without the clamp [Pa], p = B ((rho/rho0)^gamma - 1),
    negative where the fluid is expanded (``pressure_clamp`` off); the powers as ``tait``'s.
    A kernel of its own, so that ``tait``, which every clamped run calls, keeps its source
    and its machine code (a floor argument would change the loop LLVM optimises)."""
    ig = int(gamma)
    if ig == gamma and 1 <= ig <= TAIT_INTEGRAL_MAX:
        for i in prange(rho.shape[0]):
            r = rho[i] / rho0
            y = r
            for _ in range(ig - 1):
                y *= r
            out[i] = B * (y - 1.0)
    else:
        for i in prange(rho.shape[0]):
            out[i] = B * ((rho[i] / rho0) ** gamma - 1.0)


@pjit
def wcsph_accel(x, v, rho, p, nf, walls, consts, visc, g, out):
    """Gravity + Monaghan artificial viscosity + pressure in one pass over the pairs [m/s^2]
    (WCSPH with alpha > 0 and mu = 0: visc.mu is not read): the sum of ``sph.viscosity_accel`` and
    ``sph.pressure_accel`` (same formulas, see there), one gather per pair instead of two. The
    pair terms are the same inline helpers (``pair_offset``, ``artificial_viscosity_coef``,
    ``pressure_coef``, ``wall_pressure_term``), which numba inlines before compiling: one loop
    body, no calls."""
    nf_idx, nf_cnt = nf.idx, nf.cnt
    m, h, inv_h, sig = consts.m, consts.h, consts.inv_h, consts.sig
    bfac, inv_rho_w2 = walls.bfac, walls.inv_rho_w2
    alpha, c_s = visc.alpha, visc.c_s
    g0, g1, g2 = g
    eps2 = 0.01 * h * h
    ach = alpha * c_s * h
    # the lines of viscosity_accel's loop and, below, of pressure_accel's wall term, on
    # purpose: this kernel is those two in one pass over the pairs
    q = over_rho2(p, rho)
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        vi0 = v[i, 0]
        vi1 = v[i, 1]
        vi2 = v[i, 2]
        rhoi = rho[i]
        pi = q[i]
        a0 = g0
        a1 = g1
        a2 = g2
        for k in range(nf_cnt[i]):
            j = nf_idx[i, k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, x, j, consts)
            vx = (vi0 - v[j, 0]) * d0 + (vi1 - v[j, 1]) * d1 + (vi2 - v[j, 2]) * d2  # no branch
            rj = rho[j]
            coef = (artificial_viscosity_coef(m, ach, vx, rhoi, rj, r2, eps2)
                    + pressure_coef(m, pi, q[j]))
            f = f_cubic_r2(r2, inv_h, sig)
            a0 += coef * f * d0
            a1 += coef * f * d1
            a2 += coef * f * d2
        # (the wall term: pressure_accel's lines)
        if pi != 0.0 or inv_rho_w2 != 0.0:  # (no wall pressures: the term needs p_i > 0)
            w0, w1, w2 = wall_pressure_term(xi0, xi1, xi2, bfac * pi, i, walls, inv_h, sig, consts)
            a0 += w0
            a1 += w1
            a2 += w2
        out[i, 0] = a0
        out[i, 1] = a1
        out[i, 2] = a2


class WCSPH(Solver):
    """WCSPH: p from the Tait EOS of the density at time t, one force pass per step.

    B = rho0 c_s^2 / gamma with c_s = sqrt(2 g H / eta) (BT07; H the scene height) unless
    given. Adaptive time step (Monaghan 1992, the paper's section 5.3 with the square root
    the paper's print drops):
        dt = min(cfl_force * min_i sqrt(h / |a_i|), cfl * h / (c_s (1 + 0.6 alpha)))
    and, when mu > 0, the viscous limit dt <= 0.125 h^2 rho0 / mu (``Solver.viscous_limit``).
    With ``pressure_clamp`` off the EOS is signed (``tait_signed``); the pressure is
    a function of the density, so there is no null mode to remove.
    """

    def __init__(self, cfg, fluid, scene):
        super().__init__(cfg, fluid, scene, name="wcsph")
        self.gamma = cfg.get("gamma")
        B = cfg.get("B")
        if B is None:
            B = fluid.rho0 * self.c_s**2 / self.gamma
        if not B > 0:
            raise LpsphError("wcsph needs gravity > 0 (B from the scene height) or an explicit B")
        self.B = B
        self.c_s = math.sqrt(self.gamma * B / fluid.rho0)  # = the base's c_s unless B is given
        # artificial viscosity alone: fused into the pressure pass (``fused_accel``)
        self.fused_forces = self.alpha > 0.0 and self.mu == 0.0

    def default_wall_model(self):
        # the extrapolated wall pressure injects energy into an undamped resting tank
        # (docs/robustness.md): with alpha = 0 keep the conservative Akinci term
        return "adami" if self.alpha > 0.0 else "akinci"

    def default_skin(self):
        # BT07 steps move a particle about 0.4 h |v| / c_s (under 0.05 h at |v| <= 0.1 c_s):
        # the lists are rebuilt every few steps at the fastest, rarely at rest
        return WCSPH_SKIN[self.fluid.dim]

    def choose_dt(self, state, dt_user):
        """BT07 adaptive step (class docstring), at most ``dt`` when given; exactly ``dt`` with
        ``fixed_dt``."""
        if dt_user is not None and self.cfg.get("fixed_dt"):
            return dt_user, DT_MAX
        h = self.fluid.h
        dt_f = self.cfg.get("cfl_force") * math.sqrt(h / self.a_max)
        dt_c = self.cfg.get("cfl") * h / (self.c_s * (1.0 + 0.6 * self.alpha))
        dt, code = (dt_f, DT_FORCE) if dt_f < dt_c else (dt_c, DT_VELOCITY)
        dt, code = self.viscous_limit(dt, code)
        if dt_user is not None and dt_user <= dt:
            return dt_user, DT_MAX
        return dt, code

    def attrs(self):
        return {**super().attrs(), "B": self.B}

    def nonpressure(self, state):
        """a_np(t) as every solver's, except with ``fused_forces``: gravity and viscosity are
        then added in the force pass (``fused_accel``), and this pass does nothing."""
        if not self.fused_forces:
            super().nonpressure(state)
            return
        self.timer.start("nonpressure")
        self.passes.add("viscosity")
        self.timer.stop()

    def fused_accel(self, state, out):
        """Gravity, artificial viscosity and pressure of x, v, rho, p (time t) in one pass
        over the pairs (``wcsph_accel``; mu = 0), walls included (the wall pressures are
        extrapolated from p first)."""
        f = self.fluid
        self.check_rows(state, out=out)
        self.wall_pressure(state, state.x, state.rho, state.p)
        self.count_pass(state)
        wcsph_accel(state.x, state.v, state.rho, state.p, state.nf, self.walls.bundle(state),
                    f.consts, self.viscosity(), f.g, out)

    def step(self, state, dt, trace=False):
        f = self.fluid
        self.prepare(state)
        t = self.timer
        t.start("pressure")
        eos = tait_signed if self.signed else tait
        eos(state.rho, f.rho0, self.B, self.gamma, state.p)
        if self.fused_forces:  # one pass over the pairs: gravity + viscosity + pressure
            self.fused_accel(state, self.a_p)
        else:
            self.pressure_accel(state, state.x, state.rho, state.p, self.a_p)
            self.a_p += self.a_np
        self.keep_a_max(self.a_p)
        t.start("integrate")
        self.integrate(state, dt, self.a_p)
        t.start("monitor")
        self.density(state, state.x, self.rho_star)
        mean, mx = self.errors(self.rho_star)
        state.rho, self.rho_star = self.rho_star, state.rho
        state.density_current = True  # rho of the new x, with these lists
        t.stop()
        return StepInfo(dt=dt, iterations=0, density_error_mean=mean, density_error_max=mx)
