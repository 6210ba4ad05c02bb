"""The time loop: scene -> particles -> solver.step() loop -> recorder.

A run ends in one of three states, recorded in the NetCDF attribute ``status``:
complete, diverged (with ``status_reason`` naming the step, time and check) or
interrupted (SIGINT/SIGTERM). The loop never branches on the solver's name. A write that
fails (no space left) ends the run with ``WriteError`` instead (lpsph.run.outputs).
"""

from __future__ import annotations

import json
import math
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numba
import numpy as np

from lpsph import LpsphError, __version__
from lpsph._jit import set_threads
from lpsph.core import sph
from lpsph.core.state import State, make_fluid
from lpsph.inputs.config import RunConfig
from lpsph.inputs.scenes import SCENES, wall_layers
from lpsph.run import guards
from lpsph.run.outputs import RunFiles
from lpsph.run.probes import ObserverSeries, make_observers, warm_observers
from lpsph.run.provenance import provenance
from lpsph.run.recorder import build_dataset
from lpsph.run.threads import ThreadTuner
from lpsph.solvers import make_solver
from lpsph.solvers.base import DT_END, DT_MAX


class Interrupted(Exception):
    pass


@dataclass
class RunResult:
    status: str
    reason: str
    steps: int
    t: float
    wall_seconds: float
    path: Path | None
    dataset: object = None
    attrs: dict = field(default_factory=dict)
    state: object = None
    solver: object = None


class Progress:
    """Progress over simulated time with its ETA, on stderr.

    enabled None: only when stderr is a terminal; True: always. On a terminal it is a tqdm
    bar; to a file or pipe it is one plain line at most every 10 s, and one at the end.
    """

    LOG_EVERY = 10.0  # [s] wall time between lines when stderr is not a terminal

    def __init__(self, t_end: float, enabled: bool | None):
        self.t_end = t_end
        self.enabled = sys.stderr.isatty() if enabled is None else bool(enabled)
        self.bar = None
        self.t0 = self.last = time.perf_counter()
        if self.enabled and sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=t_end, unit="s", file=sys.stderr, dynamic_ncols=True,
                            mininterval=0.25, leave=True,
                            bar_format="{l_bar}{bar}| t={n:.4f}/{total:g} s{postfix} "
                                       "[{elapsed}<{remaining}]")

    def update(self, t: float, step: int, final: bool = False) -> None:
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.n = min(t, self.t_end)
            self.bar.set_postfix_str(f"step {step}", refresh=False)
            if final:
                self.bar.close()
            else:
                self.bar.update(0)  # redraws when mininterval has passed
            return
        now = time.perf_counter()
        if not final and now - self.last < self.LOG_EVERY:
            return
        from tqdm import tqdm

        self.last = now
        frac = min(max(t / self.t_end, 0.0), 1.0) if self.t_end > 0 else 1.0
        el = now - self.t0
        eta = tqdm.format_interval(el * (1 - frac) / frac) if frac > 0 else "?"
        sys.stderr.write(f"{100 * frac:5.1f}% t={t:.4f}/{self.t_end:g} s step {step} "
                         f"elapsed {tqdm.format_interval(el)} ETA {eta}\n")
        sys.stderr.flush()


@dataclass
class Run:
    """One simulation, set up: the resolved config, the scene, fluid constants, solver, state."""

    cfg: RunConfig
    scene: object
    fluid: object
    solver: object
    state: State


def setup(cfg: RunConfig) -> Run:
    """Build the scene, the fluid constants, the solver and the initial particle state."""
    scene = SCENES[cfg.scene].make(cfg.get("resolution"), **cfg.scene_params)
    fluid = make_fluid(scene, cfg.get("rho0"), cfg.get("gravity"))
    solver = make_solver(cfg, fluid, scene)
    state = State(scene, fluid)
    solver.initialize(state)
    return Run(cfg, scene, fluid, solver, state)


