"""The readings study: which reading of the paper's open choices reproduces which claim.

The runs are those of ``experiments/readings.toml`` (results/runs/readings/: the Table 1 and
Table 2 2D rows) and ``experiments/readings_3d.toml`` (results/runs/readings_3d/: the Table 2
3D rows), each under one reading, a set of open choices moved away from the defaults. A run
belongs to a reading when each reading axis that enters its solver has the reading's value
(or, where the reading does not name it, the default of the run's scene), so a run shared by
several readings (WCSPH under an LPSPH-only choice, the 3D runs at h = dx under h_over_dx = 1)
is counted in each. Per reading, Table 1 and
Table 2 are built from its runs exactly as ``lpsph table`` builds them, and the claims are
judged by ``lpsph.pipeline.claims.claims``: one logic for the report and the readings.

The density-error definition needs no runs (both are recorded): the readings in ABS_READINGS
are listed a second time with Table 1 read as |rho - rho0| (error = abs). WCSPH's time step
is a reading too (axis wcsph_dt): "paper" for a run held at the dt the paper's Table 2
publishes for its scene, so the speed-ups, ratios to WCSPH's run time, show how much they
rest on it.

Each readings row shows, beside the verdicts, the measured errors of the runs whose
iterations are compared and how many of the reading's runs carry clamp events, stalled steps
or steps at max_iterations (a verdict resting on one is marked *); ``readings_runs_table``
lists every run of the study once with what it rests on.

The linear stiffness kappa/delta (LPSPH's dp/drho over PCISPH's delta), the largest
eigenvalue of one correction and the critical particle radius of each reading come from
``lpsph.solvers.stability`` for the i-LPSPH row (lmax 0), on the lattice of the runs' dx and h.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from lpsph import LpsphError
from lpsph.inputs.paper import paper_number
from lpsph.inputs.registry import names, param_index
from lpsph.inputs.scenes import SCENES, build_scene
from lpsph.pipeline.claims import SAME_ACCURACY, claims, same_accuracy, trend_rows
from lpsph.pipeline.tables import (
    MEASURED,
    NA,
    NOT_RECORDED,
    RUN_COLUMNS,
    TABLE2_CASES,
    Run,
    collect,
    failed_text,
    flags,
    run_green,
    run_quality,
    table1,
    table2,
)
from lpsph.solvers.stability import reading_summary

EXPERIMENTS = ("readings", "readings_3d", "readings_protocols")
TABLE1_SCENE = "dam_break_2d"  # Table 1 is the 2D dam break
# the paper's methods (the readings are of the paper's claims), those with an lmax
ALL = names(paper=True)
LP = names(paper=True, takes_lmax=True)


@dataclass(frozen=True)
class Axis:
    """One open choice: the parameter, the solvers it enters, and (green) the rows it enters;
    read: the value of a run where it is not the run's parameter (a time-step protocol)."""

    name: str
    param: str
    solvers: tuple
    lmax0_only: bool = False  # green: the lmax > 0 rows name their Green's function themselves
    read: object = None  # callable(Run) -> value, with the default DEFAULT_PROTOCOL

    def enters(self, r: Run) -> bool:
        if r.params["solver"] not in self.solvers:
            return False
        return not self.lmax0_only or str(r.params.get("lmax", "0")) == "0"

    def value(self, r: Run):
        if self.read is not None:
            return self.read(r)
        if self.param == "green":
            return run_green(r)
        return r.params.get(self.param, self.default(r))

    def default(self, r: Run):
        if self.read is not None:
            return "auto" if self.name == "wcsph_dt" else DEFAULT_PROTOCOL
        if self.param == "green":
            return "free"  # what auto resolves to at lmax 0
        if self.param in param_index():
            return param_index()[self.param].default
        return SCENES[r.params["scene"]].params[self.param].default


# the resolution of each scene that the paper's numbers are for: its Table 2 time steps are
# scaled with dx to the resolution of a run (dt ~ dx at a fixed sound speed)
PAPER_RESOLUTION = {"dam_break_2d": "1", "water_drop_3d": "113k"}
DEFAULT_PROTOCOL = "default"  # a run at its spec's own (adaptive) step


