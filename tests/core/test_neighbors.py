"""Uniform-grid neighbour search against scipy's cKDTree, 2D and 3D, incl. cell faces."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from lpsph.core.neighbors import build_grid, neighbor_lists, query


def _pairs_lpsph(x, r):
    xs, order, nb = neighbor_lists(x, r)
    out = set()
    for i in range(len(xs)):
        for k in range(nb.cnt[i]):
            out.add((int(order[i]), int(order[nb.idx[i, k]])))
    return out


def _pairs_oracle(x, r):
    tree = cKDTree(x)
    out = set()
    for i, js in enumerate(tree.query_ball_point(x, r)):
        for j in js:
            if np.sum((x[i] - x[j]) ** 2) < r * r:  # strict, as the kernel support
                out.add((i, j))
    return out


@pytest.mark.parametrize("dim", [2, 3])
def test_random_points_match_kdtree(dim, rng):
    x = rng.uniform(0, 1, (800 if dim == 2 else 1500, dim))
    r = 0.07 if dim == 2 else 0.12
    assert _pairs_lpsph(x, r) == _pairs_oracle(x, r)


@pytest.mark.parametrize("dim", [2, 3])
def test_lattice_points_on_cell_faces(dim):
    # spacing r/2: lattice points lie exactly on grid cell faces of edge r
    r = 0.1
    k = np.arange(12) * (r / 2)
    x = np.stack(np.meshgrid(*([k] * dim), indexing="ij"), -1).reshape(-1, dim)
    assert _pairs_lpsph(x, r) == _pairs_oracle(x, r)


def test_query_points_outside_target_box_and_regrow(rng):
    xt = rng.uniform(0, 1, (2000, 3))
    g = build_grid(xt, 0.2)
    xs = np.ascontiguousarray(xt[g.order])
    xq = rng.uniform(-0.5, 1.5, (300, 3))
    nb = query(xq, xs, g, 0.2, capacity=2)  # forces regrowth
    tree = cKDTree(xs)
    for i in range(len(xq)):
        got = sorted(nb.idx[i, : nb.cnt[i]].tolist())
        want = sorted(j for j in tree.query_ball_point(xq[i], 0.2)
                      if np.sum((xq[i] - xs[j]) ** 2) < 0.04)
        assert got == want


def test_huge_domain_few_particles_bounded_grid():
    x = np.array([[0.0, 0.0, 0.0], [1e4, 1e4, 1e4], [1e4 + 0.05, 1e4, 1e4]])
    g = build_grid(x, 0.1)
    assert g.n_cells <= 1 << 16
    xs = np.ascontiguousarray(x[g.order])
    nb = query(xs, xs, g, 0.1)
    assert sorted(nb.cnt.tolist()) == [1, 2, 2]


@pytest.mark.parametrize("dim", [2, 3])
def test_aligned_grids_per_cell_and_compressed_queries_match_point_scan(dim, rng):
    # fluid-like query set and a wall-like target set, each sorted by its own grid; the
    # per-cell fixed-row and compressed-row searches must equal the per-point scan exactly
    from lpsph.core.neighbors import query_sorted, query_sorted_csr

    r = 0.08
    xq = np.zeros((900, 3))
    xq[:, :dim] = rng.uniform(0.1, 0.9, (900, dim))
    xt = np.zeros((600, 3))
    xt[:, :dim] = rng.uniform(-0.05, 0.5, (600, dim))
    gq, gt = build_grid(xq, r), build_grid(xt, r)
    xq, xt = np.ascontiguousarray(xq[gq.order]), np.ascontiguousarray(xt[gt.order])
    ref = query(xq, xt, gt, r, capacity=4)
    rows = query_sorted(xq, gq, xt, gt, r, capacity=4)
    csr = query_sorted_csr(xq, gq, xt, gt, r)
    assert ref.pairs() > 0
    np.testing.assert_array_equal(rows.cnt, ref.cnt)
    np.testing.assert_array_equal(csr.cnt, ref.cnt)
    for i in range(len(xq)):
        want = ref.idx[i, : ref.cnt[i]]
        np.testing.assert_array_equal(rows.idx[i, : rows.cnt[i]], want)
        np.testing.assert_array_equal(csr.idx[csr.start[i]: csr.start[i] + csr.cnt[i]], want)
    # grids with different cells (one enlarged): the compressed query falls back, same lists
    gbig = build_grid(np.ascontiguousarray(xt), 2 * r)
    xt2 = np.ascontiguousarray(xt[gbig.order])
    csr2 = query_sorted_csr(xq, gq, xt2, gbig, r)
    ref2 = query(xq, xt2, gbig, r)
    np.testing.assert_array_equal(csr2.cnt, ref2.cnt)
