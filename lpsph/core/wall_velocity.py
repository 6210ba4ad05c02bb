"""Walls with a velocity: the no-slip viscous term and the moving wall's continuity term
(docs/walls.md).

Every wall particle b carries a prescribed velocity u_b [m/s] (0 unless its scene sets one:
``Scene.v_boundary``) and a wall type, free-slip or no-slip (``Scene.boundary_no_slip``).
The wall particles do not move: u_b is the velocity of a wall that slides along itself (a
lid), which the fluid feels through its viscous and continuity terms only.

* No-slip (Adami, Hu & Adams 2012, J. Comput. Phys. 231, 7057, eq. 22-23): the fluid
  velocity extrapolated to the wall particle, v~_b = sum_f v_f W_bf / sum_f W_bf, and its
  ghost velocity v_b = 2 u_b - v~_b, so that the velocity interpolated at the wall face is
  u_b (``wall_ghost_velocity``); the viscous term of the fluid-wall pairs then takes v_b in
  Morris's form (``viscosity_wall_morris``). A free-slip wall adds no viscous term.
* Continuity with a moving wall: the wall pairs' part of D rho_i / Dt is
  sum_b Psi_b (u_i - u_b) . grad W_ib; the solvers sum u_i . G_b, and
  ``wall_velocity_divergence`` gives the rest, w_i = sum_b Psi_b u_b . grad W_ib, with the
  prescribed u_b (not the ghost velocity: Adami et al. 2012, Section 2.3).

Kernels of the fluid-wall pairs only, passes of their own: a run without no-slip or moving
walls never calls them, and its fluid-fluid passes keep their arithmetic. Units as in
``lpsph.core.sph``.
"""

import math

from numba import prange

from lpsph._jit import pjit
from lpsph.core.kernels import f_cubic_r2, w_cubic
from lpsph.core.sph import pair_offset


@pjit
def wall_ghost_velocity(xb, wf, x, v, ub, no_slip, consts, out):
    """The ghost velocities [m/s] of the wall particles (Adami, Hu & Adams 2012, eq. 22-23):

        v~_w = sum_f v_f W_wf / sum_f W_wf,     out_w = 2 u_w - v~_w     (no-slip wall)
        out_w = u_w                                                       (free-slip wall)

    over the fluid neighbours f of wall particle w (wall-to-fluid lists ``wf``, compressed
    rows), xb (n_wall, 3) [m], x, v (n, 3) the fluid positions [m] and velocities [m/s],
    ub (n_wall, 3) the prescribed wall velocities [m/s], no_slip (n_wall,) [1] 1.0 for a
    no-slip wall particle, 0.0 for a free-slip one. A no-slip wall particle without fluid
    neighbours gets u_w (no fluid sees it)."""
    wf_start, wf_idx, wf_cnt = wf.start, wf.idx, wf.cnt
    inv_h, sig = consts.inv_h, consts.sig
    s2 = 4.0 / (inv_h * inv_h)
    # the Shepard loop of walls.wall_pressure_adami over the same lists, written out: one
    # kernel per wall quantity, no callback in a numba pair loop
    for w in prange(xb.shape[0]):
        sw = 0.0
        s0 = 0.0
        s1 = 0.0
        s2v = 0.0
        if no_slip[w] != 0.0:
            xw0 = xb[w, 0]
            xw1 = xb[w, 1]
            xw2 = xb[w, 2]
            for k in range(wf_start[w], wf_start[w] + wf_cnt[w]):
                f = wf_idx[k]
                d0, d1, d2, r2 = pair_offset(xw0, xw1, xw2, x, f, consts)
                if r2 < s2:
                    wk = w_cubic(math.sqrt(r2), inv_h, sig)
                    sw += wk
                    s0 += v[f, 0] * wk
                    s1 += v[f, 1] * wk
                    s2v += v[f, 2] * wk
        if sw > 0.0:
            out[w, 0] = 2.0 * ub[w, 0] - s0 / sw
            out[w, 1] = 2.0 * ub[w, 1] - s1 / sw
            out[w, 2] = 2.0 * ub[w, 2] - s2v / sw
        else:
            out[w, 0] = ub[w, 0]
            out[w, 1] = ub[w, 1]
            out[w, 2] = ub[w, 2]


@pjit
def viscosity_wall_morris(x, v, rho, walls, vg, no_slip, consts, visc, rho0, out):
    """Adds the viscous term of the fluid-wall pairs in Morris's form [m/s^2] to out (n, 3)
    (the fluid-fluid part is ``sph.viscosity_accel_morris``; Morris, Fox & Zhu 1997, with
    the wall particles of Adami, Hu & Adams 2012 as the neighbours j):

        a_i += sum_b s_b 2 mu Psi_b / (rho_i rho0) F_ib r_ib^2 / (r_ib^2 + 0.01 h^2) (v_i - v_b)

    the wall particle's mass m_b = Psi_b [kg] (``walls.psi``: rho0 V_b) and density
    rho_b = rho0 [kg/m^3], so m_b / rho_b = V_b its volume; v_b = ``vg`` (n_wall, 3) the
    ghost velocities [m/s] (``wall_ghost_velocity``), s_b = ``no_slip`` (n_wall,) [1]
    (1.0 no-slip, 0.0 free-slip: no term), mu = visc.mu [Pa s], grad_i W_ib = F_ib x_ib.
    Units: Psi_b mu / (rho_i rho0) F_ib is [1/s] in 2D and 3D, times v [m/s]: [m/s^2]. The
    artificial viscosity (visc.alpha) has no wall term."""
    xb, nb_start, nb_idx, nb_cnt, psi = walls.xb, walls.start, walls.idx, walls.cnt, walls.psi
    h, inv_h, sig = consts.h, consts.inv_h, consts.sig
    eps2 = 0.01 * h * h
    c2mu = 2.0 * visc.mu / rho0
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        vi0 = v[i, 0]
        vi1 = v[i, 1]
        vi2 = v[i, 2]
        cmu = c2mu / rho[i]
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        for k in range(nb_start[i], nb_start[i] + nb_cnt[i]):
            b = nb_idx[k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, xb, b, consts)
            cl = cmu * no_slip[b] * psi[b] * f_cubic_r2(r2, inv_h, sig) * r2 / (r2 + eps2)
            a0 += cl * (vi0 - vg[b, 0])
            a1 += cl * (vi1 - vg[b, 1])
            a2 += cl * (vi2 - vg[b, 2])
        out[i, 0] += a0
        out[i, 1] += a1
        out[i, 2] += a2


@pjit
def wall_velocity_divergence(x, walls, ub, consts, out):
    """The moving walls' part of the SPH velocity divergence [kg/(m^3 s)] (module
    docstring):

        out_i = sum_b Psi_b u_b . grad W_ib = sum_b Psi_b F_ib u_b . x_ib

    over the wall neighbours b of fluid particle i, ub (n_wall, 3) the prescribed wall
    velocities [m/s]; D rho_i / Dt = (the solvers' sum with u_b = 0) - out_i."""
    xb, nb_start, nb_idx, nb_cnt, psi = walls.xb, walls.start, walls.idx, walls.cnt, walls.psi
    inv_h, sig = consts.inv_h, consts.sig
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        acc = 0.0
        for k in range(nb_start[i], nb_start[i] + nb_cnt[i]):
            b = nb_idx[k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, xb, b, consts)
            acc += psi[b] * f_cubic_r2(r2, inv_h, sig) * (
                ub[b, 0] * d0 + ub[b, 1] * d1 + ub[b, 2] * d2)
        out[i] = acc
