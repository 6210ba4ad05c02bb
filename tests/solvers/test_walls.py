"""Wall models, the Randles-Libersky density, the stop test and the adaptive time step,
against NumPy references and small runs."""

import numpy as np
import pytest

from lpsph.core import sph
from lpsph.core.kernels import kernel_grad, kernel_w
from lpsph.core.state import State, make_fluid
from lpsph.inputs.config import resolve
from lpsph.inputs.scenes import build_scene
from lpsph.run import guards
from lpsph.run.loop import StepLoop, setup
from lpsph.run.simulate import simulate
from lpsph.solvers import make_solver
from lpsph.solvers.base import DT_END, DT_FORCE, DT_MAX, DT_VELOCITY, DT_VISCOUS
from lpsph.solvers.iterative import StopTest
from lpsph.solvers.walls import Adami, wall_pressure_adami

G = np.array([0.0, -9.81, 0.0])


def _state(scene="hydrostatic_2d", res="0.5", jitter=0.0, seed=3, **params):
    sc = build_scene(scene, res, **params)
    fl = make_fluid(sc, 1000.0, 9.81)
    st = State(sc, fl)
    if jitter:
        rng = np.random.default_rng(seed)
        st.x[:, : sc.dim] += rng.normal(scale=jitter * fl.dx, size=(st.n, sc.dim))
    st.update_neighbors()
    return sc, fl, st


def _wall_lists(st, fl):
    """The Adami wall model's wall-to-fluid lists of the state's current lists."""
    adami = Adami(fl)
    adami.initialize(st)
    adami.prepare(st)
    return adami.wf


def _dist(a, b):
    return np.sqrt(((a[:, None, :] - b[None, :, :]) ** 2).sum(-1))


@pytest.mark.parametrize("scene", ["hydrostatic_2d", "hydrostatic_3d"])
def test_wall_lists_are_the_transpose_of_the_fluid_wall_lists(scene):
    sc, fl, st = _state(scene, "0.4" if scene.endswith("3d") else "0.5", jitter=0.1)
    wf = _wall_lists(st, fl)
    d = _dist(st.xb, st.x)
    for w in np.nonzero((d < fl.support).any(1))[0][:200]:
        got = wf.idx[wf.start[w]: wf.start[w] + wf.cnt[w]]
        assert list(got) == sorted(got)
        ref = set(np.nonzero(d[w] < fl.support)[0])
        assert ref <= set(got)  # every pair inside the support (lists may hold a few more)
    assert wf.cnt.sum() == st.nb.cnt.sum()


@pytest.mark.parametrize("scene", ["hydrostatic_2d", "hydrostatic_3d"])
def test_adami_wall_pressure_matches_numpy(scene, rng):
    sc, fl, st = _state(scene, "0.4" if scene.endswith("3d") else "0.5", jitter=0.1)
    rho = rng.uniform(990.0, 1010.0, st.n)
    p = rng.uniform(0.0, 3e3, st.n)
    out = np.full(st.xb.shape[0], -1.0)
    wall_pressure_adami(st.xb, _wall_lists(st, fl), st.x, rho, p, tuple(G), fl.consts, out)
    d = _dist(st.xb, st.x)
    W = kernel_w(d, fl.h, sc.dim)
    W[d >= fl.support] = 0.0
    num = (W * (p[None, :] + rho[None, :] * ((st.xb @ G)[:, None] - (st.x @ G)[None, :]))).sum(1)
    sw = W.sum(1)
    ref = np.where(sw > 0, num / np.where(sw > 0, sw, 1.0), 0.0)
    ref = np.maximum(ref, 0.0)
    np.testing.assert_allclose(out, ref, rtol=1e-10, atol=1e-9 * ref.max())
    assert (out[sw > 0] > 0).any() and (out[sw == 0] == 0).all()


def test_adami_floor_pressure_extends_the_hydrostatic_profile():
    """A resting column with p = rho0 g depth: a wall particle a distance s below the
    lowest fluid row gets about rho0 g (depth of that row + s) (Adami 2012, eq. 27)."""
    sc, fl, st = _state("hydrostatic_2d", "0.5")
    top = st.x[:, 1].max() + 0.5 * fl.dx
    rho = np.full(st.n, 1000.0)
    p = 1000.0 * 9.81 * (top - st.x[:, 1])
    out = np.empty(st.xb.shape[0])
    wall_pressure_adami(st.xb, _wall_lists(st, fl), st.x, rho, p, tuple(G), fl.consts, out)
    x_mid = 0.5 * (st.x[:, 0].min() + st.x[:, 0].max())
    floor = (np.abs(st.xb[:, 0] - x_mid) < 2 * fl.dx) & (st.xb[:, 1] < 0) & (out > 0)
    exact = 1000.0 * 9.81 * (top - st.xb[floor, 1])
    np.testing.assert_allclose(out[floor], exact, rtol=1e-6)


