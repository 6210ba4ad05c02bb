"""The time loop of one run: the run set up (scene, fluid constants, solver, state), then
``StepLoop``, which steps it and counts across steps. Shared by ``lpsph.run.simulate``,
``lpsph bench`` and the warm-up.

A run ends complete, diverged (``status_reason`` names the step, time and check,
lpsph.run.checks) or interrupted (SIGINT/SIGTERM, or a ``Stop``). The loop never branches on
the solver's name.
"""

from __future__ import annotations

import math
import signal
import time
from contextlib import contextmanager
from dataclasses import dataclass

import numba
import numpy as np

from lpsph import LpsphError
from lpsph.core import sph
from lpsph.core.state import State, make_fluid
from lpsph.inputs.config import RunConfig
from lpsph.inputs.params import parse_points
from lpsph.inputs.scenes import SCENES
from lpsph.run import checks, guards
from lpsph.run.progress import Progress
from lpsph.run.threads import ThreadTuner
from lpsph.solvers import make_solver
from lpsph.solvers.base import DT_END


class Interrupted(Exception):
    pass


@contextmanager
def sigterm_raises(exc: type[BaseException]):
    """While inside, SIGTERM raises ``exc`` ("signal 15") in the main thread, as SIGINT
    raises KeyboardInterrupt; the old handler is put back after. Where a Python handler is
    in place already (lpsph.run.outputs.SignalGuard around a run) or outside the main thread,
    nothing changes. The time loop raises Interrupted (the run is written as interrupted); a
    sweep's parent raises KeyboardInterrupt (lpsph.sweep.executors)."""

    def on_term(signum, frame):
        raise exc(f"signal {signum}")

    if callable(signal.getsignal(signal.SIGTERM)):  # a handler of our own already decides
        yield  # (a run's SignalGuard, which holds SIGTERM, like SIGINT, to the step's end)
        return
    try:
        old = signal.signal(signal.SIGTERM, on_term)
    except ValueError:  # not in the main thread
        old = None
    try:
        yield
    finally:
        if old is not None:
            signal.signal(signal.SIGTERM, old)


@dataclass(frozen=True)
class Stop:
    """Interrupt a run early (status interrupted): after ``steps`` steps (a test hook), or at
    the first step that ends at or past ``time`` [s of simulated time], saving a checkpoint
    there when the run checkpoints (a measured segment of a long run, benchmarks/paper_cost.py;
    a later sweep or --resume continues it)."""

    steps: int | None = None
    time: float | None = None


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
    bf = parse_points(cfg.get("body_force"), scene.dim, "body_force")
    fluid = make_fluid(scene, cfg.get("rho0"), cfg.get("gravity"), bf[0] if bf else None)
    solver = make_solver(cfg, fluid, scene)
    state = State(scene, fluid)
    solver.initialize(state)
    return Run(cfg, scene, fluid, solver, state)


