"""The readings study (lpsph.pipeline.readings): the readings specs expand as meant (one open
choice at a time, shared runs once, WCSPH at the paper's published time step read from its
Table 2), and a few readings run through the sweep into the readings table, the per-run table,
the figure and the report section. (What each reading option does to the solver is tested with
the solver: tests/solvers/test_lpsph.py, test_stability.py.)"""

import pytest

from lpsph import LpsphError

SPEC = "experiments/readings.toml"


def _paper_dt(case: str) -> float:
    """The WCSPH time step the paper's Table 2 publishes for a case [s], read from its file."""
    import csv
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "lpsph/data/paper/paper_table2.csv"
    rows = csv.DictReader(line for line in path.read_text().splitlines()
                          if not line.startswith("#"))
    return float(next(r["dt_s"] for r in rows if r["case"] == case and r["method"] == "WCSPH"))


def test_readings_spec_expands(tmp_path):
    """One-axis variants over the Table 1 / Table 2 rows: shared runs once, the printed form
    without Dirichlet rows, the quick and full variants alike; a variant laid over [fixed]
    but under an entry's own keys."""
    from pathlib import Path

    from lpsph.sweep.spec import load_runs

    root = Path(__file__).resolve().parents[2]
    for quick in (False, True):
        runs = load_runs(root / SPEC, quick=quick)
        by = {}
        for r in runs:
            by.setdefault(r.config.params["solver"], []).append(r)
        # WCSPH enters only density, h/dx and its time step: default, shepard, h/dx 1.0 and
        # 1.5, and held at the paper's published dt (read from the paper's Table 2 file)
        assert len(by["wcsph"]) == 5
        fixed = [r for r in by["wcsph"] if r.config.params["fixed_dt"]]
        assert len(fixed) == 1 and fixed[0].config.params["dt"] == _paper_dt("dam_break_2d")
        assert not any(r.config.params["fixed_dt"] for s, rs in by.items() if s != "wcsph"
                       for r in rs)  # the other rows keep their own (adaptive) step
        assert len({r.run_id for r in runs}) == len(runs) < 14 * 12
        printed = [r for r in runs if r.config.params.get("lp_form_2d") == "printed"]
        assert printed and all(r.config.get("green") != "dirichlet" for r in printed)
        # the green variant changes the lmax 0 rows only (the others name their own)
        lp = [r for r in by["lpsph"] if r.config.params["lmax"] != "0"]
        assert {r.config.get("green") for r in lp} == {"free", "dirichlet"}
        assert all(r.config.params["min_iterations"] == 1 for r in by["ilpsph"])
        assert {r.config.params["min_iterations"] for r in by["pcisph"]} == {1, 3}
    assert {r.config.params["resolution"] for r in runs} == {"0.5"}
    for quick in (False, True):  # the 3D rows: WCSPH enters density and h/dx only
        runs3 = load_runs(root / "experiments/readings_3d.toml", quick=quick)
        assert sum(r.config.params["solver"] == "wcsph" for r in runs3) == 5
        # the paper's 113k step scaled with dx to the 33k runs (the quick variant keeps it)
        from lpsph.inputs.scenes import build_scene

        scale = build_scene("water_drop_3d", "33k").dx / build_scene("water_drop_3d", "113k").dx
        assert [r.config.params["dt"] for r in runs3 if r.config.params["fixed_dt"]] == \
            pytest.approx([_paper_dt("water_drop_3d") * scale])
        assert scale == pytest.approx(1.5)
        assert len({r.run_id for r in runs3}) == len(runs3)
    spec = tmp_path / "v.toml"
    spec.write_text('schema_version = 1\nname = "v"\nscene = "dam_break_2d"\n'
                    '[fixed]\nt_end = 0.1\neta = 0.02\n[[runs]]\nsolver = "wcsph"\n'
                    '[[runs]]\nsolver = "pcisph"\neta = 0.05\n'
                    '[[variant]]\n[[variant]]\neta = 0.03\n')
    vals = sorted((r.config.params["solver"], r.config.params["eta"]) for r in load_runs(spec))
    assert vals == [("pcisph", 0.05), ("wcsph", 0.02), ("wcsph", 0.03)]
    for bad, words in (('[[variant]]\nparticle_radius = "huge"\n', "particle_radius must be"),
                       ('[[variant]]\nradius = 1\n', "unknown parameter 'radius'"),
                       ('variant = 3\n', "variant must be an array of tables")):
        spec.write_text(bad + 'schema_version = 1\nname = "v"\nscene = "dam_break_2d"\n'
                        if bad.startswith("variant") else
                        'schema_version = 1\nname = "v"\nscene = "dam_break_2d"\n' + bad)
        with pytest.raises(LpsphError, match=words):
            load_runs(spec)


