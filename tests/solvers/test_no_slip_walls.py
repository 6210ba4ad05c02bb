"""No-slip and moving walls in the solvers (docs/walls.md): the viscous wall term slows a
flow along a resting no-slip wall and drags fluid at rest along a moving one; free-slip
walls do neither; the moving walls' part of IISPH's and DFSPH's divergence."""

import numpy as np
import pytest

from lpsph import LpsphError
from lpsph.inputs.config import resolve
from lpsph.run.loop import setup


def _run(scene, solver="wcsph", **over):
    return setup(resolve(scene, {"solver": solver, **over}))


def _rows(st):
    """(bottom row, top row, interior) masks of the fluid particles."""
    y = st.x[:, 1]
    dx = st.fluid.dx
    bot = y < y.min() + 0.5 * dx
    top = y > y.max() - 0.5 * dx
    inner = (y > y.min() + 3.5 * dx) & (y < y.max() - 3.5 * dx)
    x = st.x[:, 0]
    inner &= (x > x.min() + 3.5 * dx) & (x < x.max() - 3.5 * dx)
    return bot, top, inner


@pytest.mark.parametrize("walls", ["no_slip", "free_slip"])
def test_a_shear_flow_along_a_resting_wall_slows_only_at_a_no_slip_wall(walls):
    """A uniform flow u = 1 m/s along x over the floor of a resting tank (no gravity, mu > 0):
    the fluid-fluid viscous term is 0 in a uniform field, the no-slip floor's term decelerates
    the first rows (the velocity decays towards the wall), a free-slip floor none."""
    r = _run("hydrostatic_2d", mu=1.0, gravity=0.0, B=1e5, resolution="0.5", walls=walls)
    st = r.state
    st.update_neighbors()
    st.v[:, 0] = 1.0
    r.solver.nonpressure(st)
    a = r.solver.a_np
    bot, _, inner = _rows(st)
    np.testing.assert_allclose(a[inner, 0], 0.0, atol=1e-9)
    if walls == "no_slip":
        assert (a[bot, 0] < -1.0).all()
        assert np.abs(a[bot, 1]).max() < 1e-6 * np.abs(a[bot, 0]).max()
    else:
        np.testing.assert_allclose(a[:, 0], 0.0, atol=1e-9)


@pytest.mark.parametrize("walls", ["no_slip", "free_slip"])
def test_a_moving_lid_drags_the_fluid_only_when_no_slip(walls):
    """The lid-driven cavity at rest: after a few WCSPH steps the top row moves along +x
    (the lid's direction) with a no-slip lid and not at all with a free-slip one; the floor
    row is still at rest (the shear has not reached it). The pressure clamped (the scene's
    default is signed): at rest the clamped pressure exerts no force, so any motion is the
    lid's viscous drag."""
    r = _run("cavity_2d", resolution="0.4", walls=walls, pressure_clamp="on")
    st = r.state
    assert st.walls_move and r.solver.mu == pytest.approx(1000.0 * 1.0 * 1.0 / 100.0)
    for _ in range(5):
        dt, _ = r.solver.choose_dt(st, None)
        r.solver.step(st, dt)
    bot, top, _ = _rows(st)
    if walls == "no_slip":
        assert st.v[top, 0].mean() > 0.02
        assert st.v[top, 0].mean() > 10 * np.abs(st.v[bot, 0]).max()
    else:
        assert np.abs(st.v).max() == 0.0


def test_no_slip_walls_refuse_the_monaghan_form():
    with pytest.raises(LpsphError, match="morris"):
        _run("cavity_2d", resolution="0.4", viscosity_form="monaghan")


@pytest.mark.parametrize("solver", ["iisph", "dfsph"])
@pytest.mark.parametrize("pair_data", ["float64", "off"])
def test_moving_walls_enter_the_divergence(solver, pair_data):
    """IISPH's/DFSPH's D rho_i/Dt with a moving wall is the static walls' sum minus
    sum_b Psi_b u_b . grad W_ib (``wall_rate``), with pair data or without; a zero field
    next to a wall moving towards it gives a compression (D rho/Dt > 0) there."""
    r = _run("hydrostatic_2d", solver=solver, resolution="0.5", gravity=0.0, mu=0.1,
             walls="no_slip", pair_data=pair_data)
    st = r.state
    st.vb[:, 1] = np.where(st.xb[:, 1] < 0.0, 1.0, 0.0)  # the floor rises at 1 m/s
    st.walls_move = True
    r.solver.initialize(st)
    r.solver.open_step(st)
    out = np.zeros(st.n)
    r.solver.rate(st, np.zeros((st.n, 3)), np.zeros(st.n), 1.0, out)
    np.testing.assert_array_equal(out, -r.solver.wall_rate)
    bot, _, inner = _rows(st)
    assert (out[bot] > 0).all() and np.abs(out[inner]).max() == 0.0
    still = np.zeros(st.n)
    r.solver.rate(st, np.zeros((st.n, 3)), np.zeros(st.n), 1.0, still, moving=False)
    assert np.abs(still).max() == 0.0
