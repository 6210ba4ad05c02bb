"""SPH operators against slow NumPy references, lattice density, boundary volumes."""

import numpy as np
import pytest

from lpsph.core import sph
from lpsph.core.bundles import constants, no_walls
from lpsph.core.kernels import kernel_grad, kernel_w, sigma
from lpsph.core.neighbors import neighbor_lists
from lpsph.core.state import State, make_fluid
from lpsph.inputs.config import resolve
from lpsph.inputs.scenes import build_scene
from lpsph.solvers import make_solver


def _jittered(dim, rng, n=8, dx=0.01):
    k = np.arange(n) * dx
    g = np.stack(np.meshgrid(*([k] * dim), indexing="ij"), -1).reshape(-1, dim)
    return g + rng.normal(0, 0.1 * dx, g.shape), dx


@pytest.mark.parametrize("dim", [2, 3])
def test_density_and_pressure_match_numpy(dim, rng):
    x, dx = _jittered(dim, rng)
    h = 1.2 * dx
    xs, _, nb = neighbor_lists(x, 2 * h)
    n = len(xs)
    m = 1000 * dx**dim
    consts = constants(m, h, sigma(h, dim), dim)
    rho = np.empty(n)
    sph.density_summation(xs, nb, no_walls(n), consts, rho)
    ref = np.array([(m * kernel_w(np.linalg.norm(xs[i] - xs, axis=1), h, dim)).sum()
                    for i in range(n)])
    np.testing.assert_allclose(rho, ref, rtol=1e-12)
    p = rng.uniform(0, 1e3, n)
    a = np.empty((n, 3))
    sph.pressure_accel(xs, rho, p, nb, no_walls(n), consts, a)
    ref = np.zeros((n, 3))
    for i in range(n):
        g = kernel_grad(xs[i, :dim] - xs[:, :dim], h, dim)
        ref[i, :dim] = -(m * (p[i] / rho[i] ** 2 + p / rho**2)[:, None] * g).sum(0)
    np.testing.assert_allclose(a, ref, atol=1e-10 * np.abs(ref).max())
    # momentum conservation of the fluid-fluid pressure force
    assert np.abs((m * a).sum(0)).max() < 1e-10 * np.abs(m * a).max() * n


@pytest.mark.parametrize("dim,hdx", [(2, 1.0), (2, 1.2), (3, 1.0), (3, 1.2)])
def test_interior_lattice_density_is_rho0(dim, hdx):
    dx = 0.01
    k = np.arange(9) * dx
    x = np.stack(np.meshgrid(*([k] * dim), indexing="ij"), -1).reshape(-1, dim)
    h = hdx * dx
    xs, order, nb = neighbor_lists(x, 2 * h)
    n = len(xs)
    rho = np.empty(n)
    sph.density_summation(xs, nb, no_walls(n), constants(1000 * dx**dim, h, sigma(h, dim), dim),
                          rho)
    centre = np.argmin(np.linalg.norm(xs[:, :dim] - 4 * dx, axis=1))
    assert rho[centre] == pytest.approx(1000.0, rel=5e-3)


@pytest.mark.parametrize("boundary,tol", [("filled", 5e-3)])
def test_rest_density_next_to_wall_and_corner(boundary, tol):
    sc = build_scene("dam_break_2d", resolution="0.5", boundary=boundary)
    cfg = resolve("dam_break_2d", {"resolution": "0.5", "boundary": boundary})
    fl = make_fluid(sc, 1000.0, 9.81)
    st = State(sc, fl)
    s = make_solver(cfg, fl, sc)
    s.initialize(st)
    s.prepare(st)
    dx = sc.dx
    x = st.x
    floor = (x[:, 1] < dx) & (x[:, 0] > 3 * dx) & (x[:, 0] < sc.attrs["column_width"] - 3 * dx)
    wall = (x[:, 0] < dx) & (x[:, 1] > 3 * dx) & (x[:, 1] < sc.attrs["column_height"] - 3 * dx)
    corner = (x[:, 0] < dx) & (x[:, 1] < dx)
    for sel in (floor, wall, corner):
        assert sel.any()
        assert np.abs(st.rho[sel] / 1000.0 - 1).max() < tol


