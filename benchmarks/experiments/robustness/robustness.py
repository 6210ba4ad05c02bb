"""Robustness studies of the shared building blocks (docs/robustness.md): wall models, stop
tests, and a before/after table of the robustness sweeps.

    .venv/bin/python benchmarks/experiments/robustness/robustness.py walls   [--quick] [--threads N]
    .venv/bin/python benchmarks/experiments/robustness/robustness.py stop    [--quick] [--threads N]
    .venv/bin/python benchmarks/experiments/robustness/robustness.py dt      [--quick] [--threads N]
    .venv/bin/python benchmarks/experiments/robustness/robustness.py compare --before DIR [--after DIR]
        [--labels A B]
    .venv/bin/python benchmarks/experiments/robustness/robustness.py summary RUN.nc ...
    .venv/bin/python benchmarks/experiments/robustness/robustness.py render RECORD.jsonl ...
    .venv/bin/python benchmarks/experiments/robustness/robustness.py page [--check] [--out FILE]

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
commit, to benchmarks/records/robustness-<study>-<date>-<commit>.jsonl. render prints every
column of a record. page rewrites the tables of docs/robustness.md from the records: each
table between the markers ``<!-- table NAME -->`` and ``<!-- end table -->`` is replaced by
the rows and columns that PAGE_TABLES names for NAME (--check: exit 1, writing nothing, when a
table differs from its record).
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import platform
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import NamedTuple

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[2]
RECORDS = ROOT / "benchmarks" / "records"
PAGE = ROOT / "docs" / "robustness.md"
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


class PageTable(NamedTuple):
    """One table of docs/robustness.md: the rows of ``record`` (a file in benchmarks/records/)
    whose columns hold one of the listed values for every key of ``where``, showing
    ``columns`` in that order; ``notes``: the reasons of the runs that did not complete, under
    the table (without the step and time the reason starts with). Columns a record's rows do
    not carry: ``spec``, the spec folder of a summary record's run file
    (results/runs/SPEC/ID.nc; empty for a single run), and ``run``, the row's label or,
    without one, its file name."""

    record: str
    columns: tuple[str, ...]
    where: tuple[tuple[str, tuple], ...] = ()
    notes: bool = False


_INCOMPRESSIBLE_FLOWS = ("dam_break_2d_pcisph", "dam_break_2d_ilpsph", "water_drop_3d_pcisph",
                         "water_drop_3d_ilpsph")
_FLOW = ("status", "t_final", "it_per_step", "err_max", "stalled", "penetrations")

PAGE_TABLES = {
    "walls-rest-wcsph": PageTable(
        "robustness-walls-2026-12-15-d6f7aa1.jsonl",
        ("wall", "alpha", "status", "t_final", "ke_max", "ke_last_quarter", "floor_ratio",
         "corner_ratio"), (("case", ("rest_wcsph",)),)),
    "walls-rest-incompressible": PageTable(
        "robustness-walls-2026-12-15-d6f7aa1.jsonl",
        ("case", "wall", "status", "it_per_step", "floor_ratio", "corner_ratio"),
        (("case", ("rest_pcisph", "rest_ilpsph")),)),
    "walls-flows": PageTable(
        "robustness-walls-2026-12-15-d6f7aa1.jsonl", ("case", "wall") + _FLOW,
        (("case", _INCOMPRESSIBLE_FLOWS),)),
    "stop": PageTable(
        "robustness-stop-2026-12-15-2b7b802.jsonl",
        ("case", "error_norm", "stall", "it_per_step", "err_max", "stalled", "hit_cap",
         "penetrations")),
    "dt": PageTable(
        "robustness-dt-2026-12-15-068d037.jsonl",
        ("solver", "cfl_velocity", "status", "wall_s", "it_per_step", "err_max", "dt_mean",
         "stalled", "penetrations")),
    "density": PageTable(
        "robustness-compare-2026-12-15-9516988.jsonl",
        ("solver", "density", "wall_model", "status", "t_final", "it_per_step", "err_max_mean",
         "err_max", "lost", "penetrations", "front_rms"),
        (("experiment", ("robustness_2d",)),), notes=True),
    "wall-layers": PageTable(
        "robustness-summary-wall-layers-2026-12-18-9932ab5.jsonl",
        ("file", "n_boundary", "status", "lost", "lost_through_wall", "penetrations")),
    "lp-walls": PageTable(
        "robustness-summary-lp-walls-2026-12-18-62e35fc.jsonl",
        ("file", "status", "t_final", "lost", "lost_through_wall", "penetrations"), notes=True),
    "table1-clamp": PageTable(
        "robustness-summary-table1-clamp-outer-layer-2026-12-18-71686c5.jsonl",
        ("run", "status", "t_final", "err_max", "lost", "lost_through_wall", "penetrations",
         "clamps", "clamp_energy"), (("spec", ("table1",)),), notes=True),
    "done-when": PageTable(
        "robustness-summary-full-size-clamp-2026-12-18-77ac0fd.jsonl",
        ("spec", "run", "status", "t_final", "it_per_step", "err_max", "stalled", "lost",
         "lost_through_wall", "penetrations"),
        (("spec", ("fig2", "fig5", "table2", "table2_3d", "")),), notes=True),
}

_BEGIN = re.compile(r"^<!-- table (\S+) -->$")
_END = "<!-- end table -->"


def _record_rows(path: Path) -> list[dict]:
    """A record's rows, each with ``spec`` and ``run`` (see PageTable) added."""
    lines = [json.loads(x) for x in path.read_text().splitlines() if x.strip()]
    meta, rows = lines[0]["meta"], lines[1:]
    files = meta.get("args", {}).get("records") or []
    if meta.get("study") != "summary" or len(files) != len(rows):
        files = [""] * len(rows)
    out = []
    for r, f in zip(rows, files, strict=True):
        p = Path(f)
        spec = p.parent.name if f and p.parent.parent.name == "runs" else ""
        out.append({**r, "spec": spec, "run": r.get("label") or r.get("file", "")})
    return out


