"""Implicit incompressible SPH (Ihmsen, Cornelis, Solenthaler, Horvath & Teschner 2014,
IEEE TVCG 20(3), 426-435), and the pair loops it shares with DFSPH (``lpsph.solvers.dfsph``).

Both solve the pressure Poisson equation of the continuity equation, discretised with the
project's own pressure force (``sph.pressure_accel``: the symmetric form with the walls of the
chosen wall model) and the SPH velocity divergence

    D rho_i / Dt = sum_f m (u_i - u_f) . grad W_if + sum_b Psi_b u_i . grad W_ib   [kg/(m^3 s)]

(static walls, u_b = 0; a moving wall's part, sum_b Psi_b u_b . grad W_ib, comes off in
``IISPH.rate``: docs/walls.md), by relaxed Jacobi. The diagonal of the system is the same quantity
for both methods: with

    G_f = sum_f m grad W_if,   G_b = sum_b Psi_b grad W_ib          [kg m^-(d+1)]
    c_i = (G_f + bfac G_b) . (G_f + G_b) + sum_f m^2 |grad W_if|^2   [kg^2 m^-(2d+2)]

(sums over neighbours f != i, bfac the wall model's factor on p_i), IISPH's diagonal is
a_ii = -dt^2 c_i / rho_i^2 [(kg/m^3)/Pa = s^2/m^2 in 3D] and DFSPH's factor is
alpha_i = rho_i / c_i, so -1/a_ii = rho_i alpha_i / dt^2 (docs/iisph-dfsph.md).

Derivation of c_i (symmetric pressure force with walls, sph.pressure_accel, rho_i fixed): a
unit p_i gives a_i = -(G_f + bfac G_b) / rho_i^2 and a_f = m grad W_if / rho_i^2 on each
fluid neighbour f, so the density change dt^2 D(a)/Dt at i is -dt^2 c_i / rho_i^2 = a_ii.
This is IISPH's a_ii = sum_f m (d_ii - d_fi) . grad W_if + sum_b Psi_b d_ii . grad W_ib with
d_ii = -dt^2 (G_f + bfac G_b) / rho_i^2 and d_fi = dt^2 m grad W_if / rho_i^2, and the
denominator of DFSPH's alpha_i with the walls (Bender & Koschier 2017, eq. 11 with the
boundary of Section 4). The extrapolated wall pressures of the adami model depend on p_i
too; that coupling is left out of the diagonal (as the papers, whose walls carry no
pressure of their own). c_i is computed in the pass that opens the step, with the density
and the pair data (``lpsph.solvers.pairs.density_diagonal``), or with ``pair_data = off`` in
a pass of its own (``diagonal_sums``).
"""

from __future__ import annotations

import numpy as np
from numba import prange

from lpsph._jit import pjit
from lpsph.core.bundles import Predictor
from lpsph.core.kernels import f_cubic_r2
from lpsph.core.sph import pair_offset
from lpsph.solvers.iterative import IterativeSolver
from lpsph.solvers.pairs import (
    DTYPES,
    PairStore,
    density_diagonal,
    pressure_over_rho2,
    pressure_pairs,
    rate_pairs,
)

# relaxation of the Jacobi update (Ihmsen et al. 2014, Section 3.2: omega = 0.5)
OMEGA = 0.5
# warm start: the first iterate is this fraction of the last step's pressure (IISPH paper)
WARM_START = 0.5


