"""Checkpoint and resume: a resumed run equals an uninterrupted one bit for bit; the
checkpoint refuses a different spec; an interrupted sweep reruns only the missing runs; a
temporary (killed) file is never taken for a result."""

import json

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner
from lpsph.cli.main import cli

from lpsph import LpsphError
from lpsph.inputs.config import resolve
from lpsph.run.checkpoint import checkpoint_path
from lpsph.run.loop import Stop
from lpsph.run.simulate import Outputs, simulate

# wall-clock fields: the only ones allowed to differ between a resumed and an uninterrupted run
WALL_VARS = {"wall_time"}
WALL_ATTRS = {"wall_seconds", "compile_seconds", "warmup_seconds", "phase_seconds"}

CASES = {
    "wcsph": {"cfl": 3.0, "cfl_force": 0.02},  # force-limited dt: depends on the saved |a|max
    "pcisph": {"min_iterations": 2, "probe_pressure": "0.05,0.02"},  # probe series resume too
    "lpsph": {"lmax": "2h", "redistance_every": 3},
    "ilpsph": {"lmax": "h", "redistance_every": 4},
    "iisph": {"cfl_force": 0.05},  # warm start from the checkpointed pressure, force-limited dt
    "dfsph": {"eta_divergence": 0.05},  # the divergence solve's warm start is persistent
}


def cfg_for(solver, **extra):
    return resolve("dam_break_2d", {"solver": solver, "resolution": "0.3", "t_end": 0.01,
                                    **CASES[solver], **extra})


def assert_same_run(a: xr.Dataset, b: xr.Dataset):
    assert set(a.data_vars) == set(b.data_vars)
    assert a.sizes == b.sizes
    for v in list(a.data_vars) + list(a.coords):
        if v in WALL_VARS:
            continue
        np.testing.assert_array_equal(a[v].values, b[v].values, err_msg=v)
    ka = {k: v for k, v in a.attrs.items() if k not in WALL_ATTRS}
    kb = {k: v for k, v in b.attrs.items() if k not in WALL_ATTRS}
    assert ka == kb


@pytest.mark.parametrize("solver", list(CASES))
def test_resumed_run_equals_uninterrupted(tmp_path, solver):
    cfg = cfg_for(solver)
    conv = (0.002, 0.008)
    a = simulate(cfg, tmp_path / "a.nc", threads=1, convergence_at=conv)
    assert a.status == "complete" and a.steps >= 6
    stop = int(0.8 * a.steps)
    b_out = tmp_path / "b.nc"
    b1 = simulate(cfg, Outputs(b_out, checkpoint_every=0.01 / 3), threads=1, convergence_at=conv,
                  stop=Stop(steps=stop))
    assert b1.status == "interrupted" and b1.steps == stop
    ck = checkpoint_path(b_out)
    assert ck.exists()
    with np.load(ck) as z:
        meta = json.loads(str(z["meta"]))
    assert 0 < meta["step"] < stop  # the resumed run repeats some steps
    if solver in ("lpsph", "ilpsph"):  # the redistancing counter travels with the state
        assert meta["solver"]["_steps"] == meta["step"]
    if solver == "pcisph":
        assert meta["solver"]["delta"] > 0
    if solver == "dfsph":
        with np.load(ck) as z:
            assert z["persistent/dfsph_pv_dt"].max() > 0
            assert z["series/iterations_divergence"].min() >= 1
    b2 = simulate(cfg, Outputs(b_out, resume=True), threads=1, convergence_at=conv)
    assert b2.status == "complete" and b2.steps == a.steps
    assert not ck.exists()  # a finished run needs no checkpoint
    with xr.open_dataset(tmp_path / "a.nc") as da, xr.open_dataset(b_out) as db:
        assert ("convergence_max" in da) == (solver != "wcsph")
        assert_same_run(da, db)


def test_resume_refuses_a_different_spec(tmp_path):
    out = tmp_path / "r.nc"
    simulate(cfg_for("pcisph"), Outputs(out, checkpoint_every=0.003), stop=Stop(steps=5))
    with pytest.raises(LpsphError, match="different spec") as e:
        simulate(cfg_for("pcisph", eta=0.02), Outputs(out, resume=True))
    assert "\n" not in str(e.value) and "eta" in str(e.value)
    # through the CLI: one line, exit 2, the output and the checkpoint untouched
    before = (out.read_bytes(), checkpoint_path(out).read_bytes())
    r = CliRunner().invoke(cli, ["run", "dam_break_2d", "--solver", "pcisph", "--resolution", "0.3",
                                 "--t-end", "0.01", "--min-iterations", "2", "--eta", "0.03",
                                 "--out", str(out), "--resume"], catch_exceptions=True)
    assert r.exit_code != 0 and "different spec" in str(r.exception)
    assert (out.read_bytes(), checkpoint_path(out).read_bytes()) == before


