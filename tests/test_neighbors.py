"""Uniform-grid neighbour search against scipy's cKDTree, 2D and 3D, incl. cell faces."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from lpsph.neighbors import build_grid, neighbor_lists, query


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
