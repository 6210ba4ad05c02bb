"""NumPy references for the solvers' own per-particle kernels: each against its docstring's
formula on random inputs that reach every branch (the clamps at 0, the unsolved particles)."""

import numpy as np
import pytest

from lpsph.solvers.dfsph import (
    advected_excess,
    masked_density_error,
    wall_gravity_rate,
    warm_start,
)
from lpsph.solvers.iisph import clear_unsolved, jacobi_coefficient, jacobi_update
from lpsph.solvers.lpsph import _increment
from lpsph.solvers.pcisph import pcisph_update_pressure
from lpsph.solvers.wcsph import tait, tait_signed

RHO0 = 1000.0
N = 600


@pytest.mark.parametrize("gamma", [7.0, 1.0, 16.0, 17.0, 7.5])
def test_tait_matches_numpy(gamma, rng):
    """p = max(B ((rho/rho0)^gamma - 1), 0) [Pa]: negative where expanded, clamped; the
    integral gammas up to 16 by repeated multiplication, the others by the power function."""
    rho = RHO0 * (1.0 + rng.uniform(-0.02, 0.02, N))
    B = 2.1e5
    p = np.full(N, -1.0)
    tait(rho, RHO0, B, gamma, p)
    ref = np.maximum(B * ((rho / RHO0) ** gamma - 1.0), 0.0)
    np.testing.assert_allclose(p, ref, rtol=1e-12, atol=1e-9)
    assert (p == 0).any() and (p > 0).any()
    # pressure_clamp off: the signed EOS, negative where expanded
    tait_signed(rho, RHO0, B, gamma, p)
    np.testing.assert_allclose(p, B * ((rho / RHO0) ** gamma - 1.0), rtol=1e-12, atol=1e-9)
    assert (p < 0).any() and (p > 0).any()


def test_pcisph_pressure_update_matches_numpy(rng):
    """p_i += delta (rho*_i - rho0), clamped at 0; in place (out = p) as the solver calls it."""
    p = rng.uniform(0.0, 50.0, N)
    rho_star = RHO0 * (1.0 + rng.uniform(-0.01, 0.01, N))
    delta = 3.7e3
    ref = np.maximum(p + delta * (rho_star - RHO0), 0.0)
    out = np.empty(N)
    pcisph_update_pressure(p, rho_star, RHO0, delta, -np.inf, out)
    np.testing.assert_allclose(out, p + delta * (rho_star - RHO0), rtol=1e-13, atol=1e-10)
    assert (out < 0).any()  # signed (p_min = -inf)
    pcisph_update_pressure(p, rho_star, RHO0, delta, 0.0, out)
    np.testing.assert_allclose(out, ref, rtol=1e-13, atol=1e-10)
    pcisph_update_pressure(p, rho_star, RHO0, delta, 0.0, p)
    np.testing.assert_array_equal(p, out)
    assert (out == 0).any() and (out > 0).any()


def test_jacobi_coefficient_update_and_unsolved_match_numpy(rng):
    """jacobi_coefficient: rho^2 / (s c), 0 where c = 0 or fewer than n_min neighbours;
    jacobi_update: max(p + omega (pred - rho0) coef, 0); clear_unsolved: value where coef = 0,
    the rest untouched."""
    c = rng.uniform(0.5, 2.0, N) * 1e9
    c[:20] = 0.0
    count = rng.integers(0, 40, N)
    rho = RHO0 * (1.0 + rng.uniform(-0.01, 0.01, N))
    s, n_min = 1e-6, 12
    coef = np.full(N, -1.0)
    jacobi_coefficient(c, rho, s, count, n_min, coef)
    ok = (c > 0) & (count >= n_min)
    ref = np.where(ok, rho * rho / (s * np.where(c > 0, c, 1.0)), 0.0)
    np.testing.assert_allclose(coef, ref, rtol=1e-13, atol=0.0)
    assert (coef == 0).sum() > 20 and (coef > 0).any()

    p = rng.uniform(0.0, 40.0, N)
    pred = RHO0 * (1.0 + rng.uniform(-0.01, 0.01, N))
    omega = 0.5
    out = np.empty(N)
    jacobi_update(p, pred, RHO0, coef, omega, 0.0, out)
    np.testing.assert_allclose(out, np.maximum(p + omega * (pred - RHO0) * coef, 0.0), rtol=1e-12,
                               atol=1e-9)
    assert (out == 0).any() and (out > 0).any()
    jacobi_update(p, pred, RHO0, coef, omega, -np.inf, out)  # signed pressure
    np.testing.assert_allclose(out, p + omega * (pred - RHO0) * coef, rtol=1e-12, atol=1e-9)
    assert (out < 0).any()

    vals = rng.normal(size=N)
    before = vals.copy()
    clear_unsolved(coef, 123.0, vals)
    np.testing.assert_array_equal(vals, np.where(coef == 0.0, 123.0, before))


