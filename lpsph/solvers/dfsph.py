"""Divergence-free SPH (Bender & Koschier 2015, SCA; 2017, IEEE TVCG 23(3), 1193-1206)."""

from __future__ import annotations

import numpy as np

from lpsph.solvers.base import StopTest
from lpsph.solvers.iisph import IISPH, clear_unsolved, jacobi_coefficient, jacobi_update
from lpsph.solvers.pcisph import prototype_gradients

# the persistent array of the divergence solve's pressure times dt [Pa s] (dt-independent:
# the next step's warm start divides by its own dt)
PV_KEY = "dfsph_pv_dt"
# particle deficiency: a particle with fewer neighbours than this fraction of a full lattice
# neighbourhood (within 2h) takes no part in the divergence solve (SPlisHSPlasH's rule: 7
# neighbours in 2D, 20 in 3D, about 60 % of a full neighbourhood at its support of 2 dx)
DEFICIENT_FRACTION = 0.6


class DFSPH(IISPH):
    """DFSPH: a divergence-free solve of the velocity, then the constant-density solve.

    One step (neighbour lists and rho of x(t); alpha_i = rho_i / c_i once per step, shared by
    both solves, iisph.diagonal_sums):
      1. divergence-free solve of v(t) at x(t) (Bender & Koschier 2017, Algorithm 2):
            p_v^0 = 0.5 p_v(t - dt)                               (warm start)
            v' = v + dt a_p(p_v),  e_i = max(D rho_i / Dt (v'), 0) / rho0   [1/s]
            repeat: p_v,i <- max(p_v,i + omega D rho_i/Dt(v') rho_i alpha_i / dt, 0)
            until mean_i e_i <= eta_divergence (after at least one iteration), or
            max_iterations, or the stall test;  v(t) <- v'
         The walls' extrapolated pressures come from p_v without the hydrostatic term (the
         solve corrects velocities; gravity acts once, in the density solve). A particle
         with fewer than DEFICIENT_FRACTION of a full neighbourhood (a splash droplet, a
         pair meeting at the kernel's edge, where the linearisation fails: grad W -> 0 makes
         alpha_i huge) gets p_v = 0 and error 0, as in SPlisHSPlasH.
      2. a_np from the corrected v (viscosity, gravity);
      3. constant-density solve (Algorithm 3) as IISPH: p^0 = 0.5 p(t - dt),
            p_i <- max(p_i + omega (rho*_i - rho0) rho_i alpha_i / dt^2, 0),
         until the density stop test (eta, error_norm); x(t + dt) = x + dt v*.
    The paper's stiffness kappa_i is p_i / rho_i (its force -sum m (kappa_i/rho_i +
    kappa_j/rho_j) grad W_ij is sph.pressure_accel with p = kappa rho). omega = 0.5 as in
    SPlisHSPlasH's Jacobi form of both solves (the paper's update is omega = 1). The paper
    runs the divergence solve at the end of a step, after the neighbour search of x(t + dt);
    here it opens the next step on the same lists, positions and alpha: the same arithmetic,
    so the state recorded at the end of a step has the velocity before that correction.
    """

    def __init__(self, cfg, fluid, scene):
        super().__init__(cfg, fluid, scene, name="dfsph")
        self.eta_div = cfg.get("eta_divergence")
        self.n_min = int(np.ceil(DEFICIENT_FRACTION
                                 * len(prototype_gradients(fluid.dx, fluid.h, fluid.dim))))

    def attrs(self):
        return {**super().attrs(), "eta_divergence": self.eta_div,
                "divergence_error_norm": "mean", "divergence_min_neighbors": self.n_min}

    def initialize(self, state):
        super().initialize(state)
        n = state.n
        self.coef_v = np.zeros(n)
        self.rho0_arr = np.full(n, self.fluid.rho0)
        self.p_v = np.zeros(n)
        if state.persistent.get(PV_KEY, np.zeros(0)).shape[0] != n:
            state.persistent[PV_KEY] = np.zeros(n)

    def _predict_divergence(self, state, dt, pv):
        """a_p(p_v) at x(t) (no hydrostatic wall term), v' = v + dt a_p, rho0 + D rho/Dt(v')."""
        self.pressure_accel(state, state.x, state.rho, pv, self.a_p, gravity=False)
        self.predict_state(state, dt, self.a_p)
        self.rate(state, self.v_star, self.rho0_arr, 1.0, self.rho_star)
        clear_unsolved(self.coef_v, self.fluid.rho0, self.rho_star)

    def divergence_solve(self, state, dt) -> int:
        """Step 1 of the class docstring: makes state.v divergence-free; returns iterations."""
        f = self.fluid
        pv = self.p_v
        np.multiply(state.persistent[PV_KEY], self.warm_start / dt, out=pv)
        jacobi_coefficient(self.c, state.rho, dt, self.count, self.n_min, self.coef_v)
        clear_unsolved(self.coef_v, 0.0, pv)
        self._predict_divergence(state, dt, pv)
        mean, mx = self.errors(self.rho_star)  # of max(D rho/Dt, 0) / rho0 [1/s]
        c = self.cfg
        stop = StopTest("mean", self.eta_div, c.get("max_error_factor"), 1, self.max_it,
                        c.get("stall_iterations"))
        stop.begin(mean, mx)
        best = (pv, self.v_star)
        self.keep_best(*best)

        def correct():
            jacobi_update(pv, self.rho_star, f.rho0, self.coef_v, self.omega, pv)
            self._predict_divergence(state, dt, pv)

        it, _, _ = self.iterate(stop, correct, None, best)
        state.v, self.v_star = self.v_star, state.v
        np.multiply(pv, dt, out=state.persistent[PV_KEY])
        return it

    def step(self, state, dt, trace=False):
        self.prepare_density(state)
        t = self.timer
        t.start("divergence")
        self.diagonal(state)
        it_v = self.divergence_solve(state, dt)
        self.nonpressure(state)
        info = self.density_solve(state, dt, trace)
        info.iterations_divergence = it_v
        return info
