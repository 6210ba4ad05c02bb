"""Particle shifting (``shifting = lind``; docs/periodic.md, Particle shifting).

After a step's position update every particle away from a free surface moves down the
gradient of the particle concentration (Lind, Xu, Stansby & Rogers 2012, J. Comput. Phys.
231, 1499, eq. 9-10; the Fickian form of Xu, Stansby & Laurence 2009):

    C_i      = sum_f (m / rho0) W_if + sum_b (Psi_b / rho0) W_ib                [1]
    grad C_i = sum_f (m / rho0) T_if grad W_if + sum_b (Psi_b / rho0) T_ib grad W_ib   [1/m]
    T_ij     = 1 + R (W_ij / W(dx))^4
    dr_i     = -D_i grad C_i,   D_i = min(A h |v_i| dt, D_MAX h^2)              [m, m^2]

A = ``shifting_coef`` [1] (Lind et al.: 2), h [m], v_i the velocity at the end of the step
[m/s], dt [s]; grad_i W_if = F(r_if) (x_i - x_f), pair vectors by ``sph.pair_offset`` (the
minimum image in a periodic box). The volumes are the rest volumes m / rho0 and, for the
wall particles, Psi_b / rho0 (Akinci et al. 2012, the walls' share of the summation
density): C_i is then the summation density over rho0, 1 inside the fluid and at a wall,
the concentration of Lind et al.'s incompressible SPH. T_ij (R = 0.2, dx the rest spacing) is
Lind et al.'s weight from Monaghan's (2000) tensile-instability term: it raises the push of
close pairs, so the shift also separates pairs and lines of particles at a uniform
concentration, the disorder a density-controlled solver shows.

Free surface (off near the surface): a particle with C_i < ``SURFACE_C`` is a surface
particle, and a particle with a surface particle within 2h (itself included) is not shifted:
near the surface the kernel sum misses the empty side, grad C_i points into the fluid and
the shift would pull the particles out through the surface. That is the particles whose
kernel support reaches past the surface; Lind et al. keep the tangential part of the shift
there, which this leaves out. In a domain without a free surface (periodic on every axis,
or closed by walls) C_i stays near 1 and every particle is shifted.

The velocities are corrected to the shifted positions by the first-order Taylor term, as
Lind et al. correct theirs (``shifting_velocity = taylor``, the default):

    v_i <- v_i + (dr_i . grad) v_i,   grad v_i = sum_f (m / rho0) (v_f - v_i) grad W_if

(fluid neighbours; ``none`` keeps v_i, an error of the order of |dr| |grad v|).

Both passes gather (each particle writes only its own rows), so the result does not depend
on the thread count. They read the step's neighbour lists (built at the step's start), the
lists every solver's end-of-step density uses too.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from lpsph._jit import njit, pjit
from lpsph.core.kernels import f_cubic_r2, kernel_w, w_cubic_r2
from lpsph.core.sph import pair_offset

# [1] a particle with a concentration below this is a surface particle: the surface row of
# a lattice has 0.79 (2D, h = 1.2 dx) and 0.85 (3D, h = dx), the interior 1 within the
# density error
SURFACE_C = 0.9
# [1] D_i <= D_MAX h^2: the shift is an explicit diffusion step of the concentration, and
# repeated shifts of a jittered periodic lattice in uniform motion (tests/solvers/
# test_shifting.py) even it out at D = 0.2 h^2 and roughen it from D = 0.4 h^2 on (A = 2 at
# the velocity limit dt = 0.3 h / |v| gives 0.6 h^2)
D_MAX = 0.2
# [1] the weight R of the tensile term (``tensile``; Lind et al. 2012 and Monaghan 2000: 0.2)
TENSILE_R = 0.2


@njit(inline="always")
def tensile(w_ratio):
    """1 + R (W_ij / W(dx))^n, R = TENSILE_R, n = 4: the pair weight of the shift's
    gradient (Monaghan 2000's tensile-instability term, as Lind et al. 2012 eq. 11 use it),
    from w_ratio = W_ij / W(dx) [1]."""
    w2 = w_ratio * w_ratio
    return 1.0 + TENSILE_R * w2 * w2


@pjit
def concentration(x, nf, walls, rho0, consts, out):
    """C_i = sum_f (m / rho0) W_if + sum_b (Psi_b / rho0) W_ib [1] (module docstring;
    rho0 [kg/m^3])."""
    nf_idx, nf_cnt = nf.idx, nf.cnt
    xb, nb_start, nb_idx, nb_cnt, psi = walls.xb, walls.start, walls.idx, walls.cnt, walls.psi
    m, inv_h, sig = consts.m, consts.inv_h, consts.sig
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        s = 0.0
        for k in range(nf_cnt[i]):  # (W = 0 from 2h on: the farther pairs of a Verlet skin)
            j = nf_idx[i, k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, x, j, consts)
            s += w_cubic_r2(r2, inv_h, sig)
        s *= m
        for k in range(nb_start[i], nb_start[i] + nb_cnt[i]):
            j = nb_idx[k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, xb, j, consts)
            s += psi[j] * w_cubic_r2(r2, inv_h, sig)
        out[i] = s / rho0


@pjit
def shift_positions(x, v, c, nf, walls, consts, shift, x_out, v_out):
    """x_out_i = x_i + dr_i, dr_i = -D_i grad C_i, D_i = min(coef_dt |v_i|, d_max) [m^2]
    (coef_dt = A h dt [m s]), for the particles with no surface particle (c < c_surf [1])
    within 2h, themselves included; dr_i = 0 for the others (module docstring); and
    v_out_i = v_i + taylor (dr_i . grad) v_i, grad v_i = sum_f (m / rho0) (v_f - v_i)
    grad W_if [1/s] (the first-order Taylor correction to the shifted position; taylor 0 or
    1). shift = (coef_dt, c_surf, 1 / W(dx) [m^d], d_max [m^2], 1 / rho0 [m^3/kg], taylor).
    c: the concentrations of x (``concentration``); x_out not x, v_out not v."""
    nf_idx, nf_cnt = nf.idx, nf.cnt
    xb, nb_start, nb_idx, nb_cnt, psi = walls.xb, walls.start, walls.idx, walls.cnt, walls.psi
    m, inv_h, sig = consts.m, consts.inv_h, consts.sig
    coef_dt, c_surf, inv_wdx, d_max, inv_rho0, taylor = shift
    s2 = 4.0 / (inv_h * inv_h)  # support^2: lists kept by a Verlet skin hold farther pairs
    vf = m * inv_rho0
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        vi0 = v[i, 0]
        vi1 = v[i, 1]
        vi2 = v[i, 2]
        near = c[i] < c_surf
        g0 = 0.0
        g1 = 0.0
        g2 = 0.0
        # grad v_i: G_ab = sum_f (v_f,a - v_i,a) F_if d_b (times m / rho0 below)
        q00 = 0.0
        q01 = 0.0
        q02 = 0.0
        q10 = 0.0
        q11 = 0.0
        q12 = 0.0
        q20 = 0.0
        q21 = 0.0
        q22 = 0.0
        for k in range(nf_cnt[i]):
            j = nf_idx[i, k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, x, j, consts)
            if r2 < s2 and c[j] < c_surf:
                near = True
            fp = f_cubic_r2(r2, inv_h, sig)
            f = fp * tensile(w_cubic_r2(r2, inv_h, sig) * inv_wdx)
            g0 += f * d0
            g1 += f * d1
            g2 += f * d2
            u0 = (v[j, 0] - vi0) * fp
            u1 = (v[j, 1] - vi1) * fp
            u2 = (v[j, 2] - vi2) * fp
            q00 += u0 * d0
            q01 += u0 * d1
            q02 += u0 * d2
            q10 += u1 * d0
            q11 += u1 * d1
            q12 += u1 * d2
            q20 += u2 * d0
            q21 += u2 * d1
            q22 += u2 * d2
        g0 *= vf
        g1 *= vf
        g2 *= vf
        for k in range(nb_start[i], nb_start[i] + nb_cnt[i]):
            j = nb_idx[k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, xb, j, consts)
            f = psi[j] * inv_rho0 * f_cubic_r2(r2, inv_h, sig) * tensile(
                w_cubic_r2(r2, inv_h, sig) * inv_wdx)
            g0 += f * d0
            g1 += f * d1
            g2 += f * d2
        if near:
            r0 = 0.0
            r1 = 0.0
            r2_ = 0.0
        else:
            d = min(coef_dt * math.sqrt(vi0 * vi0 + vi1 * vi1 + vi2 * vi2), d_max)
            r0 = -d * g0
            r1 = -d * g1
            r2_ = -d * g2
        x_out[i, 0] = xi0 + r0
        x_out[i, 1] = xi1 + r1
        x_out[i, 2] = xi2 + r2_
        t = taylor * vf
        v_out[i, 0] = vi0 + t * (q00 * r0 + q01 * r1 + q02 * r2_)
        v_out[i, 1] = vi1 + t * (q10 * r0 + q11 * r1 + q12 * r2_)
        v_out[i, 2] = vi2 + t * (q20 * r0 + q21 * r1 + q22 * r2_)


class Shifting:
    """The shift of ``shifting = lind`` with its scratch arrays (module docstring):
    ``apply(x, v, nf, walls, consts, rho0, dt)`` returns the shifted positions and the
    velocities at them in arrays of its own (the caller swaps them in, ``swap``), A = ``coef``
    [1]; dx [m] the rest spacing and h [m] the smoothing length of the tensile weight's
    W(dx), dim 2 or 3; taylor: correct the velocities to the shifted positions."""

    def __init__(self, coef: float, dx: float, h: float, dim: int, taylor: bool = True):
        self.coef = float(coef)
        self.taylor = bool(taylor)
        self.inv_w_dx = 1.0 / float(kernel_w(np.array([dx]), h, dim)[0])  # [m^d]
        self.c = np.zeros(0)
        self.x_out = np.zeros((0, 3))
        self.v_out = np.zeros((0, 3))

    def apply(self, x: np.ndarray, v: np.ndarray, nf, walls, consts, rho0: float,
              dt: float) -> tuple[np.ndarray, np.ndarray]:
        """(x', v'): the shifted positions (n, 3) [m] of x [m] and the velocities there [m/s]
        (v itself without the Taylor term), over the step dt [s], from the neighbour lists nf
        and the wall bundle walls of x's step. The arrays are this object's buffers: the
        caller keeps x and v as the next ones (``swap``)."""
        n = x.shape[0]
        if self.c.shape[0] != n:
            self.c = np.zeros(n)
        if self.x_out.shape[0] != n:
            self.x_out = np.zeros((n, 3))
        if self.v_out.shape[0] != n:
            self.v_out = np.zeros((n, 3))
        concentration(x, nf, walls, float(rho0), consts, self.c)
        h = consts.h
        shift_positions(x, v, self.c, nf, walls, consts,
                        (self.coef * h * float(dt), SURFACE_C, self.inv_w_dx, D_MAX * h * h,
                         1.0 / float(rho0), 1.0 if self.taylor else 0.0),
                        self.x_out, self.v_out)
        return self.x_out, self.v_out

    def swap(self, old_x: np.ndarray, old_v: np.ndarray) -> None:
        """Keep the unshifted arrays as the next call's output buffers."""
        self.x_out, self.v_out = old_x, old_v
