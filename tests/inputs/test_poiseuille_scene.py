"""The Poiseuille channel (lpsph.inputs.poiseuille_scene): the exact series, the scene and
its run defaults, and a few steps of a solver on it."""

import numpy as np
import pytest

from lpsph.inputs.config import resolve
from lpsph.inputs.poiseuille_scene import poiseuille_steady_max, poiseuille_velocity
from lpsph.inputs.scenes import SCENES
from lpsph.run.simulate import setup

F, L, NU = 1e-4, 1e-3, 1e-6


def test_series_starts_at_rest_and_ends_in_the_parabola():
    y = np.linspace(0.0, L, 41)
    vmax = poiseuille_steady_max(F, L, NU)
    assert vmax == pytest.approx(1.25e-5)
    assert np.abs(poiseuille_velocity(y, 0.0, F, L, NU)).max() < 1e-6 * vmax
    steady = F / (2 * NU) * y * (L - y)
    np.testing.assert_allclose(poiseuille_velocity(y, 5.0, F, L, NU), steady, atol=1e-12 * vmax)
    assert poiseuille_velocity(np.array([L / 2]), 50.0, F, L, NU)[0] == pytest.approx(vmax)
    # monotone spin-up at the centre, and zero on the plates at every time
    c = [poiseuille_velocity(np.array([L / 2]), t, F, L, NU)[0] for t in (0.01, 0.1, 0.5, 1.0)]
    assert np.all(np.diff(c) > 0) and c[-1] < vmax
    for t in (0.0, 0.01, 1.0):
        assert np.abs(poiseuille_velocity(np.array([0.0, L]), t, F, L, NU)).max() < 1e-15


def test_series_solves_the_diffusion_equation():
    """dv/dt = nu d^2v/dy^2 + F inside the gap, by central differences at t = 0.05 s."""
    y = np.linspace(0.1, 0.9, 9) * L
    t, e, ey = 0.05, 1e-5, 1e-6
    dvdt = (poiseuille_velocity(y, t + e, F, L, NU) - poiseuille_velocity(y, t - e, F, L, NU)) / (2 * e)
    lap = (poiseuille_velocity(y + ey, t, F, L, NU) - 2 * poiseuille_velocity(y, t, F, L, NU)
           + poiseuille_velocity(y - ey, t, F, L, NU)) / ey**2
    np.testing.assert_allclose(dvdt, NU * lap + F, rtol=1e-4, atol=1e-6 * F)


def test_scene_is_periodic_in_x_with_no_slip_plates_and_sets_its_run_defaults():
    sc = SCENES["poiseuille_2d"].make("1")
    assert sc.dx == pytest.approx(5e-5) and sc.n_fluid == 800 and not sc.gravity
    np.testing.assert_allclose(sc.period, [2e-3, 0.0])
    assert sc.boundary_no_slip is not None and sc.boundary_no_slip.all()
    yb = sc.x_boundary[:, 1]
    assert ((yb < 0) | (yb > L)).all() and (yb < 0).sum() == (yb > L).sum() == 3 * 40
    assert (sc.x_fluid[:, 1] > 0).all() and (sc.x_fluid[:, 1] < L).all()
    assert sc.attrs["v_max"] == pytest.approx(1.25e-5)
    assert sc.sound_speed == pytest.approx(np.sqrt(F * L / 0.01))
    cfg = resolve("poiseuille_2d", {"solver": "wcsph"})
    p = cfg.params
    assert p["mu"] == pytest.approx(1e-3) and p["body_force"] == "0.0001,0"
    assert p["pressure_clamp"] == "off" and p["t_end"] == 1.0
    assert resolve("poiseuille_2d", {"body_force": "2e-4,0"}).params["body_force"] == "0.0002,0"
    assert SCENES["poiseuille_2d"].make("1", walls="free_slip").boundary_no_slip is None


@pytest.mark.parametrize("solver", ["wcsph", "dfsph"])
def test_a_few_steps_accelerate_the_fluid_along_x_and_the_plates_hold_it(solver):
    """From rest, F accelerates the bulk as F t; the rows next to the no-slip plates lag
    (the first row at 0.59 F t with WCSPH after 5 steps, 9 ms; exact 0.47). WCSPH's start-up
    adjustment of the rows at the plates moves them in y by a few per cent of that; DFSPH's
    density solve corrects the lattice's density deviation at the plates in a step, at a
    speed of the order of v_max (measured 2.7e-5 m/s after 5 steps)."""
    run = setup(resolve("poiseuille_2d", {"solver": solver, "resolution": "0.5"}))
    st = run.state
    for _ in range(5):
        dt, _ = run.solver.choose_dt(st, None)
        run.solver.step(st, dt)
        st.t += dt
    y, vx = st.x[:, 1], st.v[:, 0]
    mid = np.abs(y - L / 2) < 0.2 * L
    wall = (y < 0.1 * L) | (y > 0.9 * L)
    assert vx[mid].mean() == pytest.approx(F * st.t, rel=1e-3)
    assert vx[wall].mean() < 0.8 * vx[mid].mean()
    vy = np.abs(st.v[:, 1]).max()
    assert vy < (0.1 * vx[mid].mean() if solver == "wcsph" else 1e-4)
