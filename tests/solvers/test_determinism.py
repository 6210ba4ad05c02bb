"""Determinism: the same spec gives identical NetCDF data on repeated runs, with 1 and 2
threads and with the thread count chosen step by step (auto), for every solver (gather-style
loops; wall-clock fields and the thread counts excluded). The runs go through the command
line in this process: numba's thread count is set per run (numba.set_num_threads, up to the
count the process launched with), so one process checks every thread count."""

import numba
import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner
from lpsph.cli.main import cli

from lpsph.inputs import registry

SOLVERS = registry.names()
WALL_VARS = {"wall_time", "threads"}
WALL_ATTRS = {"wall_seconds", "compile_seconds", "warmup_seconds", "phase_seconds", "threads",
              "threads_mode"}


def cli_run(out, solver, threads):
    takes = registry.record(solver).takes_lmax
    extra = ["--lmax", "h", "--redistance-every", "3"] if takes else []
    try:
        r = CliRunner().invoke(cli, ["-q", "run", "dam_break_2d", "--solver", solver,
                                     "--resolution", "0.5", "--t-end", "0.01",
                                     "--convergence-at", "0.005", "--threads", str(threads),
                                     "--out", str(out), *extra])
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert r.exit_code == 0, r.output
    with xr.open_dataset(out) as ds:
        return ds.load()


def assert_identical(a, b):
    assert set(a.data_vars) == set(b.data_vars) and a.sizes == b.sizes
    for v in list(a.data_vars) + list(a.coords):
        if v not in WALL_VARS:
            np.testing.assert_array_equal(a[v].values, b[v].values, err_msg=v)
    assert ({k: v for k, v in a.attrs.items() if k not in WALL_ATTRS}
            == {k: v for k, v in b.attrs.items() if k not in WALL_ATTRS})


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2,
                    reason="one numba thread available: a 2-thread run would use 1 thread")
@pytest.mark.parametrize("solver", SOLVERS)
def test_repeated_and_one_vs_two_threads_identical(tmp_path, solver):
    a1 = cli_run(tmp_path / "a1.nc", solver, 1)
    a2 = cli_run(tmp_path / "a2.nc", solver, 2)
    b2 = cli_run(tmp_path / "b2.nc", solver, 2)
    assert a1.attrs["threads"] == 1 and a2.attrs["threads"] == 2 and b2.attrs["threads"] == 2
    assert a1.sizes["step"] >= 5
    assert_identical(a1, a2)
    assert_identical(a2, b2)
    auto = cli_run(tmp_path / "auto.nc", solver, "auto")
    assert auto.attrs["threads_mode"] == "auto" and set(auto["threads"].values) == {1, 2}
    assert_identical(a1, auto)
