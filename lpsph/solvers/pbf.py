"""Position Based Fluids (Macklin & Mueller 2013, ACM TOG 32(4), 104), on the shared blocks.

The density constraint of each particle (compression only, so free surfaces do not clump;
SPlisHSPlasH's TimeStepPBF does the same; with ``pressure_clamp`` off it is bilateral,
C_i = rho_i / rho0 - 1, for domains without a free surface, and rho0 the mean of rho* in
a box periodic on every axis, whose mean density no constraint can move:
``Solver.density_target``):

    C_i = max(rho_i / rho0 - 1, 0),   rho_i = sum_f m W_if + sum_b Psi_b W_ib       [1]

with the gradients with respect to the particle positions

    grad_j C_i = -(m / rho0) grad W_ij   (fluid neighbour j != i)                   [1/m]
    grad_i C_i = (1 / rho0) (sum_f m grad W_if + sum_b Psi_b grad W_ib)

one Jacobi iteration of the constraint projection is (their eq. 11-12, without the
artificial pressure s_corr: the clamped constraint keeps the surface from clumping)

    lambda_i = -C_i / (sum_j |grad_j C_i|^2 + |grad_i C_i|^2 + epsilon)             [m^2]
    dx_i = (1 / rho0) (sum_f m (lambda_i + lambda_f) grad W_if
                       + bfac sum_b Psi_b lambda_i grad W_ib)                      [m]
    x*_i += dx_i,

epsilon the constraint-force mixing (``pbf_epsilon`` [1/m^2]; SPlisHSPlasH uses 1e-6), bfac
the wall model's factor on the particle's own term (akinci 1, mirrored 2; the walls carry
no lambda of their own, as Akinci et al.'s boundary in SPlisHSPlasH's PBF).

One step (neighbour lists, density and non-pressure accelerations of time t):
    v* = v + dt a_np,  x* = x + dt v*,  rho* = rho(x*)          (IterativeSolver)
    repeat: lambda, dx at x* (the lists of time t); x* += dx; rho* = rho(x*)
    until the shared stop test (eta, min/max_iterations, stall; base.StopTest)
    v(t + dt) = (x* - x) / dt,  x(t + dt) = x*                  (first-order velocity update)
The iterations' errors are those of the summation density of the corrected positions, the
same measure as every solver's.

Equivalent pressure (state.p, for probes and snapshots): a uniform lambda moves a particle by
dx_i = 2 lambda (m / rho0) sum_f grad W_if, and the symmetric pressure force of a uniform p
moves it by dt^2 a_i = -2 dt^2 p (m / rho0^2) sum_f grad W_if; so the correction's pressure is

    p_i = -rho0 sum_k lambda_i^(k) / dt^2   [Pa]   (summed over the iterations k).
"""

from __future__ import annotations

import numpy as np
from numba import prange

from lpsph import LpsphError
from lpsph._jit import pjit
from lpsph.core.kernels import f_cubic_r2
from lpsph.core.sph import pair_offset
from lpsph.solvers.iterative import IterativeSolver

# the wall models PBF can take: the walls carry no pressure (lambda) of their own
PBF_WALL_MODELS = ("akinci", "mirrored")


@pjit
def pbf_lambda(x, rho, nf, walls, consts, rho0, eps, bilateral, out):
    """lambda_i = -C_i / (sum_j |grad_j C_i|^2 + |grad_i C_i|^2 + eps) [m^2] (module
    docstring), C_i = max(rho_i / rho0 - 1, 0), or with ``bilateral`` (``pressure_clamp``
    off) C_i = rho_i / rho0 - 1; 0 where C_i = 0. x (n, 3) [m], rho (n,) [kg/m^3] the
    density of x, eps [1/m^2]. The gradient sums repeat those of
    ``iisph.diagonal_sums`` on purpose: this loop skips every particle with C_i = 0 (most of
    a splashing flow), which the shared pass cannot (measured: PBF's 3D step 1.15-1.27x slower
    on the shared pass)."""
    nf_idx, nf_cnt = nf.idx, nf.cnt
    xb, nb_start, nb_idx, nb_cnt, psi = walls.xb, walls.start, walls.idx, walls.cnt, walls.psi
    m, inv_h, sig = consts.m, consts.inv_h, consts.sig
    inv_rho0 = 1.0 / rho0
    for i in prange(x.shape[0]):
        c = rho[i] * inv_rho0 - 1.0
        if c <= 0.0 and not bilateral:
            out[i] = 0.0
            continue
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        g0 = 0.0
        g1 = 0.0
        g2 = 0.0
        sq = 0.0
        for k in range(nf_cnt[i]):  # no branch: F = 0 from 2h on, the self pair adds 0
            j = nf_idx[i, k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, x, j, consts)
            f = m * inv_rho0 * f_cubic_r2(r2, inv_h, sig)  # |grad_j C_i| = |f d|
            g0 += f * d0
            g1 += f * d1
            g2 += f * d2
            sq += f * f * r2
        for k in range(nb_start[i], nb_start[i] + nb_cnt[i]):
            j = nb_idx[k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, xb, j, consts)
            f = psi[j] * inv_rho0 * f_cubic_r2(r2, inv_h, sig)
            g0 += f * d0
            g1 += f * d1
            g2 += f * d2
        out[i] = -c / (sq + g0 * g0 + g1 * g1 + g2 * g2 + eps)


