"""One simulation, top to bottom: its outputs checked, threads chosen, kernels warmed up,
the run set up, the time loop (lpsph.run.loop) run to its end, and its files written
(lpsph.run.outputs, docs/output.md).

A run ends in one of three states, recorded in the NetCDF attribute ``status``:
complete, diverged (with ``status_reason`` naming the step, time and check) or
interrupted (SIGINT/SIGTERM). A write that fails (no space left) ends the run with
``WriteError`` instead (lpsph.run.outputs).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numba

from lpsph import __version__
from lpsph._jit import set_threads
from lpsph.inputs.config import RunConfig
from lpsph.run.loop import StepLoop, Stop, setup
from lpsph.run.outputs import RunFiles, SignalGuard
from lpsph.run.probes import ObserverSeries, make_observers
from lpsph.run.progress import Progress
from lpsph.run.provenance import provenance
from lpsph.run.recorder import build_dataset
from lpsph.run.threads import ThreadTuner
from lpsph.run.warmup import warm_kernels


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


def choose_threads(threads: int | str | None) -> tuple[int, ThreadTuner | None]:
    """An integer fixes numba's thread count; "auto" or None measures and chooses it step by
    step, up to NUMBA_NUM_THREADS (lpsph.run.threads). Returns (threads, tuner or None)."""
    if threads is None or threads == "auto":
        nthreads = set_threads(numba.config.NUMBA_NUM_THREADS)
        return nthreads, (ThreadTuner(nthreads) if nthreads > 1 else None)
    return set_threads(int(threads)), None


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
    files = RunFiles(outs, cfg, convergence_at, log)  # refuses unwritable outputs first
    with files.held():  # the output's lock (lpsph.run.lock), released however the run ends
        nthreads, tuner = choose_threads(threads)
        warmup = warm_kernels(cfg) if warm else 0.0
        run = setup(cfg)
        probes = ObserverSeries(make_observers(cfg, run.scene, run.fluid))  # probes.py
        loop = StepLoop(run, probes=probes, tuner=tuner, trace_times=convergence_at)
        with files.writing(loop):  # a failed write: temporary files removed, checkpoint kept
            files.start(loop)  # resume: the checkpointed loop; snapshots: the first frame
            with SignalGuard() as files.guard:  # a second Ctrl-C waits for the writes
                guard = files.guard
                status, reason = loop.run_to_end(files.after_step, stop,
                                                 Progress(loop.t_end, progress))
                guard.disarm()
                attrs = {**run_attrs(loop, status, reason, nthreads, tuner), **outs.attrs,
                         **files.attrs(), "warmup_seconds": warmup}
                attrs.update(probes.attrs())
                loop.series["_extra"] = probes.series(len(loop.series["time"]))
                ds = build_dataset(loop.series, attrs, run.scene.dim, loop.convergence)
                files.finish(loop, ds, attrs, status)
    if (guard.late or guard.pending) and status != "interrupted":  # still stops the caller
        raise KeyboardInterrupt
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
