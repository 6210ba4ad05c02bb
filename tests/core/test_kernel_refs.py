"""NumPy references for numba kernels: each kernel against a slow, direct O(n^2) evaluation of
the formula in its docstring on a small jittered lattice (or a real wall set), so a wrong
neighbour row, a dropped term, a wrong constant or a wrong branch shows up as a mismatch.

Kernels: Akinci boundary volumes (``sph.boundary_psi``), gravity plus viscosity
(``sph.viscosity_accel``, ``sph.viscosity_accel_morris``), the surface volume sum
(``surface.volume_sum``), the domain check
(``guards.inside_domain``), the Local Poisson pressure (``solvers.lpsph.lp_pressure``), the
per-particle kernels of a step (density error and its norms, the Euler and predictor
updates, norms, energy, finiteness), the transpose of compressed rows, the surface
distance's Dijkstra, the state's displacement and permutation kernels and the cubic spline.
"""

import math

import numpy as np
import pytest

from lpsph.core import sph
from lpsph.core.bundles import Viscosity, constants
from lpsph.core.kernels import kernel_grad, kernel_w, sigma
from lpsph.core.neighbors import CSRNeighbors, build_grid, neighbor_lists, query
from lpsph.core.state import State, make_fluid, pad3
from lpsph.core.surface import volume_sum
from lpsph.inputs.scenes import build_scene
from lpsph.run import guards
from lpsph.solvers.lpsph import local_poisson, lp_pressure
from lpsph.solvers.walls import transpose_csr

RHO0 = 1000.0
G = np.array([0.0, -9.81, 0.0])


def _dist(a, b):
    """All pairwise distances [m] between the rows of a (n, 3) and b (k, 3)."""
    return np.sqrt(((a[:, None, :] - b[None, :, :]) ** 2).sum(-1))


def _lattice(dim, side, dx, jitter, rng):
    """side^dim points of spacing dx [m], each moved by a normal jitter (fraction of dx); (n, 3)."""
    axis = np.arange(side) * dx
    mesh = np.meshgrid(*([axis] * dim), indexing="ij")
    x = np.stack([a.ravel() for a in mesh], axis=1)
    x = x + rng.normal(scale=jitter * dx, size=x.shape)
    return pad3(x)


# -- Akinci boundary volumes ---------------------------------------------------------------------

@pytest.mark.parametrize("scene,res", [("hydrostatic_2d", "0.5"), ("hydrostatic_3d", "0.3")])
def test_boundary_psi_matches_direct_sum(scene, res):
    """Psi_b = rho0 / sum_k W_bk over every wall particle k within the support, self included
    (Akinci et al. 2012), on the walls of a real scene; wall particles at edges and corners
    have fewer neighbours, so they carry a larger Psi than those in the middle of a wall."""
    sc = build_scene(scene, res, boundary="akinci")
    fl = make_fluid(sc, RHO0, 9.81)
    xb = pad3(sc.x_boundary)
    gb = build_grid(xb, fl.support)
    xb = np.ascontiguousarray(xb[gb.order])
    bb = query(xb, xb, gb, fl.support, capacity=8)  # small capacity: the rows regrow
    out = np.full(xb.shape[0], -1.0)
    sph.boundary_psi(xb, bb, RHO0, fl.consts, out)
    W = kernel_w(_dist(xb, xb), fl.h, sc.dim)  # zero beyond 2h
    ref = RHO0 / W.sum(1)
    np.testing.assert_allclose(out, ref, rtol=1e-12)
    assert out.max() > 1.2 * out.min()
    # a single straight row of spacing dx: sum_k W = sum over the row, independent of the scene
    if sc.dim == 2:
        k = np.arange(-3, 4) * sc.dx
        mid = np.median(out)
        assert mid == pytest.approx(RHO0 / kernel_w(np.abs(k), fl.h, 2).sum(), rel=1e-12)


# -- gravity plus viscosity ----------------------------------------------------------------------

def _viscosity_numpy(x, v, rho, m, h, alpha, c_s, mu, dim, g, form="monaghan"):
    """Gravity + Monaghan artificial viscosity + the mu term in Monaghan's (2005) form or in
    Morris, Fox & Zhu's (1997), summed over all pairs j != i inside the support, one particle
    i at a time."""
    n = x.shape[0]
    eps2 = 0.01 * h * h
    out = np.tile(g, (n, 1)).astype(float)
    for i in range(n):
        xij = x[i] - x
        r2 = (xij * xij).sum(1)
        nb = (r2 < 4 * h * h) & (np.arange(n) != i)
        xij, r2 = xij[nb], r2[nb]
        gw = kernel_grad(xij[:, :dim], h, dim)
        vij = v[i] - v[nb]
        vx = (vij * xij).sum(1)
        if alpha > 0:  # approaching pairs only
            rho_ij = 0.5 * (rho[i] + rho[nb])
            pi_ij = np.where(vx < 0, -alpha * c_s * h * vx / (rho_ij * (r2 + eps2)), 0.0)
            out[i, :dim] -= (m * pi_ij[:, None] * gw).sum(0)
        if mu > 0 and form == "monaghan":
            lap = 2 * (dim + 2) * ((m / rho[nb] * vx / (r2 + eps2))[:, None] * gw).sum(0)
            out[i, :dim] += mu / rho[i] * lap
        if mu > 0 and form == "morris":  # m (mu_i + mu_j) / (rho_i rho_j) (x_ij . grad W) / (...)
            xgw = (xij[:, :dim] * gw).sum(1)
            c = m * 2 * mu / (rho[i] * rho[nb]) * xgw / (r2 + eps2)
            out[i, :dim] += (c[:, None] * vij[:, :dim]).sum(0)
    return out


