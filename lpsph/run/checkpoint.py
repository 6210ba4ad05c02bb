"""Checkpoint and resume: the full state of a run in ``<out stem>.checkpoint.npz``.

``simulate(cfg, Outputs(out, checkpoint_every=S))`` saves, after the first step that ends
at or past each multiple of S seconds of simulated time, everything the time loop needs to
go on exactly as if it had never stopped:

* the particle arrays in their current (cell-sorted) order: x, v, ids, rho, p and every
  array of ``State.persistent`` (e.g. the LPSPH local radius l_i from the last redistancing);
* t, step, and the time loop's counters (``StepLoop.COUNTERS``: the consecutive capped and
  stalled steps, the lost particles, the wall penetrations, clamp events and the energy the
  clamp removed) with the trace times still due;
* the solver's scalar attributes (the LPSPH redistancing counter, the PCISPH delta and the
  dt it was computed for, the WCSPH |a|max that sets the next adaptive dt, ...), its set of
  passes and its phase timer;
* the time series recorded so far and the convergence traces;
* the resolved config (``RunConfig.to_dict()``), which ``resume`` compares with the new one.

Nothing else carries over between steps: every step rebuilds the neighbour lists and the
density from these arrays, and the solver work arrays are overwritten before they are read.
A resumed run therefore repeats the uninterrupted run's arithmetic in the same order and its
NetCDF data equal the uninterrupted run's bit for bit (wall-clock fields aside), as long as
both processes run the same compiled kernels (a fresh compile and numba's cached copy can
differ in the last bits: docs/validation.md).

``save(loop)`` writes and ``restore(loop)`` reads the time loop object
(lpsph.run.loop.StepLoop) with its run. The file is written under ``<name>.tmp`` and renamed into place
(never half-written); a write that fails (no space left) removes the temporary file, keeps
the last good checkpoint and raises ``WriteError``. The checkpoint is deleted when the run
ends complete or diverged with all its outputs written, and kept otherwise.
"""

from __future__ import annotations

import io
import json
import math
import os
import time
from pathlib import Path

import numpy as np

from lpsph import LpsphError
from lpsph.run.recorder import tmp_path, write_error

FORMAT = 2  # 2: the loop's counters in meta["loop"]
SUFFIX = ".checkpoint.npz"
_STATE_ARRAYS = ("x", "v", "ids", "rho", "p")


def checkpoint_path(out: Path | str) -> Path:
    """runs/drop.nc -> runs/drop.checkpoint.npz"""
    out = Path(out)
    return out.with_name(out.stem + SUFFIX)


def _spec(cfg) -> str:
    return json.dumps(cfg.to_dict(), sort_keys=True, default=str)


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _spec_difference(old: str, new: str) -> str:
    a, b = _flat(json.loads(old)), _flat(json.loads(new))
    keys = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
    parts = [f"{k.split('.')[-1]} {b.get(k)!r} here, {a.get(k)!r} in the checkpoint" for k in keys[:4]]
    return "; ".join(parts) + (" ..." if len(keys) > 4 else "")


def _solver_scalars(solver) -> dict:
    return {k: v for k, v in vars(solver).items()
            if v is None or isinstance(v, bool | int | float | str | np.integer | np.floating)}


def _py(v):
    return v.item() if isinstance(v, np.generic) else v


