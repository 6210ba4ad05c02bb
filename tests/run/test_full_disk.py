"""A full disk loses nothing and lies about nothing (lpsph.run.outputs).

The writes of the time series, the snapshot frames and the checkpoint are made to fail the
way a full disk makes them fail (the netCDF library's "NetCDF: HDF error" with no space left
on the filesystem, or errno 28 from the OS), or the filesystem reports too little room for
the next snapshot frame: the run stops with one line naming the file and the cause, exit
code 4 through the CLI, no temporary file is left, no run is marked complete without all its
outputs, and the last good checkpoint is kept, so that --resume gives the run an
uninterrupted one would have given once there is space.
"""

import errno
import os

import numpy as np
import pytest
import xarray as xr
from lpsph.cli.main import EXIT_WRITE_FAILED, main

import lpsph.run.recorder
import lpsph.run.snapshots
from lpsph import WriteError
from lpsph.inputs.config import resolve
from lpsph.run.checkpoint import checkpoint_path
from lpsph.run.simulate import Outputs, simulate

CFG = dict(solver="pcisph", resolution="0.3", t_end=0.012)  # 12 steps of 1 ms


class Disk:
    full = False  # once set, the filesystem of the outputs reports no free space


@pytest.fixture
def disk(monkeypatch):
    d = Disk()
    real = lpsph.run.recorder.free_bytes
    monkeypatch.setattr(lpsph.run.recorder, "free_bytes", lambda p: 0 if d.full else real(p))
    return d


def _leftovers(d):
    return sorted(p.name for p in d.iterdir() if p.name.endswith(".tmp"))


