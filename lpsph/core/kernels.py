"""Cubic spline smoothing kernel (Monaghan 1992), 2D and 3D from one code path.

    q = r / h,  support radius 2h
    W(r, h) = sigma_d * { 1 - 1.5 q^2 + 0.75 q^3        0 <= q < 1
                        { 0.25 (2 - q)^3                1 <= q < 2
                        { 0                             q >= 2
    sigma_2 = 10 / (7 pi h^2)  [m^-2],   sigma_3 = 1 / (pi h^3)  [m^-3]

The gradient is written grad W(x_ij) = F(r) x_ij with F = (dW/dr) / r [m^-(d+2)], which
is finite at r = 0 (F(0) x_ij = 0 for the self pair).
"""

import math

import numpy as np

from lpsph._jit import njit


def sigma(h: float, dim: int) -> float:
    """Normalisation sigma_d of the cubic spline for smoothing length h [m]."""
    if dim == 2:
        return 10.0 / (7.0 * math.pi * h * h)
    if dim == 3:
        return 1.0 / (math.pi * h**3)
    raise ValueError(f"dim must be 2 or 3, got {dim}")


@njit(inline="always")
def w_cubic(r, inv_h, sig):
    """W(r) [m^-d] for distance r [m]; inv_h = 1/h [1/m]; sig = sigma_d [m^-d]."""
    q = r * inv_h
    if q < 1.0:
        return sig * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
    if q < 2.0:
        t = 2.0 - q
        return sig * 0.25 * t * t * t
    return 0.0


@njit(inline="always")
def f_cubic(r, inv_h, sig):
    """F(r) = (dW/dr)/r [m^-(d+2)], so that grad_i W_ij = F(r_ij) (x_i - x_j)."""
    q = r * inv_h
    if q < 1.0:
        return sig * inv_h * inv_h * (-3.0 + 2.25 * q)
    if q < 2.0:
        t = 2.0 - q
        return -0.75 * sig * inv_h * t * t / r
    return 0.0


@njit(inline="always")
def w_cubic_r2(r2, inv_h, sig):
    """W(r) of ``w_cubic`` from r^2 [m^2], as one select without early returns (the form of
    ``f_cubic_r2``), so that a density loop calling it vectorises: W(0) = sigma, 0 from 2h on."""
    q = math.sqrt(r2) * inv_h
    t = max(2.0 - q, 0.0)
    return sig * (1.0 - 1.5 * q * q + 0.75 * q * q * q) if q < 1.0 else 0.25 * sig * t * t * t


@njit(inline="always")
def f_cubic_r2(r2, inv_h, sig):
    """F(r) of ``f_cubic`` from r^2 [m^2], written as one select without early returns, so
    that a pair loop calling it vectorises (density_rate of IISPH/DFSPH: 2.2x faster than
    with f_cubic, 3D water drop, 1 thread). F(0) is finite (the self pair contributes
    F(0) * 0), F = 0 from 2h on."""
    q = math.sqrt(r2) * inv_h
    c = sig * inv_h * inv_h
    t = max(2.0 - q, 0.0)
    return c * (-3.0 + 2.25 * q) if q < 1.0 else -0.75 * c * t * t / q


# the NumPy-facing forms of w_cubic and f_cubic (tests, probes, analysis); two loops of the
# same shape rather than one taking the scalar kernel as an argument, which numba would
# compile as a first-class function call per element
@njit
def _w_array(r, h, sig):
    out = np.empty_like(r)
    inv_h = 1.0 / h
    for i in range(r.size):
        out.flat[i] = w_cubic(r.flat[i], inv_h, sig)
    return out


@njit
def _f_array(r, h, sig):
    out = np.empty_like(r)
    inv_h = 1.0 / h
    for i in range(r.size):
        out.flat[i] = f_cubic(r.flat[i], inv_h, sig)
    return out


def kernel_w(r, h: float, dim: int) -> np.ndarray:
    """Vectorised W(r) [m^-d] (for tests and setup code)."""
    r = np.ascontiguousarray(r, dtype=np.float64)
    return _w_array(r, float(h), sigma(h, dim))


def kernel_grad(dx, h: float, dim: int) -> np.ndarray:
    """grad W at offsets dx (..., d) [m] -> (..., d) [m^-(d+1)] (for tests and setup)."""
    dx = np.asarray(dx, dtype=np.float64)
    r = np.ascontiguousarray(np.sqrt((dx * dx).sum(-1)))
    f = _f_array(r, float(h), sigma(h, dim))
    return f[..., None] * dx