def test_akinci_single_layer_overcounts_as_documented():
    sc = build_scene("dam_break_2d", resolution="0.5", boundary="akinci")
    cfg = resolve("dam_break_2d", {"resolution": "0.5", "boundary": "akinci"})
    fl = make_fluid(sc, 1000.0, 9.81)
    st = State(sc, fl)
    s = make_solver(cfg, fl, sc)
    s.initialize(st)
    s.prepare(st)
    corner = (st.x[:, 0] < sc.dx) & (st.x[:, 1] < sc.dx)
    assert st.rho[corner].max() > 1050.0  # the over-count of one-layer volumes on several layers


def _half_plane_row(k, rows, dx, h, m, rho_sum=None):
    """On a 2D square lattice filling y <= 0 (x unbounded), at row k below the surface: the
    summation density sum_j m W_kj, or with the rows' summation densities rho_sum the
    Shepard density sum_j m W_kj / sum_j (m / rho_j) W_kj [kg/m^3]."""
    off = np.arange(-3, 4) * dx  # the columns within 2h = 2.4 dx
    num = den = 0.0
    for j in range(rows):
        w = kernel_w(np.hypot(off, (j - k) * dx), h, 2).sum()
        num += m * w
        if rho_sum is not None:
            den += m / rho_sum[j] * w
    return num if rho_sum is None else num / den


def test_shepard_density_smooths_the_free_surface_deficit_without_cancelling_it():
    """The Randles-Libersky two-pass density on a 2D half-plane lattice at h = 1.2 dx (no
    walls): the surface row's summation density 0.785 rho0 rises to 0.833 rho0 only, and the
    row below falls from 0.996 to 0.943 rho0 (the light surface particles enter its kernel
    mean), as ``sph.density_shepard`` says. Kernels against the NumPy lattice sums over the
    half-plane (x unbounded: 60 columns, the middle ones read)."""
    dx, h, rho0, dim = 0.01, 0.012, 1000.0, 2
    m = rho0 * dx * dx
    cols, rows = 60, 12
    xx, yy = np.meshgrid(np.arange(cols) * dx, -np.arange(rows) * dx, indexing="ij")
    x = np.stack([xx.ravel(), yy.ravel()], axis=1)
    xs, order, nb = neighbor_lists(x, 2 * h)
    n = len(xs)
    consts = constants(m, h, sigma(h, dim), dim)
    rho_sum, rho_shep = np.empty(n), np.empty(n)
    sph.density_summation(xs, nb, no_walls(n), consts, rho_sum)
    sph.density_shepard(xs, rho_sum, nb, consts, rho_shep)
    mid = np.abs(xs[:, 0] - 0.5 * (cols - 1) * dx) < 10 * dx
    row = np.rint(-xs[:, 1] / dx).astype(int)

    # NumPy: the half-plane's row sums (rows k = 0, 1, ... below the surface, x unbounded)
    ref_sum = np.array([_half_plane_row(k, rows, dx, h, m) for k in range(rows)])
    ref_shep = np.array([_half_plane_row(k, rows, dx, h, m, ref_sum) for k in range(3)])
    for k in range(3):
        np.testing.assert_allclose(rho_sum[mid & (row == k)], ref_sum[k], rtol=1e-12)
        np.testing.assert_allclose(rho_shep[mid & (row == k)], ref_shep[k], rtol=1e-12)
    assert ref_sum[0] / rho0 == pytest.approx(0.785, abs=5e-4)
    assert ref_shep[0] / rho0 == pytest.approx(0.833, abs=5e-4)
    assert ref_sum[1] / rho0 == pytest.approx(0.996, abs=5e-4)
    assert ref_shep[1] / rho0 == pytest.approx(0.943, abs=5e-4)
