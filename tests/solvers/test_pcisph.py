"""PCISPH (Solenthaler & Pajarola 2009): delta, convergence, hydrostatics, momentum, CLI."""

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner
from lpsph.cli.main import cli

from lpsph.core.state import State, make_fluid
from lpsph.inputs.config import resolve
from lpsph.inputs.scenes import Scene
from lpsph.run.simulate import simulate
from lpsph.solvers import make_solver
from lpsph.solvers.pcisph import pcisph_delta


def _delta_numpy(dx, h, dim, dt, m, rho0):
    """Independent evaluation: explicit neighbour loop with the closed-form spline gradient."""
    sig = 10 / (7 * np.pi * h * h) if dim == 2 else 1 / (np.pi * h**3)
    gsum = np.zeros(dim)
    gsq = 0.0
    k = int(np.ceil(2 * h / dx))
    for idx in np.ndindex(*([2 * k + 1] * dim)):
        xj = (np.array(idx) - k) * dx
        r = np.linalg.norm(xj)
        if r == 0 or r >= 2 * h:
            continue
        q = r / h
        dwdq = sig * (-3 * q + 2.25 * q * q) if q < 1 else -0.75 * sig * (2 - q) ** 2
        g = dwdq / h * (-xj) / r
        gsum += g
        gsq += g @ g
    beta = 2 * (dt * m / rho0) ** 2
    return -1.0 / (beta * (-gsum @ gsum - gsq))


@pytest.mark.parametrize("dim,hdx", [(2, 1.0), (2, 1.2), (3, 1.0), (3, 1.2)])
def test_delta_matches_numpy(dim, hdx):
    dx, dt, rho0 = 0.01, 1e-3, 1000.0
    m = rho0 * dx**dim
    assert pcisph_delta(dx, hdx * dx, dim, dt, m, rho0) == pytest.approx(
        _delta_numpy(dx, hdx * dx, dim, dt, m, rho0), rel=1e-10)


def _block_scene(n=12, dx=0.01, squeeze=0.97, v=None):
    k = (np.arange(n) - n / 2) * dx * squeeze
    x = np.stack(np.meshgrid(k, k, indexing="ij"), -1).reshape(-1, 2)
    return Scene("block", 2, dx, 1.2 * dx, x, np.zeros((0, 2)), height=0.2,
                 domain_lo=np.array([-1.0, -1.0]), domain_hi=np.array([1.0, 1.0]),
                 v_fluid=v(x) if v else None)


def _solver_for(scene, **params):
    cfg = resolve("hydrostatic_2d", {"solver": "pcisph", "gravity": 0.0, **params})
    fl = make_fluid(scene, 1000.0, 0.0)
    st = State(scene, fl)
    s = make_solver(cfg, fl, scene)
    s.initialize(st)
    return s, st


def test_compressed_block_converges_below_eta():
    """A free block squeezed to 2 % compression. (At 3 % the iteration itself diverges after
    ~10 iterations with relaxation 1; relaxation 0.5 converges: reported in the notes.)"""
    sc = _block_scene(squeeze=0.99)
    s, st = _solver_for(sc, eta=0.01, error_norm="max", max_iterations=200)
    info = s.step(st, 1e-3, trace=True)
    tr = np.array(info.convergence)
    assert tr[0, 1] > 0.015  # it starts compressed
    assert info.density_error_max <= 0.01
    assert not info.hit_cap


def test_isolated_blob_conserves_momentum():
    sc = _block_scene(squeeze=0.98, v=lambda x: np.stack([np.sin(30 * x[:, 1]),
                                                           np.cos(20 * x[:, 0])], 1) * 0.5)
    s, st = _solver_for(sc, eta=0.01)
    p0 = st.v.sum(0).copy()
    for _ in range(20):
        s.step(st, 1e-3)
    np.testing.assert_allclose(st.v.sum(0), p0, atol=1e-9 * len(st.v))


@pytest.mark.parametrize("norm", ["max", "mean"])
def test_hydrostatic_error_at_most_eta_when_not_capped(norm):
    cfg = resolve("hydrostatic_2d", {"solver": "pcisph", "dt": 1e-3, "t_end": 0.3,
                                     "error_norm": norm, "width": 0.2})
    r = simulate(cfg, None)
    assert r.status == "complete"
    ds = r.dataset
    e = ds[f"density_error_{norm}"].values
    ok = ds.hit_max_iterations.values == 0
    assert ok.mean() > 0.9
    assert (e[ok] <= 0.01 + 1e-12).all()
    assert (ds.iterations.values >= 1).all()


def test_cli_convergence_trace(tmp_path):
    out = tmp_path / "pci.nc"
    res = CliRunner().invoke(cli, ["run", "dam_break_2d", "--solver", "pcisph", "--dt", "1e-3",
                                   "--eta", "0.01", "--t-end", "0.02", "--resolution", "0.5",
                                   "--convergence-at", "0,0.01", "--out", str(out)])
    assert res.exit_code == 0, res.output
    ds = xr.open_dataset(out)
    assert ds.sizes["step_sel"] == 2
    assert list(ds.convergence_time.values) == pytest.approx([0.0, 0.01])
    for k in range(2):
        tr = ds.convergence_max.values[k]
        tr = tr[np.isfinite(tr)]
        n_it = int(ds.iterations.values[int(ds.step_sel.values[k])])
        assert len(tr) == n_it + 1
        assert tr[-1] == pytest.approx(float(ds.density_error_max.values[int(ds.step_sel[k])]))
    assert ds.convergence_mean.attrs["units"] == "1"
    assert int(ds.hit_max_iterations.sum()) == 0
    assert ds.attrs["delta"] > 0
