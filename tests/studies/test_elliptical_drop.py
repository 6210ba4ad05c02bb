"""The elliptical drop (Monaghan 1994): its scene, its exact solution and the validation part
(lpsph.studies.verify.elliptical_drop)."""

import numpy as np
import pytest

from lpsph.core.state import make_fluid
from lpsph.inputs.scenes import build_scene
from lpsph.studies.verify import elliptical_drop as ed


def test_exact_semi_axes_match_the_published_values():
    """The ODE da/dt = -A a, dA/dt = A^2 (a^4 - R0^4)/(a^4 + R0^4) gives Monaghan's and
    PySPH's b(t) (R0 = 1 m, A0 = 100 1/s); a b = R0^2 and a, b start at R0."""
    assert ed.exact(0.0076)["b"] == pytest.approx(ed.B_EXACT, abs=5e-7)
    assert ed.exact(0.0076)["a"] == pytest.approx(0.514266, abs=5e-7)
    assert ed.exact(0.0038)["b"] == pytest.approx(1.439219, abs=5e-7)
    assert ed.exact(0.01)["b"] == pytest.approx(2.275516, abs=5e-7)
    e = ed.exact(0.005, radius=2.0)
    assert e["a"] * e["b"] == pytest.approx(4.0, rel=1e-12)
    e0 = ed.exact(0.0)
    assert e0["a"] == e0["b"] == 1.0 and e0["p0"] == pytest.approx(1000 * 100**2 / 2)


def test_scene_has_no_walls_no_gravity_and_the_strain_field():
    sc = build_scene("elliptical_drop_2d")
    assert sc.dx == pytest.approx(0.025) and sc.h == pytest.approx(1.3 * 0.025)
    assert sc.n_fluid == 5024 and sc.n_boundary == 0
    assert build_scene("elliptical_drop_2d", "2").n_fluid == 20108
    assert (np.hypot(sc.x_fluid[:, 0], sc.x_fluid[:, 1]) <= 1.0).all()
    np.testing.assert_allclose(sc.x_fluid.mean(axis=0), 0.0, atol=1e-12)
    np.testing.assert_allclose(sc.v_fluid[:, 0], -100.0 * sc.x_fluid[:, 0])
    np.testing.assert_allclose(sc.v_fluid[:, 1], 100.0 * sc.x_fluid[:, 1])
    assert sc.sound_speed == pytest.approx(1000.0)  # 10 A0 R0
    assert build_scene("elliptical_drop_2d", sound_speed=1400.0).sound_speed == 1400.0
    assert (make_fluid(sc, 1000.0, 9.81).gravity == 0).all()  # the run's gravity is ignored
    assert make_fluid(build_scene("dam_break_2d", "0.3"), 1000.0, 9.81).gravity[1] == -9.81


def test_second_moments_give_the_semi_axes_of_a_stretched_lattice():
    """Stretching the initial lattice exactly (x a/R0, y b/R0) gives back a and b from the
    moments relative to t = 0, whatever the lattice's own bias, and no particle outside."""
    sc = build_scene("elliptical_drop_2d", "0.5")
    e = ed.exact(0.0076)
    x = sc.x_fluid * np.array([e["a"], e["b"]])
    m = ed.measure(sc.x_fluid, x, sc.dx, 1.0, 0.0076)
    assert m["b"] == pytest.approx(e["b"], rel=1e-12) and m["a"] == pytest.approx(e["a"], rel=1e-12)
    assert m["outside_2dx"] == 0
    x[0] = [0.0, e["b"] + 3 * sc.dx]
    assert ed.measure(sc.x_fluid, x, sc.dx, 1.0, 0.0076)["outside_2dx"] == 1


def test_part_runs_and_dfsph_tracks_the_exact_axis(tmp_path, monkeypatch):
    """The part at dx = 0.1 m (316 particles) with one solver: the table and figure are
    written and DFSPH's b is within 2 % of the exact b (measured +0.07 %)."""
    monkeypatch.setattr(ed, "drop_solvers", lambda: (("DFSPH", {"solver": "dfsph"}),))
    paths = ed.elliptical_drop_part(tmp_path, ("0.25",))
    assert {p.name for p in paths} == {"elliptical_drop.csv", "elliptical_drop.md",
                                       "elliptical_drop.png", "elliptical_drop.pdf"}
    import pandas as pd

    df = pd.read_csv(tmp_path / "elliptical_drop.csv")
    row = df.iloc[0]
    assert row.status == "complete" and row.dx == pytest.approx(0.1)
    assert row.t == pytest.approx(ed.T_END)
    assert abs(row.b_error_pct) < 2.0
    assert row.b == pytest.approx(row.b_exact * (1 + row.b_error_pct / 100))
    # the columns the convergence and work-precision tables read
    assert row.error_pct == row.b_error_pct and row.wall_s > 0


def test_a_diverged_drop_row_carries_its_reason(tmp_path):
    from lpsph.studies.verify.elliptical_drop import run_drop

    row, _ = run_drop("DFSPH", {"solver": "dfsph", "max_density_error": 1e-9}, "0.25",
                      tmp_path, t_end=1e-4)
    assert row["status"] == "diverged" and "max_density_error" in row["reason"]