@functools.cache
def _dx(scene: str, resolution: str) -> float:
    """dx [m] of a scene at a resolution (the scene is built once per pair)."""
    return float(build_scene(scene, resolution).dx)


def paper_step(r: Run) -> float:
    """The paper's Table 2 time step for a run's scene and solver [s], scaled with dx from
    the paper's resolution (PAPER_RESOLUTION) to the run's; NaN where the paper gives none."""
    scene = r.params["scene"]
    paper = paper_number("table2", "dt_s", scene, r.params["solver"])
    if not math.isfinite(paper) or scene not in PAPER_RESOLUTION:
        return paper
    return paper * _dx(scene, str(r.params.get("resolution", "1"))) / _dx(
        scene, PAPER_RESOLUTION[scene])


def _held_at(r: Run, dt: float) -> bool:
    """Whether run r was held (fixed_dt) at the time step dt [s]."""
    v = r.params.get("dt")
    return (bool(r.params.get("fixed_dt", False)) and v is not None and math.isfinite(dt)
            and math.isclose(float(v), dt, rel_tol=1e-6))


def table1_step() -> float:
    """The fixed time step of the paper's Table 1 comparison [s] (section 5.1), from its
    data file (lpsph/data/paper/paper_table1.csv, column dt_s)."""
    return paper_number("table1", "dt_s", TABLE1_SCENE, "lpsph")


def dt_reading(r: Run) -> str:
    """The time step of a run as a reading: auto (the solver's own adaptive step), paper
    (held fixed at the paper's Table 2 dt for the run's scene and solver, scaled with dx to
    the run's resolution: paper_step), or the number."""
    dt, fixed = r.params.get("dt"), bool(r.params.get("fixed_dt", False))
    if dt is None:
        return "auto" if not fixed else "auto fixed"
    if _held_at(r, paper_step(r)):
        return "paper"
    return f"{float(dt):g}" + (" fixed" if fixed else "")


def table1_dt(r: Run) -> str:
    """A Table 1 row's time step as a reading: paper when held at section 5.1's 5e-4 s."""
    return "paper" if _held_at(r, table1_step()) else DEFAULT_PROTOCOL


def table2_dt(r: Run) -> str:
    """A PCISPH / i-LPSPH row's time step as a reading: paper when held at the paper's Table 2
    step (1e-3 s; readings.toml caps them there and lets them adapt below)."""
    return "paper" if _held_at(r, paper_step(r)) else DEFAULT_PROTOCOL


def wcsph_dt(r: Run) -> str:
    """WCSPH's time step as a reading (dt_reading); a run at the Table 1 protocol is the
    reading table1_dt instead (auto here)."""
    return "auto" if table1_dt(r) == "paper" else dt_reading(r)


AXES = (
    Axis("particle_radius", "particle_radius", LP),
    Axis("lp_form_2d", "lp_form_2d", LP),
    Axis("green", "green", LP, lmax0_only=True),
    Axis("density", "density", ALL),
    Axis("error_norm", "error_norm", ("pcisph", "ilpsph")),
    Axis("min_iterations", "min_iterations", ("pcisph",)),
    Axis("ilpsph_min_iterations", "min_iterations", ("ilpsph",)),
    Axis("h_over_dx", "h_over_dx", ALL),
    Axis("wcsph_dt", "dt", ("wcsph",), read=wcsph_dt),
    Axis("table1_dt", "dt", ("wcsph", "lpsph"), read=table1_dt),
    Axis("table2_dt", "dt", ("pcisph", "ilpsph"), read=table2_dt),
)
# the readings that concern one table only: the other table of such a reading is built from
# the runs of the reading without it (section 5.1's step is not Table 2's protocol)
TABLE1_ONLY, TABLE2_ONLY = ("table1_dt",), ("table2_dt",)
AXIS_ORDER = {a.name: i for i, a in enumerate(AXES)}
# the readings read a second time with the two-sided density error
ABS_READINGS = ({}, {"density": "shepard"})
CLAIM_KEYS = ("iterations", "trend_free", "wcsph_above", "speedup_2d", "speedup_3d",
              "trend_dirichlet", "iterations_3d", "pcisph_iterations_3d", "step_cost_3d",
              "cost_lmax", "redistance_gain", "beyond_3h", "free_stable")