def test_pressure_accel_wall_term_matches_numpy(rng):
    sc, fl, st = _state("hydrostatic_2d", "0.5", jitter=0.1)
    rho = rng.uniform(990.0, 1010.0, st.n)
    p = rng.uniform(0.0, 3e3, st.n)
    pw = rng.uniform(0.0, 3e3, st.xb.shape[0])
    for bfac in (1.0, 2.0):
        out = np.empty((st.n, 3))
        sph.pressure_accel(st.x, rho, p, st.nf, st.walls(pw, 1e-6, bfac), fl.consts, out)
        ref = np.zeros((st.n, 3))
        for i in range(st.n):
            df = st.x[i, :2] - st.x[:, :2]
            gf = kernel_grad(df, fl.h, 2)
            ref[i, :2] -= (fl.mass * (p[i] / rho[i] ** 2 + p / rho**2)[:, None] * gf).sum(0)
            db = st.x[i, :2] - st.xb[:, :2]
            gb = kernel_grad(db, fl.h, 2)
            ref[i, :2] -= ((st.psi * (bfac * p[i] / rho[i] ** 2 + pw * 1e-6))[:, None] * gb).sum(0)
        np.testing.assert_allclose(out, ref, rtol=1e-8, atol=1e-9 * np.abs(ref).max())


def _shepard_numpy(x, xb, psi, m, rho0, h, dim):
    W = kernel_w(_dist(x, x), h, dim)
    Wb = kernel_w(_dist(x, xb), h, dim) if len(xb) else np.zeros((len(x), 0))
    rho_sum = m * W.sum(1) + Wb @ psi
    return rho_sum, (m * W.sum(1)) / (W @ (m / rho_sum))


@pytest.mark.parametrize("case", ["compressed", "free_surface"])
def test_shepard_density_two_passes_matches_numpy(case):
    """RL96 with summation volumes: on a uniformly compressed lattice it returns the
    compressed density (as the summation does); at a free surface it is closer to rho0 than
    the summation, whose kernel deficiency makes the surface look light (only partly: the
    light surface volumes m / rho_sum enlarge the denominator too)."""
    sc, fl, st = _state("hydrostatic_2d", "0.5")
    if case == "compressed":  # scale positions about the centre by 0.99: rho -> rho0 / 0.99^2
        c = st.x.mean(0)
        st.x[:] = c + 0.99 * (st.x - c)
        st.invalidate_lists()
        st.update_neighbors()
    cfg = resolve("hydrostatic_2d", {"solver": "pcisph", "density": "shepard", "resolution": "0.5"})
    solver = make_solver(cfg, fl, sc)
    solver.initialize(st)
    out = np.empty(st.n)
    solver.density(st, st.x, out)
    rho_sum, ref = _shepard_numpy(st.x[:, :2], st.xb[:, :2], st.psi, fl.mass, 1000.0, fl.h, 2)
    np.testing.assert_allclose(out, ref, rtol=1e-10)
    top = st.x[:, 1] > st.x[:, 1].max() - 0.5 * fl.dx
    bulk = (np.abs(st.x[:, 1] - st.x[:, 1].mean()) < 2 * fl.dx) & \
           (np.abs(st.x[:, 0] - st.x[:, 0].mean()) < 4 * fl.dx)
    if case == "compressed":
        np.testing.assert_allclose(out[bulk], 1000.0 / 0.99**2, rtol=2e-3)
    else:
        # (measured: the top row reads 833 kg/m^3 against the summation's 785)
        assert (np.abs(out[top] - 1000.0) < 0.9 * np.abs(rho_sum[top] - 1000.0)).all()
    # not a fixed point of rho0 (the one-pass form returned rho0 for ever)
    assert np.abs(out - 1000.0).max() > 1.0