SERIES = ("time", "dt", "iterations", "density_error_mean", "density_error_max",
          "density_error_abs_mean", "density_error_abs_max", "kinetic_energy", "wall_time",
          "hit_max_iterations", "dt_limited", "stalled", "particles_lost",
          "particles_lost_through_wall", "wall_penetrations", "wall_clamps",
          "clamp_energy_removed", "threads", "iterations_divergence")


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
    ends at t_end), takes the solver's step (and the particle shift after it, ``shifting``),
    advances time, appends one value to each of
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
        self.clamp_depth = guards.clamp_depth(scene) if scene.n_boundary else 0.0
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
        try:
            with sigterm_raises(Interrupted), self._compiling():
                while not self.done:
                    why = self.advance()
                    if why is not None:
                        status, reason = "diverged", why
                        break
                    self._after(after_step, stop)
                    if bar is not None:
                        bar.update(state.t, state.step)
        except (KeyboardInterrupt, Interrupted) as e:
            status = "interrupted"
            reason = f"step {state.step}, t = {state.t:.6g} s: {type(e).__name__} {e}".strip()
        if bar is not None:
            bar.update(state.t, state.step, final=True)
        return status, reason

    @contextmanager
    def _compiling(self):
        """Count numba's compile time (CompileTimer) while the loop steps."""
        self._compile.start()
        try:
            yield
        finally:
            self._compile.stop()

    def _after(self, after_step, stop: Stop) -> None:
        """After a step that did not diverge: ``after_step``, then the ``stop`` test (raises
        Interrupted; at ``stop.time`` after a last ``after_step(loop, now=True)``)."""
        state = self.run.state
        if after_step is not None:
            after_step(self)
        if stop.steps is not None and state.step >= stop.steps:
            raise Interrupted(f"stop_after_steps {stop.steps}")
        if stop.time is not None and state.t >= stop.time * (1 - 1e-12) and not self.done:
            if after_step is not None:
                after_step(self, now=True)
            raise Interrupted(f"stop_at_time {stop.time:g} s")

    def advance(self) -> str | None:
        """One step (class docstring); the divergence reason, or None."""
        state = self.run.state
        dt, limited = self._choose_dt()
        try:
            info, step_seconds, nthreads = self._solve(dt)
        except LpsphError as e:
            return f"step {state.step}, t = {state.t:.6g} s: {e}"
        state.t += dt
        state.step += 1
        self._record(info, dt, limited, step_seconds, nthreads)
        finite = self._after_positions()
        why = checks.divergence(self, info, limited) if finite else "non-finite position"
        if why is not None:
            return f"step {state.step - 1}, t = {state.t:.6g} s: {why}"
        return None

    def _choose_dt(self) -> tuple[float, int]:
        """The solver's step and its limit code, cut so that the last step ends at t_end."""
        state = self.run.state
        dt, limited = self.run.solver.choose_dt(state, self.dt_user)
        if state.t + dt > self.t_end * (1 + 1e-12):  # the last step ends at t_end
            dt, limited = self.t_end - state.t, DT_END
        return dt, limited

    def _solve(self, dt: float):
        """The solver's step over dt, with the iteration trace of a convergence_at step;
        returns (StepInfo, its wall time [s], its thread count)."""
        state, times = self.run.state, self.trace_times
        trace = bool(times) and state.t + 0.5 * dt >= times[0]
        nthreads = self.tuner.next() if self.tuner is not None else numba.get_num_threads()
        tw = time.perf_counter()
        info = self.run.solver.step(state, dt, trace=trace)
        if self.run.solver.shifter is not None:  # particle shifting (``shifting``; off: none)
            self.run.solver.shift(state, dt)
        step_seconds = time.perf_counter() - tw
        if self.tuner is not None:
            self.tuner.record(step_seconds, info.iterations)
        if trace:
            if info.convergence is not None:  # explicit solvers (wcsph) have no iterations
                self.convergence.append((state.step, state.t, info.convergence))
            while times and state.t + 0.5 * dt >= times[0]:
                times.pop(0)
        return info, step_seconds, nthreads

    def _record(self, info, dt: float, limited: int, step_seconds: float, nthreads: int) -> None:
        """Append the step's values to the series and update the capped and stalled streaks."""
        series, state = self.series, self.run.state
        series["time"].append(state.t)
        series["dt"].append(dt)
        series["iterations"].append(info.iterations)
        series["density_error_mean"].append(info.density_error_mean)
        series["density_error_max"].append(info.density_error_max)
        # state.rho: the density of the step's final positions (every solver), fluid only
        abs_mean, abs_max = sph.abs_error_norms(state.rho, self.run.fluid.rho0)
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

    def _after_positions(self) -> bool:
        """The walls' count and clamp, the kinetic energy, the lost particles removed, the
        counts appended, the probes and snapshots sampled; returns whether every position is
        finite (a non-finite one is a blow-up, not a particle leaving the tank)."""
        run, series = self.run, self.series
        state, scene, cfg = run.state, run.scene, run.cfg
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
        return finite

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
