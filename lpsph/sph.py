"""SPH operators shared by every solver (He et al. 2012, PHYSICS.md section 1).

All kernels are gather-style numba loops over fixed-capacity neighbour rows: particle i
sums over its fluid neighbours (``nf``, self included) and its boundary neighbours (``nb``)
and writes only its own output. Positions are (n, 3) [m]; 2D problems have z = 0.

Units: rho [kg/m^3], p [Pa], m [kg] (2D: kg per metre of depth), psi [kg] (same), v [m/s],
accelerations [m/s^2].
"""

import math

import numpy as np
from numba import prange

from ._jit import njit, pjit
from .kernels import f_cubic, w_cubic


@pjit
def density_summation(x, nf_idx, nf_cnt, xb, nb_start, nb_idx, nb_cnt, psi, m, inv_h, sig, out):
    """Summation density (Akinci et al. 2012, eq. 4):

        rho_i = sum_f m W_if + sum_b Psi_b W_ib   [kg/m^3]
    """
    s2 = 4.0 / (inv_h * inv_h)  # support^2: lists kept by a Verlet skin hold farther pairs
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        s = 0.0
        for k in range(nf_cnt[i]):
            j = nf_idx[i, k]
            d0 = xi0 - x[j, 0]
            d1 = xi1 - x[j, 1]
            d2 = xi2 - x[j, 2]
            r2 = d0 * d0 + d1 * d1 + d2 * d2
            if r2 < s2:
                s += m * w_cubic(math.sqrt(r2), inv_h, sig)
        for k in range(nb_start[i], nb_start[i] + nb_cnt[i]):
            j = nb_idx[k]
            d0 = xi0 - xb[j, 0]
            d1 = xi1 - xb[j, 1]
            d2 = xi2 - xb[j, 2]
            r2 = d0 * d0 + d1 * d1 + d2 * d2
            if r2 < s2:
                s += psi[j] * w_cubic(math.sqrt(r2), inv_h, sig)
        out[i] = s


@pjit
def density_shepard(x, rho_prev, nf_idx, nf_cnt, xb, nb_start, nb_idx, nb_cnt, psi, m, rho0, inv_h,
                    sig, out):
    """Randles & Libersky (1996) normalised (Shepard) density:

        rho_i = (sum_f m W_if + sum_b Psi_b W_ib) / (sum_f (m / rho_f) W_if + sum_b (Psi_b / rho0) W_ib)

    rho_prev [kg/m^3] are the densities of the previous evaluation (the volumes m/rho_f).
    Near a free surface the kernel deficiency cancels between numerator and denominator.
    """
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        num = 0.0
        den = 0.0
        for k in range(nf_cnt[i]):
            j = nf_idx[i, k]
            d0 = xi0 - x[j, 0]
            d1 = xi1 - x[j, 1]
            d2 = xi2 - x[j, 2]
            w = w_cubic(math.sqrt(d0 * d0 + d1 * d1 + d2 * d2), inv_h, sig)
            num += m * w
            den += m / rho_prev[j] * w
        for k in range(nb_start[i], nb_start[i] + nb_cnt[i]):
            j = nb_idx[k]
            d0 = xi0 - xb[j, 0]
            d1 = xi1 - xb[j, 1]
            d2 = xi2 - xb[j, 2]
            w = w_cubic(math.sqrt(d0 * d0 + d1 * d1 + d2 * d2), inv_h, sig)
            num += psi[j] * w
            den += psi[j] / rho0 * w
        out[i] = num / den


