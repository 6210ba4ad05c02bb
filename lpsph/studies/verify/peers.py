"""The verification cases side by side with PySPH: its output files read without PySPH, and
measured the way ours are (docs/peers-verification.md).

``benchmarks/peers/run_peers.py --cases drop,tg`` runs PySPH's own examples
(``pysph.examples.elliptical_drop``, ``pysph.examples.taylor_green``) at their defaults in
the peers' environment, keeps their first and last output files, and measures them here:

* elliptical drop: b from the second moments of the positions relative to PySPH's own t = 0
  positions (``lpsph.studies.verify.elliptical_drop.measure``, the same as for our runs),
  against the exact b(t) at the file's time;
* Taylor–Green vortex: E(t) / E(0) = sum_i |v_i|^2 / sum_i |v_i(0)|^2 (equal masses), against
  exp(-16 pi^2 nu t / L^2) (``taylor_green_energy_ratio``).

PySPH's npz output (``pysph.solver.utils.dump``, file version 2): ``version`` (2),
``solver_data`` (a pickled dict with ``t``, ``dt``, ``count``) and ``particles`` (a pickled
dict: array name -> {"arrays": {property: ndarray}, ...}). ``read_pysph_npz`` reads it with
numpy alone.

The record (``write_csv``): one row per code, case and solver or scheme (``COLUMNS``), the
versions and settings in '#' comment lines first.
"""

from __future__ import annotations

import math
import os
import platform
import re
import time
from pathlib import Path

import numpy as np

from lpsph import LpsphError
from lpsph.studies.verify import elliptical_drop as ed

TG_T_END = 0.5  # [s] the Taylor–Green vortex's verification time (docs/verification.md, Goals)
TG_NU = 0.01  # [m^2/s] Re = U L / nu = 100 at U = 1 m/s, L = 1 m
TG_SCENE = "taylor_green_2d"  # our scene of the case: its rows run once it is registered

COLUMNS = ("code", "case", "solver", "threads", "status", "dx_m", "h_m", "n_particles", "steps", "t_s",
           "wall_s", "compile_s", "measured", "exact", "error_pct", "version", "reason")


def read_pysph_npz(path: Path | str) -> dict:
    """PySPH's npz output file: {"t": [s], "count": steps, "dt": [s], "arrays": {name:
    {property: ndarray}}}. Raises ValueError for a file of another kind or version."""
    with np.load(path, allow_pickle=True) as data:
        if "version" not in data.files or "particles" not in data.files:
            raise ValueError(f"{path}: not a PySPH output file (no 'version'/'particles')")
        version = int(data["version"])
        if version != 2:
            raise ValueError(f"{path}: PySPH output version {version}, only 2 is read")
        solver = data["solver_data"].item()
        particles = data["particles"].item()
    arrays = {}
    for name, entry in particles.items():
        props = entry.get("arrays", entry)
        arrays[name] = {k: np.asarray(v) for k, v in props.items()}
    return {"t": float(solver.get("t", math.nan)), "dt": float(solver.get("dt", math.nan)),
            "count": int(solver.get("count", -1)), "arrays": arrays}


def _iteration(path: Path) -> int:
    m = re.search(r"_(\d+)\.npz$", path.name)
    return int(m.group(1)) if m else -1


def pysph_output_files(directory: Path | str, fname: str) -> list[Path]:
    """PySPH's output files ``<fname>_<iteration>.npz`` in ``directory``, by iteration."""
    files = [p for p in Path(directory).glob(f"{fname}_*.npz") if _iteration(p) >= 0]
    return sorted(files, key=_iteration)


def positions(arrays: dict, name: str = "fluid") -> np.ndarray:
    """(n, 2) positions [m] of a particle array of a PySPH file."""
    a = arrays[name]
    return np.column_stack([a["x"], a["y"]])