def test_cli_resume(tmp_path):
    out = tmp_path / "c.nc"
    args = ["run", "dam_break_2d", "--solver", "ilpsph", "--resolution", "0.3", "--t-end", "0.01",
            "--lmax", "h", "--redistance-every", "4", "--out", str(out)]
    r = CliRunner().invoke(cli, args + ["--resume"])
    assert r.exit_code != 0 and "no checkpoint" in str(r.exception)
    simulate(cfg_for("ilpsph"), Outputs(out, checkpoint_every=0.004), stop=Stop(steps=7))
    r = CliRunner().invoke(cli, args + ["--checkpoint-every", "0.004"])
    assert r.exit_code != 0 and "exists" in str(r.exception)  # neither file overwritten
    r = CliRunner().invoke(cli, args + ["--resume"])
    assert r.exit_code == 0, r.output
    with xr.open_dataset(out) as ds:
        assert ds.attrs["status"] == "complete" and ds.sizes["step"] == 10
    assert not checkpoint_path(out).exists()


TINY_SPEC = """schema_version = 1
name = "tiny"
scene = "dam_break_2d"
[sweep]
solver = ["wcsph", "pcisph", "ilpsph"]
[fixed]
resolution = "0.3"
t_end = 0.003
dt = 1e-3
"""


def test_interrupted_sweep_reruns_only_missing_runs(tmp_path, monkeypatch):
    import lpsph.run.simulate
    from lpsph.pipeline.tables import collect
    from lpsph.sweep.runner import run_path, run_sweep
    from lpsph.sweep.spec import load_runs

    spec = tmp_path / "tiny.toml"
    spec.write_text(TINY_SPEC)
    runs = load_runs(spec)
    res = tmp_path / "res"
    real = lpsph.run.simulate.simulate

    def second_interrupted(cfg, out, **kw):  # run 2 is interrupted (as by SIGTERM) after 1 step
        if cfg.get("solver") == "pcisph":
            kw["stop"] = Stop(steps=1)
        return real(cfg, out, **kw)

    monkeypatch.setattr(lpsph.run.simulate, "simulate", second_interrupted)
    s1 = run_sweep(runs, res)
    assert list(s1["status"]) == ["complete", "interrupted"]  # the sweep stopped there
    monkeypatch.setattr(lpsph.run.simulate, "simulate", real)
    files = [run_path(res, r) for r in runs]
    assert not files[2].exists()
    # a kill -9 while run 3 was being written would leave only its temporary name behind
    files[2].with_name(files[2].name + ".tmp").write_bytes(files[0].read_bytes()[:300])
    assert len(collect(res, "tiny")) == 2  # the temporary file is not a result
    mtime0 = files[0].stat().st_mtime_ns
    s2 = run_sweep(runs, res)
    assert list(s2["cached"]) == [True, False, False]
    assert list(s2["status"]) == ["complete"] * 3
    assert files[0].stat().st_mtime_ns == mtime0
    assert len(collect(res, "tiny")) == 3


def test_killed_write_leaves_only_a_temporary_name(tmp_path, monkeypatch):
    """A write that dies half way (kill -9) leaves <out>.tmp, never <out>."""
    import lpsph.run.recorder

    def die(self, path, **kw):
        open(path, "wb").write(b"CDF\x01 half a file")
        raise SystemExit(137)

    monkeypatch.setattr(xr.Dataset, "to_netcdf", die)
    out = tmp_path / "k.nc"
    with pytest.raises(SystemExit):
        simulate(cfg_for("pcisph"), Outputs(out, checkpoint_every=0.003))
    assert not out.exists() and out.with_name("k.nc.tmp").exists()
    assert lpsph.run.recorder.check_writable(out, False) is None  # the next run may write it


def test_resumed_run_continues_its_snapshot_file(tmp_path):
    """A run with snapshots, interrupted and resumed, has the same frames as one that ran
    through (the frames after the checkpoint and the interrupted run's last state are
    written over)."""
    cfg = cfg_for("pcisph")
    a = simulate(cfg, Outputs(tmp_path / "a.nc", snapshot_every=0.002), threads=1)
    stop = int(0.8 * a.steps)
    b_out = tmp_path / "b.nc"
    b1 = simulate(cfg, Outputs(b_out, snapshot_every=0.002, checkpoint_every=0.003), threads=1,
                  stop=Stop(steps=stop))
    assert b1.status == "interrupted"
    with xr.open_dataset(tmp_path / "b.snapshots.nc") as s:
        t_interrupted = float(s["time"][-1])  # the interrupted run's last state is a frame
    with np.load(checkpoint_path(b_out)) as z:
        assert json.loads(str(z["meta"]))["t"] < t_interrupted
    b2 = simulate(cfg, Outputs(b_out, snapshot_every=0.002, resume=True), threads=1)
    assert b2.status == "complete"
    with xr.open_dataset(tmp_path / "a.snapshots.nc") as sa, \
            xr.open_dataset(tmp_path / "b.snapshots.nc") as sb:
        assert sa.sizes == sb.sizes
        for v in ("time", "n_active", "position", "velocity", "pressure"):
            np.testing.assert_array_equal(sa[v].values, sb[v].values, err_msg=v)
        assert sb.attrs["status"] == "complete"


