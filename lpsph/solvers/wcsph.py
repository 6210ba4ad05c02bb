"""Weakly compressible SPH (Monaghan 1994; Becker & Teschner 2007), the baseline."""

from __future__ import annotations

import math

from numba import prange

from lpsph import LpsphError
from lpsph._jit import pjit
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


class WCSPH(Solver):
    """WCSPH: p from the Tait EOS of the density at time t, one force pass per step.

    B = rho0 c_s^2 / gamma with c_s = sqrt(2 g H / eta) (BT07; H the scene height) unless
    given. Adaptive time step (Monaghan 1992, the paper's section 5.3 with the square root
    the paper's print drops):
        dt = min(cfl_force * min_i sqrt(h / |a_i|), cfl * h / (c_s (1 + 0.6 alpha)))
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
        # artificial viscosity alone: fused into the pressure pass (Solver.fused_accel)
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
        if dt_user is not None and dt_user <= dt:
            return dt_user, DT_MAX
        return dt, code

    def attrs(self):
        return {**super().attrs(), "B": self.B}

    def step(self, state, dt, trace=False):
        f = self.fluid
        self.prepare(state)
        t = self.timer
        t.start("pressure")
        tait(state.rho, f.rho0, self.B, self.gamma, state.p)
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