def test_readings_quick_subset_runs_to_table_figure_report(tmp_path):
    """A few readings of the quick spec, a few steps each, through the sweep, the readings
    table (one row per reading, the claims' verdicts, computed stiffness), the figure and the
    report section."""
    from pathlib import Path

    from click.testing import CliRunner
    from lpsph.cli.main import cli

    from lpsph.pipeline.readings import readings_table
    from lpsph.sweep.runner import run_sweep
    from lpsph.sweep.spec import load_runs

    root = Path(__file__).resolve().parents[2]
    runs = load_runs(root / SPEC, quick=True, sets={"t_end": 0.003})
    keep = [r for r in runs if r.config.params["solver"] != "lpsph"
            and r.config.get("particle_radius") in ("ball", "h")
            and r.config.get("density") == "summation"
            and r.config.get("lp_form_2d") == "derived"
            and r.config.get("green") in ("auto", "free")
            and r.config.get("error_norm") == "max"
            and not r.config.get("fixed_dt")
            and r.config.scene_params["h_over_dx"] == 1.2]
    assert len(keep) == 5  # WCSPH, PCISPH (min 1 and 3), i-LPSPH (ball, h)
    res = tmp_path / "res"
    run_sweep(keep, res, jobs=1)
    df, notes = readings_table(res)
    rows = df.set_index("reading")
    assert list(rows.index) == ["default", "default, error=abs", "particle_radius=h",
                                "min_iterations=3"]
    assert (rows.runs == 3).all()  # WCSPH shared by every reading
    assert rows.loc["min_iterations=3", "pcisph_iterations"] == 3.0
    assert rows.loc["particle_radius=h", "kappa_over_delta"] > \
        3 * rows.loc["default", "kappa_over_delta"]
    assert rows.loc["default", "linear_stable"] == "yes"
    # the two-sided error counts the under-density too: a larger WCSPH mean in Table 1
    assert rows.loc["default, error=abs", "wcsph_mean_kgm3"] > rows.loc["default",
                                                                         "wcsph_mean_kgm3"] > 0
    assert rows.loc["default", "claim_trend_free"] == "-"  # no Table 1 LPSPH rows here
    # a verdict resting on a run with clamps, stalls or steps at the cap, or on one whose file
    # does not record them, carries a *
    assert rows.loc["default", "claim_iterations"] in ("yes", "no", "yes*", "no*")
    # a 3D run (the water drop's WCSPH at its default h = dx) joins the readings it belongs
    # to (default and h/dx = 1 here) but never Table 1, which is the 2D dam break
    wd = [r for r in load_runs(root / "experiments/readings_3d.toml", quick=True,
                               sets={"t_end": 0.002}) if r.config.params["solver"] == "wcsph"
          and r.config.get("density") == "summation" and not r.config.get("fixed_dt")
          and r.config.scene_params["h_over_dx"] == 1.0]
    run_sweep(wd, res, jobs=1)
    rows3 = readings_table(res)[0].set_index("reading")
    assert rows3.loc["default", "runs"] == 4
    assert rows3.loc["default", "wcsph_mean_kgm3"] == rows.loc["default", "wcsph_mean_kgm3"]
    r = CliRunner().invoke(cli, ["table", "readings", "--results", str(res)])
    assert r.exit_code == 0, r.output
    assert (res / "tables" / "readings.md").read_text().count("\n| ") >= 4
    assert CliRunner().invoke(cli, ["figure", "readings", "--results", str(res)]).exit_code == 0
    assert (res / "figures" / "readings.png").stat().st_size > 1000
    r = CliRunner().invoke(cli, ["report", "--results", str(res)])
    assert r.exit_code == 0, r.output
    text = (res / "REPORT.md").read_text()
    assert "## How the verdicts depend on the reading" in text
    assert "no reading becomes a default" in text and "figures/readings.png" in text
    r = CliRunner().invoke(cli, ["table", "readings", "--results", str(tmp_path / "none")])
    assert isinstance(r.exception, LpsphError) and "readings.toml" in str(r.exception)
    r = CliRunner().invoke(cli, ["table", "table1", "--error", "abs", "--results", str(res)])
    assert r.exit_code == 0 and (res / "tables" / "table1_abs.md").is_file()


