"""Pair data (lpsph.solvers.pairs): the opening pass of IISPH and DFSPH and the passes that read
its stored F against brute-force NumPy sums and against the recomputing kernels, the size of
the rounding difference float32 and float64 storage make, and the store's bookkeeping."""

import numpy as np
import pytest

from lpsph._jit import set_threads
from lpsph.core import sph
from lpsph.core.bundles import Predictor
from lpsph.core.neighbors import Neighbors
from lpsph.inputs.config import resolve
from lpsph.solvers.iisph import density_rate, diagonal_sums
from lpsph.solvers.pairs import (
    PairStore,
    density_diagonal,
    pressure_over_rho2,
    pressure_pairs,
    rate_pairs,
    row_offsets,
    slab_starts,
)
from tests.solvers.test_iisph_dfsph import _setup

DT = 1e-3
CASES = [("hydrostatic_2d", "0.5"), ("hydrostatic_3d", "0.3")]


def _state(scene, resolution, wall="adami", squeeze=0.98, seed=0):
    """A tank compressed towards its floor (fluid particles closer than dx to the walls), with
    lists (with each row's first j > i, State.mark_lists), random velocities and pressures;
    the solver of that state (IISPH, pair data off)."""
    s, st, fl = _setup("iisph", scene, resolution, squeeze, "off", wall_pressure=wall)
    st.mark_lists()  # (pair data off marks none: the lists built, marked here)
    rng = np.random.default_rng(seed)
    st.v[:, : st.scene.dim] = rng.normal(scale=0.3, size=(st.n, st.scene.dim))
    st.p[:] = rng.uniform(0.0, 3000.0, st.n)
    return s, st, fl


