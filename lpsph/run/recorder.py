"""NetCDF output: one time-series file per run (schema: docs/output.md).

Every variable carries ``units`` and ``long_name``. A file is written under a temporary
name and renamed when complete, so a killed run never leaves a file that looks complete; a
write that fails (no space left) removes its temporary file and raises ``WriteError``.
"""

from __future__ import annotations

import errno
import json
import os
import shutil
from pathlib import Path

import numpy as np
import xarray as xr

from lpsph import LpsphError, WriteError

# name -> (units, long_name); units of energy are per metre of depth in 2D. A table of data:
# its entries look alike by design
SERIES_VARS = {
    "dt": ("s", "time step"),
    "iterations": ("1", "pressure iterations in the step"),
    "density_error_mean": ("1", "mean compression error max(rho - rho0, 0) / rho0 over fluid "
                           "particles at the end of the step"),
    "density_error_max": ("1", "max compression error max(rho - rho0, 0) / rho0 over fluid "
                          "particles at the end of the step"),
    "density_error_abs_mean": ("1", "mean two-sided error |rho - rho0| / rho0 over fluid "
                               "particles at the end of the step (under- and over-density)"),
    "density_error_abs_max": ("1", "max two-sided error |rho - rho0| / rho0 over fluid "
                              "particles at the end of the step"),
    "kinetic_energy": ("J", "kinetic energy of the fluid at the end of the step"),
    "wall_time": ("s", "wall-clock time of the step"),
    "threads": ("1", "numba threads of the step (threads_mode auto: chosen from measured step times)"),
    "hit_max_iterations": ("1", "1 if the step stopped at max_iterations without meeting eta"),
    "dt_limited": ("1", "the limit that set dt: 0 dt_max (the dt option), 1 velocity (C h / |v|max; "
                   "wcsph: the sound speed), 2 force (cfl_force sqrt(h / |a|max)), 3 t_end, "
                   "4 viscous (0.125 h^2 rho0 / mu), 5 iterations (cfl_iterations)"),
    "stalled": ("1", "1 if the pressure iteration stopped because the density error had stopped "
                "falling (stall_iterations)"),
    "iterations_divergence": ("1", "iterations of the divergence-free solve in the step (dfsph; "
                              "0 for the other solvers)"),
    "particles_lost": ("1", "fluid particles removed so far for leaving the domain"),
    "particles_lost_through_wall": ("1", "of particles_lost, those that got past the first wall "
                                         "layer below the walls' top (not over a wall)"),
    "wall_penetrations": ("1", "fluid particles found past the first wall layer (dx/2 beyond a "
                          "wall face or the floor) below the walls' top so far, each time one "
                          "gets there (flying over a wall is not counted)"),
    "wall_clamps": ("1", "wall clamp events so far: fluid particles found past the outer wall "
                    "layer below the walls' top (they would have left through the wall) and put "
                    "back on the wall face (wall_collision clamp)"),
    "clamp_energy_removed": ("J", "kinetic energy the wall clamp has removed so far (the "
                             "velocity components into the wall of the clamped particles)"),
}
# series of whole numbers (stored as int32)
INT_SERIES = ("iterations", "iterations_divergence", "hit_max_iterations", "dt_limited",
              "stalled", "particles_lost", "particles_lost_through_wall", "wall_penetrations",
              "wall_clamps", "threads")
# energies: J per metre of depth in 2D
ENERGY_SERIES = ("kinetic_energy", "clamp_energy_removed")
FULL_DISK = 1 << 20  # [bytes] less free space than this after a failed NetCDF write: disk full


def free_bytes(path: Path | str) -> int | None:
    """Free space [bytes] on the filesystem of ``path`` (a folder or a file in one), or None
    when it cannot be told."""
    try:
        return shutil.disk_usage(Path(path) if Path(path).is_dir() else Path(path).parent).free
    except OSError:
        return None


def write_error(path: Path | str, exc: BaseException) -> WriteError:
    """The one-line error of a failed write of ``path``: the file and the cause.

    An OSError carries its cause (errno 28: no space left on device). The netCDF library
    reports any HDF5 failure as "NetCDF: HDF error"; with less than FULL_DISK bytes free on
    the file's filesystem the cause is taken to be the full disk, and the free space is named
    either way."""
    path = Path(path)
    if isinstance(exc, OSError) and exc.errno is not None:
        cause = ("no space left on device" if exc.errno == errno.ENOSPC
                 else (exc.strerror or str(exc)).lower())
    else:
        free = free_bytes(path.parent)
        text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        if free is not None and free < FULL_DISK:
            cause = f"no space left on device ({text}; {free // 1024} KiB free)"
        elif free is not None:
            cause = f"{text} ({free / 2**20:.0f} MiB free on its filesystem)"
        else:
            cause = text
    return WriteError(f"cannot write {path}: {cause}")


