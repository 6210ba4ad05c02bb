"""SPH operators shared by every solver (He et al. 2012; docs/physics.md).

All kernels are gather-style numba loops over fixed-capacity neighbour rows: particle i
sums over its fluid neighbours (``nf``, self included) and its wall neighbours (``walls``)
and writes only its own output. Positions are (n, 3) [m]; 2D problems have z = 0. The
neighbour lists, the wall data and the constants travel as named bundles
(``lpsph.core.bundles``: ``nf`` a ``Neighbors``, ``walls`` a ``Walls``, ``consts`` a
``Constants``, ``visc`` a ``Viscosity``, ``g`` the gravity (g0, g1, g2) [m/s^2]); the
callers are the wrappers of ``lpsph.solvers.base`` and the core.

Units: rho [kg/m^3], p [Pa], m [kg] (2D: kg per metre of depth), psi [kg] (same), v [m/s],
accelerations [m/s^2].
"""

import math

import numpy as np
from numba import prange

from lpsph._jit import njit, pjit
from lpsph.core.kernels import f_cubic_r2, w_cubic, w_cubic_r2
from lpsph.core.periodic import min_image


@njit(inline="always")
def pair_offset(xi0, xi1, xi2, y, j, consts):
    """x_i - y_j [m] and its squared length [m^2]: the first lines of every pair term. The
    minimum image with ``bundles.PeriodicConstants`` (a periodic scene), the plain
    difference with ``bundles.Constants``: chosen by the type of ``consts`` when the kernel
    compiles, so a non-periodic kernel is the code it was (``periodic.min_image``)."""
    d0 = xi0 - y[j, 0]
    d1 = xi1 - y[j, 1]
    d2 = xi2 - y[j, 2]
    d0, d1, d2 = min_image(d0, d1, d2, consts)
    return d0, d1, d2, d0 * d0 + d1 * d1 + d2 * d2


@njit(inline="always")
def pressure_coef(m, qi, qj):
    """- m (p_i/rho_i^2 + p_j/rho_j^2): the symmetric pressure pair term's factor of
    grad W_ij = f_cubic x_ij, from q = p / rho^2 of both (``over_rho2``)."""
    return -m * (qi + qj)


@njit(inline="always")
def over_rho2_into(p, rho, q):
    """q_i = p_i / rho_i^2 [m^5/(kg s^2)] of every particle (a parallel loop where inlined
    into a parallel kernel)."""
    for i in prange(p.shape[0]):
        q[i] = p[i] / (rho[i] * rho[i])


@njit(inline="always")
def over_rho2(p, rho):
    """``over_rho2_into`` into a new array: the pressure passes divide once per particle
    instead of once per pair (1.18x faster at 110,592 particles, 1 thread; the same value,
    bit for bit, as the division in the pair term)."""
    q = np.empty(p.shape[0])
    over_rho2_into(p, rho, q)
    return q


@njit(inline="always")
def artificial_viscosity_coef(m, ach, vx, rhoi, rhoj, r2, eps2):
    """- m Pi_ij (Monaghan 1992), Pi_ij with ach = alpha c_s h and vx = v_ij . x_ij: the
    artificial viscosity pair term's factor of grad W_ij (0 for separating pairs)."""
    return m * ach * min(vx, 0.0) / (0.5 * (rhoi + rhoj) * (r2 + eps2))



@pjit
def density_summation(x, nf, walls, consts, out):
    """Summation density (Akinci et al. 2012, eq. 4):

        rho_i = sum_f m W_if + sum_b Psi_b W_ib   [kg/m^3]

    (the wall pressures and coefficients of ``walls`` are not used).
    """
    nf_idx, nf_cnt = nf.idx, nf.cnt
    xb, nb_start, nb_idx, nb_cnt, psi = walls.xb, walls.start, walls.idx, walls.cnt, walls.psi
    m, inv_h, sig = consts.m, consts.inv_h, consts.sig
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        s = 0.0
        for k in range(nf_cnt[i]):  # no branch: W = 0 from 2h on (pairs of a Verlet skin)
            j = nf_idx[i, k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, x, j, consts)
            s += w_cubic_r2(r2, inv_h, sig)
        s *= m
        for k in range(nb_start[i], nb_start[i] + nb_cnt[i]):
            j = nb_idx[k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, xb, j, consts)
            s += psi[j] * w_cubic_r2(r2, inv_h, sig)
        out[i] = s


