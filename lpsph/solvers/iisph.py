"""Implicit incompressible SPH (Ihmsen, Cornelis, Solenthaler, Horvath & Teschner 2014,
IEEE TVCG 20(3), 426-435), and the pair loops it shares with DFSPH (``lpsph.solvers.dfsph``).

Both solve the pressure Poisson equation of the continuity equation, discretised with the
project's own pressure force (``sph.pressure_accel``: the symmetric form with the walls of the
chosen wall model) and the SPH velocity divergence

    D rho_i / Dt = sum_f m (u_i - u_f) . grad W_if + sum_b Psi_b u_i . grad W_ib   [kg/(m^3 s)]

(static walls, u_b = 0), by relaxed Jacobi. The diagonal of the system is the same quantity
for both methods: with

    G_f = sum_f m grad W_if,   G_b = sum_b Psi_b grad W_ib          [kg m^-(d+1)]
    c_i = (G_f + bfac G_b) . (G_f + G_b) + sum_f m^2 |grad W_if|^2   [kg^2 m^-(2d+2)]

(sums over neighbours f != i, bfac the wall model's factor on p_i), IISPH's diagonal is
a_ii = -dt^2 c_i / rho_i^2 [(kg/m^3)/Pa = s^2/m^2 in 3D] and DFSPH's factor is
alpha_i = rho_i / c_i, so -1/a_ii = rho_i alpha_i / dt^2 (docs/physics.md).
"""

from __future__ import annotations

import numpy as np
from numba import prange

from lpsph._jit import pjit
from lpsph.core.kernels import f_cubic_r2
from lpsph.core.sph import pair_offset
from lpsph.solvers.base import Solver, StepInfo

# relaxation of the Jacobi update (Ihmsen et al. 2014, Section 3.2: omega = 0.5)
OMEGA = 0.5
# warm start: the first iterate is this fraction of the last step's pressure (IISPH paper)
WARM_START = 0.5


