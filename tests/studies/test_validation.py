"""Probes (pressure, surface height, dam-break front) and `lpsph validate` (quick mode)."""

import math
import re

import numpy as np
import pytest
import xarray as xr
from lpsph.cli.main import main

from lpsph import LpsphError
from lpsph.core.kernels import sigma
from lpsph.inputs import registry
from lpsph.inputs.config import resolve
from lpsph.run.probes import column_height, connected_front, shepard_pressure
from lpsph.studies.validate import (
    DELAY_RANGE,
    fit_delay,
    front_curve,
    front_metrics,
    load_experiment,
    run_validation,
)
from lpsph.sweep.spec import run_id

G, RHO0 = 9.81, 1000.0


# -- probe kernels on constructed states --------------------------------------------------

def _lattice(nx, ny, dx):
    xs = (np.arange(nx) + 0.5) * dx
    ys = (np.arange(ny) + 0.5) * dx
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    x = np.zeros((nx * ny, 3))
    x[:, 0], x[:, 1] = X.ravel(), Y.ravel()
    return x


def test_shepard_pressure_reads_linear_field_and_nan_outside():
    """On a lattice carrying p = rho0 g (D - y), the interpolated pressure inside the fluid
    equals the field: to rounding at a point of lattice symmetry (the Shepard sum reproduces a
    linear field where sum_j W_j (x - x_j) = 0), within 1e-3 at an off-lattice point
    (measured 1e-4); a point farther than 2h from every particle is NaN."""
    dx, h = 0.01, 0.012
    x = _lattice(40, 20, dx)
    D = 20 * dx
    p = RHO0 * G * (D - x[:, 1])
    rho = np.full(x.shape[0], RHO0)
    pts = np.array([[0.2, 0.1, 0.0], [0.205, 0.0731, 0.0], [0.2, D + 2.5 * h, 0.0]])
    out = np.empty(3)
    shepard_pressure(x, rho, p, RHO0 * dx * dx, pts, 1 / h, sigma(h, 2), 2 * h, out)
    assert out[0] == pytest.approx(RHO0 * G * (D - pts[0, 1]), rel=1e-9)
    assert out[1] == pytest.approx(RHO0 * G * (D - pts[1, 1]), rel=1e-3)
    assert math.isnan(out[2])


def test_height_and_front_kernels():
    dx, h = 0.01, 0.012
    x = _lattice(10, 30, dx)  # a column 0.1 m wide, 0.3 m high against x = 0
    out = np.empty(2)
    column_height(x, np.array([[0.05, 0, 0], [0.5, 0, 0]], float), h, dx / 2, out)
    assert out[0] == pytest.approx(0.3, abs=1e-12)
    assert math.isnan(out[1])
    assert connected_front(x, 0.0, 0.0, 2 * h, 2 * h, dx / 2) == pytest.approx(0.1, abs=1e-12)
    # a stray particle on the floor 5 cm ahead of the front does not move it; a close one does
    stray = np.vstack([x, [[0.15, 0.005, 0.0]]])
    assert connected_front(stray, 0.0, 0.0, 2 * h, 2 * h, dx / 2) == pytest.approx(0.1, abs=1e-12)
    near = np.vstack([x, [[0.115, 0.005, 0.0]]])
    assert connected_front(near, 0.0, 0.0, 2 * h, 2 * h, dx / 2) == pytest.approx(0.12, abs=1e-12)


# -- probes in a run ----------------------------------------------------------------------

@pytest.fixture(scope="module")
def quick_validation(tmp_path_factory):
    res = tmp_path_factory.mktemp("val")
    paths = run_validation(res, quick=True, threads=1)
    return res / "validation", paths


def test_pressure_probe_on_resting_tank(quick_validation):
    """The quick hydrostatic_2d run (dx = 2 cm, 300 particles, WCSPH alpha 0.3, 1 s): every
    mid-tank probe from 2.5 to 17.5 cm deep, averaged over the last quarter, reads rho0 g z
    within 10 % and their RMS within 6 % (measured below; the coarse, barely settled tank
    has particle noise and wall roughness; a wrong EOS or boundary force gives tens of
    percent). The surface probe reads the 10 rows of 2 cm within 1 cm."""
    import pandas as pd

    vdir, _ = quick_validation
    ds = xr.open_dataset(vdir / "runs" / "hydrostatic_2d_r0.5.nc")
    late = ds.time.values >= 0.75 * ds.time.values[-1]
    surf = float(ds.probe_height_0.values[late].mean())
    assert surf == pytest.approx(0.2, abs=0.01)
    errs = []
    for k in range(7):
        y = float(ds.attrs[f"probe_pressure_{k}_position"].split(",")[1])
        p = float(ds[f"probe_pressure_{k}"].values[late].mean())
        errs.append(p / (RHO0 * G * (surf - y)) - 1)
        v = ds[f"probe_pressure_{k}"]
        assert v.attrs["units"] == "Pa" and "Shepard" in v.attrs["long_name"]
    errs = np.array(errs)
    assert np.abs(errs).max() < 0.10, errs
    assert np.sqrt(np.mean(errs**2)) < 0.06, errs
    assert ds.probe_height_0.attrs["units"] == "m"
    assert "front_position" not in ds  # not a dam break
    assert re.fullmatch(r"[0-9a-f]{7,}(\+dirty)?|unknown", ds.attrs["lpsph_commit"])
    assert "CPUs" in ds.attrs["machine"]  # where it was made, as a sweep's runs record it
    hy = pd.read_csv(vdir / "hydrostatic.csv")  # the table agrees with the file
    assert hy[hy.scene == "hydrostatic_2d"].rel_error.values == pytest.approx(errs, rel=1e-9)
    ds.close()