def signature(r: Run) -> dict:
    """The reading of a run: its values of the axes that enter it, where not the default."""
    out = {}
    for a in AXES:
        if a.enters(r):
            v = a.value(r)
            if v != a.default(r):
                out[a.name] = v
    return out


def belongs(r: Run, reading: dict) -> bool:
    return all(a.value(r) == reading.get(a.name, a.default(r)) for a in AXES if a.enters(r))


def label(reading: dict, error: str = "compression") -> str:
    text = " ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                    for k, v in reading.items()) or "default"
    return text + (", error=abs" if error == "abs" else "")


def _key(reading: dict):
    return (len(reading), [AXIS_ORDER[k] for k in reading], [str(v) for v in reading.values()])


@dataclass
class Reading:
    reading: dict
    error: str
    runs: list
    t1: pd.DataFrame
    t2: pd.DataFrame
    claims: list  # the Claims as claims() returns them
    stability: dict = field(default_factory=dict)  # {dim: reading_summary of lmax 0}

    @property
    def label(self) -> str:
        return label(self.reading, self.error)


def _stability(runs: list[Run], reading: dict, dim: int) -> dict:
    """reading_summary of the reading's i-LPSPH row (lmax 0) on the lattice of its runs in
    dim dimensions (empty without such runs)."""
    runs = [r for r in runs if SCENES[r.params["scene"]].dim == dim]
    lp = [r for r in runs if r.params["solver"] == "ilpsph"] or \
        [r for r in runs if r.params["solver"] in LP]
    if not lp:
        return {}
    p = lp[0].params
    scene = p["scene"]
    sdef = SCENES[scene]
    kw = {k: p[k] for k in sdef.params if k in p}
    sc = build_scene(scene, p["resolution"], **kw)
    green = reading.get("green", "free")
    s = reading_summary(sc.dim, sc.dx, sc.h, radius=p.get("particle_radius", "ball"),
                        form=p.get("lp_form_2d", "derived"), green=green)
    return {**s, "dx": sc.dx, "h": sc.h, "h_over_dx": sc.h / sc.dx, "dim": sc.dim}


def study(results: Path | str = "results", log=None) -> list[Reading]:
    """Every reading found among the readings runs, with its tables, claims and stability."""
    runs = [r for e in EXPERIMENTS for r in collect(results, e, log)]
    if not runs:
        return []
    scenes = {r.params["scene"] for r in runs}
    sigs = []
    for r in runs:
        s = signature(r)
        if s not in sigs:
            sigs.append(s)
    if {} not in sigs:
        sigs.append({})
    out = []
    for reading in sorted(sigs, key=_key):
        mine = [r for r in runs if belongs(r, reading)]
        t2_reading = {k: v for k, v in reading.items() if k not in TABLE1_ONLY}
        t2_runs = mine if t2_reading == reading else [r for r in runs if belongs(r, t2_reading)]
        by_case = {s: [r for r in t2_runs if r.params["scene"] == s] for s in scenes
                   if s in TABLE2_CASES}
        t2, _ = table2(results, log, runs_by_case=by_case)
        t1_reading = {k: v for k, v in reading.items() if k not in TABLE2_ONLY}
        t1_runs = mine if t1_reading == reading else [r for r in runs if belongs(r, t1_reading)]
        stab = {dim: _stability(mine, reading, dim) for dim in (2, 3)}
        errors = ["compression"] + (["abs"] if reading in ABS_READINGS else [])
        for error in errors:
            t1, _ = table1(results, log, error=error,
                           runs=[r for r in t1_runs if r.params["scene"] == TABLE1_SCENE])
            # the 3D iteration claims read the reading's own 3D runs (readings_3d.toml)
            cl = claims(t1, t2, t2 if (t2.case == "water_drop_3d").any() else None,
                        "the reading's 3D runs, experiments/readings_3d.toml")
            out.append(Reading(reading, error, mine, t1, t2, cl, stab))
    return out


