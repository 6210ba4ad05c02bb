"""results/REPORT.md (lpsph.pipeline.report): the machine, every figure or why it is missing,
the tables with what each run rests on, the Pareto named as the like-for-like comparison next
to Table 2, and the claims table with the runs each verdict rests on and their flags."""

import pytest
from click.testing import CliRunner
from lpsph.cli.main import cli

from tests.pipeline.runfiles import every_frame_sweep, write_run


@pytest.fixture
def swept(tiny_swept_copy):
    """The session's tiny sweep (2 runs, experiment fig5_2d), copied: the report goes into it."""
    return tiny_swept_copy


def test_report_from_a_sweep(swept):
    _, results, _ = swept
    r = CliRunner().invoke(cli, ["report", "--results", str(results)])
    assert r.exit_code == 0, r.output
    text = (results / "REPORT.md").read_text()
    assert "cpu count" in text and "not measured" in text and "fig5_2d.png" in text


@pytest.fixture(scope="module")
def frames_results(tmp_path_factory):
    return every_frame_sweep(tmp_path_factory)


def test_report_lists_every_figure(frames_results):
    r = CliRunner().invoke(cli, ["report", "--results", str(frames_results)])
    assert r.exit_code == 0, r.output
    text = (frames_results / "REPORT.md").read_text()
    for name in ("fig2", "fig3", "fig7", "fig8", "fig9"):
        assert f"figures/{name}.png" in text, name
    assert "figures/fig8.gif" in text or "figures/fig8.mp4" in text
    assert "## fig4" in text and "not produced" in text  # fig4-6 have no runs here


def _table2_runs(results, pcisph_attrs, ilpsph_attrs, ilpsph_peak=0.0101):
    """Complete Table 2 2D runs (WCSPH, PCISPH, i-LPSPH) with chosen attributes: i-LPSPH needs
    half PCISPH's iterations."""
    write_run(results, "table2", solver="wcsph", alpha=0.5, wall_seconds=600.0,
              step_dt=5e-5, attrs={k: 0 for k in ("wall_clamps", "wall_penetrations",
                                             "clamp_energy_removed", "steps_stalled",
                                             "steps_at_max_iterations")})
    write_run(results, "table2", solver="pcisph", dt=1e-3, iterations=3.4, wall_seconds=60.0,
              error_max=0.01, attrs=pcisph_attrs)
    write_run(results, "table2", solver="ilpsph", lmax="0", dt=1e-3, iterations=1.7,
              wall_seconds=40.0, error_max=[0.009, 0.009, 0.009, ilpsph_peak],
              attrs=ilpsph_attrs)


CLEAN = {"wall_clamps": 0, "wall_penetrations": 0, "clamp_energy_removed": 0.0,
         "steps_stalled": 0, "steps_at_max_iterations": 0}


def _claim_line(text, start):
    return next(ln for ln in text.splitlines() if ln.startswith(f"| {start}"))


def test_claims_name_their_runs_and_flag_clamped_or_stalled_ones(tmp_path):
    """The iteration claim rests on the PCISPH and i-LPSPH runs: with a clean PCISPH and an
    i-LPSPH run with clamp events and stalled steps, the claims table names both and flags the
    i-LPSPH one; its numbers say whether the two reached the same measured accuracy."""
    _table2_runs(tmp_path, CLEAN, {**CLEAN, "wall_clamps": 12, "steps_stalled": 5})
    r = CliRunner().invoke(cli, ["report", "--results", str(tmp_path)])
    assert r.exit_code == 0, r.output
    text = (tmp_path / "REPORT.md").read_text()
    assert "| claim | verdict | our numbers | rests on |" in text
    line = _claim_line(text, "i-LPSPH needs about half the iterations of PCISPH (2D")
    assert "**reproduced**" in line
    assert "flagged: i-LPSPH (dam_break_2d): 12 clamp events, 5 stalled steps" in line
    assert "PCISPH (dam_break_2d) [" in line and "the same measured accuracy" in line
    speed = _claim_line(text, "Table 2 (dam_break_2d): speed-up")
    assert "WCSPH (dam_break_2d) [" in speed and "flagged" in speed
    assert "mean dt of 5e-05 s against the paper's" in speed
    # Table 2 in the report carries the columns and, next to it, the Pareto note
    t2 = text[text.index("## table2"):text.index("## fig2")]
    assert "wall_clamps" in t2 and "steps_stalled" in t2 and "error_max_peak_pct" in t2
    assert "like-for-like comparison is run time against measured error" in t2


def test_claim_says_when_the_accuracies_differ(tmp_path):
    """An i-LPSPH run whose largest per-step max error is 3.5 times PCISPH's has not reached
    the same measured accuracy, and the iteration claim says so (its verdict still follows
    the iteration criterion)."""
    _table2_runs(tmp_path, CLEAN, CLEAN, ilpsph_peak=0.035)
    CliRunner().invoke(cli, ["report", "--results", str(tmp_path)])
    line = _claim_line((tmp_path / "REPORT.md").read_text(),
                       "i-LPSPH needs about half the iterations of PCISPH (2D")
    assert "NOT the same measured accuracy" in line and "3.5" in line
    assert "no clamp events, stalled steps or steps at max_iterations" in line


def test_runs_that_predate_the_counts_are_named(tmp_path):
    """Run files written before clamp events were recorded: the verdict says that its runs do
    not record them (once, with how many runs), and never calls them clean."""
    _table2_runs(tmp_path, {}, {})
    CliRunner().invoke(cli, ["report", "--results", str(tmp_path)])
    line = _claim_line((tmp_path / "REPORT.md").read_text(),
                       "i-LPSPH needs about half the iterations of PCISPH (2D")
    assert "not recorded: clamp events (2 of 2 runs)" in line
    assert "no clamp events" not in line
