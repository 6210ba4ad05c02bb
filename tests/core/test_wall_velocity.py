"""The wall-velocity kernels (lpsph.core.wall_velocity) against NumPy: the no-slip ghost
velocities, the fluid-wall viscous term and the moving walls' velocity divergence."""

import numpy as np
import pytest

from lpsph.core.bundles import Viscosity
from lpsph.core.kernels import kernel_grad, kernel_w
from lpsph.core.state import State, make_fluid
from lpsph.core.wall_velocity import (
    viscosity_wall_morris,
    wall_ghost_velocity,
    wall_velocity_divergence,
)
from lpsph.inputs.scenes import build_scene
from lpsph.solvers.walls import wall_fluid_lists


def _state(rng, scene="hydrostatic_2d", res="0.5"):
    """A jittered resting tank with random fluid velocities, random wall velocities and a
    random half of the walls no-slip."""
    sc = build_scene(scene, res, walls="no_slip")
    fl = make_fluid(sc, 1000.0, 9.81)
    st = State(sc, fl)
    st.x[:, : sc.dim] += rng.normal(scale=0.1 * fl.dx, size=(st.n, sc.dim))
    st.update_neighbors()
    st.v[:, : sc.dim] = rng.normal(size=(st.n, sc.dim))
    st.vb[:, : sc.dim] = rng.normal(size=(st.n_wall, sc.dim))
    st.wall_no_slip[:] = rng.random(st.n_wall) < 0.5
    return sc, fl, st


def _dist(a, b):
    return np.sqrt(((a[:, None, :] - b[None, :, :]) ** 2).sum(-1))


@pytest.mark.parametrize("scene,res", [("hydrostatic_2d", "0.5"), ("hydrostatic_3d", "0.4")])
def test_wall_ghost_velocity_matches_numpy(rng, scene, res):
    """v_b = 2 u_b - sum_f v_f W_bf / sum_f W_bf on no-slip walls with fluid neighbours,
    u_b elsewhere (Adami, Hu & Adams 2012, eq. 22-23)."""
    sc, fl, st = _state(rng, scene, res)
    out = np.full((st.n_wall, 3), np.nan)
    wall_ghost_velocity(st.xb, wall_fluid_lists(st, None), st.x, st.v, st.vb, st.wall_no_slip,
                        fl.consts, out)
    W = kernel_w(_dist(st.xb, st.x), fl.h, sc.dim)
    sw = W.sum(1)
    ext = (W @ st.v) / np.where(sw > 0, sw, 1.0)[:, None]
    use = (st.wall_no_slip != 0) & (sw > 0)
    ref = np.where(use[:, None], 2.0 * st.vb - ext, st.vb)
    np.testing.assert_allclose(out, ref, rtol=1e-10, atol=1e-12)
    assert use.sum() > 10 and ((st.wall_no_slip == 0) & (sw > 0)).sum() > 10


def test_viscosity_wall_morris_matches_numpy(rng):
    """out += sum_b s_b 2 mu Psi_b / (rho_i rho0) F_ib r^2 / (r^2 + 0.01 h^2) (v_i - v_b)."""
    sc, fl, st = _state(rng)
    rho = rng.uniform(990.0, 1010.0, st.n)
    vg = rng.normal(size=(st.n_wall, 3))
    vg[:, 2] = 0.0
    mu = 0.7
    start = rng.normal(size=(st.n, 3))
    out = start.copy()
    viscosity_wall_morris(st.x, st.v, rho, st.walls(), vg, st.wall_no_slip, fl.consts,
                          Viscosity(0.3, 10.0, mu), 1000.0, out)
    ref = start.copy()
    for i in range(st.n):
        d = st.x[i, :2] - st.xb[:, :2]
        fr2 = (kernel_grad(d, fl.h, 2) * d).sum(1)  # F r^2
        c = (2 * mu * st.psi / (rho[i] * 1000.0) * st.wall_no_slip * fr2
             / ((d * d).sum(1) + 0.01 * fl.h**2))
        ref[i] += (c[:, None] * (st.v[i] - vg)).sum(0)
    np.testing.assert_allclose(out, ref, rtol=1e-9, atol=1e-9 * np.abs(ref - start).max())
    assert np.abs(ref - start).max() > 1.0  # the walls act (the test can fail)


def test_wall_velocity_divergence_matches_numpy(rng):
    """out_i = sum_b Psi_b u_b . grad W_ib over the wall neighbours."""
    sc, fl, st = _state(rng)
    out = np.full(st.n, np.nan)
    wall_velocity_divergence(st.x, st.walls(), st.vb, fl.consts, out)
    ref = np.array([(st.psi[:, None] * st.vb[:, :2]
                     * kernel_grad(st.x[i, :2] - st.xb[:, :2], fl.h, 2)).sum()
                    for i in range(st.n)])
    np.testing.assert_allclose(out, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())
    assert np.abs(ref).max() > 0.0
