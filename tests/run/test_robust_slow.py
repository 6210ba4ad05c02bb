"""Robustness at reduced size (make test-slow): the corner case, a resting-tank energy bound,
LPSPH lmax 0 inside the tank, PCISPH and i-LPSPH through the dam-break front."""

import numpy as np
import pytest

from lpsph.inputs.config import resolve
from lpsph.run.simulate import simulate

pytestmark = pytest.mark.slow


def _run(scene, **params):
    return simulate(resolve(scene, params), None)


@pytest.mark.parametrize("solver", ["pcisph", "ilpsph"])
def test_corner_case_adami_walls_need_fewer_iterations_and_finish(solver):
    """The corner wind-up: with the Akinci term counted once, a corner particle's own
    pressure cancels against the wall and the max test keeps iterating; the extrapolated
    wall pressure removes that. Both without the stall exit, 2D dam break at half size."""
    common = dict(solver=solver, resolution="0.5", t_end=1.0, stall_iterations=0)
    ad = _run("dam_break_2d", wall_pressure="adami", **common)
    ak = _run("dam_break_2d", wall_pressure="akinci", **common)
    assert ad.status == "complete", ad.reason
    it_ad = ad.dataset["iterations"].values.mean()
    it_ak = ak.dataset["iterations"].values.mean()
    assert it_ad < 0.9 * it_ak, (it_ad, it_ak)
    assert ad.attrs["wall_penetrations"] == 0


def test_resting_tank_energy_stays_bounded_with_the_default_walls():
    """WCSPH at rest: the default wall model for each alpha keeps the kinetic energy of a
    resting 2D tank small over 2 s (Akinci at alpha 0, Adami at alpha 0.02)."""
    for alpha in (0.0, 0.02):
        r = _run("hydrostatic_2d", solver="wcsph", alpha=alpha, t_end=2.0)
        assert r.status == "complete", r.reason
        ke = r.dataset["kinetic_energy"].values
        # the potential energy of the 0.6 x 0.2 m column is rho0 g H^2 W / 2 = 118 J/m
        assert ke.max() < 2.0, (alpha, ke.max())
        assert r.attrs["wall_pressure"] == ("akinci" if alpha == 0 else "adami")


def test_lpsph_lmax0_stays_inside_the_tank():
    r = _run("dam_break_2d", solver="lpsph", lmax="0", resolution="0.5", t_end=1.5)
    assert r.status == "complete", r.reason
    assert r.attrs["wall_penetrations"] == 0
    lim = r.dataset["dt_limited"].values
    assert (lim == 1).any()  # the velocity limit acted


@pytest.mark.parametrize("solver", ["pcisph", "ilpsph"])
def test_incompressible_solvers_pass_the_dam_break_front(solver):
    """At dt 1e-3 fixed, PCISPH diverges at the front (v dt / h about 0.9); adaptive, it
    passes it with the error near eta."""
    r = _run("dam_break_2d", solver=solver, resolution="0.5", t_end=1.5)
    assert r.status == "complete", r.reason
    e = r.dataset["density_error_max"].values
    assert np.median(e) <= 0.0101
    assert r.attrs["wall_penetrations"] == 0


@pytest.mark.parametrize("solver,extra", [("lpsph", {}), ("wcsph", {"alpha": 0.02})])
def test_3d_drop_stays_inside_the_walls(solver, extra):
    """The 14k water drop (h = dx) through the impact: with a single wall layer 25 (LPSPH
    lmax 0) and 20 (WCSPH) particles left through the walls by t = 1.5 s."""
    r = _run("water_drop_3d", solver=solver, resolution="0.5", t_end=1.5, **extra)
    assert r.status == "complete", r.reason
    assert r.attrs["particles_lost_through_wall"] == 0
    assert r.attrs["wall_penetrations"] == 0
