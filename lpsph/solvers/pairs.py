"""Pair data: the kernel gradients of a step's pairs, computed once per step for the solvers
that iterate at fixed positions (IISPH and DFSPH), and the passes that read them.

IISPH and DFSPH iterate on the pressure system linearised at x(t): every iteration evaluates
the pressure acceleration and the velocity divergence (``lpsph.solvers.iisph``) at the same
positions, with the same lists. The distances and kernel gradients therefore do not change
within a step; ``density_diagonal`` computes them once, in the pass that also gives the
density rho(t) and the diagonal sums c_i, and stores

    F(r_ij) [m^-(d+2)] of each fluid pair, grad_i W_ij = F(r_ij) (x_i - x_j),
    Psi_b F(r_ib) [kg m^-(d+2)] of each wall pair,
    G_b,i = sum_b Psi_b grad_i W_ib  [kg m^-(d+1)] of each fluid particle

(``lpsph.core.bundles.PairData``; F of ``lpsph.core.kernels``). ``pressure_pairs`` and
``rate_pairs`` then read F instead of evaluating the square root and the spline for every
pair of every pass. The storage is the ``pair_data`` option: float32 (the default, 4 bytes a
pair), float64, or off (the recomputing kernels ``sph.pressure_accel`` and
``iisph.density_rate``, with the density and the diagonal in passes of their own).

Why F and not the gradient vector: storing grad W itself would spare the passes the gather of
the neighbour's position, but its three stores per pair make the opening pass much
slower, which a step of 6 to 10 passes does not win back, at three times the memory
(``benchmarks/experiments/pair_layouts/`` measures both forms).

Each pair once, in the divergence pass: ``rate_pairs`` evaluates the term F_if (u_i - u_f) .
x_if of a pair i < f once and adds it to both ends (it is symmetric), reading row i from its
first neighbour j > i (``Neighbors.k0``, which the list build gives once a solver asks for
it, ``State.mark_lists``; the solver has them marked before it calls the pass). The
particles are sorted by cell, so such a j lies in i's cell layer across the slowest axis of
the cell order or the next (``slab_starts``; where that axis is periodic, also in the last
layer for the first: ``slab_wraps``): the even layers run in parallel, then the odd ones
(then the first alone where the axis wraps), each layer one task in a fixed order, so no
two tasks write to one particle and a particle's sum comes in the same order at any thread
count (results identical across thread counts). The pass costs about 0.65 of its full-row
form; the pressure and density passes gain too little the same way to be worth it (their
terms cost more than the scatter saves: ``benchmarks/experiments/pair_layouts/``,
docs/floors.md).

Rounding against the recomputing form: the terms are the same, but a stored F is rounded to
float32 (relative 6e-8) or float64 before it is used, the compiler orders each loop's sums as
it vectorises it (fast-math), and the divergence pass sums a row's terms in another order
(those of j > i in the row, the others as they arrive from the earlier rows). One pass
therefore differs from the recomputing one by about 1e-7 of its largest term with float32 and
about 1e-15 with float64 (tests/solvers/test_pairs.py); whole runs differ as any two roundings
of a chaotic flow do.

The passes here repeat the loops of the recomputing kernels (``sph.pressure_accel``,
``iisph.density_rate``, ``iisph.diagonal_sums``) line for line but for where F comes from, on
purpose: ``pair_data = off`` keeps those, and each pass is one loop over the pairs.
"""

from __future__ import annotations

import numpy as np
from numba import prange

from lpsph._jit import njit, pjit
from lpsph.core.bundles import PairData
from lpsph.core.kernels import f_cubic_r2, w_cubic_r2
from lpsph.core.periodic import image
from lpsph.core.sph import over_rho2_into, pair_offset

# the ``pair_data`` option's storage types
DTYPES = {"float32": np.float32, "float64": np.float64, "off": None}
# headroom of the pair arrays over the pairs of the lists they are sized for (the next list
# builds of a compressing flow hold more pairs)
SLACK = 1.1


@njit
def row_offsets(nf, off):
    """off_i = sum_{k < i} cnt_k over the rows of the lists nf (exclusive prefix sum of
    ``nf.cnt``, serial); returns the number of pairs sum_k cnt_k."""
    cnt = nf.cnt
    s = 0
    for i in range(cnt.shape[0]):
        off[i] = s
        s += cnt[i]
    return s