@pjit
def boundary_psi(xb, bb_idx, bb_cnt, rho0, inv_h, sig, out):
    """Akinci et al. (2012) boundary particle mass: V_b = 1 / sum_k W_bk over boundary
    neighbours k (self included) [m^d], Psi_b = rho0 V_b [kg]."""
    for i in prange(xb.shape[0]):
        s = 0.0
        for k in range(bb_cnt[i]):
            j = bb_idx[i, k]
            d0 = xb[i, 0] - xb[j, 0]
            d1 = xb[i, 1] - xb[j, 1]
            d2 = xb[i, 2] - xb[j, 2]
            s += w_cubic(math.sqrt(d0 * d0 + d1 * d1 + d2 * d2), inv_h, sig)
        out[i] = rho0 / s


@pjit
def viscosity_accel(x, v, rho, nf_idx, nf_cnt, m, h, inv_h, sig, alpha, c_s, mu, dim,
                    g0, g1, g2, out):
    """Gravity plus viscosity accelerations [m/s^2] (fluid-fluid pairs; walls are free-slip).

    Artificial viscosity (Monaghan 1992; Becker & Teschner 2007), alpha [1], c_s [m/s]:
        a_i += - sum_j m Pi_ij grad W_ij,
        Pi_ij = - alpha c_s h (v_ij . x_ij) / (rho_ij (r_ij^2 + 0.01 h^2))  if v_ij . x_ij < 0
        rho_ij = (rho_i + rho_j) / 2.
    Laplacian viscosity, dynamic viscosity mu [Pa s]: the paper's eq. 6 (Mueller et al. 2003)
    a_i = (mu / rho_i) lap v_i, with the Laplacian in the Morris et al. (1997) / Monaghan
    (2005) form, because the cubic spline's own second derivative changes sign:
        lap v_i = 2 (d + 2) sum_j (m / rho_j) (v_ij . x_ij) / (r_ij^2 + 0.01 h^2) grad W_ij.
    """
    eps2 = 0.01 * h * h
    lapc = 2.0 * (dim + 2)
    s2 = 4.0 / (inv_h * inv_h)  # support^2: lists kept by a Verlet skin hold farther pairs
    ach = alpha * c_s * h
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        vi0 = v[i, 0]
        vi1 = v[i, 1]
        vi2 = v[i, 2]
        rhoi = rho[i]
        cmu = mu / rhoi * lapc * m
        a0 = g0
        a1 = g1
        a2 = g2
        for k in range(nf_cnt[i]):
            j = nf_idx[i, k]
            d0 = xi0 - x[j, 0]
            d1 = xi1 - x[j, 1]
            d2 = xi2 - x[j, 2]
            r2 = d0 * d0 + d1 * d1 + d2 * d2
            if r2 > 0.0 and r2 < s2:  # not self, inside the support (no `continue`: 2.3x
                # faster measured, the loop stays one block)
                vx = (vi0 - v[j, 0]) * d0 + (vi1 - v[j, 1]) * d1 + (vi2 - v[j, 2]) * d2
                coef = 0.0
                if alpha > 0.0:  # - m Pi_ij, only for approaching pairs (vx < 0)
                    coef = m * ach * min(vx, 0.0) / (0.5 * (rhoi + rho[j]) * (r2 + eps2))
                if mu > 0.0:
                    coef += cmu / rho[j] * vx / (r2 + eps2)
                f = f_cubic(math.sqrt(r2), inv_h, sig)
                a0 += coef * f * d0
                a1 += coef * f * d1
                a2 += coef * f * d2
        out[i, 0] = a0
        out[i, 1] = a1
        out[i, 2] = a2