@pjit
def density_shepard(x, rho_sum, nf, consts, out):
    """Randles & Libersky (1996) normalised (Shepard) density, second of two passes:

        rho_i = sum_f m W_if / sum_f (m / rho_f) W_if
              = sum_f W_if / sum_f (W_if / rho_f)             [kg/m^3]

    over the fluid neighbours f (self included), with the volumes m / rho_f taken from
    ``rho_sum``, the summation density of the same positions (first pass,
    ``density_summation``, walls included there). So rho_i is the kernel-weighted harmonic
    mean of the summation densities around i, and compression against a wall still shows
    through them. It smooths the free-surface deficiency of the summation rather than
    cancelling it: a light surface particle enters its neighbours' means too. On a 2D
    half-plane lattice at h = 1.2 dx the surface row rises from 0.785 to 0.833 rho0 and the
    row below falls from 0.996 to 0.943 rho0 (tests/core/test_sph.py). Two choices, both
    measured (docs/robustness.md):
    * the volumes come from the summation: taken from this function's own previous output,
      rho = rho0 is a fixed point (a resting start never leaves it);
    * the walls stay out of the normalisation (as if they carried the density of particle
      i, where their terms cancel): counted with their rest volumes Psi_b / rho0 they pull
      rho_i towards rho0 at a wall, and a WCSPH dam-break front then passes through the wall.
    """
    nf_idx, nf_cnt = nf.idx, nf.cnt
    m, inv_h, sig = consts.m, consts.inv_h, consts.sig
    s2 = 4.0 / (inv_h * inv_h)  # support^2: lists kept by a Verlet skin hold farther pairs
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        num = 0.0
        den = 0.0
        for k in range(nf_cnt[i]):
            j = nf_idx[i, k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, x, j, consts)
            if r2 < s2:
                w = w_cubic(math.sqrt(r2), inv_h, sig)
                num += m * w
                den += m / rho_sum[j] * w
        out[i] = num / den


@pjit
def boundary_psi(xb, bb, rho0, consts, out):
    """Akinci et al. (2012) boundary particle mass: V_b = 1 / sum_k W_bk over boundary
    neighbours k (``bb``, fixed rows, self included) [m^d], Psi_b = rho0 V_b [kg]."""
    bb_idx, bb_cnt = bb.idx, bb.cnt
    inv_h, sig = consts.inv_h, consts.sig
    for i in prange(xb.shape[0]):
        s = 0.0
        for k in range(bb_cnt[i]):
            j = bb_idx[i, k]
            d0, d1, d2, r2 = pair_offset(xb[i, 0], xb[i, 1], xb[i, 2], xb, j, consts)
            s += w_cubic(math.sqrt(r2), inv_h, sig)
        out[i] = rho0 / s


@pjit
def viscosity_accel(x, v, rho, nf, consts, visc, g, out):
    """Gravity g plus viscosity accelerations [m/s^2], the Laplacian term in Monaghan's
    (2005) form (``viscosity_form = monaghan``; fluid-fluid pairs, walls are free-slip).

    Artificial viscosity (Monaghan 1992; Becker & Teschner 2007), alpha [1], c_s [m/s]
    (``visc``):
        a_i += - sum_j m Pi_ij grad W_ij,
        Pi_ij = - alpha c_s h (v_ij . x_ij) / (rho_ij (r_ij^2 + 0.01 h^2))  if v_ij . x_ij < 0
        rho_ij = (rho_i + rho_j) / 2.
    Viscous term, dynamic viscosity mu [Pa s]:
        a_i += (mu / rho_i) 2 (d + 2) sum_j (m / rho_j) (v_ij . x_ij) / (r_ij^2 + 0.01 h^2)
               grad W_ij
    (J. J. Monaghan, Smoothed particle hydrodynamics, Rep. Prog. Phys. 68, 1703, 2005; the
    form of Espanol & Revenga 2003; no wall term: no-slip walls need the Morris form). Its
    continuum limit is not the Laplacian: with x_ij x_ij / r^2 under the sum it gives
    (mu / rho) (lap v + 2 grad(div v)), which equals (mu / rho) lap v only for a
    divergence-free field, and on a lattice it gives 79 % of the
    exact shear force at h = 1.2 dx. ``viscosity_accel_morris`` is the Laplacian form, the
    default for mu > 0. With mu = 0 this is the pass of every solver's artificial viscosity
    and gravity.
    """
    nf_idx, nf_cnt = nf.idx, nf.cnt
    m, h, inv_h, sig, dim = consts.m, consts.h, consts.inv_h, consts.sig, consts.dim
    alpha, c_s, mu = visc.alpha, visc.c_s, visc.mu
    g0, g1, g2 = g
    eps2 = 0.01 * h * h
    lapc = 2.0 * (dim + 2)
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
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, x, j, consts)
            # no branch on the pair: F = 0 from 2h on, and the self pair has d = 0, vx = 0
            vx = (vi0 - v[j, 0]) * d0 + (vi1 - v[j, 1]) * d1 + (vi2 - v[j, 2]) * d2
            # - m Pi_ij (0 for separating pairs, and for alpha = 0) plus the Laplacian term
            # (0 for mu = 0): no branch, so the loop vectorises
            coef = (artificial_viscosity_coef(m, ach, vx, rhoi, rho[j], r2, eps2)
                    + cmu / rho[j] * vx / (r2 + eps2))
            f = f_cubic_r2(r2, inv_h, sig)
            a0 += coef * f * d0
            a1 += coef * f * d1
            a2 += coef * f * d2
        out[i, 0] = a0
        out[i, 1] = a1
        out[i, 2] = a2


