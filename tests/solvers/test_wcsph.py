"""WCSPH physics: hydrostatic pressure, time step, energy behaviour."""

import numpy as np
import pytest

from lpsph.inputs.config import resolve
from lpsph.run.simulate import simulate


@pytest.fixture(scope="module")
def settled_tank():
    cfg = resolve("hydrostatic_2d", {"solver": "wcsph", "t_end": 2.0, "alpha": 0.3})
    return simulate(cfg, None)


def test_hydrostatic_pressure_profile(settled_tank):
    """Pressure at depth z in the middle of a settled tank is rho0 g z within 5 %.

    Tolerance: the measured deviation here is 1-2.5 % (particle-arrangement noise of the
    SPH pressure and the small wall "roughness" of a lattice of wall particles, which lets
    the side walls carry part of the weight; a 0.2 m wide tank reads 20 % low for that
    reason). 5 % separates that from a real error (a wrong boundary force or EOS gives
    tens of percent).
    """
    r = settled_tank
    assert r.status == "complete"
    st = r.state
    x = st.x
    depth = r.attrs["fluid_depth"]
    W = r.attrs["tank_width"]
    z = depth - x[:, 1]
    for zz in (0.05, 0.1, 0.15):
        sel = (np.abs(z - zz) < 0.006) & (np.abs(x[:, 0] - W / 2) < 0.05)
        assert sel.sum() > 5
        assert st.p[sel].mean() == pytest.approx(1000 * 9.81 * zz, rel=0.05)


def test_hydrostatic_residual_speed(settled_tank):
    """Residual speed after 2 s is small against the free-fall speed of the depth
    sqrt(2 g H) = 2 m/s and the sound speed 20 m/s."""
    assert np.abs(settled_tank.state.v).max() < 0.1


def test_wcsph_bt07_time_step_and_paper_B():
    cfg = resolve("dam_break_2d", {"solver": "wcsph", "t_end": 2e-4})
    r = simulate(cfg, None)
    assert r.attrs["B"] == pytest.approx(1.81e5, rel=5e-3)  # the paper's 2D value
    h = r.attrs["h"]
    dt0 = float(r.dataset.dt[0])
    assert dt0 == pytest.approx(0.4 * h / r.attrs["c_s"], rel=1e-12)


def test_fixed_dt_honoured():
    cfg = resolve("dam_break_2d", {"solver": "wcsph", "t_end": 1e-3, "dt": 1e-4,
                                   "resolution": "0.5", "fixed_dt": True})
    r = simulate(cfg, None)
    assert r.steps == 10
    assert np.allclose(r.dataset.dt, 1e-4)


def test_dt_option_is_the_largest_step():
    """Without fixed_dt, dt is a cap on the BT07 step: a cap above it changes nothing, one
    below it sets every step."""
    base = dict(solver="wcsph", t_end=2e-3, resolution="0.5")
    auto = simulate(resolve("dam_break_2d", base), None).dataset.dt.values
    big = simulate(resolve("dam_break_2d", {**base, "dt": 1.0}), None).dataset.dt.values
    small = simulate(resolve("dam_break_2d", {**base, "dt": 0.5 * auto[0]}), None)
    np.testing.assert_array_equal(auto, big)
    assert np.allclose(small.dataset.dt.values[:-1], 0.5 * auto[0])
    assert (small.dataset.dt_limited.values[:-1] == 0).all()


def test_energy_bounded_without_viscosity():
    """The conservative wall term keeps an undamped resting tank bounded (PHYSICS note)."""
    cfg = resolve("hydrostatic_2d", {"solver": "wcsph", "t_end": 0.5, "width": 0.2})
    r = simulate(cfg, None)
    ke = r.dataset.kinetic_energy.values
    assert r.status == "complete"
    assert ke[-200:].max() < 1.0  # J/m; the mirrored (2x) wall term reaches ~60 J/m
