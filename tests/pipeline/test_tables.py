"""The tables (lpsph.pipeline.tables): Table 1 and 2 through the CLI, a foreign file skipped
with a warning naming it, and in every row what the run rests on: wall penetrations, clamp
events and the energy they removed, stalled steps, steps at max_iterations (the run's
attributes, else its series, else n/a, never a made-up 0) and the measured density error."""

import math

import pandas as pd
import pytest
from click.testing import CliRunner
from lpsph.cli.main import cli

from lpsph.pipeline.tables import (
    NA,
    RUN_COLUMNS,
    collect,
    compile_flags,
    flags,
    open_run,
    run_quality,
    table1,
    table2,
    to_markdown,
    write_table,
)
from tests.pipeline.runfiles import write_run

ATTRS = {"wall_penetrations": 7, "wall_clamps": 54, "clamp_energy_removed": 0.25,
         "particles_lost": 5, "steps_stalled": 3, "steps_at_max_iterations": 2}


@pytest.fixture
def swept(tiny_swept_copy):
    """The session's tiny sweep (2 runs, experiment fig5_2d), copied: the tables go into it."""
    return tiny_swept_copy


def test_table2_cli_writes_every_format(swept):
    _, results, _ = swept
    r = CliRunner().invoke(cli, ["table", "table2", "--results", str(results)])
    assert r.exit_code == 0, r.output
    for ext in ("csv", "md", "tex"):
        assert (results / "tables" / f"table2.{ext}").exists()


def test_foreign_file_is_skipped_with_its_name(tmp_path):
    (tmp_path / "runs" / "table2").mkdir(parents=True)
    (tmp_path / "runs" / "table2" / "junk.nc").write_bytes(b"not a netcdf file")
    write_run(tmp_path, "table2", solver="pcisph")
    logged = []
    runs = collect(tmp_path, "table2", logged.append)
    assert len(runs) == 1 and any("junk.nc" in m for m in logged)


def test_quality_from_attributes_first(tmp_path):
    """The attributes are the run's totals: they win over the series (here deliberately
    different), and the measured error is the time mean of the per-step mean, the time mean
    of the per-step max and the largest per-step max, in % of rho0."""
    p = write_run(tmp_path, "table2", solver="pcisph", steps=4,
                  error_mean=[0.001, 0.002, 0.003, 0.002], error_max=[0.008, 0.01, 0.012, 0.01],
                  attrs=ATTRS, series={"wall_clamps": [0, 1, 1, 1], "stalled": [1, 0, 0, 0],
                                       "hit_max_iterations": [0, 0, 0, 0],
                                       "wall_penetrations": [0, 0, 1, 1],
                                       "particles_lost": [0, 0, 0, 1],
                                       "clamp_energy_removed": [0, 0, 0, 0.1]})
    q = run_quality(open_run(p))
    assert {k: q[k] for k in ("wall_penetrations", "wall_clamps", "particles_lost",
                              "steps_stalled", "steps_at_max_iterations")} == {
        "wall_penetrations": 7, "wall_clamps": 54, "particles_lost": 5, "steps_stalled": 3,
        "steps_at_max_iterations": 2}
    assert q["clamp_energy_removed_J"] == pytest.approx(0.25)
    assert q["error_mean_pct"] == pytest.approx(0.2)
    assert q["error_max_mean_pct"] == pytest.approx(1.0)
    assert q["error_max_peak_pct"] == pytest.approx(1.2)
    assert flags(q) == ["54 clamp events", "3 stalled steps", "2 steps at max_iterations"]


def test_quality_falls_back_to_the_series(tmp_path):
    """Without the attributes: running totals (penetrations, clamps, clamp energy) are the
    series' last value, per-step flags (stalled, hit_max_iterations) their sum."""
    p = write_run(tmp_path, "table2", solver="pcisph", steps=5,
                  series={"wall_penetrations": [0, 2, 2, 3, 3], "wall_clamps": [0, 1, 1, 4, 4],
                          "clamp_energy_removed": [0, 0.1, 0.1, 0.3, 0.3],
                          "particles_lost": [0, 0, 2, 2, 6],
                          "stalled": [0, 1, 0, 1, 1], "hit_max_iterations": [1, 0, 0, 0, 0]})
    q = run_quality(open_run(p))
    assert (q["wall_penetrations"], q["wall_clamps"], q["particles_lost"], q["steps_stalled"],
            q["steps_at_max_iterations"]) == (3, 4, 6, 3, 1)
    assert q["clamp_energy_removed_J"] == pytest.approx(0.3)