def nc_attr(v):
    """v as a NetCDF attribute value: None as "auto", a bool as 0/1, a dict, list or tuple as
    JSON, a NumPy scalar as its Python value."""
    if v is None:
        return "auto"
    if isinstance(v, bool | np.bool_):
        return int(v)
    if isinstance(v, dict | list | tuple):
        return json.dumps(v, sort_keys=True, default=str)
    if isinstance(v, np.generic):
        return v.item()
    return v


def check_place(path: Path) -> None:
    """The output is not a folder and its nearest existing parent is one."""
    if path.is_dir():
        raise LpsphError(f"output {path} is a directory")
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise LpsphError(f"cannot write output {path}: {parent} is not a directory")
            break


def check_writable(path: Path, overwrite: bool) -> None:
    """Fail early (before simulating) if the output cannot be written."""
    path = Path(path)
    if path.exists() and not overwrite:
        raise LpsphError(f"output {path} exists; pass --overwrite to replace it")
    check_place(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        probe = path.parent / f".{path.name}.probe"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as e:
        raise LpsphError(f"cannot write output {path}: {e.strerror or e}") from None


def build_dataset(series: dict, attrs: dict, dim: int, convergence=None) -> xr.Dataset:
    time = np.asarray(series["time"], dtype=np.float64)
    coords = {"time": ("step", time, {"units": "s", "long_name": "simulated time at the end "
                                      "of the step"})}
    data = {}
    for name, (units, long_name) in SERIES_VARS.items():
        vals = np.asarray(series.get(name, np.zeros(time.size)))
        vals = vals.astype(np.int32 if name in INT_SERIES else np.float64)
        if name in ENERGY_SERIES and dim == 2:
            units = "J m-1"
        meta = {"units": units, "long_name": long_name}
        if name == "dt_limited":  # CF flags: the limit that set dt
            meta.update(flag_values=np.arange(6, dtype=np.int32),
                        flag_meanings="dt_max velocity force t_end viscous iterations")
        data[name] = ("step", vals, meta)
    for name, (arr, units, long_name) in series.get("_extra", {}).items():
        data[name] = ("step", np.asarray(arr), {"units": units, "long_name": long_name})
    ds = xr.Dataset(data, coords=coords)
    ds = ds.assign_coords(step=("step", np.arange(time.size, dtype=np.int64),
                                {"units": "1", "long_name": "step index"}))
    if convergence:
        steps = np.array([c[0] for c in convergence], dtype=np.int64)
        maxlen = max(len(c[2]) for c in convergence)
        e_mean = np.full((len(convergence), maxlen), np.nan)
        e_max = np.full((len(convergence), maxlen), np.nan)
        for k, (_, _, tr) in enumerate(convergence):
            arr = np.asarray(tr, dtype=np.float64)
            e_mean[k, : len(arr)] = arr[:, 0]
            e_max[k, : len(arr)] = arr[:, 1]
        ds = ds.assign_coords(
            step_sel=("step_sel", steps, {"units": "1", "long_name": "index of the traced step"}),
            iteration=("iteration", np.arange(maxlen, dtype=np.int32),
                       {"units": "1", "long_name": "pressure iteration (0: after prediction)"}),
        )
        ds["convergence_time"] = ("step_sel", np.array([c[1] for c in convergence]),
                                  {"units": "s", "long_name": "start time of the traced step"})
        ds["convergence_mean"] = (("step_sel", "iteration"), e_mean,
                                  {"units": "1", "long_name": "mean density error after each "
                                   "iteration of the traced step"})
        ds["convergence_max"] = (("step_sel", "iteration"), e_max,
                                 {"units": "1", "long_name": "max density error after each "
                                  "iteration of the traced step"})
    ds.attrs = {k: nc_attr(v) for k, v in attrs.items()}
    return ds


def tmp_path(path: Path | str) -> Path:
    """runs/r.nc -> runs/r.nc.tmp: where a file is written until it is complete."""
    path = Path(path)
    return path.with_name(path.name + ".tmp")


def write_tmp(ds: xr.Dataset, path: Path | str) -> Path:
    """Write ``ds`` to ``tmp_path(path)`` and return that name (``os.replace`` it onto
    ``path`` when everything else of the run is written too). A failed write leaves no
    temporary file and raises WriteError."""
    path = Path(path)
    tmp = tmp_path(path)
    enc = {v: {"zlib": True, "complevel": 1} for v in ds.data_vars}
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        ds.to_netcdf(tmp, engine="netcdf4", encoding=enc)
    except (OSError, RuntimeError) as e:  # RuntimeError: the netCDF library's HDF error
        tmp.unlink(missing_ok=True)
        raise write_error(path, e) from None
    return tmp


def write_atomic(ds: xr.Dataset, path: Path | str) -> None:
    """Write ``ds`` to ``path`` through its temporary name (write_tmp), never half-written."""
    os.replace(write_tmp(ds, path), path)