SERIES = ("time", "dt", "iterations", "density_error_mean", "density_error_max",
          "density_error_abs_mean", "density_error_abs_max", "kinetic_energy", "wall_time",
          "hit_max_iterations", "dt_limited", "stalled", "particles_lost",
          "particles_lost_through_wall", "wall_penetrations", "wall_clamps",
          "clamp_energy_removed", "threads", "iterations_divergence")


def clamp_depth(scene) -> float:
    """Depth [m] beyond a wall face at which the no-penetration clamp acts: the centre of the
    outer wall layer, (L - 1/2) dx with L = ``wall_layers`` (docs/physics.md, walls: a
    particle past it has no wall particle behind it and leaves through the wall; one that
    gets only as far as the inner layers is pushed back by them)."""
    return (wall_layers(scene.h / scene.dx, scene.boundary_model) - 0.5) * scene.dx


class CompileTimer:
    """The wall time [s] spent in numba's compiler while started: the time the dispatchers
    hold numba's compiler lock (the "numba:compiler_lock" event of numba.core.event), which
    covers compiling a kernel on a cold cache and loading it from a warm one. A run's first
    step compiles or loads every kernel it calls; one first called later (a path a scene
    reaches only after some steps) counts when it is called. ``seconds`` sums every
    start/stop span."""

    KIND = "numba:compiler_lock"

    def __init__(self):
        self.seconds = 0.0
        self._listener = None

    def start(self) -> None:
        from numba.core import event

        if self._listener is None:
            self._listener = event.TimingListener()
            event.register(self.KIND, self._listener)

    def stop(self) -> None:
        from numba.core import event

        if self._listener is not None:
            event.unregister(self.KIND, self._listener)
            if self._listener.done:
                self.seconds += self._listener.duration
            self._listener = None