def test_old_run_file_shows_na_never_zero(tmp_path):
    """A file that records none of them (written before they existed) shows n/a in the
    table, its csv and its markdown, and every verdict resting on it must say so; a clean
    run that records zeros shows 0 and no flag."""
    write_run(tmp_path, "table2", solver="wcsph", alpha=0.5)
    write_run(tmp_path, "table2", solver="pcisph", dt=1e-3,
              attrs=dict.fromkeys(ATTRS, 0), series={"stalled": [0] * 4})
    t2, notes = table2(tmp_path)
    w = t2[(t2.case == "dam_break_2d") & (t2.method == "WCSPH")].iloc[0]
    pc = t2[(t2.case == "dam_break_2d") & (t2.method == "PCISPH")].iloc[0]
    for col in ("wall_penetrations", "wall_clamps", "clamp_energy_removed_J", "particles_lost",
                "steps_stalled", "steps_at_max_iterations"):
        assert w[col] == NA, col
        assert pc[col] == 0, col
    assert w["error_mean_pct"] == pytest.approx(0.2)  # the error series are always there
    assert "clamp events not recorded" in flags(w) and flags(pc) == []
    md = to_markdown(t2, notes)
    assert "| n/a |" in md
    paths = write_table("table2", tmp_path)
    csv = pd.read_csv(paths[0], comment="#", dtype=str, keep_default_na=False)
    row = csv[(csv.case == "dam_break_2d") & (csv.method == "WCSPH")].iloc[0]
    assert row["wall_clamps"] == NA and row["steps_stalled"] == NA
    assert any("Pareto" in n or "pareto" in n for n in notes)


def test_table2_shows_each_runs_compile_time(tmp_path):
    """compile_s is the run file's compile_seconds beside its wall time, n/a for a file that
    predates the attribute (never 0); compile_flags names a compile above 1 % of the wall
    time, and a compile time not recorded, and nothing for a small one."""
    write_run(tmp_path, "table2", solver="wcsph", alpha=0.5, wall_seconds=40.0,
              attrs={**dict.fromkeys(ATTRS, 0), "compile_seconds": 12.5})
    write_run(tmp_path, "table2", solver="pcisph", dt=1e-3, wall_seconds=40.0,
              attrs={"compile_seconds": 0.2})
    write_run(tmp_path, "table2", solver="ilpsph", dt=1e-3, lmax="0", wall_seconds=40.0)
    t2, notes = table2(tmp_path)
    d = t2[t2.case == "dam_break_2d"].set_index("method")
    assert d.loc["WCSPH", "compile_s"] == pytest.approx(12.5)
    assert d.loc["PCISPH", "compile_s"] == pytest.approx(0.2)
    assert d.loc["i-LPSPH", "compile_s"] == NA
    assert compile_flags(d.loc["WCSPH"]) == ["12.5 s of its 40 s wall time in the compiler"]
    assert compile_flags(d.loc["PCISPH"]) == []  # 0.5 % of the wall time
    assert compile_flags(d.loc["i-LPSPH"]) == ["compile time not recorded"]
    assert flags(d.loc["WCSPH"]) == []  # a verdict that does not divide wall times: no flag
    assert any("compile_s" in n for n in notes)


def test_every_row_of_both_tables_has_the_columns(tmp_path):
    """Table 1 (every row) and Table 2 (2D and 3D rows, beyond-the-paper rows too) carry the
    columns; rows without a run leave them empty (not run), rows with one fill them."""
    write_run(tmp_path, "table1", solver="wcsph", alpha=0.5, attrs=ATTRS)
    write_run(tmp_path, "table1", solver="lpsph", lmax="2h", redistance=True, green="dirichlet",
              attrs={**ATTRS, "green": "dirichlet"})
    write_run(tmp_path, "table2_3d", "water_drop_3d", solver="iisph", dt=1e-3, attrs=ATTRS,
              resolution="0.2")
    t1, _ = table1(tmp_path)
    t2, _ = table2(tmp_path)
    for t in (t1, t2):
        assert set(RUN_COLUMNS) <= set(t.columns)
        assert list(t.columns)[-1] == "run_id"
        done = t[t.status != "not run"]
        assert len(done) and (done.wall_clamps == 54).all()
        assert t[t.status == "not run"].wall_clamps.map(
            lambda v: isinstance(v, float) and math.isnan(v)).all()
    lp = t1[(t1.method == "LPSPH") & (t1.lmax == "2h") & (t1.green == "dirichlet")]
    assert lp.status.iloc[0] == "complete" and lp.steps_stalled.iloc[0] == 3
    assert t2[(t2.case == "water_drop_3d") & (t2.method == "IISPH")].wall_clamps.iloc[0] == 54


