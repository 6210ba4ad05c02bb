"""LPSPH: self term against quadrature, far sum against the integral, unit invariance of the
Dirichlet form, surface distance, i-LPSPH hydrostatics, every option combination runs."""

import itertools
import math

import numpy as np
import pytest
from scipy import integrate

from lpsph import LpsphError
from lpsph.core.neighbors import build_grid
from lpsph.core.state import pad3
from lpsph.inputs.config import resolve
from lpsph.run.simulate import simulate
from lpsph.solvers.lpsph import local_poisson, lp_pressure


def _pressure(x, rho, rad, lrad, dim, dirichlet, dt=1e-3, m=None, rho0=1000.0, cell=None):
    x3 = pad3(x)
    cell = cell or max(float(np.max(rad)) * 4, 1e-3)
    g = build_grid(x3, cell)
    xs = np.ascontiguousarray(x3[g.order])
    out = np.empty(len(x))
    lp_pressure(xs, rho[g.order], rad[g.order], lrad[g.order], g,
                local_poisson(m, rho0, dt, dim, dirichlet, False, False), out)
    res = np.empty_like(out)
    res[g.order] = out
    return res


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("dirichlet", [False, True])
def test_self_term_equals_quadrature(dim, dirichlet):
    rho0, dt, rho = 1000.0, 1e-3, 1010.0
    dx = 0.01
    m = rho0 * dx**dim
    V = m / rho
    r = (3 * V / (4 * math.pi)) ** (1 / 3) if dim == 3 else math.sqrt(V / math.pi)
    l_dom = 3 * r
    f = (rho - rho0) * rho / (rho0 * dt * dt)
    def phi(s):
        if dim == 3:
            return 1 / (4 * math.pi * s) - (1 / (4 * math.pi * l_dom) if dirichlet else 0)
        return -math.log(s / l_dom if dirichlet else s) / (2 * math.pi)

    shell = (lambda s: 4 * math.pi * s * s) if dim == 3 else (lambda s: 2 * math.pi * s)
    q, _ = integrate.quad(lambda s: phi(s) * shell(s), 0, r)
    x = np.zeros((1, dim))
    # l_i just above eps so only the self term contributes (no neighbours exist anyway)
    p = _pressure(x, np.array([rho]), np.array([r]), np.array([l_dom if dirichlet else 0.0]),
                  dim, dirichlet, dt, m)
    assert p[0] == pytest.approx(f * q, rel=1e-6)


@pytest.mark.parametrize("dim", [2, 3])
def test_far_sum_approaches_integral(dim):
    """Uniform source f in a ball of radius L: p(0) = f int Phi -> the analytic value
    (3D free: f L^2 / 2; 2D Dirichlet: f L^2 / 4) as dx shrinks."""
    rho0, dt, rho = 1000.0, 1e-3, 1001.0
    L = 0.1
    errs = []
    for n in (10, 20, 40):
        dx = L / n
        k = np.arange(-n - 1, n + 2) * dx
        x = np.stack(np.meshgrid(*([k] * dim), indexing="ij"), -1).reshape(-1, dim)
        m = rho * dx**dim  # particle volume dx^d at density rho
        rad = np.full(len(x), (3 * dx**3 / (4 * math.pi)) ** (1 / 3) if dim == 3
                      else dx / math.sqrt(math.pi))
        centre = np.argmin(np.linalg.norm(x, axis=1))
        lrad = np.zeros(len(x))
        lrad[centre] = L
        f = (rho - rho0) * rho / (rho0 * dt * dt)
        exact = f * L * L / (2 if dim == 3 else 4)
        p = _pressure(x, np.full(len(x), rho), rad, lrad, dim, dirichlet=(dim == 2), dt=dt,
                      m=m, rho0=rho0, cell=2 * dx)
        errs.append(abs(p[centre] / exact - 1))
    assert errs[-1] < errs[0]
    assert errs[-1] < 0.05


def test_dirichlet_2d_is_unit_invariant_free_is_not():
    """Rescale every length by 1000 (m -> mm): with p measured in the matching unit system
    the Dirichlet pressure is unchanged; the free-space 2D form is not."""
    rng = np.random.default_rng(3)
    dx = 0.01
    k = np.arange(-6, 7) * dx
    x = np.stack(np.meshgrid(k, k, indexing="ij"), -1).reshape(-1, 2)
    x = x + rng.normal(0, 0.05 * dx, x.shape)
    rho = 1000.0 + rng.uniform(0, 10, len(x))
    m = 1000.0 * dx * dx
    rad = np.sqrt(m / rho / math.pi)
    lrad = np.full(len(x), 3.2 * dx)
    out = {}
    for dirichlet in (True, False):
        p_m = _pressure(x, rho, rad, lrad, 2, dirichlet, m=m)
        s = 1000.0  # lengths in mm; density kg/mm^2 per unit depth scaled consistently:
        # rho' = rho / s^2, m' = m (same mass per unit depth in ...) -> p' = p / s^2 * s^2 ... we
        # compare p / (rho0 L^2 / dt^2) which is dimensionless
        p_mm = _pressure(x * s, rho / s**2, rad * s, lrad * s, 2, dirichlet, m=m, rho0=1000.0 / s**2,
                         cell=4 * rad.max() * s)
        # dimensionless: p / (rho0 dx^2 / dt^2)
        a = p_m / (1000.0 * dx**2)
        b = p_mm / (1000.0 / s**2 * (dx * s) ** 2)
        out[dirichlet] = np.abs(a - b).max() / np.abs(a).max()
    assert out[True] < 1e-9
    assert out[False] > 0.1


