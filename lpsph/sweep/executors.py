"""Where a sweep's runs run: in this process one after another (``serial``), in a pool of
local worker processes (``local_pool``), or on a dask.distributed cluster (``dask``).

Each executor takes the runs to do as (RunSpec, path) pairs and ``done(row)``, called with
each run's summary row as it ends, and returns True when the sweep was interrupted.

Signals (docs/specs.md, signals): SIGINT (Ctrl-C) and SIGTERM stop a sweep. The run going on
in each process is marked interrupted (its file written with status interrupted, its
checkpoint kept, so the next sweep resumes it), the queued runs are not started, and the
sweep ends interrupted (``lpsph sweep`` exits 130). With the local pool the parent passes the
signal on to every worker (as SIGINT), cancels the queued runs and waits for the workers'
current runs to be written; a worker that got a signal runs nothing more. Each worker
watches its parent: when the parent is gone (SIGKILL), the worker interrupts its run the
same way, writes it and exits, so no worker outlives its sweep.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import threading
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager

from lpsph import LpsphError

PARENT_POLL = 0.5  # [s] how often a worker checks that its parent is alive
CANCELLED = "cancelled"  # a queued run a worker did not start after a signal


def sigterm_interrupts():
    """SIGTERM raises KeyboardInterrupt, as SIGINT does (in the main thread only; a run's
    own time loop sets its handler for the run and puts this one back)."""
    # imported here: this module is what a spawned worker unpickles first, before
    # _worker_init sets NUMBA_NUM_THREADS = 1, so it must not import numba (through the
    # time loop) at the top; numba read at import with the machine's core count refuses
    # the worker's first compile ("Cannot set NUMBA_NUM_THREADS ...")
    from lpsph.run.loop import sigterm_raises

    return sigterm_raises(KeyboardInterrupt)


def _interrupted_row(rs, why: str) -> dict:
    return {"run_id": rs.run_id, "label": rs.label, "cached": False, "status": "interrupted",
            "steps": 0, "wall_seconds": 0.0, "reason": why}


def serial(todo, run_one, done, threads=None, checkpoint_every=None, progress=None) -> bool:
    """The runs one after another in this process; the first interrupted run stops the
    sweep."""
    with sigterm_interrupts():
        for rs, nc in todo:
            try:
                row = run_one(rs, str(nc), threads, checkpoint_every, progress)
            except KeyboardInterrupt:  # before the run's loop began or after it ended
                done(_interrupted_row(rs, "interrupted outside the time loop"))
                return True
            done(row)
            if row["status"] == "interrupted":
                return True
    return False


# -- the local process pool ----------------------------------------------------------------

_STOP = threading.Event()  # in a worker: a signal came, run nothing more
_RUNNING = threading.Event()  # in a worker: a run is going on


def _on_signal(signum, frame):
    """A worker's SIGINT/SIGTERM outside a run's time loop (which has its own handlers):
    nothing more is started; a run being set up is interrupted (the first signal only)."""
    first = not _STOP.is_set()
    _STOP.set()
    if first and _RUNNING.is_set():
        raise KeyboardInterrupt(f"signal {signum}")


def _watch_parent(ppid: int) -> None:
    """In a worker: when the parent has gone, interrupt the run (SIGTERM to itself), wait
    until it is written and exit."""
    while os.getppid() == ppid:
        time.sleep(PARENT_POLL)
    os.kill(os.getpid(), signal.SIGINT)
    while _RUNNING.is_set():
        time.sleep(0.05)
    os._exit(130)


_SHARED: list = []  # in a worker: the pool's stop event, set by the parent on a signal


def _worker_init(ppid: int, stop) -> None:
    _SHARED[:] = [stop]
    os.environ["NUMBA_NUM_THREADS"] = "1"
    import numba

    numba.set_num_threads(1)
    signal.signal(signal.SIGINT, _on_signal)
    signal.signal(signal.SIGTERM, _on_signal)
    threading.Thread(target=_watch_parent, args=(ppid,), daemon=True).start()


def _pool_run(run_one, rs, path: str, checkpoint_every) -> dict:
    """One run in a worker; after a signal, a queued run is returned not run."""
    if _STOP.is_set() or (_SHARED and _SHARED[0].is_set()):
        return {"run_id": rs.run_id, "status": CANCELLED}
    _RUNNING.set()
    try:
        row = run_one(rs, path, 1, checkpoint_every)
    except KeyboardInterrupt:
        row = _interrupted_row(rs, "interrupted outside the time loop")
    finally:
        _RUNNING.clear()
    if row["status"] == "interrupted":
        _STOP.set()
    return row


def _stop_workers(pool) -> None:
    """SIGINT to every worker: a run's time loop takes its first SIGINT as the end of the
    run and only notes further ones (lpsph.run.outputs.SignalGuard), so a worker that also
    got a terminal's Ctrl-C still writes its run."""
    for p in list(getattr(pool, "_processes", {}).values()):
        try:
            os.kill(p.pid, signal.SIGINT)
        except (ProcessLookupError, OSError):
            pass


