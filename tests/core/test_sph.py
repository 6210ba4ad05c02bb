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

