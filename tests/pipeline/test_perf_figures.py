"""Performance figures (lpsph.pipeline.perf_figures): the Pareto front is the set of
non-dominated runs, and the quick Pareto sweep cut to a few steps gives the figure and the
table with every run."""

import subprocess
import sys

import pandas as pd

from lpsph.pipeline.perf_figures import pareto_front


def _lpsph(*args, cwd=None):
    return subprocess.run([sys.executable, "-c", "from lpsph.cli.main import main; main()", *args],
                          capture_output=True, text=True, cwd=cwd)



def test_pareto_front_non_dominated():
    cost = [5.0, 3.0, 4.0, 1.0, 2.0]
    err = [0.01, 0.02, 0.015, 0.05, 0.05]
    f = pareto_front(cost, err)
    # (0.01, 5) (0.015, 4) (0.02, 3) (0.05, 1) are non-dominated; (0.05, 2) is dominated
    assert sorted(f.tolist()) == [0, 1, 2, 3]



def test_pareto_sweep_figure_and_table(tmp_path):
    # the quick pareto spec, cut to a few steps: every run (diverged ones too) is in the
    # table, the figure and the table files are written
    res = str(tmp_path)
    p = _lpsph("sweep", "experiments/pareto.toml", "--quick", "--jobs", "1", "--results", res,
               "--set", "t_end=0.004")
    assert p.returncode == 0, p.stderr
    p = _lpsph("figure", "pareto", "--results", res)
    assert p.returncode == 0, p.stderr
    for f in ("figures/pareto.png", "figures/pareto.pdf", "tables/pareto.csv", "tables/pareto.md"):
        assert (tmp_path / f).stat().st_size > 0, f
    df = pd.read_csv(tmp_path / "tables" / "pareto.csv")
    # 3 dt x 2 eta per dt-and-eta solver (pcisph, ilpsph, iisph, dfsph, pbf), 3 dt for lpsph,
    # 2 eta for wcsph
    assert len(df) == 35 and set(df.solver) == {"wcsph", "pcisph", "ilpsph", "lpsph", "iisph",
                                                "dfsph", "pbf"}
    assert (df.wall_per_sim_second > 0).all() and df.density_error_max.notna().all()
    assert "cheapest" in (tmp_path / "tables" / "pareto.md").read_text()