def test_stop_test_meets_eta_and_notices_a_stall():
    st = StopTest("max", 0.01, 10.0, 1, 100, 3)
    st.begin(0.01, 0.05)
    assert not st.done(1, 0.005, 0.02)
    assert st.done(2, 0.004, 0.009) and not st.stalled
    st.begin(0.01, 0.05)
    errs = [0.03, 0.02, 0.0147, 0.015, 0.016, 0.02]  # falls, then grows
    stops = [st.done(k + 1, 0.001, e) for k, e in enumerate(errs)]
    assert stops == [False, False, False, False, False, True] and st.stalled
    assert not st.met(0.001, 0.02)
    # mean_max: the mean meets eta, the max must stay within factor * eta
    mm = StopTest("mean_max", 0.01, 5.0, 1, 100, 0)
    mm.begin(0.02, 0.2)
    assert not mm.done(1, 0.009, 0.06) and mm.done(2, 0.009, 0.049)
    # stall off: runs to max_iterations
    off = StopTest("max", 0.01, 10.0, 1, 4, 0)
    off.begin(0.01, 0.05)
    assert [off.done(k, 0.01, 0.05) for k in (1, 2, 3, 4)] == [False, False, False, True]
    assert not off.stalled


def test_adaptive_time_step_limits():
    cfg = resolve("hydrostatic_2d", {"solver": "pcisph", "dt": 1e-3, "resolution": "0.5"})
    sc = build_scene("hydrostatic_2d", "0.5")
    fl = make_fluid(sc, 1000.0, 9.81)
    st = State(sc, fl)
    s = make_solver(cfg, fl, sc)
    s.initialize(st)
    assert s.choose_dt(st, 1e-3) == (1e-3, DT_MAX)
    st.v[0, 0] = 10.0  # 0.3 h / 10 m/s
    dt, code = s.choose_dt(st, 1e-3)
    assert code == DT_VELOCITY and dt == pytest.approx(0.3 * fl.h / 10.0)
    st.v[0, 0] = 0.0
    s.a_max = 1e4  # 0.25 sqrt(h / 1e4)
    dt, code = s.choose_dt(st, 1e-3)
    assert code == DT_FORCE and dt == pytest.approx(0.25 * np.sqrt(fl.h / 1e4))
    fixed = make_solver(resolve("hydrostatic_2d", {"solver": "pcisph", "fixed_dt": True}), fl, sc)
    fixed.a_max = 1e4
    assert fixed.choose_dt(st, 1e-3) == (1e-3, DT_MAX)


@pytest.mark.parametrize("solver", ["pcisph", "ilpsph", "iisph", "dfsph", "wcsph"])
def test_viscous_time_step_limit(solver):
    """With mu > 0 every solver's adaptive step keeps dt <= 0.125 h^2 rho0 / mu (code
    DT_VISCOUS where it sets dt); with mu = 0 that limit is absent; fixed_dt keeps dt."""
    sc = build_scene("hydrostatic_2d", "0.5")
    fl = make_fluid(sc, 1000.0, 9.81)
    st = State(sc, fl)
    mu = 500.0  # 0.125 h^2 rho0 / mu = 1.44e-4 s at h = 0.024 m, below every other limit
    s = make_solver(resolve("hydrostatic_2d", {"solver": solver, "mu": mu, "dt": 1e-3,
                                               "resolution": "0.5"}), fl, sc)
    s.initialize(st)
    dt, code = s.choose_dt(st, 1e-3)
    assert code == DT_VISCOUS and dt == pytest.approx(0.125 * fl.h**2 * 1000.0 / mu, rel=1e-12)
    s0 = make_solver(resolve("hydrostatic_2d", {"solver": solver, "dt": 1e-3,
                                                "resolution": "0.5"}), fl, sc)
    s0.initialize(st)
    assert s0.choose_dt(st, 1e-3)[1] != DT_VISCOUS
    fixed = make_solver(resolve("hydrostatic_2d", {"solver": solver, "mu": mu, "dt": 1e-3,
                                                   "fixed_dt": True, "resolution": "0.5"}), fl, sc)
    assert fixed.choose_dt(st, 1e-3) == (1e-3, DT_MAX)


def test_run_records_dt_limits_and_ends_at_t_end(tmp_path):
    cfg = resolve("dam_break_2d", {"solver": "pcisph", "resolution": "0.3", "t_end": 0.31,
                                   "dt": 0.01})
    r = simulate(cfg, tmp_path / "a.nc")
    assert r.status == "complete" and r.t == pytest.approx(0.31, abs=1e-12)
    lim = r.dataset["dt_limited"].values
    dt = r.dataset["dt"].values
    assert (lim == DT_VELOCITY).any()  # the collapse front is fast enough to limit dt
    assert (dt[lim == DT_MAX] == 0.01).all() and (dt[lim == DT_VELOCITY] < 0.01).all()
    assert lim[-1] == DT_END or dt[-1] == 0.01
    assert r.attrs["wall_pressure"] == "adami"