@pjit
def viscosity_accel_morris(x, v, rho, nf, consts, visc, g, out):
    """Gravity g plus viscosity accelerations [m/s^2], the Laplacian term in the form of
    Morris, Fox & Zhu (1997, J. Comput. Phys. 136, 214; ``viscosity_form = morris``,
    the default; fluid-fluid pairs: the no-slip walls' term is
    ``wall_velocity.viscosity_wall_morris``, a pass of its own, docs/walls.md).

    Artificial viscosity as in ``viscosity_accel`` (alpha [1], c_s [m/s]). Viscous term, a
    uniform dynamic viscosity mu_i = mu_j = mu [Pa s]:
        a_i += sum_j m_j (mu_i + mu_j) / (rho_i rho_j) (x_ij . grad_i W_ij) / (r_ij^2 + eta^2) v_ij
             = sum_j 2 mu m / (rho_i rho_j) F_ij r_ij^2 / (r_ij^2 + eta^2) v_ij,
    eta^2 = 0.01 h^2, grad_i W_ij = F_ij x_ij (F < 0). Its continuum limit is
    (mu / rho) lap v: Brookshaw's (1985) second derivative,
    lap A_i = 2 sum_j (m_j / rho_j) A_ij (x_ij . grad_i W_ij) / r_ij^2, is exact for a
    quadratic field in the integral limit (eta = 0): the odd Taylor term cancels and the
    even one gives -(tr H / d) int r^2 F dV = tr H, since int r^2 F dV = int r . grad W dV
    = -d int W dV = -d. On a lattice the sum deviates from it by the lattice sum's error
    and by eta (tests/core/test_kernel_refs.py measures both). Units: m mu / (rho_i rho_j)
    F_ij is [1/s] in 2D and 3D alike, times v_ij [m/s]: [m/s^2].
    """
    nf_idx, nf_cnt = nf.idx, nf.cnt
    m, h, inv_h, sig = consts.m, consts.h, consts.inv_h, consts.sig
    alpha, c_s, mu = visc.alpha, visc.c_s, visc.mu
    g0, g1, g2 = g
    eps2 = 0.01 * h * h
    ach = alpha * c_s * h
    c2mu = 2.0 * mu * m  # (mu_i + mu_j) m_j
    # the loop of viscosity_accel with Morris's pair term, on purpose: one kernel per form,
    # no branch on the form inside the pair loop
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        vi0 = v[i, 0]
        vi1 = v[i, 1]
        vi2 = v[i, 2]
        rhoi = rho[i]
        cmu = c2mu / rhoi
        a0 = g0
        a1 = g1
        a2 = g2
        for k in range(nf_cnt[i]):
            j = nf_idx[i, k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, x, j, consts)
            # no branch on the pair: F = 0 from 2h on, and the self pair has d = 0, v_ij = 0
            u0 = vi0 - v[j, 0]
            u1 = vi1 - v[j, 1]
            u2 = vi2 - v[j, 2]
            vx = u0 * d0 + u1 * d1 + u2 * d2
            f = f_cubic_r2(r2, inv_h, sig)
            cav = artificial_viscosity_coef(m, ach, vx, rhoi, rho[j], r2, eps2) * f
            cl = cmu / rho[j] * f * r2 / (r2 + eps2)
            a0 += cav * d0 + cl * u0
            a1 += cav * d1 + cl * u1
            a2 += cav * d2 + cl * u2
        out[i, 0] = a0
        out[i, 1] = a1
        out[i, 2] = a2