def test_surface_distance_square_block():
    from lpsph.core.state import State, make_fluid
    from lpsph.core.surface import surface_distance
    from lpsph.inputs.scenes import build_scene

    sc = build_scene("hydrostatic_2d", width=0.2, depth=0.2)
    fl = make_fluid(sc, 1000.0, 9.81)
    st = State(sc, fl)
    st.update_neighbors()
    d = surface_distance(st, 0.9)
    exact = sc.attrs["fluid_depth"] - st.x[:, 1]  # walls are not free surface
    assert np.abs(d - exact).max() < 1.5 * sc.dx


def test_surface_distance_free_cube_3d():
    from lpsph.core.state import State, make_fluid
    from lpsph.core.surface import surface_distance
    from lpsph.inputs.scenes import Scene

    n, dx = 14, 0.01
    k = (np.arange(n) + 0.5) * dx
    x = np.stack(np.meshgrid(k, k, k, indexing="ij"), -1).reshape(-1, 3)
    sc = Scene("cube", 3, dx, dx, x, np.zeros((0, 3)), 0.1, np.zeros(3), np.ones(3))
    st = State(sc, make_fluid(sc, 1000.0, 9.81))
    st.update_neighbors()
    d = surface_distance(st, 0.9)
    L = n * dx
    exact = np.minimum(st.x, L - st.x).min(axis=1)
    assert np.abs(d - exact).max() < 1.5 * dx


@pytest.mark.parametrize("norm", ["max", "mean"])
def test_ilpsph_hydrostatic_error_at_most_eta(norm):
    cfg = resolve("hydrostatic_2d", {"solver": "ilpsph", "dt": 1e-3, "t_end": 0.3,
                                     "error_norm": norm, "width": 0.2, "lmax": "0"})
    r = simulate(cfg, None)
    assert r.status == "complete"
    ds = r.dataset
    ok = ds.hit_max_iterations.values == 0
    assert ok.mean() > 0.9
    assert (ds[f"density_error_{norm}"].values[ok] <= 0.01 + 1e-12).all()


OPTIONS = (["lpsph", "ilpsph"], ["0", "h", "2h", "3h", "inf", "0.02"], ["free", "dirichlet"],
           [True, False], ["local", "global"])
COMBOS = list(itertools.product(*OPTIONS))


def _pairs(row):
    return {(a, row[a], b, row[b]) for a, b in itertools.combinations(range(len(row)), 2)}


def all_pairs(rows):
    """A subset of ROWS (greedy, in order) in which every pair of values of two options that
    occurs in ROWS occurs at least once."""
    left = set().union(*map(_pairs, rows))
    out = []
    while left:
        best = max(rows, key=lambda r: len(_pairs(r) & left))
        out.append(best)
        left -= _pairs(best)
    return out


PAIRWISE = all_pairs(COMBOS)


def test_the_pairwise_subset_covers_every_pair_of_option_values():
    assert set().union(*map(_pairs, PAIRWISE)) == set().union(*map(_pairs, COMBOS))
    assert {(o, v) for r in PAIRWISE for o, v in enumerate(r)} == {
        (o, v) for o, vals in enumerate(OPTIONS) for v in vals}
    assert len(PAIRWISE) < len(COMBOS) // 4


# every pair of option values in the default run; the rest of the product with -m slow
@pytest.mark.parametrize("solver,lmax,green,redist,domain", [
    pytest.param(*c, marks=() if c in PAIRWISE else pytest.mark.slow) for c in COMBOS])
def test_every_option_combination_runs(solver, lmax, green, redist, domain):
    params = {"solver": solver, "lmax": lmax, "green": green, "redistance": redist,
              "domain": domain, "t_end": 3e-3, "dt": 1e-3, "resolution": "0.3",
              "redistance_every": 2}
    if green == "dirichlet" and (domain == "global" or (lmax == "inf" and not redist)):
        with pytest.raises(Exception, match="dirichlet"):
            simulate(resolve("dam_break_2d", params), None)
        return
    r = simulate(resolve("dam_break_2d", params), None)
    assert r.steps == 3
    assert np.isfinite(r.dataset.density_error_max.values).all()


