"""The time loop: scene -> particles -> solver.step() loop -> recorder.

A run ends in one of three states, recorded in the NetCDF attribute ``status``:
complete, diverged (with ``status_reason`` naming the step, time and check) or
interrupted (SIGINT/SIGTERM). The loop never branches on the solver's name.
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
from lpsph.inputs.scenes import SCENES
from lpsph.run import checkpoint
from lpsph.run.probes import ObserverSeries, make_observers
from lpsph.run.recorder import build_dataset, check_writable, write_atomic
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


def _divergence(state: State, info, cfg: RunConfig, scene, cap_streak: int,
                dt_first: float, limited: int, lost_through_wall: int) -> str | None:
    if not (math.isfinite(info.density_error_max) and math.isfinite(info.density_error_mean)):
        return "non-finite density"
    if state.n and not sph.all_finite(state.v):
        return "non-finite velocity"
    if info.density_error_max > cfg.get("max_density_error"):
        return (f"density error {info.density_error_max:.3g} above max_density_error "
                f"{cfg.get('max_density_error'):g}")
    lost = lost_through_wall if scene.n_boundary else scene.n_fluid - state.n
    lost_frac = lost / max(scene.n_fluid, 1)
    if lost_frac > cfg.get("max_lost_fraction"):
        where = "through the walls" if scene.n_boundary else "the domain"
        return (f"{lost} fluid particles ({100 * lost_frac:.2g} %) left {where}, above "
                f"max_lost_fraction {cfg.get('max_lost_fraction'):g}")
    if cap_streak >= cfg.get("cap_streak"):
        return f"max_iterations hit in {cap_streak} consecutive steps"
    frac = cfg.get("min_dt_fraction")
    if limited not in (DT_MAX, DT_END) and info.dt < frac * dt_first:
        return (f"time step {info.dt:.3g} s below min_dt_fraction {frac:g} of the first step "
                f"({dt_first:.3g} s): the step is collapsing")
    return None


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
          "particles_lost_through_wall", "wall_penetrations", "threads", "iterations_divergence")


class StepLoop:
    """The work of one time step, shared by ``simulate`` and ``lpsph bench``.

    ``advance`` chooses dt (the solver's rule, cut so that the last step ends at t_end), takes
    the solver's step, advances time, appends one value to each of ``series`` (SERIES), removes
    particles that left the domain, counts wall penetrations, samples probes and snapshots, and
    runs the divergence checks. It returns the divergence reason, or None.
    """

    def __init__(self, run: Run, t_end: float | None = None, probes=None, snaps=None,
                 tuner: ThreadTuner | None = None):
        self.run = run
        self.tuner = tuner  # chooses the thread count of each step (--threads auto)
        cfg, scene = run.cfg, run.scene
        self.t_end = cfg.get("t_end") if t_end is None else t_end
        self.dt_user = cfg.get("dt")
        self.series = {k: [] for k in SERIES}
        self.convergence = []  # (step, t, trace) of the steps asked for by trace_times
        self.trace_times: list[float] = []
        self.cap_streak = 0
        self.lost_total = 0
        self.lost_through_wall = 0  # of lost_total: those that got out below the walls' top
        # fluid particles found past the first layer of wall particles (dx/2 beyond a wall
        # face) below the walls' top: they have passed between wall particles (with
        # wall_collision = clamp each of them was put back on the face)
        self.penetrations = 0
        # wall_collision = clamp: those are put back on the wall face (sph.wall_penetrations)
        self.clamp = int(cfg.get("wall_collision") == "clamp" and scene.n_boundary > 0)
        self.half_dx = 0.5 * scene.dx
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

    @property
    def done(self) -> bool:
        state = self.run.state
        return not (state.t < self.t_end * (1 - 1e-12) and state.n)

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
        series["kinetic_energy"].append(sph.kinetic_energy(state.v, run.fluid.mass))
        series["wall_time"].append(step_seconds)
        series["threads"].append(nthreads)
        series["hit_max_iterations"].append(int(info.hit_cap))
        series["dt_limited"].append(int(limited))
        series["stalled"].append(int(info.stalled))
        series["iterations_divergence"].append(info.iterations_divergence)
        self.cap_streak = self.cap_streak + 1 if info.hit_cap else 0
        # a non-finite position is a blow-up, not a particle leaving the tank
        finite = not state.n or sph.all_finite(state.x)
        if state.n and finite:
            d = scene.dim
            m = cfg.get("domain_margin")
            if self.keep_buf.shape[0] != state.n:
                self.keep_buf = np.empty(state.n, dtype=np.bool_)
            beyond = state.persistent.get("beyond_wall")
            if beyond is None or beyond.shape[0] != state.n:
                beyond = state.persistent["beyond_wall"] = np.zeros(state.n)
            self.penetrations += sph.wall_penetrations(
                state.x, state.v, beyond, self.dom_lo, self.dom_hi, self.half_dx, d,
                self.wall_top, self.clamp)
            if sph.inside_domain(state.x, self.dom_lo - m, self.dom_hi + m, d,
                                 self.keep_buf) < state.n:
                self.lost_through_wall += int(np.count_nonzero(beyond[~self.keep_buf] == 2.0))
                self.lost_total += state.remove(self.keep_buf)
        series["particles_lost"].append(self.lost_total)
        series["particles_lost_through_wall"].append(self.lost_through_wall)
        series["wall_penetrations"].append(self.penetrations)
        if self.probes is not None:
            self.probes.sample(state)
        if self.snaps is not None:
            self.snaps.maybe(state)
        why = _divergence(state, info, cfg, scene, self.cap_streak, series["dt"][0], limited,
                          self.lost_through_wall) if finite else "non-finite position"
        if why is not None:
            return f"step {state.step - 1}, t = {state.t:.6g} s: {why}"
        return None


def simulate(cfg: RunConfig, out: Path | str | None = None, *, threads: int | str | None = None,
             progress: bool | None = False, convergence_at=(), overwrite: bool = False,
             extra_attrs: dict | None = None, log=None,
             snapshot_every: float | None = None, checkpoint_every: float | None = None,
             resume: bool = False, stop_after_steps: int | None = None,
             stop_at_time: float | None = None) -> RunResult:
    """Run one simulation to cfg t_end and write its time series to ``out`` (NetCDF).

    checkpoint_every [s of simulated time]: save the full state to <out stem>.checkpoint.npz
    (lpsph.run.checkpoint); resume: continue from that checkpoint (it replaces ``out``);
    stop_after_steps: a test hook, interrupt the run after this many steps.
    stop_at_time [s]: interrupt the run at the first step that ends at or past this simulated
    time, saving a checkpoint there when checkpoint_every is set (a measured segment of a long
    run, benchmarks/paper_cost.py; a later sweep or --resume continues it).
    threads: an integer fixes numba's thread count; "auto" or None measures and chooses it
    step by step, up to numba's NUMBA_NUM_THREADS (lpsph.run.threads).
    """
    out = Path(out) if out is not None else None
    ck = checkpoint.open_checkpoint(out, cfg, checkpoint_every, convergence_at, resume, overwrite,
                                    snapshot_every)
    if out is not None:
        check_writable(out, overwrite or resume)
    tuner = None
    if threads is None or threads == "auto":
        nthreads = set_threads(numba.config.NUMBA_NUM_THREADS)
        tuner = ThreadTuner(nthreads) if nthreads > 1 else None
    else:
        nthreads = set_threads(int(threads))
    run = setup(cfg)
    scene, fluid, solver, state = run.scene, run.fluid, run.solver, run.state
    snaps = None
    from lpsph.run import snapshots
    if snapshot_every is not None and not resume:  # particle snapshots to <out stem>.snapshots.nc
        snaps = snapshots.start(out, overwrite, snapshot_every, scene, state, cfg.get("solver"))
    probes = ObserverSeries(make_observers(cfg, scene, fluid))  # probes.py: pressure, height, front
    loop = StepLoop(run, probes=probes, snaps=snaps, tuner=tuner)
    loop.trace_times = sorted(float(t) for t in convergence_at)
    series = loop.series
    t_end, dt_user = loop.t_end, loop.dt_user
    status, reason = "complete", ""
    wall_before = 0.0
    if resume:
        loop.cap_streak, loop.lost_total, loop.trace_times, wall_before = ck.restore(
            state, solver, series, loop.convergence)
        loop.penetrations = series["wall_penetrations"][-1] if series["wall_penetrations"] else 0
        through = series["particles_lost_through_wall"]
        loop.lost_through_wall = through[-1] if through else 0
        if snapshot_every is not None:  # the frames up to the checkpoint are kept
            snaps = loop.snaps = snapshots.reopen(out, snapshot_every, scene, state,
                                                  cfg.get("solver"), state.t)
    bar = Progress(t_end, progress)
    t_wall0 = time.perf_counter()

    def on_term(signum, frame):
        raise Interrupted(f"signal {signum}")

    old = None
    try:
        old = signal.signal(signal.SIGTERM, on_term)
    except ValueError:  # not in the main thread
        old = None
    try:
        while not loop.done:
            why = loop.advance()
            if why is not None:
                status, reason = "diverged", why
                break
            if ck is not None:
                ck.maybe(state, solver, series, loop.convergence, loop.cap_streak,
                         loop.lost_total, loop.trace_times,
                         time.perf_counter() - t_wall0 + wall_before)
            if stop_after_steps is not None and state.step >= stop_after_steps:
                raise Interrupted(f"stop_after_steps {stop_after_steps}")
            if stop_at_time is not None and state.t >= stop_at_time * (1 - 1e-12) \
                    and not loop.done:
                if ck is not None:
                    ck.save(state, solver, series, loop.convergence, loop.cap_streak,
                            loop.lost_total, loop.trace_times,
                            time.perf_counter() - t_wall0 + wall_before)
                raise Interrupted(f"stop_at_time {stop_at_time:g} s")
            bar.update(state.t, state.step)
    except (KeyboardInterrupt, Interrupted) as e:
        status = "interrupted"
        reason = f"step {state.step}, t = {state.t:.6g} s: {type(e).__name__} {e}".strip()
    finally:
        if old is not None:
            signal.signal(signal.SIGTERM, old)
    bar.update(state.t, state.step, final=True)
    wall = time.perf_counter() - t_wall0 + wall_before

    attrs = {
        "title": f"lpsph {cfg.get('solver')} run of {cfg.scene}",
        "scene": cfg.scene, "solver": cfg.get("solver"), "lmax": cfg.get("lmax"),
        "eta": cfg.get("eta"), "dim": scene.dim, "n_fluid": scene.n_fluid,
        "n_boundary": scene.n_boundary, "dx": scene.dx, "h": scene.h,
        "h_over_dx": scene.h / scene.dx, "rho0": fluid.rho0, "mass": fluid.mass,
        "scene_height": scene.height, "t_end": t_end,
        "dt_requested": dt_user, "resolution": cfg.get("resolution"),
        "error_norm": cfg.get("error_norm"), "green": cfg.get("green"),
        "status": status, "status_reason": reason,
        "spec": json.dumps(cfg.to_dict(), sort_keys=True),
        "lpsph_version": __version__, "numba_version": numba.__version__,
        "threads": nthreads, "threads_mode": "fixed" if tuner is None else "auto",
        "steps": state.step, "t_final": state.t,
        "wall_seconds": wall,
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
    }
    attrs.update({f"scene_{k}": v for k, v in scene.attrs.items()})
    attrs.update(scene.attrs)
    attrs.update(solver.attrs())
    if extra_attrs:
        attrs.update(extra_attrs)
    attrs["particles_lost"] = loop.lost_total
    attrs["particles_lost_through_wall"] = loop.lost_through_wall
    attrs["wall_penetrations"] = loop.penetrations
    attrs["wall_collision"] = "clamp" if loop.clamp else cfg.get("wall_collision")
    attrs["wall_top_m"] = loop.wall_top
    attrs.update(probes.attrs())
    series["_extra"] = probes.series(len(series["time"]))
    if snaps is not None:
        attrs["snapshot_file"] = snaps.path.name
        attrs["snapshot_every"] = snapshot_every
    ds = build_dataset(series, attrs, scene.dim, loop.convergence)
    if out is not None:
        write_atomic(ds, out)
    if snaps is not None:
        snaps.close(state, attrs)
    if ck is not None:
        ck.finish(status)
    if log is not None:
        log(f"{status}: {state.step} steps, t = {state.t:.4g} s, {wall:.1f} s wall"
            + (f" ({reason})" if reason else ""))
    return RunResult(status, reason, state.step, state.t, wall, out, ds, attrs, state, solver)
