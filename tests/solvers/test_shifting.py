"""Particle shifting (lpsph.solvers.shifting): the two kernels against a brute-force NumPy sum
(2D and 3D, walls and a free surface, a periodic box by the minimum image), the same result
for 1 and 2 threads, what the shift does (it evens out a disordered periodic lattice; it
leaves the free surface in place), and that with shifting off nothing of it runs."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from lpsph.core.kernels import kernel_grad, kernel_w
from lpsph.core.state import State, make_fluid
from lpsph.inputs.config import resolve
from lpsph.inputs.scenes import build_scene
from lpsph.run.loop import setup
from lpsph.solvers.shifting import (
    D_MAX,
    SURFACE_C,
    TENSILE_R,
    Shifting,
    concentration,
    shift_positions,
)

RHO0 = 1000.0
CASES = {  # scene, resolution, scene parameters
    "tank_2d": ("hydrostatic_2d", "0.5", {}),
    "tank_3d": ("hydrostatic_3d", "0.3", {}),
    "periodic_2d": ("periodic_box_2d", "1", {"length": 0.1}),
    "periodic_3d": ("periodic_box_3d", "1", {"length": 0.08, "dx": 0.01}),
}


def _state(case, jitter=0.05, seed=3):
    """A scene's state with jittered positions, random velocities and its lists."""
    name, res, params = CASES[case]
    sc = build_scene(name, res, **params)
    fl = make_fluid(sc, RHO0, 9.81)
    st = State(sc, fl)
    rng = np.random.default_rng(seed)
    d = sc.dim
    st.x[:, :d] += rng.normal(scale=jitter * fl.dx, size=(st.n, d))
    st.v[:, :d] = rng.normal(size=(st.n, d))
    st.update_neighbors()
    return sc, fl, st


def _numpy_image(d, period):
    if period is None:
        return d
    p = np.asarray(period, float)[: d.shape[-1]]
    safe = np.where(p > 0, p, 1.0)
    return np.where(p > 0, d - p * np.round(d / safe), d)


def _numpy_shift(st, fl, dim, coef_dt):
    """C, the shifted positions and the Taylor-corrected velocities by brute force (every
    pair, minimum image), and which particles are near the surface."""
    x, xb, v = st.x[:, :dim], st.xb[:, :dim], st.v[:, :dim]
    dff = _numpy_image(x[:, None, :] - x[None, :, :], fl.period)
    dfb = _numpy_image(x[:, None, :] - xb[None, :, :], fl.period)
    vol_f, vol_b = fl.mass / RHO0, st.psi / RHO0
    c = vol_f * kernel_w(np.linalg.norm(dff, axis=2), fl.h, dim).sum(1)
    if xb.shape[0]:
        c = c + kernel_w(np.linalg.norm(dfb, axis=2), fl.h, dim) @ vol_b
    w_dx = kernel_w(np.array([fl.dx]), fl.h, dim)
    tf = 1.0 + TENSILE_R * (kernel_w(np.linalg.norm(dff, axis=2), fl.h, dim) / w_dx) ** 4
    tb = 1.0 + TENSILE_R * (kernel_w(np.linalg.norm(dfb, axis=2), fl.h, dim) / w_dx) ** 4
    gf = kernel_grad(dff.reshape(-1, dim), fl.h, dim).reshape(dff.shape)
    g = vol_f * (gf * tf[..., None]).sum(1)
    if xb.shape[0]:
        gb = kernel_grad(dfb.reshape(-1, dim), fl.h, dim).reshape(dfb.shape)
        g = g + (gb * (tb * vol_b[None, :])[..., None]).sum(1)
    surf = c < SURFACE_C
    within = np.linalg.norm(dff, axis=2) < 2.0 * fl.h
    near = (within & surf[None, :]).any(1) | surf
    d = np.minimum(coef_dt * np.linalg.norm(st.v, axis=1), D_MAX * fl.h**2)
    dr = np.where(near[:, None], 0.0, -d[:, None] * g)
    # grad v_i [a, b] = sum_f V (v_f - v_i)_a (grad_i W_if)_b
    grad_v = vol_f * np.einsum("ija,ijb->iab", v[None, :, :] - v[:, None, :], gf)
    return c, x + dr, v + np.einsum("iab,ib->ia", grad_v, dr), near


