"""The solver-plugin example (examples/lpsph-solver-example): installed beside lpsph, its
solver joins the registry through the entry point and runs through `lpsph run`."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import xarray as xr

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "lpsph-solver-example"


@pytest.mark.fresh_process
def test_the_plugin_example_installs_and_runs(tmp_path):
    target = tmp_path / "site"
    r = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                        "--no-build-isolation", "--no-index", "--target", str(target),
                        str(EXAMPLE)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    env = {**os.environ, "PYTHONPATH": str(target)}
    cli = [sys.executable, "-m", "lpsph.cli.main"]
    listing = subprocess.run(cli + ["solvers"], capture_output=True, text=True, env=env,
                             timeout=120)
    assert listing.returncode == 0, listing.stderr
    assert "linear_eos" in listing.stdout and "--eos-cfl" in listing.stdout
    out = tmp_path / "r.nc"
    run = subprocess.run(cli + ["-q", "run", "dam_break_2d", "--solver", "linear_eos",
                                "--eos-cfl", "0.3", "--resolution", "0.5", "--t-end", "0.003",
                                "--out", str(out)], capture_output=True, text=True, env=env,
                         timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    with xr.open_dataset(out) as ds:
        assert ds.attrs["status"] == "complete" and ds.attrs["solver"] == "linear_eos"
        assert ds.sizes["step"] > 0 and float(ds.time[-1]) > 0.0029
    # without the plugin the solver is not there: a one-line error, exit 2
    bad = subprocess.run(cli + ["run", "dam_break_2d", "--solver", "linear_eos", "--out",
                                str(tmp_path / "x.nc")], capture_output=True, text=True,
                         timeout=120, env={k: v for k, v in env.items() if k != "PYTHONPATH"})
    assert bad.returncode == 2 and "linear_eos" in bad.stderr
