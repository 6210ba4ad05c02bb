"""Sweep execution: run a list of RunSpecs, each into results/runs/<experiment>/<run_id>.nc.

A run whose file exists with status complete or diverged, and whose stored config (the
``spec`` attribute) is the run's resolved config, is skipped (a diverged run is a result, not
a gap to fill); interrupted or failed runs, and a file whose config differs (made by another
lpsph, before a parameter or a default changed), are run again. A run that raises is
recorded in ``<run_id>.failed.json`` (status failed, the message) and the sweep goes on.
A run whose spec asks for particle snapshots ([output] snapshot_every) writes
``<run_id>.snapshots.nc`` beside it; a finished run whose snapshot file is missing is run
again, and a cached run whose stored ``frames`` attribute differs from the spec's gets the
attribute rewritten in place (frames only choose what a figure shows).

Executors (lpsph.sweep.executors): ``local`` (one run after another in this process with
``jobs`` 1, else a spawn-context process pool with ``jobs`` workers, each limited to one
numba thread) or ``dask`` (``dask.distributed.Client(scheduler)``; the dask extra:
``pip install 'lpsph[dask]'``). SIGINT and SIGTERM interrupt the sweep (executors).

One sweep of an experiment at a time: the sweep holds ``<results>/runs/<experiment>.lock``
(lpsph.run.lock) while it reads the cache and runs; a second sweep of the same experiment is
refused (exit 2). Each run also holds its own file's lock.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import pandas as pd

from lpsph import LpsphError, WriteError
from lpsph.run.lock import Lock, Locked
from lpsph.run.snapshots import snapshot_path
from lpsph.sweep import executors
from lpsph.sweep.spec import RunSpec

DONE_STATUSES = ("complete", "diverged")
SUMMARY_COLUMNS = ["run_id", "label", "status", "steps", "wall_seconds", "reason", "cached"]


def run_path(results: Path | str, rs: RunSpec) -> Path:
    return Path(results) / "runs" / rs.experiment / f"{rs.run_id}.nc"


def failed_path(nc: Path) -> Path:
    return nc.with_name(nc.stem + ".failed.json")


def read_status(nc: Path) -> dict | None:
    """Status attributes of an existing run file, or None if missing or unreadable."""
    if not nc.exists():
        return None
    try:
        import netCDF4

        with netCDF4.Dataset(nc) as ds:
            a = {k: ds.getncattr(k) for k in ds.ncattrs()}
    except Exception:  # a truncated or foreign file is simply run again
        return None
    return {"status": str(a.get("status", "")), "steps": int(a.get("steps", 0)),
            "wall_seconds": float(a.get("wall_seconds", float("nan"))),
            "reason": str(a.get("status_reason", "")), "spec": str(a.get("spec", ""))}


def same_config(stored: str, rs: RunSpec) -> bool:
    """True when a run file's stored config (its ``spec`` attribute, JSON) is the resolved
    config of ``rs``: every parameter, defaults included."""
    try:
        return json.loads(stored) == json.loads(json.dumps(rs.config.to_dict(), default=str))
    except ValueError:
        return False


def run_one(rs: RunSpec, path: str, threads: int | None = None,
            checkpoint_every: float | None = None, progress: bool | None = False) -> dict:
    """Run one spec into ``path``; never raises (a failure is recorded and returned).

    checkpoint_every [s of simulated time]: save a checkpoint that often, and resume from
    the checkpoint of an interrupted run of the same spec when there is one (a checkpoint
    that does not fit, e.g. from another lpsph version, is set aside: the run starts over)."""
    nc = Path(path)
    row = {"run_id": rs.run_id, "label": rs.label, "cached": False}
    t0 = time.perf_counter()
    try:
        from lpsph.run.checkpoint import checkpoint_path
        from lpsph.run.simulate import Outputs, simulate

        kw = dict(threads=threads, progress=progress, convergence_at=rs.convergence_at,
                  warm=True)  # kernels compiled or loaded outside the run's wall time
        outs = dict(path=nc, overwrite=True, attrs=rs.attrs(), snapshot_every=rs.snapshot_every,
                    checkpoint_every=checkpoint_every or None)
        ck = checkpoint_path(nc)
        resumed = False
        if checkpoint_every and ck.exists():
            try:
                res = simulate(rs.config, Outputs(**outs, resume=True), **kw)
                resumed = True
            except (WriteError, Locked):  # the checkpoint stays for the next attempt
                raise
            except LpsphError:
                ck.replace(ck.with_name(ck.name + ".unused"))
        if not resumed:
            res = simulate(rs.config, Outputs(**outs), **kw)
        failed_path(nc).unlink(missing_ok=True)
        row.update(status=res.status, steps=res.steps, wall_seconds=res.wall_seconds,
                   reason=res.reason, resumed=resumed)
    except Exception as e:  # recorded, and the sweep goes on
        msg = f"{type(e).__name__}: {e}".replace("\n", " ")
        row.update(status="failed", steps=0, wall_seconds=time.perf_counter() - t0, reason=msg)
        try:
            nc.parent.mkdir(parents=True, exist_ok=True)
            failed_path(nc).write_text(json.dumps(
                {**rs.attrs(), "status": "failed", "status_reason": msg,
                 "spec": rs.config.to_dict()}, indent=1, sort_keys=True) + "\n")
        except OSError:
            pass
    return row


def _clock(seconds: float) -> str:
    """3725 -> '1:02:05'"""
    s = int(round(max(seconds, 0.0)))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}"


def _refresh_frames(rs: RunSpec, nc: Path) -> None:
    """Rewrite the ``frames`` attribute of a cached run (and its snapshot file) when the
    spec's frames changed; frames are display settings, not part of the run id."""
    if rs.snapshot_every is None:
        return
    import netCDF4

    from lpsph.run.snapshots import snapshot_path

    want = rs.attrs()["frames"]
    for f in (nc, snapshot_path(nc)):
        try:
            with netCDF4.Dataset(f, "a") as ds:
                if ds.ncattrs() and str(getattr(ds, "frames", "")) != want:
                    ds.setncattr("frames", want)
        except OSError:
            pass