@pytest.mark.parametrize("case", sorted(CASES))
def test_shifting_kernels_match_numpy(case):
    sc, fl, st = _state(case)
    dim = sc.dim
    c = np.zeros(st.n)
    concentration(st.x, st.nf, st.walls(), RHO0, fl.consts, c)
    coef_dt = 2.0 * fl.h * 0.1 * fl.h  # (|v| > 0.5 m/s at the bound D_MAX h^2)
    out, v_out = np.zeros((st.n, 3)), np.zeros((st.n, 3))
    w_dx = kernel_w(np.array([fl.dx]), fl.h, dim)[0]
    shift_positions(st.x, st.v, c, st.nf, st.walls(), fl.consts,
                    (coef_dt, SURFACE_C, 1.0 / w_dx, D_MAX * fl.h**2, 1.0 / RHO0, 1.0), out, v_out)
    c_ref, out_ref, v_ref, near = _numpy_shift(st, fl, dim, coef_dt)
    np.testing.assert_allclose(c, c_ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(out[:, :dim], out_ref, rtol=0, atol=1e-14)
    np.testing.assert_allclose(v_out[:, :dim], v_ref, rtol=1e-12, atol=1e-12)
    assert (out[:, dim:] == st.x[:, dim:]).all() and (v_out[:, dim:] == st.v[:, dim:]).all()
    assert not np.array_equal(v_out, st.v)  # (the correction acted)
    # without the Taylor term the velocities stay as they were
    shift_positions(st.x, st.v, c, st.nf, st.walls(), fl.consts,
                    (coef_dt, SURFACE_C, 1.0 / w_dx, D_MAX * fl.h**2, 1.0 / RHO0, 0.0), out, v_out)
    assert np.array_equal(v_out, st.v)
    moved = np.linalg.norm(out - st.x, axis=1) > 0
    assert moved.any()
    assert not moved[near].any()
    if sc.n_boundary:  # a tank: its surface rows are left in place, its interior moves
        assert near.any() and moved[~near].all()
    else:  # a periodic box: no surface, every particle moves
        assert not near.any() and moved.all()


def test_shifting_is_the_same_for_one_and_two_threads():
    sc, fl, st = _state("tank_2d")
    shifted = []
    try:
        for k in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(k)
            s = Shifting(2.0, fl.dx, fl.h, sc.dim)
            x, v = s.apply(st.x, st.v, st.nf, st.walls(), fl.consts, RHO0, 1e-3)
            shifted.append(np.concatenate([x, v]))
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert np.array_equal(shifted[0], shifted[1])


def test_shifting_evens_out_a_disordered_periodic_lattice():
    """A jittered periodic box in uniform motion: repeated shifts lower the spread of C."""
    sc, fl, st = _state("periodic_2d")
    st.v[:] = 0.0
    st.v[:, 0] = 1.0
    s = Shifting(2.0, fl.dx, fl.h, sc.dim)
    c = np.zeros(st.n)

    def spread():
        concentration(st.x, st.nf, st.walls(), RHO0, fl.consts, c)
        return float(c.std())

    before = spread()
    dt = 0.3 * fl.h  # |v| dt = 0.3 h, the velocity limit: D = 0.6 h^2, bounded to D_MAX h^2
    for _ in range(40):
        x, v = s.apply(st.x, st.v, st.nf, st.walls(), fl.consts, RHO0, dt)
        s.swap(st.x, st.v)
        st.x, st.v = x, v
        st.update_neighbors()
    assert spread() < 0.5 * before


def test_shifting_off_runs_nothing_and_lind_moves_a_run():
    """Off (the default): no shifter, so the time loop calls nothing. Lind: a step of the
    Taylor-Green vortex ends elsewhere than without it, and the density is marked stale."""
    off = setup(resolve("taylor_green_2d", {"solver": "wcsph", "resolution": "0.5"}))
    assert off.cfg.get("shifting") == "off" and off.solver.shifter is None
    on = setup(resolve("taylor_green_2d", {"solver": "wcsph", "resolution": "0.5",
                                           "shifting": "lind"}))
    assert on.solver.shifter is not None and on.solver.shifter.coef == 2.0
    from lpsph.run.loop import StepLoop

    xs = []
    for run in (off, on):
        loop = StepLoop(run, t_end=0.01)
        loop.advance()
        xs.append(run.state.x[np.argsort(run.state.ids)].copy())
    d = np.linalg.norm(xs[1] - xs[0], axis=1)
    assert d.max() > 0.0 and d.max() < 0.01 * on.fluid.h
    assert not on.state.density_current