@pytest.mark.parametrize("solver", ["pcisph", "ilpsph"])
def test_resting_tank_pressure_is_hydrostatic(solver):
    """state.p of PCISPH and i-LPSPH (the sum of the step's corrections) in a resting
    tank approaches rho0 g depth; the floor row too (Adami walls)."""
    cfg = resolve("hydrostatic_2d", {"solver": solver, "resolution": "0.5", "t_end": 0.3,
                                     "eta": 0.005})
    r = simulate(cfg, None)
    st = r.state
    assert r.status == "complete"
    depth = st.x[:, 1].max() + 0.5 * st.fluid.dx - st.x[:, 1]
    ref = 1000.0 * 9.81 * depth
    bulk = depth > 3 * st.fluid.dx
    ratio = st.p[bulk].sum() / ref[bulk].sum()
    assert 0.8 < ratio < 1.2, ratio
    floor = st.x[:, 1] < st.x[:, 1].min() + 0.5 * st.fluid.dx
    fr = st.p[floor].mean() / ref[floor].mean()
    assert 0.8 < fr < 1.2, fr


def _penetrations(x, beyond, lo, hi, dim, top, v=None, clamp=0):
    """guards.wall_penetrations with the faces lo, hi, the first wall layer 0.01 m beyond and the
    clamp depth 0.03 m; the number of new penetrations."""
    v = np.zeros_like(x) if v is None else v
    return guards.wall_penetrations(x, v, beyond, lo + 0.01, hi - 0.01, 0.01, 0.03, dim, top,
                                 clamp)[0]


def test_wall_penetrations_count_crossings_below_the_wall_top_once():
    lo, hi = np.array([0.0, 0.0, 0.0]), np.array([1.0, 2.0, 1.0])
    x = np.array([[0.5, 0.5, 0.0], [1.01, 0.5, 0.0], [1.01, 1.5, 0.0], [0.5, -0.01, 0.0]])
    beyond = np.zeros(4)
    ref = [int(x[i, 0] > hi[0] or x[i, 1] < lo[1]) * int(x[i, 1] < 1.2) for i in range(4)]
    assert _penetrations(x, beyond, lo, hi, 2, 1.2) == sum(ref) == 2
    assert beyond.tolist() == [0.0, 2.0, 1.0, 2.0]  # inside, through, over the top, through
    assert _penetrations(x, beyond, lo, hi, 2, 1.2) == 0  # already beyond: once
    x[2, 1] = 1.1  # flew over the wall (above the top), now falls outside: not a crossing
    assert _penetrations(x, beyond, lo, hi, 2, 1.2) == 0
    x[1, 0] = 0.9  # back inside, then through the wall again
    _penetrations(x, beyond, lo, hi, 2, 1.2)
    x[1, 0] = 1.02
    assert _penetrations(x, beyond, lo, hi, 2, 1.2) == 1
    x3 = np.array([[0.5, 0.5, 1.05], [0.5, 0.5, 0.5]])
    assert _penetrations(x3, np.zeros(2), lo, hi, 3, 1.2) == 1


def _walls_reference(x, v, beyond, face_lo, face_hi, d, d_clamp, dim, top):
    """NumPy form of guards.wall_penetrations with the clamp: the beyond states, then every
    particle in a wall (beyond 2) below the top and past d_clamp on an axis goes back on that
    face without its velocity into the wall. Returns (x, v, beyond, penetrations, clamps,
    removed 1/2 v^2 summed)."""
    x, v, beyond = x.copy(), v.copy(), beyond.copy()
    lat = [0, 2] if dim == 3 else [0]

    def past(depth):
        out = x[:, 1] < face_lo[1] - depth
        for a in lat:
            out |= (x[:, a] < face_lo[a] - depth) | (x[:, a] > face_hi[a] + depth)
        return out

    below = x[:, 1] < top
    out = past(d)
    beyond[~out & below] = 0.0
    new = out & (beyond == 0)
    pen = int((new & below).sum())
    beyond[new & below] = 2.0
    beyond[new & ~below] = 1.0
    cand = out & (beyond == 2) & below
    hit = cand & past(d_clamp)
    e = 0.0
    for a in lat + [1]:
        lo_hit = cand & (x[:, a] < face_lo[a] - d_clamp)
        e += 0.5 * np.sum(np.minimum(v[lo_hit, a], 0.0) ** 2)
        x[lo_hit, a], v[lo_hit, a] = face_lo[a], np.maximum(v[lo_hit, a], 0)
        if a == 1:
            continue
        hi_hit = cand & (x[:, a] > face_hi[a] + d_clamp)
        e += 0.5 * np.sum(np.maximum(v[hi_hit, a], 0.0) ** 2)
        x[hi_hit, a], v[hi_hit, a] = face_hi[a], np.minimum(v[hi_hit, a], 0)
    beyond[hit & ~past(d)] = 0.0
    return x, v, beyond, pen, int(hit.sum()), e


