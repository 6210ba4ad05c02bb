"""The Taylor-Green vortex: the exact field solves the Navier-Stokes equations, the scene and
its run defaults, a few DFSPH steps decay the kinetic energy, and the validation part."""

import math

import numpy as np
import pytest

from lpsph.inputs.config import resolve
from lpsph.inputs.periodic_scenes import taylor_green_energy_ratio, taylor_green_field
from lpsph.inputs.scenes import SCENES
from lpsph.run.simulate import setup
from lpsph.studies.verify import taylor_green as tg
from lpsph.studies.verify.goals import goal_table

NU = 0.01


def test_exact_energy_ratio_and_decay():
    assert taylor_green_energy_ratio(0.5, 1.0, NU) == pytest.approx(0.45404, abs=1e-5)
    assert taylor_green_energy_ratio(0.0, 1.0, NU) == 1.0
    # E(t)/E(0) of the field itself, by quadrature on a fine grid
    g = (np.arange(200) + 0.5) / 200
    x, y = np.meshgrid(g, g)
    u0, v0, _ = taylor_green_field(x, y, 0.0, 1.0, 1.0, NU)
    u, v, _ = taylor_green_field(x, y, 0.3, 1.0, 1.0, NU)
    assert (u**2 + v**2).sum() / (u0**2 + v0**2).sum() == pytest.approx(
        taylor_green_energy_ratio(0.3, 1.0, NU), rel=1e-12)


def test_exact_field_solves_navier_stokes():
    """Central differences at a few points: div u = 0 and du/dt + (u . grad) u = -grad p /
    rho0 + nu lap u, to the differences' O(e^2)."""
    L, U, e = 1.0, 1.0, 1e-4
    rng = np.random.default_rng(3)
    for x, y, t in rng.uniform(0.0, 1.0, (5, 3)):
        def f(x, y, t):
            return np.array(taylor_green_field(np.array(x), np.array(y), t, U, L, NU))
        c = f(x, y, t)
        dx = (f(x + e, y, t) - f(x - e, y, t)) / (2 * e)
        dy = (f(x, y + e, t) - f(x, y - e, t)) / (2 * e)
        dt = (f(x, y, t + e) - f(x, y, t - e)) / (2 * e)
        lap = (f(x + e, y, t) + f(x - e, y, t) + f(x, y + e, t) + f(x, y - e, t) - 4 * c) / e**2
        assert abs(dx[0] + dy[1]) < 1e-6
        for k in (0, 1):
            grad_p = dx[2] if k == 0 else dy[2]
            res = dt[k] + c[0] * dx[k] + c[1] * dy[k] + grad_p - NU * lap[k]
            assert abs(res) < 1e-4, (k, res)


def test_scene_is_doubly_periodic_and_sets_its_run_defaults():
    sc = SCENES["taylor_green_2d"].make("0.5")
    assert sc.n_fluid == 625 and sc.n_boundary == 0 and not sc.gravity
    np.testing.assert_array_equal(sc.period, [1.0, 1.0])
    u, v, p = taylor_green_field(sc.x_fluid[:, 0], sc.x_fluid[:, 1], 0.0, 1.0, 1.0, NU)
    np.testing.assert_array_equal(sc.v_fluid, np.stack([u, v], 1))
    np.testing.assert_array_equal(sc.p_over_rho0, p)
    assert sc.attrs["kinematic_viscosity"] == pytest.approx(NU) and sc.sound_speed == 10.0
    cfg = resolve("taylor_green_2d", {"solver": "dfsph", "rho0": 998.0, "reynolds": 50})
    assert cfg.params["mu"] == pytest.approx(998.0 * 1.0 / 50)
    assert cfg.params["pressure_clamp"] == "off" and cfg.params["t_end"] == 0.5
    given = resolve("taylor_green_2d", {"mu": 0.5, "pressure_clamp": "on", "t_end": 0.1})
    assert (given.params["mu"], given.params["pressure_clamp"], given.params["t_end"]) == (
        0.5, "on", 0.1)
    run = setup(cfg)
    np.testing.assert_allclose(run.state.in_original_order(run.state.p),
                               998.0 * SCENES["taylor_green_2d"].make("1").p_over_rho0)


