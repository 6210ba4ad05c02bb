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
from lpsph.run import checkpoint
from lpsph.run.params import RunConfig
from lpsph.run.probes import ObserverSeries, make_observers
from lpsph.run.recorder import build_dataset, check_writable, write_atomic
from lpsph.run.scenes import SCENES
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
    """A one-line progress bar with ETA on stderr, only when stderr is a terminal."""

    def __init__(self, t_end: float, enabled: bool | None):
        self.t_end = t_end
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self.t0 = time.perf_counter()
        self.last = 0.0

    def update(self, t: float, step: int, final: bool = False) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if not final and now - self.last < 0.25:
            return
        self.last = now
        frac = min(max(t / self.t_end, 0.0), 1.0)
        el = now - self.t0
        eta = el * (1 - frac) / frac if frac > 0 else float("nan")
        bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
        sys.stderr.write(f"\r[{bar}] {100 * frac:5.1f}% t={t:.4f}/{self.t_end:g} s "
                         f"step {step} elapsed {el:.0f} s ETA {eta:.0f} s ")
        if final:
            sys.stderr.write("\n")
        sys.stderr.flush()


def _divergence(state: State, info, cfg: RunConfig, scene, cap_streak: int,
                dt_first: float, limited: int) -> str | None:
    if not (math.isfinite(info.density_error_max) and math.isfinite(info.density_error_mean)):
        return "non-finite density"
    if state.n and not sph.all_finite(state.v):
        return "non-finite velocity"
    if info.density_error_max > cfg.get("max_density_error"):
        return (f"density error {info.density_error_max:.3g} above max_density_error "
                f"{cfg.get('max_density_error'):g}")
    lost_frac = 1.0 - state.n / max(scene.n_fluid, 1)
    if lost_frac > cfg.get("max_lost_fraction"):
        return (f"{scene.n_fluid - state.n} fluid particles ({100 * lost_frac:.2g} %) left the "
                f"domain, above max_lost_fraction {cfg.get('max_lost_fraction'):g}")
    if cap_streak >= cfg.get("cap_streak"):
        return f"max_iterations hit in {cap_streak} consecutive steps"
    frac = cfg.get("min_dt_fraction")
    if limited not in (DT_MAX, DT_END) and info.dt < frac * dt_first:
        return (f"time step {info.dt:.3g} s below min_dt_fraction {frac:g} of the first step "
                f"({dt_first:.3g} s): the step is collapsing")
    return None


