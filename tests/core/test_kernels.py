"""Cubic spline kernel: normalisation, gradient sum on a lattice, compact support (2D, 3D)."""

import numpy as np
import pytest
from scipy import integrate

from lpsph.core.kernels import kernel_grad, kernel_w, sigma


@pytest.mark.parametrize("dim", [2, 3])
def test_normalisation(dim):
    h = 0.7
    if dim == 2:
        val, _ = integrate.quad(lambda r: kernel_w(np.array([r]), h, 2)[0] * 2 * np.pi * r, 0, 2 * h)
    else:
        val, _ = integrate.quad(lambda r: kernel_w(np.array([r]), h, 3)[0] * 4 * np.pi * r * r,
                                0, 2 * h)
    assert val == pytest.approx(1.0, rel=1e-8)


@pytest.mark.parametrize("dim", [2, 3])
def test_compact_support_and_positivity(dim):
    h = 0.1
    r = np.linspace(0, 3 * h, 301)
    w = kernel_w(r, h, dim)
    assert (w[r >= 2 * h] == 0).all()
    assert (w[r < 2 * h] > 0).all()
    assert w[0] == pytest.approx(sigma(h, dim))
    assert np.all(np.diff(w) <= 1e-12)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("h_over_dx", [1.0, 1.2, 1.5])
def test_gradient_sum_on_lattice_vanishes(dim, h_over_dx):
    dx = 0.01
    h = h_over_dx * dx
    k = np.arange(-4, 5) * dx
    pts = np.stack(np.meshgrid(*([k] * dim), indexing="ij"), -1).reshape(-1, dim)
    g = kernel_grad(-pts, h, dim)
    assert np.abs(g.sum(0)).max() < 1e-9 * np.abs(g).max()


@pytest.mark.parametrize("dim", [2, 3])
def test_gradient_matches_finite_difference(dim, rng):
    h = 0.05
    for _ in range(20):
        x = rng.uniform(-2 * h, 2 * h, dim)
        r = np.linalg.norm(x)
        eps = 1e-7
        fd = np.zeros(dim)
        for k in range(dim):
            e = np.zeros(dim)
            e[k] = eps
            fd[k] = (kernel_w(np.array([np.linalg.norm(x + e)]), h, dim)[0]
                     - kernel_w(np.array([np.linalg.norm(x - e)]), h, dim)[0]) / (2 * eps)
        g = kernel_grad(x[None, :], h, dim)[0]
        if r > 1e-3 * h:
            np.testing.assert_allclose(g, fd, rtol=1e-4, atol=1e-6 * sigma(h, dim) / h)


@pytest.mark.parametrize("dim", [2, 3])
def test_f_cubic_r2_equals_f_cubic(dim):
    """The select form F(r^2) used by vectorised loops is f_cubic, finite at r = 0 and 0 from
    2h on (a Verlet list holds pairs beyond the support)."""
    from numba import njit

    from lpsph.core.kernels import f_cubic, f_cubic_r2

    h = 0.013
    sig = sigma(h, dim)
    both = njit(lambda r: (f_cubic(r, 1.0 / h, sig), f_cubic_r2(r * r, 1.0 / h, sig)))
    for r in np.concatenate([np.linspace(1e-6 * h, 2.6 * h, 523), [h, 2 * h, 3 * h]]):
        a, b = both(r)
        assert b == pytest.approx(a, rel=1e-12, abs=1e-12 * abs(both(h)[0])), r
    scale = abs(both(h)[0])
    assert np.isfinite(both(0.0)[1]) and abs(both(2 * h)[1]) <= 1e-12 * scale  # (rounding of q)
    assert both(2.5 * h)[1] == 0.0 and both(3 * h)[1] == 0.0


@pytest.mark.parametrize("dim", [2, 3])
def test_w_cubic_r2_equals_w_cubic(dim):
    """The select form W(r^2) of the vectorised density loops is w_cubic: W(0) = sigma, 0 from
    2h on (a Verlet list holds pairs beyond the support)."""
    from numba import njit

    from lpsph.core.kernels import w_cubic, w_cubic_r2

    h = 0.013
    sig = sigma(h, dim)
    both = njit(lambda r: (w_cubic(r, 1.0 / h, sig), w_cubic_r2(r * r, 1.0 / h, sig)))
    for r in np.concatenate([[0.0], np.linspace(1e-6 * h, 2.6 * h, 523), [h, 2 * h, 3 * h]]):
        a, b = both(r)
        assert b == pytest.approx(a, rel=1e-12, abs=1e-14 * sig), r
    assert both(0.0)[1] == sig and both(2.5 * h)[1] == 0.0