@pjit
def pressure_accel(x, rho, p, nf, walls, consts, out):
    """Symmetric, momentum-conserving pressure acceleration [m/s^2] (Monaghan 1992) with the
    wall particles b as neighbours of mass Psi_b:

        a_i = - sum_f m (p_i/rho_i^2 + p_f/rho_f^2) grad W_if
              - sum_b Psi_b (bfac p_i/rho_i^2 + p_b/rho_w^2) grad W_ib

    walls.pw (n_wall,) [Pa] the wall pressures p_b, walls.inv_rho_w2 = 1/rho_w^2 [m^6/kg^2]
    (0 for the models without wall pressures: the wall loop is then skipped where p_i = 0),
    walls.bfac [1]. The wall models (``lpsph.solvers.walls``):
    * adami (Adami, Hu & Adams 2012, eq. 27): bfac = 1, p_b extrapolated from the fluid
      (``wall_pressure_adami``), rho_w = rho0: the wall pushes back as fluid would;
    * akinci (Akinci et al. 2012): bfac = 1, p_b = 0: the term derivable from the SPH
      Lagrangian (-d/dx_i of the internal energy through rho_i), energy-conserving;
    * mirrored: bfac = 2, p_b = 0 (p_b = p_i, rho_b = rho_i in the symmetric form).

    The pair loops have no branch (``f_cubic_r2`` is 0 from 2h on, so the farther pairs of
    lists kept by a Verlet skin add nothing, and the self pair has x_ij = 0): they vectorise.
    """
    nf_idx, nf_cnt = nf.idx, nf.cnt
    m, inv_h, sig = consts.m, consts.inv_h, consts.sig
    bfac, inv_rho_w2 = walls.bfac, walls.inv_rho_w2
    q = over_rho2(p, rho)
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        pi = q[i]
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        for k in range(nf_cnt[i]):  # no branch: F = 0 from 2h on, the self pair has d = 0
            j = nf_idx[i, k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, x, j, consts)
            c = pressure_coef(m, pi, q[j]) * f_cubic_r2(r2, inv_h, sig)
            a0 += c * d0
            a1 += c * d1
            a2 += c * d2
        if pi != 0.0 or inv_rho_w2 != 0.0:  # (no wall pressures: the term needs p_i > 0)
            w0, w1, w2 = wall_pressure_term(xi0, xi1, xi2, bfac * pi, i, walls, inv_h, sig, consts)
            a0 += w0
            a1 += w1
            a2 += w2
        out[i, 0] = a0
        out[i, 1] = a1
        out[i, 2] = a2


@pjit
def pressure_predict(x, rho, p, nf, walls, consts, pred, a_out, v_out, x_out):
    """``pressure_accel`` at the positions x and the predictor after it, in one pass:

        a_i = pressure acceleration of p at x (``pressure_accel``)             [m/s^2]
        v*_i = v_i + dt (a_np,i + a_i),   x*_i = x0_i + dt v*_i                [m/s, m]

    pred = (x0, v, a_np, dt) (``bundles.Predictor``: the positions and velocities of time t, the
    other accelerations, or an a_np with no rows for none). PCISPH and i-LPSPH evaluate the
    force at the predicted positions x and predict from x0: x_out must not be x (every
    particle reads its neighbours' x). The force loop is ``pressure_accel``'s, line for line;
    the predictor lines are ``predict_update``'s: the same arithmetic as those two passes,
    repeated here on purpose (one loop over the pairs for both, the results bit for bit)."""
    nf_idx, nf_cnt = nf.idx, nf.cnt
    m, inv_h, sig = consts.m, consts.inv_h, consts.sig
    bfac, inv_rho_w2 = walls.bfac, walls.inv_rho_w2
    x0, v, a_np, dt = pred.x, pred.v, pred.a, pred.dt
    has_a = a_np.shape[0] > 0
    q = over_rho2(p, rho)
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        pi = q[i]
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        for k in range(nf_cnt[i]):  # (pressure_accel's loop)
            j = nf_idx[i, k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, x, j, consts)
            c = pressure_coef(m, pi, q[j]) * f_cubic_r2(r2, inv_h, sig)
            a0 += c * d0
            a1 += c * d1
            a2 += c * d2
        if pi != 0.0 or inv_rho_w2 != 0.0:
            w0, w1, w2 = wall_pressure_term(xi0, xi1, xi2, bfac * pi, i, walls, inv_h, sig, consts)
            a0 += w0
            a1 += w1
            a2 += w2
        a_out[i, 0] = a0
        a_out[i, 1] = a1
        a_out[i, 2] = a2
        if has_a:  # (predict_update's lines: v + dt (a1 + a2))
            v0 = v[i, 0] + dt * (a_np[i, 0] + a0)
            v1 = v[i, 1] + dt * (a_np[i, 1] + a1)
            v2 = v[i, 2] + dt * (a_np[i, 2] + a2)
        else:
            v0 = v[i, 0] + dt * a0
            v1 = v[i, 1] + dt * a1
            v2 = v[i, 2] + dt * a2
        v_out[i, 0] = v0
        v_out[i, 1] = v1
        v_out[i, 2] = v2
        x_out[i, 0] = x0[i, 0] + dt * v0
        x_out[i, 1] = x0[i, 1] + dt * v1
        x_out[i, 2] = x0[i, 2] + dt * v2