def velocities(arrays: dict, name: str = "fluid") -> np.ndarray:
    """(n, 2) velocities [m/s] (u, v) of a particle array of a PySPH file."""
    a = arrays[name]
    return np.column_stack([a["u"], a["v"]])


def drop_measure(first: dict, last: dict, dx: float, radius: float = 1.0,
                 strain_rate: float = 100.0, name: str = "fluid") -> dict:
    """Our elliptical-drop measure (``elliptical_drop.measure``) of two PySPH files read by
    ``read_pysph_npz``: b relative to the first file's positions (t = 0), at the last file's
    time; the error of b in %."""
    if first["t"] != 0.0:
        raise ValueError(f"the first output is at t = {first['t']} s, not 0")
    return ed.measure(positions(first["arrays"], name), positions(last["arrays"], name), dx,
                      radius, last["t"], strain_rate)


def taylor_green_exact_ratio(t: float, nu: float = TG_NU, length: float = 1.0) -> float:
    """E(t) / E(0) = exp(-16 pi^2 nu t / L^2) of the 2D Taylor–Green vortex (t [s], nu
    [m^2/s], L [m]; the velocity decays as exp(-8 pi^2 nu t / L^2))."""
    return math.exp(-16.0 * math.pi**2 * nu * t / length**2)


def energy_ratio(v0: np.ndarray, v: np.ndarray) -> float:
    """sum_i |v_i|^2 / sum_i |v0_i|^2: the kinetic-energy ratio of equal-mass particles."""
    return float((np.asarray(v) ** 2).sum() / (np.asarray(v0) ** 2).sum())


def taylor_green_measure(v0: np.ndarray, v: np.ndarray, t: float, nu: float = TG_NU,
                         length: float = 1.0) -> dict:
    """E(t)/E(0) from the particle velocities against the exact ratio; the error in %."""
    r = energy_ratio(v0, v)
    ex = taylor_green_exact_ratio(t, nu, length)
    return {"energy_ratio": r, "energy_ratio_exact": ex, "error_pct": 100.0 * (r / ex - 1.0)}


def lpsph_version() -> str:
    """This package's version and source commit, e.g. "0.4.0 (f6a63b8)"."""
    from importlib.metadata import PackageNotFoundError, version

    from lpsph.run.provenance import source_commit

    try:
        ver = version("lpsph")
    except PackageNotFoundError:  # the source tree only
        ver = "?"
    return f"{ver} ({source_commit()})"


def write_csv(rows: list[dict], path: Path | str, settings: dict) -> Path:
    """The rows as CSV (COLUMNS; a missing key is empty), with the machine, the commit and
    the settings in '#' comment lines first; through a temporary file."""
    from lpsph.run.provenance import source_commit, write_record_csv

    head = {"generated_by": "benchmarks/peers/run_peers.py --cases drop,tg",
            "commit": source_commit(), "date": time.strftime("%Y-%m-%dT%H:%M:%S"),
            "host": platform.node(), "cpu_count": os.cpu_count(),
            "python": platform.python_version(), "numpy": np.__version__}
    return write_record_csv(path, {**head, **settings}, COLUMNS, rows)


def record_path(directory: Path | str) -> Path:
    """``<directory>/peers-verification-<date>-<commit>[-k].csv``, a name no record has yet
    (``provenance.new_record_path``)."""
    from lpsph.run.provenance import new_record_path

    return new_record_path(directory, "peers-verification", ".csv")


def read_csv(path: Path | str) -> list[dict]:
    """The rows of a record written by ``write_csv`` (its comment lines skipped)."""
    from lpsph.run.provenance import read_record_csv

    return read_record_csv(path)


def _f(v, spec=".4g"):
    try:
        return format(float(v), spec)
    except (TypeError, ValueError):
        return "-"