@pytest.mark.parametrize("dim", [2, 3])
def test_wall_clamp_acts_past_the_clamp_depth_against_numpy(dim):
    rng = np.random.default_rng(3)
    n = 2000
    face_lo, face_hi, d, d_clamp = np.array([0.0, 0.0, 0.0]), np.array([1.0, 9.0, 1.0]), 0.01, 0.03
    top = 1.2
    x = rng.uniform(-0.06, 1.06, (n, 3))
    x[:, 1] = rng.uniform(-0.06, 1.5, n)
    if dim == 2:
        x[:, 2] = 0.0
    v = rng.normal(0.0, 2.0, (n, 3))
    beyond = rng.choice([0.0, 1.0, 2.0], n, p=[0.7, 0.1, 0.2])  # some already in or over a wall
    xr_, vr, br, kr, cr, er = _walls_reference(x, v, beyond, face_lo, face_hi, d, d_clamp, dim, top)
    assert kr > 50 and cr > 50
    x_in = x.copy()
    k, c, e = guards.wall_penetrations(x, v, beyond, face_lo, face_hi, d, d_clamp, dim, top, 1)
    assert (k, c) == (kr, cr)
    assert e == pytest.approx(er, rel=1e-12)
    np.testing.assert_array_equal(x, xr_)
    np.testing.assert_array_equal(v, vr)
    np.testing.assert_array_equal(beyond, br)
    # nothing in a wall below the top is left past the clamp depth
    inside = (beyond != 1.0) & (x[:, 1] < top)
    assert np.all(x[inside, 0] >= face_lo[0] - d_clamp) and np.all(x[inside, 0] <= face_hi[0] + d_clamp)
    assert np.all(x[inside, 1] >= face_lo[1] - d_clamp)
    # between the first layer and the clamp depth particles are counted, not moved
    between = (x_in[:, 0] < face_lo[0] - d) & (x_in[:, 0] > face_lo[0] - d_clamp) \
        & (x_in[:, 1] > face_lo[1]) & (x_in[:, 1] < top)
    assert between.sum() > 5
    np.testing.assert_array_equal(x[between, 0], x_in[between, 0])
    # without the clamp: the same counts of penetrations, nothing moved, nothing clamped
    x2, v2, b2 = x_in.copy(), rng.normal(0.0, 2.0, (n, 3)), np.zeros(n)
    k2, c2, e2 = guards.wall_penetrations(x2, v2, b2, face_lo, face_hi, d, d_clamp, dim, top, 0)
    assert c2 == 0 and e2 == 0.0 and np.array_equal(x2, x_in)
    assert k2 == _walls_reference(x_in, v2, np.zeros(n), face_lo, face_hi, d, d_clamp, dim, top)[3]


def test_a_fast_droplet_does_not_pass_through_a_clamped_wall():
    """A lone particle thrown at the left wall at 8 m/s (a splash droplet, as in the fig3 run
    of LPSPH at lmax inf, where one crossed the left wall at t = 0.74 s) passes through the
    wall without the clamp and stays in the tank with it: one clamp event, with the kinetic
    energy of its velocity into the wall removed. (PCISPH's walls stop it at 20 m/s: its
    iteration builds the pressure that the one LPSPH correction does not.)"""
    out = {}
    for mode in ("none", "clamp"):
        cfg = resolve("dam_break_2d", {"solver": "lpsph", "lmax": "inf", "dt": 5e-4,
                                       "resolution": "0.5", "t_end": 0.03,
                                       "wall_collision": mode})
        run = setup(cfg)
        st = run.state
        i = int(np.argmin(st.x[:, 0] - st.x[:, 1]))  # the column's top left particle
        st.x[i, 1] += 0.3  # lift it above the column: alone
        st.v[i, 0] = -8.0
        loop = StepLoop(run)
        while not loop.done and loop.advance() is None:
            pass
        out[mode] = (loop.penetrations, loop.lost_total, float(st.x[:, 0].min()), loop.clamps,
                     loop.clamp_energy)
    assert out["none"][0] >= 1 and out["none"][1] == 1  # through the wall, then lost
    assert out["none"][3] == 0 and out["none"][4] == 0.0
    assert out["clamp"][0] >= 1 and out["clamp"][1] == 0 and out["clamp"][3] >= 1
    assert out["clamp"][2] >= -loop.clamp_depth
    m = run.fluid.mass  # it hits the wall at about 8 m/s: about m 8^2 / 2 removed
    assert 0.5 * m * 6.0**2 < out["clamp"][4] < 0.5 * m * 9.0**2
    ds = loop.series
    assert ds["wall_clamps"][-1] == out["clamp"][3]
    assert ds["clamp_energy_removed"][-1] == out["clamp"][4]


