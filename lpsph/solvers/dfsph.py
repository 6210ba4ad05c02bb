"""Divergence-free SPH (Bender & Koschier 2015, SCA; 2017, IEEE TVCG 23(3), 1193-1206)."""

from __future__ import annotations

import numpy as np
from numba import prange

from lpsph._jit import pjit
from lpsph.solvers.iisph import IISPH, clear_unsolved, jacobi_coefficient, jacobi_update
from lpsph.solvers.iterative import StopTest
from lpsph.solvers.pcisph import prototype_gradients

# the persistent arrays of the warm starts: the divergence solve's pressure times dt [Pa s]
# and the density solve's pressure times dt^2 [Pa s^2], independent of dt (the next step
# divides by its own dt, as SPlisHSPlasH's TimeStepDFSPH stores them)
PV_KEY = "dfsph_pv_dt"
P_KEY = "dfsph_p_dt2"
# warm start: the first iterate of each solve is this fraction of the last step's value
# (SPlisHSPlasH), and at most the limits below
WARM_START = 0.5
# the limits of the stored values, SPlisHSPlasH's 0.5 m^2/s (divergence) and 2.5e-4 m^2
# (density) on its p dt^k / rho_i^2 times rho0, so here p_v dt <= 0.5 rho_i^2 / rho0 [Pa s]
# and p dt^2 <= 2.5e-4 rho_i^2 / rho0 [Pa s^2]
WARM_LIMIT_DIVERGENCE = 0.5  # [m^2/s]
WARM_LIMIT_DENSITY = 2.5e-4  # [m^2]
# particle deficiency: a particle with fewer neighbours than this fraction of a full lattice
# neighbourhood (within 2h) takes no part in the divergence solve (SPlisHSPlasH's rule: 7
# neighbours in 2D, 20 in 3D, about 60 % of a full neighbourhood at its support of 2 dx)
DEFICIENT_FRACTION = 0.6


@pjit
def warm_start(stored, limit, rho, rho0, cond, scale, out):
    """The first iterate of a DFSPH solve from the last step's stored value (SPlisHSPlasH's
    TimeStepDFSPH, 2.11 to its current version):

        out_i = 0.5 min(stored_i, limit rho_i^2 / rho0) scale   where cond_i > 0, else 0

    stored p dt^k [Pa s^k], limit [m^2 s^(2-k)], scale = 1 / dt^k: the density solve (k = 2,
    cond = rho_adv,i - rho0, the density the step would reach without pressure above rest)
    and the divergence solve (k = 1, cond = D rho_i/Dt of v(t), a compressing particle)."""
    for i in prange(out.shape[0]):
        cap = limit * rho[i] * rho[i] / rho0
        w = stored[i] if stored[i] < cap else cap
        out[i] = 0.5 * w * scale if cond[i] > 0.0 else 0.0


@pjit
def advected_excess(rho, rate_v, rate_a, rho0, dt, out):
    """rho_adv,i - rho0 = rho_i + dt (D_i(v') + dt D_i(a_np)) - rho0 [kg/m^3]: the density of
    v_adv = v' + dt a_np, the velocity the density solve starts from, above rest (v' the
    divergence-free velocity, a_np the non-pressure accelerations; D is linear, so its two
    parts come from the divergence solve's last rate and from D(a_np)); rate_v = rho0 + D(v')
    [kg/m^3] as the divergence solve leaves it, rate_a = D(a_np) [kg/(m^3 s^2)]."""
    for i in prange(out.shape[0]):
        out[i] = rho[i] + dt * ((rate_v[i] - rho0) + dt * rate_a[i]) - rho0


@pjit
def wall_gravity_rate(gb, g, out):
    """D_i(g) = g . G_b,i [kg/(m^3 s^2)]: the velocity divergence of a uniform field g (the
    gravity, the non-pressure acceleration without viscosity), in which only the walls'
    term is left (D_i(u) = m sum_f (u_i - u_f) . grad W_if + u_i . G_b,i)."""
    g0, g1, g2 = g
    for i in prange(out.shape[0]):
        out[i] = g0 * gb[i, 0] + g1 * gb[i, 1] + g2 * gb[i, 2]


