"""IISPH (Ihmsen et al. 2014) and DFSPH (Bender & Koschier 2017): the diagonal a_ii and the
factor alpha_i against brute-force NumPy references, the velocity divergence, the exact
diagonal of the pressure operator, a resting tank, iteration counts on a fixed state, bad
input. (Checkpoint/resume, determinism and the smoke runs cover both through their solver
lists.)"""

import numpy as np
import pytest

from lpsph import LpsphError
from lpsph.core.state import State, make_fluid
from lpsph.inputs.config import resolve
from lpsph.inputs.scenes import SCENES
from lpsph.run.simulate import simulate
from lpsph.solvers import make_solver
from lpsph.solvers.iisph import density_rate, dfsph_alpha, iisph_aii

DT = 1e-3


def _setup(solver="iisph", scene="hydrostatic_2d", resolution="0.5", squeeze=0.98,
           pair_data="off", **params):
    """A small tank with walls, fluid compressed towards the floor (so that particles touch
    the walls at less than the rest spacing), lists and density of that state (pair data
    off: the separate diagonal pass; float64: the opening pass's)."""
    cfg = resolve(scene, {"solver": solver, "resolution": resolution, "pair_data": pair_data,
                          **params})
    sc = SCENES[scene].make(resolution)
    fl = make_fluid(sc, 1000.0, 9.81)
    st = State(sc, fl)
    lo = sc.x_fluid.min(0)
    st.x[:, : sc.dim] = lo + (st.x[:, : sc.dim] - lo) * squeeze
    s = make_solver(cfg, fl, sc)
    s.initialize(st)
    s.prepare_density(st)
    s.diagonal(st)
    return s, st, fl


