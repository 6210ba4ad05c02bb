"""The time loop (lpsph.run.loop.StepLoop): what it counts across steps and what ends a
run: the wall clamp (its events, the energy it removes, its divergence rule), the density
after a clamp with Verlet lists kept, the stall rule, and the run's totals as attributes."""

import numpy as np
import pytest

from lpsph.inputs.config import resolve
from lpsph.run import guards
from lpsph.run.guards import clamp_depth
from lpsph.run.loop import StepLoop, setup
from lpsph.run.simulate import simulate


def _run_droplets(mode: str, **extra):
    """Five lone droplets (1.3 % of the fluid) thrown at the floor at 8 m/s: LPSPH at
    lmax = inf (one correction per step) builds too little pressure to stop a lone particle
    (benchmarks/experiments/wall_depth/wall_depth.py droplet). Returns the loop and its divergence reason."""
    cfg = resolve("dam_break_2d", {"solver": "lpsph", "lmax": "inf", "dt": 5e-4,
                                   "resolution": "0.3", "t_end": 0.05, "wall_collision": mode,
                                   **extra})
    run = setup(cfg)
    st, sc = run.state, run.scene
    top = np.argsort(-st.x[:, 1] + 1e-3 * st.x[:, 0])[:5]  # off the column's top row
    for n, i in enumerate(top):  # over the empty floor, 3 dx apart (each alone)
        st.x[i, :2] = (0.45 + 3 * n * sc.dx, 0.04)
        st.v[i, :2] = (0.0, -8.0)
    loop = StepLoop(run)
    why = None
    while not loop.done and why is None:
        why = loop.advance()
    return loop, why


def test_droplets_through_a_wall_end_the_run_as_diverged_with_the_clamp_on():
    """Without the clamp the droplets go through the floor and the lost-fraction rule ends
    the run; with the clamp each is put back (a clamp event: it would have left), and the
    clamp events end the run (max_clamp_fraction): the clamp no longer hides the wall's
    failure. With a bound above the events the clamped run goes on to its end."""
    none, why_none = _run_droplets("none")
    assert why_none is not None and "5 fluid particles" in why_none, why_none
    assert "left through the walls" in why_none and none.clamps == 0
    clamp, why = _run_droplets("clamp")
    assert why is not None and "5 wall clamp events" in why, why
    assert "above max_clamp_fraction 0.01" in why
    assert clamp.clamps == 5 and clamp.lost_through_wall == 0 and clamp.lost_total == 0
    assert clamp.clamp_energy > 5 * 0.5 * clamp.run.fluid.mass * 6.0**2
    assert clamp.series["wall_clamps"][-1] == 5
    kept, why_kept = _run_droplets("clamp", max_clamp_fraction=0.5)
    assert why_kept is None and kept.done and kept.clamps >= 5 and kept.lost_total == 0


def test_clamp_energy_is_the_kinetic_energy_of_the_velocity_into_the_wall():
    """One particle found past the outer wall layer moving into the wall at (3, -1) m/s loses
    m 3^2 / 2 (its wall-normal velocity) and keeps its tangential velocity."""
    run = setup(resolve("hydrostatic_2d", {"solver": "pcisph", "resolution": "0.5"}))
    st, sc = run.state, run.scene
    loop = StepLoop(run)
    beyond = np.zeros(st.n)
    x, v = st.x.copy(), st.v.copy()
    i = int(np.argmax(x[:, 0]))
    x[i, 0] = sc.domain_hi[0] + loop.clamp_depth + 0.1 * sc.dx
    v[i, :2] = (3.0, -1.0)
    k, c, e = guards.wall_penetrations(x, v, beyond, loop.dom_lo, loop.dom_hi, loop.half_dx,
                                    loop.clamp_depth, 2, loop.wall_top, 1)
    assert (k, c) == (1, 1) and e == pytest.approx(4.5)
    assert x[i, 0] == sc.domain_hi[0] and tuple(v[i, :2]) == (0.0, -1.0) and beyond[i] == 0.0


def test_the_clamp_acts_at_the_outer_wall_layer():
    """The clamp depth is the centre of the outer wall layer: (L - 1/2) dx with L the scene's
    layers, the first layer (dx/2) for a one-layer Akinci wall."""
    for boundary, layers in (("filled", 3), ("akinci", 1)):
        cfg = resolve("dam_break_2d", {"resolution": "0.3", "boundary": boundary})
        sc = setup(cfg).scene
        x_b = sc.x_boundary
        assert x_b[:, 1].min() == pytest.approx(-(layers - 0.5) * sc.dx)  # the outer layer
        assert clamp_depth(sc) == pytest.approx((layers - 0.5) * sc.dx)


