"""Particle snapshots: NetCDF round trip in 2D and 3D, the snapshot options' help (the VTK
export and the rendering of snapshots are tested with the pipeline: tests/pipeline/test_export.py,
test_render.py)."""


import numpy as np
import xarray as xr

from lpsph.inputs.config import resolve
from lpsph.run.simulate import Outputs, simulate


def test_snapshot_round_trip(run2d):
    path, res = run2d
    assert path.exists() and not list(path.parent.glob("*.tmp"))
    st = res.state
    n = st.scene.n_fluid
    with xr.open_dataset(path) as ds:
        assert ds.sizes["particle"] == n and ds.sizes["dim"] == 2
        assert ds.position.dims == ("frame", "particle", "dim")
        np.testing.assert_allclose(ds.time.values, [0, 0.004, 0.008, 0.01], atol=1e-12)
        assert ds.time.attrs["units"] == "s"
        for v in ds.data_vars:
            assert ds[v].attrs["units"] and ds[v].attrs["long_name"], v
            assert ds[v].encoding.get("zlib"), v
        for v in ("position", "velocity", "density", "pressure", "density_error",
                  "local_radius"):
            assert v in ds
        assert ds.attrs["scene"] == "dam_break_2d" and ds.attrs["status"] == "complete"
        last = ds.isel(frame=-1)
        np.testing.assert_allclose(last.position.values, st.in_original_order(st.x[:, :2]),
                                   rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(last.velocity.values, st.in_original_order(st.v[:, :2]),
                                   rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(last.density.values, st.in_original_order(st.rho), rtol=1e-6)
        np.testing.assert_allclose(last.pressure.values, st.in_original_order(st.p),
                                   rtol=1e-5, atol=1e-3)
        np.testing.assert_allclose(last.local_radius.values,
                                   st.in_original_order(st.persistent["lrad"]), rtol=1e-6)
        err = (st.rho - st.fluid.rho0) / st.fluid.rho0
        np.testing.assert_allclose(last.density_error.values, st.in_original_order(err),
                                   atol=1e-6)
        # frame 0 is the scene's initial lattice, in original order
        np.testing.assert_allclose(ds.position.values[0], st.scene.x_fluid, atol=1e-6)


def test_snapshot_3d_pcisph(tmp_path):
    cfg = resolve("hydrostatic_3d", {"solver": "pcisph", "resolution": "0.3", "t_end": "0.002",
                                     "dt": "1e-3"})
    simulate(cfg, Outputs(tmp_path / "h.nc", snapshot_every=0.001))
    with xr.open_dataset(tmp_path / "h.snapshots.nc") as ds:
        assert ds.sizes["dim"] == 3 and ds.sizes["frame"] == 3
        assert "local_radius" not in ds
        assert np.isfinite(ds.position.values).all()


def test_cli_help_units():
    from click.testing import CliRunner
    from lpsph.cli.main import cli

    r = CliRunner().invoke(cli, ["render", "--help"])
    text = " ".join(r.output.split())
    for s in ("[s] simulated time", "[px] picture width (default: 1600)",
              "[1] density error at the low end"):
        assert s in text
    r = CliRunner().invoke(cli, ["run", "--help"])
    assert "[s] write particle snapshots" in " ".join(r.output.split())