def _collect(fut, done) -> str | None:
    """Hand a worker's row to ``done`` (a queued run it did not start is not handed on);
    returns the row's status (None: the worker died)."""
    try:
        row = fut.result()
    except Exception:  # noqa: BLE001 - a worker that died: its run is counted as not done
        return None
    if row.get("status") != CANCELLED:
        done(row)
    return row.get("status")


def local_pool(todo, run_one, done, jobs: int, checkpoint_every=None) -> bool:
    """The runs in ``jobs`` spawned worker processes, one numba thread each."""
    ctx = mp.get_context("spawn")
    stop = ctx.Event()
    pool = ProcessPoolExecutor(max_workers=min(jobs, len(todo)), mp_context=ctx,
                               initializer=_worker_init, initargs=(os.getpid(), stop))
    futs = [pool.submit(_pool_run, run_one, rs, str(nc), checkpoint_every) for rs, nc in todo]
    interrupted, collected = False, set()
    with sigterm_interrupts():
        try:
            for fut in as_completed(futs):
                collected.add(fut)
                # a worker that a signal reached ends its run interrupted and starts no
                # other: the sweep stops, whether or not the parent saw the signal too
                if _collect(fut, done) in ("interrupted", CANCELLED):
                    interrupted = True
                    break
        except KeyboardInterrupt:
            interrupted = True
    if interrupted:
        with _ignoring_signals():  # the workers' runs are being written: wait for them
            stop.set()  # no worker starts another run
            for fut in futs:
                fut.cancel()
            _stop_workers(pool)
            for fut in futs:
                if not fut.cancelled() and fut not in collected:
                    _collect(fut, done)
            pool.shutdown(wait=True, cancel_futures=True)
    else:
        pool.shutdown(wait=True)
    return interrupted


@contextmanager
def _ignoring_signals():
    """Further SIGINT/SIGTERM while the workers write their interrupted runs are ignored."""
    try:
        old = {s: signal.signal(s, signal.SIG_IGN) for s in (signal.SIGINT, signal.SIGTERM)}
    except ValueError:
        old = {}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


# -- dask --------------------------------------------------------------------------------

def dask_client(scheduler):
    """(client, own): a client of the scheduler at ``scheduler`` (or that client itself),
    and whether this sweep made it (and closes it)."""
    try:
        from dask.distributed import Client
    except ImportError:
        raise LpsphError("executor 'dask' needs dask.distributed; install it with "
                         "pip install 'lpsph[dask]'") from None
    if scheduler is None:
        raise LpsphError("executor 'dask' needs a scheduler address (--scheduler ADDR)")
    if isinstance(scheduler, Client):
        return scheduler, False
    try:
        return Client(scheduler, timeout=30), True
    except OSError as e:
        raise LpsphError(f"cannot connect to dask scheduler {scheduler}: {e}") from None


def dask(todo, run_one, done, scheduler, threads=None, checkpoint_every=None) -> bool:
    """The runs as dask tasks; an interrupt cancels the tasks not yet finished."""
    client, own = dask_client(scheduler)
    try:
        from dask.distributed import as_completed as dask_completed

        futs = client.map(run_one, [rs for rs, _ in todo], [str(p.resolve()) for _, p in todo],
                          [threads or 1] * len(todo), [checkpoint_every] * len(todo),
                          pure=False)
        with sigterm_interrupts():
            try:
                for fut in dask_completed(futs):
                    done(fut.result())
            except KeyboardInterrupt:
                client.cancel(futs)
                return True
    finally:
        if own:
            client.close()
    return False
