"""Rendering particle snapshots to PNG (lpsph.pipeline.render): picture size in 2D and 3D,
not blank, and bad input as one line."""

import subprocess
import sys

import pytest

from lpsph.inputs.config import resolve
from lpsph.run.simulate import Outputs, simulate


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



@pytest.mark.parametrize("kind", ["missing", "time"])
def test_bad_input_one_line(run2d, tmp_path, kind):
    """A missing file or a time outside the snapshots: one line on stderr, exit code 2."""
    path, _ = run2d
    args = {"missing": ["render", str(tmp_path / "nope.nc"), "--time", "0", "--out",
                        str(tmp_path / "x.png")],
            "time": ["render", str(path), "--time", "3", "--out", str(tmp_path / "x.png")]}[kind]
    r = subprocess.run([sys.executable, "-m", "cli.main", *args], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("Error:"), r.stderr
