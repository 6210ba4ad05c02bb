"""The time-step options of lpsph.solvers.base.Solver.choose_dt (docs/step-limiter.md):
cfl_rule = splishsplash, cfl_force_on = non_pressure and cfl_iterations = on against the
formulas in NumPy on a synthetic state, and their defaults leaving a run's dt sequence as it
was."""

import math

import numpy as np
import pytest

from lpsph.core.state import State, make_fluid
from lpsph.inputs.config import resolve
from lpsph.inputs.scenes import build_scene
from lpsph.run.simulate import simulate
from lpsph.solvers import make_solver
from lpsph.solvers.base import DT_FORCE, DT_ITERATIONS, DT_LIMIT_NAMES, DT_MAX, DT_VELOCITY, DT_VISCOUS


def _solver(solver="pcisph", **opts):
    """A solver on the 2D resting tank and its state with random velocities [m/s] and
    non-pressure accelerations [m/s^2], as if one step had been taken (step 1)."""
    sc = build_scene("hydrostatic_2d", "0.5")
    fl = make_fluid(sc, 1000.0, 9.81)
    st = State(sc, fl)
    s = make_solver(resolve("hydrostatic_2d", {"solver": solver, "resolution": "0.5", **opts}),
                    fl, sc)
    s.initialize(st)
    rng = np.random.default_rng(7)
    st.v[:, :2] = rng.normal(0.0, 0.5, (st.n, 2))
    s.a_np[:, :2] = rng.normal(0.0, 30.0, (st.n, 2))
    s._a_np_of = (0, st.n)  # the a_np of step 0, the step before
    st.step = 1
    return s, st, fl


@pytest.mark.parametrize("factor", [None, 0.3])
def test_splishsplash_rule(factor):
    """dt = f 0.4 dx / max_i |v_i + dt_prev a_i| (f = cfl_velocity, auto 0.5), the last
    step's a_np and dt; dt_max caps it; the force term (here binding in lpsph's rule) is not
    part of it."""
    opts = {"cfl_rule": "splishsplash"} | ({} if factor is None else {"cfl_velocity": factor})
    s, st, fl = _solver(**opts)
    s.dt_last = 2e-3
    s.a_max = 1e6  # lpsph's force term would give 0.25 sqrt(h / 1e6) ~ 4e-5 s
    w = st.v + 2e-3 * s.a_np
    want = (0.5 if factor is None else factor) * 0.4 * fl.dx / np.sqrt((w**2).sum(1)).max()
    dt, code = s.choose_dt(st, 1.0)
    assert code == DT_VELOCITY and dt == pytest.approx(want, rel=1e-12)
    assert s.choose_dt(st, 0.5 * want) == (0.5 * want, DT_MAX)
    # before any step: dt_prev = dt_max and the uniform gravity as a
    s.dt_last, s._a_np_of = None, ()
    w0 = st.v + 1e-3 * np.asarray(fl.gravity)
    want0 = 0.5 * 0.4 * fl.dx / np.sqrt((w0**2).sum(1)).max() if factor is None else None
    if want0 is not None and want0 < 1e-3:
        assert s.choose_dt(st, 1e-3)[0] == pytest.approx(want0, rel=1e-12)
    lp, st2, _ = _solver()
    lp.a_max = 1e6
    assert lp.choose_dt(st2, 1.0)[1] == DT_FORCE


def test_force_limit_on_non_pressure_acceleration():
    """cfl_force_on = non_pressure: dt_f = cfl_force sqrt(h / max_i |a_np,i|) (the last
    step's a_np), whatever the total |a|max; total (the default) reads a_max."""
    s, st, fl = _solver(cfl_force_on="non_pressure")
    st.v[:] = 0.0
    s.a_max = 1e6
    want = 0.25 * math.sqrt(fl.h / np.sqrt((s.a_np**2).sum(1)).max())
    assert s.choose_dt(st, 1.0) == (pytest.approx(want, rel=1e-12), DT_FORCE)
    t, st2, _ = _solver()
    st2.v[:] = 0.0
    t.a_max = 1e6
    assert t.choose_dt(st2, 1.0) == (pytest.approx(0.25 * math.sqrt(fl.h / 1e6), rel=1e-12),
                                     DT_FORCE)
    # particles lost since the last step: the a_np rows no longer fit, gravity takes over
    s._a_np_of = (0, st.n + 1)
    assert s.choose_dt(st, 1.0)[0] == pytest.approx(0.25 * math.sqrt(fl.h / 9.81), rel=1e-12)


