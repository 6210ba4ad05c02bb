"""The files of one run: its time series, particle snapshots and checkpoint (docs/output.md).

A run is marked complete only when every output it was asked for is written. At the end the
time series goes to its temporary name, then the snapshot file gets its final frame and
attributes; only when both are written are they renamed into place (the snapshots first,
the time series last: its status is what a sweep reads) and the checkpoint deleted.

A write that fails (``WriteError``, e.g. no space left on the device) at any point, during
the run (a snapshot frame, a checkpoint) or at its end, stops the run and leaves no
temporary file: the file being written is removed; the last good checkpoint is kept, and
with it the snapshot file (renamed into place with status interrupted; a frame is written
only with room for it, lpsph.run.snapshots, so its frames up to the checkpoint are intact),
so that ``--resume`` continues once there is space. Without a checkpoint, or when the
snapshot file was broken by the failed write all the same, the snapshot file is removed
(nothing could continue it). The error is one line naming the file, the cause and what was
kept.
"""

from __future__ import annotations

import os
import signal
import time
from contextlib import contextmanager

from lpsph import LpsphError, WriteError
from lpsph.run import checkpoint, snapshots
from lpsph.run.lock import Lock
from lpsph.run.recorder import check_place, check_writable, write_tmp


class RunFiles:
    """The outputs of one run (an ``Outputs``: path, snapshots, checkpoints, resume)."""

    def __init__(self, outs, cfg, convergence_at, log=None):
        self.outs = outs
        self.log = log
        self.path = outs.path
        self.solver_name = cfg.get("solver")
        self.lock = None
        self.snaps = None
        self.guard = None  # the run's SignalGuard while its loop runs
        if outs.snapshot_every is not None:
            if self.path is None:
                raise LpsphError("snapshots need an output path (--out)")
            every = outs.snapshot_every
            if not (every > 0 and every < float("inf")):
                raise LpsphError(f"snapshot interval must be a positive number of seconds, "
                                 f"got {every}")
        every = outs.checkpoint_every
        if every is not None and not (every > 0 and every < float("inf")):
            raise LpsphError(f"checkpoint interval must be a positive number of seconds, "
                             f"got {every}")
        if self.path is not None:
            _check_name(self.path)
            check_place(self.path)
            self.lock = Lock(self.path).acquire()
        try:
            self.ck = checkpoint.open_checkpoint(self.path, cfg, outs.checkpoint_every,
                                                 convergence_at, outs.resume, outs.overwrite)
            if self.path is not None:
                check_writable(self.path, outs.overwrite or outs.resume)
        except BaseException:
            self.release()
            raise
        # what was there at the start: the final rename replaces only these (or anything
        # with overwrite)
        self.existed = {p for p in self._finals() if p.exists()}

    def _finals(self) -> list:
        if self.path is None:
            return []
        out = [self.path]
        if self.outs.snapshot_every is not None:
            out.append(snapshots.snapshot_path(self.path))
        return out

    def release(self) -> None:
        """Let the output's lock go (the run's files are in place, or it failed)."""
        if self.lock is not None:
            self.lock.release()
            self.lock = None

    @contextmanager
    def held(self):
        """The run's life: the lock is released when it ends, however it ends."""
        try:
            yield self
        finally:
            self.release()

    def _check_appeared(self) -> None:
        """Refuse to replace a file that appeared while the run went (module docstring)."""
        if self.outs.overwrite:
            return
        for p in self._finals():
            if p.exists() and p not in self.existed:
                raise WriteError(f"cannot write {p}: the file appeared while the run went "
                                 "(another process wrote it); not replaced (--overwrite "
                                 "replaces it)")

    def start(self, loop) -> None:
        """A resumed run takes the checkpointed loop and continues its snapshot file; a new
        one with snapshots takes the t = 0 frame."""
        o, run = self.outs, loop.run
        if o.resume:
            self.ck.restore(loop)
            if o.snapshot_every is None:
                self._supersede_snapshots(run.state.t)
        if o.snapshot_every is not None:
            if o.resume:  # the frames up to the checkpoint are kept
                self.snaps = snapshots.reopen(self.path, o.snapshot_every, run.scene, run.state,
                                              self.solver_name, run.state.t)
            else:
                self.snaps = snapshots.start(self.path, o.overwrite, o.snapshot_every,
                                             run.scene, run.state, self.solver_name)
        loop.snaps = self.snaps

    def _supersede_snapshots(self, t: float) -> None:
        """A run resumed without snapshots keeps the interrupted run's snapshot file as it
        is (status interrupted: its frames end at the interruption), marks it with the
        attribute ``superseded`` and says so in a warning line."""
        sp = snapshots.snapshot_path(self.path)
        if not sp.exists():
            return
        note = (f"{self.path.name} was resumed at t = {t:.6g} s without snapshots: these "
                "frames end at the interruption")
        try:
            import netCDF4

            with netCDF4.Dataset(sp, "a") as nc:
                nc.setncattr("superseded", note)
            what = "kept, marked superseded"
        except Exception:  # noqa: BLE001 - an unreadable file is only reported
            what = "kept as it is (it could not be marked)"
        if self.log is not None:
            self.log(f"warning: {sp} from the interrupted run is {what}: this resumed run "
                     "writes no snapshots (resume with --snapshot-every S to continue it)")

    def after_step(self, loop, now: bool = False) -> None:
        """The periodic checkpoint (``now``: save one at this step), then a signal held by
        the run's SignalGuard ends the loop."""
        if self.ck is not None:
            if now:
                self.ck.save(loop)
            else:
                self.ck.maybe(loop)
        if self.guard is not None:
            self.guard.check()

    def attrs(self) -> dict:
        if self.snaps is None:
            return {}
        return {"snapshot_file": self.snaps.path.name,
                "snapshot_every": self.outs.snapshot_every}

    def finish(self, loop, ds, attrs: dict, status: str) -> None:
        """Write every output, then put them in place (module docstring)."""
        series_tmp = write_tmp(ds, self.path) if self.path is not None else None
        try:
            if self.snaps is not None:
                self.snaps.finish(loop.run.state, attrs)
            self._check_appeared()
        except WriteError:
            if series_tmp is not None:
                series_tmp.unlink(missing_ok=True)
            raise
        if self.snaps is not None:
            self.snaps.commit()
        if series_tmp is not None:
            os.replace(series_tmp, self.path)
        if self.ck is not None:
            self.ck.finish(status)

    @contextmanager
    def writing(self, loop):
        """Turn a WriteError into the run's one-line error, after the clean-up."""
        try:
            yield
        except WriteError as e:
            kept = self.ck is not None and self.ck.saved_t is not None
            snaps_kept = True
            if self.snaps is not None:
                state = loop.run.state
                snaps_kept = self.snaps.abandon(kept, {
                    "status": "interrupted",
                    "status_reason": f"step {state.step}, t = {state.t:.6g} s: {e}"})
            if kept and snaps_kept:
                what = (f"the checkpoint {self.ck.path} (t = {self.ck.saved_t:.6g} s) is kept"
                        + (f" with {self.snaps.path.name}" if self.snaps is not None else "")
                        + ": --resume continues the run once there is space")
            elif kept:
                what = (f"the checkpoint {self.ck.path} (t = {self.ck.saved_t:.6g} s) is kept, "
                        f"but {self.snaps.path.name} was lost with the failed write: run again "
                        "with --overwrite for the snapshots (--resume without --snapshot-every "
                        "continues the time series alone)")
            else:
                what = ("nothing of the run is kept (no checkpoint yet: --checkpoint-every "
                        "saves one)")
            raise WriteError(f"{e}; {what}") from None


