"""Smoke runs: every registered scene with every solver takes three steps at a coarse
resolution (a few hundred to two thousand fluid particles) and ends complete with finite
numbers, so a scene or solver that cannot start, or that breaks on another scene's geometry
(3D, jets, several fluid bodies), shows up here in seconds (about 1 s a run, 3D included,
on a busy 2-core machine)."""

import numpy as np
import pytest

from lpsph import LpsphError
from lpsph.inputs.config import resolve
from lpsph.inputs.registry import names
from lpsph.inputs.scenes import SCENES, build_scene
from lpsph.run.simulate import simulate

SOLVERS = names()

# scene -> resolution; fluid particles at that resolution in the comment
RESOLUTION = {
    "dam_break_2d": "0.5",  # 1152
    "hydrostatic_2d": "1",  # 1200
    "jet_2d": "2",  # 800
    "water_drop_3d": "0.2",  # 897
    "double_dam_break_3d": "0.2",  # 720
    "drop_splash_3d": "0.15",  # 619
    "hydrostatic_3d": "0.4",  # 512
    "dam_break_3d": "0.2",  # 1000
    "elliptical_drop_2d": "0.5",  # 1264
    "periodic_box_2d": "1",  # 900
    "periodic_box_3d": "0.75",  # 1331
    "cavity_2d": "0.8",  # 1600
    "dam_break_buchner_2d": "0.5",  # 450
    "dam_break_lobovsky_3d": "0.5",  # 1000
    "taylor_green_2d": "0.8",  # 1600
    "poiseuille_2d": "1",  # 800
}
DT = 1e-5  # [s] the largest step: below every scene's WCSPH sound-speed limit at these resolutions
STEPS = 3


def test_every_scene_has_a_smoke_resolution():
    """A newly registered scene needs a resolution here; each gives 300-2000 fluid particles."""
    assert set(RESOLUTION) == set(SCENES)
    for name, res in RESOLUTION.items():
        assert 300 <= build_scene(name, res).n_fluid <= 2000, name


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("scene", list(RESOLUTION))
def test_three_steps(scene, solver):
    """Three steps of dt = 1e-5 s (the cap: no solver's own limit is smaller here), status
    complete, every recorded series finite, density errors finite and small, nobody lost."""
    over = {"solver": solver, "resolution": RESOLUTION[scene], "dt": DT, "t_end": STEPS * DT}
    if solver in ("lpsph", "ilpsph") and build_scene(scene, RESOLUTION[scene]).period is not None:
        with pytest.raises(LpsphError, match="periodic"):  # (docs/periodic.md)
            simulate(resolve(scene, over), None)
        return
    if solver in ("lpsph", "ilpsph"):
        over["lmax"] = "h"  # the far-field sum and the redistancing run too
    res = simulate(resolve(scene, over), None)
    assert res.status == "complete", res.reason
    ds = res.dataset
    assert res.steps == STEPS and ds.sizes["step"] == STEPS
    np.testing.assert_allclose(ds["dt"].values, DT, rtol=1e-9)
    for v in ds.data_vars:
        if v.startswith("sensor_pressure_"):  # a far wall's sensor: NaN until the fluid is there
            continue
        assert np.isfinite(ds[v].values).all(), v
    err = ds["density_error_max"].values
    assert (ds["density_error_mean"].values >= 0).all() and (err >= 0).all()
    assert err.max() < 0.1, err
    assert ds.attrs["particles_lost"] == 0
    assert np.isfinite(res.state.x).all() and res.state.n == build_scene(scene, RESOLUTION[scene]).n_fluid