def simulate(cfg: RunConfig, out: Path | str | None = None, *, threads: int | None = None,
             progress: bool | None = False, convergence_at=(), overwrite: bool = False,
             extra_attrs: dict | None = None, log=None,
             snapshot_every: float | None = None, checkpoint_every: float | None = None,
             resume: bool = False, stop_after_steps: int | None = None) -> RunResult:
    """Run one simulation to cfg t_end and write its time series to ``out`` (NetCDF).

    checkpoint_every [s of simulated time]: save the full state to <out stem>.checkpoint.npz
    (lpsph.run.checkpoint); resume: continue from that checkpoint (it replaces ``out``);
    stop_after_steps: a test hook, interrupt the run after this many steps.
    """
    out = Path(out) if out is not None else None
    ck = checkpoint.open_checkpoint(out, cfg, checkpoint_every, convergence_at, resume, overwrite,
                                    snapshot_every)
    if out is not None:
        check_writable(out, overwrite or resume)
    nthreads = set_threads(threads)
    sdef = SCENES[cfg.scene]
    scene = sdef.make(cfg.get("resolution"), **cfg.scene_params)
    fluid = make_fluid(scene, cfg.get("rho0"), cfg.get("gravity"))
    solver = make_solver(cfg, fluid, scene)
    state = State(scene, fluid)
    solver.initialize(state)
    snaps = None
    if snapshot_every is not None:  # particle snapshots to <out stem>.snapshots.nc
        from lpsph.run import snapshots
        snaps = snapshots.start(out, overwrite, snapshot_every, scene, state, cfg.get("solver"))

    t_end = cfg.get("t_end")
    dt_user = cfg.get("dt")
    trace_times = sorted(float(t) for t in convergence_at)
    series = {k: [] for k in ("time", "dt", "iterations", "density_error_mean",
                              "density_error_max", "kinetic_energy", "wall_time",
                              "hit_max_iterations", "dt_limited", "stalled",
                              "iterations_divergence")}
    convergence = []
    status, reason = "complete", ""
    cap_streak = 0
    lost_total = 0
    # fluid particles found past the first layer of wall particles (dx/2 beyond a wall face)
    # below the walls' top: they have passed between wall particles
    penetrations = 0
    half_dx = 0.5 * scene.dx
    wall_top = float(scene.x_boundary[:, 1].max()) if scene.n_boundary else -math.inf
    series["particles_lost"] = []
    series["wall_penetrations"] = []
    keep_buf = np.empty(0, dtype=np.bool_)
    dom_lo = np.zeros(3)
    dom_hi = np.zeros(3)
    dom_lo[: scene.dim] = scene.domain_lo
    dom_hi[: scene.dim] = scene.domain_hi
    probes = ObserverSeries(make_observers(cfg, scene, fluid))  # probes.py: pressure, height, front
    for name, values in probes.values.items():  # the same lists: checkpointed and restored in place
        series[f"_probe/{name}"] = values
    wall_before = 0.0
    if resume:
        cap_streak, lost_total, trace_times, wall_before = ck.restore(state, solver, series,
                                                                      convergence)
        penetrations = series["wall_penetrations"][-1] if series["wall_penetrations"] else 0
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
        while state.t < t_end * (1 - 1e-12) and state.n:
            dt, limited = solver.choose_dt(state, dt_user)
            if state.t + dt > t_end * (1 + 1e-12):  # the last step ends at t_end
                dt, limited = t_end - state.t, DT_END
            trace = bool(trace_times) and state.t + 0.5 * dt >= trace_times[0]
            tw = time.perf_counter()
            try:
                info = solver.step(state, dt, trace=trace)
            except LpsphError as e:
                status, reason = "diverged", f"step {state.step}, t = {state.t:.6g} s: {e}"
                break
            if trace:
                if info.convergence is not None:  # explicit solvers (wcsph) have no iterations
                    convergence.append((state.step, state.t, info.convergence))
                while trace_times and state.t + 0.5 * dt >= trace_times[0]:
                    trace_times.pop(0)
            state.t += dt
            state.step += 1
            series["time"].append(state.t)
            series["dt"].append(dt)
            series["iterations"].append(info.iterations)
            series["density_error_mean"].append(info.density_error_mean)
            series["density_error_max"].append(info.density_error_max)
            series["kinetic_energy"].append(sph.kinetic_energy(state.v, fluid.mass))
            series["wall_time"].append(time.perf_counter() - tw)
            series["hit_max_iterations"].append(int(info.hit_cap))
            series["dt_limited"].append(int(limited))
            series["stalled"].append(int(info.stalled))
            series["iterations_divergence"].append(info.iterations_divergence)
            cap_streak = cap_streak + 1 if info.hit_cap else 0
            # a non-finite position is a blow-up, not a particle leaving the tank
            finite = not state.n or sph.all_finite(state.x)
            if state.n and finite:
                d = scene.dim
                m = cfg.get("domain_margin")
                if keep_buf.shape[0] != state.n:
                    keep_buf = np.empty(state.n, dtype=np.bool_)
                beyond = state.persistent.get("beyond_wall")
                if beyond is None or beyond.shape[0] != state.n:
                    beyond = state.persistent["beyond_wall"] = np.zeros(state.n)
                penetrations += sph.wall_penetrations(state.x, beyond, dom_lo - half_dx,
                                                      dom_hi + half_dx, d, wall_top)
                if sph.inside_domain(state.x, dom_lo - m, dom_hi + m, d, keep_buf) < state.n:
                    lost_total += state.remove(keep_buf)
            series["particles_lost"].append(lost_total)
            series["wall_penetrations"].append(penetrations)
            probes.sample(state)
            if snaps is not None:
                snaps.maybe(state)
            why = _divergence(state, info, cfg, scene, cap_streak, series["dt"][0],
                              limited) if finite else "non-finite position"
            if why is not None:
                status = "diverged"
                reason = f"step {state.step - 1}, t = {state.t:.6g} s: {why}"
                break
            if ck is not None:
                ck.maybe(state, solver, series, convergence, cap_streak, lost_total, trace_times,
                         time.perf_counter() - t_wall0 + wall_before)
            if stop_after_steps is not None and state.step >= stop_after_steps:
                raise Interrupted(f"stop_after_steps {stop_after_steps}")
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
        "threads": nthreads, "steps": state.step, "t_final": state.t,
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
    attrs["particles_lost"] = lost_total
    attrs["wall_penetrations"] = penetrations
    attrs["wall_top_m"] = wall_top
    attrs.update(probes.attrs())
    series["_extra"] = probes.series(len(series["time"]))
    if snaps is not None:
        attrs["snapshot_file"] = snaps.path.name
        attrs["snapshot_every"] = snapshot_every
    ds = build_dataset(series, attrs, scene.dim, convergence)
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
