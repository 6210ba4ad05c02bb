"""Signals to a sweep (lpsph.sweep.executors): SIGINT and SIGTERM end it with exit 130,
with -j 1 and -j 2; with -j 2 the workers' current runs are marked interrupted, the queued
runs are not run and no worker is left; a SIGKILLed parent leaves no worker running. A
second sweep of the same experiment into the same results folder is refused."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from lpsph.cli.main import main

from lpsph.sweep.spec import load_runs
from tests.pipeline.runfiles import spec_text, write

pytestmark = pytest.mark.fresh_process  # sweeps in new processes

# runs long enough to be signalled in their time loop (several seconds each, one thread)
LONG = 'resolution = "0.25"\nt_end = 10.0\nsolver = "wcsph"\n'


def _spec(tmp_path, n=4):
    alphas = ", ".join(f"{0.01 * k:g}" for k in range(n))
    return write(tmp_path, spec_text(f"[sweep]\nalpha = [{alphas}]\n", fixed=LONG,
                                     name="sig"))


def _start(spec, results, jobs):
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    return subprocess.Popen([sys.executable, "-m", "cli.main", "sweep", str(spec), "-j",
                             str(jobs), "--results", str(results), "--checkpoint-every",
                             "0.001"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env, start_new_session=True)


def _wait_for(pred, timeout=120.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if pred():
            return True
        time.sleep(0.1)
    return False


def _checkpoints(results):
    d = Path(results) / "runs" / "sig"
    return list(d.glob("*.checkpoint.npz")) if d.is_dir() else []


def _children(pid):
    out = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                fields = (p / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(p.name))
    return out


def _alive(pid):
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return False
    return fields[0] != "Z"  # a zombie has ended


def test_a_second_sweep_of_the_same_experiment_is_refused(tmp_path, capsys):
    from lpsph.sweep.runner import sweep_lock

    spec = _spec(tmp_path, 1)
    results = tmp_path / "res"
    with sweep_lock(results, load_runs(spec)) as held:
        with pytest.raises(SystemExit) as e:
            main(["sweep", str(spec), "--results", str(results)])
        err = capsys.readouterr().err.strip()
        assert e.value.code == 2 and err.startswith("Error: sweep folder")
        assert f"is being written by PID {os.getpid()}" in err and str(held.path) in err
        assert "\n" not in err
        assert not (results / "runs" / "sig").exists()  # nothing of a run started


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_serial_sweep_interrupted_exits_130(tmp_path, sig):
    results = tmp_path / "res"
    p = _start(_spec(tmp_path, 2), results, 1)
    try:
        assert _wait_for(lambda: _checkpoints(results)), p.stderr.read() if p.poll() else ""
        os.kill(p.pid, sig)
        _, err = p.communicate(timeout=60)
    finally:
        p.kill()
    assert p.returncode == 130, err
    assert "Error: sweep interrupted" in err and "Traceback" not in err
    assert len(list((results / "runs" / "sig").glob("*.nc"))) == 1  # the second never ran


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_pool_sweep_interrupted_ends_its_workers(tmp_path, sig):
    """SIGTERM to the parent alone, or SIGINT to the whole group (a terminal's Ctrl-C): the
    two runs going on are written as interrupted, the two queued ones never start, no worker
    is left and the sweep exits 130."""
    import netCDF4

    results = tmp_path / "res"
    p = _start(_spec(tmp_path, 4), results, 2)
    try:
        assert _wait_for(lambda: len(_checkpoints(results)) >= 2)
        workers = _children(p.pid)
        if sig == signal.SIGINT:
            os.killpg(p.pid, sig)
        else:
            os.kill(p.pid, sig)
        _, err = p.communicate(timeout=60)
    finally:
        p.kill()
    assert p.returncode == 130, err
    assert "Error: sweep interrupted" in err and "Traceback" not in err
    assert _wait_for(lambda: not any(_alive(w) for w in workers), 10)
    files = sorted((results / "runs" / "sig").glob("*.nc"))
    files = [f for f in files if not f.name.endswith(".snapshots.nc")]
    assert len(files) == 2  # the queued runs never started
    for f in files:
        with netCDF4.Dataset(f) as ds:
            assert ds.status == "interrupted"
    assert len(_checkpoints(results)) == 2  # so that the next sweep resumes them


def test_a_signal_that_reaches_only_the_workers_stops_the_sweep(tmp_path):
    """SIGINT to the workers alone (the parent never sees it): their runs end interrupted,
    the queued ones never start, and the sweep still exits 130 (it exited 0 when a group's
    Ctrl-C reached the workers before the parent)."""
    results = tmp_path / "res"
    p = _start(_spec(tmp_path, 4), results, 2)
    try:
        assert _wait_for(lambda: len(_checkpoints(results)) >= 2)
        workers = [w for w in _children(p.pid) if _alive(w)]
        assert workers
        for w in workers:
            os.kill(w, signal.SIGINT)
        _, err = p.communicate(timeout=60)
    finally:
        p.kill()
    assert p.returncode == 130, err
    assert "Error: sweep interrupted" in err and "Traceback" not in err
    files = [f for f in (results / "runs" / "sig").glob("*.nc")
             if not f.name.endswith(".snapshots.nc")]
    assert len(files) == 2  # the queued runs never started


def test_a_killed_sweep_leaves_no_worker_running(tmp_path):
    results = tmp_path / "res"
    p = _start(_spec(tmp_path, 4), results, 2)
    try:
        assert _wait_for(lambda: len(_checkpoints(results)) >= 2)
        workers = [w for w in _children(p.pid) if _alive(w)]
        assert workers
        os.kill(p.pid, signal.SIGKILL)
        p.communicate(timeout=30)
        assert _wait_for(lambda: not any(_alive(w) for w in workers), 30)
    finally:
        p.kill()
    assert len(list((results / "runs" / "sig").glob("*.lock"))) == 0
