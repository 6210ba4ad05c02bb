"""Bad input: every case gets one line on stderr starting with "Error:", a non-zero exit, no
traceback, and nothing overwritten (the README table "Bad input and what it gets")."""

import numpy as np
import pytest
import xarray as xr
from lpsph.cli.main import main


def run_main(argv, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    cap = capsys.readouterr()
    return e.value.code, cap.err


def one_line(err):
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("Error:") and "Traceback" not in err
    return lines[0]


RUN = ["run", "dam_break_2d", "--t-end", "1e-4"]

CASES = [
    (["run", "no_such_scene"], "unknown scene 'no_such_scene'"),
    (RUN + ["--solver", "sph9"], "Invalid value for '--solver'"),
    (RUN + ["--bogus", "1"], "No such option"),
    (RUN + ["--set", "nope=1"], "unknown parameter 'nope'"),
    (RUN + ["--set", "column_width"], "--set expects KEY=VALUE"),
    (RUN + ["--dt", "0"], "dt must be positive"),
    (RUN + ["--dt", "-1e-3"], "dt must be positive"),
    (RUN + ["--dt", "abc"], "dt must be float"),
    (["run", "dam_break_2d", "--t-end", "0"], "t_end must be positive"),
    (["run", "dam_break_2d", "--t-end", "abc"], "t_end must be float"),
    (["run", "dam_break_2d", "--t-end", "nan"], "t_end must be finite"),
    (RUN + ["--eta", "0"], "eta must be positive"),
    (RUN + ["--eta", "x"], "eta must be float"),
    (RUN + ["--solver", "dfsph", "--eta-divergence", "-0.1"], "eta_divergence must be positive"),
    (RUN + ["--solver", "dfsph", "--eta-divergence", "0"], "eta_divergence must be positive"),
    (RUN + ["--solver", "dfsph", "--eta-divergence", "x"], "eta_divergence must be float"),
    (RUN + ["--eta-divergence", "0.5"], "eta_divergence is an option of dfsph, not of solver wcsph"),
    (RUN + ["--resolution", "-2"], "resolution must be positive"),
    (RUN + ["--resolution", "abc"], "resolution must be a positive number or a named resolution"),
    (RUN + ["--solver", "lpsph", "--lmax", "5q"], "lmax must be 0, h, 2h, 3h, inf or a positive length"),
    (RUN + ["--solver", "lpsph", "--lmax", "-1"], "lmax must be 0, h, 2h, 3h, inf or a positive length"),
    (RUN + ["--solver", "pcisph", "--max-iterations", "0"], "max_iterations must be positive"),
    (RUN + ["--solver", "pcisph", "--min-iterations", "5", "--max-iterations", "2"],
     "min_iterations must not exceed"),
    (RUN + ["--threads", "0"], "Invalid value for '--threads'"),
    (RUN + ["--convergence-at", "x"], "--convergence-at expects times in seconds"),
    (RUN + ["--snapshot-every", "0"], "--snapshot-every must be a positive number"),
    (RUN + ["--checkpoint-every", "-1"], "checkpoint interval must be a positive number"),
    (["sweep", "no_such_spec.toml"], "spec file not found"),
    (["table", "table9"], "Invalid value"),
]


@pytest.mark.parametrize("argv, needle", CASES, ids=[" ".join(c[0][1:])[:40] for c in CASES])
def test_bad_run_input(argv, needle, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, err = run_main(argv, capsys)
    assert code == 2
    assert needle in one_line(err)
    assert not (tmp_path / "runs").exists()  # nothing written, not even the default folder


def test_unwritable_output(tmp_path, capsys):
    (tmp_path / "afile").write_text("keep")
    code, err = run_main(RUN + ["--out", str(tmp_path / "afile" / "x.nc")], capsys)
    assert code == 2 and "is not a directory" in one_line(err)
    code, err = run_main(RUN + ["--out", str(tmp_path)], capsys)
    assert code == 2 and "is a directory" in one_line(err)
    assert (tmp_path / "afile").read_text() == "keep"


def test_existing_output_and_checkpoint_not_overwritten(tmp_path, capsys):
    out = tmp_path / "x.nc"
    out.write_bytes(b"keep")
    code, err = run_main(RUN + ["--out", str(out)], capsys)
    assert code == 2 and "exists; pass --overwrite" in one_line(err)
    assert out.read_bytes() == b"keep"
    ck = tmp_path / "y.checkpoint.npz"
    ck.write_bytes(b"keep")
    code, err = run_main(RUN + ["--out", str(tmp_path / "y.nc"), "--checkpoint-every", "1e-4"], capsys)
    assert code == 2 and "pass --resume" in one_line(err)
    code, err = run_main(RUN + ["--out", str(tmp_path / "y.nc"), "--resume"], capsys)
    assert code == 2 and "is unreadable" in one_line(err)
    assert ck.read_bytes() == b"keep" and not (tmp_path / "y.nc").exists()


def test_bad_spec_through_the_cli(tmp_path, capsys):
    p = tmp_path / "s.toml"
    p.write_text('schema_version = 1\nname = "s"\nscene = "dam_break_2d"\n[fixed]\nt_ned = 0.1\n')
    code, err = run_main(["sweep", str(p), "--results", str(tmp_path / "res")], capsys)
    assert code == 2 and "unknown parameter 't_ned'" in one_line(err)
    p.write_text("schema_version = 1\nname = [")
    code, err = run_main(["sweep", str(p)], capsys)
    assert code == 2 and "invalid TOML" in one_line(err)
    assert not (tmp_path / "res").exists()


def test_corrupt_and_foreign_netcdf_skipped_in_aggregation(tmp_path, capsys):
    from lpsph.inputs.config import resolve
    from lpsph.run.simulate import Outputs, simulate

    d = tmp_path / "res" / "runs" / "table1"
    d.mkdir(parents=True)
    good = d / "good.nc"
    simulate(resolve("dam_break_2d", {"solver": "pcisph", "resolution": "0.3", "t_end": 0.002}),
             Outputs(good, attrs={"experiment": "table1", "quick": 0}))
    (d / "junk.nc").write_bytes(b"not a netcdf file")
    (d / "truncated.nc").write_bytes(good.read_bytes()[:200])
    xr.Dataset({"foo": ("x", np.arange(3.0))}).to_netcdf(d / "foreign.nc")
    xr.Dataset({"density_error_mean": ("x", np.arange(3.0))},
               attrs={"spec": "{oops", "status": "complete"}).to_netcdf(d / "badspec.nc")
    from lpsph.pipeline.tables import collect

    msgs = []
    runs = collect(tmp_path / "res", "table1", log=msgs.append)
    assert [r.path.name for r in runs] == ["good.nc"]
    for name in ("junk.nc", "truncated.nc", "foreign.nc", "badspec.nc"):
        assert sum(name in m and m.startswith("warning: skipping") for m in msgs) == 1, msgs
    try:
        main(["table", "table1", "--results", str(tmp_path / "res")])
    except SystemExit as e:
        assert e.code == 0
    err = capsys.readouterr().err
    assert "Traceback" not in err and "skipping" in err and "foreign.nc" in err
    assert (tmp_path / "res" / "tables" / "table1.md").exists()


def test_a_choice_named_none_or_auto_is_that_choice():
    """'none' and 'auto' mean 'no value' for most parameters, but where they are one of the
    parameter's choices (lp_walls none, wall_collision none, wall_pressure auto) they are
    that choice: `--lp-walls none` used to fail with 'needs a value'."""
    from lpsph.inputs.registry import param_index

    P = param_index()

    assert P["lp_walls"].parse("none") == "none"
    assert P["wall_collision"].parse("none") == "none"
    assert P["wall_pressure"].parse("auto") == "auto"
    assert P["B"].parse("auto") is None  # optional, no such choice: no value


# bad input that used to pass in silence or end in an internal error: one line, exit 2
SILENT = [
    (RUN + ["--out", "a" * 300 + ".nc"], "bytes long"),
    (RUN + ["--resolution", "1e6"], "too many particles"),
    (RUN + ["--resolution", "1e-6"], "too few fluid particles"),
    (RUN + ["--set", "tank_width=0.1"], "tank_width 0.1 m is less than the column's"),
    (["run", "dam_break_2d", "--t-end", "0.02", "--set", "t_end=0.01"],
     "two values for t_end: --t-end 0.02 and --set t_end=0.01"),
    (RUN + ["--dt", "1e-3", "--set", "dt=2e-3"], "two values for dt"),
    (RUN + ["--fixed-dt", "--dt", "1e-4", "--cfl-velocity", "0.2"],
     "cfl_velocity has no effect with fixed_dt"),
    (RUN + ["--convergence-at", "0,1"], "--convergence-at 1 is past t_end"),
    (RUN + ["--min-dt-fraction", "2"], "min_dt_fraction must be below 1"),
    (RUN + ["--solver", "dfsph", "--dfsph-relaxation", "5"], "dfsph_relaxation must be at most 1"),
    (RUN + ["--probe-pressure", "5,5"], "outside the scene's domain"),
    (RUN + ["--probe-height", "-3"], "outside the scene's domain"),
    (["report", "--results", "doesnotexist"], "results folder doesnotexist not found"),
]


@pytest.mark.parametrize("argv, needle", SILENT, ids=[" ".join(c[0][1:])[:40] for c in SILENT])
def test_silently_accepted_input_is_refused(argv, needle, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, err = run_main(argv, capsys)
    assert code == 2
    assert needle in one_line(err)
    assert list(tmp_path.iterdir()) == []  # nothing written, not even a folder


def test_a_run_estimated_to_take_over_a_day_says_so_first(capsys, tmp_path, monkeypatch):
    import lpsph.run.simulate as sim

    calls = []
    monkeypatch.setattr(sim, "simulate", lambda *a, **k: calls.append(1) or sim.RunResult(
        "complete", "", 0, 0.0, 0.0, None))
    main(["run", "dam_break_2d", "--t-end", "1e300", "--out", str(tmp_path / "x.nc")])
    err = capsys.readouterr().err
    assert err.splitlines()[0].startswith("warning: this run is estimated to take at least")
    assert "days" in err.splitlines()[0] and calls == [1]
    main(["run", "dam_break_2d", "--t-end", "0.1", "--out", str(tmp_path / "y.nc")])
    assert "warning" not in capsys.readouterr().err


def test_convergence_at_that_records_nothing_is_a_warning(capsys, tmp_path):
    main(["run", "dam_break_2d", "--resolution", "0.25", "--t-end", "0.002", "--solver",
          "wcsph", "--convergence-at", "0.001", "--out", str(tmp_path / "x.nc")])
    err = capsys.readouterr().err
    assert "warning: --convergence-at 0.001 recorded nothing" in err
    assert "records no per-iteration density errors" in err


@pytest.mark.parametrize("edit", ["missing", "shape"])
def test_a_hand_edited_checkpoint_is_one_line(edit, capsys, tmp_path):
    """A checkpoint with a key missing or an array of the wrong shape: one line, exit 2, the
    checkpoint and the snapshot file kept as they were, no temporary file."""
    from lpsph.inputs.config import resolve
    from lpsph.run.loop import Stop
    from lpsph.run.simulate import Outputs, simulate

    out = tmp_path / "r.nc"
    cfg = resolve("dam_break_2d", {"resolution": "0.25", "t_end": 0.01})
    simulate(cfg, Outputs(out, checkpoint_every=1e-4, snapshot_every=1e-3), stop=Stop(steps=3))
    ck = tmp_path / "r.checkpoint.npz"
    with np.load(ck) as z:
        arrays = {k: z[k] for k in z.files}
    if edit == "missing":
        del arrays["state/rho"]
    else:
        arrays["state/x"] = arrays["state/x"][:-5, :2]
    np.savez(ck, **arrays)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    code, err = run_main(["run", "dam_break_2d", "--resolution", "0.25", "--t-end", "0.01",
                          "--out", str(out), "--resume", "--snapshot-every", "1e-3"], capsys)
    assert code == 2
    line = one_line(err)
    assert "checkpoint" in line and ("lacks state/rho" in line if edit == "missing"
                                     else "state/x has shape" in line)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