class StepLoop:
    """The time loop of one run, shared by ``simulate`` and ``lpsph bench``.

    ``advance`` takes one step: it chooses dt (the solver's rule, cut so that the last step
    ends at t_end), takes the solver's step, advances time, appends one value to each of
    ``series`` (SERIES), counts wall penetrations and applies the wall clamp, removes
    particles that left the domain, samples probes and snapshots, and runs the divergence
    checks; it returns the divergence reason or None. ``run_to_end`` steps until the run is
    complete, diverged or interrupted.

    The loop owns what it counts across steps (COUNTERS: the streaks of capped and stalled
    steps, lost particles, penetrations, clamp events and the energy the clamp removed), and a
    checkpoint saves and restores the loop object (lpsph.run.checkpoint).
    """

    COUNTERS = ("cap_streak", "stall_streak", "lost_total", "lost_through_wall",
                "penetrations", "clamps", "clamp_energy")

    def __init__(self, run: Run, t_end: float | None = None, probes=None, snaps=None,
                 tuner: ThreadTuner | None = None, trace_times=()):
        self.run = run
        self.tuner = tuner  # chooses the thread count of each step (--threads auto)
        cfg, scene = run.cfg, run.scene
        self.t_end = cfg.get("t_end") if t_end is None else t_end
        self.dt_user = cfg.get("dt")
        self.series = {k: [] for k in SERIES}
        self.convergence = []  # (step, t, trace) of the steps asked for by trace_times
        self.trace_times: list[float] = sorted(float(t) for t in trace_times)
        self.cap_streak = 0  # consecutive steps at max_iterations (a converged step resets it)
        self.stall_streak = 0  # consecutive stalled steps (a converged step resets it)
        self.lost_total = 0
        self.lost_through_wall = 0  # of lost_total: those that got out below the walls' top
        # fluid particles found past the first layer of wall particles (dx/2 beyond a wall
        # face) below the walls' top: a quality measure of the wall model
        self.penetrations = 0
        # wall_collision = clamp: particles past the outer wall layer (they would leave
        # through the wall) go back on the face (guards.wall_penetrations), counted with the
        # kinetic energy they lose [J; J/m in 2D]
        self.clamp = int(cfg.get("wall_collision") == "clamp" and scene.n_boundary > 0)
        self.clamps = 0
        self.clamp_energy = 0.0
        self.half_dx = 0.5 * scene.dx
        self.clamp_depth = clamp_depth(scene) if scene.n_boundary else 0.0
        self.wall_top = float(scene.x_boundary[:, 1].max()) if scene.n_boundary else -math.inf
        self.keep_buf = np.empty(0, dtype=np.bool_)
        self.dom_lo = np.zeros(3)
        self.dom_hi = np.zeros(3)
        self.dom_lo[: scene.dim] = scene.domain_lo
        self.dom_hi[: scene.dim] = scene.domain_hi
        self.probes = probes
        if probes is not None:  # the same lists: checkpointed and restored in place
            for name, values in probes.values.items():
                self.series[f"_probe/{name}"] = values
        self.snaps = snaps
        self.wall_before = 0.0  # [s] wall time of the run before this loop (a resumed run)
        self.compile_before = 0.0  # [s] of it spent in numba's compiler (compile_seconds)
        self._compile = CompileTimer()
        self._t0 = time.perf_counter()

    def counters(self) -> dict:
        """The counters (COUNTERS) as plain numbers, for a checkpoint."""
        return {k: getattr(self, k) for k in self.COUNTERS}

    def load_counters(self, values: dict) -> None:
        for k in self.COUNTERS:
            setattr(self, k, type(getattr(self, k))(values[k]))

    def elapsed(self) -> float:
        """Wall time of the run so far [s], a resumed run's earlier part included."""
        return self.wall_before + time.perf_counter() - self._t0

    def compile_seconds(self) -> float:
        """Of ``elapsed()``, the seconds spent in numba's compiler [s] (CompileTimer), a
        resumed run's earlier part included."""
        return self.compile_before + self._compile.seconds

    @property
    def done(self) -> bool:
        state = self.run.state
        return not (state.t < self.t_end * (1 - 1e-12) and state.n)

    def run_to_end(self, after_step=None, stop: Stop | None = None,
                   bar: Progress | None = None) -> tuple[str, str]:
        """Step until t_end, a divergence, SIGINT/SIGTERM or ``stop``; returns (status,
        reason). ``after_step(loop)`` runs after every step that did not diverge (the run's
        checkpoints); ``stop.time`` calls ``after_step(loop, now=True)`` before it stops."""
        state, stop = self.run.state, stop or Stop()
        status, reason = "complete", ""
        self._t0 = time.perf_counter()

        def on_term(signum, frame):
            raise Interrupted(f"signal {signum}")

        try:
            old = signal.signal(signal.SIGTERM, on_term)
        except ValueError:  # not in the main thread
            old = None
        try:
            self._compile.start()
            while not self.done:
                why = self.advance()
                if why is not None:
                    status, reason = "diverged", why
                    break
                if after_step is not None:
                    after_step(self)
                if stop.steps is not None and state.step >= stop.steps:
                    raise Interrupted(f"stop_after_steps {stop.steps}")
                if stop.time is not None and state.t >= stop.time * (1 - 1e-12) and not self.done:
                    if after_step is not None:
                        after_step(self, now=True)
                    raise Interrupted(f"stop_at_time {stop.time:g} s")
                if bar is not None:
                    bar.update(state.t, state.step)
        except (KeyboardInterrupt, Interrupted) as e:
            status = "interrupted"
            reason = f"step {state.step}, t = {state.t:.6g} s: {type(e).__name__} {e}".strip()
        finally:
            self._compile.stop()
            if old is not None:
                signal.signal(signal.SIGTERM, old)
        if bar is not None:
            bar.update(state.t, state.step, final=True)
        return status, reason

    def advance(self) -> str | None:
        run, series = self.run, self.series
        state, solver, scene, cfg = run.state, run.solver, run.scene, run.cfg
        dt, limited = solver.choose_dt(state, self.dt_user)
        if state.t + dt > self.t_end * (1 + 1e-12):  # the last step ends at t_end
            dt, limited = self.t_end - state.t, DT_END
        times = self.trace_times
        trace = bool(times) and state.t + 0.5 * dt >= times[0]
        nthreads = self.tuner.next() if self.tuner is not None else numba.get_num_threads()
        tw = time.perf_counter()
        try:
            info = solver.step(state, dt, trace=trace)
        except LpsphError as e:
            return f"step {state.step}, t = {state.t:.6g} s: {e}"
        step_seconds = time.perf_counter() - tw
        if self.tuner is not None:
            self.tuner.record(step_seconds, info.iterations)
        if trace:
            if info.convergence is not None:  # explicit solvers (wcsph) have no iterations
                self.convergence.append((state.step, state.t, info.convergence))
            while times and state.t + 0.5 * dt >= times[0]:
                times.pop(0)
        state.t += dt
        state.step += 1
        series["time"].append(state.t)
        series["dt"].append(dt)
        series["iterations"].append(info.iterations)
        series["density_error_mean"].append(info.density_error_mean)
        series["density_error_max"].append(info.density_error_max)
        # state.rho: the density of the step's final positions (every solver), fluid only
        abs_mean, abs_max = sph.abs_error_norms(state.rho, run.fluid.rho0)
        series["density_error_abs_mean"].append(abs_mean)
        series["density_error_abs_max"].append(abs_max)
        series["wall_time"].append(step_seconds)
        series["threads"].append(nthreads)
        series["hit_max_iterations"].append(int(info.hit_cap))
        series["dt_limited"].append(int(limited))
        series["stalled"].append(int(info.stalled))
        series["iterations_divergence"].append(info.iterations_divergence)
        if info.hit_cap:  # a step that ended without meeting eta: at the cap, or stalled
            self.cap_streak += 1
        elif info.stalled:
            self.stall_streak += 1
        else:
            self.cap_streak = self.stall_streak = 0
        # a non-finite position is a blow-up, not a particle leaving the tank
        finite = not state.n or guards.all_finite(state.x)
        if state.n and finite:
            self._walls(state, scene, cfg)
        series["kinetic_energy"].append(sph.kinetic_energy(state.v, run.fluid.mass))
        if state.n and finite:
            self._remove_lost(state, scene, cfg)
        series["particles_lost"].append(self.lost_total)
        series["particles_lost_through_wall"].append(self.lost_through_wall)
        series["wall_penetrations"].append(self.penetrations)
        series["wall_clamps"].append(self.clamps)
        series["clamp_energy_removed"].append(self.clamp_energy)
        if self.probes is not None:
            self.probes.sample(state)
        if self.snaps is not None:
            self.snaps.maybe(state)
        why = self.divergence(info, limited) if finite else "non-finite position"
        if why is not None:
            return f"step {state.step - 1}, t = {state.t:.6g} s: {why}"
        return None

    def _walls(self, state, scene, cfg) -> None:
        """Count the wall penetrations and apply the clamp (guards.wall_penetrations)."""
        beyond = state.persistent.get("beyond_wall")
        if beyond is None or beyond.shape[0] != state.n:
            beyond = state.persistent["beyond_wall"] = np.zeros(state.n)
        k, c, e = guards.wall_penetrations(state.x, state.v, beyond, self.dom_lo, self.dom_hi,
                                           self.half_dx, self.clamp_depth, scene.dim,
                                           self.wall_top, self.clamp)
        self.penetrations += k
        if c:
            self.clamps += c
            self.clamp_energy += self.run.fluid.mass * e
            # the clamp moved particles: the density the solver left is not theirs any more
            # (with Verlet lists kept the next step would reuse it)
            state.density_current = False

    def _remove_lost(self, state, scene, cfg) -> None:
        """Remove the fluid particles farther than domain_margin outside the domain."""
        m = cfg.get("domain_margin")
        if self.keep_buf.shape[0] != state.n:
            self.keep_buf = np.empty(state.n, dtype=np.bool_)
        if guards.inside_domain(state.x, self.dom_lo - m, self.dom_hi + m, scene.dim,
                                self.keep_buf) < state.n:
            beyond = state.persistent["beyond_wall"]
            self.lost_through_wall += int(np.count_nonzero(beyond[~self.keep_buf] == 2.0))
            self.lost_total += state.remove(self.keep_buf)

    def divergence(self, info, limited: int) -> str | None:
        """Why the run has diverged after this step (docs/physics.md), or None."""
        state, cfg, scene = self.run.state, self.run.cfg, self.run.scene
        if not (math.isfinite(info.density_error_max) and math.isfinite(info.density_error_mean)):
            return "non-finite density"
        if state.n and not guards.all_finite(state.v):
            return "non-finite velocity"
        if info.density_error_max > cfg.get("max_density_error"):
            return (f"density error {info.density_error_max:.3g} above max_density_error "
                    f"{cfg.get('max_density_error'):g}")
        n_fluid = max(scene.n_fluid, 1)
        # every route counts (over a wall's top too), unless the scene declares its domain
        # open: then only the particles that got out through a wall or the floor
        open_domain = bool(scene.n_boundary and getattr(scene, "open_domain", False))
        lost = self.lost_through_wall if open_domain else scene.n_fluid - state.n
        if lost / n_fluid > cfg.get("max_lost_fraction"):
            where = ("through the walls" if open_domain or lost == self.lost_through_wall
                     else "the domain")
            return (f"{lost} fluid particles ({100 * lost / n_fluid:.2g} %) left {where}, "
                    f"above max_lost_fraction {cfg.get('max_lost_fraction'):g}")
        if self.clamps / n_fluid > cfg.get("max_clamp_fraction"):
            return (f"{self.clamps} wall clamp event{'s' if self.clamps != 1 else ''} "
                    f"({100 * self.clamps / n_fluid:.2g} % of the fluid particles; particles "
                    f"that would have left through the walls), above max_clamp_fraction "
                    f"{cfg.get('max_clamp_fraction'):g}")
        if self.cap_streak >= cfg.get("cap_streak"):
            return f"max_iterations hit in {self.cap_streak} consecutive steps"
        if self.stall_streak >= cfg.get("stall_streak"):
            return f"the pressure iteration stalled in {self.stall_streak} consecutive steps"
        frac = cfg.get("min_dt_fraction")
        dt_first = self.series["dt"][0]
        if limited not in (DT_MAX, DT_END) and info.dt < frac * dt_first:
            return (f"time step {info.dt:.3g} s below min_dt_fraction {frac:g} of the first step "
                    f"({dt_first:.3g} s): the step is collapsing")
        return None


