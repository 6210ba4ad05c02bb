"""Gather-style loops: 1 and 2 threads give identical arrays."""

import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

SOLVERS = ["wcsph", "pcisph", "lpsph", "ilpsph"]


@pytest.mark.parametrize("solver", SOLVERS)
def test_one_and_two_threads_identical(tmp_path, solver):
    outs = []
    for t in (1, 2):
        out = tmp_path / f"{solver}_{t}.nc"
        extra = ["--lmax", "h"] if solver == "lpsph" else []
        r = subprocess.run([sys.executable, "-m", "cli.main", "-q", "run", "dam_break_2d",
                            "--solver", solver, "--resolution", "0.5", "--t-end", "0.01",
                            "--threads", str(t), "--out", str(out), *extra],
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        outs.append(xr.open_dataset(out))
    a, b = outs
    for v in ("density_error_mean", "density_error_max", "kinetic_energy", "iterations", "dt"):
        np.testing.assert_array_equal(a[v].values, b[v].values)
