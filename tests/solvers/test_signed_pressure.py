"""pressure_clamp: a tensile state gives negative pressure with the clamp off and none with it
on (the default); the two-sided stop test; the constant null mode taken out of the Jacobi
solves in a domain periodic on every axis; the body force in the acceleration."""

import numpy as np
import pytest

from lpsph import LpsphError
from lpsph.core.state import make_fluid
from lpsph.inputs.config import resolve
from lpsph.inputs.scenes import SCENES
from lpsph.run.simulate import setup


def _run(solver, scene="periodic_box_2d", **params):
    return setup(resolve(scene, {"solver": solver, "resolution": "0.5", **params}))


def _step(run):
    dt, _ = run.solver.choose_dt(run.state, None)
    run.solver.step(run.state, dt)
    run.state.t += dt


def test_the_clamp_is_on_by_default():
    assert resolve("dam_break_2d", {}).params["pressure_clamp"] == "on"
    assert resolve("periodic_box_2d", {"solver": "dfsph"}).params["pressure_clamp"] == "on"


@pytest.mark.parametrize("clamp", ["on", "off"])
def test_an_expanded_fluid_pulls_only_without_the_clamp(clamp):
    """The periodic lattice's summation density is 0.9998 rho0 (h = 1.2 dx): an expanded
    fluid, whose Tait pressure B ((rho/rho0)^7 - 1) is negative; clamped to 0 by default."""
    run = _run("wcsph", pressure_clamp=clamp)
    _step(run)
    st = run.state
    rho = st.rho / st.fluid.rho0
    assert rho.max() < 1.0
    if clamp == "on":
        assert np.all(st.p == 0.0)
    else:
        B = run.solver.B
        np.testing.assert_allclose(st.p, B * (rho**7 - 1.0), rtol=1e-9)
        assert np.all(st.p < 0.0)


def test_the_stop_test_is_two_sided_without_the_clamp():
    """An expanded state has no compression error under the clamp, and |rho/rho0 - 1| without."""
    on, off = (_run("pcisph", pressure_clamp=c) for c in ("on", "off"))
    n = on.state.n
    rho = np.full(n, on.solver.fluid.rho0)
    rho[:2] = (990.0, 1002.0)
    assert on.solver.errors(rho) == pytest.approx((0.002 / n, 0.002))
    assert off.solver.errors(rho) == pytest.approx((0.012 / n, 0.01))
    assert not on.solver.null_mode and off.solver.null_mode  # periodic on x and y, no walls


@pytest.mark.parametrize("solver", ["iisph", "dfsph"])
def test_the_jacobi_solves_keep_a_zero_mean_pressure_in_a_periodic_box(solver):
    """Signed pressure in the doubly periodic vortex (no free surface): the mean pressure is
    taken out after every Jacobi update, so it stays 0 (a drifting constant would not);
    a box with a free surface (periodic on x only) has no null mode."""
    run = _run(solver, scene="taylor_green_2d", resolution="0.3")
    assert run.solver.null_mode
    for _ in range(3):
        _step(run)
    p = run.state.p
    assert np.abs(p).max() > 10.0  # the vortex's pressure, some hundred Pa
    assert abs(p.mean()) < 1e-9 * np.abs(p).max()
    assert not _run(solver, periodic="x", pressure_clamp="off").solver.null_mode


def test_body_force_adds_to_the_gravity():
    sc = SCENES["hydrostatic_2d"].make("0.5")
    f = make_fluid(sc, 1000.0, 9.81, (0.5, 0.25))
    np.testing.assert_array_equal(f.gravity, [0.5, 9.81 * -1 + 0.25, 0.0])
    np.testing.assert_array_equal(make_fluid(sc, 1000.0, 9.81, (0.0, 0.0)).gravity,
                                  make_fluid(sc, 1000.0, 9.81).gravity)
    pb = SCENES["periodic_box_2d"].make("0.5")  # no gravity, the body force still acts
    np.testing.assert_array_equal(make_fluid(pb, 1000.0, 9.81, (2.0, 0.0)).gravity, [2, 0, 0])
    run = _run("wcsph", body_force="2,0")
    _step(run)
    assert np.all(run.state.v[:, 0] > 0.0) and np.abs(run.state.v[:, 1]).max() < 1e-9
    with pytest.raises(LpsphError, match="body_force"):
        resolve("periodic_box_2d", {"body_force": "1,2,3"})
    with pytest.raises(LpsphError, match="body_force"):
        resolve("periodic_box_2d", {"body_force": "1,2;3,4"})


def test_artificial_viscosity_needs_a_sound_speed():
    with pytest.raises(LpsphError, match="sound speed"):
        _run("pcisph", scene="hydrostatic_2d", gravity=0.0, alpha=0.1)


@pytest.mark.parametrize("solver", ["pcisph", "iisph", "dfsph"])
def test_a_periodic_solve_drives_the_density_to_its_mean_not_to_rho0(solver):
    """A box periodic on every axis has a fixed mass and volume: no pressure moves its mean
    density, and a jittered lattice's kernel sum lies off rho0 by more than eta. The solve's
    residual is taken against the mean (``Solver.density_target``), so it meets the stop test
    without stalling, its pressure has no part driven by the mean offset, and the step records
    the error against rho0. Driven by rho* - rho0, the iteration stalls at the offset."""
    run = _run(solver, pressure_clamp="off", eta=1e-3, max_iterations=100, h_over_dx=1.0)
    st, f = run.state, run.solver.fluid
    n = st.n
    rng = np.random.default_rng(3)
    st.x[:n, :2] += rng.uniform(-0.05, 0.05, (n, 2)) * f.dx
    lo, size = f.period_lo[:2], f.period[:2]
    st.x[:n, :2] = lo + np.mod(st.x[:n, :2] - lo, size)
    dt, _ = run.solver.choose_dt(st, None)
    info = run.solver.step(st, dt)
    offset = abs(st.rho.mean() / f.rho0 - 1.0)
    assert offset > 1.2e-3  # above eta: unreachable against rho0
    assert not info.stalled and not info.hit_cap and info.iterations < 100
    assert run.solver.solve_errors(st.rho)[0] <= 1e-3
    assert info.density_error_mean == pytest.approx(run.solver.errors(st.rho)[0])
    assert info.density_error_mean > 0.5 * offset  # the offset is recorded, not hidden