@pytest.mark.parametrize("lmax,floor_without", [("h", 0.95), ("3h", 0.70)])
def test_wall_images_keep_the_pressure_up_at_the_floor(lmax, floor_without):
    """A uniformly compressed resting tank, one LPSPH correction (Dirichlet, l_i = lmax):
    without the walls' images the first row above the floor gets less pressure than the
    bulk (0.91 of it at lmax h, 0.66 at 3h); with them (lp_walls = mirror) the same."""
    from lpsph.run.loop import setup
    from lpsph.solvers.lpsph import NO_PLANES, _radii, wall_planes

    run = setup(resolve("hydrostatic_2d", {"solver": "lpsph", "lmax": lmax, "redistance": False,
                                           "width": 1.2, "depth": 0.6}))
    st, f = run.state, run.fluid
    st.update_neighbors()
    rho = np.full(st.n, 1.001 * f.rho0)
    rad = np.zeros(st.n)
    _radii(rho, f.mass, f.dim, 0, f.rho0, 0.0, rad)
    g = st.grid
    y = st.x[:, 1] - st.x[:, 1].min()
    mid = np.abs(st.x[:, 0] - 0.5 * (st.x[:, 0].min() + st.x[:, 0].max())) < 0.1
    floor = mid & (y < 0.25 * f.dx)
    bulk = mid & (np.abs(y - 0.5 * y.max()) < 0.6 * f.dx)
    ratios = []
    for planes in (NO_PLANES, wall_planes(run.scene)):
        p = np.zeros(st.n)
        lp_pressure(st.x, rho, rad, np.full(st.n, run.solver.lmax), g,
                    local_poisson(f.mass, f.rho0, 1e-3, f.dim, True, False, False), p, planes)
        ratios.append(p[floor].mean() / p[bulk].mean())
    assert ratios[0] < floor_without
    assert ratios[1] == pytest.approx(1.0, abs=1e-3)


# -- the reading options (particle_radius, lp_form_2d) change what they should

def _run(**over):
    base = {"t_end": 2e-3, "resolution": "0.25", "dt": 1e-4, "solver": "ilpsph"}
    return simulate(resolve("dam_break_2d", {**base, **over}), None)



def _solver_pressure(excess=0.01, **over):
    """The LPSPH pressure [Pa] of a uniform density excess on the dam-break column, through
    the solver built from the run parameters (its radius, form and Green's function)."""
    from lpsph.core.state import State, make_fluid
    from lpsph.inputs.scenes import SCENES
    from lpsph.solvers import make_solver

    cfg = resolve("dam_break_2d", {"resolution": "0.25", "solver": "lpsph", **over})
    scene = SCENES[cfg.scene].make(cfg.get("resolution"), **cfg.scene_params)
    fluid = make_fluid(scene, cfg.get("rho0"), cfg.get("gravity"))
    solver = make_solver(cfg, fluid, scene)
    state = State(scene, fluid)
    solver.initialize(state)
    state.update_neighbors()
    solver._dt = 1e-3
    out = np.empty(state.n)
    solver.pressure(state, np.full(state.n, fluid.rho0 * (1 + excess)), out)
    return out, solver, scene



def test_particle_radius_option_changes_the_pressure():
    """lmax = 0, derived 2D free form: p = f (r^2 / 4)(1 - 2 ln r) with r of the reading."""
    p = {r: _solver_pressure(particle_radius=r)[0] for r in ("ball", "rest", "half_dx", "h",
                                                            "support")}
    _, solver, scene = _solver_pressure(particle_radius="support")
    rho = 1010.0
    f = (rho - 1000.0) * rho / (1000.0 * 1e-6)
    for name, r in (("half_dx", 0.5 * scene.dx), ("h", scene.h), ("support", 2 * scene.h)):
        np.testing.assert_allclose(p[name], f * r * r / 4 * (1 - 2 * math.log(r)), rtol=1e-10)
    assert (p["ball"] < p["rest"]).all()  # the compressed ball is smaller than the rest one
    assert (p["half_dx"] < p["rest"]).all() and (p["h"] < p["support"]).all()
    assert solver.attrs()["particle_radius"] == "support"



def test_printed_form_option():
    """The printed 2D terms: negative pressure under compression (zero once clamped), the free
    Green's function forced; dirichlet is refused; a run with them records the choice."""
    p, solver, _ = _solver_pressure(lp_form_2d="printed", clamp_negative=False, lmax="2h")
    assert (p < 0).all() and solver.green == "free"
    assert (_solver_pressure(lp_form_2d="printed")[0] == 0).all()
    assert (_solver_pressure(lmax="2h", green="free", clamp_negative=False)[0] > 0).all()
    with pytest.raises(LpsphError, match="free-space"):
        _solver_pressure(lp_form_2d="printed", green="dirichlet", lmax="h")
    assert _run(solver="lpsph", lp_form_2d="printed").dataset.attrs["lp_form_2d"] == "printed"
