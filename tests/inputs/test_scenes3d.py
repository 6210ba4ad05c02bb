"""3D scenes: documented particle counts, geometry, walls clear of the fluid, and the
WCSPH stiffness a water-drop run records against the paper's published value."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from lpsph import LpsphError
from lpsph.inputs.config import resolve
from lpsph.inputs.scenes import SCENES, build_scene
from lpsph.run.simulate import simulate

# scene, resolution, documented fluid count
COUNTS = [
    ("water_drop_3d", "1", 113_000),
    ("water_drop_3d", "33k", 33_000),
    ("water_drop_3d", "74k", 74_000),
    ("water_drop_3d", "113k", 113_000),
    ("double_dam_break_3d", "1", 86_000),
    ("drop_splash_3d", "1", 188_000),
    ("hydrostatic_3d", "1", 8_000),
    ("dam_break_3d", "1", 110_592),
    ("dam_break_3d", "small", 29_791),
]


@pytest.mark.parametrize("name,res,count", COUNTS)
def test_counts_and_clearance(name, res, count):
    sc = build_scene(name, res)
    assert sc.dim == 3 and sc.x_fluid.shape[1] == 3 and sc.x_boundary.shape[1] == 3
    assert sc.n_fluid == pytest.approx(count, rel=0.03)
    assert sc.h == pytest.approx(sc.dx)  # 3D default h = dx
    d, _ = cKDTree(sc.x_boundary).query(sc.x_fluid, distance_upper_bound=sc.dx)
    assert d.min() >= 0.5 * sc.dx
    assert (sc.x_fluid >= sc.domain_lo).all() and (sc.x_fluid <= sc.domain_hi).all()
    assert sc.attrs and all(np.isfinite(float(v)) for v in sc.attrs.values())


def test_dam_break_3d_geometry():
    sc = build_scene("dam_break_3d")
    assert sc.n_fluid == 48**3 and sc.dx == pytest.approx(1 / 48)
    assert build_scene("dam_break_3d", "small").n_fluid == 31**3
    lo, hi = sc.x_fluid.min(axis=0), sc.x_fluid.max(axis=0)
    half = sc.dx / 2
    np.testing.assert_allclose(lo, [-2 + half, half, -0.5 + half], atol=1e-12)
    np.testing.assert_allclose(hi, [-1 - half, 1 - half, 0.5 - half], atol=1e-12)
    np.testing.assert_allclose(sc.domain_lo[[0, 2]], [-2, -0.75])
    np.testing.assert_allclose(sc.domain_hi[[0, 2]], [2, 0.75])
    b = sc.x_boundary
    assert b[:, 1].max() < 3.0  # no lid
    assert build_scene("dam_break_3d", lid=True).x_boundary[:, 1].max() > 3.0


def test_water_drop_height_and_stiffness():
    """The water drop's height H = 0.792 m is the one that gives the paper's published WCSPH
    stiffness for this case (Table 2: B = 2.22e5 Pa at eta = 1 %); the B a WCSPH run records
    is that published value (a one-step run at a coarse resolution: B depends on H only)."""
    sc = build_scene("water_drop_3d")
    assert sc.height == pytest.approx(0.792)
    cfg = resolve("water_drop_3d", {"solver": "wcsph", "resolution": "0.1", "eta": 0.01,
                                    "dt": 1e-5, "fixed_dt": True, "t_end": 1e-5})
    res = simulate(cfg, None)
    assert res.status == "complete" and res.steps == 1
    assert res.dataset.attrs["B"] == pytest.approx(2.22e5, rel=0.01)
    assert sc.x_fluid[:, 1].max() <= 0.792
    assert sc.x_fluid[:, 1].max() > 0.78


def test_no_lid_and_walls_only_where_needed():
    for name in ("water_drop_3d", "double_dam_break_3d", "drop_splash_3d", "hydrostatic_3d"):
        sc = build_scene(name, "0.3")
        top = sc.x_boundary[:, 1].max()
        # side walls only: nothing above the walls' top row over the tank interior
        inner = (np.abs(sc.x_boundary[:, 0]) < sc.domain_hi[0]) & (
            np.abs(sc.x_boundary[:, 2]) < sc.domain_hi[2])
        assert sc.x_boundary[inner, 1].max() < 0  # only the floor inside the tank
        assert top > sc.x_fluid[:, 1].min()


def test_bad_scene_params():
    with pytest.raises(LpsphError):
        build_scene("water_drop_3d", drop_radius=0.5)
    with pytest.raises(LpsphError):
        SCENES["dam_break_3d"].make("big")