def test_probe_options_checked():
    with pytest.raises(LpsphError, match="probe_pressure"):
        resolve("hydrostatic_2d", {"probe_pressure": "0.3,0.1,0.0"})  # 3 coordinates in 2D
    with pytest.raises(LpsphError, match="probe_height"):
        resolve("hydrostatic_3d", {"probe_height": "0.1"})  # 3D needs X,Z
    with pytest.raises(LpsphError, match="expected numbers"):
        resolve("hydrostatic_2d", {"probe_pressure": "a,b"})
    cfg = resolve("hydrostatic_2d", {"probe_pressure": " 0.30, 0.1 ;0.3,0.05; "})
    assert cfg.get("probe_pressure") == "0.3,0.1;0.3,0.05"


def test_run_id_counts_the_probes_also_when_unset():
    """The probe options enter the run id (the sweep cache key) at their default too: a run
    made before they existed has another id."""
    cfg = resolve("dam_break_2d", {"solver": "wcsph"})
    old = type(cfg)(cfg.scene, {k: v for k, v in cfg.params.items()
                                if k not in ("probe_pressure", "probe_height")}, cfg.scene_params)
    assert run_id(cfg) != run_id(old)
    assert run_id(resolve("dam_break_2d", {"probe_height": "0.5"})) != run_id(cfg)


def test_cli_probe_repeatable_and_bad_input(tmp_path, capsys):
    out = tmp_path / "r.nc"
    main(["-q", "run", "hydrostatic_2d", "--t-end", "0.002", "--resolution", "0.5", "-o", str(out),
          "--overwrite", "--probe-pressure", "0.3,0.1", "--probe-pressure", "0.3,0.05;0.3,0.28"])
    ds = xr.open_dataset(out)
    assert {"probe_pressure_0", "probe_pressure_1", "probe_pressure_2"} <= set(ds.data_vars)
    for k in range(3):
        assert ds[f"probe_pressure_{k}"].attrs["units"] == "Pa"
        assert ds[f"probe_pressure_{k}"].dims == ("step",)
    assert ds.attrs["probe_pressure_0_position"] == "0.3,0.1"
    assert "CPUs" in ds.attrs["machine"] and ds.attrs["lpsph_commit"]  # lpsph run records it
    assert np.isnan(ds.probe_pressure_2.values).all()  # 8 cm above the water
    assert np.isfinite(ds.probe_pressure_0.values).all()
    ds.close()
    with pytest.raises(SystemExit) as e:
        main(["run", "hydrostatic_2d", "--probe-pressure", "1", "-o", str(tmp_path / "x.nc")])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("Error:")


def test_hydrostatic_runs_every_solver_and_names_it(tmp_path):
    """The full part runs WCSPH (alpha 0.3) first, then every other registered solver at its
    defaults; a row names its solver and its run file (a short PBF run: the tank stays put)."""
    from lpsph.studies.validate import HYDRO, hydro_solvers, hydrostatic

    every = hydro_solvers()
    assert every[0] == ("WCSPH (alpha 0.3)", HYDRO) and hydro_solvers(every=False) == every[:1]
    assert sorted(p["solver"] for _, p in every) == sorted(registry.solvers())
    rows, sm = hydrostatic("hydrostatic_2d", "0.5", 0.05, tmp_path, 1, None, "PBF",
                           {"solver": "pbf"})
    assert (tmp_path / "hydrostatic_2d_pbf_r0.5.nc").is_file()
    assert sm["solver"] == "PBF" and {r["solver"] for r in rows} == {"PBF"}
    assert sm["status"] == "complete" and sm["v_max_over_sqrt_2gD"] < 0.2