def _f(v) -> float:
    try:
        v = float(v)
    except (TypeError, ValueError):
        return math.nan
    return v


def _row_result(dd, method, col, needs=()):
    """A result of one row: its number, or "diverged at t = ...: reason" where the row
    (or a row it is a ratio to, needs) did not complete: never a failed run's number."""
    for m in (method, *needs):
        text = failed_text(dd.loc[m]) if m in dd.index else ""
        if text:
            return f"{m} {text}" if m != method else text
    return _f(dd.loc[method, col])


def _trend(t1, green) -> str:
    """A Table 1 trend of one Green's function: each row's mean error in kg/m^3, "*" after a
    failed row's status (no statistic of it), "+" after a flagged one."""
    used, left = trend_rows(t1, green)
    vals = []
    for _, row in used:
        if row is not None and row.status not in ("complete", "not run"):
            vals.append(f"{row.status}*")  # no statistic of a failed run
            continue
        v = _f(row.mean_kgm3) if row is not None else math.nan
        mark = ""
        mark += "+" if row is not None and any(not f.endswith(NOT_RECORDED)
                                               for f in flags(row)) else ""
        vals.append("-" if math.isnan(v) else f"{v:.3g}{mark}")
    return " / ".join(["(other green)"] * len(left) + vals)


def _ratio(a, b):
    """a / b, or the text of whichever is a failed row's "diverged at ..." text."""
    if isinstance(a, str) or isinstance(b, str):
        return a if isinstance(a, str) else b
    return a / b if b > 0 else math.nan


def _numbers(rd: Reading) -> dict:
    """The numbers behind the verdicts, from the reading's Table 1 and Table 2: iterations
    beside the measured errors of the runs they come from, the Table 1 trends, the speed-ups,
    and how many of the reading's runs a verdict would have to flag."""
    t1, t2 = rd.t1, rd.t2
    d = t2[t2.case == "dam_break_2d"].set_index("method")

    ip, pc = _row_result(d, "i-LPSPH", "avg_iterations"), _row_result(d, "PCISPH", "avg_iterations")

    lp = t1[(t1.method == "LPSPH") & (t1.status == "complete")].mean_kgm3
    d3 = t2[t2.case == "water_drop_3d"].set_index("method")
    ip3, pc3 = _row_result(d3, "i-LPSPH", "avg_iterations"), _row_result(d3, "PCISPH", "avg_iterations")

    out = {"ilpsph_iterations": ip, "pcisph_iterations": pc,
           "iteration_ratio": _ratio(ip, pc)}
    for tag, dd in (("", d), ("_3d", d3)):
        for m, key in (("i-LPSPH", "ilpsph"), ("PCISPH", "pcisph")):
            for col in MEASURED:
                v = dd.loc[m, col]
                out[f"{key}_{col}{tag}"] = v if isinstance(v, str) else _f(v)
        same = same_accuracy(dd.loc["i-LPSPH"], dd.loc["PCISPH"])
        out[f"same_accuracy{tag}"] = "-" if same is None else ("yes" if same else "no")
    out.update({
        "wcsph_mean_kgm3": failed_text(t1.iloc[0]) or _f(t1.mean_kgm3.iloc[0]),
        "lpsph_mean_min_kgm3": float(lp.min()) if len(lp) else math.nan,
        "lpsph_mean_max_kgm3": float(lp.max()) if len(lp) else math.nan,
        "trend_free_kgm3": _trend(t1, "free"), "trend_dirichlet_kgm3": _trend(t1, "dirichlet"),
        "wcsph_dt_s_2d": _row_result(d, "WCSPH", "dt_s"),
        "speedup_pcisph_2d": _row_result(d, "PCISPH", "speedup", ("WCSPH",)),
        "speedup_ilpsph_2d": _row_result(d, "i-LPSPH", "speedup", ("WCSPH",)),
        "ilpsph_iterations_3d": ip3, "pcisph_iterations_3d": pc3,
        "iteration_ratio_3d": _ratio(ip3, pc3),
        "wcsph_dt_s_3d": _row_result(d3, "WCSPH", "dt_s"),
        "speedup_pcisph_3d": _row_result(d3, "PCISPH", "speedup", ("WCSPH",)),
        "speedup_ilpsph_3d": _row_result(d3, "i-LPSPH", "speedup", ("WCSPH",))})
    q = [run_quality(r) for r in rd.runs]
    out["runs_flagged"] = sum(any(not f.endswith(NOT_RECORDED) for f in flags(x)) for x in q)
    out["runs_not_recorded"] = sum(any(f.endswith(NOT_RECORDED) for f in flags(x)) for x in q)
    return out


