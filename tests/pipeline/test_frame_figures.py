"""Frame figures fig2, fig3, fig7, fig8, fig9 from particle snapshots: the spec's [output]
table (validation, run ids), tiny sweeps of the real specs through the CLI into every
figure file and animation, diverged runs labelled, and the missing-snapshot error."""

import hashlib
import json
import textwrap
from pathlib import Path

import netCDF4
import pytest
from click.testing import CliRunner
from conftest import assert_one_line_spec_error
from lpsph.cli.main import cli, main

from lpsph import LpsphError
from lpsph.pipeline.figures import fig2
from lpsph.pipeline.runner import run_path, run_sweep
from lpsph.pipeline.spec import load_runs
from lpsph.run.snapshots import snapshot_path

ROOT = Path(__file__).resolve().parents[2]
TINY = 'resolution = "0.3"\nt_end = 0.003\n'
# tiny resolution and time for every frame figure's quick spec (--set)
TINY_SETS = {
    "fig2": ["resolution=0.2", "t_end=0.01", "snapshot_every=0.005"],
    "fig3": ["resolution=0.2", "t_end=0.01", "snapshot_every=0.005"],
    "fig7": ["resolution=0.15", "t_end=0.003", "snapshot_every=0.001"],
    "fig8": ["resolution=0.15", "t_end=0.003", "snapshot_every=0.001"],
    "fig9": ["resolution=0.15", "t_end=0.003", "snapshot_every=0.001"],
}


def spec_text(body="", fixed=TINY, name="tiny"):
    return (f'schema_version = 1\nname = "{name}"\nscene = "dam_break_2d"\n[fixed]\n{fixed}'
            f"\n{textwrap.dedent(body)}")


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize("body, words", [
    ("[output]\nsnapshot = 0.1\n", ["snapshot", "[output]", "snapshot_every, frames"]),
    ("[output]\nsnapshot_every = -0.1\n", ["output.snapshot_every", "positive number of seconds"]),
    ("[output]\nsnapshot_every = \"often\"\n", ["output.snapshot_every", "'often'"]),
    ("[output]\nsnapshot_every = true\n", ["output.snapshot_every", "positive"]),
    ("[output]\nsnapshot_every = 0.1\nframes = [0.1, -1]\n", ["output.frames", "non-negative"]),
    ("[output]\nframes = [0.1]\n", ["output.frames needs output.snapshot_every"]),
    ("output = 3\n", ["output must be a table"]),
    ("[quick.output]\nevery = 1\n", ["every", "[quick.output]"]),
])
def test_bad_output_tables(tmp_path, body, words):
    if body.startswith("output ="):  # a top-level key must precede the tables
        text = spec_text(fixed=TINY).replace("[fixed]", body + "[fixed]")
    else:
        text = spec_text(body)
    p = write(tmp_path, text)
    assert_one_line_spec_error(p, words)


def test_set_snapshot_every_is_validated(tmp_path):
    p = write(tmp_path, spec_text())
    with pytest.raises(LpsphError, match="--set snapshot_every must be a positive"):
        load_runs(p, sets={"snapshot_every": "0"})
    assert load_runs(p, sets={"snapshot_every": "0.01"})[0].snapshot_every == 0.01


def test_run_ids_without_output_unchanged_and_with_it_new(tmp_path):
    plain = load_runs(write(tmp_path, spec_text(), "a.toml"))[0]
    # the id of a spec without [output] is the hash of the resolved config alone: every
    # parameter, defaults included
    d = plain.config.to_dict()
    text = json.dumps(d, sort_keys=True, separators=(",", ":"), default=str)
    assert plain.run_id == hashlib.sha256(text.encode()).hexdigest()[:12]
    assert plain.snapshot_every is None and "frames" not in plain.attrs()
    snap = load_runs(write(tmp_path, spec_text("[output]\nsnapshot_every = 0.001\n"), "b.toml"))[0]
    assert snap.run_id != plain.run_id and snap.snapshot_every == 0.001
    other = load_runs(write(tmp_path, spec_text("[output]\nsnapshot_every = 0.002\n"), "c.toml"))[0]
    assert other.run_id not in (plain.run_id, snap.run_id)
    framed = load_runs(write(tmp_path, spec_text(
        "[output]\nsnapshot_every = 0.001\nframes = [0.0, 0.002]\n"), "d.toml"))[0]
    assert framed.run_id == snap.run_id  # frames choose what is drawn, not what is run
    assert json.loads(framed.attrs()["frames"]) == [0.0, 0.002]
    quick = load_runs(write(tmp_path, spec_text(
        "[output]\nsnapshot_every = 0.001\n[quick]\nt_end = 0.002\n[quick.output]\n"
        "snapshot_every = 0.0005\nframes = [0.001]\n"), "e.toml"), quick=True)[0]
    assert quick.snapshot_every == 0.0005 and quick.frames == (0.001,)


