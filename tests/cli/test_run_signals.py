"""Signals to `lpsph run` (docs/output.md, signals): two quick Ctrl-Cs still leave the time
series and the snapshot file in place with status interrupted, no temporary file, exit 130,
and stderr without a blank first line."""

import os
import signal
import subprocess
import sys
import time

import netCDF4
import pytest


@pytest.mark.fresh_process
def test_two_quick_sigints_leave_the_series_and_snapshots_written(tmp_path):
    out = tmp_path / "x.nc"
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    p = subprocess.Popen([sys.executable, "-m", "cli.main", "run", "dam_break_2d",
                          "--resolution", "0.5", "--t-end", "6", "--snapshot-every", "2",
                          "--out", str(out)], stderr=subprocess.PIPE, text=True, env=env)
    try:
        t0 = time.monotonic()
        while not (tmp_path / "x.snapshots.nc.tmp").exists() and time.monotonic() - t0 < 120:
            time.sleep(0.05)
        time.sleep(0.5)  # in the time loop
        p.send_signal(signal.SIGINT)
        time.sleep(0.05)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
    finally:
        p.kill()
    assert p.returncode == 130, err
    assert err.strip() and err.splitlines()[0].strip(), repr(err)  # no blank first line
    assert err.strip().splitlines()[-1].startswith("Error: run interrupted")
    assert sorted(f.name for f in tmp_path.iterdir()) == ["x.nc", "x.snapshots.nc"]
    for f in (out, tmp_path / "x.snapshots.nc"):
        with netCDF4.Dataset(f) as ds:
            assert ds.status == "interrupted"
