"""Predictive-corrective incompressible SPH (Solenthaler & Pajarola 2009)."""

from __future__ import annotations

import numpy as np
from numba import prange

from lpsph._jit import pjit
from lpsph.core.kernels import kernel_grad
from lpsph.solvers.iterative import IterativeSolver


def prototype_gradients(dx: float, h: float, dim: int) -> np.ndarray:
    """grad W_ij [m^-(d+1)] of a prototype particle at the origin of a filled lattice of
    spacing dx (square in 2D, cubic in 3D), over its neighbours j != i within 2h."""
    k = int(np.ceil(2.0 * h / dx)) + 1
    axis = np.arange(-k, k + 1) * dx
    mesh = np.meshgrid(*([axis] * dim), indexing="ij")
    pts = np.stack([m.ravel() for m in mesh], axis=1)
    r = np.sqrt((pts**2).sum(1))
    pts = pts[(r > 0) & (r < 2.0 * h)]
    return kernel_grad(-pts, h, dim)  # grad_i W(x_i - x_j), x_i = 0


def pcisph_delta(dx: float, h: float, dim: int, dt: float, mass: float, rho0: float) -> float:
    """SP09 scaling factor delta [Pa m^3/kg = Pa per (kg/m^3)]:

        delta = -1 / (beta (-sum_j grad W_ij . sum_j grad W_ij - sum_j grad W_ij . grad W_ij)),
        beta  = 2 (dt m / rho0)^2,
    on a prototype particle with a filled lattice neighbourhood (its density error maps to
    p = delta (rho* - rho0)).
    """
    g = prototype_gradients(dx, h, dim)
    s = g.sum(0)
    beta = 2.0 * (dt * mass / rho0) ** 2
    return -1.0 / (beta * (-(s @ s) - (g * g).sum()))


@pjit
def pcisph_update_pressure(p, rho_star, rho0, delta, p_min, out_p):
    """p_i += delta (rho*_i - rho0), clamped at p_min [Pa] (0, or -inf for signed pressure)."""
    for i in prange(p.shape[0]):
        q = p[i] + delta * (rho_star[i] - rho0)
        out_p[i] = q if q > p_min else p_min


class PCISPH(IterativeSolver):
    """PCISPH: predict with non-pressure forces, then correct the pressure until the density
    error of the predicted positions meets eta.

    Loop (one row per step; neighbour lists of time t are reused by every iteration):
        v* = v + dt a_np,  x* = x + dt v*,  rho* = rho(x*),  e_0 = err(rho*)
        repeat k = 1, 2, ...:
            p += relaxation * delta (rho* - rho0), p >= 0
            a_p = pressure acceleration(p, rho*) at the predicted positions x* (with the
                  neighbour lists of time t)
            v* = v + dt (a_np + a_p),  x* = x + dt v*,  rho* = rho(x*),  e_k = err(rho*)
        until k >= min_iterations and e_k <= eta, or k = max_iterations, or the error has
        stopped falling (base.StopTest: the step then goes back to its best iterate).
    The recorded error is that of the state the step ends in. With ``pressure_clamp`` off
    the update is signed and the stop test two-sided. In a box periodic on every axis
    without walls (``null_mode``) the update reads rho* - mean(rho*) and the stop test
    |rho* - mean rho*| (``Solver.density_target``, ``solve_errors``): the box's mean density
    is fixed by its mass and volume, and a residual against rho0 would add a growing uniform
    pressure step after step; the step still records its error against rho0.
    """

    def __init__(self, cfg, fluid, scene):
        super().__init__(cfg, fluid, scene, name="pcisph", iterative=True)
        self.relax = cfg.get("relaxation")
        f = fluid
        self._delta_dt2 = pcisph_delta(f.dx, f.h, f.dim, 1.0, f.mass, f.rho0)  # delta dt^2
        self.delta = None
        self.step_delta = 0.0  # relaxation * delta of the running step
        self._dt_delta = None
        self.x_next = np.zeros((0, 3))  # the second buffer of x* (correct)

    def attrs(self):
        return {**super().attrs(), "delta": float(self.delta or 0.0),
                "delta_dt": float(self._dt_delta or 0.0)}

    def _delta(self, dt: float) -> float:
        """delta [Pa m^3/kg] at this dt (delta is proportional to 1/dt^2)."""
        self.delta = self._delta_dt2 / (dt * dt)
        self._dt_delta = dt
        return self.delta

    def begin_pressure(self, state, dt):
        """p = 0, a_p = 0, and the step's relaxed delta (it scales with 1/dt^2)."""
        self.step_delta = self.relax * self._delta(dt)
        state.p[:] = 0.0
        self.a_p[:] = 0.0

    def correct(self, state, dt):
        """p += relaxation delta (rho* - rho0) (p >= 0); a_p from p at x*, then v* = v + dt
        (a_np + a_p), x* = x + dt v*, rho* = rho(x*): the force and the predictor in one pass
        (``IterativeSolver.pressure_predict``), the new x* in the second buffer, then the
        buffers swapped (``best_iterate`` returns the current ones)."""
        p = state.p
        pcisph_update_pressure(p, self.rho_star, self.density_target(self.rho_star),
                               self.step_delta, self.p_min, p)
        if self.x_next.shape != self.x_star.shape:
            self.x_next = np.zeros_like(self.x_star)
        self.pressure_predict(state, self.x_star, self.rho_star, p, dt, self.a_np, self.x_next)
        self.x_star, self.x_next = self.x_next, self.x_star
        self.density(state, self.x_star, self.rho_star)
