"""VTK export of particle snapshots (lpsph.pipeline.export): one file per frame and a .pvd
collection with every field, and bad input as one line."""

import subprocess
import sys

import numpy as np
import pytest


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



def test_bad_input_one_line(run2d, tmp_path):
    """A time-series file is not a snapshot file: one line on stderr, exit code 2."""
    path, _ = run2d
    args = ["export", "vtk", str(path.parent / "db.nc"), str(tmp_path)]
    r = subprocess.run([sys.executable, "-m", "cli.main", *args], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("Error:"), r.stderr
