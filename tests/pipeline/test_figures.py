"""The figures (lpsph.pipeline.figures): fig5 and fig5_2d from a tiny sweep through the CLI
(a foreign file skipped with a warning naming it), the frame figures fig2, fig3, fig7, fig8,
fig9 from particle snapshots (tiny sweeps of the real specs into every figure file and
animation), diverged runs labelled, and the missing-run and missing-snapshot errors."""

import json

import netCDF4
import pytest
from click.testing import CliRunner
from lpsph.cli.main import cli, main

from lpsph import LpsphError
from lpsph.inputs import registry
from lpsph.pipeline import figures
from lpsph.pipeline.figures import fig2
from lpsph.run.snapshots import snapshot_path
from lpsph.sweep.runner import run_path
from lpsph.sweep.spec import load_runs
from tests.pipeline.runfiles import ROOT, TINY_SETS, every_frame_sweep, frame_sweep


@pytest.fixture
def swept(tiny_swept_copy):
    """The session's tiny sweep of the experiment fig5_2d (2 runs), copied: the figures and a
    foreign file go into it."""
    return tiny_swept_copy


def test_iterations_figure_and_foreign_file(swept):
    _, results, _ = swept
    (results / "runs" / "fig5_2d" / "junk.nc").write_bytes(b"not a netcdf file")
    r = CliRunner().invoke(cli, ["figure", "fig5_2d", "--results", str(results)])
    assert r.exit_code == 0, r.output
    assert "junk.nc" in r.output  # the warning names the file
    assert (results / "figures" / "fig5_2d.png").stat().st_size > 0
    assert (results / "figures" / "fig5_2d.pdf").exists()
    r = CliRunner().invoke(cli, ["figure", "fig2", "--results", str(results)])
    assert r.exit_code != 0 and "no runs of experiment fig2" in str(r.exception)
    (results / "runs" / "fig5_2d" / "junk.nc").unlink()


@pytest.fixture(scope="module")
def frames_results(tmp_path_factory):
    """Every frame figure's quick spec swept at a tiny resolution and time, through the CLI."""
    return every_frame_sweep(tmp_path_factory)


@pytest.mark.parametrize("name", list(TINY_SETS))
def test_frame_figure_files(frames_results, name):
    runs = load_runs(ROOT / "experiments" / f"{name}.toml", quick=True,
                     sets=dict(s.split("=") for s in TINY_SETS[name]))
    for rs in runs:
        snap = snapshot_path(run_path(frames_results, rs))
        assert snap.exists(), snap
        with netCDF4.Dataset(snap) as ds:
            assert ds.dimensions["frame"].size >= 2 and json.loads(ds.frames) == list(rs.frames)
    r = CliRunner().invoke(cli, ["figure", name, "--results", str(frames_results)])
    assert r.exit_code == 0, r.output
    d = frames_results / "figures"
    png, pdf = d / f"{name}.png", d / f"{name}.pdf"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and pdf.read_bytes()[:5] == b"%PDF-"
    if name in ("fig8", "fig9"):
        anim = [p for p in (d / f"{name}.gif", d / f"{name}.mp4") if p.exists()]
        assert len(anim) == 1 and anim[0].stat().st_size > 1000, anim
        if anim[0].suffix == ".gif":
            from PIL import Image

            with Image.open(anim[0]) as im:
                assert im.format == "GIF" and im.n_frames >= 2
    else:
        assert not (d / f"{name}.gif").exists()



def test_missing_snapshots_and_runs_give_one_line_errors(tmp_path, capsys):
    results = tmp_path / "res"
    with pytest.raises(SystemExit) as e:
        main(["figure", "fig7", "--results", str(results)])
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.count("\n") == 1
    assert "no runs of experiment fig7" in err and "lpsph sweep experiments/fig7.toml" in err
    frame_sweep(results, "fig2")
    for f in (results / "runs" / "fig2").glob("*.snapshots.nc"):
        f.unlink()
    with pytest.raises(SystemExit) as e:
        main(["figure", "fig2", "--results", str(results)])
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.count("\n") == 1 and err.startswith("Error: fig2:")
    assert "no particle snapshots" in err and "snapshot_every" in err



def test_diverged_run_is_drawn_and_labelled(tmp_path):
    results = tmp_path / "res"
    out = frame_sweep(results, "fig2", ["max_density_error=1e-9"])  # every run diverges at once
    assert "diverged" in out and "complete" not in out
    f = fig2(results)
    texts = [t.get_text() for ax in f.axes for t in ax.texts]
    # every run is a row; its first frame after the divergence names the time
    n_runs = len(list((results / "runs" / "fig2").glob("*.snapshots.nc")))
    assert n_runs == 4
    assert sum(t.startswith("diverged at t = ") for t in texts) >= n_runs
    titles = [ax.get_ylabel() for ax in f.axes]
    assert {"WCSPH", "LPSPH global domain", "LPSPH local domain"} <= set(titles)