def _cell(v) -> str:
    if v is None:
        return "n/a"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.3g}"
    return str(v)


def render_table(t: PageTable, records: Path = RECORDS) -> str:
    """The markdown of one page table, under the name of its record."""
    path = records / t.record
    if not path.is_file():
        raise SystemExit(f"error: record {path} not found")
    rows = [r for r in _record_rows(path) if all(r.get(k) in vals for k, vals in t.where)]
    if not rows:
        raise SystemExit(f"error: no row of {t.record} matches {dict(t.where)}")
    missing = [c for c in t.columns if c not in rows[0]]
    if missing:
        raise SystemExit(f"error: {t.record} has no column {', '.join(missing)}")
    out = [f"Record: `{t.record}`", "", "| " + " | ".join(t.columns) + " |",
           "|" + "---|" * len(t.columns)]
    out += ["| " + " | ".join(_cell(r[c]) for c in t.columns) + " |" for r in rows]
    if t.notes:  # the reason without its "step N, t = T s: " (t_final is a column)
        why = [f"- {r['run'] or r.get('solver', '')}"
               f"{' ' + str(r['version']) if 'version' in r else ''}: "
               f"{re.sub(r'^step [0-9]+, t = [^:]*: ', '', r['reason'])}"
               for r in rows if r.get("reason")]
        out += [""] + why if why else []
    return "\n".join(out)


def render_page(text: str, tables: dict | None = None, records: Path = RECORDS) -> str:
    """``text`` with every table between its markers rendered again from its record. Every
    table of ``tables`` (default PAGE_TABLES) must appear exactly once."""
    tables = PAGE_TABLES if tables is None else tables
    lines = text.split("\n")
    out, seen, i = [], [], 0
    while i < len(lines):
        m = _BEGIN.match(lines[i])
        out.append(lines[i])
        i += 1
        if not m:
            continue
        name = m.group(1)
        if name not in tables:
            raise SystemExit(f"error: the page names table '{name}', which PAGE_TABLES does not "
                             f"define; defined: {', '.join(tables)}")
        if name in seen:
            raise SystemExit(f"error: table '{name}' appears twice on the page")
        seen.append(name)
        while i < len(lines) and lines[i] != _END:
            if _BEGIN.match(lines[i]):
                break
            i += 1
        if i == len(lines) or lines[i] != _END:
            raise SystemExit(f"error: table '{name}' has no '{_END}' line")
        out += [render_table(tables[name], records), _END]
        i += 1
    absent = [n for n in tables if n not in seen]
    if absent:
        raise SystemExit(f"error: the page lacks the tables {', '.join(absent)}")
    return "\n".join(out)


def page(path: Path = PAGE, check: bool = False, out: Path | None = None) -> int:
    """Render the page's tables from the records; with ``check`` only compare (1: stale)."""
    if not path.is_file():
        raise SystemExit(f"error: page {path} not found")
    text = path.read_text()
    new = render_page(text)
    if check:
        if new != text:
            print(f"{path}: its tables differ from the records; run "
                  "python benchmarks/experiments/robustness/robustness.py page")
            return 1
        print(f"{path}: every table equals its record")
        return 0
    target = out or path
    target.write_text(new)
    print(f"wrote {target} ({len(new.encode())} bytes, {len(PAGE_TABLES)} tables)")
    return 0


def _record(study, rows, wall, args, name=None, prefix="robustness"):
    """Write benchmarks/records/PREFIX-STUDY[-NAME]-DATE-COMMIT.jsonl: a meta line (study,
    date, commit, machine, versions, wall time, arguments), then one line per row."""
    import numba

    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=HERE, text=True,
                                capture_output=True).stdout.strip() or "unknown"
    except OSError:
        commit = "unknown"
    day = datetime.date.today().isoformat()
    stem = f"{study}-{name}" if name else study
    path = RECORDS / f"{prefix}-{stem}-{day}-{commit}.jsonl"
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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("study", choices=("walls", "stop", "dt", "compare", "summary", "render",
                                      "page"))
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
    ap.add_argument("--check", action="store_true",
                    help="page: exit 1 when a table of the page differs from its record; write nothing")
    ap.add_argument("--page", type=Path, default=PAGE,
                    help="page: the page whose tables are rendered (default: docs/robustness.md)")
    ap.add_argument("--out", type=Path, default=None,
                    help="page: write the rendered page here instead of over --page")
    a = ap.parse_args(argv)
    if a.study == "page":
        return page(a.page, a.check, a.out)
    t0 = time.perf_counter()
    if a.study == "render":  # a record's rows as the markdown the study printed
        for rec in a.records:
            lines = [json.loads(x) for x in rec.read_text().splitlines() if x.strip()]
            meta = lines[0]["meta"]
            print(f"`{rec.as_posix()}`: study {meta['study']}, commit {meta['commit']}, "
                  f"{meta['date']}, {meta['machine']}, Python {meta['python']}, numba "
                  f"{meta['numba']}, {meta['wall_seconds']} s\n")
            print(_markdown(lines[1:]) + "\n")
        return 0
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
    return 0


if __name__ == "__main__":
    sys.exit(main())