def _reading_runs(results):
    """Synthetic readings runs (2D): WCSPH at its own step and at the paper's, PCISPH and
    i-LPSPH (the i-LPSPH run with clamp events): wall times chosen so the speed-ups are known."""
    from tests.pipeline.runfiles import write_run

    clean = {"wall_clamps": 0, "wall_penetrations": 0, "clamp_energy_removed": 0.0,
             "steps_stalled": 0, "steps_at_max_iterations": 0}
    write_run(results, "readings", solver="wcsph", alpha=0.5, wall_seconds=600.0,
              step_dt=6e-5, attrs=clean, label="WCSPH")
    write_run(results, "readings", solver="wcsph", alpha=0.5, fixed_dt=True,
              dt=_paper_dt("dam_break_2d"), step_dt=_paper_dt("dam_break_2d"),
              wall_seconds=1200.0, attrs=clean, label="WCSPH [fixed_dt=True dt=paper]")
    write_run(results, "readings", solver="pcisph", dt=1e-3, iterations=3.4, wall_seconds=60.0,
              error_max=0.01, attrs=clean, label="PCISPH")
    write_run(results, "readings", solver="ilpsph", lmax="0", dt=1e-3, iterations=1.7,
              wall_seconds=40.0, error_max=0.0095, attrs={**clean, "wall_clamps": 5},
              label="i-LPSPH lmax=0")


def test_wcsph_at_the_papers_step_is_a_reading(tmp_path):
    """WCSPH held at the paper's Table 2 dt is the reading wcsph_dt=paper: its Table 2 takes
    the speed-ups against that run (twice the wall time here: twice the speed-ups), the
    other rows are shared with the default reading."""
    from lpsph.pipeline.readings import dt_reading, readings_table, study
    from lpsph.pipeline.tables import collect

    _reading_runs(tmp_path)
    labels = {str(r.attrs["label"]): r for r in collect(tmp_path, "readings")}
    assert dt_reading(labels["WCSPH"]) == "auto"
    assert dt_reading(labels["WCSPH [fixed_dt=True dt=paper]"]) == "paper"
    assert dt_reading(labels["PCISPH"]) == "0.001"
    st = study(tmp_path)
    by = {rd.label: rd for rd in st}
    assert set(by) == {"default", "default, error=abs", "wcsph_dt=paper"}
    assert len(by["wcsph_dt=paper"].runs) == len(by["default"].runs) == 3
    rows = readings_table(tmp_path)[0].set_index("reading")
    assert rows.loc["default", "speedup_pcisph_2d"] == pytest.approx(10.0)
    assert rows.loc["wcsph_dt=paper", "speedup_pcisph_2d"] == pytest.approx(20.0)
    assert rows.loc["wcsph_dt=paper", "speedup_ilpsph_2d"] == pytest.approx(30.0)
    assert rows.loc["wcsph_dt=paper", "wcsph_dt_s_2d"] == pytest.approx(_paper_dt("dam_break_2d"))