NAME_MAX = 255  # [bytes] the longest file name most filesystems take
LONGEST_SUFFIX = ".snapshots.nc.tmp"  # the longest name a run derives from its output's stem


def _check_name(path) -> None:
    """An output name too long for the filesystem (with the names derived from it) is bad
    input, refused before anything is written."""
    name = path.name
    longest = max(len(name.encode()) + len(".lock"),
                  len((path.stem + LONGEST_SUFFIX).encode()),
                  len((path.stem + checkpoint.SUFFIX + ".tmp").encode()))
    if longest > NAME_MAX:
        raise LpsphError(f"output name {name[:40]}... is {len(name.encode())} bytes long; the "
                         f"files named from it need at most {NAME_MAX} bytes (shorten --out)")


class SignalGuard:
    """SIGINT and SIGTERM around a run's time loop and its final writes (docs/output.md,
    signals). While armed (the loop), the first signal is held until the step going on has
    ended (``check``, called after every step, raises KeyboardInterrupt then), so the series
    stay whole; a further signal more than PATIENCE seconds later (a step that does not end)
    raises at once. Signals closer together count as one (a terminal's Ctrl-C reaches a
    sweep's workers and their parent, which passes it on). Once disarmed (the writes), every
    signal is only noted in ``late``: a second Ctrl-C does not break the writes. Outside the
    main thread (no signal handlers there) it does nothing. The time loop leaves SIGTERM to
    it (``lpsph.run.loop.sigterm_raises``), so SIGTERM, like SIGINT, never breaks a step or a
    checkpoint write."""

    PATIENCE = 1.0  # [s]

    def __init__(self):
        self.armed = True
        self.pending: int | None = None
        self.since = 0.0
        self.late: list[int] = []
        self.old: dict = {}

    def _on_signal(self, signum, frame):
        if not self.armed:
            self.late.append(signum)
        elif self.pending is None:
            self.pending, self.since = signum, time.monotonic()
        elif time.monotonic() - self.since > self.PATIENCE:
            raise KeyboardInterrupt(f"signal {signum}")

    def check(self) -> None:
        """After a step: end the loop if a signal came during it."""
        if self.armed and self.pending is not None:
            raise KeyboardInterrupt(f"signal {self.pending}")

    def disarm(self) -> None:
        self.armed = False

    def __enter__(self) -> SignalGuard:
        try:
            self.old = {s: signal.signal(s, self._on_signal)
                        for s in (signal.SIGINT, signal.SIGTERM)}
        except ValueError:  # not in the main thread
            self.old = {}
        return self

    def __exit__(self, *exc) -> None:
        for s, h in self.old.items():
            signal.signal(s, h)