@pjit
def diagonal_sums(x, nf, walls, consts, out, count):
    """c_i [kg^2 m^-(2d+2)] of the pressure system's diagonal (module docstring, with its
    derivation), and in ``count`` the number of neighbours (fluid and wall, r < 2h, not i
    itself); bfac is the wall model's (``walls.bfac``; its wall pressures are not read):

        c_i = (G_f + bfac G_b) . (G_f + G_b) + sum_f m^2 |grad W_if|^2,
        G_f = sum_f m grad W_if,  G_b = sum_b Psi_b grad W_ib.

    The separate diagonal pass of ``pair_data = off``; with pair data the pass that opens the
    step computes c_i with the density and the gradients (``pairs.density_diagonal``).
    """
    nf_idx, nf_cnt = nf.idx, nf.cnt
    xb, nb_start, nb_idx, nb_cnt, psi = walls.xb, walls.start, walls.idx, walls.cnt, walls.psi
    bfac = walls.bfac
    m, inv_h, sig = consts.m, consts.inv_h, consts.sig
    s2 = 4.0 / (inv_h * inv_h)
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        f0 = 0.0
        f1 = 0.0
        f2 = 0.0
        sq = 0.0
        nn = 0
        for k in range(nf_cnt[i]):
            j = nf_idx[i, k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, x, j, consts)
            c = m * f_cubic_r2(r2, inv_h, sig)  # (self: d = 0 adds nothing)
            f0 += c * d0
            f1 += c * d1
            f2 += c * d2
            sq += c * c * r2
            nn += (r2 > 0.0) * (r2 < s2)
        b0 = 0.0
        b1 = 0.0
        b2 = 0.0
        for k in range(nb_start[i], nb_start[i] + nb_cnt[i]):
            j = nb_idx[k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, xb, j, consts)
            c = psi[j] * f_cubic_r2(r2, inv_h, sig)
            b0 += c * d0
            b1 += c * d1
            b2 += c * d2
            nn += (r2 > 0.0) * (r2 < s2)
        count[i] = nn
        out[i] = ((f0 + bfac * b0) * (f0 + b0) + (f1 + bfac * b1) * (f1 + b1)
                  + (f2 + bfac * b2) * (f2 + b2) + sq)


@pjit
def jacobi_coefficient(c, rho, s, count, n_min, out):
    """out_i = rho_i^2 / (s c_i) [Pa per (kg/m^3) for s = dt^2, Pa s per (kg/m^3) for s = dt]:
    -1/a_ii of IISPH (s = dt^2), rho_i alpha_i / dt^k of DFSPH; 0 where c_i = 0 (a particle
    without neighbours gets no pressure) or where count_i < n_min (``clear_unsolved``)."""
    for i in prange(c.shape[0]):
        ok = c[i] > 0.0 and count[i] >= n_min
        out[i] = rho[i] * rho[i] / (s * c[i]) if ok else 0.0


@pjit
def clear_unsolved(coef, value, out):
    """out_i = value where coef_i = 0: the particles the solve leaves out (their pressure 0,
    their error that of rest)."""
    for i in prange(coef.shape[0]):
        if coef[i] == 0.0:
            out[i] = value


@pjit
def density_rate(x, u, nf, walls, consts, base, s, out):
    """out_i = base_i + s D_i(u), the SPH velocity divergence of a field u (n, 3) (static walls;
    the wall pressures and coefficients of ``walls`` are not read):

        D_i(u) = sum_f m (u_i - u_f) . grad W_if + sum_b Psi_b u_i . grad W_ib

    u a velocity [m/s]: D_i is D rho_i / Dt [kg/(m^3 s)]; with base = rho_i, s = dt it is the
    predicted density rho*_i = rho_i + dt D rho_i / Dt (IISPH eq. 4, DFSPH Section 3.3).
    The loops have no branch (f_cubic_r2 is 0 from 2h on, the self pair adds F(0) * 0): the
    pass runs once or twice per iteration, and so it vectorises. (Its loop is the gather
    of ``sph.density_summation`` over the same bundles, by design: one kernel per pair sum,
    since numba cannot take the pair term as an argument without a call per pair.)"""
    nf_idx, nf_cnt = nf.idx, nf.cnt
    xb, nb_start, nb_idx, nb_cnt, psi = walls.xb, walls.start, walls.idx, walls.cnt, walls.psi
    m, inv_h, sig = consts.m, consts.inv_h, consts.sig
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        ui0 = u[i, 0]
        ui1 = u[i, 1]
        ui2 = u[i, 2]
        acc = 0.0
        for k in range(nf_cnt[i]):
            j = nf_idx[i, k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, x, j, consts)
            acc += f_cubic_r2(r2, inv_h, sig) * (
                (ui0 - u[j, 0]) * d0 + (ui1 - u[j, 1]) * d1 + (ui2 - u[j, 2]) * d2)
        acc *= m
        for k in range(nb_start[i], nb_start[i] + nb_cnt[i]):
            j = nb_idx[k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, xb, j, consts)
            acc += psi[j] * f_cubic_r2(r2, inv_h, sig) * (
                ui0 * d0 + ui1 * d1 + ui2 * d2)
        out[i] = base[i] + s * acc


