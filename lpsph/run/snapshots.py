"""Particle snapshots: per-particle fields every ``snapshot_every`` seconds of simulated time.

One NetCDF file ``<out stem>.snapshots.nc`` per run, dims (frame, particle, dim), coordinate
``time(frame)`` [s]. Fields are written in the scene's original particle order (the solvers
reorder particles every step); particles removed for leaving the domain are NaN. Per-particle
fields are stored as float32 (zlib), boundary positions once. Frames are appended to a
temporary file while the run goes, so memory does not grow with the number of frames, and
each frame is flushed to the file when it is taken; the file is renamed to its final name
when the run ends (complete, diverged or interrupted).

A full disk: an HDF5 file whose write fails half way is left unreadable (measured on a full
600 KB tmpfs: not even readable after the failed write), so a frame is written only when the
filesystem has room for twice its uncompressed size plus RESERVE; otherwise the frame is
refused (``WriteError``, no space left) and the file stays as it was after the last frame,
which a resumed run continues. A write that fails all the same raises ``WriteError`` too.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import netCDF4
import numpy as np

from lpsph import LpsphError, WriteError
from lpsph.run import recorder
from lpsph.run.recorder import nc_attr, tmp_path, write_error

SUFFIX = ".snapshots.nc"
RESERVE = 64 << 10  # [bytes] free space kept beyond a frame's room (HDF5 metadata, attributes)

# name -> (dims after frame, units, long_name)
FIELDS = {
    "position": (("particle", "dim"), "m", "fluid particle position (y up)"),
    "velocity": (("particle", "dim"), "m s-1", "fluid particle velocity"),
    "density": (("particle",), "kg m-3", "fluid particle density"),
    "pressure": (("particle",), "Pa", "fluid particle pressure"),
    "density_error": (("particle",), "1", "signed density error (rho - rho0) / rho0 "
                      "(positive: compressed)"),
    "local_radius": (("particle",), "m", "LPSPH local-domain radius l_i (inf: whole fluid)"),
}


def snapshot_path(out: Path | str) -> Path:
    """runs/drop.nc -> runs/drop.snapshots.nc"""
    out = Path(out)
    return out.with_name(out.stem + SUFFIX)


def snapshot_stem(path: Path | str) -> str:
    """runs/drop.snapshots.nc -> drop"""
    name = Path(path).name
    return name[: -len(SUFFIX)] if name.endswith(SUFFIX) else Path(name).stem


class Recorder:
    """Takes a snapshot at t = 0 and whenever state.t crosses the next multiple of ``every``,
    plus the final state; ``close()`` finishes the file and renames it into place."""

    def __init__(self, path: Path | str, every: float, scene, state, with_radius: bool):
        if not (every > 0 and math.isfinite(every)):
            raise LpsphError(f"snapshot interval must be a positive number of seconds, got {every}")
        self.path = Path(path)
        self.every = float(every)
        self.dim = scene.dim
        self.rho0 = state.fluid.rho0
        self.with_radius = with_radius
        self.next_k = 0
        self.last_t = -math.inf
        self.frames = 0
        self.tmp = tmp_path(self.path)
        self.nc = None
        self.frame_bytes = _frame_bytes(scene, with_radius)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._create(scene)
        except (OSError, RuntimeError) as e:  # RuntimeError: the netCDF library's HDF error
            self.discard()
            raise write_error(self.path, e) from None

    def _create(self, scene) -> None:
        n = scene.n_fluid
        nc = netCDF4.Dataset(self.tmp, "w", format="NETCDF4")
        self.nc = nc
        nc.createDimension("frame", None)
        nc.createDimension("particle", n)
        nc.createDimension("dim", self.dim)
        nc.createDimension("boundary", scene.n_boundary)
        t = nc.createVariable("time", "f8", ("frame",), zlib=True, complevel=1)
        t.units, t.long_name = "s", "simulated time of the frame"
        t.axis = "T"
        c = nc.createVariable("n_active", "i4", ("frame",), zlib=True, complevel=1)
        c.units, c.long_name = "1", "fluid particles still in the domain"
        c.coordinates = "time"
        for name, (dims, units, long_name) in FIELDS.items():
            if name == "local_radius" and not self.with_radius:
                continue
            chunks = (1, max(n, 1)) + ((self.dim,) if "dim" in dims else ())
            v = nc.createVariable(name, "f4", ("frame",) + dims, zlib=True, complevel=1,
                                  chunksizes=chunks, fill_value=np.float32(np.nan))
            v.units, v.long_name = units, long_name
            v.coordinates = "time"
        b = nc.createVariable("boundary_position", "f4", ("boundary", "dim"), zlib=True,
                              complevel=1)
        b.units, b.long_name = "m", "boundary (wall) particle position, static"
        if scene.n_boundary:
            b[:] = np.asarray(scene.x_boundary, dtype=np.float32)[:, : self.dim]
        nc.setncattr("Conventions", "CF-1.8")
        nc.setncattr("content", "lpsph particle snapshots")
        nc.setncattr("snapshot_every", self.every)
        nc.setncattr("axes", "xyz"[: self.dim])
        nc.setncattr("domain_lo", np.asarray(scene.domain_lo, dtype=np.float64))
        nc.setncattr("domain_hi", np.asarray(scene.domain_hi, dtype=np.float64))

    @classmethod
    def reopen(cls, path: Path | str, every: float, scene, state, with_radius: bool,
               t: float) -> Recorder:
        """Continue the snapshot file of an interrupted run resumed from its checkpoint at
        simulated time t [s]: the frames up to t are kept, the later ones (taken after the
        checkpoint, and the interrupted run's last state) are written over as the run goes
        on. The file is renamed back to its .tmp name until ``commit()``."""
        self = cls.__new__(cls)
        self.path = Path(path)
        self.every = float(every)
        self.dim = scene.dim
        self.rho0 = state.fluid.rho0
        self.with_radius = with_radius
        self.tmp = tmp_path(self.path)
        self.nc = None
        self.frame_bytes = _frame_bytes(scene, with_radius)
        if not self.tmp.exists():
            if not self.path.exists():
                raise LpsphError(f"no snapshot file {self.path} to continue (run without "
                                 "--resume to start over)")
            os.replace(self.path, self.tmp)
        try:
            self.nc = netCDF4.Dataset(self.tmp, "a")
            times = np.ma.filled(self.nc["time"][:], np.inf)
            every_then = float(self.nc.getncattr("snapshot_every"))
        except Exception as e:  # noqa: BLE001 - an unreadable file is reported in one line
            self._put_back()
            raise LpsphError(f"snapshot file {self.path} is unreadable ({type(e).__name__})") from None
        if every_then != self.every:
            self._put_back()
            raise LpsphError(f"snapshot file {self.path} was written every {every_then:g} s, "
                             f"not {self.every:g} s")
        keep = int(np.count_nonzero(times <= t * (1 + 1e-12) + 1e-15))
        self.frames = keep
        self.last_t = float(times[keep - 1]) if keep else -math.inf
        self.next_k = (int(math.floor(self.last_t / self.every * (1 + 1e-9) + 1e-9)) + 1
                       if keep else 0)
        return self

    def _put_back(self) -> None:
        """A file that cannot be continued goes back to its own name, as it was."""
        self._close_quietly()
        os.replace(self.tmp, self.path)

    def _close_quietly(self) -> None:
        """Close the file if it is open; a close that fails (a full disk) is not an error
        here: the caller puts the file back or removes it."""
        if self.nc is not None:
            try:
                self.nc.close()
            except (OSError, RuntimeError):
                pass
            self.nc = None

    def maybe(self, state) -> None:
        """Snapshot if state.t reached the next multiple of ``every`` (t = 0 included)."""
        target = self.next_k * self.every
        if state.t >= target * (1 - 1e-9) - 1e-12:
            self.take(state)
            self.next_k = int(math.floor(state.t / self.every * (1 + 1e-9) + 1e-9)) + 1

    def take(self, state) -> None:
        """Write one frame of the state and flush it to the file (WriteError if that fails)."""
        if state.t <= self.last_t:
            return
        free = recorder.free_bytes(self.tmp)
        need = 2 * self.frame_bytes + RESERVE
        if free is not None and free < need:
            raise WriteError(f"cannot write {self.path}: no space left on device for the next "
                             f"frame ({free // 1024} KiB free of the {need // 1024 + 1} KiB "
                             "kept for one)")
        try:
            self._write_frame(state)
            self.nc.sync()
        except (OSError, RuntimeError) as e:  # RuntimeError: the netCDF library's HDF error
            raise write_error(self.path, e) from None
        self.frames += 1
        self.last_t = state.t

    def _write_frame(self, state) -> None:
        k = self.frames
        d = self.dim
        nc = self.nc
        nc["time"][k] = state.t
        nc["n_active"][k] = state.n
        nc["position"][k] = state.in_original_order(state.x[:, :d]).astype(np.float32)
        nc["velocity"][k] = state.in_original_order(state.v[:, :d]).astype(np.float32)
        nc["density"][k] = state.in_original_order(state.rho).astype(np.float32)
        nc["pressure"][k] = state.in_original_order(state.p).astype(np.float32)
        err = (state.rho - self.rho0) / self.rho0
        nc["density_error"][k] = state.in_original_order(err).astype(np.float32)
        if self.with_radius:
            lr = state.persistent.get("lrad")
            if lr is not None and lr.shape[0] == state.n:
                nc["local_radius"][k] = state.in_original_order(lr).astype(np.float32)
            else:
                nc["local_radius"][k] = np.full(state.scene.n_fluid, np.nan, np.float32)

    def finish(self, state, attrs: dict) -> None:
        """Add the final state (if not already a frame) and the run's attributes and close
        the file, still under its temporary name (``commit`` renames it)."""
        self.take(state)
        try:
            self._set_attrs(attrs)
            nc, self.nc = self.nc, None
            nc.close()
        except (OSError, RuntimeError) as e:
            raise write_error(self.path, e) from None

    def _set_attrs(self, attrs: dict) -> None:
        for k, v in attrs.items():
            if k in ("Conventions",):
                continue
            self.nc.setncattr(k, nc_attr(v))

    def commit(self) -> Path:
        """Rename the finished file into place."""
        os.replace(self.tmp, self.path)
        return self.path

    def close(self, state, attrs: dict) -> Path:
        """``finish`` and ``commit``."""
        self.finish(state, attrs)
        return self.commit()

    def abandon(self, keep: bool, attrs: dict) -> bool:
        """After a failed write of the run: close the file as far as it goes (with ``attrs``,
        e.g. status interrupted and the reason) and, when ``keep`` and the file can still be
        continued (opened for appending), put it in place for a resumed run; otherwise remove
        it. No temporary file is left. Returns True when the file was kept."""
        if self.nc is not None:
            try:
                self._set_attrs(attrs)
            except (OSError, RuntimeError):
                pass
        self._close_quietly()
        if keep and self.tmp.exists() and _appendable(self.tmp):
            os.replace(self.tmp, self.path)
            return True
        self.discard()
        return False

    def discard(self) -> None:
        """Close and remove the temporary file."""
        self._close_quietly()
        self.tmp.unlink(missing_ok=True)


def _frame_bytes(scene, with_radius: bool) -> int:
    """Uncompressed size [bytes] of one frame: float32 position and velocity (dim each),
    density, pressure, density error (and the local radius), time and count."""
    per = 2 * scene.dim + 3 + int(with_radius)
    return 4 * per * scene.n_fluid + 12


def _appendable(path: Path) -> bool:
    """True when the netCDF file at ``path`` opens for appending (a resumed run continues it)."""
    try:
        with netCDF4.Dataset(path, "a") as nc:
            nc["time"].shape  # noqa: B018 - reading the frame count is the check
        return True
    except Exception:  # noqa: BLE001 - any failure means it cannot be continued
        return False


def open_snapshots(path: Path | str):
    """Open a snapshot file with xarray, or raise LpsphError with a one-line reason."""
    import xarray as xr

    path = Path(path)
    if not path.exists():
        raise LpsphError(f"snapshot file {path} not found")
    if path.is_dir():
        raise LpsphError(f"{path} is a directory, not a snapshot file")
    try:
        ds = xr.open_dataset(path, decode_timedelta=False)
    except Exception as e:  # noqa: BLE001 - any reader failure is bad input
        raise LpsphError(f"{path} is not a NetCDF snapshot file ({type(e).__name__})") from None
    if "position" not in ds or "frame" not in ds.dims or "time" not in ds:
        ds.close()
        raise LpsphError(f"{path} is not an lpsph snapshot file (no position(frame, particle, "
                         f"dim)); write one with lpsph run --snapshot-every")
    if ds.sizes["frame"] == 0:
        ds.close()
        raise LpsphError(f"{path} holds no frames")
    return ds


def _with_radius(solver_name: str, state) -> bool:
    """The snapshots carry the local-domain radius: the solver takes an lmax (or has one)."""
    from lpsph.inputs.registry import solvers

    rec = solvers().get(solver_name)
    return (rec is not None and rec.takes_lmax) or "lrad" in state.persistent


def reopen(out, every: float, scene, state, solver_name: str, t: float) -> Recorder:
    """The Recorder of a run resumed at simulated time t [s] (Recorder.reopen)."""
    return Recorder.reopen(snapshot_path(out), every, scene, state,
                           _with_radius(solver_name, state), t)


def start(out, overwrite: bool, every: float, scene, state, solver_name: str) -> Recorder:
    """The Recorder for a run writing its time series to ``out``; takes the t = 0 frame."""
    from lpsph.run.recorder import check_writable

    if out is None:
        raise LpsphError("snapshots need an output path (--out)")
    path = snapshot_path(out)
    check_writable(path, overwrite)
    rec = Recorder(path, every, scene, state, with_radius=_with_radius(solver_name, state))
    try:
        rec.maybe(state)
    except LpsphError:
        rec.discard()
        raise
    return rec