SHORT = {"reproduced": "yes", "not reproduced": "no", "not measured": "-"}


def _no_runs(results) -> LpsphError:
    return LpsphError(f"no runs in {Path(results) / 'runs' / EXPERIMENTS[0]} or "
                      f"{EXPERIMENTS[1]}; run `lpsph sweep experiments/readings.toml` "
                      "(add --quick) first")


def readings_table(results: Path | str = "results", log=None,
                   st: list[Reading] | None = None) -> tuple[pd.DataFrame, list[str]]:
    """One row per reading: each claim's verdict, the numbers behind it, and kappa/delta,
    lambda_max, stability and r_crit/dx of the reading's i-LPSPH correction (lmax 0); st: the
    study() of results, if already made."""
    rows = []
    st = study(results, log) if st is None else st
    if not st:
        raise _no_runs(results)
    for rd in st:
        row = {"reading": rd.label,
               "runs": len(rd.runs),
               "complete": sum(r.attrs["status"] == "complete" for r in rd.runs)}
        row.update({f"claim_{k}": SHORT[c.verdict] + ("*" if c.marked else "")
                    for k, c in zip(CLAIM_KEYS, rd.claims, strict=True)})
        row.update(_numbers(rd))
        for dim, tail in ((2, ""), (3, "_3d")):
            s = rd.stability.get(dim, {})
            if dim == 3 and not any(x.stability.get(3) for x in st):
                continue
            row.update({f"r_over_dx{tail}": s.get("r_over_dx", math.nan),
                        f"kappa_over_delta{tail}": s.get("kappa_over_delta", math.nan),
                        f"lambda_max{tail}": s.get("lambda_max", math.nan),
                        f"linear_stable{tail}": ("yes" if s.get("stable") else "no") if s else "-",
                        f"r_crit_over_dx{tail}": s.get("r_crit_over_dx", math.nan)})
        rows.append(row)
    seen = {}
    for rd in st:
        for r in rd.runs:
            seen.setdefault(r.params["scene"], r)
    notes = [
        "Readings of the paper's open choices (experiments/readings.toml): the Table 1 and "
        "Table 2 (2D) rows under each reading; the others at the defaults of the derivation "
        "(docs/physics.md). The defaults are not chosen by these verdicts.",
        "claim_*: the verdicts of the report's claims (yes reproduced, no not reproduced, - not "
        "measured; * the verdict rests on a run with clamp events, stalled steps or steps at "
        "max_iterations, or one whose file does not record them; a speed-up verdict also on "
        "a run with more than 1 % of its wall time in numba's compiler, or one whose file "
        "does not record it): iterations and "
        "iterations_3d (i-LPSPH about half of PCISPH, ratio "
        "0.36-0.66 in 2D, 0.41-0.75 in 3D), trend_free and "
        "trend_dirichlet (Table 1 LPSPH mean error falls with lmax: 0 / h / 2h / 3h / inf, "
        "kg/m^3, * a run that did not complete, + a flagged run; '(other green)': the lmax 0 "
        "row uses the other Green's function and is left out of the trend), wcsph_above "
        "(WCSPH mean error above every "
        "LPSPH row), speedup_2d / speedup_3d (PCISPH and i-LPSPH faster than WCSPH, i-LPSPH "
        "faster than PCISPH; wall-time ratios of runs that shared the machine; wcsph_dt_s_*: "
        "the mean dt of the WCSPH run they are ratios to).",
        "ilpsph_error_* / pcisph_error_* (2D; *_3d the water drop): the measured density "
        "error of the runs whose iterations are compared, in % of rho0: time mean of the "
        "per-step mean (error_mean_pct), of the per-step max (error_max_mean_pct), largest "
        "per-step max (error_max_peak_pct); same_accuracy: both max errors within the claims' "
        f"factor {SAME_ACCURACY:g} (- not known). runs_flagged: the reading's runs with clamp "
        "events, stalled steps or steps at max_iterations; runs_not_recorded: those whose "
        "files do not record them; per run: tables/readings_runs.md.",
        "error=abs: Table 1 read as |rho - rho0|/rho0 (both signs) instead of the compression "
        "max(rho - rho0, 0)/rho0.",
        "r_over_dx, kappa_over_delta, lambda_max, linear_stable, r_crit_over_dx: the i-LPSPH "
        "correction (lmax 0) of the reading on a resting lattice of the 2D runs' dx and h "
        "(lpsph.solvers.stability): particle radius over dx, stiffness dp/drho over PCISPH's "
        "delta, largest eigenvalue (stable when 0 <= lambda < 2), and the particle radius at "
        "which lambda_max reaches 2 (0: no radius is stable).",
        "Readings runs: " + "; ".join(
            f"{sc}: {'quick variant' if r.quick else 'full spec'}, t_end = "
            f"{r.params.get('t_end')} s, resolution = {r.params.get('resolution')}"
            for sc, r in seen.items()) + ". Columns *_3d: the water drop's lattice (h = dx "
        "by default).",
    ]
    return pd.DataFrame(rows), notes


