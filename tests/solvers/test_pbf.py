"""Position Based Fluids: its kernels against NumPy, its step against what the method
promises (the constraint projected, the density error driven below eta), and its walls."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from lpsph import LpsphError
from lpsph.core.kernels import kernel_grad, kernel_w
from lpsph.core.state import State, make_fluid
from lpsph.inputs.config import resolve
from lpsph.inputs.scenes import build_scene
from lpsph.run.loop import setup
from lpsph.run.simulate import simulate
from lpsph.solvers import make_solver
from lpsph.solvers.pbf import pbf_apply, pbf_displacement, pbf_lambda

RHO0 = 1000.0


def _cloud(jitter=0.15, squeeze=0.97, seed=5):
    """A 2D tank at rest, jittered and squeezed towards its centre (compressed: C_i > 0 for
    most particles, 0 for some), with its lists and walls."""
    sc = build_scene("hydrostatic_2d", "0.5")
    fl = make_fluid(sc, RHO0, 9.81)
    st = State(sc, fl)
    rng = np.random.default_rng(seed)
    c = st.x.mean(0)
    st.x[:, :2] = c[:2] + squeeze * (st.x[:, :2] - c[:2])
    st.x[:, :2] += rng.normal(scale=jitter * fl.dx, size=(st.n, 2))
    st.update_neighbors()
    return sc, fl, st


def _numpy_terms(st, fl):
    """rho, grad W_if (n, n, 2) and grad W_ib (n, nb, 2) by brute force."""
    x, xb = st.x[:, :2], st.xb[:, :2]
    dff = x[:, None, :] - x[None, :, :]
    dfb = x[:, None, :] - xb[None, :, :]
    rho = fl.mass * kernel_w(np.linalg.norm(dff, axis=2), fl.h, 2).sum(1) \
        + kernel_w(np.linalg.norm(dfb, axis=2), fl.h, 2) @ st.psi
    gf = kernel_grad(dff.reshape(-1, 2), fl.h, 2).reshape(dff.shape)
    gb = kernel_grad(dfb.reshape(-1, 2), fl.h, 2).reshape(dfb.shape)
    return rho, gf, gb


@pytest.mark.parametrize("bfac", [1.0, 2.0])
def test_pbf_lambda_and_displacement_match_numpy(bfac):
    sc, fl, st = _cloud()
    rho, gf, gb = _numpy_terms(st, fl)
    C = np.maximum(rho / RHO0 - 1.0, 0.0)
    assert (C > 0).any() and (C == 0).any()  # both branches
    grad_i = (fl.mass * gf.sum(1) + np.einsum("b,ibk->ik", st.psi, gb)) / RHO0
    sq = ((fl.mass / RHO0) ** 2 * (gf**2).sum(2)).sum(1) + (grad_i**2).sum(1)
    eps = 1e-6
    lam_ref = -C / (sq + eps)
    walls = st.walls(np.zeros(st.n_wall), 0.0, bfac)
    lam = np.full(st.n, 7.0)
    pbf_lambda(st.x, rho, st.nf, walls, fl.consts, RHO0, eps, True, lam)  # bilateral
    np.testing.assert_allclose(lam, -(rho / RHO0 - 1.0) / (sq + eps), rtol=1e-9, atol=1e-14)
    assert (lam > 0).any()  # an expanded particle pulled in (signed pressure)
    pbf_lambda(st.x, rho, st.nf, walls, fl.consts, RHO0, eps, False, lam)
    np.testing.assert_allclose(lam, lam_ref, rtol=1e-9, atol=1e-14)
    dx_ref = (fl.mass * ((lam[:, None] + lam[None, :])[:, :, None] * gf).sum(1)
              + bfac * lam[:, None] * np.einsum("b,ibk->ik", st.psi, gb)) / RHO0
    dx = np.full((st.n, 3), 9.0)
    pbf_displacement(st.x, lam, st.nf, walls, fl.consts, RHO0, dx)
    np.testing.assert_allclose(dx[:, :2], dx_ref, rtol=1e-9, atol=1e-12 * np.abs(dx_ref).max())
    assert np.all(dx[:, 2] == 0.0)


def test_pbf_apply_matches_numpy(rng):
    n = 50
    xs, vs, dx = (rng.normal(size=(n, 3)) for _ in range(3))
    acc, p, lam = rng.normal(size=(n, 3)), rng.normal(size=n), rng.normal(size=n)
    ref = (xs + dx, vs + dx / 2e-3, acc + dx, p + (-RHO0 / 4e-6) * lam)
    pbf_apply(xs, vs, dx, lam, 1.0 / 2e-3, -RHO0 / 4e-6, acc, p)
    for got, want in zip((xs, vs, acc, p), ref, strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-12)


def test_the_iterations_lower_the_compression_until_eta():
    """A uniformly squeezed block (3 % compressed): each projection lowers the mean
    compression (the Jacobi step of the linearised constraint); the interior, where a uniform
    lambda moves nothing, relaxes from the free surface inwards, one neighbourhood per
    iteration, so the max does not fall with every iteration; the step iterates until the max meets
    eta."""
    sc, fl, st = _cloud(jitter=0.0, squeeze=0.985)
    cfg = resolve("hydrostatic_2d", {"solver": "pbf", "resolution": "0.5", "gravity": 0.0,
                                     "max_iterations": 50})
    solver = make_solver(cfg, fl, sc)
    solver.initialize(st)
    solver.prepare(st)
    stop, _ = solver.predict(st, 1e-3, 1, 50, False)
    errs = [solver.errors(solver.rho_star)]
    for _ in range(6):
        solver.correct(st, 1e-3)
        errs.append(solver.errors(solver.rho_star))
    means, maxes = np.array(errs).T
    assert maxes[0] > 0.02 and np.all(np.diff(means) < 0) and means[-1] < 0.3 * means[0]
    sc, fl, st = _cloud(jitter=0.0, squeeze=0.985)
    solver.initialize(st)
    info = solver.step(st, 1e-3)
    assert info.density_error_max <= 0.01 and 1 <= info.iterations < 50 and not info.hit_cap
    assert st.p.max() > 0 and st.p.min() >= 0  # the equivalent pressure of the corrections


def test_pbf_keeps_a_resting_tank_as_calm_as_pcisph_on_the_same_walls(tmp_path):
    """A resting tank, 0.3 s: every step meets eta, nothing is lost, and the velocities
    stirred up (the Akinci walls of both, measured: PBF 0.11 m/s rms, PCISPH 0.095) stay
    within 1.5 times PCISPH's with the same walls; with its default extrapolated (Adami) walls
    PCISPH stays at less than half of that (measured 0.03 m/s): the walls, not PBF, set it."""
    rms = {}
    for solver, walls in (("pbf", "auto"), ("pcisph", "akinci"), ("pcisph", "adami")):
        cfg = resolve("hydrostatic_2d", {"solver": solver, "t_end": 0.3, "resolution": "0.5",
                                         "wall_pressure": walls})
        res = simulate(cfg, tmp_path / f"{solver}-{walls}.nc")
        assert res.status == "complete"
        with xr.open_dataset(tmp_path / f"{solver}-{walls}.nc") as ds:
            assert float(ds.density_error_max.max()) <= 0.01 + 1e-12  # eta, max norm
            assert int(ds.hit_max_iterations.sum()) == 0
            assert int(ds.particles_lost[-1]) == 0
            mass = res.solver.fluid.mass * res.state.n
            rms[solver, walls] = float(np.sqrt(2.0 * ds.kinetic_energy.values[-1] / mass))
    assert 0.0 < rms["pbf", "auto"] <= 1.5 * rms["pcisph", "akinci"], rms
    assert rms["pcisph", "adami"] < 0.5 * rms["pcisph", "akinci"], rms


def test_pbf_walls_carry_no_pressure():
    with pytest.raises(LpsphError, match="pbf: wall_pressure must be akinci or mirrored"):
        setup(resolve("hydrostatic_2d", {"solver": "pbf", "wall_pressure": "adami",
                                         "resolution": "0.5"}))
    run = setup(resolve("hydrostatic_2d", {"solver": "pbf", "resolution": "0.5"}))
    assert run.solver.wall_model == "akinci"