@dataclass(frozen=True)
class Outputs:
    """What a run writes (docs/output.md): its time series at ``path`` (None: nothing is
    written), with particle snapshots every ``snapshot_every`` [s of simulated time] and a
    checkpoint every ``checkpoint_every`` [s]; ``resume`` continues from that checkpoint
    (it replaces ``path``); ``attrs``: further NetCDF attributes (a sweep's run id, label)."""

    path: Path | str | None = None
    overwrite: bool = False
    snapshot_every: float | None = None
    checkpoint_every: float | None = None
    resume: bool = False
    attrs: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.path is not None:
            object.__setattr__(self, "path", Path(self.path))


@dataclass(frozen=True)
class Stop:
    """Interrupt a run early (status interrupted): after ``steps`` steps (a test hook), or at
    the first step that ends at or past ``time`` [s of simulated time], saving a checkpoint
    there when the run checkpoints (a measured segment of a long run, benchmarks/paper_cost.py;
    a later sweep or --resume continues it)."""

    steps: int | None = None
    time: float | None = None


def choose_threads(threads: int | str | None) -> tuple[int, ThreadTuner | None]:
    """An integer fixes numba's thread count; "auto" or None measures and chooses it step by
    step, up to NUMBA_NUM_THREADS (lpsph.run.threads). Returns (threads, tuner or None)."""
    if threads is None or threads == "auto":
        nthreads = set_threads(numba.config.NUMBA_NUM_THREADS)
        return nthreads, (ThreadTuner(nthreads) if nthreads > 1 else None)
    return set_threads(int(threads)), None