def readings_runs_table(results: Path | str = "results", log=None,
                        st: list[Reading] | None = None) -> tuple[pd.DataFrame, list[str]]:
    """One row per run of the readings study: the readings it belongs to, its status, mean
    iterations per step and what its numbers rest on (lpsph.pipeline.tables.RUN_COLUMNS)."""
    st = study(results, log) if st is None else st
    if not st:
        raise _no_runs(results)
    runs, member = {}, {}
    for rd in st:
        for r in rd.runs:
            runs.setdefault(r.path, r)
            if rd.label not in member.setdefault(r.path, []):
                member[r.path].append(rd.label)
    rows = []
    for path, r in runs.items():
        it = r.ds["iterations"].values
        q = run_quality(r)
        rows.append({"experiment": r.attrs.get("experiment", path.parent.name),
                     "label": str(r.attrs.get("label") or path.stem),
                     "readings": "; ".join(member[path]), "status": r.attrs["status"],
                     "t_final_s": float(r.attrs["t_final"]),
                     "avg_iterations": float(np.mean(it)) if it.size else math.nan,
                     **q, "flags": ", ".join(flags(q)) or "-",
                     "run_id": r.attrs.get("run_id", path.stem)})
    notes = ["The runs of the readings study (experiments/readings.toml, readings_3d.toml), "
             "each with the readings it counts in (a run shared by several readings is listed "
             "once).",
             "flags: what a verdict resting on the run must say (clamp events, stalled steps, "
             f"steps at max_iterations; 'not recorded': the file predates them, {NA} in the "
             "columns). The columns: " + ", ".join(RUN_COLUMNS) + " (as in Table 1 and 2)."]
    return pd.DataFrame(rows), notes


def write_readings(results: Path | str = "results", log=None,
                   st: list[Reading] | None = None) -> list[Path]:
    """Write results/tables/readings.* and readings_runs.* (csv, md, tex); return the
    paths."""
    from lpsph.pipeline.tables import write_frame

    st = study(results, log) if st is None else st
    return (write_frame("readings", *readings_table(results, log, st), results)
            + write_frame("readings_runs", *readings_runs_table(results, log, st), results))


