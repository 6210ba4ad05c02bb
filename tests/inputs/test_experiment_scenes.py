"""The scenes built to an experiment's geometry (lpsph.inputs.experiment_scenes): sizes,
the sensors on the downstream wall, and their series in a run."""

import numpy as np
import pytest

from lpsph import LpsphError
from lpsph.inputs.config import resolve
from lpsph.inputs.scenes import build_scene
from lpsph.run.simulate import simulate


def test_buchner_column_tank_and_sensor():
    """Column 2H x H (H = 0.6 m) against x = 0, tank 5.366H, sensor at 0.2H on the far wall."""
    sc = build_scene("dam_break_buchner_2d")
    H = 0.6
    assert sc.dx == pytest.approx(H / 30) and sc.n_fluid == 60 * 30
    assert sc.x_fluid[:, 0].max() + sc.dx / 2 == pytest.approx(2 * H)
    assert sc.x_fluid[:, 1].max() + sc.dx / 2 == pytest.approx(H)
    assert sc.attrs["tank_length"] == pytest.approx(5.366 * H, abs=sc.dx / 2)
    np.testing.assert_allclose(sc.wall_sensors, [[sc.attrs["tank_length"], 0.2 * H]])
    np.testing.assert_allclose(sc.wall_sensor_normal, [-1.0, 0.0])
    # the far wall's first layer is half a spacing outside the sensor's wall face
    first = sc.x_boundary[sc.x_boundary[:, 0] > sc.attrs["tank_length"]][:, 0].min()
    assert first == pytest.approx(sc.attrs["tank_length"] + sc.dx / 2)


def test_lobovsky_sensors_on_the_downstream_centre_line():
    sc = build_scene("dam_break_lobovsky_3d", "1")
    L = sc.attrs["tank_length"]
    assert L == pytest.approx(1.61, abs=sc.dx / 2) and sc.attrs["tank_width"] == pytest.approx(0.15)
    np.testing.assert_allclose(sc.wall_sensors, [[L, y, 0.0] for y in (0.003, 0.015, 0.03, 0.08)])
    assert sc.x_fluid[:, 1].min() == pytest.approx(sc.dx / 2)  # the floor at y = 0
    np.testing.assert_allclose(sc.x_fluid[:, 2].mean(), 0.0, atol=1e-12)  # centred in z
    assert sc.x_fluid[:, 0].max() + sc.dx / 2 == pytest.approx(0.6)
    assert abs(sc.x_fluid[:, 2]).max() + sc.dx / 2 == pytest.approx(0.075)  # fills the width
    more = build_scene("dam_break_lobovsky_3d", "0.5", sensor_heights="0.05; 0.1")
    assert more.wall_sensors[:, 1].tolist() == [0.05, 0.1]
    with pytest.raises(LpsphError, match="outside the wall"):
        build_scene("dam_break_lobovsky_3d", "0.5", sensor_heights="0.9")


def test_a_run_records_the_sensors_with_their_probe_points():
    """A few steps at a coarse resolution: one sensor_pressure_<k> per sensor, a user probe
    beside them, the probe points dx/2 into the fluid; the sensor reads what a probe at its
    probe point reads."""
    sc = build_scene("dam_break_buchner_2d", "0.5", sensor_heights="0.12;0.3")
    over = {"solver": "wcsph", "resolution": "0.5", "t_end": 3e-4, "dt": 1e-4,
            "sensor_heights": "0.12;0.3", "probe_pressure": f"{sc.attrs['tank_length'] - sc.dx / 2},0.12"}
    ds = simulate(resolve("dam_break_buchner_2d", over), None).dataset
    assert ds.sizes["step"] == 3
    assert ds.attrs["sensor_pressure_1_position"] == f"{sc.attrs['tank_length']:g},0.3"
    x = float(ds.attrs["sensor_pressure_0_probe_point"].split(",")[0])
    assert x == pytest.approx(sc.attrs["tank_length"] - sc.dx / 2)
    assert ds.sensor_pressure_0.attrs["units"] == "Pa"
    np.testing.assert_array_equal(np.isnan(ds.sensor_pressure_0.values),
                                  np.isnan(ds.probe_pressure_0.values))
    assert np.isnan(ds.sensor_pressure_0.values).all()  # no water at the far wall yet
    assert "front_position" in ds


def test_sensor_reads_the_column_when_the_wall_is_wet():
    """The tank as long as the column, so the far wall's sensor at 0.2H is wet from the
    start: it reads exactly what a probe at its probe point (dx/2 into the fluid) reads, and
    over 0.15 s (the WCSPH column, started at p = 0, rings about its hydrostatic state)
    about the hydrostatic 0.8 rho0 g H (measured: 0.80)."""
    over = {"solver": "wcsph", "resolution": "0.5", "t_end": 0.15, "tank_length": 1.2,
            "alpha": 0.3, "probe_pressure": "1.18,0.12"}
    ds = simulate(resolve("dam_break_buchner_2d", over), None).dataset
    p = ds.sensor_pressure_0.values
    assert np.isfinite(p).all()
    np.testing.assert_array_equal(p, ds.probe_pressure_0.values)
    assert p.mean() / (1000 * 9.81 * 0.6) == pytest.approx(0.8, abs=0.15)