@pjit
def masked_density_error(rho, rho0, coef, two_sided, out):
    """e_i = max(rho_i - rho0, 0) / rho0 [1] (``two_sided``: |rho_i - rho0| / rho0, for signed
    pressure) where coef_i != 0, 0 where coef_i = 0 (the particles a solve leaves out)."""
    for i in prange(rho.shape[0]):
        e = (rho[i] - rho0) / rho0
        if two_sided:
            e = abs(e)
        out[i] = e if e > 0.0 and coef[i] != 0.0 else 0.0


class DFSPH(IISPH):
    """DFSPH: a divergence-free solve of the velocity, then the constant-density solve.

    One step (neighbour lists, rho, alpha_i = rho_i / c_i, the pair data and D rho/Dt of v(t)
    from one pass, pairs.density_diagonal; all shared by both solves):
      1. divergence-free solve of v(t) at x(t) (Bender & Koschier 2017, Algorithm 2):
            p_v^0 = warm start (``warm_start``: 0.5 of the last step's p_v dt, over dt, where
                    D rho_i/Dt (v) > 0)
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
      3. constant-density solve (Algorithm 3) as IISPH, from p^0 = 0.5 of the last step's
            p dt^2, over dt^2, where the advected density rho_adv = rho + dt D rho/Dt (v' +
            dt a_np) is above rest (``warm_start``, ``advected_excess``), with
            p_i <- max(p_i + omega (rho*_i - rho0) rho_i alpha_i / dt^2, 0),
         until the density stop test (eta, error_norm, stop_density); x(t + dt) = x + dt v*.
    With ``pressure_clamp`` off both Jacobi updates are signed, both stop tests two-sided
    (|D rho/Dt| and |rho* - rho0|), the warm starts everywhere; in a domain periodic on every
    axis without walls each update of either solve takes the mean pressure out (the
    constant null mode of its Poisson equation, ``Solver.remove_null_mode``).
    The paper's stiffness kappa_i is p_i / rho_i (its force -sum m (kappa_i/rho_i +
    kappa_j/rho_j) grad W_ij is sph.pressure_accel with p = kappa rho). omega is the
    ``dfsph_relaxation`` option. The paper's Algorithms 2 and 3 take the full step, omega =
    1: kappa_i = (rho*_i - rho0) alpha_i / dt^2 and kappa_v,i = (D rho_i/Dt) alpha_i / dt, as
    SPlisHSPlasH's TimeStepDFSPH did up to 2.11; from 2.13 on it relaxes both Jacobi updates
    by 0.5, the default here: at rest the Jacobi step is PCISPH's correction with 2 omega in
    place of 1, whose largest eigenvalue (lpsph.solvers.stability: 1.26 in 2D at h = 1.2 dx,
    1.41 in 3D at h = dx) puts omega = 1 past 2, the limit of a converging iteration
    (docs/iisph-dfsph.md). The warm starts are SPlisHSPlasH's (0.5 of the last step's values,
    stored times dt^k so that they rescale when dt changes, limited as WARM_LIMIT_*, only
    where the solve has something to correct). The paper runs the
    divergence solve at the end of a step, after the neighbour search of x(t + dt); here it
    opens the next step on the same lists, positions and alpha: the same arithmetic, so the
    state recorded at the end of a step has the velocity before that correction.
    """

    def __init__(self, cfg, fluid, scene):
        super().__init__(cfg, fluid, scene, name="dfsph")
        self.eta_div = cfg.get("eta_divergence")
        self.omega = cfg.get("dfsph_relaxation")
        self.warm_start = WARM_START
        self._ones = np.zeros(0)  # (warm_condition)
        self.n_min = int(np.ceil(DEFICIENT_FRACTION
                                 * len(prototype_gradients(fluid.dx, fluid.h, fluid.dim))))

    def attrs(self):
        return {**super().attrs(), "eta_divergence": self.eta_div,
                "divergence_error_norm": "mean", "divergence_min_neighbors": self.n_min,
                "warm_start_limit_divergence": WARM_LIMIT_DIVERGENCE,
                "warm_start_limit_density": WARM_LIMIT_DENSITY}

    def initialize(self, state):
        super().initialize(state)
        n = state.n
        self.coef_v = np.zeros(n)
        self.rho0_arr = np.full(n, self.fluid.rho0)
        self.p_v = np.zeros(n)
        self.div = np.zeros(n)  # D rho/Dt of v(t) [kg/(m^3 s)], then of a_np [kg/(m^3 s^2)]
        self.excess = np.zeros(n)  # rho_adv - rho0 [kg/m^3]
        for key in (PV_KEY, P_KEY):
            if state.persistent.get(key, np.zeros(0)).shape[0] != n:
                state.persistent[key] = np.zeros(n)

    @property
    def visits_pairs_once(self) -> bool:
        """With pair data always: the divergence solve calls ``pairs.rate_pairs``."""
        return self.pairs.stored

    def divergence_input(self, state):
        self.check_rows(state, div=self.div)
        return state.v, self.div

    def divergence_errors(self, rho):
        """(mean, max) of max(D rho/Dt, 0) / rho0 [1/s] (with signed pressure |D rho/Dt| /
        rho0) over the solved particles (rho = rho0 + D rho/Dt; those the solve leaves out
        count as 0)."""
        masked_density_error(rho, self.fluid.rho0, self.coef_v, self.signed, self.err)
        return self.error_norms(self.err)

    def _predict_divergence(self, state, dt, pv):
        """a_p(p_v) at x(t) (no hydrostatic wall term), v' = v + dt a_p, rho0 + D rho/Dt(v')."""
        self.pressure_step(state, dt, pv, None, gravity=False)
        self.rate(state, self.v_star, self.rho0_arr, 1.0, self.rho_star)

    def divergence_solve(self, state, dt) -> int:
        """Step 1 of the class docstring: makes state.v divergence-free; returns iterations.
        Leaves rho0 + D rho/Dt(v') in rho_star (the density solve's warm start reads it)."""
        f = self.fluid
        pv = self.p_v
        warm_start(state.persistent[PV_KEY], WARM_LIMIT_DIVERGENCE, state.rho, f.rho0,
                   self.warm_condition(self.div), 1.0 / dt, pv)
        jacobi_coefficient(self.c, state.rho, dt, self.count, self.n_min, self.coef_v)
        clear_unsolved(self.coef_v, 0.0, pv)
        self._predict_divergence(state, dt, pv)
        mean, mx = self.divergence_errors(self.rho_star)
        c = self.cfg
        stop = StopTest("mean", self.eta_div, c.get("max_error_factor"), 1, self.max_it,
                        c.get("stall_iterations"))
        stop.begin(mean, mx)
        best = (pv, self.v_star, self.rho_star)
        self.keep_best(*best)

        def correct():
            jacobi_update(pv, self.rho_star, f.rho0, self.coef_v, self.omega, self.p_min, pv)
            self.remove_null_mode(pv)
            self._predict_divergence(state, dt, pv)

        it, _, _ = self.iterate(stop, correct, None, best, self.divergence_errors)
        state.v, self.v_star = self.v_star, state.v
        np.multiply(pv, dt, out=state.persistent[PV_KEY])
        return it

    def warm_condition(self, cond):
        """Where a solve warm-starts (``warm_start``'s cond > 0): where it has something to
        correct under the clamp (cond, a compressing particle); with signed pressure
        everywhere (the stored negative pressures too, without the clamp's lower limit)."""
        if not self.signed:
            return cond
        if self._ones.shape != cond.shape:
            self._ones = np.ones_like(cond)
        return self._ones

    def start_pressure(self, state, dt, p):
        """p^0 from the last step's p dt^2 where rho_adv > rho0 (class docstring, step 3)."""
        f = self.fluid
        if self.viscous or not self.pairs.stored:  # D(a_np): one pass
            self.rate(state, self.a_np, np.zeros(state.n), 1.0, self.div, moving=False)
        else:  # a_np = g: only the walls' term is left
            wall_gravity_rate(self.pd.gb, f.g, self.div)
        advected_excess(state.rho, self.rho_star, self.div, f.rho0, dt, self.excess)
        warm_start(state.persistent[P_KEY], WARM_LIMIT_DENSITY, state.rho, f.rho0,
                   self.warm_condition(self.excess), 1.0 / (dt * dt), p)

    def end_pressure(self, state, dt, p):
        np.multiply(p, dt * dt, out=state.persistent[P_KEY])

    def step(self, state, dt, trace=False):
        self.open_step(state)
        t = self.timer
        t.start("divergence")
        it_v = self.divergence_solve(state, dt)
        self.nonpressure(state)
        info = self.pressure_solve(state, dt, trace)
        info.iterations_divergence = it_v
        return info
