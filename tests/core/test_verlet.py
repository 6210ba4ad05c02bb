"""Verlet skin: lists kept between rebuilds hold every pair inside the support, a run with a
skin follows the run without one to rounding, and the skin is refused where it is unsafe."""

import numpy as np
import pytest

from lpsph import LpsphError
from lpsph.core.state import State, make_fluid
from lpsph.inputs.config import resolve
from lpsph.inputs.scenes import build_scene
from lpsph.run.simulate import simulate
from lpsph.solvers import make_solver
from lpsph.solvers.wcsph import wcsph_accel


def _state(skin, scene="dam_break_2d", res="0.3"):
    sc = build_scene(scene, res)
    fl = make_fluid(sc, 1000.0, 9.81)
    st = State(sc, fl)
    st.skin = skin
    return sc, fl, st


def _pairs(x, r):
    d = np.sqrt(((x[:, None, :] - x[None, :, :]) ** 2).sum(-1))
    return {(i, j) for i, j in zip(*np.nonzero(d < r), strict=True)}


def test_kept_lists_hold_every_pair_inside_the_support():
    sc, fl, st = _state(0.3)
    st.update_neighbors()
    assert st.rebuilds == 1
    rng = np.random.default_rng(3)
    half = 0.5 * st.skin * fl.support
    # move every particle by just under the threshold, in random directions
    dirs = rng.normal(size=st.x.shape)
    dirs[:, 2] = 0.0
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    st.x += 0.999 * half * dirs
    st.update_neighbors()
    assert st.rebuilds == 1 and st.reuses == 1  # kept
    listed = {(i, int(j)) for i in range(st.n) for j in st.nf.idx[i, :st.nf.cnt[i]]}
    assert _pairs(st.x, fl.support) <= listed
    # and one particle past the threshold forces a rebuild
    st.x[0] += 0.01 * half * dirs[0]
    st.x[0] += 0.5 * half * dirs[0]
    st.update_neighbors()
    assert st.rebuilds == 2


def test_wall_lists_kept_too():
    sc, fl, st = _state(0.3)
    st.update_neighbors()
    st.x[:, 1] -= 0.999 * 0.5 * st.skin * fl.support  # everything sinks towards the floor
    st.update_neighbors()
    assert st.reuses == 1
    d = np.sqrt(((st.x[:, None, :] - st.xb[None, :, :]) ** 2).sum(-1))
    for i in range(st.n):
        want = set(np.nonzero(d[i] < fl.support)[0].tolist())
        got = set(st.nb.idx[st.nb.start[i]:st.nb.start[i] + st.nb.cnt[i]].tolist())
        assert want <= got


def test_wcsph_with_a_skin_follows_the_run_without(tmp_path):
    base = {"solver": "wcsph", "resolution": "0.5", "t_end": 0.02}
    a = simulate(resolve("dam_break_2d", {**base, "neighbor_skin": 0.0}), tmp_path / "a.nc")
    b = simulate(resolve("dam_break_2d", base), tmp_path / "b.nc")  # auto skin
    assert a.attrs["neighbor_rebuilds"] == a.steps and a.attrs["neighbor_reuses"] == 0
    assert b.attrs["neighbor_skin"] == 0.4 and b.attrs["neighbor_reuses"] > 0
    assert b.attrs["neighbor_rebuilds"] < b.steps // 2
    assert a.steps == b.steps
    for v in ("density_error_max", "density_error_mean", "kinetic_energy"):
        np.testing.assert_allclose(b.dataset[v].values, a.dataset[v].values, rtol=1e-9,
                                   atol=1e-15, err_msg=v)


def test_skin_is_refused_for_the_far_field():
    sc = build_scene("dam_break_2d", "0.3")
    fl = make_fluid(sc, 1000.0, 9.81)
    cfg = resolve("dam_break_2d", {"solver": "lpsph", "lmax": "h", "neighbor_skin": 0.1})
    with pytest.raises(LpsphError, match="neighbor_skin"):
        make_solver(cfg, fl, sc)
    ok = resolve("dam_break_2d", {"solver": "ilpsph", "lmax": "0", "neighbor_skin": 0.1})
    assert make_solver(ok, fl, sc).skin == 0.1


def test_fused_wcsph_forces_equal_the_two_passes():
    """wcsph.wcsph_accel (one pass) = viscosity_accel + pressure_accel, walls included."""
    from lpsph.core import sph
    from lpsph.core.bundles import Viscosity

    sc, fl, st = _state(0.4)
    rng = np.random.default_rng(5)
    st.x[:, :2] += rng.normal(scale=0.05 * fl.dx, size=(st.n, 2))
    st.v[:, :2] = rng.normal(scale=0.5, size=(st.n, 2))
    st.update_neighbors()
    rho = np.empty(st.n)
    sph.density_summation(st.x, st.nf, st.walls(), fl.consts, rho)
    p = np.maximum(1e4 * (rho / 1000.0 - 0.99), 0.0)
    assert (p > 0).any() and (st.nb.cnt > 0).any()
    pw = rng.uniform(0.0, 2e3, st.xb.shape[0])  # extrapolated wall pressures (adami)
    walls = st.walls(pw, 1e-6, 1.0)
    vp = Viscosity(0.1, 20.0, 0.0)
    g = (0.0, -9.81, 0.0)
    visc = np.empty((st.n, 3))
    pres = np.empty((st.n, 3))
    both = np.empty((st.n, 3))
    sph.viscosity_accel(st.x, st.v, rho, st.nf, fl.consts, vp, g, visc)
    sph.pressure_accel(st.x, rho, p, st.nf, walls, fl.consts, pres)
    wcsph_accel(st.x, st.v, rho, p, st.nf, walls, fl.consts, vp, g, both)
    ref = visc + pres
    np.testing.assert_allclose(both, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())