@pjit
def jacobi_update(p, pred, rho0, coef, omega, p_min, out):
    """Relaxed Jacobi step, clamped at p_min (IISPH eq. 9 with the residual of the density the
    solve is driven by; p_min = 0: no suction, -inf: signed pressure, ``pressure_clamp``):

        p_i <- max(p_i + omega (pred_i - rho0) coef_i, p_min)   [Pa]

    pred [kg/m^3] the linearised predicted density, or the summation density at the predicted
    positions (``stop_density``), or rho0 + D rho/Dt for the divergence solve; coef from
    ``jacobi_coefficient``."""
    for i in prange(p.shape[0]):
        q = p[i] + omega * (pred[i] - rho0) * coef[i]
        out[i] = q if q > p_min else p_min


def iisph_aii(c: np.ndarray, rho: np.ndarray, dt: float) -> np.ndarray:
    """IISPH diagonal a_ii = -dt^2 c_i / rho_i^2 [(kg/m^3)/Pa] from ``diagonal_sums``."""
    return -dt * dt * c / (rho * rho)


def dfsph_alpha(c: np.ndarray, rho: np.ndarray) -> np.ndarray:
    """DFSPH factor alpha_i = rho_i / c_i [m^(2d-1)/kg] (Bender & Koschier 2017, eq. 11)
    from ``diagonal_sums``; 0 where c_i = 0."""
    with np.errstate(divide="ignore"):
        return np.where(c > 0.0, rho / np.where(c > 0.0, c, 1.0), 0.0)




