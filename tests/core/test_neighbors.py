"""Uniform-grid neighbour search against scipy's cKDTree, 2D and 3D, incl. cell faces."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from lpsph import LpsphError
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
def test_dense_points_grow_the_candidate_buffers(dim, rng):
    # more than 256 candidates around a cell (more than a small fixed buffer would hold):
    # the parallel query sizes its buffers per chunk and the lists still match the tree.
    # The points fill a box 3 cells wide, so a cell's 3^dim neighbour cells hold (nearly)
    # all of them with few pairs to compare
    x = rng.uniform(0, 0.6, (400 if dim == 2 else 500, dim))
    r = 0.2
    g = build_grid(np.concatenate([x, np.zeros((len(x), 3 - dim))], 1), r)
    assert np.diff(g.cell_start).max() * 3**dim > 256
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


@pytest.mark.parametrize("dim", [2, 3])
def test_rows_of_a_set_against_itself_ascend_and_mark_the_point(dim, rng):
    """The lists of a point set against itself (sorted by its own grid) hold each row in
    ascending index order, with the point itself at k0 - 1: k0 counts the row's j <= i, so
    the entries from k0 on are its j > i. Rows that overflow the first capacity regrow with
    the same k0; unmarked lists and lists between two sets leave k0 at 0, and marking
    those is refused."""
    from lpsph.core.neighbors import query_sorted

    r = 0.08
    x = np.zeros((1500, 3))
    x[:, :dim] = rng.uniform(0.0, 1.0, (1500, dim))
    x[:300, :dim] = rng.uniform(0.4, 0.45, (300, dim))  # a dense clump: rows past capacity 8
    g = build_grid(x, r)
    xs = np.ascontiguousarray(x[g.order])
    nb = query_sorted(xs, g, xs, g, r, capacity=8, mark_self=True)
    assert nb.capacity > 8
    ref = query(xs, xs, g, r)
    np.testing.assert_array_equal(nb.cnt, ref.cnt)
    for i in range(len(xs)):
        row = nb.idx[i, : nb.cnt[i]]
        np.testing.assert_array_equal(row, np.sort(ref.idx[i, : ref.cnt[i]]))
        assert (np.diff(row) > 0).all()
        assert nb.k0[i] == (row <= i).sum() and row[nb.k0[i] - 1] == i
    other = np.ascontiguousarray(xs[: 700].copy())
    g2 = build_grid(other, r)
    other = np.ascontiguousarray(other[g2.order])
    assert (query_sorted(other, g2, xs, g, r, out=nb).k0 == 0).all()
    assert (query_sorted(xs, g, xs, g, r).k0 == 0).all()
    with pytest.raises(LpsphError, match="itself"):
        query_sorted(other, g2, xs, g, r, mark_self=True)


# -- the grid's kernels against NumPy --------------------------------------------------------

def test_grid_binning_kernels_match_numpy(rng):
    """_bounds = per-axis min and max; _cell_keys = (z ny + y) nx + x of floor(x / cell) -
    lo_cell, clamped into the grid; _counting_sort = a stable argsort of the keys with the
    cell starts; _exclusive_scan = the exclusive prefix sum; _max = the largest count."""
    from lpsph.core.neighbors import _bounds, _cell_keys, _counting_sort, _exclusive_scan, _max

    x = rng.uniform(-0.3, 0.7, (2000, 3))
    lo, hi = _bounds(x)
    np.testing.assert_array_equal(lo, x.min(0))
    np.testing.assert_array_equal(hi, x.max(0))
    cell = 0.09
    lo_cell = np.floor(lo / cell).astype(np.int64)
    dims = np.floor(hi / cell).astype(np.int64) - lo_cell + 1
    keys = np.empty(2000, np.int64)
    _cell_keys(x, lo_cell, 1.0 / cell, dims, keys)
    c = np.clip(np.floor(x * (1.0 / cell)).astype(np.int64) - lo_cell, 0, dims - 1)
    np.testing.assert_array_equal(keys, (c[:, 2] * dims[1] + c[:, 1]) * dims[0] + c[:, 0])
    ncells = int(dims.prod())
    start, order = np.empty(ncells + 1, np.int64), np.empty(2000, np.int64)
    _counting_sort(keys, ncells, start, order)
    np.testing.assert_array_equal(order, np.argsort(keys, kind="stable"))
    np.testing.assert_array_equal(start, np.searchsorted(np.sort(keys), np.arange(ncells + 1)))
    cnt = rng.integers(0, 9, 300).astype(np.int32)
    out = np.empty(300, np.int64)
    assert _exclusive_scan(cnt, out) == cnt.sum()
    np.testing.assert_array_equal(out, np.concatenate([[0], np.cumsum(cnt)[:-1]]))
    assert _max(cnt) == cnt.max() and _max(np.zeros(0, np.int32)) == 0


@pytest.mark.parametrize("dim", [2, 3])
def test_gather_and_distances_match_numpy(dim, rng):
    """_cell_ranges gives the index ranges of the 3^d cells around a cell, candidate_count their
    size, _gather copies them (into buffers of exactly that size) in cell order, _position
    finds a point's entry in those buffers, squared_distances gives their squared distances to a
    point."""
    from lpsph.core.neighbors import _cell_ranges, _gather, _position, candidate_count, squared_distances

    x = np.zeros((1500, 3))
    x[:, :dim] = rng.uniform(0, 1, (1500, dim))
    g = build_grid(x, 0.1)
    xs = np.ascontiguousarray(x[g.order])
    c = np.minimum(np.floor(xs * g.inv_cell).astype(np.int64) - g.lo_cell, g.dims - 1)
    for cx, cy, cz in ((4, 5, 0 if dim == 2 else 3), (0, 0, 0), (9, 9, 0 if dim == 2 else 9),
                       (12, 4, 0), (-2, 4, 0)):  # (the last two: no target cell around them)
        near = (np.abs(c[:, 0] - cx) <= 1) & (np.abs(c[:, 1] - cy) <= 1) & (np.abs(c[:, 2] - cz) <= 1)
        rs, re = np.full(9, -1, np.int64), np.full(9, -1, np.int64)
        nr = _cell_ranges(cx, cy, cz, g.cell_start, g.dims, rs, re)
        assert nr <= 3 ** (dim - 1) and (re[:nr] > rs[:nr]).all()
        size = candidate_count(rs, re, nr)
        assert size == near.sum()
        bx, by, bz, dd = (np.full(size, np.nan) for _ in range(4))
        bj = np.full(size, -1, np.int32)
        m = _gather(xs, rs, re, nr, bx, by, bz, bj)
        assert m == size
        np.testing.assert_array_equal(bj, np.flatnonzero(near))
        np.testing.assert_array_equal(np.stack([bx, by, bz], 1), xs[bj])
        if m:
            p = xs[17]
            squared_distances(p[0], p[1], p[2], m, bx, by, bz, dd)
            np.testing.assert_allclose(dd, ((xs[bj] - p) ** 2).sum(1), rtol=1e-14)
            for a in (0, m // 2, m - 1):  # an int64 index, as the query passes (not bj's int32)
                assert _position(rs, re, nr, int(bj[a])) == a
            far = np.flatnonzero(~near)[0]
            assert _position(rs, re, nr, far) == -1
        assert m > 5 or cx in (12, -2)