def _pairs(xa, xb, h, sig):
    """All pairs (brute force, no neighbour lists): grad_a W(x_a - x_b) (na, nb, 3) of the
    cubic spline (Monaghan 1992), zero outside 2h and on the diagonal r = 0."""
    d = xa[:, None, :] - xb[None, :, :]
    r = np.sqrt((d * d).sum(-1))
    q = r / h
    dwdr = np.where(q < 1, sig / h * (-3 * q + 2.25 * q * q),
                    np.where(q < 2, -0.75 * sig / h * (2 - q) ** 2, 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        g = np.where((r > 0)[..., None], (dwdr / np.where(r > 0, r, 1.0))[..., None] * d, 0.0)
    return g


def _reference(st, fl, bfac, dt):
    """Ihmsen et al. 2014 a_ii and Bender & Koschier 2017 alpha_i, term by term in NumPy."""
    m = fl.mass
    rho = st.rho
    gf = _pairs(st.x, st.x, fl.h, fl.sig)  # grad W_ij
    gb = _pairs(st.x, st.xb, fl.h, fl.sig)  # grad W_ib
    psi = st.psi
    # d_ii = -dt^2 sum_j m / rho_i^2 grad W_ij - dt^2 bfac sum_b Psi_b / rho_i^2 grad W_ib
    d_ii = -dt**2 * (m * gf.sum(1) + bfac * (psi[None, :, None] * gb).sum(1)) / rho[:, None]**2
    # d_ji = -dt^2 m / rho_i^2 grad W_ji = dt^2 m / rho_i^2 grad W_ij
    d_ji = dt**2 * m * gf / rho[:, None, None]**2
    a_ii = (m * ((d_ii[:, None, :] - d_ji) * gf).sum(-1)).sum(1) \
        + (psi[None, :] * (d_ii[:, None, :] * gb).sum(-1)).sum(1)
    grad = m * gf.sum(1) + (psi[None, :, None] * gb).sum(1)
    alpha = rho / ((grad * grad).sum(-1) + (m * m * (gf * gf).sum(-1)).sum(1))
    return a_ii, alpha


@pytest.mark.parametrize("pair_data", ["off", "float64"])
@pytest.mark.parametrize("wall", ["adami", "mirrored"])
def test_aii_and_alpha_match_numpy(wall, pair_data):
    s, st, fl = _setup(wall_pressure=wall, pair_data=pair_data)
    a_ref, alpha_ref = _reference(st, fl, s.walls.bfac, DT)
    near_wall = st.nb.cnt > 0
    assert near_wall.sum() > 20 and (~near_wall).sum() > 20  # both kinds of particle
    inside = lambda g: ((g * g).sum(-1) > 0).sum(1)  # noqa: E731  (pairs with grad W != 0)
    np.testing.assert_array_equal(s.count, inside(_pairs(st.x, st.x, fl.h, fl.sig))
                                  + inside(_pairs(st.x, st.xb, fl.h, fl.sig)))
    np.testing.assert_allclose(iisph_aii(s.c, st.rho, DT), a_ref, rtol=1e-10)
    assert (a_ref < 0).all()
    if s.walls.bfac == 1.0:  # DFSPH's alpha is written for walls counted once
        np.testing.assert_allclose(dfsph_alpha(s.c, st.rho), alpha_ref, rtol=1e-10)
        np.testing.assert_allclose(-1.0 / iisph_aii(s.c, st.rho, DT),
                                   st.rho * alpha_ref / DT**2, rtol=1e-10)


@pytest.mark.parametrize("pair_data", ["off", "float64"])
def test_aii_is_the_diagonal_of_the_pressure_operator(pair_data):
    """Without wall pressures (akinci), a unit pressure on particle i changes its predicted
    density by exactly a_ii: A e_i = dt^2 D(a_p(e_i)), read off at i (the recomputing passes
    and the pair data's)."""
    s, st, fl = _setup(wall_pressure="akinci", pair_data=pair_data)
    aii = iisph_aii(s.c, st.rho, DT)
    rng = np.random.default_rng(1)
    picks = np.concatenate([np.flatnonzero(st.nb.cnt > 0)[:3], rng.choice(st.n, 3, replace=False)])
    out = np.zeros(st.n)
    for i in picks:
        p = np.zeros(st.n)
        p[i] = 1.0
        s.pressure_step(st, DT, p, None)  # a_p of the unit pressure
        s.rate(st, s.a_p, np.zeros(st.n), DT * DT, out)
        assert out[i] == pytest.approx(aii[i], rel=1e-9)


def test_density_rate_matches_numpy():
    s, st, fl = _setup()
    u = np.random.default_rng(0).normal(size=(st.n, 3))
    u[:, 2] = 0.0
    out = np.zeros(st.n)
    density_rate(st.x, u, st.nf, st.walls(), fl.consts, st.rho, 2.0, out)
    gf = _pairs(st.x, st.x, fl.h, fl.sig)
    gb = _pairs(st.x, st.xb, fl.h, fl.sig)
    ref = (fl.mass * ((u[:, None, :] - u[None, :, :]) * gf).sum(-1)).sum(1) \
        + (st.psi[None, :] * (u[:, None, :] * gb).sum(-1)).sum(1)
    np.testing.assert_allclose(out, st.rho + 2.0 * ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())


@pytest.mark.parametrize("solver", ["iisph", "dfsph"])
def test_resting_tank_keeps_rest_density(solver):
    """A 2D tank at rest for 0.3 s: every step ends within eta of rho0 (max norm; the recorded
    error is the summation density of the new positions), and the fluid stays at rest."""
    eta = 0.01
    r = simulate(resolve("hydrostatic_2d", {"solver": solver, "resolution": "0.5",
                                            "t_end": 0.3, "eta": eta}), None)
    assert r.status == "complete", r.reason
    ds = r.dataset
    assert ds["density_error_max"].values.max() <= 1.05 * eta
    assert ds["density_error_mean"].values.max() <= 0.3 * eta
    # the column's potential energy rho0 g H^2 W / 2 is 118 J/m: it stays at rest (PCISPH
    # gives 0.13 J/m here)
    assert ds["kinetic_energy"].values.max() < 0.5
    assert r.attrs["particles_lost"] == 0 and r.attrs["wall_penetrations"] == 0
    if solver == "dfsph":
        assert (ds["iterations_divergence"].values >= 1).all()
    else:
        assert (ds["iterations_divergence"].values == 0).all()


def _moving_state():
    """A 2D dam break at half size at t = 0.3 s (PCISPH), the fixed state of the next tests."""
    r = simulate(resolve("dam_break_2d", {"solver": "pcisph", "resolution": "0.5",
                                          "t_end": 0.3}), None)
    assert r.status == "complete"
    return r.state


@pytest.fixture(scope="module")
def moving_state():
    return _moving_state()


def _one_step(state0, solver, **params):
    cfg = resolve("dam_break_2d", {"solver": solver, "resolution": "0.5", "stall_iterations": 0,
                                   **params})
    st = State(state0.scene, state0.fluid)
    st.x, st.v, st.p = state0.x.copy(), state0.v.copy(), state0.p.copy()
    st.ids = state0.ids.copy()
    s = make_solver(cfg, st.fluid, st.scene)
    s.initialize(st)
    return s.step(st, 1e-3, trace=True)


@pytest.mark.parametrize("solver", ["iisph", "dfsph"])
def test_iterations_on_a_fixed_state(moving_state, solver):
    """From the same flowing state (mean error 0.24 % after the prediction): more iterations
    at a tighter mean tolerance, within a sane range (measured: 1, about 30 and 71 for both
    solvers), and the traced (predicted) error meets eta at the last iteration."""
    counts = {}
    for eta in (0.003, 0.0015, 0.001):
        info = _one_step(moving_state, solver, eta=eta, error_norm="mean")
        assert not info.hit_cap and not info.stalled
        conv = np.array(info.convergence)
        assert len(conv) == info.iterations + 1
        assert conv[-1, 0] <= eta
        counts[eta] = info.iterations
        if eta == 0.001:
            assert conv[-1, 0] < 0.5 * conv[0, 0]  # the solve reduced the mean error
            # the recorded error (summation density at the new positions) is near eta too
            assert info.density_error_mean < 1.5 * eta
    assert 1 <= counts[0.003] < counts[0.0015] < counts[0.001] <= 90, counts


def test_dfsph_divergence_iterations_follow_eta_divergence(moving_state):
    loose = _one_step(moving_state, "dfsph", eta_divergence=10.0).iterations_divergence
    tight = _one_step(moving_state, "dfsph", eta_divergence=0.1).iterations_divergence
    assert 1 <= loose < tight <= 100, (loose, tight)


def test_bad_eta_divergence_in_a_spec_is_refused():
    """(The CLI cases are in test_bad_input.)"""
    with pytest.raises(LpsphError, match="eta_divergence must be positive") as e:
        resolve("dam_break_2d", {"solver": "dfsph", "eta_divergence": -0.1})
    assert "\n" not in str(e.value)


@pytest.mark.slow
@pytest.mark.parametrize("solver", ["iisph", "dfsph"])
def test_water_drop_14k_through_the_impact(solver):
    """The 3D water drop at 14k particles (resolution 0.5) at the defaults, 0.5 s: the drop
    reaches the pool at about 0.24 s; the run completes with the density error near eta and
    nothing through the walls."""
    r = simulate(resolve("water_drop_3d", {"solver": solver, "resolution": "0.5",
                                           "t_end": 0.5}), None)
    assert r.status == "complete", r.reason
    assert 13000 < r.attrs["n_fluid"] < 15000
    ds = r.dataset
    assert np.median(ds["density_error_max"].values) <= 0.0101
    assert ds["density_error_mean"].values.max() < 0.01
    assert not ds["hit_max_iterations"].values.any()
    assert r.attrs["wall_penetrations"] == 0
    ke = ds["kinetic_energy"].values
    t = ds["time"].values
    assert ke[t < 0.24].max() > 10 * ke[0]  # it fell, then hit the pool: the energy drops
    assert ke[-1] < ke.max()


@pytest.mark.parametrize("solver", ["iisph", "dfsph"])
def test_measured_stop_meets_eta_where_the_predicted_stop_does_not(solver):
    """2D dam break at half resolution, 0.4 s, eta = 1 % (max norm): stopping on the
    linearised predicted density, steps end with a recorded (summation) max error above
    eta (measured: 39 steps for IISPH, 23 for DFSPH, up to 2.3 % and 3.6 %, from the front's
    impact on the far wall); stopping on the measured density of the predicted positions,
    every step's recorded max error meets eta, without a stalled step and with no more than
    1.3 times the iterations."""
    eta = 0.01
    runs = {}
    for mode in ("predicted", "measured"):
        r = simulate(resolve("dam_break_2d", {"solver": solver, "resolution": "0.5",
                                              "t_end": 0.4, "eta": eta, "stop_density": mode}),
                     None, threads=1)
        assert r.status == "complete", r.reason
        assert r.attrs["stop_density"] == mode
        # the measured stop's last density is the step's recorded one: no monitor pass
        assert ("monitor" in r.solver.pair_terms) == (mode == "predicted")
        runs[mode] = r.dataset
    pred, meas = runs["predicted"], runs["measured"]
    assert (pred["density_error_max"].values > eta * 1.05).sum() >= 5
    assert meas["density_error_max"].values.max() <= eta * (1 + 1e-9)
    assert meas["stalled"].values.sum() == 0 and meas["hit_max_iterations"].values.sum() == 0
    assert meas["iterations"].values.mean() <= 1.3 * pred["iterations"].values.mean()


def test_dfsph_density_warm_start_rescales_with_dt(moving_state):
    """The density solve starts from 0.5 of the last step's p dt^2 over the new dt^2 where
    the advected density is above rest (and the divergence solve from 0.5 p_v dt over the new
    dt): after a step at dt, a step at dt / 2 starts from twice the last pressure, a step at
    dt from half of it. The advected density of that rule, rho + dt D rho/Dt(v' + dt a_np),
    comes out of the two solves' own sums by linearity; here against the recomputing pass."""
    from lpsph.solvers.dfsph import P_KEY, PV_KEY, WARM_LIMIT_DENSITY

    cfg = resolve("dam_break_2d", {"solver": "dfsph", "resolution": "0.5", "pair_data": "float64"})
    for factor in (0.5, 1.0):
        st = State(moving_state.scene, moving_state.fluid)
        st.x, st.v, st.p = moving_state.x.copy(), moving_state.v.copy(), moving_state.p.copy()
        st.ids = moving_state.ids.copy()
        s = make_solver(cfg, st.fluid, st.scene)
        s.initialize(st)
        s.step(st, DT)
        np.testing.assert_allclose(st.persistent[P_KEY], st.p * DT**2, rtol=1e-15)
        np.testing.assert_allclose(st.persistent[PV_KEY], s.p_v * DT, rtol=1e-15)
        p_by_id = st.in_original_order(st.p)
        dt2 = factor * DT
        s.open_step(st)  # the next step, up to the density solve's first iterate
        p_last = p_by_id[st.ids]  # (the list build reorders the particles)
        s.divergence_solve(st, dt2)
        s.nonpressure(st)
        p0 = np.zeros(st.n)
        s.start_pressure(st, dt2, p0)
        # the advected density above rest, directly: rho + dt2 D(v' + dt2 a_np) - rho0
        v_adv = st.v + dt2 * s.a_np
        ref = np.zeros(st.n)
        density_rate(st.x, v_adv, st.nf, st.walls(), st.fluid.consts, st.rho, dt2, ref)
        ref -= st.fluid.rho0
        np.testing.assert_allclose(s.excess, ref, rtol=0, atol=1e-9 * np.abs(ref).max())
        up = s.excess > 0
        cap = WARM_LIMIT_DENSITY * st.rho**2 / st.fluid.rho0
        free = up & (p_last * DT**2 < cap)
        assert free.sum() > 20 and (~up).sum() > 20
        np.testing.assert_allclose(p0[free], 0.5 * p_last[free] / factor**2, rtol=1e-14)
        assert (p0[~up] == 0).all()


def test_dfsph_relaxation_one_overshoots_and_diverges():
    """At rest the Jacobi step of IISPH and DFSPH is PCISPH's correction with 2 omega in place
    of 1 (on a full neighbourhood their coefficient rho^2 / (dt^2 c_i) is twice PCISPH's
    delta), so its largest eigenvalue is 2 omega lambda_max (lpsph.solvers.stability): above
    2 at omega = 1 in 2D at h = 1.2 dx and in 3D at h = dx, below at omega = 0.5. The full
    step of Bender & Koschier diverges in the 2D dam break within 0.03 s; the default 0.5 runs."""
    from lpsph.solvers.pcisph import pcisph_delta
    from lpsph.solvers.stability import stability_summary

    for scene, dim, h in (("hydrostatic_2d", 2, 1.2), ("hydrostatic_3d", 3, 1.0)):
        lam = stability_summary("pcisph", dim, 1.0, h)["lambda_max"]
        assert 2 * 1.0 * lam > 2.0 > 2 * 0.5 * lam, (dim, lam)
        s, st, fl = _setup(scene=scene, resolution="1" if dim == 2 else "0.5", squeeze=1.0)
        full = (st.nb.cnt == 0) & (s.count == s.count.max())  # interior particles
        assert full.sum() > 5
        coef = st.rho**2 / (DT**2 * s.c)
        delta = pcisph_delta(fl.dx, fl.h, dim, DT, fl.mass, fl.rho0)
        np.testing.assert_allclose(coef[full] / delta, 2.0, rtol=0.02)
    out = {}
    for omega in (1.0, 0.5):
        r = simulate(resolve("dam_break_2d", {"solver": "dfsph", "t_end": 0.03,
                                              "dfsph_relaxation": omega}), None, threads=1)
        assert r.attrs["jacobi_omega"] == omega
        out[omega] = r
    assert out[1.0].status == "diverged"
    assert out[0.5].status == "complete"
    assert out[0.5].dataset["stalled"].values.sum() == 0


def test_dfsph_divergence_solve_makes_no_more_passes_than_the_density_solve(moving_state):
    """From a flowing state, both solves held to the same 3 iterations (tolerances out of
    reach, no stall test): the divergence solve evaluates no more pair terms than the density
    solve (both: a pressure pass and one more pass per iteration, the walls' extrapolation),
    and the opening pass (density, alpha, D rho/Dt, pair data) is one pass over the lists."""
    cfg = resolve("dam_break_2d", {"solver": "dfsph", "resolution": "0.5", "eta": 1e-9,
                                   "eta_divergence": 1e-9, "max_iterations": 3,
                                   "stall_iterations": 0})
    st = State(moving_state.scene, moving_state.fluid)
    st.x, st.v, st.p = moving_state.x.copy(), moving_state.v.copy(), moving_state.p.copy()
    st.ids = moving_state.ids.copy()
    s = make_solver(cfg, st.fluid, st.scene)
    s.initialize(st)
    info = s.step(st, DT)
    assert info.iterations == 3 and info.iterations_divergence == 3
    terms = s.pair_terms
    nf, nb = st.pair_counts()
    assert terms["density"] == nf + nb
    assert 0 < terms["divergence"] <= terms["pressure"], terms
    assert "monitor" not in terms
