"""Periodic scenes through every solver: a periodic box of fluid at rest stays at rest at a
uniform density, a particle carried across a seam keeps its neighbours (the density of a
translated lattice does not change), the pass that visits each pair once is the same on 1
and 2 threads across a seam and agrees with the recomputing pass, and LPSPH refuses."""

import numpy as np
import pytest

from lpsph import LpsphError
from lpsph._jit import set_threads
from lpsph.inputs.config import resolve
from lpsph.run.simulate import setup
from lpsph.solvers.iisph import density_rate
from lpsph.solvers.pairs import PairStore, density_diagonal, rate_pairs, slab_starts

RESTING = [("wcsph", {}), ("pcisph", {}), ("iisph", {"pair_data": "off"}),
           ("iisph", {"pair_data": "float64"}), ("dfsph", {"pair_data": "off"}),
           ("dfsph", {"pair_data": "float32"}), ("pbf", {}), ("wcsph", {"mu": 0.01}),
           ("pcisph", {"density": "shepard", "alpha": 0.1})]


def _run(scene, solver, resolution, **params):
    return setup(resolve(scene, {"solver": solver, "resolution": resolution, **params}))


def _steps(run, n):
    for _ in range(n):
        dt, _ = run.solver.choose_dt(run.state, None)
        run.solver.step(run.state, dt)
        run.state.t += dt


@pytest.mark.parametrize("solver,params", RESTING)
@pytest.mark.parametrize("scene,resolution", [("periodic_box_2d", "0.5"), ("periodic_box_3d", "1")])
def test_periodic_box_stays_at_rest_at_a_uniform_density(solver, params, scene, resolution):
    """No walls, no gravity, periodic on every axis: every particle has the lattice's full
    neighbourhood across the seams, so the density is the same everywhere (within 1e-9 of
    rho0, the lattice sum) and near rho0, and nothing moves, after a few steps."""
    run = _run(scene, solver, resolution, **params)
    st = run.state
    assert st.periodic and st.fluid.consts.period_x > 0
    x0 = st.in_original_order(st.x)
    _steps(run, 4)
    rho = np.zeros(st.n)
    run.solver.update_lists(st)
    run.solver.density(st, st.x, rho)
    rho0 = st.fluid.rho0
    assert np.abs(rho / rho0 - 1.0).max() < 0.01
    assert (rho.max() - rho.min()) / rho0 < 1e-9
    assert np.abs(st.v).max() < 1e-8
    np.testing.assert_allclose(st.in_original_order(st.x), x0, rtol=0, atol=1e-10)


def test_a_box_without_periodic_axes_is_not_uniform():
    """The same box with periodic = none has free surfaces, where the density falls: the
    uniformity above is the periodic images' work."""
    run = _run("periodic_box_2d", "wcsph", "0.5", periodic="none")
    st = run.state
    assert not st.periodic and run.scene.period is None
    run.solver.update_lists(st)
    rho = np.zeros(st.n)
    run.solver.density(st, st.x, rho)
    assert (rho.max() - rho.min()) / st.fluid.rho0 > 0.05


@pytest.mark.parametrize("axis", [0, 1])
def test_a_particle_crossing_a_seam_keeps_its_neighbours(axis):
    """A lattice carried across the seam of a periodic box (2D, periodic in x and y) in
    steps of dx/7: the density of every particle is the same at every shift (a translated
    lattice), also while particles sit on, just before and just past the seam."""
    run = _run("periodic_box_2d", "wcsph", "0.5")
    st, s = run.state, run.solver
    dx = run.scene.dx
    s.update_lists(st)
    base = np.zeros(st.n)
    s.density(st, st.x, base)
    rho = np.zeros(st.n)
    for _ in range(11):
        st.x[:, axis] -= dx / 7.0  # the first column crosses the seam at lo
        st.invalidate_lists()
        s.update_lists(st)
        s.density(st, st.x, rho)
        np.testing.assert_allclose(rho, base[0], rtol=1e-12)
        assert st.x[:, axis].min() >= 0.0 and st.x[:, axis].max() < run.scene.period[axis]


@pytest.mark.parametrize("axes", ["x", "xy"])
def test_rate_pairs_across_a_seam_on_one_and_two_threads(axes):
    """The pass that visits each pair once (IISPH/DFSPH's divergence) on a perturbed,
    moving periodic lattice: the same bits at 1 and 2 threads, and the recomputing full-row
    pass's values. Periodic in x only the slabs (rows across y) stay, and the seam runs
    through each of them; periodic in y too, the slab axis wraps: the even slabs from the
    third on, the odd ones, then the first alone (``slab_wrap``), at 2 threads as well."""
    run = _run("periodic_box_2d", "iisph", "0.5", periodic=axes, pair_data="float64")
    st, s = run.state, run.solver
    rng = np.random.default_rng(4)
    dx = run.scene.dx
    st.x[:, :2] += rng.uniform(-0.2, 0.2, (st.n, 2)) * dx
    st.v[:, :2] = rng.normal(scale=0.3, size=(st.n, 2))
    st.mark_lists()
    st.invalidate_lists()
    s.update_lists(st)
    slabs = slab_starts(st.grid)
    assert slabs.shape[0] - 1 >= 4
    walls = s.walls.bundle(st)
    fl = st.fluid
    n = st.n
    pd = PairStore(np.float64).bundle(st)
    assert pd.slab_wrap == (axes == "xy")
    junk = np.zeros(n), np.zeros(n), np.zeros(n, np.int64)
    density_diagonal(st.x, st.nf, walls, fl.consts, pd, None, *junk, junk[0][:0])
    out = []
    before = set_threads(None)
    try:
        for threads in (1, 2):
            set_threads(threads)
            rate = np.zeros(n)
            rate_pairs(st.x, st.v, st.nf, pd, fl.consts, st.rho, 1e-3, rate)
            out.append(rate)
    finally:
        set_threads(before)
    np.testing.assert_array_equal(out[0], out[1])
    full = np.zeros(n)
    density_rate(st.x, st.v, st.nf, walls, fl.consts, st.rho, 1e-3, full)
    np.testing.assert_allclose(out[0], full, rtol=0, atol=1e-9 * np.abs(full - st.rho).max())
    assert np.abs(full - st.rho).max() > 0


@pytest.mark.parametrize("solver", ["lpsph", "ilpsph"])
def test_lpsph_refuses_periodic_scenes(solver):
    with pytest.raises(LpsphError, match="periodic"):
        _run("periodic_box_2d", solver, "0.5")