@pytest.mark.parametrize("solver,extra", [("pcisph", {"relaxation": 2.5, "stall_iterations": 2})])
def test_a_stalled_step_ends_in_its_best_iterate(solver, extra):
    """With the stall exit, a step whose error stopped falling goes back to the iterate with
    the lowest error of the step (in the traced errors the last entry is the step's end).
    Over-relaxed PCISPH (2.5 delta: lambda above 2) overshoots, so its error grows."""
    cfg = resolve("hydrostatic_2d", {"solver": solver, "resolution": "0.5", "t_end": 0.05,
                                     **extra})
    r = simulate(cfg, None, convergence_at=[0.001 * k for k in range(1, 50)])
    ds = r.dataset
    stalled = ds["stalled"].values
    checked = 0
    for k, step in enumerate(ds["step_sel"].values):
        trace = ds["convergence_max"].values[k]
        trace = trace[np.isfinite(trace)]
        if stalled[int(step)] and trace[-2] > trace[:-1].min():
            assert trace[-1] == pytest.approx(trace[:-1].min(), rel=1e-12)
            checked += 1
    assert r.status == "complete" and checked > 0


def test_a_nan_position_is_a_divergence_not_a_lost_particle(monkeypatch):
    from lpsph.solvers.wcsph import WCSPH

    orig = WCSPH.step

    def step(self, state, dt, trace=False):
        info = orig(self, state, dt, trace)
        if state.step == 4:
            state.x[3, 0] = np.nan
        return info

    monkeypatch.setattr(WCSPH, "step", step)
    r = simulate(resolve("hydrostatic_2d", {"solver": "wcsph", "resolution": "0.5",
                                            "t_end": 0.01}), None)
    assert r.status == "diverged" and "non-finite position" in r.reason
    assert r.attrs["particles_lost"] == 0


def test_lpsph_lmax_inf_gives_a_cut_off_particle_a_finite_radius(monkeypatch):
    """With lmax = inf a particle that no surface particle reaches (the redistancing returns
    inf for it: a clump cut off from the surface, seen in the 2D dam break as a film pressed
    into the floor) gets l_i = 0, not inf: the 2D Dirichlet form ln(r / l) is infinite at
    l = inf and gave NaN pressures (removed as lost particles before)."""
    from lpsph.solvers import lpsph as lp

    real = lp.surface_distance

    def cut_off(state, threshold, cutoff):
        d = real(state, threshold, cutoff=cutoff)
        d[:3] = np.inf
        return d

    monkeypatch.setattr(lp, "surface_distance", cut_off)
    sc = build_scene("dam_break_2d", "0.3")
    fl = make_fluid(sc, 1000.0, 9.81)
    st = State(sc, fl)
    cfg = resolve("dam_break_2d", {"solver": "lpsph", "lmax": "inf", "resolution": "0.3"})
    s = make_solver(cfg, fl, sc)
    assert s.green == "dirichlet" and s.redistance
    s.initialize(st)
    s.prepare(st)
    s._update_radius(st)
    lrad = st.persistent["lrad"]
    assert np.isfinite(lrad).all() and (lrad[:3] == 0.0).all()
    s._dt = 5e-4
    out = np.empty(st.n)
    s.pressure(st, np.full(st.n, 1001.0), out)
    assert np.isfinite(out).all() and (out > 0).all()


def test_a_collapsing_time_step_is_a_divergence():
    """An adaptive step below min_dt_fraction of the first step ends the run as diverged
    (a blow-up that shrinks dt through the force limit would otherwise crawl on)."""
    cfg = resolve("dam_break_2d", {"solver": "pcisph", "resolution": "0.3", "t_end": 0.3,
                                   "dt": 0.01, "min_dt_fraction": 0.5})
    r = simulate(cfg, None)
    assert r.status == "diverged" and "collapsing" in r.reason
    dt = r.dataset["dt"].values
    assert dt[-1] < 0.5 * dt[0] and (dt[:-1] >= 0.5 * dt[0]).all()
    ok = simulate(resolve("dam_break_2d", {"solver": "pcisph", "resolution": "0.3",
                                           "t_end": 0.3, "dt": 0.01}), None)
    assert ok.status == "complete"


