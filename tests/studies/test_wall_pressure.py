"""Dam-break wall pressure against experiments (lpsph.studies.verify.wall_pressure): the data,
the metrics on synthetic series, and the part's files."""

import math

import numpy as np
import pytest

from lpsph.studies.verify import wall_pressure as wp


def test_the_data_load_sorted_with_their_extent():
    b = wp.load_experiment(wp.DATA / wp.CASES["buchner_2d"].data)
    lo = wp.load_experiment(wp.DATA / wp.CASES["lobovsky_3d"].data)
    assert b.shape == (86, 2) and lo.shape == (61, 2)
    for a, case in ((b, "buchner_2d"), (lo, "lobovsky_3d")):
        assert (np.diff(a[:, 0]) >= 0).all()
        assert a[-1, 0] >= wp.CASES[case].T_max - 0.5  # the runs end near the data's end
    assert b[:, 1].max() == pytest.approx(0.887) and lo[:, 1].max() == pytest.approx(2.843)
    # a vertical rise at equal T climbs (sorted by P at equal T)
    rise = lo[lo[:, 0] == 2.435, 1]
    assert (np.diff(rise) > 0).all() and rise.size == 5


def test_experiment_metrics():
    """Buchner: impact near T = 2.55 (the data's first rise), first peak 0.691 at 2.738,
    plateau about 0.55; Lobovsky: impact at 2.43, peak 2.843."""
    _, m, thr = wp.reference(wp.CASES["buchner_2d"])
    assert thr == pytest.approx(0.5 * m["P_plateau"])
    assert m["T_impact"] == pytest.approx(2.553, abs=0.01)
    assert (m["P_peak"], m["T_peak"]) == (0.691, 2.738)
    assert m["P_plateau"] == pytest.approx(0.546, abs=0.01)
    _, m3, _ = wp.reference(wp.CASES["lobovsky_3d"])
    assert m3["T_impact"] == pytest.approx(2.427, abs=0.005) and m3["P_peak"] == 2.843


def test_impact_time_interpolates_the_first_crossing_and_skips_nan():
    T = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    P = np.array([np.nan, 0.1, 0.3, 0.9, 0.2, 1.0])
    assert wp.impact_time(T, P, 0.6) == pytest.approx(2.5)
    assert wp.impact_time(T, P, 0.1) == pytest.approx(1.0)  # the first finite sample
    assert math.isnan(wp.impact_time(T, P, 2.0))


def test_peak_takes_the_window_after_the_impact():
    T = np.linspace(0.0, 4.0, 401)
    P = np.where(T > 2.0, 1.0, 0.0) + 3.0 * np.exp(-((T - 2.2) / 0.05) ** 2)
    P[T > 3.5] = 10.0  # a later event outside the window
    pk, tpk = wp.peak(T, P, 2.0)
    assert tpk == pytest.approx(2.2) and pk == pytest.approx(4.0)
    assert math.isnan(wp.peak(T, P, math.nan)[0])


def test_plateau_is_the_time_weighted_mean():
    """Uneven samples of a linear P = T: the mean over [3, 5] is 4 whatever the spacing; a
    step P = 1 on [3, 4), 0 after, gives 1/2 (the values at 3 and 5 interpolated); repeated
    T averaged; a series that does not cover the window gives NaN."""
    T = np.array([0.0, 2.9, 3.1, 3.15, 4.7, 6.0])
    assert wp.plateau(T, T) == pytest.approx(4.0)
    T2 = np.array([2.0, 3.0, 3.999999, 4.0, 6.0])
    P2 = np.array([1.0, 1.0, 1.0, 0.0, 0.0])
    assert wp.plateau(T2, P2) == pytest.approx(0.5, abs=1e-5)
    T3 = np.array([2.0, 4.0, 4.0, 6.0])
    assert wp.plateau(T3, np.array([1.0, 0.0, 2.0, 1.0])) == pytest.approx(1.0)
    assert math.isnan(wp.plateau(np.array([0.0, 4.0]), np.array([1.0, 1.0])))


def test_compare_against_the_goals():
    exp = {"T_impact": 2.5, "P_plateau": 0.5, "P_peak": 1.0}
    c = wp.compare({"T_impact": 2.6, "P_plateau": 0.56, "P_peak": 0.5}, exp)
    assert c["T_impact_error_pct"] == pytest.approx(4.0) and c["impact_within_goal"]
    assert c["plateau_error_pct"] == pytest.approx(12.0) and not c["plateau_within_goal"]
    assert c["peak_ratio"] == pytest.approx(0.5)


def test_part_writes_its_files(tmp_path):
    """The 2D case with WCSPH at resolution 0.5 to T = 0.4 (the fluid has not reached the
    wall): the files are written, the sensor series is NaN, the impact time NaN."""
    paths = wp.wall_pressure_part(tmp_path, "buchner_2d", "0.5", T_max=0.4, solvers=("wcsph",))
    assert {p.name for p in paths} == {
        "wall_pressure_buchner_2d.csv", "wall_pressure_buchner_2d_series.csv",
        "wall_pressure_buchner_2d.md", "wall_pressure_buchner_2d.png",
        "wall_pressure_buchner_2d.pdf"}
    import pandas as pd

    df = pd.read_csv(tmp_path / "wall_pressure_buchner_2d.csv")
    assert df.solver.tolist() == ["wcsph"] and df.status[0] == "complete"
    assert math.isnan(df.T_impact[0]) and df.T_end[0] == pytest.approx(0.4)
    assert df.probe_radius_m[0] == pytest.approx(2 * 1.2 * 0.04)


def test_the_command_line_offers_every_validation_part():
    from lpsph.cli.validate import validate_cmd

    from lpsph.studies.validate import PARTS

    part = next(p for p in validate_cmd.params if p.name == "parts")
    assert tuple(part.type.choices) == PARTS
    assert {"wall_pressure", "wall_pressure_3d"} <= set(PARTS)
