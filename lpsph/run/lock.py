"""Exclusive locks on outputs: one writer per run output and per sweep (docs/output.md, locks).

A lock is a file ``<target>.lock`` held with ``fcntl.flock(LOCK_EX | LOCK_NB)`` for the life
of the writer; its content is the holder's PID and host, for the message a second writer
gets. The kernel releases a flock when its process dies (also on SIGKILL), so a lock file
whose flock is free is stale: the next writer takes it over. The holder removes the file when
it is done. A second writer is refused at once (``Locked``, a one-line LpsphError: exit 2)
and touches none of the first writer's files.
"""

from __future__ import annotations

import fcntl
import os
import socket
from pathlib import Path

from lpsph import LpsphError

SUFFIX = ".lock"


class Locked(LpsphError):
    """Another process holds the lock (one line naming its PID, host and lock file)."""


def lock_path(target: Path | str) -> Path:
    """runs/r.nc -> runs/r.nc.lock"""
    target = Path(target)
    return target.with_name(target.name + SUFFIX)


def _holder(path: Path) -> str:
    try:
        pid, _, host = path.read_text(errors="replace").strip().partition(" ")
    except OSError:
        return "another process"
    return f"PID {pid or '?'} on {host or '?'}"


class Lock:
    """The exclusive lock of ``target`` (a run's time series, a sweep's folder)."""

    def __init__(self, target: Path | str, what: str | None = None):
        self.target = Path(target)
        self.what = what or str(self.target)
        self.path = lock_path(self.target)
        self.fd: int | None = None
        self.made: list[Path] = []  # folders the lock created (removed again if left empty)

    def acquire(self) -> Lock:
        """Take the lock or raise ``Locked``; a stale lock file (its flock free) is taken
        over. Creates the target's folder if needed."""
        try:
            self.made = [p for p in (self.path.parent, *self.path.parent.parents)
                         if not p.exists()][::-1]
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise LpsphError(f"cannot write {self.what}: {e.strerror or e}") from None
        for _ in range(10):  # the holder may remove the file between our open and flock
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as e:
                raise LpsphError(f"cannot lock {self.what} ({self.path}): "
                                 f"{e.strerror or e}") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                raise Locked(f"{self.what} is being written by {_holder(self.path)} "
                             f"(lock {self.path})") from None
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                os.ftruncate(fd, 0)
                os.write(fd, f"{os.getpid()} {socket.gethostname()}\n".encode())
                self.fd = fd
                return self
            os.close(fd)  # we locked a file its holder had just removed: open it again
        raise Locked(f"cannot lock {self.what}: {self.path} keeps changing")

    def release(self) -> None:
        """Remove the lock file and let the lock go (removed first, while still held, so
        that no other writer takes over a file about to vanish)."""
        if self.fd is None:
            return
        try:
            self.path.unlink(missing_ok=True)
        except OSError:
            pass
        os.close(self.fd)
        self.fd = None
        for d in reversed(self.made):  # a refused run leaves no empty folder behind
            try:
                d.rmdir()
            except OSError:
                break
        self.made = []

    def __enter__(self) -> Lock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