@pytest.mark.parametrize(("iterations", "factor"), [(12, 0.9), (11, 0.9), (10, 1.0), (5, 1.0),
                                                    (4, 1.1)])
def test_iteration_rule(iterations, factor):
    """cfl_iterations = on: dt <= k dt_prev, k 0.9 above 10 iterations, 1.1 below 5, else 1
    (code DT_ITERATIONS where it sets dt); it never raises dt above the other limits."""
    s, st, _ = _solver(cfl_iterations="on")
    st.v[:] = 0.0
    s.dt_last, s.iterations_last = 1e-3, iterations
    assert s.choose_dt(st, 5e-3) == (pytest.approx(factor * 1e-3, rel=1e-15), DT_ITERATIONS)
    assert s.choose_dt(st, 0.5e-3) == (0.5e-3, DT_MAX)  # below k dt_prev: dt_max sets it
    s.dt_last = None  # before the first step: no bound
    assert s.choose_dt(st, 5e-3)[1] != DT_ITERATIONS
    assert DT_LIMIT_NAMES[DT_ITERATIONS] == "iterations"


def test_viscous_limit_applies_to_splishsplash_rule():
    s, st, fl = _solver(cfl_rule="splishsplash", mu=500.0)
    st.v[:] = 0.0
    s.a_np[:] = 0.0
    assert s.choose_dt(st, 1e-3) == (pytest.approx(0.125 * fl.h**2 * 1000.0 / 500.0), DT_VISCOUS)


def test_defaults_keep_the_dt_sequence(tmp_path):
    """A short PCISPH dam break gives the same dt series, limit codes and positions with the
    new options left out and given at their defaults; the variants do change the series."""
    base = {"solver": "pcisph", "resolution": "0.3", "t_end": 0.25, "dt": 0.01}
    a = simulate(resolve("dam_break_2d", base), None).dataset
    b = simulate(resolve("dam_break_2d", {**base, "cfl_rule": "lpsph", "cfl_force_on": "total",
                                          "cfl_iterations": "off"}), None).dataset
    np.testing.assert_array_equal(a["dt"].values, b["dt"].values)
    np.testing.assert_array_equal(a["dt_limited"].values, b["dt_limited"].values)
    np.testing.assert_array_equal(a["density_error_max"].values, b["density_error_max"].values)
    assert (a["dt_limited"].values == DT_VELOCITY).any()
    c = simulate(resolve("dam_break_2d", {**base, "cfl_rule": "splishsplash"}), None).dataset
    assert c.sizes["step"] != a.sizes["step"]


def test_resumed_run_keeps_the_iteration_rule(tmp_path):
    """The last step's dt and iterations are checkpointed with the solver's scalars: a run
    with SPlisHSPlasH's rule and its iteration rule (binding: eta so tight that every step
    takes more than 10 iterations) resumes to the uninterrupted run's dt series bit for bit."""
    from lpsph.run.loop import Stop
    from lpsph.run.simulate import Outputs

    cfg = resolve("dam_break_2d", {"solver": "pcisph", "resolution": "0.3", "t_end": 0.01,
                                   "eta": 1e-5, "cfl_rule": "splishsplash",
                                   "cfl_iterations": "on"})
    a = simulate(cfg, tmp_path / "a.nc", threads=1).dataset
    assert (a["dt_limited"].values == DT_ITERATIONS).sum() >= 3
    n = a.sizes["step"]
    out = tmp_path / "b.nc"
    b1 = simulate(cfg, Outputs(out, checkpoint_every=0.003), threads=1,
                  stop=Stop(steps=int(0.8 * n)))
    assert b1.status == "interrupted"
    b = simulate(cfg, Outputs(out, resume=True), threads=1).dataset
    for v in ("dt", "dt_limited", "iterations", "density_error_max"):
        np.testing.assert_array_equal(a[v].values, b[v].values, err_msg=v)
