"""Periodic boundaries (lpsph.core.periodic): the minimum image against NumPy, the wrap, the
binning, and the periodic neighbour search against scipy's cKDTree with boxsize= (a
brute-force minimum-image oracle), 2D and 3D, with points on and near the seams."""

import numpy as np
import pytest
from numba import njit
from scipy.spatial import cKDTree

from lpsph import LpsphError
from lpsph.core.bundles import Constants, PeriodicConstants, constants
from lpsph.core.periodic import (
    _periodic_keys,
    build_periodic_grid,
    image,
    min_image,
    query_periodic,
    query_periodic_csr,
    wrap_positions,
)
from lpsph.core.sph import pair_offset

L = np.array([1.0, 0.7, 0.9])
LO = np.array([-0.3, 0.2, 0.0])


@njit
def _offsets(x, y, consts, out):
    """pair_offset of every pair (i, j) of x against y: the compiled minimum image."""
    for i in range(x.shape[0]):
        for j in range(y.shape[0]):
            d0, d1, d2, r2 = pair_offset(x[i, 0], x[i, 1], x[i, 2], y, j, consts)
            out[i, j, 0] = d0
            out[i, j, 1] = d1
            out[i, j, 2] = d2
            out[i, j, 3] = r2


@njit
def _components(x, y, consts, out):
    """image of each component of every pair (i, j): the per-axis compiled form."""
    for i in range(x.shape[0]):
        for j in range(y.shape[0]):
            out[i, j, 0] = image(x[i, 0] - y[j, 0], 0, consts)
            out[i, j, 1] = image(x[i, 1] - y[j, 1], 1, consts)
            out[i, j, 2] = image(x[i, 2] - y[j, 2], 2, consts)


def _numpy_image(d, period):
    """d - L round(d / L) on the periodic axes (L > 0), d elsewhere."""
    safe = np.where(period > 0, period, 1.0)
    return np.where(period > 0, d - period * np.round(d / safe), d)