def test_validation_outputs_produced(quick_validation):
    import pandas as pd

    vdir, paths = quick_validation
    for name in ("hydrostatic.csv", "hydrostatic.md", "surge_front.csv", "surge_front.md",
                 "surge_front.png", "surge_front.pdf", "surge_front_series.csv"):
        assert (vdir / name).is_file() and (vdir / name).stat().st_size > 0
    df = pd.read_csv(vdir / "surge_front.csv")
    assert list(df.method) == [r.label for r in registry.solvers().values()]  # every solver
    assert (df.status == "complete").all()
    assert np.isfinite(df.rms_dZ).all() and (df.points >= 4).all()
    # every solver: the deviation raw and after fitting a start delay (never worse: T0 = 0
    # is among the delays tried), the delay in T and in seconds, what the run rests on
    assert df.delay_T.between(*DELAY_RANGE).all()
    assert (df.rms_dZ_fitted <= df.rms_dZ + 1e-12).all() and (df.points_fitted >= df.points).all()
    a = 0.323  # the column width [m] at every resolution of the default scene
    np.testing.assert_allclose(df.delay_s, df.delay_T / np.sqrt(2 * G / a), rtol=1e-3)
    for col in ("wall_penetrations", "steps_stalled", "error_max_peak_pct", "T_far_wall"):
        assert col in df, col
    md = (vdir / "surge_front.md").read_text()
    assert "delay_T" in md and "far wall" in md
    hy = pd.read_csv(vdir / "hydrostatic.csv")
    assert set(hy.scene) == {"hydrostatic_2d", "hydrostatic_3d"}
    assert np.isfinite(hy.rel_error).all()


def test_front_grows_and_stays_near_experiment(quick_validation):
    """dam_break_2d at resolution 0.5 (24 particles across): the front never moves back by more
    than dx/2 (measured: it never moves back), grows from a to beyond 2.4 a by T = 2, and
    stays within 0.5 a of Koshizuka & Oka for every solver (measured max 0.31-0.34: the
    simulated front leads the experiment, whose gate took time to lift)."""
    vdir, _ = quick_validation
    exp = load_experiment()
    for f in sorted((vdir / "runs").glob("dam_break_2d_*.nc")):
        ds = xr.open_dataset(f)
        a, dx = ds.attrs["column_width"], ds.attrs["dx"]
        for key in ("column_width", "column_height", "tank_width", "tank_height"):
            assert ds.attrs[key] > 0
        assert ds.front_position.attrs["units"] == "m"
        xf = ds.front_position.values
        assert np.isfinite(xf).all()
        assert np.diff(xf).min() >= -0.5 * dx, f.name
        assert xf[0] == pytest.approx(a, abs=dx)
        assert xf[-1] / a > 2.4
        rms, mx, n, _, _ = front_metrics(ds.time.values, xf, a, exp)
        assert n >= 4 and mx < 0.5, (f.name, mx)
        ds.close()


def test_validate_cli_bad_input(tmp_path, capsys):
    for args in (["--resolution", "-1"], ["--study", "resolution", "--study-resolutions", "1"]):
        with pytest.raises(SystemExit) as e:
            main(["validate", *args, "--results", str(tmp_path)])
        assert e.value.code == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("Error:")


def _shifted_experiment(delay, t_end_T, z_wall=None, n=400):
    """A simulated front that is the experiment moved earlier by DELAY (in T): it reaches
    each Z of the experiment DELAY sooner; held at z_wall once there. (t, x_f) for a = 1."""
    exp = load_experiment()
    T = np.linspace(0.0, t_end_T, n)
    Z = np.interp(T + delay, exp[:, 0], exp[:, 1],
                  right=exp[-1, 1] + (T[-1] + delay - exp[-1, 0]) * 2.0)
    if z_wall is not None:
        Z = np.minimum(Z, z_wall)
    return T / math.sqrt(2 * G), Z


def test_delay_fit_recovers_a_known_start_delay():
    """A front that leads the experiment by a constant 0.3 in T deviates from it as run, and
    the fit finds the delay and leaves almost no deviation; a front without delay fits 0."""
    exp = load_experiment()
    t, xf = _shifted_experiment(0.3, 3.2)
    rms, mx, n, T, Z = front_metrics(t, xf, 1.0, exp)
    assert rms > 0.1 and n == len(exp) - 1
    delay, rms_f, mx_f, n_f = fit_delay(T, Z, exp)
    assert delay == pytest.approx(0.3, abs=0.01)
    assert rms_f < 0.02 < rms and mx_f < mx and n_f >= n
    t0, x0 = _shifted_experiment(0.0, 3.2)
    _, _, _, T0, Z0 = front_metrics(t0, x0, 1.0, exp)
    assert fit_delay(T0, Z0, exp)[0] == pytest.approx(0.0, abs=0.01)


def test_comparison_stops_at_the_far_wall():
    """Once the simulated front reaches the far wall (Z = 4 here) it cannot move on while the
    experiment's can: the comparison ends there (fewer points), and the time is reported."""
    exp = load_experiment()
    t, xf = _shifted_experiment(0.6, 3.2, z_wall=4.0)
    T, Z, t_wall = front_curve(t, xf, 1.0, z_stop=4.0 - 1e-9)
    assert Z[-1] >= 4.0 - 1e-9 and np.all(Z[:-1] < 4.0 - 1e-9)
    assert t_wall == pytest.approx(T[-1]) and t_wall < 3.2
    _, _, n_all, _, _ = front_metrics(t, xf, 1.0, exp)
    _, _, n_wall, _, _ = front_metrics(t, xf, 1.0, exp, z_stop=4.0 - 1e-9)
    assert n_wall < n_all and exp[n_wall, 0] <= t_wall < exp[n_wall + 1, 0]
    assert math.isnan(front_curve(t, xf, 1.0, z_stop=5.0)[2])  # never reached