def _cached_row(rs: RunSpec, nc: Path, log) -> dict | None:
    """The summary row of a run already done (complete or diverged, the same config, its
    snapshots there when asked for), or None when it has to run."""
    st = read_status(nc)
    if rs.snapshot_every is not None and not snapshot_path(nc).exists():
        return None  # the figure needs the snapshots: run it again
    if st is None or st["status"] not in DONE_STATUSES:
        return None
    if not same_config(st["spec"], rs):
        if log:
            log(f"{rs.run_id} {rs.label}: the file's stored config differs from the "
                "resolved one: run again")
        return None
    _refresh_frames(rs, nc)
    st = {k: v for k, v in st.items() if k != "spec"}
    return {"run_id": rs.run_id, "label": rs.label, **st, "cached": True}


class _Progress:
    """The sweep's rows and its log line after each run: elapsed time and time left."""

    def __init__(self, runs, rows: dict, todo: list, log):
        self.runs, self.rows, self.todo, self.log = runs, rows, todo, log
        self.t_start = time.perf_counter()
        self.ended = 0

    def __call__(self, row: dict) -> None:
        self.rows[row["run_id"]] = row
        self.ended += 1
        if not self.log:
            return
        elapsed = time.perf_counter() - self.t_start
        to_go = len(self.todo) - self.ended
        eta = (f"; {_clock(elapsed)} elapsed, about {_clock(elapsed * to_go / self.ended)} "
               f"left for {to_go} run{'s' if to_go != 1 else ''}" if to_go else
               f"; {_clock(elapsed)} elapsed")
        self.log(f"[{len(self.rows)}/{len(self.runs)}] {row['run_id']} {row['label']}: "
                 f"{row['status']} ({row['steps']} steps, {row['wall_seconds']:.1f} s"
                 + (", resumed" if row.get("resumed") else "") + ")"
                 + (f" {row['reason']}" if row["reason"] else "") + eta)


def sweep_lock(results: Path | str, runs: list[RunSpec]) -> Lock:
    """The lock of a sweep: ``<results>/runs/<experiment>.lock`` (one sweep of an experiment
    at a time; each run also locks its own file, lpsph.run.lock)."""
    exp = runs[0].experiment if runs else "sweep"
    folder = Path(results) / "runs" / exp
    return Lock(folder, what=f"sweep folder {folder}")


def run_sweep(runs: list[RunSpec], results: Path | str = "results", *, jobs: int = 1,
              executor: str = "local", scheduler=None, threads: int | None = None,
              log=None, checkpoint_every: float | None = None,
              progress: bool | None = False) -> pd.DataFrame:
    """Run every spec not already done; return the summary (one row per run, in order;
    ``summary.attrs["interrupted"]``: True when SIGINT or SIGTERM stopped the sweep).

    checkpoint_every [s of simulated time]: each run saves a checkpoint that often and an
    interrupted run resumes from it (run_one). After each run the log line gives the sweep's
    elapsed time and an estimate of the time left: elapsed x (runs to go / runs ended in
    this sweep). progress: each run's own progress bar (jobs 1 only). The sweep holds its
    lock (``sweep_lock``) throughout: a second sweep of the same experiment into the same
    results folder is refused."""
    if executor not in ("local", "dask"):
        raise LpsphError(f"executor must be local or dask, got {executor!r}")
    if jobs < 1:
        raise LpsphError(f"jobs must be >= 1, got {jobs}")
    with sweep_lock(results, runs):
        rows: dict[str, dict] = {}
        todo = []
        for rs in runs:
            nc = run_path(results, rs)
            row = _cached_row(rs, nc, log)
            if row is None:
                todo.append((rs, nc))
            else:
                rows[rs.run_id] = row
        if log:
            log(f"{len(runs)} runs: {len(runs) - len(todo)} done already, {len(todo)} to run")
        interrupted = _execute(todo, _Progress(runs, rows, todo, log), jobs, executor,
                               scheduler, threads, checkpoint_every, progress)
    summary = pd.DataFrame([rows[rs.run_id] for rs in runs if rs.run_id in rows],
                           columns=SUMMARY_COLUMNS)
    summary.attrs["interrupted"] = interrupted
    return summary


def _execute(todo, done, jobs, executor, scheduler, threads, checkpoint_every,
             progress) -> bool:
    """Run ``todo`` on the chosen executor (lpsph.sweep.executors); True if interrupted."""
    if not todo:
        return False
    if executor == "dask":
        return executors.dask(todo, run_one, done, scheduler, threads, checkpoint_every)
    if jobs == 1:
        return executors.serial(todo, run_one, done, threads, checkpoint_every, progress)
    return executors.local_pool(todo, run_one, done, jobs, checkpoint_every)