# the tiny scene and resolution a warm-up runs on, per dimension (warm_kernels)
WARM_SCENES = {2: ("hydrostatic_2d", "0.25"), 3: ("hydrostatic_3d", "0.3")}
# run parameters a warm-up does not take from the run (its own resolution and end; the
# probes name positions of the run's scene)
WARM_DROP = ("resolution", "t_end", "probe_pressure", "probe_height")
WARM_SCENE_PARAMS = ("h_over_dx", "boundary")  # scene parameters it does take
# steps a warm-up takes: the second reaches what the first does not (a Verlet skin's
# displacement check on kept lists, the warm starts from a stored pressure)
WARM_STEPS = 2


def warm_kernels(cfg: RunConfig) -> float:
    """Compile, or load from numba's cache, the kernels a run of cfg calls, before the run
    is timed: WARM_STEPS steps of the same solver with the same options on a tiny scene of
    the same dimension (WARM_SCENES, with the run's h_over_dx and boundary model), then one
    sample of every kind of observer (``probes.warm_observers``: the dam-break front, the
    pressure and height probes, which the tiny scene has none of). Returns its wall time
    [s]. The warm-up's own result is discarded: if it fails (an option the tiny scene
    refuses, a step that diverges), the kernels it reached are compiled all the same, and the
    run itself reports whatever is wrong with its config. Kernels the run reaches only later
    (a path the tiny scene does not take) still compile inside the run, where
    compile_seconds counts them."""
    from lpsph.inputs.config import resolve

    t0 = time.perf_counter()
    tiny, res = WARM_SCENES[SCENES[cfg.scene].dim]
    over = {k: v for k, v in cfg.params.items() if v is not None and k not in WARM_DROP}
    over.update({k: cfg.scene_params[k] for k in WARM_SCENE_PARAMS
                 if k in cfg.scene_params and k in SCENES[tiny].params})
    over["resolution"] = res
    try:
        run = setup(resolve(tiny, over, where="warm-up"))
        loop = StepLoop(run, t_end=math.inf)
        for _ in range(WARM_STEPS):
            loop.advance()
        warm_observers(run.state, run.scene, run.fluid)
    except Exception:  # noqa: BLE001 -- discarded by design (docstring); the run repeats it
        pass
    return time.perf_counter() - t0