def test_kernel_wrappers_refuse_stale_buffers():
    from lpsph.run.loop import setup

    run = setup(resolve("hydrostatic_2d", {"solver": "pcisph", "resolution": "0.25"}))
    s, st = run.solver, run.state
    st.update_neighbors()
    out = np.zeros((st.n - 1, 3))  # one row short, as after a particle left
    with pytest.raises(ValueError, match="expected"):
        s.pressure_accel(st, st.x, st.rho, st.p, out)
    with pytest.raises(ValueError, match="expected"):
        s.density(st, st.x, np.zeros(st.n + 1))
    s.pressure_accel(st, st.x, st.rho, st.p, np.zeros((st.n, 3)))  # the right shapes pass


@pytest.mark.parametrize("mode", ["none", "clamp"])
def test_lost_particles_are_told_apart_through_a_wall_or_over_it(mode):
    """Without the clamp a particle out through a wall is lost through a wall; with it the
    particle is put back on the face (counted as a penetration) and only the one over the
    wall is lost."""
    from lpsph.run.loop import StepLoop, setup

    run = setup(resolve("hydrostatic_2d", {"solver": "pcisph", "resolution": "0.25",
                                           "max_lost_fraction": 0.5, "max_clamp_fraction": 0.5,
                                           "wall_collision": mode}))
    loop = StepLoop(run)
    st, sc = run.state, run.scene
    top = float(sc.x_boundary[:, 1].max())
    far = sc.domain_hi[0] + 10 * sc.dx  # beyond the domain margin
    st.x[0, :2] = (far, 0.5 * top)  # out through the side wall, below its top
    st.x[1, :2] = (far, top + 5 * sc.dx)  # out over the wall
    assert loop.advance() is None
    assert loop.series["particles_lost"][-1] == (2 if mode == "none" else 1)
    assert loop.series["particles_lost_through_wall"][-1] == (1 if mode == "none" else 0)
    assert loop.series["wall_penetrations"][-1] == 1
    assert loop.series["wall_clamps"][-1] == (1 if mode == "clamp" else 0)
    if mode == "clamp":
        assert st.x[:, 0].max() <= sc.domain_hi[0]


def test_losses_over_the_top_count_unless_the_domain_is_open():
    """Particles leaving a tank: through a wall always ends the run above max_lost_fraction;
    over the walls' top too, unless the scene declares an open domain (a splash out of an
    open tank is then recorded, not a divergence)."""
    import dataclasses

    from lpsph.run.loop import StepLoop, setup

    def loop_with(y_of, open_domain=False):
        run = setup(resolve("hydrostatic_2d", {"solver": "pcisph", "resolution": "0.25",
                                               "wall_collision": "none"}))
        if open_domain:
            run = dataclasses.replace(run, scene=dataclasses.replace(run.scene, open_domain=True))
        st, sc = run.state, run.scene
        top = float(sc.x_boundary[:, 1].max())
        far = sc.domain_hi[0] + 10 * sc.dx
        for i in range(3):  # 3 of 74 particles: above max_lost_fraction 0.01
            st.x[i, :2] = (far, y_of(top, sc.dx))
        return StepLoop(run).advance()

    over = loop_with(lambda top, dx: top + 5 * dx)  # splashed over the wall
    assert over is not None and "3 fluid particles" in over and "left the domain" in over
    assert loop_with(lambda top, dx: top + 5 * dx, open_domain=True) is None  # recorded only
    for open_domain in (False, True):
        why = loop_with(lambda top, dx: 0.5 * top, open_domain)  # through the wall
        assert why is not None and "3 fluid particles" in why and "through the walls" in why


@pytest.mark.parametrize("h_over_dx,layers", [(1.0, 2), (1.2, 3), (1.5, 3), (2.0, 4)])
def test_filled_walls_have_a_layer_behind_the_first(h_over_dx, layers):
    from lpsph.inputs.geometry import wall_layers

    assert wall_layers(h_over_dx, "filled") == layers
    assert wall_layers(h_over_dx, "akinci") == 1


# -- the wall models as strategies (lpsph.solvers.walls) ---------------------------------------