@pjit
def pbf_displacement(x, lam, nf, walls, consts, rho0, out):
    """dx_i = (1/rho0) (sum_f m (lambda_i + lambda_f) grad W_if + bfac sum_b Psi_b lambda_i
    grad W_ib) [m] (module docstring); lam (n,) [m^2], bfac the wall bundle's factor."""
    nf_idx, nf_cnt = nf.idx, nf.cnt
    xb, nb_start, nb_idx, nb_cnt, psi = walls.xb, walls.start, walls.idx, walls.cnt, walls.psi
    m, inv_h, sig = consts.m, consts.inv_h, consts.sig
    bfac = walls.bfac
    inv_rho0 = 1.0 / rho0
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        li = lam[i]
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        for k in range(nf_cnt[i]):
            j = nf_idx[i, k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, x, j, consts)
            f = (li + lam[j]) * f_cubic_r2(r2, inv_h, sig)
            a0 += f * d0
            a1 += f * d1
            a2 += f * d2
        a0 *= m
        a1 *= m
        a2 *= m
        for k in range(nb_start[i], nb_start[i] + nb_cnt[i]):
            j = nb_idx[k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, xb, j, consts)
            f = bfac * li * psi[j] * f_cubic_r2(r2, inv_h, sig)
            a0 += f * d0
            a1 += f * d1
            a2 += f * d2
        out[i, 0] = a0 * inv_rho0
        out[i, 1] = a1 * inv_rho0
        out[i, 2] = a2 * inv_rho0


@pjit
def pbf_apply(xs, vs, dx, lam, inv_dt, p_scale, acc, p):
    """One correction applied to the prediction: x* += dx, v* += dx / dt, the step's total
    correction acc += dx [m] and its equivalent pressure p += p_scale lambda [Pa]
    (p_scale = -rho0 / dt^2)."""
    for i in prange(xs.shape[0]):
        for k in range(3):
            xs[i, k] += dx[i, k]
            vs[i, k] += dx[i, k] * inv_dt
            acc[i, k] += dx[i, k]
        p[i] += p_scale * lam[i]


class PBF(IterativeSolver):
    """Position Based Fluids (module docstring): the density constraint projected at the
    predicted positions by Jacobi iterations until the shared stop test holds."""

    def __init__(self, cfg, fluid, scene):
        super().__init__(cfg, fluid, scene, name="pbf", iterative=True)
        if self.wall_model not in PBF_WALL_MODELS:
            raise LpsphError(f"pbf: wall_pressure must be {' or '.join(PBF_WALL_MODELS)} (or "
                             f"auto: akinci); its walls carry no pressure to extrapolate")
        self.eps = cfg.get("pbf_epsilon")

    def default_wall_model(self):
        return "akinci"  # SPlisHSPlasH's PBF: Akinci et al. 2012's boundary particles

    def attrs(self):
        return {**super().attrs(), "pbf_epsilon": self.eps}

    def initialize(self, state):
        super().initialize(state)
        n = state.n
        self.lam = np.zeros(n)  # lambda_i of the current iteration [m^2]
        self.dx = np.zeros((n, 3))  # its displacement [m]
        self.acc = np.zeros((n, 3))  # the step's total correction x(t + dt) - x* [m]

    def begin_pressure(self, state, dt):
        state.p[:] = 0.0
        self.acc[:] = 0.0

    def best_iterate(self, state):
        return (*super().best_iterate(state), self.acc)

    def correct(self, state, dt):
        """One Jacobi iteration at x*: lambda, dx, x* += dx, v* += dx / dt, rho* = rho(x*)."""
        f = self.fluid
        self.check_rows(state, x_star=self.x_star, rho_star=self.rho_star, lam=self.lam,
                        dx=self.dx, acc=self.acc)
        walls = self.walls.bundle(state)
        rho0 = self.density_target(self.rho_star)  # rho0, or with a null mode the mean
        pbf_lambda(self.x_star, self.rho_star, state.nf, walls, f.consts, rho0, self.eps,
                   self.signed, self.lam)
        pbf_displacement(self.x_star, self.lam, state.nf, walls, f.consts, f.rho0, self.dx)
        pbf_apply(self.x_star, self.v_star, self.dx, self.lam, 1.0 / dt, -f.rho0 / (dt * dt),
                  self.acc, state.p)
        self.density(state, self.x_star, self.rho_star)

    def finish_pressure(self, state, dt, mean, mx):
        self.a_p[:] = self.acc / (dt * dt)  # the corrections as an acceleration [m/s^2]
        return super().finish_pressure(state, dt, mean, mx)
