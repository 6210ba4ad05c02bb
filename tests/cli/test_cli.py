"""The `lpsph` command line: smoke run, NetCDF contents, bad input."""

import subprocess
import sys

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner
from lpsph.cli.main import cli

REQUIRED = ["dt", "iterations", "density_error_mean", "density_error_max", "kinetic_energy",
            "wall_time"]
ATTRS = ["scene", "solver", "lmax", "eta", "dim", "n_fluid", "n_boundary", "dx", "h", "status",
         "status_reason", "spec", "lpsph_version", "numba_version", "threads"]


def test_dam_break_smoke_run(tmp_path):
    out = tmp_path / "db.nc"
    res = CliRunner().invoke(cli, ["run", "dam_break_2d", "--solver", "wcsph", "--t-end",
                                   "0.005", "--resolution", "0.5", "--out", str(out)])
    assert res.exit_code == 0, res.output
    ds = xr.open_dataset(out)
    assert ds.time.attrs["units"] == "s"
    for v in REQUIRED:
        assert v in ds, v
        assert ds[v].attrs["units"] and ds[v].attrs["long_name"]
        assert np.isfinite(ds[v].values).all()
    for a in ATTRS:
        assert a in ds.attrs, a
    assert ds.attrs["status"] == "complete"
    assert float(ds.time[-1]) == pytest.approx(0.005)
    ds.close()
    assert not list(tmp_path.glob("*.tmp"))


def _run(args):
    return subprocess.run([sys.executable, "-m", "cli.main", *args], capture_output=True,
                          text=True, timeout=120)


@pytest.mark.fresh_process
def test_existing_output_refused(tmp_path):
    out = tmp_path / "x.nc"
    out.write_bytes(b"keep")
    r = _run(["run", "dam_break_2d", "--t-end", "1e-4", "--out", str(out)])
    assert r.returncode == 2 and "exists" in r.stderr
    assert out.read_bytes() == b"keep"


def test_help_shows_units_and_defaults():
    r = CliRunner().invoke(cli, ["run", "--help"])
    assert r.exit_code == 0
    text = " ".join(r.output.split())
    for s in ("[s] simulated time (default: 1.0)", "(default: auto)", "[1] allowed density",
              "--lmax", "--green", "--redistance / --no-redistance"):
        assert s in text


def test_scenes_lists_counts():
    r = CliRunner().invoke(cli, ["scenes"])
    assert r.exit_code == 0
    assert "dam_break_2d" in r.output and "fluid 4,608" in r.output