def _numpy_pairs(xa, xb, h, sig):
    """Brute force over all pairs: distances r (na, nb), F(r) = W'(r)/r (its limit -3 sigma /
    h^2 at r = 0, 0 from 2h on), W(r), offsets xa - xb (na, nb, 3) (cubic spline, Monaghan
    1992)."""
    d = xa[:, None, :] - xb[None, :, :]
    r = np.sqrt((d * d).sum(-1))
    q = r / h
    w = sig * np.where(q < 1, 1 - 1.5 * q**2 + 0.75 * q**3, np.where(q < 2, 0.25 * (2 - q) ** 3, 0))
    dwdr = np.where(q < 1, sig / h * (-3 * q + 2.25 * q * q),
                    np.where(q < 2, -0.75 * sig / h * (2 - q) ** 2, 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        f = np.where(r > 0, dwdr / np.where(r > 0, r, 1.0), -3.0 * sig / h**2)
    return r, f, w, d


@pytest.mark.parametrize("scene,res", CASES)
@pytest.mark.parametrize("wall", ["adami", "mirrored"])
def test_density_diagonal_matches_numpy(scene, res, wall):
    """rho, c_i, the neighbour count, every stored F(r_ij) and Psi_b F(r_ib), G_b and the
    divergence D rho/Dt of v against the pair sums in NumPy (float64 storage); the float32
    store holds the same F rounded once."""
    s, st, fl = _state(scene, res, wall)
    m, h, sig = fl.mass, fl.h, fl.sig
    walls = s.walls.bundle(st)
    n = st.n
    ps = PairStore(np.float64)
    pd = ps.bundle(st)
    rho, c, div = np.zeros(n), np.zeros(n), np.zeros(n)
    count = np.zeros(n, np.int64)
    density_diagonal(st.x, st.nf, walls, fl.consts, pd, st.v, rho, c, count, div)

    r_f, f_f, w_f, d_f = _numpy_pairs(st.x, st.x, h, sig)
    r_b, f_b, w_b, d_b = _numpy_pairs(st.x, st.xb, h, sig)
    psi = st.psi
    ref_rho = m * w_f.sum(1) + (psi[None, :] * w_b).sum(1)
    gf = m * (f_f[..., None] * d_f).sum(1)
    gb = (psi[None, :, None] * f_b[..., None] * d_b).sum(1)
    sq = (m * m * f_f**2 * r_f**2).sum(1)
    bfac = walls.bfac
    ref_c = ((gf + bfac * gb) * (gf + gb)).sum(1) + sq
    ref_count = ((r_f > 0) & (r_f < 2 * h)).sum(1) + (r_b < 2 * h).sum(1)
    v = st.v
    ref_div = (m * f_f * ((v[:, None, :] - v[None, :, :]) * d_f).sum(-1)).sum(1) + (v * gb).sum(1)
    assert (st.nb.cnt > 0).sum() > 20  # particles at the walls
    np.testing.assert_allclose(rho, ref_rho, rtol=1e-12)
    np.testing.assert_allclose(c, ref_c, rtol=1e-10)
    np.testing.assert_array_equal(count, ref_count)
    np.testing.assert_allclose(pd.gb, gb, rtol=1e-10, atol=1e-12 * np.abs(gb).max())
    np.testing.assert_allclose(div, ref_div, rtol=1e-9, atol=1e-11 * np.abs(ref_div).max())
    # the stored F of every listed pair, in row order, packed; wall pairs in the walls' rows
    idx, cnt = st.nf.idx, st.nf.cnt
    for i in (0, n // 3, n - 1, int(np.argmax(st.nb.cnt))):
        js = idx[i, : cnt[i]]
        np.testing.assert_allclose(pd.f[pd.off[i]: pd.off[i] + cnt[i]], f_f[i, js], rtol=1e-12)
        k0, k1 = st.nb.start[i], st.nb.start[i] + st.nb.cnt[i]
        bs = st.nb.idx[k0:k1]
        np.testing.assert_allclose(pd.fw[k0:k1], psi[bs] * f_b[i, bs], rtol=1e-12)
    assert pd.off[-1] + cnt[-1] == st.nf.pairs()
    # float32, and without the divergence (v None, its own compiled kernel: div untouched):
    # F rounded once (relative 6e-8), the sums as before
    p32 = PairStore(np.float32).bundle(st)
    rho32, c32, count32, div32 = np.zeros(n), np.zeros(n), np.zeros(n, np.int64), np.full(n, 7.0)
    density_diagonal(st.x, st.nf, walls, fl.consts, p32, None, rho32, c32, count32, div32)
    np.testing.assert_allclose(rho32, rho, rtol=1e-13)
    np.testing.assert_allclose(c32, c, rtol=1e-13)
    np.testing.assert_array_equal(count32, ref_count)
    np.testing.assert_allclose(p32.gb, pd.gb, rtol=1e-13, atol=1e-13 * np.abs(pd.gb).max())
    assert (div32 == 7.0).all()
    used = pd.f[: st.nf.pairs()]
    np.testing.assert_allclose(p32.f[: st.nf.pairs()], used, rtol=1e-7, atol=1e-7 * np.abs(used).max())


@pytest.mark.parametrize("scene,res", CASES)
@pytest.mark.parametrize("wall", ["adami", "akinci", "mirrored"])
def test_pair_passes_match_the_recomputing_passes(scene, res, wall):
    """pressure_pairs against sph.pressure_accel plus the predictor, rate_pairs against
    density_rate, at the same state; with float64 storage the difference is a rounding
    (<= 1e-12 of the largest term), with float32 it is that of F's float32 rounding: above
    1e-10 and below 2e-6 of the largest term (the figure docs/physics.md gives)."""
    s, st, fl = _state(scene, res, wall)
    n = st.n
    walls_model = s.walls
    walls_model.update(st, st.x, st.rho, st.p, True)  # the adami model's wall pressures
    walls = walls_model.bundle(st)
    if wall == "adami":
        assert walls.pw.max() > 0
    a_ref = np.zeros((n, 3))
    sph.pressure_accel(st.x, st.rho, st.p, st.nf, walls, fl.consts, a_ref)
    a_np = np.zeros((n, 3))
    a_np[:, 1] = -9.81
    v_ref = st.v + DT * (a_np + a_ref)
    x_ref = st.x + DT * v_ref
    rate_ref = np.zeros(n)
    density_rate(st.x, st.v, st.nf, walls, fl.consts, st.rho, DT, rate_ref)
    q = np.zeros(n)
    pressure_over_rho2(st.p, st.rho, q)
    np.testing.assert_allclose(q, st.p / st.rho**2, rtol=1e-15)
    diffs = {}
    for dtype in (np.float64, np.float32):
        pd = PairStore(dtype).bundle(st)
        junk = np.zeros(n), np.zeros(n), np.zeros(n, np.int64)
        density_diagonal(st.x, st.nf, walls, fl.consts, pd, None, *junk, junk[0][:0])
        a, v, x = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
        pressure_pairs(q, st.nf, pd, walls, fl.consts, Predictor(st.x, st.v, a_np, DT), a, v, x)
        rate = np.zeros(n)
        rate_pairs(st.x, st.v, st.nf, pd, fl.consts, st.rho, DT, rate)
        da = np.abs(a - a_ref).max() / np.abs(a_ref).max()
        dr = np.abs((rate - st.rho) - (rate_ref - st.rho)).max() / np.abs(rate_ref - st.rho).max()
        diffs[dtype] = (da, dr)
        tol = 1e-12 if dtype is np.float64 else 2e-6
        assert da <= tol and dr <= tol, (dtype, da, dr)
        np.testing.assert_allclose(v, st.v + DT * (a_np + a), rtol=0, atol=1e-15)
        np.testing.assert_allclose(x, st.x + DT * v, rtol=0, atol=1e-15)
        np.testing.assert_allclose(x, x_ref, rtol=0,
                                   atol=2 * tol * DT * DT * np.abs(a_ref).max() + 1e-15)
        # no predictor acceleration (a with no rows): v* = v + dt a_p
        pressure_pairs(q, st.nf, pd, walls, fl.consts, Predictor(st.x, st.v, a_np[:0], DT), a, v,
                       x)
        np.testing.assert_allclose(v, st.v + DT * a, rtol=0, atol=1e-15)
    assert min(diffs[np.float32]) > 1e-10  # float32 storage does change the result


def test_row_offsets_and_the_store_follow_the_lists():
    """Offsets are the exclusive prefix sum of the row counts; the store recomputes them only
    when the lists change and regrows its F arrays when the lists hold more pairs."""
    cnt = np.array([3, 0, 5, 2], np.int32)
    off = np.zeros(4, np.int64)
    assert row_offsets(Neighbors(np.zeros((4, 8), np.int32), cnt, cnt * 0), off) == 10
    np.testing.assert_array_equal(off, [0, 3, 3, 8])
    s, st, fl = _state("hydrostatic_2d", "0.5")
    ps = PairStore(np.float32)
    pd = ps.bundle(st)
    assert pd.f.dtype == np.float32 and pd.f.shape[0] >= st.nf.pairs()
    assert ps.bundle(st).f is pd.f  # same lists: the same arrays
    small = ps.f.shape[0]
    st.x[:, :2] *= 0.8  # compressed: more pairs at the next build
    st.invalidate_lists()
    st.update_neighbors()
    pd2 = ps.bundle(st)
    assert st.nf.pairs() > small and pd2.f.shape[0] >= st.nf.pairs()
    assert pd2.off[-1] + st.nf.cnt[-1] == st.nf.pairs()
    assert ps.nbytes() == sum(a.nbytes for a in pd2 if isinstance(a, np.ndarray))


def test_diagonal_sums_matches_the_opening_pass():
    """The separate diagonal pass of pair_data = off gives the opening pass's c_i and counts."""
    s, st, fl = _state("hydrostatic_3d", "0.3", "mirrored")
    walls = s.walls.bundle(st)
    n = st.n
    c, count = np.zeros(n), np.zeros(n, np.int64)
    diagonal_sums(st.x, st.nf, walls, fl.consts, c, count)
    pd = PairStore(np.float64).bundle(st)
    c2, count2 = np.zeros(n), np.zeros(n, np.int64)
    density_diagonal(st.x, st.nf, walls, fl.consts, pd, None, np.zeros(n), c2, count2,
                     c2[:0])
    np.testing.assert_allclose(c, c2, rtol=1e-13)
    np.testing.assert_array_equal(count, count2)


@pytest.mark.parametrize("solver", ["iisph", "dfsph"])
def test_pair_data_runs_agree_with_the_recomputing_form(solver):
    """30 steps of the 2D dam break (half resolution) with each pair_data: float64 agrees with
    off to rounding (1e-9 in every recorded error and the final positions), float32 to its
    float32 rounding grown over 30 steps (1e-4)."""
    from lpsph.run.simulate import simulate

    out = {}
    for mode in ("off", "float64", "float32"):
        r = simulate(resolve("dam_break_2d", {"solver": solver, "resolution": "0.5",
                                              "t_end": 0.03, "pair_data": mode}), None,
                     threads=1)
        assert r.status == "complete"
        assert r.attrs["pair_data"] == mode
        x = r.state.in_original_order(r.state.x)
        out[mode] = (r.dataset["density_error_max"].values, x)
    for mode, tol in (("float64", 1e-9), ("float32", 1e-4)):
        e, x = out[mode]
        np.testing.assert_allclose(e, out["off"][0], rtol=tol, atol=tol * 1e-2)
        np.testing.assert_allclose(x, out["off"][1], rtol=0, atol=tol * 1e-2)


@pytest.mark.parametrize("scene,res", CASES + [("dam_break_3d", "0.25")])
def test_rows_ascend_and_the_slabs_hold_each_pair(scene, res):
    """What the pass that visits each pair once rests on: every row of the lists is in
    ascending index order with i itself just before k0_i (the list build's count of the
    row's j <= i), and every pair i < j lies in one slab or two adjacent ones, so the slabs
    of one parity never write to the same particle."""
    if scene.startswith("dam"):
        from lpsph.run.loop import setup

        st = setup(resolve(scene, {"solver": "dfsph", "resolution": res})).state
        st.update_neighbors()
    else:
        st = _state(scene, res)[1]
    idx, cnt, k0, n = st.nf.idx, st.nf.cnt, st.nf.k0, st.n
    slabs = slab_starts(st.grid)
    assert slabs[0] == 0 and slabs[-1] == n and (np.diff(slabs) >= 0).all()
    assert st.lists_marked
    assert slabs.shape[0] - 1 >= 4  # the case has slabs of both parities to split
    slab_of = np.searchsorted(slabs, np.arange(n), side="right") - 1
    for i in range(n):
        row = idx[i, : cnt[i]]
        assert (np.diff(row) > 0).all()
        assert k0[i] == (row <= i).sum() and row[k0[i] - 1] == i
        later = row[k0[i]:]
        assert ((slab_of[later] - slab_of[i]) >= 0).all() and ((slab_of[later] - slab_of[i]) <= 1).all()


def test_rate_pairs_is_the_same_on_one_and_two_threads():
    """The pass that adds each pair's term to both ends gives the same bits at 1 and 2
    threads (3D, four slabs): each slab is one task, and a particle's sum comes in the same
    order however the tasks are shared out."""
    s, st, fl = _state("hydrostatic_3d", "0.3", "adami")
    walls = s.walls.bundle(st)
    n = st.n
    pd = PairStore(np.float32).bundle(st)
    assert pd.slabs.shape[0] - 1 >= 4
    junk = np.zeros(n), np.zeros(n), np.zeros(n, np.int64)
    density_diagonal(st.x, st.nf, walls, fl.consts, pd, None, *junk, junk[0][:0])
    out = []
    before = set_threads(None)
    try:
        for threads in (1, 2, 1):
            set_threads(threads)
            rate = np.zeros(n)
            rate_pairs(st.x, st.v, st.nf, pd, fl.consts, st.rho, DT, rate)
            out.append(rate)
    finally:
        set_threads(before)
    np.testing.assert_array_equal(out[0], out[1])
    np.testing.assert_array_equal(out[0], out[2])


def test_lists_marked_after_they_were_built_and_rate_marks_unmarked_lists():
    """Lists built before a solver asks for marks get them from State.mark_lists (NumPy),
    equal to those of a marked build; the divergence pass that visits each pair once, called
    on unmarked lists (measured-density IISPH does not mark them), marks them first and gives
    the same rates as on lists marked by their build."""
    s, st, fl = _setup("iisph", "hydrostatic_3d", "0.3", 0.98, "float64")
    assert not st.lists_marked and (st.nf.k0 == 0).all()
    n = st.n
    first = np.zeros(n)
    s.rate(st, st.v, st.rho, DT, first)
    k0 = st.nf.k0.copy()
    assert st.lists_marked and k0.min() >= 1
    st.invalidate_lists()
    st.update_neighbors()
    assert st.lists_marked
    np.testing.assert_array_equal(st.nf.k0, k0)
    s.diagonal(st)
    again = np.zeros(n)
    s.rate(st, st.v, st.rho, DT, again)
    np.testing.assert_array_equal(again, first)


@pytest.mark.parametrize("solver,stop,marked", [
    ("iisph", "measured", False), ("iisph", "predicted", True), ("dfsph", "measured", True)])
def test_only_solvers_that_visit_each_pair_once_mark_their_lists(solver, stop, marked):
    """DFSPH (its divergence solve) and predicted-density IISPH call rate_pairs and have their
    lists marked; measured-density IISPH, whose iterations make density passes, spares the
    list build the count (its k0 stay 0); with pair data off no solver marks."""
    s, st, fl = _setup(solver, "hydrostatic_2d", "0.5", 0.98, "float32", stop_density=stop)
    assert st.lists_marked is marked and s.visits_pairs_once is marked
    assert (st.nf.k0[: st.n] > 0).all() if marked else (st.nf.k0 == 0).all()
    s, st, fl = _setup(solver, "hydrostatic_2d", "0.5", 0.98, "off", stop_density=stop)
    assert not st.lists_marked and not s.visits_pairs_once