def test_density_after_a_clamp_is_that_of_the_clamped_positions_with_verlet_lists():
    """WCSPH keeps its Verlet lists (the default skin) and marks the density of its step's
    final positions current; a particle the clamp then moves has another density. The next
    step must not reuse the step's density (it did: the clamp ran after the mark)."""
    cfg = resolve("hydrostatic_2d", {"solver": "wcsph", "resolution": "0.5", "t_end": 0.01})
    run = setup(cfg)
    st, sc, solver = run.state, run.scene, run.solver
    assert solver.skin > 0
    i = int(np.argmin(st.x[:, 1] + 1e-3 * st.x[:, 0]))  # a floor-row particle
    st.x[i, 1] = 0.2 * sc.dx  # near the floor face: the clamp will put it back close by
    loop = StepLoop(run)
    assert loop.advance() is None
    orig = solver.step

    def into_the_floor(state, dt, trace=False):  # the step ends with it past the outer layer
        info = orig(state, dt, trace)
        j = int(np.flatnonzero(state.ids == i)[0])
        state.x[j, 1] = -loop.clamp_depth - 0.05 * sc.dx
        state.v[j, 1] = -1.0
        return info

    solver.step = into_the_floor
    assert loop.advance() is None
    solver.step = orig
    assert loop.clamps == 1
    reuses = st.reuses
    solver.prepare_density(st)  # the start of the next step
    assert st.reuses == reuses + 1  # the lists were kept: the case that went wrong
    ref = np.empty(st.n)
    solver.density(st, st.x, ref)
    np.testing.assert_array_equal(st.rho, ref)


def _stalling_step(solver, hit_cap_every: int = 0):
    """Replace solver.step: every step stalls (every ``hit_cap_every``-th one hits the cap)."""
    orig = solver.step

    def step(state, dt, trace=False):
        info = orig(state, dt, trace)
        info.stalled = not (hit_cap_every and (state.step + 1) % hit_cap_every == 0)
        info.hit_cap = not info.stalled
        return info

    solver.step = step


def test_a_run_that_stalls_in_every_step_ends_as_diverged():
    """Stalled steps end the run after stall_streak of them in a row; they no longer reset
    the cap streak, so neither stalls nor a mix of stalls and caps go on for ever."""
    cfg = resolve("hydrostatic_2d", {"solver": "pcisph", "resolution": "0.5", "t_end": 1.0,
                                     "stall_streak": 7, "cap_streak": 5})
    run = setup(cfg)
    _stalling_step(run.solver)
    loop = StepLoop(run)
    why = None
    while why is None and not loop.done:
        why = loop.advance()
    assert why is not None and "stalled in 7 consecutive steps" in why
    assert run.state.step == 7 and sum(loop.series["stalled"]) == 7
    run = setup(cfg)
    _stalling_step(run.solver, hit_cap_every=3)  # stall, stall, cap, stall, stall, cap, ...
    loop = StepLoop(run)
    why = None
    while why is None and not loop.done:
        why = loop.advance()
    assert why is not None and "stalled in 7 consecutive steps" in why, why  # 7 of 10 steps
    assert loop.cap_streak == 3 and run.state.step == 10


def test_the_run_file_carries_the_totals():
    """steps_stalled and steps_at_max_iterations are the sums of the per-step series;
    wall_clamps, clamp_energy_removed and wall_penetrations the last values of theirs."""
    cfg = resolve("hydrostatic_2d", {"solver": "pcisph", "resolution": "0.5", "t_end": 0.05,
                                     "relaxation": 2.5, "stall_iterations": 2,
                                     "max_iterations": 3, "eta": 0.001})  # some of each
    r = simulate(cfg, None)
    ds, a = r.dataset, r.attrs
    assert a["steps_stalled"] == int(ds["stalled"].sum()) > 0
    assert a["steps_at_max_iterations"] == int(ds["hit_max_iterations"].sum()) > 0
    for k in ("wall_clamps", "clamp_energy_removed", "wall_penetrations"):
        assert a[k] == ds[k].values[-1]
    assert ds["clamp_energy_removed"].attrs["units"] == "J m-1"
    assert ds["wall_clamps"].dtype == np.int32


def test_compile_timer_counts_a_compile_and_not_a_call():
    """CompileTimer measures the time in numba's compiler: a fresh function's first call
    compiles (seconds > 0), its next calls do not add to it, and stopped it counts nothing."""
    from numba import njit

    from lpsph.run.loop import CompileTimer

    @njit(cache=False)
    def fresh(x):
        return x * 2.0 + 1.0

    t = CompileTimer()
    t.start()
    assert fresh(1.0) == 3.0
    t.stop()
    first = t.seconds
    assert first > 0.0
    t.start()
    for _ in range(100):
        fresh(2.0)
    t.stop()
    assert t.seconds == pytest.approx(first, abs=1e-3)

    @njit(cache=False)
    def other(x):
        return x - 1.0

    assert other(1.0) == 0.0  # compiled while stopped: not counted
    assert t.seconds == pytest.approx(first, abs=1e-3)


