"""Particle snapshots: NetCDF round trip, VTK export, rendering, bad input."""


import numpy as np
import pytest
import xarray as xr

from lpsph.inputs.config import resolve
from lpsph.run.simulate import Outputs, simulate


@pytest.fixture(scope="module")
def run2d(tmp_path_factory):
    d = tmp_path_factory.mktemp("snap")
    cfg = resolve("dam_break_2d", {"solver": "ilpsph", "resolution": "0.3", "t_end": "0.01",
                                   "dt": "1e-3"})
    res = simulate(cfg, Outputs(d / "db.nc", snapshot_every=0.004))
    return d / "db.snapshots.nc", res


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


def test_vtk_export(run2d, tmp_path):
    import meshio

    from lpsph.pipeline.export import export_vtk

    path, res = run2d
    written = export_vtk(path, tmp_path / "vtk")
    pvd = tmp_path / "vtk" / "db.pvd"
    assert written[-1] == pvd and pvd.exists()
    import xml.etree.ElementTree as ET

    sets = ET.parse(pvd).getroot().findall("./Collection/DataSet")
    assert len(sets) == 4
    assert float(sets[-1].get("timestep")) == pytest.approx(0.01)
    m = meshio.read(tmp_path / "vtk" / sets[-1].get("file"))
    n = res.state.scene.n_fluid
    assert m.points.shape == (n, 3)
    for f in ("velocity", "density", "pressure", "density_error", "local_radius",
              "particle_id"):
        assert f in m.point_data, f
    assert m.point_data["velocity"].shape == (n, 3)
    np.testing.assert_allclose(m.point_data["density"],
                               res.state.in_original_order(res.state.rho), rtol=1e-6)


def test_render_png_size(run2d, tmp_path):
    import matplotlib.image as mpimg

    from lpsph.pipeline.render import render

    path, _ = run2d
    out = render([path, path], 0.004, tmp_path / "a.png", width_px=640, height_px=360)
    img = mpimg.imread(out)
    assert img.shape[:2] == (360, 640)
    assert img[..., :3].std() > 0  # not blank
    out2 = render([path], 0.01, tmp_path / "b.png", vmin=-0.01, vmax=0.01, width_px=300,
                  height_px=200)
    assert mpimg.imread(out2).shape[:2] == (200, 300)


def test_render_3d(tmp_path):
    import matplotlib.image as mpimg

    from lpsph.pipeline.render import render

    cfg = resolve("water_drop_3d", {"solver": "pcisph", "resolution": "0.3", "t_end": "0.002",
                                    "dt": "1e-3"})
    simulate(cfg, Outputs(tmp_path / "w.nc", snapshot_every=0.001))
    out = render([tmp_path / "w.snapshots.nc"], 0.002, tmp_path / "w.png", width_px=400,
                 height_px=500)
    assert mpimg.imread(out).shape[:2] == (500, 400)


@pytest.mark.parametrize("kind", ["missing", "time", "not_snapshot"])
def test_bad_input_one_line(run2d, tmp_path, kind):
    import subprocess
    import sys

    path, _ = run2d
    args = {"missing": ["render", str(tmp_path / "nope.nc"), "--time", "0", "--out",
                        str(tmp_path / "x.png")],
            "time": ["render", str(path), "--time", "3", "--out", str(tmp_path / "x.png")],
            "not_snapshot": ["export", "vtk", str(path.parent / "db.nc"), str(tmp_path)]}[kind]
    r = subprocess.run([sys.executable, "-m", "cli.main", *args], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("Error:"), r.stderr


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