@njit(inline="always")
def wall_pressure_term(xi0, xi1, xi2, bpi, i, walls, inv_h, sig, consts):
    """Wall term - sum_b Psi_b (bpi + p_b/rho_w^2) grad W_ib over the wall neighbours of
    fluid particle i at (xi0, xi1, xi2) [m/s^2], bpi = bfac p_i/rho_i^2 (see
    ``pressure_accel``; consts the constants bundle, for ``pair_offset``)."""
    nb_idx, xb, psi, pw, inv_rho_w2 = walls.idx, walls.xb, walls.psi, walls.pw, walls.inv_rho_w2
    s = walls.start[i]
    e = s + walls.cnt[i]
    a0 = 0.0
    a1 = 0.0
    a2 = 0.0
    for k in range(s, e):
        j = nb_idx[k]
        d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, xb, j, consts)
        c = -psi[j] * (bpi + pw[j] * inv_rho_w2) * f_cubic_r2(r2, inv_h, sig)
        a0 += c * d0
        a1 += c * d1
        a2 += c * d2
    return a0, a1, a2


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


@njit
def abs_error_norms(rho, rho0):
    """(mean, max) over particles of the two-sided error |rho_i - rho0| / rho0 [1] (under-
    and over-density alike; rho [kg/m^3]), serial so the sum order is fixed."""
    n = rho.shape[0]
    if n == 0:
        return 0.0, 0.0
    s = 0.0
    mx = 0.0
    for i in range(n):
        e = abs(rho[i] - rho0) / rho0
        s += e
        if e > mx:
            mx = e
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
def fill_rows(g, out):
    """out_i = g for every row i of out (n, 3): a uniform field such as the gravity [m/s^2]
    (NumPy's broadcast assignment of a (3,) row into (n, 3) took 7x as long, 110,592 rows)."""
    g0 = g[0]
    g1 = g[1]
    g2 = g[2]
    for i in prange(out.shape[0]):
        out[i, 0] = g0
        out[i, 1] = g1
        out[i, 2] = g2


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


# chunks of the parallel max reductions: a fixed number, so that the chunks (and the result,
# a max being exact in any order) do not depend on the thread count
MAX_CHUNKS = 64


@pjit
def max_norm(a):
    """max_i |a_i| over an (n, 3) array, in MAX_CHUNKS parallel chunks (exact)."""
    n = a.shape[0]
    part = np.zeros(MAX_CHUNKS)
    for c in prange(MAX_CHUNKS):
        mx = 0.0
        for i in range(c * n // MAX_CHUNKS, (c + 1) * n // MAX_CHUNKS):
            s = a[i, 0] * a[i, 0] + a[i, 1] * a[i, 1] + a[i, 2] * a[i, 2]
            if s > mx:
                mx = s
        part[c] = mx
    return math.sqrt(part.max())


@pjit
def max_norm_sum(a, b):
    """max_i |a_i + b_i| over (n, 3) arrays, in MAX_CHUNKS parallel chunks (exact)."""
    n = a.shape[0]
    part = np.zeros(MAX_CHUNKS)
    for c in prange(MAX_CHUNKS):
        mx = 0.0
        for i in range(c * n // MAX_CHUNKS, (c + 1) * n // MAX_CHUNKS):
            c0 = a[i, 0] + b[i, 0]
            c1 = a[i, 1] + b[i, 1]
            c2 = a[i, 2] + b[i, 2]
            s = c0 * c0 + c1 * c1 + c2 * c2
            if s > mx:
                mx = s
        part[c] = mx
    return math.sqrt(part.max())
