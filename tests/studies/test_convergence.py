"""Observed orders of convergence and the work–precision table (lpsph.studies.verify.convergence):
synthetic tables, no runs."""

import math

import numpy as np
import pandas as pd
import pytest

from lpsph.studies.verify import convergence as cv


def test_observed_order_recovers_a_power_law():
    dx = np.array([0.05, 0.025, 0.0125, 0.00625])
    fit = cv.observed_order(dx, 3.0 * dx**1.5)
    assert fit["order"] == pytest.approx(1.5, abs=1e-12)
    assert fit["r2"] == pytest.approx(1.0)
    assert fit["points"] == 4
    # signed errors count by magnitude; an error that grows as dx shrinks has a negative order
    assert cv.observed_order(dx, -3.0 * dx**1.5)["order"] == pytest.approx(1.5)
    assert cv.observed_order(dx, 1e-3 / dx)["order"] == pytest.approx(-1.0)


def test_observed_order_needs_two_usable_points():
    assert math.isnan(cv.observed_order([0.1], [1.0])["order"])
    assert math.isnan(cv.observed_order([0.1, 0.05], [1.0, 0.0])["order"])  # a zero error
    assert math.isnan(cv.observed_order([0.1, 0.1], [1.0, 0.5])["order"])  # one dx
    assert cv.observed_order([0.1, 0.05, 0.025], [1.0, np.nan, 0.25])["points"] == 2


def _table(solver="dfsph", status=("complete",) * 3, order=2.0):
    dx = np.array([0.05, 0.025, 0.0125])
    return pd.DataFrame({"method": solver.upper(), "solver": solver, "dx": dx,
                         "status": list(status), "wall_s": 1.0 / dx,
                         "error_pct": 100 * dx**order})


def test_convergence_table_fits_completed_runs_only():
    df = pd.concat([_table(), _table("pcisph", ("complete", "complete", "diverged"), order=1.0)])
    df.loc[(df.solver == "pcisph") & (df.dx == 0.0125), "error_pct"] = 50.0  # the diverged run
    t = cv.convergence_table(df, "drop").set_index("solver")
    assert t.loc["dfsph", "order"] == pytest.approx(2.0)
    assert t.loc["dfsph", "points"] == 3
    assert t.loc["pcisph", "order"] == pytest.approx(1.0)  # the diverged run left out
    assert t.loc["pcisph", "diverged"] == 1
    assert t.loc["pcisph", "error_fine_pct"] == 50.0  # reported, not fitted
    refused = _table("lpsph", ("refused",) * 3)
    assert cv.convergence_table(refused, "vortex")["diverged"].iloc[0] == 0


def test_work_precision_joins_the_cases_and_refuses_a_table_without_its_columns():
    wp = cv.work_precision({"drop": _table(), "vortex": _table("pcisph")})
    assert list(wp["case"].unique()) == ["drop", "vortex"]
    assert (wp["abs_error_pct"] >= 0).all() and len(wp) == 6
    with pytest.raises(ValueError, match="wall_s"):
        cv.work_precision({"drop": _table().drop(columns="wall_s")})


def test_the_files_come_from_the_tables_that_exist(tmp_path):
    assert cv.write_work_precision(tmp_path, ["elliptical_drop"]) == []
    _table().to_csv(tmp_path / "elliptical_drop.csv", index=False)
    names = {p.name for p in cv.write_work_precision(tmp_path, ["elliptical_drop", "taylor_green"])}
    assert {"work_precision.csv", "work_precision.md", "work_precision.png"} <= names
    names = {p.name for p in cv.write_convergence(tmp_path, "elliptical_drop")}
    assert "elliptical_drop_convergence.png" in names
    t = pd.read_csv(tmp_path / "elliptical_drop_convergence.csv")
    assert t["order"].iloc[0] == pytest.approx(2.0)