def test_interrupted_sweep_run_resumes_from_its_checkpoint(tmp_path, monkeypatch):
    """With checkpoint_every, the sweep's second attempt at an interrupted run resumes it
    (fewer steps computed) and the result equals a run that went through."""
    import lpsph.run.simulate
    from lpsph.sweep.runner import run_path, run_sweep
    from lpsph.sweep.spec import load_runs

    spec = tmp_path / "tiny.toml"
    spec.write_text(TINY_SPEC.replace("t_end = 0.003", "t_end = 0.012"))
    runs = load_runs(spec)
    real = lpsph.run.simulate.simulate

    def interrupted(cfg, out, **kw):
        if cfg.get("solver") == "pcisph":
            kw["stop"] = Stop(steps=9)
        return real(cfg, out, **kw)

    monkeypatch.setattr(lpsph.run.simulate, "simulate", interrupted)
    lines = []
    s1 = run_sweep(runs, tmp_path / "res", checkpoint_every=0.004, log=lines.append,
                   threads=1)
    assert list(s1["status"]) == ["complete", "interrupted"]
    assert "left for 2 runs" in lines[1]  # the time-left estimate
    monkeypatch.setattr(lpsph.run.simulate, "simulate", real)
    s2 = run_sweep(runs, tmp_path / "res", checkpoint_every=0.004, log=lines.append,
                   threads=1)
    assert list(s2["status"]) == ["complete"] * 3
    assert "resumed" in lines[-2] and "left" not in lines[-1]
    pc = run_path(tmp_path / "res", runs[1])
    assert not checkpoint_path(pc).exists()
    ref = simulate(runs[1].config, Outputs(tmp_path / "ref.nc", attrs=runs[1].attrs()), threads=1,
                   convergence_at=runs[1].convergence_at)
    with xr.open_dataset(pc) as d1, xr.open_dataset(ref.path) as d2:
        assert_same_run(d1, d2)


def test_a_segment_stops_at_its_time_and_resumes_to_the_same_run(tmp_path):
    """Stop(time=T) interrupts the run at that simulated time with a checkpoint there; the
    resumed run equals one that went through (benchmarks/paper_cost.py segments)."""
    cfg = cfg_for("ilpsph")
    simulate(cfg, tmp_path / "a.nc", threads=1)
    b_out = tmp_path / "b.nc"
    b1 = simulate(cfg, Outputs(b_out, checkpoint_every=0.1), threads=1, stop=Stop(time=0.005))
    assert b1.status == "interrupted" and 0.005 <= b1.t < 0.0065
    with np.load(checkpoint_path(b_out)) as z:
        assert json.loads(str(z["meta"]))["t"] == b1.t  # saved where it stopped
    b2 = simulate(cfg, Outputs(b_out, resume=True), threads=1)
    assert b2.status == "complete"
    with xr.open_dataset(tmp_path / "a.nc") as da, xr.open_dataset(b_out) as db:
        assert_same_run(da, db)


def test_resume_without_snapshots_says_what_becomes_of_the_old_snapshot_file(tmp_path, capsys):
    """Resumed without --snapshot-every, the interrupted run's snapshot file is kept, marked
    superseded (its status stays interrupted: its frames end at the interruption), and a
    warning line says so."""
    import netCDF4
    from lpsph.cli.main import main

    cfg = resolve("dam_break_2d", {"solver": "pcisph", "resolution": "0.3", "t_end": 0.01})
    out = tmp_path / "b.nc"
    simulate(cfg, Outputs(out, snapshot_every=0.002, checkpoint_every=0.003), threads=1,
             stop=Stop(steps=8))
    snaps = tmp_path / "b.snapshots.nc"
    args = ["run", "dam_break_2d", "--solver", "pcisph", "--resolution", "0.3", "--t-end",
            "0.01", "--out", str(out), "--resume", "--threads", "1"]
    try:
        main(args)
    except SystemExit as e:
        assert e.code in (None, 0)
    err = capsys.readouterr().err
    warn = [ln for ln in err.splitlines() if ln.startswith("warning:")]
    assert len(warn) == 1 and "b.snapshots.nc" in warn[0] and "superseded" in warn[0], err
    with netCDF4.Dataset(out) as ds:
        assert ds.status == "complete"
    with netCDF4.Dataset(snaps) as ds:
        assert ds.status == "interrupted" and "b.nc" in ds.superseded
