"""The sweep runner (lpsph.sweep.runner): a sweep through the CLI, the cache (a finished run
is skipped, a missing snapshot file reruns it, changed frames refresh the attribute), the dry
run, stacking a sweep's files with xarray, a failed run recorded, the dask executor."""

import json
import os
import subprocess
import sys

import netCDF4
import pytest
import xarray as xr
from click.testing import CliRunner
from lpsph.cli.main import cli

from lpsph.run.snapshots import snapshot_path
from lpsph.sweep.runner import run_path, run_sweep
from lpsph.sweep.spec import load_runs
from tests.pipeline.runfiles import TINY, frame_spec_text, spec_text, write


@pytest.fixture
def swept(tiny_swept):
    """The session's tiny sweep, run once through the CLI (2 runs). Read only."""
    return tiny_swept


def test_sweep_cli_then_cache_skip(swept):
    spec, results, out = swept
    assert "2 to run" in out and "failed" not in out
    runs = load_runs(spec)
    files = [run_path(results, r) for r in runs]
    assert all(f.exists() for f in files)
    mtimes = [f.stat().st_mtime_ns for f in files]
    summary = run_sweep(runs, results)
    assert summary["cached"].all() and list(summary["status"]) == ["complete"] * 2
    assert [f.stat().st_mtime_ns for f in files] == mtimes
    ds = xr.open_dataset(files[0])
    assert ds.attrs["run_id"] == runs[0].run_id and ds.attrs["quick"] == 0
    ds.close()



def test_dry_run_lists_runs(swept):
    spec, results, _ = swept
    res = CliRunner().invoke(cli, ["sweep", str(spec), "--dry-run", "--results", str(results)])
    assert res.exit_code == 0 and "2 runs" in res.output and "solver=ilpsph" in res.output



def test_open_mfdataset_stacks_a_sweep(swept):
    spec, results, _ = swept
    files = [run_path(results, r) for r in load_runs(spec)]
    # runs of different lengths: outer join on the step axis (xarray's default until it changes)
    ds = xr.open_mfdataset(files, combine="nested", concat_dim="run", join="outer")
    assert ds.sizes["run"] == 2 and "density_error_mean" in ds
    ds.close()



def test_failed_run_is_recorded(tmp_path, monkeypatch):
    import lpsph.run.simulate

    def boom(*a, **k):
        raise RuntimeError("boom")

    monkeypatch.setattr(lpsph.run.simulate, "simulate", boom)
    runs = load_runs(write(tmp_path, spec_text()))
    summary = run_sweep(runs, tmp_path / "res")
    assert list(summary["status"]) == ["failed"] and "boom" in summary["reason"][0]
    nc = run_path(tmp_path / "res", runs[0])
    assert nc.with_name(nc.stem + ".failed.json").exists()



def test_dask_executor(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    runs = load_runs(write(tmp_path, spec_text("[sweep]\nsolver = [\"wcsph\", \"pcisph\"]\n",
                                               fixed=TINY + "dt = 1e-3\n")))
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  protocol="tcp", host="127.0.0.1", dashboard_address=None) as cluster:
        summary = run_sweep(runs, tmp_path / "res", executor="dask", scheduler=cluster.scheduler_address)
    assert list(summary["status"]) == ["complete", "complete"]
    assert all(run_path(tmp_path / "res", r).exists() for r in runs)



def test_cache_reruns_when_snapshots_missing_and_refreshes_frames(tmp_path):
    p = write(tmp_path, frame_spec_text("[output]\nsnapshot_every = 0.001\nframes = [0.0]\n"))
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


def test_sweep_reruns_a_cached_run_whose_stored_config_differs(tmp_path):
    """A finished run file under the run's id is reused only when the config stored in it
    (its spec attribute) is the run's resolved config, every parameter counted; a file from
    before wall_collision existed is run again."""
    p = write(tmp_path, spec_text(fixed=TINY + 'solver = "pcisph"\n'))
    runs = load_runs(p)
    res = tmp_path / "res"
    assert list(run_sweep(runs, res)["status"]) == ["complete"]
    nc = run_path(res, runs[0])
    assert run_sweep(runs, res)["cached"].all()
    with netCDF4.Dataset(nc, "a") as ds:
        spec = json.loads(ds.getncattr("spec"))
        del spec["params"]["wall_collision"]
        ds.setncattr("spec", json.dumps(spec, sort_keys=True))
    lines = []
    again = run_sweep(runs, res, log=lines.append)
    assert not again["cached"].any() and list(again["status"]) == ["complete"]
    assert any("stored config differs" in s for s in lines)
    with xr.open_dataset(nc) as ds:
        assert json.loads(ds.attrs["spec"]) == runs[0].config.to_dict()
    assert run_sweep(runs, res)["cached"].all()


def test_a_run_locked_by_another_writer_fails_and_keeps_its_checkpoint(tmp_path):
    """A sweep's run whose file another process is writing is recorded failed with the
    lock's message; that process's checkpoint is not set aside."""
    from lpsph.run.checkpoint import checkpoint_path
    from lpsph.run.lock import Lock

    runs = load_runs(write(tmp_path, spec_text()))
    nc = run_path(tmp_path / "res", runs[0])
    nc.parent.mkdir(parents=True)
    checkpoint_path(nc).write_bytes(b"the other writer's checkpoint")
    with Lock(nc):
        summary = run_sweep(runs, tmp_path / "res", checkpoint_every=0.001)
    assert list(summary["status"]) == ["failed"] and "is being written by" in summary["reason"][0]
    assert checkpoint_path(nc).read_bytes() == b"the other writer's checkpoint"


def test_a_pool_worker_loads_no_numba_before_its_set_up():
    """A spawned worker unpickles lpsph.sweep.executors before its initializer sets
    NUMBA_NUM_THREADS = 1: if that import loaded numba, numba would keep the machine's core
    count and refuse the worker's first compile ("Cannot set NUMBA_NUM_THREADS ...", every
    run of `make quick` failed on a cold cache)."""
    code = "import sys, lpsph.sweep.executors; print('numba' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env={k: v for k, v in os.environ.items()
                                          if k != "NUMBA_NUM_THREADS"})
    assert out.stdout.strip() == "False"


@pytest.mark.slow
def test_a_pool_sweep_compiles_in_its_workers(tmp_path):
    """Two workers on an empty numba cache (each compiles its kernels), the machine's
    NUMBA_NUM_THREADS left as it is: every run completes."""
    spec = write(tmp_path, spec_text('[sweep]\nsolver = ["wcsph", "pcisph"]\n'))
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_NUM_THREADS"}
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba")
    res = subprocess.run([sys.executable, "-m", "cli.main", "sweep", str(spec), "-j", "2",
                          "--results", str(tmp_path / "res")], capture_output=True, text=True,
                         env=env, timeout=900)
    assert res.returncode == 0, res.stderr
    assert "failed" not in res.stderr and res.stderr.count(": complete") == 2, res.stderr