def _same(a, b):
    with xr.open_dataset(a) as da, xr.open_dataset(b) as db:
        for v in da.data_vars:
            if v != "wall_time":
                np.testing.assert_array_equal(da[v].values, db[v].values, err_msg=v)
        assert da.attrs["status"] == db.attrs["status"] == "complete"


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The run with its snapshots, uninterrupted."""
    d = tmp_path_factory.mktemp("ref")
    simulate(resolve("dam_break_2d", CFG), Outputs(d / "ref.nc", snapshot_every=0.004), threads=1)
    return d / "ref.nc", d / "ref.snapshots.nc"


def test_series_write_on_a_full_disk(tmp_path, monkeypatch, disk, reference):
    """The time series fails at the end: nothing is marked complete, the snapshot file goes
    back into place with the checkpoint it belongs to, and --resume finishes the run."""
    real = xr.Dataset.to_netcdf

    def full(self, path, **kw):
        open(path, "wb").write(b"\x89HDF half a file")
        disk.full = True
        raise RuntimeError("NetCDF: HDF error")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", full)
    out = tmp_path / "r.nc"
    outs = Outputs(out, snapshot_every=0.004, checkpoint_every=0.005)
    with pytest.raises(WriteError) as e:
        simulate(resolve("dam_break_2d", CFG), outs, threads=1)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(f"cannot write {out}: no space left on device")
    assert f"the checkpoint {checkpoint_path(out)} (t = 0.01 s) is kept" in msg
    assert _leftovers(tmp_path) == [] and not out.exists()
    with xr.open_dataset(tmp_path / "r.snapshots.nc") as s:
        assert s.attrs["status"] == "interrupted" and "no space left" in s.attrs["status_reason"]
    monkeypatch.setattr(xr.Dataset, "to_netcdf", real)  # space again
    disk.full = False
    r = simulate(resolve("dam_break_2d", CFG), Outputs(out, snapshot_every=0.004, resume=True),
                 threads=1)
    assert r.status == "complete" and not checkpoint_path(out).exists()
    _same(reference[0], out)
    _same(reference[1], tmp_path / "r.snapshots.nc")


@pytest.mark.parametrize("how", ["no room", "HDF error"])
def test_snapshot_frame_on_a_full_disk(tmp_path, monkeypatch, disk, reference, how):
    """The third snapshot frame finds no room for it (or its write fails): the run stops
    there, the series is not written, the frames before it and the last checkpoint stay, and
    --resume finishes the run."""
    real = lpsph.run.snapshots.Recorder._write_frame
    calls = []

    def frame(self, state):  # t = 0, 0.004, then 0.008 fails
        calls.append(state.t)
        if how == "HDF error" and len(calls) == 3:
            disk.full = True
            raise RuntimeError("NetCDF: HDF error")
        real(self, state)
        if how == "no room" and len(calls) == 2:
            disk.full = True

    monkeypatch.setattr(lpsph.run.snapshots.Recorder, "_write_frame", frame)
    out = tmp_path / "r.nc"
    with pytest.raises(WriteError) as e:
        simulate(resolve("dam_break_2d", CFG),
                 Outputs(out, snapshot_every=0.004, checkpoint_every=0.005), threads=1)
    msg = str(e.value)
    assert msg.startswith(f"cannot write {tmp_path / 'r.snapshots.nc'}: no space left on device")
    assert "(t = 0.005 s) is kept with r.snapshots.nc: --resume continues" in msg
    assert _leftovers(tmp_path) == [] and not out.exists()
    with xr.open_dataset(tmp_path / "r.snapshots.nc") as s:
        assert list(s["time"].values) == [0.0, 0.004]
    monkeypatch.setattr(lpsph.run.snapshots.Recorder, "_write_frame", real)
    disk.full = False
    r = simulate(resolve("dam_break_2d", CFG), Outputs(out, snapshot_every=0.004, resume=True),
                 threads=1)
    assert r.status == "complete"
    _same(reference[0], out)
    _same(reference[1], tmp_path / "r.snapshots.nc")


def test_checkpoint_on_a_full_disk_through_the_cli(tmp_path, monkeypatch, capsys, reference):
    """The second checkpoint fails (errno 28): one line and exit code 4 from `lpsph run`, its
    temporary file removed, the first checkpoint kept; `--resume` then completes the run."""
    real = os.fsync
    calls = []

    def fsync(fd):
        calls.append(fd)
        if len(calls) == 2:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    out = tmp_path / "r.nc"
    args = ["-q", "run", "dam_break_2d", "--solver", "pcisph", "--resolution", "0.3",
            "--t-end", "0.012", "--threads", "1", "--out", str(out)]
    with pytest.raises(SystemExit) as e:
        main(args + ["--checkpoint-every", "0.004"])
    assert e.value.code == EXIT_WRITE_FAILED
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith(f"Error: cannot write {checkpoint_path(out)}: "
                                              "no space left on device; the checkpoint")
    assert "(t = 0.004 s) is kept" in err
    assert _leftovers(tmp_path) == [] and not out.exists() and checkpoint_path(out).exists()
    monkeypatch.setattr(os, "fsync", real)
    main(args + ["--resume"])
    assert not checkpoint_path(out).exists()
    _same(reference[0], out)


def test_without_a_checkpoint_nothing_is_kept(tmp_path, monkeypatch):
    """Without checkpoints a failed write leaves nothing behind, and says so."""
    def full(self, path, **kw):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(xr.Dataset, "to_netcdf", full)
    out = tmp_path / "r.nc"
    with pytest.raises(WriteError, match="nothing of the run is kept"):
        simulate(resolve("dam_break_2d", CFG), Outputs(out, snapshot_every=0.004), threads=1)
    assert list(tmp_path.iterdir()) == []


def test_a_netcdf_error_with_space_left_is_named_as_it_is(tmp_path):
    """An HDF error with space on the disk is not called a full disk."""
    e = lpsph.run.recorder.write_error(tmp_path / "r.nc", RuntimeError("NetCDF: HDF error"))
    assert str(e).startswith(f"cannot write {tmp_path / 'r.nc'}: NetCDF: HDF error (")
    assert "free on its filesystem" in str(e) and "no space" not in str(e)


def test_a_snapshot_file_broken_by_the_write_is_removed_and_said_so(tmp_path, monkeypatch):
    """A failed HDF5 write can leave the file that cannot be opened again (seen on a full
    tmpfs): it is removed, the checkpoint kept, and the message says the snapshots are lost."""
    real = lpsph.run.snapshots.Recorder._write_frame
    calls = []

    def frame(self, state):
        calls.append(state.t)
        if len(calls) == 3:
            raise RuntimeError("NetCDF: HDF error")
        real(self, state)

    monkeypatch.setattr(lpsph.run.snapshots.Recorder, "_write_frame", frame)
    monkeypatch.setattr(lpsph.run.snapshots, "_appendable", lambda path: False)
    out = tmp_path / "r.nc"
    with pytest.raises(WriteError, match="is kept, but r.snapshots.nc was lost") as e:
        simulate(resolve("dam_break_2d", CFG),
                 Outputs(out, snapshot_every=0.004, checkpoint_every=0.005), threads=1)
    assert "\n" not in str(e.value)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.checkpoint.npz"]


def test_a_sweep_never_takes_a_run_cut_by_a_full_disk_for_finished(tmp_path, monkeypatch):
    """In a sweep the run whose snapshot frame found no room is recorded as failed with the
    one-line reason, keeps its checkpoint, and the next sweep resumes it to complete."""
    from lpsph.sweep.runner import run_path, run_sweep
    from lpsph.sweep.spec import load_runs

    spec = tmp_path / "tiny.toml"
    spec.write_text('schema_version = 1\nname = "tiny"\nscene = "dam_break_2d"\n'
                    '[fixed]\nsolver = "pcisph"\nresolution = "0.3"\nt_end = 0.012\n'
                    '[output]\nsnapshot_every = 0.004\n')
    runs = load_runs(spec)
    real = lpsph.run.recorder.free_bytes
    frames = []

    def free(path):
        frames.append(path)
        return 0 if len(frames) == 3 else real(path)

    monkeypatch.setattr(lpsph.run.recorder, "free_bytes", free)
    s1 = run_sweep(runs, tmp_path / "res", checkpoint_every=0.005, threads=1)
    nc = run_path(tmp_path / "res", runs[0])
    assert list(s1["status"]) == ["failed"] and "no space left on device" in s1["reason"][0]
    assert not nc.exists() and checkpoint_path(nc).exists() and _leftovers(nc.parent) == []
    monkeypatch.setattr(lpsph.run.recorder, "free_bytes", real)
    lines = []
    s2 = run_sweep(runs, tmp_path / "res", checkpoint_every=0.005, threads=1, log=lines.append)
    assert list(s2["status"]) == ["complete"] and any("resumed" in s for s in lines)
    with xr.open_dataset(nc.with_name(nc.stem + ".snapshots.nc")) as s:
        np.testing.assert_allclose(s["time"].values, [0.0, 0.004, 0.008, 0.012], rtol=1e-12)