_VISCOSITY_KERNELS = {"monaghan": sph.viscosity_accel, "morris": sph.viscosity_accel_morris}


@pytest.mark.parametrize("form", ["monaghan", "morris"])
@pytest.mark.parametrize("alpha,mu", [(0.5, 0.0), (0.0, 0.8), (0.3, 0.5), (0.0, 0.0)])
@pytest.mark.parametrize("dim", [2, 3])
def test_viscosity_accel_forms_match_pair_sum(dim, alpha, mu, form, rng):
    """Both viscosity terms and gravity from ``viscosity_accel`` (Monaghan 2005 form of the mu
    term) and ``viscosity_accel_morris`` (Morris et al. 1997 form) equal their docstrings'
    pair sums (Pi_ij only for approaching pairs, eps^2 = 0.01 h^2, rho_ij the mean; Monaghan's
    factor 2(d + 2) on (v_ij . x_ij) grad W, Morris's (mu_i + mu_j) / (rho_i rho_j) on
    (x_ij . grad W) v_ij) on a jittered lattice with random velocities and densities."""
    dx = 0.02
    h = 1.3 * dx
    x = _lattice(dim, 9 if dim == 2 else 5, dx, 0.15, rng)
    xs, _, nb = neighbor_lists(x, 2 * h)
    n = xs.shape[0]
    v = np.zeros((n, 3))
    v[:, :dim] = rng.normal(scale=0.5, size=(n, dim))
    rho = rng.uniform(980.0, 1020.0, n)
    m = RHO0 * dx**dim
    c_s = 20.0
    out = np.empty((n, 3))
    args = (xs, v, rho, nb, constants(m, h, sigma(h, dim), dim), Viscosity(alpha, c_s, mu),
            tuple(G), out)
    if form == "morris":
        sph.viscosity_accel_morris(*args)
    else:
        sph.viscosity_accel(*args)
    ref = _viscosity_numpy(xs, v, rho, m, h, alpha, c_s, mu, dim, G, form)
    scale = np.abs(ref - G).max() if alpha or mu else 1.0
    np.testing.assert_allclose(out, ref, rtol=1e-9, atol=1e-10 * scale)
    if alpha or mu:
        assert np.abs(out - G).max() > 1e-3  # the viscosity terms are not negligible here
    if dim == 2:
        assert (out[:, 2] == 0).all()
    if mu and form == "morris":  # the two forms differ (Monaghan's is not the Laplacian)
        other = _viscosity_numpy(xs, v, rho, m, h, alpha, c_s, mu, dim, G, "monaghan")
        assert np.abs(other - ref).max() > 0.01 * scale


