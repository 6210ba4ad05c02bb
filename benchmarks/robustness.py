"""Robustness studies of the shared building blocks (docs/robustness.md): wall models, stop
tests, and a before/after table of the robustness sweeps.

    .venv/bin/python benchmarks/robustness.py walls   [--quick] [--threads N]
    .venv/bin/python benchmarks/robustness.py stop    [--quick] [--threads N]
    .venv/bin/python benchmarks/robustness.py dt      [--quick] [--threads N]
    .venv/bin/python benchmarks/robustness.py compare --before DIR [--after DIR] [--labels A B]
    .venv/bin/python benchmarks/robustness.py summary RUN.nc ...
    .venv/bin/python benchmarks/robustness.py render RECORD.jsonl ...

walls: each wall model (adami, akinci, mirrored) on a resting tank without damping (kinetic
energy over 2 s, WCSPH), the floor row's pressure against rho0 g z and the corner pressure
(PCISPH and i-LPSPH at rest), the old corner wind-up case (PCISPH, fixed dt 1e-3 s, max
test without the stall exit, 2D dam break) and iterations per step on the 2D dam break and
the 14k water drop. stop: the stop tests (max, mean, mean_max; with and without the stall
exit) on the 2D dam break and the 14k water drop. dt: the velocity limit C of the adaptive
time step on the 2D dam break. compare: the robustness_2d and
robustness_3d sweeps (experiments/) of two results directories side by side: status,
iterations per step, mean and max error, mean dt, wall time, particles lost, wall
penetrations and the Koshizuka & Oka surge-front RMS (2D).

Each study prints a markdown table and appends its rows, with the machine, versions and
commit, to benchmarks/records/robustness-<study>-<date>-<commit>.jsonl.
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import platform
import subprocess
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
RHO0, G = 1000.0, 9.81


def _run(scene, params, threads=None):
    from lpsph.inputs.config import resolve
    from lpsph.run.simulate import simulate

    cfg = resolve(scene, {k: v for k, v in params.items()})
    return simulate(cfg, None, threads=threads)


def _floor_and_corner(r):
    """(floor-row p / rho0 g depth, max corner p / rho0 g depth) of a resting tank."""
    st = r.state
    if st.n == 0:
        return math.nan, math.nan
    dx = st.fluid.dx
    y = st.x[:, 1]
    depth = y.max() + 0.5 * dx - y
    floor = y < y.min() + 0.5 * dx
    fr = float(st.p[floor].mean() / (RHO0 * G * depth[floor].mean()))
    x = st.x[:, 0]
    corner = floor & ((x < x.min() + 1.5 * dx) | (x > x.max() - 1.5 * dx))
    cr = float((st.p[corner] / (RHO0 * G * depth[corner])).max()) if corner.any() else math.nan
    return fr, cr


def _series_stats(r):
    ds = r.dataset
    it = ds["iterations"].values
    return dict(status=r.status, t_final=r.t, steps=r.steps, wall_s=round(r.wall_seconds, 1),
                it_per_step=float(it.mean()) if it.size else math.nan,
                err_mean=float(ds["density_error_mean"].values.mean()) if it.size else math.nan,
                err_max=float(ds["density_error_max"].values.max()) if it.size else math.nan,
                dt_mean=float(ds["dt"].values.mean()) if it.size else math.nan,
                stalled=int(ds["stalled"].values.sum()),
                hit_cap=int(ds["hit_max_iterations"].values.sum()),
                lost=int(r.attrs["particles_lost"]),
                lost_through_wall=int(r.attrs["particles_lost_through_wall"]),
                penetrations=int(r.attrs["wall_penetrations"]))


def walls(quick=False, threads=None):
    rows = []
    models = ("adami", "akinci", "mirrored")
    t_rest = 0.5 if quick else 2.0
    for wm in models:
        for alpha in (0.0, 0.02):
            r = _run("hydrostatic_2d", dict(solver="wcsph", alpha=alpha, wall_pressure=wm,
                                            t_end=t_rest), threads)
            ke = r.dataset["kinetic_energy"].values
            fr, cr = _floor_and_corner(r)
            rows.append(dict(case="rest_wcsph", wall=wm, alpha=alpha, status=r.status,
                             t_final=r.t, ke_max=float(ke.max()),
                             ke_last_quarter=float(ke[3 * len(ke) // 4:].mean()),
                             floor_ratio=fr, corner_ratio=cr))
    for solver in ("pcisph", "ilpsph"):
        for wm in models:
            r = _run("hydrostatic_2d", dict(solver=solver, wall_pressure=wm,
                                            t_end=0.25 if quick else 1.0), threads)
            fr, cr = _floor_and_corner(r)
            it = r.dataset["iterations"].values
            rows.append(dict(case=f"rest_{solver}", wall=wm, status=r.status, t_final=r.t,
                             it_per_step=float(it[len(it) // 2:].mean()), floor_ratio=fr,
                             corner_ratio=cr))
    for wm in models:  # the corner wind-up case: the max test with and without the stall exit
        for solver, stall in (("pcisph", 0), ("pcisph", 10), ("ilpsph", 0), ("ilpsph", 10)):
            r = _run("dam_break_2d", dict(solver=solver, wall_pressure=wm, stall_iterations=stall,
                                          t_end=0.5 if quick else 2.0,
                                          resolution="0.5" if quick else "1"), threads)
            rows.append(dict(case=f"windup_{solver}", wall=wm, stall=stall, **_series_stats(r)))
    for scene, res, t_end in (("dam_break_2d", "1", 2.0), ("water_drop_3d", "0.5", 0.5)):
        for solver in ("pcisph", "ilpsph"):
            for wm in models:
                r = _run(scene, dict(solver=solver, wall_pressure=wm,
                                     t_end=t_end / 4 if quick else t_end,
                                     resolution="0.5" if quick and scene == "dam_break_2d"
                                     else ("0.33" if quick else res)), threads)
                rows.append(dict(case=f"{scene}_{solver}", wall=wm, **_series_stats(r)))
    return rows


def stop(quick=False, threads=None):
    rows = []
    tests = (("max", 10), ("max", 5), ("max", 3), ("max", 0), ("mean", 10), ("mean_max", 10))
    for scene, res, t_end in (("dam_break_2d", "1", 2.0), ("water_drop_3d", "0.5", 0.5)):
        for solver in ("pcisph", "ilpsph"):
            for norm, stall in tests:
                r = _run(scene, dict(solver=solver, error_norm=norm, stall_iterations=stall,
                                     t_end=t_end / 4 if quick else t_end,
                                     resolution=("0.5" if scene == "dam_break_2d" else "0.33")
                                     if quick else res), threads)
                rows.append(dict(case=f"{scene}_{solver}", error_norm=norm, stall=stall,
                                 **_series_stats(r)))
    return rows


def dt_limits(quick=False, threads=None):
    """The velocity limit C of dt <= C h / |v|max on the 2D dam break, 4 s, dt_max 1e-3 s
    (5e-4 s for LPSPH)."""
    rows = []
    cases = (("pcisph", (0.2, 0.3, 0.4, 0.5)), ("ilpsph", (0.2, 0.3, 0.4, 0.5)),
             ("lpsph", (0.05, 0.1, 0.2, 0.3)))
    for solver, cs in cases:
        for c in cs:
            r = _run("dam_break_2d", dict(solver=solver, cfl_velocity=c,
                                          t_end=1.0 if quick else 4.0,
                                          resolution="0.5" if quick else "1"), threads)
            rows.append(dict(solver=solver, cfl_velocity=c, **_series_stats(r),
                             front_rms=_front_rms(r.dataset)))
    return rows


def summary(files):
    """One row per run file: scene, size, status, iterations, errors, dt, stalled and capped
    steps, lost particles, wall penetrations, wall clamp events and the kinetic energy the
    clamp removed [J; J/m in 2D]."""
    import xarray as xr

    rows = []
    for f in files:
        with xr.open_dataset(f) as ds:
            ds = ds.load()
        a = ds.attrs
        it = ds["iterations"].values
        rows.append(dict(
            file=Path(f).name, label=a.get("label", ""), scene=a["scene"], n_fluid=int(a["n_fluid"]),
            n_boundary=int(a["n_boundary"]), solver=a["solver"],
            alpha=json.loads(a["spec"])["params"].get("alpha"), wall_pressure=a.get("wall_pressure"),
            threads=int(a["threads"]), status=a["status"], t_final=float(a["t_final"]),
            steps=int(a["steps"]), wall_s=round(float(a["wall_seconds"]), 1),
            it_per_step=float(it.mean()) if it.size else math.nan,
            err_mean=float(ds["density_error_mean"].values.mean()),
            err_max=float(ds["density_error_max"].values.max()),
            dt_mean=float(ds["dt"].values.mean()), stalled=int(ds["stalled"].values.sum()),
            steps_at_cap=int(ds["hit_max_iterations"].values.sum()),
            lost=int(a["particles_lost"]),
            lost_through_wall=a.get("particles_lost_through_wall", "not counted"),
            penetrations=int(a["wall_penetrations"]),
            clamps=a.get("wall_clamps", "not counted"),
            clamp_energy=a.get("clamp_energy_removed", "not counted"),
            reason=a.get("status_reason", "")))
    return rows


def _front_rms(ds):
    from lpsph.studies.validate import front_metrics, load_experiment

    if "front_position" not in ds:
        return math.nan
    a = float(ds.attrs["scene_column_width"])
    rms, *_ = front_metrics(ds["time"].values, ds["front_position"].values, a, load_experiment())
    return rms


def compare(before: Path, after: Path, labels=("before", "after")):
    from lpsph.pipeline.tables import collect

    rows = []
    for exp in ("robustness_2d", "robustness_3d"):
        for tag, d in zip(labels, (before, after), strict=True):
            for r in collect(d, exp):
                ds, a = r.ds, r.attrs
                it = ds["iterations"].values
                rows.append(dict(
                    experiment=exp, version=tag, solver=a["solver"], status=a["status"],
                    t_final=float(a["t_final"]), steps=int(a["steps"]),
                    it_per_step=float(it.mean()) if it.size else math.nan,
                    err_mean=float(ds["density_error_mean"].values.mean()),
                    err_max_mean=float(ds["density_error_max"].values.mean()),
                    err_max=float(ds["density_error_max"].values.max()),
                    dt_mean=float(ds["dt"].values.mean()),
                    wall_s=float(a["wall_seconds"]), lost=int(a.get("particles_lost", 0)),
                    lost_through_wall=a.get("particles_lost_through_wall", "not counted"),
                    penetrations=a.get("wall_penetrations", "not counted"),
                    wall_model=a.get("wall_pressure", "akinci"), density=r.params.get("density"),
                    front_rms=_front_rms(ds) if exp.endswith("2d") else math.nan,
                    reason=a.get("status_reason", "")))
    order = {"wcsph": 0, "pcisph": 1, "ilpsph": 2, "lpsph": 3}
    rows.sort(key=lambda r: (r["experiment"], order.get(r["solver"], 9), r["version"] != labels[0]))
    return rows


def _markdown(rows) -> str:
    """One markdown table per run of rows with the same columns."""
    groups = []
    for r in rows:
        if groups and list(groups[-1][0]) == list(r):
            groups[-1].append(r)
        else:
            groups.append([r])
    return "\n\n".join(_table(g) for g in groups) if groups else "(no rows)"


def _table(rows) -> str:
    keys = [k for k in rows[0] if k != "reason"]

    def fmt(v):
        if isinstance(v, float):
            return "nan" if math.isnan(v) else f"{v:.4g}"
        return str(v)

    out = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    out += ["| " + " | ".join(fmt(r.get(k, "")) for k in keys) + " |" for r in rows]
    notes = [f"- {r['solver']} {r.get('version', r.get('file', ''))}: {r['reason']}"
             for r in rows if r.get("reason")]
    return "\n".join(out + ([""] + notes if notes else []))


def _record(study, rows, wall, args, name=None):
    import numba

    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=HERE, text=True,
                                capture_output=True).stdout.strip() or "unknown"
    except OSError:
        commit = "unknown"
    day = datetime.date.today().isoformat()
    stem = f"{study}-{name}" if name else study
    path = HERE / "records" / f"robustness-{stem}-{day}-{commit}.jsonl"
    path.parent.mkdir(exist_ok=True)
    meta = dict(study=study, date=day, commit=commit, machine=platform.machine(),
                processor=platform.processor(), python=platform.python_version(),
                numpy=np.__version__, numba=numba.__version__, wall_seconds=round(wall, 1),
                args=args)
    with open(path, "w") as f:
        f.write(json.dumps({"meta": meta}) + "\n")
        for r in rows:
            f.write(json.dumps(r, default=str) + "\n")
    return path


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("study", choices=("walls", "stop", "dt", "compare", "summary", "render"))
    ap.add_argument("records", nargs="*", type=Path,
                    help="render: record files (.jsonl); summary: run files (.nc)")
    ap.add_argument("--quick", action="store_true", help="reduced sizes and times")
    ap.add_argument("--name", default=None,
                    help="summary: a name for the record, robustness-summary-NAME-<date>-<commit>")
    ap.add_argument("--threads", type=int, default=None, help="numba threads (default: all)")
    ap.add_argument("--before", type=Path, help="compare: results directory of the old code")
    ap.add_argument("--after", type=Path, default=Path("results"),
                    help="compare: results directory of the new code (default: results)")
    ap.add_argument("--labels", nargs=2, default=("before", "after"),
                    help="compare: the names of the two directories' rows (default: before after)")
    a = ap.parse_args()
    t0 = time.perf_counter()
    if a.study == "render":  # a record's rows as the markdown the study printed
        for rec in a.records:
            lines = [json.loads(x) for x in rec.read_text().splitlines() if x.strip()]
            meta = lines[0]["meta"]
            print(f"`{rec.as_posix()}`: study {meta['study']}, commit {meta['commit']}, "
                  f"{meta['date']}, {meta['machine']}, Python {meta['python']}, numba "
                  f"{meta['numba']}, {meta['wall_seconds']} s\n")
            print(_markdown(lines[1:]) + "\n")
        return
    if a.study == "walls":
        rows = walls(a.quick, a.threads)
    elif a.study == "stop":
        rows = stop(a.quick, a.threads)
    elif a.study == "dt":
        rows = dt_limits(a.quick, a.threads)
    elif a.study == "summary":
        rows = summary(a.records)
    else:
        if a.before is None:
            ap.error("compare needs --before DIR")
        rows = compare(a.before, a.after, tuple(a.labels))
    wall = time.perf_counter() - t0
    print(_markdown(rows))
    if not a.quick:
        args = {k: [str(x) for x in v] if isinstance(v, list) else
                (str(v) if isinstance(v, Path) else v) for k, v in vars(a).items()}
        print(f"\nrecord: {_record(a.study, rows, wall, args, a.name)}")
    print(f"{len(rows)} rows in {wall:.0f} s wall")


if __name__ == "__main__":
    main()