class Checkpointer:
    """Saves checkpoints during a run and restores one at its start (see module docstring)."""

    def __init__(self, out: Path, cfg, every: float | None, convergence_at, resume: bool,
                 overwrite: bool):
        if every is not None and not (every > 0 and math.isfinite(every)):
            raise LpsphError(f"checkpoint interval must be a positive number of seconds, got {every}")
        self.path = checkpoint_path(out)
        self.spec = _spec(cfg)
        self.trace_at = [float(t) for t in sorted(convergence_at)]
        self.every = every
        self.next_t = every
        self.meta = None
        self.saved_t = None  # [s] simulated time of the checkpoint on disk (None: none yet)
        if resume:
            self.meta, self.arrays = self._load()
            if self.meta["spec"] != self.spec:
                raise LpsphError(f"checkpoint {self.path} is for a different spec "
                                 f"({_spec_difference(self.meta['spec'], self.spec)}); resume "
                                 "with the same options or run without --resume")
            if self.meta["convergence_at"] != self.trace_at:
                raise LpsphError(f"checkpoint {self.path} was written with --convergence-at "
                                 f"{self.meta['convergence_at']}; resume with the same times")
            self.saved_t = self.meta["t"]
            if every is None:
                self.every = self.meta["every"]
                self.next_t = self.meta["next_t"]
            else:
                self.next_t = self.meta["t"] + every
        elif self.path.exists() and not overwrite:
            raise LpsphError(f"checkpoint {self.path} exists; pass --resume to continue that run "
                             "or --overwrite to start over")

    def _load(self):
        if not self.path.exists():
            raise LpsphError(f"no checkpoint {self.path} to resume from (run with "
                             "--checkpoint-every first)")
        try:
            with np.load(self.path, allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
            meta = json.loads(str(arrays.pop("meta")))
        except Exception as e:
            raise LpsphError(f"checkpoint {self.path} is unreadable ({type(e).__name__})") from None
        if meta.get("format") != FORMAT:
            raise LpsphError(f"checkpoint {self.path} has format {meta.get('format')!r}, "
                             f"this lpsph reads format {FORMAT}")
        return meta, arrays

    # -- resume ---------------------------------------------------------------------------
    def restore(self, loop) -> None:
        """Put the checkpointed run into the time loop ``loop`` (a StepLoop of the same
        config) in place: its state, solver, series, convergence traces, counters, the trace
        times still due and the wall time so far."""
        self._check_fits(loop)
        try:
            self._restore(loop)
        except (KeyError, TypeError, ValueError, IndexError) as e:
            raise LpsphError(f"checkpoint {self.path} does not fit this run ({type(e).__name__}"
                             f" {e}); run without --resume to start over") from None

    _META = ("t", "step", "loop", "trace_times", "every", "next_t", "wall_seconds", "solver",
             "passes", "phase_seconds")
    _CONV = ("conv/step", "conv/time", "conv/len", "conv/data")

    def _check_fits(self, loop) -> None:
        """A hand-edited or foreign checkpoint (a key missing, an array of another shape) is
        one line, before anything of the run is touched."""
        m, a = self.meta, self.arrays
        missing = ([k for k in self._META if k not in m]
                   + [f"state/{k}" for k in _STATE_ARRAYS if f"state/{k}" not in a]
                   + [k for k in self._CONV if k not in a])
        if not missing and isinstance(m["loop"], dict):
            missing = [f"loop.{k}" for k in loop.COUNTERS if k not in m["loop"]]
        if missing:
            raise LpsphError(f"checkpoint {self.path} lacks {', '.join(missing[:3])}"
                             f"{' ...' if len(missing) > 3 else ''}; run without --resume to "
                             "start over")
        state = loop.run.state
        n = a["state/x"].shape[0] if a["state/x"].ndim else -1
        for k in _STATE_ARRAYS:
            arr, fresh = a[f"state/{k}"], getattr(state, k)
            if (arr.ndim != fresh.ndim or arr.shape[1:] != fresh.shape[1:]
                    or arr.shape[0] != n or not 0 <= n <= fresh.shape[0]):
                raise LpsphError(f"checkpoint {self.path}: state/{k} has shape {arr.shape}, "
                                 f"this run's has {fresh.shape} (at most that many "
                                 f"particles, as many as state/x); run without --resume to "
                                 "start over")
        for k, arr in a.items():
            if k.startswith("persistent/") and (arr.ndim == 0 or arr.shape[0] != n):
                raise LpsphError(f"checkpoint {self.path}: {k} has shape {arr.shape}, not one "
                                 f"row per particle ({n}); run without --resume to start over")

    def _restore(self, loop) -> None:
        m, a = self.meta, self.arrays
        state, solver = loop.run.state, loop.run.solver
        for k in _STATE_ARRAYS:
            setattr(state, k, np.ascontiguousarray(a[f"state/{k}"]))
        state.persistent = {k[len("persistent/"):]: np.ascontiguousarray(v)
                            for k, v in a.items() if k.startswith("persistent/")}
        state.t = m["t"]
        state.step = m["step"]
        state.nf = state.nb = None
        state.invalidate_lists()
        if "neighbors/x_ref" in a:
            state.restore_lists(np.ascontiguousarray(a["neighbors/x_ref"]))
        state.rebuilds, state.reuses = m.get("neighbor_counts", [0, 0])
        for k, v in m["solver"].items():
            setattr(solver, k, v)
        solver.passes = set(m["passes"])
        solver.timer.seconds = dict(m["phase_seconds"])
        series = loop.series
        for k in series:  # in place: the probes hold the same lists
            if f"series/{k}" in a:
                series[k][:] = a[f"series/{k}"].tolist()
        lens = a["conv/len"]
        data = a["conv/data"]
        start = 0
        for s, t, n in zip(a["conv/step"].tolist(), a["conv/time"].tolist(), lens.tolist(), strict=True):
            loop.convergence.append((s, t, [tuple(r) for r in data[start:start + n].tolist()]))
            start += n
        loop.load_counters(m["loop"])
        loop.trace_times[:] = [float(t) for t in m["trace_times"]]
        loop.wall_before = m["wall_seconds"]
        loop.compile_before = m.get("compile_seconds", 0.0)  # (older checkpoints: none)

    # -- save -----------------------------------------------------------------------------
    def maybe(self, loop) -> bool:
        """Save if the run reached the next checkpoint time. Returns True if it saved."""
        t = loop.run.state.t
        if self.every is None or t < self.next_t * (1 - 1e-12):
            return False
        while self.next_t <= t * (1 + 1e-12):
            self.next_t += self.every
        self.save(loop)
        return True

    def save(self, loop) -> None:
        """Write the time loop ``loop`` and its run (module docstring); WriteError if the
        file cannot be written (the previous checkpoint stays as it was)."""
        state, solver, series, convergence = (loop.run.state, loop.run.solver, loop.series,
                                              loop.convergence)
        meta = {
            "format": FORMAT, "spec": self.spec, "convergence_at": self.trace_at,
            "t": float(state.t), "step": int(state.step), "loop": loop.counters(),
            "trace_times": [float(t) for t in loop.trace_times],
            "every": self.every, "next_t": self.next_t, "wall_seconds": float(loop.elapsed()),
            "compile_seconds": float(loop.compile_seconds()),
            "saved_at": time.strftime("%Y-%m-%dT%H:%M:%S"),
            "solver": {k: _py(v) for k, v in _solver_scalars(solver).items()},
            "passes": sorted(solver.passes), "phase_seconds": dict(solver.timer.seconds),
            "neighbor_counts": [int(state.rebuilds), int(state.reuses)],
        }
        arrays = {"meta": np.array(json.dumps(meta, sort_keys=True))}
        for k in _STATE_ARRAYS:
            arrays[f"state/{k}"] = getattr(state, k)
        for k, v in state.persistent.items():
            arrays[f"persistent/{k}"] = v
        x_ref = state.list_reference()
        if x_ref is not None:  # Verlet lists in use: the resumed run rebuilds the same lists
            arrays["neighbors/x_ref"] = x_ref
        for k, v in series.items():
            if isinstance(v, list):
                arrays[f"series/{k}"] = np.asarray(v)
        arrays["conv/step"] = np.array([c[0] for c in convergence], dtype=np.int64)
        arrays["conv/time"] = np.array([c[1] for c in convergence], dtype=np.float64)
        arrays["conv/len"] = np.array([len(c[2]) for c in convergence], dtype=np.int64)
        rows = [r for c in convergence for r in c[2]]
        arrays["conv/data"] = np.array(rows, dtype=np.float64).reshape(len(rows), 2)
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        tmp = tmp_path(self.path)
        try:
            with open(tmp, "wb") as f:
                f.write(buf.getvalue())
                f.flush()
                os.fsync(f.fileno())
        except OSError as e:
            tmp.unlink(missing_ok=True)
            raise write_error(self.path, e) from None
        except BaseException:  # interrupted half way (a signal): no temporary file left
            tmp.unlink(missing_ok=True)
            raise
        os.replace(tmp, self.path)
        self.saved_t = float(state.t)

    def finish(self, status: str) -> None:
        """A finished run (complete or diverged, every output written) needs no checkpoint
        any more."""
        if status in ("complete", "diverged"):
            self.path.unlink(missing_ok=True)


def open_checkpoint(out, cfg, every, convergence_at, resume, overwrite) -> Checkpointer | None:
    """The run's Checkpointer, or None when it neither saves nor resumes. (A resumed run with
    snapshots continues its snapshot file: lpsph.run.snapshots.reopen.)"""
    if every is None and not resume:
        return None
    if out is None:
        raise LpsphError("checkpoints need an output file (--out)")
    return Checkpointer(Path(out), cfg, every, convergence_at, resume, overwrite)