@pjit
def pressure_accel(x, rho, p, nf_idx, nf_cnt, xb, nb_start, nb_idx, nb_cnt, psi, m, inv_h, sig, bfac,
                   out):
    """Symmetric, momentum-conserving pressure acceleration [m/s^2] (Monaghan 1992) and the
    Akinci et al. (2012) wall term with the fluid particle's own pressure:

        a_i = - sum_f m (p_i/rho_i^2 + p_f/rho_f^2) grad W_if
              - bfac sum_b Psi_b p_i/rho_i^2 grad W_ib

    bfac = 1 is Akinci's eq. and the one derivable from the SPH Lagrangian (the wall term is
    -d/dx_i of the internal energy through rho_i), so energy is conserved. bfac = 2 is the
    "mirrored" reading (p_b = p_i, rho_b = rho_i in the symmetric pair form); measured here it
    is not conservative: a resting 2D tank under WCSPH without viscosity gains kinetic energy
    from 1e-4 to 60 J/m in 0.5 s and blows up, while bfac = 1 stays bounded (0.3 J/m).
    """
    s2 = 4.0 / (inv_h * inv_h)  # support^2: lists kept by a Verlet skin hold farther pairs
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        pi = p[i] / (rho[i] * rho[i])
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        for k in range(nf_cnt[i]):
            j = nf_idx[i, k]
            d0 = xi0 - x[j, 0]
            d1 = xi1 - x[j, 1]
            d2 = xi2 - x[j, 2]
            r2 = d0 * d0 + d1 * d1 + d2 * d2
            if r2 > 0.0 and r2 < s2:
                r = math.sqrt(r2)
                c = -m * (pi + p[j] / (rho[j] * rho[j])) * f_cubic(r, inv_h, sig)
                a0 += c * d0
                a1 += c * d1
                a2 += c * d2
        if pi != 0.0:
            w0, w1, w2 = _wall_pressure(xi0, xi1, xi2, pi, nb_start[i], nb_start[i] + nb_cnt[i],
                                        nb_idx, xb, psi, bfac, inv_h, sig, s2)
            a0 += w0
            a1 += w1
            a2 += w2
        out[i, 0] = a0
        out[i, 1] = a1
        out[i, 2] = a2


@njit
def _wall_pressure(xi0, xi1, xi2, pi, s, e, nb_idx, xb, psi, bfac, inv_h, sig, s2):
    """Akinci wall term - bfac sum_b Psi_b p_i/rho_i^2 grad W_ib over nb_idx[s:e] [m/s^2]."""
    a0 = 0.0
    a1 = 0.0
    a2 = 0.0
    for k in range(s, e):
        j = nb_idx[k]
        d0 = xi0 - xb[j, 0]
        d1 = xi1 - xb[j, 1]
        d2 = xi2 - xb[j, 2]
        r2 = d0 * d0 + d1 * d1 + d2 * d2
        if r2 > 0.0 and r2 < s2:
            c = -psi[j] * bfac * pi * f_cubic(math.sqrt(r2), inv_h, sig)
            a0 += c * d0
            a1 += c * d1
            a2 += c * d2
    return a0, a1, a2


@pjit
def wcsph_accel(x, v, rho, p, nf_idx, nf_cnt, xb, nb_start, nb_idx, nb_cnt, psi, m, h, inv_h,
                sig, bfac, alpha, c_s, g0, g1, g2, out):
    """Gravity + Monaghan artificial viscosity + pressure in one pass over the pairs [m/s^2]
    (WCSPH with alpha > 0 and mu = 0): the sum of ``viscosity_accel`` and ``pressure_accel``
    (same formulas, see there), one gather per pair instead of two (2D flowing dam break,
    1 thread: 1.49 ms against 1.29 + 1.00 ms, measured)."""
    eps2 = 0.01 * h * h
    s2 = 4.0 / (inv_h * inv_h)
    ach = alpha * c_s * h
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        vi0 = v[i, 0]
        vi1 = v[i, 1]
        vi2 = v[i, 2]
        rhoi = rho[i]
        pi = p[i] / (rhoi * rhoi)
        a0 = g0
        a1 = g1
        a2 = g2
        for k in range(nf_cnt[i]):
            j = nf_idx[i, k]
            d0 = xi0 - x[j, 0]
            d1 = xi1 - x[j, 1]
            d2 = xi2 - x[j, 2]
            r2 = d0 * d0 + d1 * d1 + d2 * d2
            if r2 > 0.0 and r2 < s2:
                vx = (vi0 - v[j, 0]) * d0 + (vi1 - v[j, 1]) * d1 + (vi2 - v[j, 2]) * d2
                rj = rho[j]
                coef = (m * ach * min(vx, 0.0) / (0.5 * (rhoi + rj) * (r2 + eps2))
                        - m * (pi + p[j] / (rj * rj)))
                f = f_cubic(math.sqrt(r2), inv_h, sig)
                a0 += coef * f * d0
                a1 += coef * f * d1
                a2 += coef * f * d2
        if pi != 0.0:
            w0, w1, w2 = _wall_pressure(xi0, xi1, xi2, pi, nb_start[i], nb_start[i] + nb_cnt[i],
                                        nb_idx, xb, psi, bfac, inv_h, sig, s2)
            a0 += w0
            a1 += w1
            a2 += w2
        out[i, 0] = a0
        out[i, 1] = a1
        out[i, 2] = a2