def test_real_frame_specs_load():
    for name in TINY_SETS:
        for quick in (False, True):
            runs = load_runs(ROOT / "experiments" / f"{name}.toml", quick=quick)
            assert runs and all(r.snapshot_every and r.frames for r in runs)
            assert all(r.quick == quick for r in runs)


def _sweep(results, name, extra=()):
    spec = ROOT / "experiments" / f"{name}.toml"
    args = ["sweep", str(spec), "--quick", "--results", str(results)]
    for s in list(TINY_SETS[name]) + list(extra):
        args += ["--set", s]
    r = CliRunner().invoke(cli, args)
    assert r.exit_code == 0, r.output
    return r.output


@pytest.fixture(scope="module")
def frames_results(tmp_path_factory):
    """Every frame figure's quick spec swept at a tiny resolution and time, through the CLI."""
    results = tmp_path_factory.mktemp("frames") / "res"
    for name in TINY_SETS:
        _sweep(results, name)
    return results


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


def test_report_lists_every_figure(frames_results):
    r = CliRunner().invoke(cli, ["report", "--results", str(frames_results)])
    assert r.exit_code == 0, r.output
    text = (frames_results / "REPORT.md").read_text()
    for name in ("fig2", "fig3", "fig7", "fig8", "fig9"):
        assert f"figures/{name}.png" in text, name
    assert "figures/fig8.gif" in text or "figures/fig8.mp4" in text
    assert "## fig4" in text and "not produced" in text  # fig4-6 have no runs here


def test_cache_reruns_when_snapshots_missing_and_refreshes_frames(tmp_path):
    p = write(tmp_path, spec_text("[output]\nsnapshot_every = 0.001\nframes = [0.0]\n"))
    runs = load_runs(p)
    s1 = run_sweep(runs, tmp_path / "res")
    assert not s1["cached"].any()
    nc = run_path(tmp_path / "res", runs[0])
    assert run_sweep(runs, tmp_path / "res")["cached"].all()
    p.write_text(p.read_text().replace("frames = [0.0]", "frames = [0.0, 0.002]"))
    runs2 = load_runs(p)
    assert runs2[0].run_id == runs[0].run_id
    assert run_sweep(runs2, tmp_path / "res")["cached"].all()
    for f in (nc, snapshot_path(nc)):
        with netCDF4.Dataset(f) as ds:
            assert json.loads(ds.frames) == [0.0, 0.002]
    snapshot_path(nc).unlink()
    s3 = run_sweep(runs2, tmp_path / "res")
    assert not s3["cached"].any() and snapshot_path(nc).exists()


def test_missing_snapshots_and_runs_give_one_line_errors(tmp_path, capsys):
    results = tmp_path / "res"
    with pytest.raises(SystemExit) as e:
        main(["figure", "fig7", "--results", str(results)])
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.count("\n") == 1
    assert "no runs of experiment fig7" in err and "lpsph sweep experiments/fig7.toml" in err
    _sweep(results, "fig2")
    for f in (results / "runs" / "fig2").glob("*.snapshots.nc"):
        f.unlink()
    with pytest.raises(SystemExit) as e:
        main(["figure", "fig2", "--results", str(results)])
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.count("\n") == 1 and err.startswith("Error: fig2:")
    assert "no particle snapshots" in err and "snapshot_every" in err


def test_diverged_run_is_drawn_and_labelled(tmp_path):
    results = tmp_path / "res"
    out = _sweep(results, "fig2", ["max_density_error=1e-9"])  # every run diverges at once
    assert "diverged" in out and "complete" not in out
    f = fig2(results)
    texts = [t.get_text() for ax in f.axes for t in ax.texts]
    # every run is a row; its first frame after the divergence names the time
    n_runs = len(list((results / "runs" / "fig2").glob("*.snapshots.nc")))
    assert n_runs == 4
    assert sum(t.startswith("diverged at t = ") for t in texts) >= n_runs
    titles = [ax.get_ylabel() for ax in f.axes]
    assert {"WCSPH", "LPSPH global domain", "LPSPH local domain"} <= set(titles)