@pjit
def density_diagonal(x, nf, walls, consts, pd, v, rho, c, count, div):
    """The pass that opens an IISPH or DFSPH step with pair data, over the fluid and wall
    pairs of x(t):

        rho_i = sum_f m W_if + sum_b Psi_b W_ib                           [kg/m^3]
        c_i = (G_f + bfac G_b) . (G_f + G_b) + sum_f m^2 |grad W_if|^2    [kg^2 m^-(2d+2)]
        G_f = sum_f m grad W_if,  G_b = sum_b Psi_b grad W_ib

    (the summation density of ``sph.density_summation`` and the diagonal sums of
    ``iisph.diagonal_sums``: Ihmsen et al. 2014's a_ii = -dt^2 c_i / rho_i^2, Bender &
    Koschier 2017's alpha_i = rho_i / c_i; bfac the wall model's factor, ``walls.bfac``),
    ``count`` the neighbours within 2h (fluid and wall, not i itself), the pair data ``pd``
    (``lpsph.core.bundles.PairData``: every F(r_ij), Psi_b F(r_ib) and G_b) and, unless
    v is None, the velocity divergence of v (n, 3) [m/s] at x(t) into ``div``,

        div_i = D rho_i/Dt = m sum_f (v_i - v_f) . grad W_if + v_i . G_b    [kg/(m^3 s)]

    (``iisph.density_rate``; DFSPH's divergence solve warm-starts where it is positive). One
    pass instead of a density pass, a diagonal pass (and a divergence pass): each pair's
    square root serves W, F and the divergence. The sums are those of the separate passes,
    term for term; their order within a row is the compiler's (the fast-math flags let it
    vectorise each loop as it chooses), so rho and c differ from the separate passes' by a
    rounding (about 1e-16 relative, tests/solvers/test_pairs.py).

    v None compiles a kernel of its own without the divergence (numba prunes the ``v is
    None`` branches by the argument's type): a flag tested inside the pair loop keeps the
    compiler from vectorising it, and the pass took about twice as long without the
    divergence and 1.8x as long with it (3D dam break, 110,592 particles, 1 thread)."""
    nf_idx, nf_cnt = nf.idx, nf.cnt
    xb, nb_start, nb_idx, nb_cnt, psi = walls.xb, walls.start, walls.idx, walls.cnt, walls.psi
    bfac = walls.bfac
    m, inv_h, sig = consts.m, consts.inv_h, consts.sig
    off, fp, fw, gb = pd.off, pd.f, pd.fw, pd.gb  # (local names: the writes land, bundles.py)
    s2 = 4.0 / (inv_h * inv_h)
    for i in prange(x.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        vi0 = 0.0
        vi1 = 0.0
        vi2 = 0.0
        if v is not None:
            vi0 = v[i, 0]
            vi1 = v[i, 1]
            vi2 = v[i, 2]
        o = off[i]
        s = 0.0
        f0 = 0.0
        f1 = 0.0
        f2 = 0.0
        sq = 0.0
        dv = 0.0
        nn = 0
        for k in range(nf_cnt[i]):
            j = nf_idx[i, k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, x, j, consts)
            s += w_cubic_r2(r2, inv_h, sig)
            f = f_cubic_r2(r2, inv_h, sig)  # (self: d = 0 adds nothing)
            fp[o + k] = f
            cf = m * f
            f0 += cf * d0
            f1 += cf * d1
            f2 += cf * d2
            sq += cf * cf * r2
            nn += (r2 > 0.0) * (r2 < s2)
            if v is not None:
                dv += f * ((vi0 - v[j, 0]) * d0 + (vi1 - v[j, 1]) * d1 + (vi2 - v[j, 2]) * d2)
        s *= m
        b0 = 0.0
        b1 = 0.0
        b2 = 0.0
        for k in range(nb_start[i], nb_start[i] + nb_cnt[i]):
            j = nb_idx[k]
            d0, d1, d2, r2 = pair_offset(xi0, xi1, xi2, xb, j, consts)
            s += psi[j] * w_cubic_r2(r2, inv_h, sig)
            cf = psi[j] * f_cubic_r2(r2, inv_h, sig)
            fw[k] = cf
            b0 += cf * d0
            b1 += cf * d1
            b2 += cf * d2
            nn += (r2 > 0.0) * (r2 < s2)
        rho[i] = s
        count[i] = nn
        if v is not None:
            div[i] = m * dv + vi0 * b0 + vi1 * b1 + vi2 * b2
        gb[i, 0] = b0
        gb[i, 1] = b1
        gb[i, 2] = b2
        c[i] = ((f0 + bfac * b0) * (f0 + b0) + (f1 + bfac * b1) * (f1 + b1)
                + (f2 + bfac * b2) * (f2 + b2) + sq)


@pjit
def pressure_over_rho2(p, rho, q):
    """q_i = p_i / rho_i^2 [Pa m^6/kg^2 = m^5/(kg s^2)], the factor the pressure pass gathers
    (``sph.over_rho2_into``)."""
    over_rho2_into(p, rho, q)


@pjit
def pressure_pairs(q, nf, pd, walls, consts, pred, a_out, v_out, x_out):
    """The symmetric pressure acceleration of ``sph.pressure_accel`` at x(t) from the stored
    F, and the predictor after it:

        a_i = - m sum_f (q_i + q_f) F_if x_if - bfac q_i G_b,i
              - (1/rho_w^2) sum_b p_b Psi_b F_ib x_ib
        v*_i = v_i + dt (a_np,i + a_i),   x*_i = x_i + dt v*_i

    q = p / rho^2 (``pressure_over_rho2``) [m^5/(kg s^2)], a_out [m/s^2], v_out [m/s],
    x_out [m]; ``pred`` the predictor's x = x(t), v, a_np, dt (``bundles.Predictor``; a_np
    with no rows: none). The wall term is that of ``sph.pressure_accel`` (Psi_b (bfac
    p_i/rho_i^2 + p_b/rho_w^2) grad W_ib summed over the walls): its own-pressure part from
    the wall sum G_b, its wall-pressure part (the adami model's p_b = ``walls.pw``) over the
    wall pairs, skipped for the models without wall pressures (1/rho_w^2 = 0)."""
    nf_idx, nf_cnt = nf.idx, nf.cnt
    off, fp, fw, gb = pd.off, pd.f, pd.fw, pd.gb
    xb, nb_start, nb_idx, nb_cnt, pw = walls.xb, walls.start, walls.idx, walls.cnt, walls.pw
    bfac, inv_rho_w2 = walls.bfac, walls.inv_rho_w2
    m = consts.m
    x, v, a_np, dt = pred.x, pred.v, pred.a, pred.dt
    has_a = a_np.shape[0] > 0
    for i in prange(q.shape[0]):
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        qi = q[i]
        o = off[i]
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        for k in range(nf_cnt[i]):
            j = nf_idx[i, k]
            cq = -m * (qi + q[j]) * fp[o + k]
            a0 += cq * image(xi0 - x[j, 0], 0, consts)
            a1 += cq * image(xi1 - x[j, 1], 1, consts)
            a2 += cq * image(xi2 - x[j, 2], 2, consts)
        bq = bfac * qi
        a0 -= bq * gb[i, 0]
        a1 -= bq * gb[i, 1]
        a2 -= bq * gb[i, 2]
        if inv_rho_w2 != 0.0:
            w0 = 0.0
            w1 = 0.0
            w2 = 0.0
            for k in range(nb_start[i], nb_start[i] + nb_cnt[i]):
                j = nb_idx[k]
                cw = pw[j] * fw[k]
                w0 += cw * image(xi0 - xb[j, 0], 0, consts)
                w1 += cw * image(xi1 - xb[j, 1], 1, consts)
                w2 += cw * image(xi2 - xb[j, 2], 2, consts)
            a0 -= inv_rho_w2 * w0
            a1 -= inv_rho_w2 * w1
            a2 -= inv_rho_w2 * w2
        a_out[i, 0] = a0
        a_out[i, 1] = a1
        a_out[i, 2] = a2
        if has_a:
            a0 += a_np[i, 0]
            a1 += a_np[i, 1]
            a2 += a_np[i, 2]
        v0 = v[i, 0] + dt * a0
        v1 = v[i, 1] + dt * a1
        v2 = v[i, 2] + dt * a2
        v_out[i, 0] = v0
        v_out[i, 1] = v1
        v_out[i, 2] = v2
        x_out[i, 0] = xi0 + dt * v0
        x_out[i, 1] = xi1 + dt * v1
        x_out[i, 2] = xi2 + dt * v2


@pjit
def rate_pairs(x, u, nf, pd, consts, base, s, out):
    """out_i = base_i + s D_i(u) at x(t) from the stored F: the velocity divergence of
    ``iisph.density_rate``,

        D_i(u) = m sum_f F_if (u_i - u_f) . x_if + u_i . G_b,i      (static walls, u_b = 0)

    u (n, 3) [m/s] gives D rho_i/Dt [kg/(m^3 s)]; base [kg/m^3] and s [s] as there (``out``
    holds the pair sums before the last loop: it must not be ``base``). Each fluid pair once:
    its term F_if (u_i - u_f) . x_if is the same for f, added to both (module docstring)."""
    nf_idx, nf_cnt, k0 = nf.idx, nf.cnt, nf.k0
    off, fp, gb, slabs, wrap = pd.off, pd.f, pd.gb, pd.slabs, pd.slab_wrap
    m = consts.m
    n = u.shape[0]
    for i in prange(n):
        out[i] = 0.0
    ns = slabs.shape[0] - 1
    # the phases (``slab_starts``): the even slabs, then the odd ones; where the slab axis
    # wraps, the even ones from the third on, the odd ones, then the first slab alone
    for phase in range(2 + wrap):
        first = 0 if phase == 2 else 1 if phase == 1 else 2 * wrap
        tasks = 1 if phase == 2 else (ns - first + 1) // 2
        for h in prange(tasks):
            z = first + 2 * h
            for i in range(slabs[z], slabs[z + 1]):
                xi0 = x[i, 0]
                xi1 = x[i, 1]
                xi2 = x[i, 2]
                ui0 = u[i, 0]
                ui1 = u[i, 1]
                ui2 = u[i, 2]
                o = off[i]
                acc = 0.0
                for k in range(k0[i], nf_cnt[i]):
                    j = nf_idx[i, k]
                    t = fp[o + k] * ((ui0 - u[j, 0]) * image(xi0 - x[j, 0], 0, consts)
                                     + (ui1 - u[j, 1]) * image(xi1 - x[j, 1], 1, consts)
                                     + (ui2 - u[j, 2]) * image(xi2 - x[j, 2], 2, consts))
                    acc += t
                    out[j] += t
                out[i] += acc
    for i in prange(n):
        out[i] = base[i] + s * (m * out[i] + u[i, 0] * gb[i, 0] + u[i, 1] * gb[i, 1]
                                + u[i, 2] * gb[i, 2])


def slab_axis(grid) -> int:
    """The slowest axis of the cell order with more than one cell (z, y, then x)."""
    dims = [int(d) for d in grid.dims]
    return 2 if dims[2] > 1 else 1 if dims[1] > 1 else 0


def slab_wraps(grid) -> int:
    """1 where the slab axis (``slab_axis``) is periodic, else 0."""
    period = getattr(grid, "period", None)
    return int(period is not None and period[slab_axis(grid)] > 0.0)


def slab_starts(grid) -> np.ndarray:
    """The first particle of each slab of ``grid`` (``neighbors.Grid``, particles sorted by
    it), then n: the slabs are the cell layers across the slowest axis of the cell order
    (z in 3D, y in 2D, where the grid is one cell deep in z), one cell thick. A neighbour j
    > i of i (within one cell on every axis, later in the cell order) is in i's slab or the
    next, so the slabs of one parity touch disjoint particles.

    On a grid periodic across that axis (``periodic.PeriodicGrid``, at least 3 cells) a j > i
    of the first slab may lie in the last one across the seam, so the first slab writes to
    the last, the second and itself, while the last writes only to itself (its j > i across
    the seam have lower indices): ``rate_pairs`` then runs the even slabs from the third on,
    the odd ones, and the first slab alone (``slab_wrap``), each phase of disjoint writes."""
    dims = [int(d) for d in grid.dims]
    axis = slab_axis(grid)
    stride = int(np.prod(dims[:axis]))
    return np.ascontiguousarray(grid.cell_start[np.arange(dims[axis] + 1) * stride],
                                dtype=np.int64)


class PairStore:
    """The pair data of a solver (``PairData`` arrays, sized to the state's lists).

    ``bundle(state)`` returns the arrays for the current lists: the row offsets are recomputed
    when the lists change (``state.lists_version``), the F arrays regrow (with SLACK) when
    the lists hold more pairs than they have entries. dtype None (``pair_data = off``):
    nothing is stored, and ``bundle`` is not to be called."""

    def __init__(self, dtype):
        self.dtype = dtype
        self._version = -1
        width = np.float64 if dtype is None else dtype
        self.off = np.zeros(0, np.int64)
        self.slabs = np.zeros(1, np.int64)
        self.slab_wrap = 0
        self.gb = np.zeros((0, 3))
        self.f = np.zeros(0, width)
        self.fw = np.zeros(0, width)

    @property
    def stored(self) -> bool:
        return self.dtype is not None

    def bundle(self, state) -> PairData:
        n = state.n
        if self.gb.shape[0] != n:
            self.gb = np.zeros((n, 3))
            self.off = np.zeros(n, np.int64)
            self._version = -1
        if self._version != state.lists_version:
            pairs = row_offsets(state.nf, self.off)
            self.slabs = slab_starts(state.grid)
            self.slab_wrap = slab_wraps(state.grid)
            wall_pairs = state.nb.pairs()
            if self.f.shape[0] < pairs:
                self.f = np.zeros(int(SLACK * pairs) + 1, self.dtype)
            if self.fw.shape[0] < wall_pairs:
                self.fw = np.zeros(int(SLACK * wall_pairs) + 1, self.dtype)
            self._version = state.lists_version
        return PairData(self.off, self.f, self.fw, self.gb, self.slabs, self.slab_wrap)

    def nbytes(self) -> int:
        return (self.off.nbytes + self.gb.nbytes + self.f.nbytes + self.fw.nbytes
                + self.slabs.nbytes)