def _quadratic_laplacian(dim, h_over_dx, form, field):
    """The mu term's acceleration over mu / rho0 at the centre particle of a resting lattice
    (rho = rho0) for v = (y^2, 0, 0) (shear, div v = 0) or v = (x^2, 0, 0) (stretch,
    grad div v = (2, 0, 0)), over the exact Laplacian (2, 0, 0)."""
    dx = 0.01
    h = h_over_dx * dx
    side = 15 if dim == 2 else 11  # the centre's support (2h <= 4 dx) lies inside
    axis = (np.arange(side) - side // 2) * dx
    mesh = np.meshgrid(*([axis] * dim), indexing="ij")
    x = pad3(np.stack([a.ravel() for a in mesh], axis=1))
    xs, _, nb = neighbor_lists(x, 2 * h)
    n = xs.shape[0]
    v = np.zeros((n, 3))
    v[:, 0] = xs[:, 1] ** 2 if field == "shear" else xs[:, 0] ** 2
    out = np.empty((n, 3))
    mu = 1.0
    _VISCOSITY_KERNELS[form](xs, v, np.full(n, RHO0), nb,
                             constants(RHO0 * dx**dim, h, sigma(h, dim), dim),
                             Viscosity(0.0, 0.0, mu), (0.0, 0.0, 0.0), out)
    centre = np.flatnonzero((np.abs(xs[:, :dim]) < 0.5 * dx).all(1))[0]
    return out[centre] / (mu / RHO0 * 2.0)


@pytest.mark.parametrize("h_over_dx", [1.0, 1.2, 1.3, 1.5, 2.0])
@pytest.mark.parametrize("dim", [2, 3])
def test_morris_viscosity_is_the_laplacian_of_a_quadratic_field(dim, h_over_dx):
    """The Morris form applied to a quadratic velocity on a lattice gives the exact Laplacian
    at an interior particle, for a shear and a stretching field alike, within its
    discretisation error: the lattice sum of Brookshaw's operator and the eps^2 = 0.01 h^2
    softening, measured within 2.7 % at h/dx from 1 to 2 in 2D and 3D (3 % allowed)."""
    for field in ("shear", "stretch"):
        r = _quadratic_laplacian(dim, h_over_dx, "morris", field)
        assert r[0] == pytest.approx(1.0, abs=0.03)
        np.testing.assert_allclose(r[1:], 0.0, atol=1e-9)


@pytest.mark.parametrize("dim", [2, 3])
def test_monaghan_viscosity_is_lap_plus_twice_grad_div(dim):
    """The Monaghan (2005) form is not the Laplacian: its continuum limit is
    lap v + 2 grad div v, so a stretching field v = (x^2, 0) gets about 3 times the
    Laplacian (2 + 2 * 2 over 2), a shear field v = (y^2, 0) about 1 times, and on the
    lattice at small h/dx much less (2D: 0.79 at h = 1.2 dx, 0.66 at h = dx, the numbers
    docs/physics.md quotes)."""
    for h_over_dx in (1.5, 2.0):
        shear = _quadratic_laplacian(dim, h_over_dx, "monaghan", "shear")[0]
        stretch = _quadratic_laplacian(dim, h_over_dx, "monaghan", "stretch")[0]
        assert shear == pytest.approx(1.0, abs=0.07)
        assert stretch == pytest.approx(3.0, abs=0.1)
    if dim == 2:
        assert _quadratic_laplacian(2, 1.2, "monaghan", "shear")[0] == pytest.approx(0.79, abs=0.005)
        assert _quadratic_laplacian(2, 1.0, "monaghan", "shear")[0] == pytest.approx(0.66, abs=0.005)


@pytest.mark.parametrize("dim", [2, 3])
def test_viscosity_properties(dim, rng):
    """Independent of the formula's details: a uniform translation feels gravity only (both
    terms depend on velocity differences), and artificial viscosity conserves momentum
    (Pi_ij symmetric, grad W antisymmetric: sum_i m (a_i - g) = 0)."""
    dx = 0.02
    h = 1.2 * dx
    x = _lattice(dim, 8 if dim == 2 else 5, dx, 0.15, rng)
    xs, _, nb = neighbor_lists(x, 2 * h)
    n = xs.shape[0]
    rho = rng.uniform(980.0, 1020.0, n)
    m = RHO0 * dx**dim
    out = np.empty((n, 3))
    v = np.zeros((n, 3))
    v[:, :dim] = [0.7, -0.3, 0.2][:dim]
    consts = constants(m, h, sigma(h, dim), dim)
    sph.viscosity_accel(xs, v, rho, nb, consts, Viscosity(0.5, 20.0, 0.8), tuple(G), out)
    np.testing.assert_allclose(out, np.tile(G, (n, 1)), rtol=0, atol=1e-12)
    v[:, :dim] = rng.normal(scale=0.5, size=(n, dim))
    sph.viscosity_accel(xs, v, rho, nb, consts, Viscosity(0.5, 20.0, 0.0), tuple(G), out)
    visc = out - G
    assert np.abs(visc).max() > 1.0
    np.testing.assert_allclose((m * visc).sum(0), 0.0, atol=1e-10 * m * np.abs(visc).sum())


# -- surface volume sum --------------------------------------------------------------------------

def _state(scene, res, boundary, jitter, rng):
    sc = build_scene(scene, res, boundary=boundary)
    fl = make_fluid(sc, RHO0, 9.81)
    st = State(sc, fl)
    if jitter:
        st.x[:, : sc.dim] += rng.normal(scale=jitter * fl.dx, size=(st.n, sc.dim))
    st.update_neighbors()
    return sc, fl, st


@pytest.mark.parametrize("scene,res", [("hydrostatic_2d", "0.5"), ("hydrostatic_3d", "0.4")])
@pytest.mark.parametrize("boundary", ["filled", "akinci"])
def test_volume_sum_matches_direct_sum(scene, res, boundary, rng):
    """s_i = sum_f (m / rho0) W_if + sum_b (Psi_b / rho0) W_ib over every fluid and wall
    particle, with the state's lists (Akinci walls: Psi varies per wall particle)."""
    sc, fl, st = _state(scene, res, boundary, 0.1, rng)
    out = np.full(st.n, -1.0)
    volume_sum(st.x, st.nf, st.walls(), fl.consts, RHO0, out)
    Wf = kernel_w(_dist(st.x, st.x), fl.h, sc.dim)
    Wb = kernel_w(_dist(st.x, st.xb), fl.h, sc.dim)
    ref = fl.mass / RHO0 * Wf.sum(1) + Wb @ (st.psi / RHO0)
    np.testing.assert_allclose(out, ref, rtol=1e-12)


def test_volume_sum_flags_the_free_surface_only():
    """On the resting 2D tank (filled walls) the top row is the free surface (s < 0.9, the
    default threshold) and every other particle, walls included in their sums, is not."""
    sc, fl, st = _state("hydrostatic_2d", "0.5", "filled", 0.0, None)
    out = np.empty(st.n)
    volume_sum(st.x, st.nf, st.walls(), fl.consts, RHO0, out)
    top = st.x[:, 1] > st.x[:, 1].max() - 0.5 * fl.dx
    assert (out[top] < 0.9).all() and (out[~top] >= 0.9).all()
    assert np.abs(out[~top] - 1.0).max() < 0.05


# -- domain check --------------------------------------------------------------------------------

def _inside_numpy(x, lo, hi, dim):
    ok = np.isfinite(x).all(1)
    with np.errstate(invalid="ignore"):
        ok &= ((x[:, :dim] >= lo[:dim]) & (x[:, :dim] <= hi[:dim])).all(1)
    return ok


@pytest.mark.parametrize("dim", [2, 3])
def test_inside_domain_edge_rows(dim):
    """Inside, on the faces (kept: closed box), outside along each axis, NaN and +-inf in any
    component (never kept; in 2D, z outside [lo, hi] does not matter but a non-finite z does)."""
    lo = np.array([0.0, 0.0, 0.0])
    hi = np.array([1.0, 2.0, 3.0])
    rows = [
        ([0.5, 1.0, 1.5], True), ([0.0, 0.0, 0.0], True), ([1.0, 2.0, 3.0], True),
        ([-1e-12, 1.0, 1.5], False), ([1.0 + 1e-12, 1.0, 1.5], False),
        ([0.5, -1e-12, 1.5], False), ([0.5, 2.0 + 1e-9, 1.5], False),
        ([0.5, 1.0, -0.1], dim == 2), ([0.5, 1.0, 3.5], dim == 2),
        ([np.nan, 1.0, 1.5], False), ([0.5, np.nan, 1.5], False), ([0.5, 1.0, np.nan], False),
        ([np.inf, 1.0, 1.5], False), ([0.5, -np.inf, 1.5], False), ([0.5, 1.0, np.inf], False),
    ]
    x = np.array([r for r, _ in rows])
    want = np.array([k for _, k in rows])
    keep = np.ones(len(rows), dtype=np.bool_)
    k = guards.inside_domain(x, lo, hi, dim, keep)
    np.testing.assert_array_equal(keep, want)
    assert k == want.sum()
    np.testing.assert_array_equal(keep, _inside_numpy(x, lo, hi, dim))


@pytest.mark.parametrize("dim", [2, 3])
def test_inside_domain_count_on_many_rows(dim, rng):
    """The parallel count equals the NumPy mask's count on 20,000 rows with outliers, NaN and
    inf scattered through them."""
    n = 20_000
    lo = np.array([-1.0, 0.0, -0.5])
    hi = np.array([1.0, 2.0, 0.5])
    x = rng.uniform(-1.2, 2.2, size=(n, 3))
    bad = rng.choice(n, 300, replace=False)
    x[bad[:100], rng.integers(0, 3, 100)] = np.nan
    x[bad[100:200], rng.integers(0, 3, 100)] = np.inf
    x[bad[200:], rng.integers(0, 3, 100)] = -np.inf
    keep = np.zeros(n, dtype=np.bool_)
    k = guards.inside_domain(x, lo, hi, dim, keep)
    ref = _inside_numpy(x, lo, hi, dim)
    np.testing.assert_array_equal(keep, ref)
    assert k == ref.sum() and 0 < k < n


# -- Local Poisson pressure ----------------------------------------------------------------------

DT = 1e-3


def _ball_radius(dim, V):
    return (3.0 * V / (4.0 * math.pi)) ** (1.0 / 3.0) if dim == 3 else np.sqrt(V / math.pi)


def _self_integral(dim, r, l, dirichlet, printed=False):
    """int over a ball of radius r centred on the pole of Phi (free) or Phi - Phi(l);
    printed: the paper's printed 2D near term (2 ln r - 1) r^2 / 2 instead."""
    if printed:
        return 0.5 * r * r * (2.0 * np.log(r) - 1.0)
    if dim == 3:
        return 0.5 * r * r - (r**3 / (3.0 * l) if dirichlet else 0.0)
    return 0.25 * r * r * (1.0 - 2.0 * np.log(r / l if dirichlet else r))


def _lp_numpy(x, rho, lrad, m, dim, dirichlet, clamp, printed=False, fixed=None, planes=()):
    """p_i of the lpsph module docstring by brute force, plus the per-particle sum of the
    magnitudes of its terms (the scale of rounding). printed: the paper's printed 2D terms;
    fixed: a fixed particle radius [m] instead of the ball of volume m / rho; planes: wall
    planes (axis, coordinate) whose mirror images of every source enter too."""
    n = x.shape[0]
    c = 1.0 / (RHO0 * DT * DT)
    f = (rho - RHO0) * rho * c  # source f_j [Pa/m^2]
    rad = _ball_radius(dim, m / rho) if fixed is None else np.full(n, fixed)
    eps = (2.0 / 3.0) * rad if dim == 3 else rad * math.exp(-0.5)
    p = np.empty(n)
    scale = np.empty(n)
    for i in range(n):
        li = lrad[i]
        terms = [f[i] * _self_integral(dim, rad[i], max(li, rad[i]), dirichlet, printed)]
        if li > eps[i]:  # otherwise the local ball holds the particle's own ball only
            sources = [(j, x[j], j == i) for j in range(n)]
            for a, w in planes:  # the images x_j' of the sources across each wall plane
                if abs(x[i, int(a)] - w) < li:
                    for j in range(n):
                        xj = x[j].copy()
                        xj[int(a)] = 2.0 * w - xj[int(a)]
                        sources.append((j, xj, False))
            for j, xj, own in sources:
                r = float(np.linalg.norm(x[i] - xj))
                if own or r > li:
                    continue
                if r <= eps[j]:  # x_i inside j's own ball: the near form
                    terms.append(f[j] * _self_integral(dim, rad[j], li, dirichlet, printed))
                else:  # far: Phi at the centre times V_j
                    sj = m * (rho[j] - RHO0) * c
                    if printed:  # the printed 2D far term, m (rho - rho0) rho ln r / (rho0 dt^2)
                        phi = rho[j] * math.log(r)
                    elif dim == 3:
                        phi = 1.0 / (4.0 * math.pi * r) - (1.0 / (4.0 * math.pi * li) if dirichlet else 0.0)
                    else:
                        phi = -math.log(r / li if dirichlet else r) / (2.0 * math.pi)
                    terms.append(sj * phi)
        s = float(np.sum(terms))
        p[i] = max(s, 0.0) if clamp else s
        scale[i] = float(np.sum(np.abs(terms)))
    return p, scale, rad, eps


def _lp_case(dim, rng):
    """A jittered lattice with a non-uniform density (expanded for x below the middle,
    compressed above) and two particles moved close together, so the neighbour near form is
    taken too."""
    dx = 0.02
    h = 1.2 * dx if dim == 2 else dx
    x = _lattice(dim, 10 if dim == 2 else 6, dx, 0.12, rng)
    x[1] = x[0] + np.array([0.2, 0.1, 0.0 if dim == 2 else 0.05]) * dx
    n = x.shape[0]
    xc = x[:, 0].mean()  # expanded on one side, compressed on the other: p of both signs
    rho = RHO0 * (1.0 + 0.02 * np.tanh((x[:, 0] - xc) / dx) + rng.uniform(-0.005, 0.005, n))
    return dx, h, x, rho


LCASES = {"0": 0.0, "h": 1.0, "2h": 2.0, "3.5h": 3.5, "mixed": None, "inf": math.inf}


@pytest.mark.parametrize("clamp", [False, True])
@pytest.mark.parametrize("lcase", LCASES)
@pytest.mark.parametrize("green", ["free", "dirichlet"])
@pytest.mark.parametrize("dim", [2, 3])
def test_lp_pressure_matches_brute_force(dim, green, lcase, clamp, rng):
    """lp_pressure over the grid equals the O(n^2) sum of the near and far terms for a local
    radius of 0 (self term only), h, 2h (the grid cell), 3.5h (beyond one cell), a random
    radius per particle in [0, 3h] and inf (3D; 2D only with the free form)."""
    dirichlet = green == "dirichlet"
    if lcase == "inf" and dim == 2 and dirichlet:
        pytest.skip("the 2D Dirichlet form needs a finite radius (the solver refuses it)")
    dx, h, x, rho = _lp_case(dim, rng)
    n = x.shape[0]
    m = RHO0 * dx**dim
    if lcase == "mixed":
        lrad = rng.uniform(0.0, 3.0 * h, n)
    elif lcase == "inf":
        lrad = np.full(n, np.inf)
    else:
        lrad = np.full(n, LCASES[lcase] * h)
    g = build_grid(x, 2.0 * h)
    xs = np.ascontiguousarray(x[g.order])
    rs, ls = rho[g.order], lrad[g.order]
    ref, scale, rad, eps = _lp_numpy(xs, rs, ls, m, dim, dirichlet, clamp)
    out = np.full(n, np.nan)
    lp_pressure(xs, rs, rad, ls, g, local_poisson(m, RHO0, DT, dim, dirichlet, clamp, False), out)
    err = np.abs(out - ref)
    assert (err <= 1e-10 * scale).all(), (err / scale).max()
    close = np.linalg.norm(xs[:, None] - xs[None], axis=-1) <= eps[None, :]
    np.fill_diagonal(close, False)
    assert close.any()  # the near form for a neighbour is exercised
    if clamp:  # the clamp acted on some particles and left the others
        assert (out == 0).any() and (out > 0).any()
    else:
        assert (out < 0).any() and (out > 0).any()
    if lcase == "0":  # self term only, in closed form: l_e = r_i in the Dirichlet form
        f = (rs - RHO0) * rs / (RHO0 * DT * DT)
        if dirichlet:
            own = f * rad**2 / (6.0 if dim == 3 else 4.0)
        else:
            own = f * rad**2 / 2.0 if dim == 3 else f * rad**2 / 4.0 * (1.0 - 2.0 * np.log(rad))
        np.testing.assert_allclose(out, np.maximum(own, 0.0) if clamp else own, rtol=1e-12)


@pytest.mark.parametrize("reading", ["printed", "h", "support"])
@pytest.mark.parametrize("lcase", ["0", "2h", "mixed"])
def test_lp_pressure_readings_match_brute_force(reading, lcase, rng):
    """The paper's printed 2D terms (free form) and the fixed particle radii h and 2h (2D
    derived free form, 3D Dirichlet) against the brute-force sum."""
    dim = 3 if reading == "support" else 2
    dx, h, x, rho = _lp_case(dim, rng)
    n = x.shape[0]
    m = RHO0 * dx**dim
    lrad = rng.uniform(0.0, 3.0 * h, n) if lcase == "mixed" else np.full(n, LCASES[lcase] * h)
    g = build_grid(x, 2.0 * h)
    xs = np.ascontiguousarray(x[g.order])
    rs, ls = rho[g.order], lrad[g.order]
    printed = reading == "printed"
    dirichlet = dim == 3
    fixed = {"h": h, "support": 2.0 * h}.get(reading)
    ref, scale, rad, eps = _lp_numpy(xs, rs, ls, m, dim, dirichlet, False, printed, fixed)
    out = np.full(n, np.nan)
    lp_pressure(xs, rs, rad, ls, g, local_poisson(m, RHO0, DT, dim, dirichlet, False, printed),
                out)
    assert (np.abs(out - ref) <= 1e-10 * scale).all()
    if printed:  # negative where compressed (r, |x_ij| < 1 m): the sign the derivation flips
        assert (out[rs > RHO0 * 1.01] < 0).all()
    else:
        assert (out[rs > RHO0 * 1.01] > 0).all()


def test_abs_error_norms_match_numpy(rng):
    """Two-sided error norms: (mean, max) of |rho - rho0| / rho0, under-density counted."""
    rho = RHO0 * (1.0 + rng.uniform(-0.05, 0.03, 500))
    mean, mx = sph.abs_error_norms(rho, RHO0)
    e = np.abs(rho - RHO0) / RHO0
    assert mean == pytest.approx(e.mean(), rel=1e-12) and mx == e.max()
    assert mx > 0.03  # the largest error is an under-density, which compression-only drops
    assert sph.abs_error_norms(np.zeros(0), RHO0) == (0.0, 0.0)


@pytest.mark.parametrize("dim", [2, 3])
def test_radii_match_numpy(dim, rng):
    """_radii: the ball or disc of volume m / rho (mode 0), m / rho0 (mode 1), a fixed length
    (mode 2)."""
    from lpsph.solvers.lpsph import _radii

    m = RHO0 * 0.01**dim
    rho = RHO0 * (1.0 + rng.uniform(-0.02, 0.02, 50))
    out = np.empty(50)
    for mode, V in ((0, m / rho), (1, np.full(50, m / RHO0))):
        _radii(rho, m, dim, mode, RHO0, 0.0, out)
        np.testing.assert_allclose(out, _ball_radius(dim, V), rtol=1e-12)
    _radii(rho, m, dim, 2, RHO0, 0.024, out)
    assert (out == 0.024).all()


@pytest.mark.parametrize("dim", [2, 3])
def test_lp_pressure_wall_images_match_brute_force(dim, rng):
    """With wall planes (lp_walls = mirror) lp_pressure adds, for every wall plane within
    l_i of x_i, the mirror images of all sources within l_i: the O(n^2) sum over the sources
    and their images agrees. Planes just below and left of the lattice, at 2h and at a
    random radius in [0, 3h]."""
    dx, h, x, rho = _lp_case(dim, rng)
    n = x.shape[0]
    m = RHO0 * dx**dim
    planes = [(0.0, float(x[:, 0].min()) - 0.5 * dx), (1.0, float(x[:, 1].min()) - 0.5 * dx)]
    for lrad in (np.full(n, 2.0 * h), rng.uniform(0.0, 3.0 * h, n)):
        g = build_grid(x, 2.0 * h)
        xs = np.ascontiguousarray(x[g.order])
        rs, ls = rho[g.order], lrad[g.order]
        ref, scale, rad, _ = _lp_numpy(xs, rs, ls, m, dim, True, False, planes=planes)
        plain, _, _, _ = _lp_numpy(xs, rs, ls, m, dim, True, False)
        out = np.full(n, np.nan)
        lp_pressure(xs, rs, rad, ls, g, local_poisson(m, RHO0, DT, dim, True, False, False), out,
                    np.array(planes))
        err = np.abs(out - ref)
        assert (err <= 1e-10 * scale).all(), (err / scale).max()
        assert np.abs(ref - plain).max() > 1e-3 * np.abs(plain).max()  # the images count


# -- per-particle kernels of the step --------------------------------------------------------

def test_density_error_and_its_norms_match_numpy(rng):
    """density_error: e_i = max(rho_i - rho0, 0) / rho0 (under-density counts as 0);
    error_norms: (mean, max) of e, and (0, 0) for no particle."""
    rho = RHO0 * (1.0 + rng.uniform(-0.03, 0.02, 700))
    e = np.full(700, -1.0)
    sph.density_error(rho, RHO0, e)
    ref = np.maximum(rho - RHO0, 0.0) / RHO0
    np.testing.assert_allclose(e, ref, rtol=1e-14, atol=0.0)
    assert (e == 0).any() and (e > 0).any()
    mean, mx = sph.error_norms(e)
    assert mean == pytest.approx(ref.mean(), rel=1e-12) and mx == ref.max()
    assert sph.error_norms(np.zeros(0)) == (0.0, 0.0)


def test_euler_and_predictor_updates_match_numpy(rng):
    """euler_update: v' = v + dt a, x' = x + dt v'; predict_update: the same with a1 + a2;
    both also in place (outputs the inputs, as WCSPH integrates); fill_rows: every row g."""
    n, dt = 300, 2.5e-3
    x, v, a1, a2 = (rng.normal(size=(n, 3)) for _ in range(4))
    xo, vo = np.empty((n, 3)), np.empty((n, 3))
    sph.euler_update(x, v, a1, dt, xo, vo)
    np.testing.assert_allclose(vo, v + dt * a1, rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(xo, x + dt * (v + dt * a1), rtol=1e-15, atol=1e-15)
    sph.predict_update(x, v, a1, a2, dt, xo, vo)
    np.testing.assert_allclose(vo, v + dt * (a1 + a2), rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(xo, x + dt * (v + dt * (a1 + a2)), rtol=1e-15, atol=1e-15)
    xi, vi = x.copy(), v.copy()
    sph.euler_update(xi, vi, a1, dt, xi, vi)
    np.testing.assert_allclose(xi, x + dt * (v + dt * a1), rtol=1e-15, atol=1e-15)
    g = np.array([0.5, -9.81, 2.0])
    sph.fill_rows(g, xo)
    np.testing.assert_array_equal(xo, np.broadcast_to(g, (n, 3)))


def test_norms_energy_and_finiteness_match_numpy(rng):
    """kinetic_energy = m/2 sum |v|^2; max_norm = max |a_i|; max_norm_sum = max |a_i + b_i|;
    all_finite is False for one NaN or inf anywhere."""
    n, m = 400, 0.37
    v, a, b = (rng.normal(size=(n, 3)) for _ in range(3))
    assert sph.kinetic_energy(v, m) == pytest.approx(0.5 * m * (v * v).sum(), rel=1e-12)
    assert sph.max_norm(a) == pytest.approx(np.linalg.norm(a, axis=1).max(), rel=1e-14)
    assert sph.max_norm_sum(a, b) == pytest.approx(np.linalg.norm(a + b, axis=1).max(), rel=1e-14)
    assert sph.max_norm(np.zeros((0, 3))) == 0.0
    assert guards.all_finite(a)
    for bad in (np.nan, np.inf, -np.inf):
        for k in range(3):
            c = a.copy()
            c[n // 2, k] = bad
            assert not guards.all_finite(c)


@pytest.mark.parametrize("dim", [2, 3])
def test_transpose_csr_matches_a_dense_transpose(dim, rng):
    """transpose_csr: for each wall particle, the fluid particles whose rows hold it, in
    increasing order; on the fluid-wall lists of a scene (most rows empty) the dense
    adjacency matrix transposed."""
    sc, fl, st = _state("hydrostatic_2d" if dim == 2 else "hydrostatic_3d",
                        "0.5" if dim == 2 else "0.4", "filled", 0.1, rng)
    nw = st.xb.shape[0]
    nnz = int(st.nb.cnt.sum())
    out = CSRNeighbors(np.full(nw, -1, np.int64), np.full(nnz + 3, -1, np.int32),
                       np.full(nw, -1, np.int32))
    transpose_csr(st.nb, nw, out)
    dense = np.zeros((st.n, nw), bool)
    for i in range(st.n):
        dense[i, st.nb.idx[st.nb.start[i]: st.nb.start[i] + st.nb.cnt[i]]] = True
    assert nnz > 0 and (out.cnt == 0).any() and (out.cnt > 0).any()
    for w in range(nw):
        got = out.idx[out.start[w]: out.start[w] + out.cnt[w]]
        np.testing.assert_array_equal(got, np.flatnonzero(dense[:, w]))
    np.testing.assert_array_equal(out.start, np.concatenate([[0], np.cumsum(out.cnt)[:-1]]))


def test_surface_distance_dijkstra_matches_scipy(rng):
    """_dijkstra: offset + the shortest path [m] over the neighbour graph (edge |x_ij|) from
    the nearest surface particle, inf beyond the cutoff; scipy's Dijkstra on the same
    graph is the reference."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    from lpsph.core.surface import _dijkstra

    sc, fl, st = _state("hydrostatic_2d", "0.5", "filled", 0.15, rng)
    rows, cols = [], []
    for i in range(st.n):
        js = st.nf.idx[i, : st.nf.cnt[i]]
        js = js[js != i]
        rows += [i] * len(js)
        cols += js.tolist()
    rows, cols = np.array(rows), np.array(cols)
    w = np.linalg.norm(st.x[rows] - st.x[cols], axis=1)
    graph = csr_matrix((w, (rows, cols)), shape=(st.n, st.n))
    surface = st.x[:, 1] > st.x[:, 1].max() - 0.5 * fl.dx
    offset = 0.5 * fl.dx
    for cutoff in (np.inf, 6 * fl.dx):
        got = np.empty(st.n)
        _dijkstra(st.x, st.nf, surface, offset, cutoff, got)
        ref = offset + dijkstra(graph, indices=np.flatnonzero(surface), min_only=True)
        ref[ref > cutoff] = np.inf
        assert np.isfinite(ref).sum() > st.n // 4
        np.testing.assert_allclose(got, ref, rtol=1e-12)
        assert np.array_equal(np.isinf(got), np.isinf(ref))


def test_max_displacement_and_in_place_permutation_match_numpy(rng):
    """max_displacement2 = max_i |x_i - x_ref_i|^2 (any n, chunked); _permute_inplace: arr =
    arr[order] for (n, 3) floats and (n,) int64, through a scratch buffer."""
    from lpsph.core.state import _permute_inplace, max_displacement2

    for n in (1, 63, 64, 1000):
        x, xr = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
        assert max_displacement2(x, xr) == ((x - xr) ** 2).sum(1).max()
    n = 500
    order = rng.permutation(n)
    a = rng.normal(size=(n, 3))
    ref = a[order]
    _permute_inplace(a, order, np.empty((n, 3)))
    np.testing.assert_array_equal(a, ref)
    ids = np.arange(n, dtype=np.int64) * 7
    _permute_inplace(ids, order, np.empty(n, np.int64))
    np.testing.assert_array_equal(ids, 7 * order)


@pytest.mark.parametrize("dim", [2, 3])
def test_cubic_spline_matches_its_formula(dim):
    """w_cubic and f_cubic (through kernel_w and kernel_grad) against the piecewise formula
    of the kernels module: W = sigma (1 - 1.5 q^2 + 0.75 q^3) below q = 1, sigma (2 - q)^3 / 4
    below 2, 0 beyond; grad W = dW/dr x / r."""
    h = 0.013
    r = np.concatenate([np.linspace(0.0, 2.5 * h, 1001), [h, 2 * h]])
    q = r / h
    s = sigma(h, dim)
    w = np.where(q < 1, s * (1 - 1.5 * q**2 + 0.75 * q**3), np.where(q < 2, 0.25 * s * (2 - q) ** 3, 0.0))
    dw = np.where(q < 1, s * (-3 * q + 2.25 * q**2) / h, np.where(q < 2, -0.75 * s * (2 - q) ** 2 / h, 0.0))
    np.testing.assert_allclose(kernel_w(r, h, dim), w, rtol=1e-13, atol=1e-13 * s)
    dirs = np.zeros((len(r), dim))
    dirs[:, 0] = 0.6
    dirs[:, -1] += 0.8  # a unit direction off the axes
    g = kernel_grad(r[:, None] * dirs, h, dim)
    ref = dw[:, None] * dirs
    np.testing.assert_allclose(g, ref, rtol=1e-12, atol=1e-12 * s / h)


# -- the pressure force with the predictor after it ----------------------------------------------

@pytest.mark.parametrize("scene,res", [("hydrostatic_2d", "0.5"), ("hydrostatic_3d", "0.4")])
@pytest.mark.parametrize("walls_on", [True, False])
def test_pressure_predict_is_the_force_and_the_predictor(scene, res, walls_on, rng):
    """pressure_predict = pressure_accel at the predicted positions x, then v* = v + dt (a_np
    + a_p) and x* = x0 + dt v* (predict_update's formula in NumPy; without a_np: v + dt a_p),
    with wall pressures and without; the positions it reads are not those it predicts from."""
    from lpsph.core.bundles import Predictor

    sc, fl, st = _state(scene, res, "filled", 0.1, rng)
    n, nw = st.n, st.xb.shape[0]
    dt = 1e-3
    x = st.x + rng.normal(scale=0.02 * fl.dx, size=st.x.shape) * (np.arange(3) < sc.dim)
    rho = RHO0 * (1.0 + rng.uniform(-0.01, 0.02, n))
    p = rng.uniform(0.0, 2000.0, n)
    pw = rng.uniform(0.0, 1000.0, nw) if walls_on else np.zeros(nw)
    walls = st.walls(pw, 1e-6 if walls_on else 0.0, 1.0)
    v = rng.normal(scale=0.2, size=(n, 3)) * (np.arange(3) < sc.dim)
    a_np = np.tile(G, (n, 1))
    ref_a = np.zeros((n, 3))
    sph.pressure_accel(x, rho, p, st.nf, walls, fl.consts, ref_a)
    assert np.abs(ref_a).max() > 1.0
    a, vs, xs = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
    sph.pressure_predict(x, rho, p, st.nf, walls, fl.consts, Predictor(st.x, v, a_np, dt), a, vs,
                         xs)
    np.testing.assert_allclose(a, ref_a, rtol=1e-13, atol=1e-13 * np.abs(ref_a).max())
    np.testing.assert_allclose(vs, v + dt * (a_np + ref_a), rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(xs, st.x + dt * vs, rtol=1e-15, atol=1e-15)
    sph.pressure_predict(x, rho, p, st.nf, walls, fl.consts, Predictor(st.x, v, a_np[:0], dt), a,
                         vs, xs)
    np.testing.assert_allclose(vs, v + dt * ref_a, rtol=1e-14, atol=1e-15)