def simulate(cfg: RunConfig, out: Outputs | Path | str | None = None, *,
             threads: int | str | None = None, progress: bool | None = False,
             convergence_at=(), log=None, stop: Stop | None = None,
             warm: bool = False) -> RunResult:
    """Run one simulation to cfg t_end and write its outputs (``out``: an Outputs, or the
    path of the time series alone).

    The run ends complete, diverged or interrupted (``stop``, SIGINT, SIGTERM); its files are
    written only once all of them can be (lpsph.run.outputs). convergence_at [s]: record the
    error after every iteration of the steps at these times. threads: see choose_threads.
    progress: a progress bar on stderr (None: when it is a terminal). warm: compile or load the
    run's kernels first, outside its wall time (``warm_kernels``; the run file's
    ``warmup_seconds``), as a sweep does. A write that fails raises WriteError, with no
    temporary file left and the last checkpoint kept.
    """
    outs = out if isinstance(out, Outputs) else Outputs(out)
    files = RunFiles(outs, cfg, convergence_at)  # refuses unwritable outputs before any work
    nthreads, tuner = choose_threads(threads)
    warmup = warm_kernels(cfg) if warm else 0.0
    run = setup(cfg)
    probes = ObserverSeries(make_observers(cfg, run.scene, run.fluid))  # probes.py
    loop = StepLoop(run, probes=probes, tuner=tuner, trace_times=convergence_at)
    with files.writing(loop):  # a failed write: temporary files removed, checkpoint kept
        files.start(loop)  # resume: the checkpointed loop; snapshots: the first frame
        status, reason = loop.run_to_end(files.after_step, stop, Progress(loop.t_end, progress))
        attrs = {**run_attrs(loop, status, reason, nthreads, tuner), **outs.attrs,
                 **files.attrs(), "warmup_seconds": warmup}
        attrs.update(probes.attrs())
        loop.series["_extra"] = probes.series(len(loop.series["time"]))
        ds = build_dataset(loop.series, attrs, run.scene.dim, loop.convergence)
        files.finish(loop, ds, attrs, status)
    if log is not None:
        log(f"{status}: {run.state.step} steps, t = {run.state.t:.4g} s, "
            f"{attrs['wall_seconds']:.1f} s wall" + (f" ({reason})" if reason else ""))
    return RunResult(status, reason, run.state.step, run.state.t, attrs["wall_seconds"],
                     outs.path, ds, attrs, run.state, run.solver)