@pjit
def diagonal_sums(x, nf, walls, consts, out, count):
    """c_i [kg^2 m^-(2d+2)] of the pressure system's diagonal (module docstring), and in
    ``count`` the number of neighbours (fluid and wall, r < 2h, not i itself); bfac is the
    wall model's (``walls.bfac``; its wall pressures are not read):

        c_i = (G_f + bfac G_b) . (G_f + G_b) + sum_f m^2 |grad W_if|^2,
        G_f = sum_f m grad W_if,  G_b = sum_b Psi_b grad W_ib.

    Derivation (symmetric pressure force with walls, sph.pressure_accel, rho_i fixed): a unit
    p_i gives a_i = -(G_f + bfac G_b) / rho_i^2 and a_f = m grad W_if / rho_i^2 on each
    fluid neighbour f, so the density change dt^2 D(a)/Dt at i is -dt^2 c_i / rho_i^2 =
    a_ii. This is IISPH's a_ii = sum_f m (d_ii - d_fi) . grad W_if + sum_b Psi_b d_ii .
    grad W_ib with d_ii = -dt^2 (G_f + bfac G_b) / rho_i^2 and d_fi = dt^2 m grad W_if /
    rho_i^2, and the denominator of DFSPH's alpha_i with the walls (Bender & Koschier 2017,
    eq. 11 with the boundary of Section 4). The extrapolated wall pressures of the adami
    model depend on p_i too; that coupling is left out of the diagonal (as the papers,
    whose walls carry no pressure of their own).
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
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, x, j)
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
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, xb, j)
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
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, x, j)
            acc += f_cubic_r2(r2, inv_h, sig) * (
                (ui0 - u[j, 0]) * d0 + (ui1 - u[j, 1]) * d1 + (ui2 - u[j, 2]) * d2)
        acc *= m
        for k in range(nb_start[i], nb_start[i] + nb_cnt[i]):
            j = nb_idx[k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, xb, j)
            acc += psi[j] * f_cubic_r2(r2, inv_h, sig) * (
                ui0 * d0 + ui1 * d1 + ui2 * d2)
        out[i] = base[i] + s * acc


@pjit
def jacobi_update(p, pred, rho0, coef, omega, out):
    """Relaxed Jacobi step, clamped at 0 (IISPH eq. 9 with the residual of the predicted
    density; no suction):

        p_i <- max(p_i + omega (pred_i - rho0) coef_i, 0)   [Pa]

    pred [kg/m^3] the predicted density (or rho0 + D rho/Dt for the divergence solve), coef
    from ``jacobi_coefficient``."""
    for i in prange(p.shape[0]):
        q = p[i] + omega * (pred[i] - rho0) * coef[i]
        out[i] = q if q > 0.0 else 0.0


def iisph_aii(c: np.ndarray, rho: np.ndarray, dt: float) -> np.ndarray:
    """IISPH diagonal a_ii = -dt^2 c_i / rho_i^2 [(kg/m^3)/Pa] from ``diagonal_sums``."""
    return -dt * dt * c / (rho * rho)


def dfsph_alpha(c: np.ndarray, rho: np.ndarray) -> np.ndarray:
    """DFSPH factor alpha_i = rho_i / c_i [m^(2d-1)/kg] (Bender & Koschier 2017, eq. 11)
    from ``diagonal_sums``; 0 where c_i = 0."""
    with np.errstate(divide="ignore"):
        return np.where(c > 0.0, rho / np.where(c > 0.0, c, 1.0), 0.0)


class IISPH(Solver):
    """IISPH: relaxed Jacobi on the pressure Poisson equation of the predicted density.

    One step (neighbour lists, density rho and a_np of time t; d the dimension):
        c_i, a_ii = -dt^2 c_i / rho_i^2                 (diagonal_sums, once per step)
        p^0 = 0.5 p(t - dt)                             (warm start, as the paper)
        v* = v + dt (a_np + a_p(p)),  rho*_i = rho_i + dt D rho_i / Dt (v*)     (iterate 0)
        repeat k = 1, 2, ...:
            p_i <- max(p_i + omega (rho*_i - rho0) / (-a_ii), 0),  omega = 0.5
            a_p = pressure acceleration(p) at x(t) (sph.pressure_accel, walls included)
            v* = v + dt (a_np + a_p),  rho* = rho + dt D rho/Dt(v*),  e_k = err(rho*)
        until the stop test (base.StopTest, as PCISPH: eta, min/max_iterations, stall)
        x(t + dt) = x + dt v*
    rho* - rho0 is the residual of Ihmsen et al.'s system A p = rho0 - rho_adv, (A p)_i =
    dt^2 D_i(a_p), applied through the shared pressure force, so each iteration is their
    eq. 9 (two pair loops). The convergence trace holds the errors of this linearised
    prediction; the step's recorded error is that of the summation density at x(t + dt)
    (one density pass, phase monitor), as for every solver.
    """

    def __init__(self, cfg, fluid, scene, name="iisph"):
        super().__init__(cfg, fluid, scene, name=name, iterative=True)
        self.min_it = cfg.get("min_iterations")
        self.max_it = cfg.get("max_iterations")
        self.omega = OMEGA
        self.warm_start = WARM_START

    def attrs(self):
        return {**super().attrs(), "jacobi_omega": self.omega, "warm_start": self.warm_start}

    def initialize(self, state):
        super().initialize(state)
        n = state.n
        self.c = np.zeros(n)  # diagonal sums c_i
        self.coef = np.zeros(n)  # -1/a_ii [Pa per kg/m^3]
        self.count = np.zeros(n, dtype=np.int64)  # neighbours within 2h, walls included

    def diagonal(self, state) -> None:
        """c_i at x(t) (``diagonal_sums``, the wall model's bfac)."""
        self.check_rows(state, c=self.c, count=self.count)
        diagonal_sums(state.x, state.nf, self.walls.bundle(state), self.fluid.consts, self.c,
                      self.count)

    def rate(self, state, u, base, s, out) -> None:
        """out = base + s D(u) at x(t) (``density_rate``)."""
        self.check_rows(state, u=u, base=base, out=out)
        density_rate(state.x, u, state.nf, self.walls.bundle(state), self.fluid.consts, base, s,
                     out)

    def _predict(self, state, dt, p):
        """a_p(p) at x(t), v* = v + dt (a_np + a_p), x* = x + dt v*, rho* = rho + dt D(v*)."""
        self.pressure_accel(state, state.x, state.rho, p, self.a_p)
        self.predict_state(state, dt, self.a_np, self.a_p)
        self.rate(state, self.v_star, state.rho, dt, self.rho_star)

    def step(self, state, dt, trace=False):
        self.prepare(state)
        self.timer.start("pressure")
        self.diagonal(state)
        return self.density_solve(state, dt, trace)

    def density_solve(self, state, dt, trace) -> StepInfo:
        """The constant-density solve of the step (class docstring); ends the step."""
        f = self.fluid
        t = self.timer
        t.start("pressure")
        p = state.p
        p *= self.warm_start
        jacobi_coefficient(self.c, state.rho, dt * dt, self.count, 0, self.coef)
        self._predict(state, dt, p)
        mean, mx = self.errors(self.rho_star)
        conv = [(mean, mx)] if trace else None
        stop = self.stop_test(self.min_it, self.max_it)
        stop.begin(mean, mx)
        best = (p, self.x_star, self.v_star, self.rho_star)
        self.keep_best(*best)

        def correct():
            jacobi_update(p, self.rho_star, f.rho0, self.coef, self.omega, p)
            self._predict(state, dt, p)

        it, mean, mx = self.iterate(stop, correct, conv, best)
        met = stop.met(mean, mx)
        t.start("monitor")  # the density of the new positions, the step's recorded error
        self.density(state, self.x_star, self.rho_star)
        mean, mx = self.errors(self.rho_star)
        self.accept(state, self.a_p)
        t.stop()
        return StepInfo(dt=dt, iterations=it, density_error_mean=mean, density_error_max=mx,
                        hit_cap=not met and not stop.stalled, stalled=stop.stalled,
                        convergence=conv)