def test_a_few_dfsph_steps_decay_the_kinetic_energy():
    run = setup(resolve("taylor_green_2d", {"solver": "dfsph", "resolution": "0.5"}))
    st = run.state
    e = [0.5 * (st.v**2).sum()]
    for _ in range(5):
        dt, _ = run.solver.choose_dt(st, None)
        run.solver.step(st, dt)
        st.t += dt
        e.append(0.5 * (st.v**2).sum())
    assert np.all(np.diff(e) < 0)
    exact = taylor_green_energy_ratio(st.t, 1.0, NU)
    assert e[-1] / e[0] == pytest.approx(exact, rel=0.01)


def test_measures_of_an_exact_run():
    """The exact decay gives the exact rate, 0 error and a zero L1 velocity error."""
    t = np.linspace(0.01, 0.5, 50)
    k = 16 * math.pi**2 * NU
    g = (np.arange(20) + 0.5) / 20
    x = np.stack([a.ravel() for a in np.meshgrid(g, g)], 1)
    u, v, _ = taylor_green_field(x[:, 0], x[:, 1], 0.5, 1.0, 1.0, NU)
    m = tg.measure(t, 2.0 * np.exp(-k * t), 2.0, x, np.stack([u, v], 1), 1.0, 1.0, NU)
    assert m["decay_rate"] == pytest.approx(k, rel=1e-12)
    assert abs(m["E_error_pct"]) < 1e-9 and m["l1_velocity_error"] < 1e-14
    assert m["E_rms_error_pct"] < 1e-9 and m["E_ratio_max"] == pytest.approx(math.exp(-k * 0.01))
    assert tg.l1_velocity_error(x, 1.1 * np.stack([u, v], 1), 0.5, 1.0, 1.0, NU) == (
        pytest.approx(0.1))


def test_part_writes_its_table_and_figure(tmp_path, monkeypatch):
    monkeypatch.setattr(tg, "tg_solvers", lambda: (("DFSPH", {"solver": "dfsph"}),
                                                   ("LPSPH", {"solver": "lpsph"})))
    paths = tg.taylor_green_part(tmp_path, ("0.5",), t_end=0.02)
    assert {p.name for p in paths} == {"taylor_green.csv", "taylor_green_series.csv",
                                       "taylor_green.md", "taylor_green.png", "taylor_green.pdf"}
    import pandas as pd

    df = pd.read_csv(tmp_path / "taylor_green.csv")
    # each solver's row, then its variant with shifting (same solver, its own method); a
    # solver that refuses the scene gets one row, without its variants
    assert list(df["method"]) == ["DFSPH", "DFSPH + shifting", "LPSPH"]
    d, ds, lp = (df.set_index("method").loc[m] for m in df["method"])
    assert d.status == "complete" and d.t == pytest.approx(0.02)
    assert abs(d.E_error_pct) < 1.0 and bool(d.goal_met) and bool(d.followed_exact)
    assert lp.status == "refused" and "periodic" in lp.reason
    assert (d.shifting, ds.shifting) == ("off", "lind") and ds.solver == "dfsph"
    assert ds.status == "complete" and abs(ds.E_error_pct) < 1.0 and bool(ds.goal_met)
    assert ds.E_ratio != d.E_ratio  # (the shift acted)
    goals = goal_table(tmp_path)
    rows = goals[(goals["case"] == "taylor_green") & (goals["solver"] == "dfsph")]
    assert sorted(rows["method"].unique()) == ["DFSPH", "DFSPH + shifting"]
    assert set(rows["verdict"]) == {"met"}


def test_a_diverged_vortex_row_carries_its_reason(tmp_path):
    row, t, e = tg.run_vortex("DFSPH", {"solver": "dfsph", "max_density_error": 1e-6}, "0.3",
                              tmp_path, t_end=0.01)
    assert row["status"] == "diverged" and "max_density_error" in row["reason"]
    assert row["goal_met"] == "False"