def run_attrs(loop: StepLoop, status: str, reason: str, nthreads: int, tuner) -> dict:
    """The NetCDF attributes of a run (docs/output.md) after its loop has ended."""
    run, series = loop.run, loop.series
    cfg, scene, fluid, solver, state = run.cfg, run.scene, run.fluid, run.solver, run.state
    attrs = {
        "title": f"lpsph {cfg.get('solver')} run of {cfg.scene}",
        "scene": cfg.scene, "solver": cfg.get("solver"), "lmax": cfg.get("lmax"),
        "eta": cfg.get("eta"), "dim": scene.dim, "n_fluid": scene.n_fluid,
        "n_boundary": scene.n_boundary, "dx": scene.dx, "h": scene.h,
        "h_over_dx": scene.h / scene.dx, "rho0": fluid.rho0, "mass": fluid.mass,
        "scene_height": scene.height, "t_end": loop.t_end,
        "dt_requested": loop.dt_user, "resolution": cfg.get("resolution"),
        "error_norm": cfg.get("error_norm"), "green": cfg.get("green"),
        "status": status, "status_reason": reason,
        "spec": json.dumps(cfg.to_dict(), sort_keys=True),
        "lpsph_version": __version__, "numba_version": numba.__version__,
        "threads": nthreads, "threads_mode": "fixed" if tuner is None else "auto",
        "steps": state.step, "t_final": state.t,
        "wall_seconds": loop.elapsed(),
        "compile_seconds": loop.compile_seconds(),
        "boundary_model": (f"{scene.boundary_model}: "
                           + ("one layer, Akinci 2012 volumes V_b = 1/sum W"
                              if scene.boundary_model == "akinci"
                              else "layers filling the kernel support, V_b = dx^d")
                           + "; wall pressure: see wall_pressure; free-slip"),
        "kernel": "cubic spline (Monaghan 1992), support 2h",
        "passes": ",".join(sorted(solver.passes)) or "none",
        "neighbor_rebuilds": int(state.rebuilds), "neighbor_reuses": int(state.reuses),
        "phase_seconds": json.dumps(solver.timer.seconds, sort_keys=True),
        "Conventions": "CF-1.8",
        **provenance(),
    }
    attrs.update({f"scene_{k}": v for k, v in scene.attrs.items()})
    attrs.update(scene.attrs)
    attrs.update(solver.attrs())
    attrs.update({
        "particles_lost": loop.lost_total,
        "particles_lost_through_wall": loop.lost_through_wall,
        "wall_penetrations": loop.penetrations,
        "wall_clamps": loop.clamps,
        "clamp_energy_removed": loop.clamp_energy,
        "wall_collision": cfg.get("wall_collision"),
        "wall_clamp_depth_m": loop.clamp_depth,
        "wall_top_m": loop.wall_top,
        "steps_stalled": int(sum(series["stalled"])),
        "steps_at_max_iterations": int(sum(series["hit_max_iterations"])),
    })
    return attrs