def test_lpsph_increment_matches_numpy(rng):
    """v* += dt a, x* += dt^2 a, p_acc += p_inc, in place."""
    xs, vs, a = (rng.normal(size=(N, 3)) for _ in range(3))
    p_acc, p_inc = rng.uniform(0.0, 10.0, N), rng.normal(size=N)
    dt = 4e-3
    ref_x, ref_v, ref_p = xs + dt * dt * a, vs + dt * a, p_acc + p_inc
    _increment(xs, vs, a, dt, p_acc, p_inc)
    np.testing.assert_allclose(xs, ref_x, rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(vs, ref_v, rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(p_acc, ref_p, rtol=1e-15, atol=1e-15)


def test_dfsph_warm_start_kernels_match_numpy(rng):
    """warm_start: 0.5 min(stored, limit rho^2 / rho0) scale where cond > 0, else 0;
    advected_excess: rho + dt (rate_v - rho0 + dt rate_a) - rho0; wall_gravity_rate: g . G_b;
    masked_density_error: the compression error (two-sided: |rho - rho0| / rho0), 0 where
    coef = 0."""
    rho = RHO0 * (1.0 + rng.uniform(-0.02, 0.02, N))
    stored = rng.uniform(0.0, 0.5, N)
    cond = rng.normal(size=N)
    limit, scale = 2.5e-4, 1e6
    out = np.full(N, -1.0)
    warm_start(stored, limit, rho, RHO0, cond, scale, out)
    ref = np.where(cond > 0, 0.5 * np.minimum(stored, limit * rho**2 / RHO0) * scale, 0.0)
    np.testing.assert_allclose(out, ref, rtol=1e-14)
    assert (stored > limit * rho**2 / RHO0).any() and (out == 0).any() and (out > 0).any()

    rate_v = RHO0 + rng.normal(scale=5.0, size=N)
    rate_a = rng.normal(scale=1e3, size=N)
    dt = 1e-3
    out = np.empty(N)
    advected_excess(rho, rate_v, rate_a, RHO0, dt, out)
    np.testing.assert_allclose(out, rho + dt * (rate_v - RHO0 + dt * rate_a) - RHO0, rtol=1e-12,
                               atol=1e-9)

    gb = rng.normal(size=(N, 3))
    g = (0.0, -9.81, 0.5)
    wall_gravity_rate(gb, g, out)
    np.testing.assert_allclose(out, gb @ np.array(g), rtol=1e-13, atol=1e-13)

    coef = np.where(rng.uniform(size=N) < 0.2, 0.0, 1.0)
    masked_density_error(rho, RHO0, coef, False, out)
    np.testing.assert_allclose(out, np.where(coef != 0, np.maximum(rho - RHO0, 0) / RHO0, 0.0),
                               rtol=1e-13, atol=0)
    assert ((coef == 0) & (rho > RHO0)).any()  # a cleared compression
    masked_density_error(rho, RHO0, coef, True, out)  # two-sided (signed pressure)
    np.testing.assert_allclose(out, np.where(coef != 0, np.abs(rho - RHO0) / RHO0, 0.0),
                               rtol=1e-13, atol=0)
    assert ((coef != 0) & (rho < RHO0) & (out > 0)).any()
