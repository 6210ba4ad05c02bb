"""Performance figures (lpsph.pipeline.perf_figures): the Pareto front is the set of
non-dominated runs, and run files of every run of the quick Pareto spec give the figure and
the table with every run."""

import pandas as pd
from click.testing import CliRunner
from lpsph.cli.main import cli

from lpsph.pipeline.perf_figures import pareto_front
from lpsph.sweep.spec import load_runs
from tests.pipeline.runfiles import ROOT, write_run


def test_pareto_front_non_dominated():
    cost = [5.0, 3.0, 4.0, 1.0, 2.0]
    err = [0.01, 0.02, 0.015, 0.05, 0.05]
    f = pareto_front(cost, err)
    # (0.01, 5) (0.015, 4) (0.02, 3) (0.05, 1) are non-dominated; (0.05, 2) is dominated
    assert sorted(f.tolist()) == [0, 1, 2, 3]



def test_pareto_sweep_figure_and_table(tmp_path):
    # a run file for every run of the quick pareto spec (synthetic: chosen wall times and
    # errors, two of them diverged): every run (diverged ones too) is in the table, the
    # figure and the table files are written
    runs = load_runs(ROOT / "experiments" / "pareto.toml", quick=True)
    for k, r in enumerate(runs):
        params = {p: v for p, v in r.config.to_dict()["params"].items() if v is not None}
        eta = params.get("eta", 0.01)
        write_run(tmp_path, "pareto", status="diverged" if k in (5, 20) else "complete",
                  steps=2 if k in (5, 20) else 4, wall_seconds=10.0 + k, quick=True,
                  step_dt=params.get("dt", 1e-3), error_mean=0.1 * eta, error_max=0.8 * eta,
                  iterations=3.0, **params)
    res = CliRunner().invoke(cli, ["figure", "pareto", "--results", str(tmp_path)])
    assert res.exit_code == 0, res.output
    for f in ("figures/pareto.png", "figures/pareto.pdf", "tables/pareto.csv", "tables/pareto.md"):
        assert (tmp_path / f).stat().st_size > 0, f
    df = pd.read_csv(tmp_path / "tables" / "pareto.csv")
    # 3 dt x 2 eta per dt-and-eta solver (pcisph, ilpsph, iisph, dfsph, pbf), 3 dt for lpsph,
    # 2 eta for wcsph
    assert len(df) == 35 and set(df.solver) == {"wcsph", "pcisph", "ilpsph", "lpsph", "iisph",
                                                "dfsph", "pbf"}
    assert (df.status == "diverged").sum() == 2
    assert (df.wall_per_sim_second > 0).all() and df.density_error_max.notna().all()
    assert "cheapest" in (tmp_path / "tables" / "pareto.md").read_text()