def markdown(rows: list[dict]) -> str:
    """The record's rows as a markdown table; a run that did not complete shows where it
    stopped and why, not its measurement (never a statistic of a failed run)."""
    head = ("| code | case | solver / scheme | status | dx [m] | particles | steps | t [s] | "
            "wall [s] | measured | exact | error [%] |")
    lines = [head, "|" + "---|" * 12]
    for r in rows:
        st = r.get("status", "") + (f": {r['reason']}" if r.get("reason") else "")
        if r.get("status") != "complete":
            r = {**r, "measured": None, "error_pct": None}
        lines.append(
            f"| {r['code']} | {r['case']} | {r['solver']} | {st} | {_f(r.get('dx_m'))} | "
            f"{r.get('n_particles') or '-'} | {r.get('steps') or '-'} | {_f(r.get('t_s'))} | "
            f"{_f(r.get('wall_s'), '.3g')} | {_f(r.get('measured'), '.6g')} | "
            f"{_f(r.get('exact'), '.6g')} | {_f(r.get('error_pct'), '.3g')} |")
    return "\n".join(lines) + "\n"


def ours_drop(solver: str, resolution: str = "1", outdir: Path | str = ".",
              threads=1) -> dict:
    """Our elliptical drop by one solver at its defaults (``elliptical_drop.run_drop``), its
    kernels compiled or loaded before the run (``simulate(warm=True)``), so ``wall_s`` (the
    run file's ``wall_seconds``) leaves compilation out; a record row."""
    from lpsph.inputs import registry

    label = registry.record(solver).label
    row, _ = ed.run_drop(label, {"solver": solver}, resolution, Path(outdir), threads=threads,
                         warm=True)
    return {"code": "lpsph", "case": "elliptical_drop", "solver": solver,
            "status": row["status"], "dx_m": row["dx"], "h_m": row["h"],
            "n_particles": row["n"], "steps": row["steps"], "t_s": row["t"],
            "wall_s": row["wall_s"], "compile_s": row["warmup_s"], "measured": row["b"],
            "exact": row["b_exact"], "error_pct": row["b_error_pct"]}


def ours_taylor_green(solver: str, resolution: str = "1", outdir: Path | str = ".",
                      threads=1, t_end: float = TG_T_END, nu: float = TG_NU,
                      scene: str = TG_SCENE) -> dict:
    """Our Taylor–Green vortex by one solver at its defaults to ``t_end``: E(t)/E(0) from
    the particle velocities (equal masses) against exp(-16 pi^2 nu t); a record row. Until
    the scene ``scene`` is registered, a row with status ``not run`` saying so."""
    from lpsph.inputs.scenes import SCENES

    row = {"code": "lpsph", "case": "taylor_green", "solver": solver}
    if scene not in SCENES:
        return {**row, "status": "not run", "reason": f"no scene {scene} registered"}
    from lpsph.inputs.config import resolve
    from lpsph.run.simulate import Outputs, simulate

    cfg = resolve(scene, {"solver": solver, "resolution": resolution, "t_end": t_end})
    sc = SCENES[scene].make(resolution, **cfg.scene_params)
    out = Path(outdir) / f"taylor_green_{solver}_r{resolution}.nc"
    try:
        r = simulate(cfg, Outputs(out, overwrite=True), threads=threads, warm=True)
    except LpsphError as e:  # a solver that refuses the scene (LPSPH's periodic images)
        return {**row, "status": "refused", "reason": str(e)}
    m = taylor_green_measure(sc.v_fluid, np.asarray(r.state.v)[:, :2], r.t, nu)
    attrs = r.dataset.attrs
    return {**row, "status": r.status, "reason": r.reason, "dx_m": sc.dx, "h_m": sc.h,
            "n_particles": sc.n_fluid, "steps": r.steps, "t_s": r.t,
            "wall_s": float(attrs.get("wall_seconds", math.nan)),
            "compile_s": float(attrs.get("warmup_seconds", math.nan)),
            "measured": m["energy_ratio"], "exact": m["energy_ratio_exact"],
            "error_pct": m["error_pct"]}