def test_lmax0_row_names_the_green_function_of_its_run(tmp_path):
    """The lmax 0 row is one run: its green column is the Green's function that run used
    (free by default, dirichlet under that reading), not a fixed word."""
    write_run(tmp_path, "a", solver="lpsph", lmax="0", redistance=False,
              attrs={"green": "dirichlet"})
    write_run(tmp_path, "b", solver="lpsph", lmax="0", redistance=False, attrs={"green": "free"})
    for exp, green in (("a", "dirichlet"), ("b", "free")):
        t1, _ = table1(tmp_path, runs=collect(tmp_path, exp))
        assert t1[(t1.method == "LPSPH") & (t1.lmax == "0")].green.iloc[0] == green
    t1, _ = table1(tmp_path, runs=[])
    assert t1[(t1.method == "LPSPH") & (t1.lmax == "0")].green.iloc[0] == "free"


def test_table2_splits_each_speedup_into_factors_and_the_papers(tmp_path):
    """Each speed-up is dt_ratio / step_cost_ratio and step_cost_ratio is avg_iterations x
    iteration_cost_ratio, ours from the runs' steps and wall times, the paper's from its dt
    and tsim (PCISPH's step costs 3.06 WCSPH steps in its 3D row); a run timed twice (one run
    id in two specs' folders) has a spread, a run timed once n/a."""
    import xarray as xr

    write_run(tmp_path, "table2", solver="wcsph", alpha=0.5, steps=40, step_dt=5e-5,
              wall_seconds=400.0)
    p = write_run(tmp_path, "table2", solver="pcisph", dt=1e-3, steps=4, step_dt=5e-4,
                  iterations=4.0, wall_seconds=100.0)
    write_run(tmp_path, "table2", solver="ilpsph", lmax="0", dt=1e-3, steps=2, step_dt=1e-3,
              iterations=2.0, wall_seconds=40.0)
    (tmp_path / "runs" / "readings").mkdir()
    with xr.open_dataset(p) as ds:
        twin = ds.load()
    twin.attrs["wall_seconds"] = 120.0
    twin.to_netcdf(tmp_path / "runs" / "readings" / p.name)
    t2, notes = table2(tmp_path)
    d = t2[t2.case == "dam_break_2d"].set_index("method")
    pc, il = d.loc["PCISPH"], d.loc["i-LPSPH"]
    assert pc.dt_ratio == pytest.approx(10.0) and pc.step_cost_ratio == pytest.approx(2.5)
    assert pc.iteration_cost_ratio == pytest.approx(2.5 / 4.0)
    assert pc.speedup == pytest.approx(pc.dt_ratio / pc.step_cost_ratio)
    assert il.speedup == pytest.approx(il.dt_ratio / (il.avg_iterations *
                                                       il.iteration_cost_ratio))
    assert pc.wall_spread_pct == pytest.approx(20.0) and il.wall_spread_pct == NA
    p3 = t2[t2.case == "water_drop_3d"].set_index("method").loc["PCISPH"]
    assert p3.paper_step_cost_ratio == pytest.approx(369.18 * 1e-3 / (6191.83 * 1.95e-5))
    assert round(p3.paper_step_cost_ratio, 2) == 3.06
    assert p3.paper_iteration_cost_ratio == pytest.approx(p3.paper_step_cost_ratio / 2.53)
    p2 = t2[t2.case == "dam_break_2d"].set_index("method").loc["PCISPH"]  # the paper's 2D row
    assert p2.paper_dt_ratio / p2.paper_step_cost_ratio == pytest.approx(p2.paper_speedup,
                                                                         rel=2e-3)
    assert any("dt_ratio / step_cost_ratio" in n for n in notes)
