"""SPH with a linear equation of state (Morris, Fox & Zhu 1997, J. Comput. Phys. 136):

    p_i = max(c_s^2 (rho_i - rho0), 0)   [Pa],

c_s the sound speed of the run (lpsph's sqrt(2 g H / eta), as for WCSPH's artificial
viscosity), one pressure-force pass per step, symplectic Euler, and the time step

    dt = min(eos_cfl h / c_s, cfl_force sqrt(h / |a|max))   [s].

It uses only lpsph's shared blocks (lpsph.solvers.base.Solver): the neighbour lists and
density of time t (``prepare``), the pressure force with the run's wall model
(``pressure_accel``) and the density of the new positions (``density``, ``errors``).
"""

from __future__ import annotations

import math

import numpy as np

from lpsph.solvers.base import DT_FORCE, DT_MAX, DT_VELOCITY, Solver, StepInfo


class LinearEOS(Solver):
    """Weakly compressible SPH with p = c_s^2 (rho - rho0), clamped at 0 (module docstring)."""

    def __init__(self, cfg, fluid, scene):
        super().__init__(cfg, fluid, scene, name="linear_eos")

    def choose_dt(self, state, dt_user):
        if dt_user is not None and self.cfg.get("fixed_dt"):
            return dt_user, DT_MAX
        h = self.fluid.h
        dt_c = self.cfg.get("eos_cfl") * h / self.c_s
        dt_f = self.cfg.get("cfl_force") * math.sqrt(h / self.a_max)
        dt, code = (dt_f, DT_FORCE) if dt_f < dt_c else (dt_c, DT_VELOCITY)
        if dt_user is not None and dt_user <= dt:
            return dt_user, DT_MAX
        return dt, code

    def step(self, state, dt, trace=False):
        f = self.fluid
        self.prepare(state)  # lists, rho(t), a_np(t) (gravity, viscosity)
        np.maximum(self.c_s**2 * (state.rho - f.rho0), 0.0, out=state.p)
        self.pressure_accel(state, state.x, state.rho, state.p, self.a_p)
        self.a_p += self.a_np
        self.a_max = max(float(np.sqrt((self.a_p**2).sum(1)).max(initial=0.0)), 1e-12)
        state.v += dt * self.a_p  # symplectic Euler
        state.x += dt * state.v
        self.density(state, state.x, self.rho_star)  # the density of the new positions
        mean, mx = self.errors(self.rho_star)
        state.rho, self.rho_star = self.rho_star, state.rho
        state.density_current = True
        return StepInfo(dt=dt, iterations=0, density_error_mean=mean, density_error_max=mx)