def test_wall_models_are_chosen_by_the_names_of_wall_pressure():
    """One type per model in one table, keyed by the ``wall_pressure`` choices (auto aside)."""
    from lpsph.inputs.registry import param_index
    from lpsph.solvers.walls import WALL_MODELS, Akinci, Mirrored, WallModel, make_wall_model

    assert set(param_index()["wall_pressure"].choices) == {"auto", *WALL_MODELS}
    fl = make_fluid(build_scene("hydrostatic_2d", "0.25"), 1000.0, 9.81)
    for name, cls in WALL_MODELS.items():
        model = make_wall_model(name, fl)
        assert type(model) is cls and isinstance(model, WallModel) and model.name == name
    assert (Adami.bfac, Akinci.bfac, Mirrored.bfac) == (1.0, 1.0, 2.0)
    assert make_wall_model("adami", fl).inv_rho_w2 == 1.0 / 1000.0**2
    assert make_wall_model("akinci", fl).inv_rho_w2 == make_wall_model("mirrored", fl).inv_rho_w2 == 0.0


@pytest.mark.parametrize("solver,params,model", [
    ("wcsph", {}, "akinci"), ("wcsph", {"alpha": 0.1}, "adami"), ("pcisph", {}, "adami"),
    ("lpsph", {}, "adami"), ("ilpsph", {}, "adami"), ("iisph", {}, "adami"), ("dfsph", {}, "adami"),
    ("pcisph", {"wall_pressure": "mirrored"}, "mirrored"),
    ("wcsph", {"alpha": 0.1, "wall_pressure": "akinci"}, "akinci")])
def test_each_solver_keeps_its_default_wall_model(solver, params, model):
    from lpsph.solvers.walls import WALL_MODELS

    cfg = resolve("hydrostatic_2d", {"solver": solver, "resolution": "0.25", **params})
    sc = build_scene("hydrostatic_2d", "0.25")
    s = make_solver(cfg, make_fluid(sc, 1000.0, 9.81), sc)
    assert s.wall_model == model and type(s.walls) is WALL_MODELS[model]
    bfac = 2.0 if model == "mirrored" else 1.0
    assert s.attrs()["wall_pressure"] == model and s.attrs()["wall_pressure_bfac"] == bfac


def test_adami_keeps_its_pressures_and_lists_and_rebuilds_them_with_the_state_lists(rng):
    """The Adami model's cache: wall pressures extrapolated into its own array, wall-to-fluid
    lists rebuilt when the state's lists are rebuilt (the transpose of the new lists) and
    kept while a Verlet skin keeps them; the other models keep zero wall pressures."""
    from lpsph.solvers.walls import make_wall_model

    sc, fl, st = _state("hydrostatic_2d", "0.5", jitter=0.1)
    st.skin = 0.3
    st.invalidate_lists()
    st.update_neighbors()
    adami = make_wall_model("adami", fl)
    adami.initialize(st)
    adami.prepare(st)
    wf, version = adami.wf, st.lists_version
    rho = rng.uniform(990.0, 1010.0, st.n)
    p = rng.uniform(0.0, 3e3, st.n)
    adami.update(st, st.x, rho, p)
    ref = np.empty(st.n_wall)
    wall_pressure_adami(st.xb, wf, st.x, rho, p, fl.g, fl.consts, ref)
    np.testing.assert_array_equal(adami.pw, ref)
    assert (adami.pw > 0).any()
    walls = adami.bundle(st)
    assert walls.pw is adami.pw and walls.bfac == 1.0 and walls.inv_rho_w2 == 1e-6
    st.x[:, 1] -= 0.2 * 0.5 * st.skin * fl.support  # a small move: the lists are kept
    st.update_neighbors()
    adami.prepare(st)
    assert st.lists_version == version and adami.wf is wf
    cnt_before = adami.wf.cnt.copy()
    st.x[:, 1] -= 0.5 * st.skin * fl.support  # past the skin: rebuilt, and so is the transpose
    st.update_neighbors()
    assert st.lists_version == version + 1
    adami.update(st, st.x, rho, p)  # (prepares itself when the lists changed)
    fresh = _wall_lists(st, fl)
    nnz = int(st.nb.cnt.sum())
    np.testing.assert_array_equal(adami.wf.cnt, fresh.cnt)
    np.testing.assert_array_equal(adami.wf.idx[:nnz], fresh.idx[:nnz])
    assert not np.array_equal(adami.wf.cnt, cnt_before)  # (the lists did change)
    for name in ("akinci", "mirrored"):
        model = make_wall_model(name, fl)
        model.update(st, st.x, rho, p)
        w = model.bundle(st)
        assert w.pw.shape == (st.n_wall,) and not w.pw.any() and w.inv_rho_w2 == 0.0