def test_the_run_file_carries_its_compile_time():
    """compile_seconds: the part of wall_seconds spent in numba's compiler (loading the
    cached kernels in a process that has not called them yet), never more than the wall."""
    cfg = resolve("hydrostatic_2d", {"solver": "wcsph", "resolution": "0.5", "t_end": 0.01})
    a = simulate(cfg, None).attrs
    assert 0.0 <= a["compile_seconds"] <= a["wall_seconds"]


WARM_PROBE = """
import sys
from lpsph.inputs.config import resolve
from lpsph.run.simulate import simulate
cfg = resolve("dam_break_2d", {"solver": "pcisph", "resolution": "0.3", "t_end": 0.01})
a = simulate(cfg, None, warm=sys.argv[1] == "1").attrs
print(a["compile_seconds"], a["warmup_seconds"])
"""


@pytest.mark.fresh_process
def test_a_warm_up_moves_the_kernels_compile_out_of_the_run():
    """In a fresh process the first run loads (or compiles) its kernels inside its wall
    time; with warm=True (as a sweep runs) warm_kernels does it first, outside the run."""
    import subprocess
    import sys

    def probe(warm: bool) -> tuple[float, float]:
        out = subprocess.run([sys.executable, "-c", WARM_PROBE, "1" if warm else "0"],
                             capture_output=True, text=True, check=True).stdout.split()
        return float(out[0]), float(out[1])

    cold, w0 = probe(False)
    warm, w1 = probe(True)
    assert cold > 0.0 and w0 == 0.0
    assert w1 > 0.0 and warm < 0.5 * cold, (warm, cold)


EVERY_KERNEL_PROBE = """
import sys
from numba.core.dispatcher import Dispatcher
from lpsph.inputs.config import resolve
from lpsph.run.simulate import simulate
from lpsph.run.warmup import warm_kernels


def loaded():
    # every numba kernel of the package, with the signatures it has compiled or loaded
    out = {}
    for name, mod in list(sys.modules.items()):
        if name.startswith("lpsph"):
            for k, v in vars(mod).items():
                if isinstance(v, Dispatcher):
                    out[f"{name}.{k}"] = len(v.overloads)
    return out


for solver in sys.argv[1:]:
    cfg = resolve("dam_break_2d", {"solver": solver, "resolution": "0.3", "t_end": 0.01,
                                   "probe_pressure": "0.1,0.05", "probe_height": "0.3"})
    warm_kernels(cfg)
    before = loaded()
    simulate(cfg, None)
    after = loaded()
    new = sorted(k for k, n in after.items() if n > before.get(k, 0))
    print(solver, ",".join(new) or "-")
"""


@pytest.mark.fresh_process
def test_after_the_warm_up_a_run_loads_no_kernel_of_its_own():
    """After warm_kernels, a run of the dam break (its surge front, a pressure and a height
    probe, WCSPH's Verlet skin checked on kept lists from the second step on) compiles or
    loads no kernel of the package that the warm-up left out, for every solver: a kernel
    first called inside the run puts its compile (seconds on a cold cache) into the wall
    time a speed-up divides. Checked in a fresh process, where nothing is loaded yet."""
    import subprocess
    import sys

    from lpsph.inputs import registry

    solvers = sorted(registry.solvers())
    out = subprocess.run([sys.executable, "-c", EVERY_KERNEL_PROBE, *solvers],
                         capture_output=True, text=True, check=True).stdout.split()
    got = dict(zip(out[::2], out[1::2], strict=True))
    assert got == dict.fromkeys(solvers, "-"), got


def test_a_loss_over_the_walls_top_ends_the_run_unless_the_domain_is_open():
    """More than max_lost_fraction of the fluid lost by any route (here over the walls' top,
    not through a wall) ends the run as diverged; a scene that declares its domain open
    counts only the losses through a wall."""
    from types import SimpleNamespace

    from lpsph.run import checks

    def why(open_domain: bool):
        scene = SimpleNamespace(n_fluid=100, n_boundary=10, open_domain=open_domain)
        state = SimpleNamespace(n=95, v=np.zeros((95, 2)))
        cfg = {"max_density_error": 0.5, "max_lost_fraction": 0.01, "max_clamp_fraction": 0.01,
               "cap_streak": 200, "stall_streak": 200, "min_dt_fraction": 1e-3}
        loop = StepLoop.__new__(StepLoop)
        loop.run = SimpleNamespace(state=state, cfg=SimpleNamespace(get=cfg.get), scene=scene)
        loop.lost_through_wall, loop.clamps, loop.cap_streak, loop.stall_streak = 0, 0, 0, 0
        loop.series = {"dt": [1e-3]}
        info = SimpleNamespace(density_error_max=0.01, density_error_mean=0.001, dt=1e-3)
        return checks.divergence(loop, info, 0)

    closed = why(False)
    assert closed is not None and "5 fluid particles" in closed and "left the domain" in closed
    assert why(True) is None