def test_readings_rows_show_accuracy_and_flags_and_runs_table(tmp_path):
    """Each readings row gives the measured errors beside the iterations, whether they are the
    same accuracy, and how many of its runs a verdict must flag (the i-LPSPH run's clamp
    events mark its iteration verdict with *); the per-run table lists each run once, with
    the readings it counts in and its flags."""
    from click.testing import CliRunner
    from lpsph.cli.main import cli

    _reading_runs(tmp_path)
    r = CliRunner().invoke(cli, ["table", "readings", "--results", str(tmp_path)])
    assert r.exit_code == 0, r.output
    import pandas as pd

    rows = pd.read_csv(tmp_path / "tables" / "readings.csv", comment="#").set_index("reading")
    d = rows.loc["default"]
    assert d.ilpsph_error_max_peak_pct == pytest.approx(0.95)
    assert d.pcisph_error_max_peak_pct == pytest.approx(1.0)
    assert d.same_accuracy == "yes" and d.runs_flagged == 1 and d.runs_not_recorded == 0
    assert d.claim_iterations.endswith("*") and not d.claim_speedup_3d.endswith("*")
    runs = pd.read_csv(tmp_path / "tables" / "readings_runs.csv", comment="#", dtype={"run_id": str})
    assert len(runs) == 4 and runs.run_id.is_unique
    ilp = runs[runs.label == "i-LPSPH lmax=0"].iloc[0]
    assert ilp["flags"] == "5 clamp events" and ilp.wall_clamps == 5
    assert "default" in ilp.readings and "wcsph_dt=paper" in ilp.readings
    w = runs[runs.label == "WCSPH"].iloc[0]
    assert "wcsph_dt=paper" not in w.readings and w["flags"] == "-"
    assert (tmp_path / "tables" / "readings_runs.md").is_file()


def test_protocols_spec_holds_the_papers_steps():
    """readings_protocols.toml: every Table 1 row held at section 5.1's 5e-4 s, WCSPH with the
    B that the paper's CFL formula gives at that step and the run's h, PCISPH and i-LPSPH
    held at Table 2's 1e-3 s; the quick variant the same at its own h."""
    from pathlib import Path

    from lpsph.inputs.scenes import build_scene
    from lpsph.sweep.spec import load_runs

    root = Path(__file__).resolve().parents[2]
    for quick in (False, True):
        runs = load_runs(root / "experiments/readings_protocols.toml", quick=quick)
        assert all(r.config.params["fixed_dt"] for r in runs)
        by = {}
        for r in runs:
            by.setdefault(r.config.params["solver"], []).append(r.config)
        assert {c.params["dt"] for s in ("wcsph", "lpsph") for c in by[s]} == {5e-4}
        assert {c.params["dt"] for s in ("pcisph", "ilpsph") for c in by[s]} == {1e-3}
        assert len(by["lpsph"]) == 9 and len(by["wcsph"]) == 1
        (w,) = by["wcsph"]
        h = build_scene("dam_break_2d", w.params["resolution"]).h
        c_s = 0.4 * h / (5e-4 * (1.0 + 0.6 * w.params["alpha"]))  # section 5.3's CFL term
        assert w.params["B"] == pytest.approx(1000.0 * c_s ** 2 / 7.0, rel=1e-4)