@pytest.mark.parametrize("axes", [(1, 0, 0), (1, 1, 0), (0, 1, 1), (1, 1, 1)])
def test_min_image_matches_numpy(axes):
    """The compiled pair_offset with PeriodicConstants gives the nearest image of x_i - x_j on
    the periodic axes and the plain difference on the others; with Constants the plain
    difference, bit for bit; the Python form of min_image agrees with both."""
    rng = np.random.default_rng(1)
    period = L * np.array(axes, float)
    x = rng.uniform(-1.5, 2.5, (30, 3))
    y = rng.uniform(-1.5, 2.5, (20, 3))
    pc = constants(1.0, 0.1, 1.0, 3, period)
    assert isinstance(pc, PeriodicConstants)
    out = np.zeros((30, 20, 4))
    _offsets(x, y, pc, out)
    ref = _numpy_image(x[:, None, :] - y[None, :, :], period)
    np.testing.assert_allclose(out[..., :3], ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(out[..., 3], (ref * ref).sum(-1), rtol=1e-12, atol=1e-14)
    assert (np.abs(out[..., :3]) <= 0.5 * np.where(period > 0, period, np.inf) + 1e-12).all()
    comp = np.zeros((30, 20, 3))
    _components(x, y, pc, comp)
    np.testing.assert_array_equal(comp, out[..., :3])
    d = x[3] - y[4]
    np.testing.assert_allclose(min_image(*d, pc), ref[3, 4], rtol=0, atol=1e-12)
    np.testing.assert_allclose([image(d[k], k, pc) for k in range(3)], ref[3, 4], rtol=0, atol=1e-12)
    plain = constants(1.0, 0.1, 1.0, 3)
    assert isinstance(plain, Constants) and constants(1.0, 0.1, 1.0, 3, np.zeros(3)) == plain
    _offsets(x, y, plain, out)
    np.testing.assert_array_equal(out[..., :3], x[:, None, :] - y[None, :, :])
    _components(x, y, plain, comp)
    np.testing.assert_array_equal(comp, x[:, None, :] - y[None, :, :])
    assert min_image(*d, plain) == tuple(d) and image(d[1], 1, plain) == d[1]


def test_wrap_positions_matches_numpy():
    """Wrapped positions lie in [lo, lo + L) on the periodic axes and equal the originals
    modulo L; the other axes are untouched. Points on the seam and a few ulps below it
    included."""
    rng = np.random.default_rng(2)
    period = np.array([L[0], 0.0, L[2]])
    x = rng.uniform(-3.0, 3.0, (200, 3))
    x[:4, 0] = [LO[0], LO[0] + L[0], np.nextafter(LO[0], -1.0), -1e-17 + LO[0]]
    x0 = x.copy()
    wrap_positions(x, LO, period)
    for k in (0, 2):
        assert (x[:, k] >= LO[k]).all() and (x[:, k] < LO[k] + L[k]).all()
        n = (x0[:, k] - x[:, k]) / L[k]
        np.testing.assert_allclose(n, np.round(n), atol=1e-9)
    np.testing.assert_array_equal(x[:, 1], x0[:, 1])


def test_periodic_keys_match_numpy():
    """The binning kernel: floor((x - lo) inv_cell) clamped to the grid on every axis, keys
    (z ny + y) nx + x; the counting sort orders the points by key. A wrapped position just
    below lo + L whose cell rounds to n stays in cell n - 1, the cell whose frame its
    coordinate is in (the per-cell search shifts whole cells by L)."""
    rng = np.random.default_rng(3)
    period = np.array([L[0], L[1], 0.0])
    x = rng.uniform(0.0, 1.0, (300, 3)) * [L[0], L[1], 0.5] + LO
    x[:20, :2] = np.nextafter(LO[:2] + L[:2], -np.inf)  # just inside the upper faces
    g = build_periodic_grid(x, 0.1, period, LO)
    keys = np.zeros(300, np.int64)
    _periodic_keys(x, g, keys)
    c = np.floor((x - g.lo) * g.inv_cell).astype(np.int64)
    c = np.clip(c, 0, g.dims - 1)
    assert (c[:20, :2] == g.dims[:2] - 1).all()
    ref = (c[:, 2] * g.dims[1] + c[:, 1]) * g.dims[0] + c[:, 0]
    np.testing.assert_array_equal(keys, ref)
    assert (np.diff(ref[g.order]) >= 0).all()
    assert list(g.dims[:2]) == [int(np.floor(L[0] / 0.1)), int(np.floor(L[1] / 0.1))]
    assert g.cell >= 0.1


def _points(dim, n, seed):
    """Random points in the box, with a share of them within 0.02 of each seam."""
    rng = np.random.default_rng(seed)
    x = np.zeros((n, 3))
    x[:, :dim] = rng.uniform(0.0, 1.0, (n, dim)) * L[:dim]
    k = n // 4
    for a in range(dim):  # points hugging both faces of every axis
        x[:k, a] = rng.choice([0.0, L[a]], k) + rng.uniform(-0.02, 0.02, k)
        x[:k, a] = np.mod(x[:k, a], L[a])
        rng.shuffle(x)
    return x + LO


def _kdtree_pairs(xq, xt, dim, period, r):
    """The brute-force minimum-image neighbour sets: cKDTree with boxsize (a huge box on
    the non-periodic axes, where no distance wraps)."""
    box = np.where(period[:dim] > 0, period[:dim], 1e6)
    tree = cKDTree(xt[:, :dim] - LO[:dim], boxsize=box)
    q = np.mod(xq[:, :dim] - LO[:dim], box)
    return [set(t) for t in tree.query_ball_point(q, r * (1 - 1e-12))]


@pytest.mark.parametrize("dim,axes", [(2, "x"), (2, "y"), (2, "xy"), (3, "z"), (3, "xy"), (3, "xyz")])
def test_periodic_search_matches_kdtree(dim, axes):
    """The fixed rows of query_periodic (marked: k0) hold exactly the minimum-image pairs of
    cKDTree's periodic search, in ascending order with i just before k0_i; the compressed
    rows of query_periodic_csr (a second point set) likewise."""
    period = np.array([L[k] if "xyz"[k] in axes else 0.0 for k in range(3)])
    r = 0.13
    x = _points(dim, 400, seed=dim + len(axes))
    g = build_periodic_grid(x, r, period, LO)
    xs = np.ascontiguousarray(x[g.order])
    nb = query_periodic(xs, xs, g, r, capacity=8, mark_self=True)  # (regrows from 8)
    ref = _kdtree_pairs(xs, xs, dim, period, r)
    assert sum(len(s) for s in ref) > 6 * len(ref)
    for i in range(xs.shape[0]):
        row = nb.idx[i, : nb.cnt[i]]
        assert set(row) == ref[i]
        assert (np.diff(row) > 0).all()
        assert nb.k0[i] == (row <= i).sum() and row[nb.k0[i] - 1] == i
    y = _points(dim, 150, seed=7)
    csr = query_periodic_csr(y, xs, g, r)
    ref = _kdtree_pairs(y, xs, dim, period, r)
    for i in range(y.shape[0]):
        row = csr.idx[csr.start[i]: csr.start[i] + csr.cnt[i]]
        assert set(row) == ref[i] and (np.diff(row) > 0).all()
    plain = query_periodic(xs, xs, g, r, capacity=64)
    assert (plain.k0 == 0).all()


def test_a_box_shorter_than_three_radii_is_refused():
    with pytest.raises(LpsphError, match="shorter than 3 search radii"):
        build_periodic_grid(np.zeros((1, 3)), 0.4, np.array([1.0, 0.0, 0.0]), np.zeros(3))


def test_a_radius_equal_to_the_cell_edge_is_searched():
    """The grid's cell edge is checked against the radius as the edges themselves: 1 / (1 / r)
    rounds below r = 1.2e-4 m (the Poiseuille channel's 2h at dx = 5e-5 m), which the search
    refused on its non-periodic axis; and a period that is a whole number of radii up to
    rounding keeps its cells at least one radius long."""
    r = 2 * 1.2 * 5e-5
    assert 1.0 / (1.0 / r) < r
    x = np.stack([np.linspace(0.0, 9.9e-4, 40), np.linspace(0.0, 4e-4, 40), np.zeros(40)], 1)
    g = build_periodic_grid(x, r, np.array([1e-3, 0.0, 0.0]), np.zeros(3))
    assert g.cell >= r
    nb = query_periodic_csr(x, np.ascontiguousarray(x[g.order]), g, r)
    assert nb.cnt.sum() > x.shape[0]
    for length in (0.3, 0.7, 1e-3, 3 * 0.1):
        g = build_periodic_grid(x, 0.1 * length, np.array([length, 0.0, 0.0]), np.zeros(3))
        assert length / g.dims[0] >= 0.1 * length and g.cell >= 0.1 * length