def test_fig5_is_the_papers_scene():
    """Fig. 5 as in the paper's section 5.2: the 3D water drop at Table 2's resolution, 4 s,
    PCISPH against i-LPSPH at lmax 0, eta = 1 %, no minimum iteration count; its quick variant
    is the same comparison on a coarse drop; the 2D dam break is fig5_2d."""
    for quick in (False, True):
        runs = load_runs(ROOT / "experiments" / "fig5.toml", quick=quick)
        assert sorted(r.config.get("solver") for r in runs) == ["ilpsph", "pcisph"]
        assert all(r.config.scene == "water_drop_3d" and r.config.get("eta") == 0.01
                   and r.config.get("min_iterations") == 1 and r.config.get("dt") == 1e-3
                   for r in runs)
        assert [r.config.get("lmax") for r in runs if r.config.get("solver") == "ilpsph"] == ["0"]
        t_end = {r.config.get("t_end") for r in runs}
        res = {r.config.get("resolution") for r in runs}
        assert (t_end, res) == (({4.0}, {"113k"}) if not quick else ({0.5}, {"0.25"}))
    two = load_runs(ROOT / "experiments" / "fig5_2d.toml")
    assert {r.config.scene for r in two} == {"dam_break_2d"}
    assert sorted(r.config.get("solver") for r in two) == sorted(registry.names(iterative=True))
    makefile = (ROOT / "Makefile").read_text()
    for var in ("QUICK_SPECS", "PAPER_SPECS", "FIGS"):
        line = next(ln for ln in makefile.splitlines() if ln.startswith(f"{var} :="))
        assert " fig5 " in line and " fig5_2d " in line, line


def test_fig5_leaves_out_runs_of_another_scene(tmp_path):
    """A results folder from before fig5 became the water drop holds 2D runs under runs/fig5:
    the figure draws only the water drop's, with a warning naming what it left out, and the
    iterations beside the measured max density error of the same runs."""
    from tests.pipeline.runfiles import write_run

    write_run(tmp_path, "fig5", solver="pcisph", dt=1e-3, iterations=3.0)
    logged = []
    with pytest.raises(LpsphError, match="no runs of experiment fig5"):
        figures.fig5(tmp_path, logged.append)
    assert any("leaving out 1 run(s) of dam_break_2d" in m for m in logged)
    for solver, its in (("pcisph", 2.5), ("ilpsph", 1.5)):
        write_run(tmp_path, "fig5", "water_drop_3d", solver=solver, lmax="0", dt=1e-3,
                  iterations=its, resolution="0.2", error_max=0.0098)
    fig = figures.fig5(tmp_path, logged.append)
    top, bottom = fig.axes[:2]
    labels = [t.get_text() for t in top.get_legend().get_texts()]
    assert labels == ["i-LPSPH (mean 1.50)", "PCISPH (mean 2.50)"]
    low = [t.get_text() for t in bottom.get_legend().get_texts()]
    assert any("largest 0.98 %" in t for t in low) and any("eta = 1 %" in t for t in low)
    assert len(top.get_lines()) == 2


def test_fig4_draws_a_diverged_run_dashed_and_off_the_axis_range(tmp_path):
    """A run that diverged is drawn dashed up to where it stopped, labelled with its status
    and time, and left out of the y-range (its blow-up would flatten every other curve); the
    iterations figure gives it no mean."""
    from lpsph.pipeline import figures
    from tests.pipeline.runfiles import write_run

    write_run(tmp_path, "table1", solver="wcsph", alpha=0.5, steps=8, error_mean=0.02,
              label="WCSPH")
    write_run(tmp_path, "table1", solver="lpsph", lmax="0", steps=4, status="diverged",
              error_mean=[0.01, 0.02, 0.4, 3.0], label="LPSPH lmax=0")
    fig = figures.fig4(tmp_path)
    ax = fig.axes[0]
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    (bad,) = [ln for lab, ln in lines.items() if "diverged at t = " in lab]
    assert bad.get_linestyle() == "--" and len(bad.get_xdata()) == 4
    assert ax.get_ylim()[1] < 1000.0 * 0.4  # the complete run's 20 kg/m^3 sets the range
    assert ax.get_ylim()[1] >= 20.0
    write_run(tmp_path, "fig5_2d", solver="pcisph", dt=1e-3, iterations=3.0, label="P")
    write_run(tmp_path, "fig5_2d", solver="ilpsph", lmax="0", dt=1e-3, iterations=40.0,
              status="diverged", label="I")
    fig5 = figures.fig5_2d(tmp_path)
    labels = [ln.get_label() for ln in fig5.axes[0].get_lines()]
    assert any("diverged at t = " in lab for lab in labels)
    assert not any("mean 40" in lab for lab in labels)
    assert fig5.axes[0].get_ylim()[1] < 40.0