def test_table1_and_table2_steps_are_readings(tmp_path):
    """Runs held at section 5.1's 5e-4 s (WCSPH and LPSPH) are the reading table1_dt=paper:
    its Table 1 takes them (a row that could not hold the step is diverged with its reason),
    its Table 2 the default runs; PCISPH and i-LPSPH held at 1e-3 s are table2_dt=paper, whose
    Table 1 is the default one."""
    from lpsph.pipeline.readings import study, table1_dt, table2_dt, wcsph_dt
    from lpsph.pipeline.tables import collect
    from tests.pipeline.runfiles import write_run

    _reading_runs(tmp_path)
    write_run(tmp_path, "readings", solver="lpsph", lmax="0", redistance=False, dt=5e-4,
              step_dt=5e-4, error_mean=0.008, label="LPSPH lmax=0")
    e = "readings_protocols"
    write_run(tmp_path, e, solver="wcsph", alpha=0.5, dt=5e-4, fixed_dt=True, B=3527.6,
              step_dt=5e-4, status="diverged", label="WCSPH [table1_dt=paper]",
              attrs={"status_reason": "max density error 0.6 > 0.5"})
    write_run(tmp_path, e, solver="lpsph", lmax="0", redistance=False, dt=5e-4,
              fixed_dt=True, step_dt=5e-4, error_mean=0.005, label="LPSPH lmax=0 [t1]")
    write_run(tmp_path, e, solver="pcisph", dt=1e-3, fixed_dt=True, iterations=3.0,
              wall_seconds=80.0, label="PCISPH [t2]")
    write_run(tmp_path, e, solver="ilpsph", lmax="0", dt=1e-3, fixed_dt=True,
              iterations=1.5, wall_seconds=50.0, label="i-LPSPH [t2]")
    runs = {str(r.attrs["label"]): r for x in ("readings", e) for r in collect(tmp_path, x)}
    assert table1_dt(runs["WCSPH [table1_dt=paper]"]) == "paper"
    assert wcsph_dt(runs["WCSPH [table1_dt=paper]"]) == "auto"  # not Table 2's protocol
    assert table1_dt(runs["LPSPH lmax=0"]) == "default"  # 5e-4 s, but adaptive
    assert table2_dt(runs["PCISPH [t2]"]) == "paper" and table2_dt(runs["PCISPH"]) == "default"
    by = {rd.label: rd for rd in study(tmp_path)}
    assert {"table1_dt=paper", "table2_dt=paper", "wcsph_dt=paper"} <= set(by)
    t1 = by["table1_dt=paper"].t1
    assert t1.status.iloc[0] == "diverged"
    assert "max density error" in t1.reason.iloc[0]
    lp0 = t1[(t1.method == "LPSPH") & (t1.lmax == "0")].iloc[0]
    assert lp0.mean_kgm3 == pytest.approx(5.0)  # the held run, not the adaptive one (8)
    t2 = by["table1_dt=paper"].t2[lambda d: d.case == "dam_break_2d"].set_index("method")
    assert t2.loc["PCISPH", "speedup"] == pytest.approx(10.0)  # the default runs: 600 / 60
    t2b = by["table2_dt=paper"].t2[lambda d: d.case == "dam_break_2d"].set_index("method")
    assert t2b.loc["PCISPH", "speedup"] == pytest.approx(600.0 / 80.0)
    assert t2b.loc["i-LPSPH", "avg_iterations"] == pytest.approx(1.5)
    from lpsph.pipeline.readings import readings_table

    rows = readings_table(tmp_path)[0].set_index("reading")
    w = rows.loc["table1_dt=paper", "wcsph_mean_kgm3"]  # no statistic of the failed run
    assert w == "diverged at t = 0.002 s: max density error 0.6 > 0.5"
    assert rows.loc["table1_dt=paper", "claim_wcsph_above"].startswith("-")  # not measured
    t1b = by["table2_dt=paper"].t1
    assert t1b[(t1b.method == "LPSPH") & (t1b.lmax == "0")].iloc[0].mean_kgm3 == \
        pytest.approx(8.0)


def test_iterations_against_the_gain_and_which_reading_reaches_the_paper(tmp_path):
    """The figure iterations_vs_gain has one point per reading with a complete i-LPSPH run (at
    its kappa/delta) and the paper's 1.70 as a line; the article's paragraph names the
    readings within 10 % of the paper's number and the closest; a failed i-LPSPH run gives
    no point."""
    from lpsph.pipeline import figures
    from lpsph.pipeline.readings import gain_points, reaching_text, readings_table
    from tests.pipeline.runfiles import write_run

    _reading_runs(tmp_path)  # i-LPSPH 1.7 iterations, shared by both readings
    write_run(tmp_path, "readings", solver="ilpsph", lmax="0", dt=1e-3, iterations=9.0,
              particle_radius="h", status="diverged", label="i-LPSPH r=h")
    df = readings_table(tmp_path)[0]
    pts = gain_points(df)
    assert {p["reading"] for p in pts} == {"default", "wcsph_dt=paper"}
    assert all(p["iterations"] == pytest.approx(1.7) and p["paper"] == pytest.approx(1.70)
               for p in pts)
    text = reaching_text(df)
    assert "reached within 10% under `default`, `wcsph_dt=paper`" in text
    assert "the closest is `default` with 1.7" in text and "particle_radius=h" not in text
    fig = figures.iterations_vs_gain(tmp_path)
    labels = [ln.get_label() for ln in fig.axes[0].get_lines()]
    assert "the paper's 1.7 (dam_break_2d)" in labels
    (pt,) = [ln for ln in fig.axes[0].get_lines() if ln.get_label().startswith("i-LPSPH")]
    assert len(pt.get_xdata()) == 2