class IISPH(IterativeSolver):
    """IISPH: relaxed Jacobi on the pressure Poisson equation of the predicted density.

    One step (neighbour lists, density rho and a_np of time t; d the dimension):
        rho_i, c_i, a_ii = -dt^2 c_i / rho_i^2, pair data      (one pass, density_diagonal)
        p^0 = 0.5 p(t - dt)                             (warm start, as the paper)
        v* = v + dt (a_np + a_p(p)),  rho*_i = rho_i + dt D rho_i / Dt (v*)     (iterate 0)
        repeat k = 1, 2, ...:
            p_i <- max(p_i + omega (rho*_i - rho0) / (-a_ii), 0),  omega = 0.5
            a_p = pressure acceleration(p) at x(t) (sph.pressure_accel, walls included)
            v* = v + dt (a_np + a_p),  rho* = rho + dt D rho/Dt(v*),  e_k = err(rho*)
        until the stop test (iterative.StopTest, as PCISPH: eta, min/max_iterations, stall)
        x(t + dt) = x + dt v*
    rho* - rho0 is the residual of Ihmsen et al.'s system A p = rho0 - rho_adv, (A p)_i =
    dt^2 D_i(a_p), applied through the shared pressure force, so each iteration is their
    eq. 9 (two pair loops, reading the pair data of the step: ``lpsph.solvers.pairs``).

    With ``pressure_clamp`` off the update is signed (no max(., 0)) and the stop test
    two-sided. In a domain periodic on every axis without walls the system has a null mode,
    the constant pressure (no force on a uniform distribution), that Jacobi leaves free to
    drift: each update is followed by p -= mean(p) (``Solver.remove_null_mode``), and the
    update and stop test read rho* against its mean (``Solver.density_target``: the mean
    density of such a box is fixed, the constant part of rho* - rho0 is in the null mode).
    A free surface or the clamp fixes the level (p = 0 there), so nothing is removed
    otherwise.

    ``stop_density`` chooses the density the iteration is driven by and stops on:
    * predicted (Ihmsen et al.): the linearised rho* above. The convergence trace holds its
      errors; the step's recorded error is that of the summation density at x(t + dt) (one
      density pass, phase monitor), as for every solver, and lies above eta where the
      linearisation errs (at impacts and splashes);
    * measured: rho*_i is the summation density at the predicted positions x* = x + dt v*
      (with the step's lists), the residual of the nonlinear equations rho_i(x*(p)) = rho0,
      iterated with the same diagonal a_ii. Each iteration's second pass is then a density
      pass at x* in place of D rho/Dt, the last one is the step's recorded density (no
      monitor pass), and the stop test reads the error the step records.
    """

    def __init__(self, cfg, fluid, scene, name="iisph"):
        super().__init__(cfg, fluid, scene, name=name, iterative=True)
        self.omega = OMEGA
        self.warm_start = WARM_START
        self.measured = cfg.get("stop_density") == "measured"
        self.pair_data = cfg.get("pair_data")
        self.pairs = PairStore(DTYPES[self.pair_data])
        self.pd = None  # the step's PairData bundle (set by open_step)

    def attrs(self):
        return {**super().attrs(), "jacobi_omega": self.omega, "warm_start": self.warm_start,
                "stop_density": "measured" if self.measured else "predicted",
                "pair_data": self.pair_data}

    def initialize(self, state):
        super().initialize(state)
        n = state.n
        self.c = np.zeros(n)  # diagonal sums c_i
        self.coef = np.zeros(n)  # -1/a_ii [Pa per kg/m^3]
        self.count = np.zeros(n, dtype=np.int64)  # neighbours within 2h, walls included
        self.q = np.zeros(n)  # p / rho^2 of the pressure pass
        self.wall_rate = np.zeros(n if state.walls_move else 0)  # moving walls' part of D
        if self.visits_pairs_once:
            state.mark_lists()

    @property
    def visits_pairs_once(self) -> bool:
        """Whether the solve calls ``pairs.rate_pairs``, whose pass visits each pair once and
        needs lists that mark each row's first j > i (``State.mark_lists``; the list build
        then counts them): with pair data, IISPH with the predicted density (its iterations'
        D rho/Dt). The measured density's iterations make density passes instead, and its
        lists are left unmarked."""
        return self.pairs.stored and not self.measured

    def open_step(self, state) -> None:
        """Lists at x(t) (phase neighbors), then rho(t), c_i, the neighbour counts and the
        step's pair data (``diagonal``; phase density)."""
        self.update_lists(state)
        self.timer.start("density")
        self.diagonal(state, density=True)
        self.timer.stop()

    def diagonal(self, state, density: bool = False) -> None:
        """c_i and the neighbour counts at x(t) with the state's current lists, and with
        ``density`` the density rho(t) (kept as it is while current: Verlet lists reused,
        ``State.density_current``). With pair data one pass (``pairs.density_diagonal``: the
        density, c_i, the gradients; with ``density = shepard`` the normalisation follows from
        its summation, ``Solver.shepard_density``); with pair_data off the separate density
        and diagonal passes (``diagonal_sums``), and DFSPH's D rho/Dt of v(t) in a pass of
        its own."""
        self.check_rows(state, c=self.c, count=self.count, rho_sum=self.rho_sum)
        walls = self.walls.bundle(state)
        v, div = self.divergence_input(state)
        current = state.density_current or not density
        if state.walls_move:  # the moving walls' part of D rho/Dt at x(t) (docs/walls.md)
            if self.wall_rate.shape[0] != state.n:
                self.wall_rate = np.zeros(state.n)
            self.count_pass(state, fluid=False)
            self.wall_velocity.divergence(state, walls, self.wall_rate)
        if self.pairs.stored:
            self.pd = self.pairs.bundle(state)
            self.count_pass(state)
            density_diagonal(state.x, state.nf, walls, self.fluid.consts, self.pd, v,
                             self.rho_sum, self.c, self.count, div)
            if v is not None and state.walls_move:
                div -= self.wall_rate
            if not current:
                if self.shepard:
                    self.shepard_density(state, state.x, self.rho_sum, state.rho)
                else:
                    state.rho, self.rho_sum = self.rho_sum, state.rho
            return
        if not current:
            self.density(state, state.x, self.rho_star)
            state.rho, self.rho_star = self.rho_star, state.rho
        self.count_pass(state)
        diagonal_sums(state.x, state.nf, walls, self.fluid.consts, self.c, self.count)
        if v is not None:
            self.rate(state, v, np.zeros(state.n), 1.0, div)

    def divergence_input(self, state):
        """The velocities whose divergence the opening pass computes, and its output (none
        for IISPH: None, and an array without rows)."""
        return None, self.c[:0]

    def rate(self, state, u, base, s, out, moving: bool = True) -> None:
        """out = base + s D(u) at x(t) (``pairs.rate_pairs``, or ``density_rate`` with
        pair_data off); u a velocity (moving True: the moving walls' part of D, the step's
        ``wall_rate``, comes off where walls move) or an acceleration (moving False: the
        walls' acceleration is 0)."""
        self.check_rows(state, u=u, base=base, out=out)
        self.count_pass(state, wall=not self.pairs.stored)
        if self.pairs.stored:
            if np.may_share_memory(base, out):  # (rate_pairs sums the pairs into out first)
                raise ValueError("rate: out must not share memory with base")
            if not state.lists_marked:  # (a call outside this solver's solve)
                state.mark_lists()
            rate_pairs(state.x, u, state.nf, self.pd, self.fluid.consts, base, s, out)
        else:
            density_rate(state.x, u, state.nf, self.walls.bundle(state), self.fluid.consts, base,
                         s, out)
        if moving and state.walls_move:  # D_i(u) - sum_b Psi_b u_b . grad W_ib
            out -= s * self.wall_rate

    def pressure_step(self, state, dt, p, a, gravity=True) -> None:
        """a_p(p) at x(t) (walls included; gravity False: no hydrostatic wall term), then
        v* = v + dt (a + a_p), x* = x + dt v* (a None: v* = v + dt a_p), into a_p, v_star,
        x_star: ``pairs.pressure_pairs`` in one pass, or with pair_data off
        ``sph.pressure_accel`` and the predictor."""
        if self.pairs.stored:
            self.check_rows(state, p=p, q=self.q, a_p=self.a_p, v_star=self.v_star,
                            x_star=self.x_star)
            self.wall_pressure(state, state.x, state.rho, p, gravity)
            pressure_over_rho2(p, state.rho, self.q)
            a0 = self.a_np[:0] if a is None else a
            if a is not None:
                self.check_rows(state, a=a)
            self.count_pass(state, wall=self.walls.inv_rho_w2 != 0.0)
            pressure_pairs(self.q, state.nf, self.pd, self.walls.bundle(state), self.fluid.consts,
                           Predictor(state.x, state.v, a0, float(dt)), self.a_p, self.v_star,
                           self.x_star)
        else:
            self.pressure_accel(state, state.x, state.rho, p, self.a_p, gravity=gravity)
            if a is None:
                self.predict_state(state, dt, self.a_p)
            else:
                self.predict_state(state, dt, a, self.a_p)

    def _predict(self, state, dt, p):
        """a_p(p) at x(t), v* = v + dt (a_np + a_p), x* = x + dt v*, then rho*: rho + dt D(v*)
        (predicted) or the summation density at x* (measured)."""
        self.pressure_step(state, dt, p, self.a_np)
        if self.measured:
            self.density(state, self.x_star, self.rho_star)
        else:
            self.rate(state, self.v_star, state.rho, dt, self.rho_star)

    def begin_step(self, state, dt):
        """Lists, rho(t), c_i and the pair data (``open_step``), then a_np(t)."""
        self.open_step(state)
        self.nonpressure(state)

    def start_pressure(self, state, dt, p) -> None:
        """The density solve's first iterate: p^0 = 0.5 p(t - dt) (Ihmsen et al. 2014)."""
        p *= self.warm_start

    def end_pressure(self, state, dt, p) -> None:
        """After the density solve (DFSPH keeps its warm start here)."""

    def begin_pressure(self, state, dt):
        """The warm start (``start_pressure``) and the Jacobi coefficients -1/a_ii."""
        self.start_pressure(state, dt, state.p)
        jacobi_coefficient(self.c, state.rho, dt * dt, self.count, 0, self.coef)

    def first_prediction(self, state, dt):
        """Iterate 0 from the warm-started pressure (``_predict``)."""
        self._predict(state, dt, state.p)

    def correct(self, state, dt):
        """One relaxed Jacobi update of p (``jacobi_update``), then the new prediction."""
        p = state.p
        jacobi_update(p, self.rho_star, self.density_target(self.rho_star), self.coef, self.omega,
                      self.p_min, p)
        self.remove_null_mode(p)
        self._predict(state, dt, p)

    def finish_pressure(self, state, dt, mean, mx):
        """``end_pressure``; with the predicted density, the summation density of the new
        positions (phase monitor) gives the step's recorded error."""
        self.end_pressure(state, dt, state.p)
        if not self.measured:
            self.timer.start("monitor")
            self.density(state, self.x_star, self.rho_star)
            mean, mx = self.errors(self.rho_star)
        elif self.null_mode:  # the stop test read solve_errors
            mean, mx = self.errors(self.rho_star)
        return mean, mx

    def nbytes(self) -> int:
        return self.pairs.nbytes()