def iteration_points(results: Path | str = "results", log=None) -> tuple[list[dict], dict]:
    """For the figure: per reading of the particle radius and h/dx alone, the i-LPSPH run's
    mean iterations per step at its r/dx; and PCISPH's mean iterations, per scene and h/dx."""
    pts, pcisph = [], {}
    for rd in study(results, log):
        if rd.error != "compression" or not set(rd.reading) <= {"particle_radius", "h_over_dx"}:
            continue
        for r in rd.runs:
            scene = r.params["scene"]
            s = rd.stability.get(SCENES[scene].dim, {})
            if not s:
                continue
            it = r.ds["iterations"].values
            if not it.size:
                continue
            hdx = round(s.get("h_over_dx", math.nan), 6)
            if r.params["solver"] == "pcisph":
                pcisph[(scene, hdx)] = float(np.mean(it))
            elif r.params["solver"] == "ilpsph" and not any(
                    p["run"] == r.path for p in pts):
                pts.append({"reading": rd.label, "r_over_dx": s["r_over_dx"], "scene": scene,
                            "run": r.path,
                            "h_over_dx": hdx, "iterations": float(np.mean(it)),
                            "status": r.attrs["status"], "r_crit_over_dx": s["r_crit_over_dx"],
                            "t_final": float(r.attrs["t_final"])})
    return pts, pcisph


# the paper's i-LPSPH iterations per step that the readings are measured against: (the
# readings-table columns of i-LPSPH's iterations and kappa/delta, the scene)
GAIN_CASES = (("ilpsph_iterations", "kappa_over_delta", "dam_break_2d"),
              ("ilpsph_iterations_3d", "kappa_over_delta_3d", "water_drop_3d"))
REACH = 0.1  # a reading reaches the paper's number within this fraction of it


def gain_points(df: pd.DataFrame) -> list[dict]:
    """i-LPSPH's mean iterations per step against kappa/delta, one point per reading and
    scene of the readings table df (compression error rows; a reading whose i-LPSPH run did
    not complete has no number and no point): reading, scene, kappa_over_delta, iterations,
    and the paper's iterations for the scene."""
    out = []
    rows = df[~df.reading.str.endswith(", error=abs")]
    for it_col, k_col, scene in GAIN_CASES:
        if it_col not in rows or k_col not in rows:
            continue
        paper = paper_number("table2", "avg_iterations", scene, "ilpsph")
        for _, row in rows.iterrows():
            it, k = row[it_col], row[k_col]
            if isinstance(it, str) or isinstance(k, str):
                continue
            if math.isfinite(_f(it)) and math.isfinite(_f(k)):
                out.append({"reading": row.reading, "scene": scene, "kappa_over_delta": _f(k),
                            "iterations": _f(it), "paper": paper})
    return out


def reaching_text(df: pd.DataFrame) -> str:
    """Which reading reaches the paper's i-LPSPH iterations (within REACH), per scene, and
    the closest one: a paragraph of the article; empty without points."""
    pts = gain_points(df)
    parts = []
    for _, _, scene in GAIN_CASES:
        mine = [p for p in pts if p["scene"] == scene]
        if not mine or not math.isfinite(mine[0]["paper"]):
            continue
        paper = mine[0]["paper"]
        best = min(mine, key=lambda p: (abs(p["iterations"] - paper), p["reading"]))
        near = sorted(p["reading"] for p in mine if abs(p["iterations"] / paper - 1) <= REACH)
        parts.append(
            f"{scene}: the paper's {paper:.3g} i-LPSPH iterations per step are reached "
            + (f"within {REACH:.0%} under {', '.join(f'`{x}`' for x in near)}" if near else
               f"within {REACH:.0%} under no reading")
            + f"; the closest is `{best['reading']}` with {best['iterations']:.3g} "
            f"(kappa/delta {best['kappa_over_delta']:.3g})")
    return ("Which reading reaches the paper's iteration counts ("
            f"{len({p['reading'] for p in pts})} readings with a complete i-LPSPH run, "
            "`lpsph.pipeline.readings.reaching_text`; the figure "
            "[iterations_vs_gain](readings.md#iterations-against-the-gain)): "
            + "; ".join(parts) + ".") if parts else ""