@pjit
def density_error(rho, rho0, out):
    """Per-particle compression error e_i = max(rho_i - rho0, 0) / rho0 [1]."""
    for i in prange(rho.shape[0]):
        e = (rho[i] - rho0) / rho0
        out[i] = e if e > 0.0 else 0.0


@njit
def error_norms(err):
    """(mean, max) of the per-particle error, serial so the sum order is fixed."""
    n = err.shape[0]
    if n == 0:
        return 0.0, 0.0
    s = 0.0
    mx = 0.0
    for i in range(n):
        s += err[i]
        if err[i] > mx:
            mx = err[i]
    return s / n, mx


@pjit
def euler_update(x, v, a, dt, x_out, v_out):
    """Symplectic Euler: v_out = v + dt a; x_out = x + dt v_out."""
    for i in prange(x.shape[0]):
        for k in range(3):
            vn = v[i, k] + dt * a[i, k]
            v_out[i, k] = vn
            x_out[i, k] = x[i, k] + dt * vn


@pjit
def predict_update(x, v, a1, a2, dt, x_out, v_out):
    """Predictor with two accelerations: v_out = v + dt (a1 + a2); x_out = x + dt v_out."""
    for i in prange(x.shape[0]):
        for k in range(3):
            vn = v[i, k] + dt * (a1[i, k] + a2[i, k])
            v_out[i, k] = vn
            x_out[i, k] = x[i, k] + dt * vn


@njit
def kinetic_energy(v, m):
    s = 0.0
    for i in range(v.shape[0]):
        s += v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1] + v[i, 2] * v[i, 2]
    return 0.5 * m * s


@njit
def max_norm(a):
    mx = 0.0
    for i in range(a.shape[0]):
        s = a[i, 0] * a[i, 0] + a[i, 1] * a[i, 1] + a[i, 2] * a[i, 2]
        if s > mx:
            mx = s
    return math.sqrt(mx)


@pjit
def inside_domain(x, lo, hi, dim, keep):
    """keep[i] = x_i finite and lo <= x_i <= hi in the first dim axes [m]; returns the number
    kept. One parallel pass, no temporaries (the per-step domain check of the time loop)."""
    n = x.shape[0]
    k = 0
    for i in prange(n):
        ok = math.isfinite(x[i, 0]) and math.isfinite(x[i, 1]) and math.isfinite(x[i, 2])
        for a in range(dim):
            if not (x[i, a] >= lo[a] and x[i, a] <= hi[a]):
                ok = False
        keep[i] = ok
        k += 1 if ok else 0
    return k


@pjit
def all_finite(a):
    """True when every entry of the (n, 3) array is finite."""
    bad = 0
    for i in prange(a.shape[0]):
        if not (math.isfinite(a[i, 0]) and math.isfinite(a[i, 1]) and math.isfinite(a[i, 2])):
            bad += 1
    return bad == 0


def permute_rows(arr: np.ndarray, order: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(arr[order])
