"""The paper's tables from our runs, each beside the paper's numbers (lpsph/data/paper/).

Aggregation reads the runs' NetCDF files only (xarray, then pandas). A corrupt or foreign
``.nc`` among the results is skipped with a warning naming the file.

table1: per method / lmax / redistancing: mean and std over time of the density error in
kg/m^3, taken as rho0 * (mean over fluid particles of the compression error
max(rho - rho0, 0)/rho0) -- the paper does not state its unit; this is our assumption.
table2: per case / method: particles, B, dt, dt ratio, wall time, average iterations and
the speed-up over WCSPH, all ratios of our own run times; IISPH and DFSPH rows, where their
runs exist, are marked "beyond the paper" (column ``source``).

Every row of a run also shows what its numbers rest on (``run_quality``, the RUN_COLUMNS): the
wall model's penetrations (particles found past the first wall layer), the clamp events and
the kinetic energy the clamp removed, the steps that stalled and those that stopped at
max_iterations, and the measured density error (the series density_error_mean and
density_error_max, the summation density of each step's final positions for every solver): the
time mean of the per-step mean, the time mean of the per-step max and the largest per-step
max, in percent of rho0. A run file that predates a quantity shows "n/a" for it, never 0.
"""

from __future__ import annotations

import json
import math
import numbers
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from lpsph import LpsphError
from lpsph.inputs import registry
from lpsph.inputs.paper import read_paper

TABLES = ("table1", "table2")
TABLE2_CASES = {"dam_break_2d": "table2", "water_drop_3d": "table2_3d"}


@dataclass
class Run:
    path: Path
    ds: xr.Dataset
    attrs: dict
    params: dict  # resolved run parameters (from the spec attribute)
    quick: bool


def _warn(msg: str, log=None) -> None:
    if log is not None:
        log(f"warning: {msg}")
    else:
        warnings.warn(msg, RuntimeWarning, stacklevel=3)


def open_run(path: Path, log=None) -> Run | None:
    """One run file, or None (with a warning) if it is unreadable or not an lpsph run."""
    try:
        with xr.open_dataset(path) as ds:
            ds = ds.load()
    except Exception as e:
        _warn(f"skipping {path}: not a readable NetCDF file ({type(e).__name__})", log)
        return None
    if "spec" not in ds.attrs or "status" not in ds.attrs or "density_error_mean" not in ds:
        _warn(f"skipping {path}: not an lpsph run file", log)
        return None
    try:
        spec = json.loads(ds.attrs["spec"])
        params = {**spec["scene_params"], **spec["params"], "scene": spec["scene"]}
    except (ValueError, KeyError, TypeError):
        _warn(f"skipping {path}: unreadable spec attribute", log)
        return None
    return Run(Path(path), ds, dict(ds.attrs), params, bool(int(ds.attrs.get("quick", 0))))


def collect(results: Path | str, experiment: str, log=None) -> list[Run]:
    """The runs of one experiment; full-variant runs if any exist, else the quick ones."""
    d = Path(results) / "runs" / experiment
    files = [f for f in sorted(d.glob("*.nc")) if not f.name.endswith(".snapshots.nc")]
    runs = [r for f in files if (r := open_run(f, log)) is not None]
    full = [r for r in runs if not r.quick]
    runs = full or runs
    return sorted(runs, key=lambda r: r.path.stat().st_mtime)


def _pick(runs: list[Run], pred) -> Run | None:
    """The most recent run matching pred (complete or diverged preferred)."""
    hits = [r for r in runs if pred(r)]
    done = [r for r in hits if r.attrs["status"] in ("complete", "diverged")]
    return (done or hits or [None])[-1]


def _f(s) -> float:
    try:
        return float(s)
    except (TypeError, ValueError):
        return math.nan


def _variant(runs: list[Run]) -> str:
    if not runs:
        return "no runs"
    r = runs[0]
    return (("quick variant" if any(x.quick for x in runs) else "full spec")
            + f": t_end = {r.params.get('t_end')} s, resolution = {r.params.get('resolution')}")


def run_green(r: Run) -> str:
    """The Green's function a run used (resolved by the solver; older runs: the parameter)."""
    return str(r.attrs.get("green", r.params.get("green", "free")))


NA = "n/a"  # a quantity the run file does not record (written before it existed)
NOT_RECORDED = " not recorded"  # how flags() says so
# What a run's numbers rest on: (column, attribute, series, how the series gives the run's
# total). The attribute is the run's total; a file without it falls back to the series:
# "last" for a running total (counted so far, like particles_lost), "sum" for a per-step flag.
QUALITY = (
    ("wall_penetrations", "wall_penetrations", "wall_penetrations", "last"),
    ("wall_clamps", "wall_clamps", "wall_clamps", "last"),
    ("clamp_energy_removed_J", "clamp_energy_removed", "clamp_energy_removed", "last"),
    ("particles_lost", "particles_lost", "particles_lost", "last"),
    ("steps_stalled", "steps_stalled", "stalled", "sum"),
    ("steps_at_max_iterations", "steps_at_max_iterations", "hit_max_iterations", "sum"),
)
ENERGIES = ("clamp_energy_removed",)  # the one quantity that is not a count
MEASURED = ("error_mean_pct", "error_max_mean_pct", "error_max_peak_pct")
RUN_COLUMNS = tuple(q[0] for q in QUALITY) + MEASURED
# the quantities that flag a run a verdict rests on, with how a flag reads
FLAGS = (("wall_clamps", "clamp events"), ("steps_stalled", "stalled steps"),
         ("steps_at_max_iterations", "steps at max_iterations"))
FLAG_ONE = {"clamp events": "clamp event", "stalled steps": "stalled step",
            "steps at max_iterations": "step at max_iterations"}  # (a count of 1)


def _total(r: Run, attr: str, var: str, how: str):
    """A run's total of one quantity: its attribute, else its series, else NA."""
    if attr in r.attrs:
        v = _f(r.attrs[attr])
    elif var in r.ds:
        x = np.asarray(r.ds[var].values, dtype=np.float64)
        v = 0.0 if not x.size else float(x[-1] if how == "last" else np.sum(x))
    else:
        return NA
    if math.isnan(v):
        return NA
    return v if attr in ENERGIES or not math.isfinite(v) else int(round(v))


def run_quality(r: Run) -> dict:
    """The RUN_COLUMNS of run r: wall penetrations [1] (particles found past the first wall
    layer so far, a quality measure of the wall model), wall_clamps [1] (clamp events),
    clamp_energy_removed_J [J; 2D: J/m] (the kinetic energy the clamp removed),
    particles_lost [1] (fluid particles removed for leaving the domain: the run's statistics
    after their loss are over fewer particles), steps_stalled
    and steps_at_max_iterations [1]; and the measured density error [% of rho0] from the
    series density_error_mean e_mean(t) and density_error_max e_max(t) (compression
    max(rho - rho0, 0)/rho0 of each step's final positions): error_mean_pct = 100 <e_mean>_t,
    error_max_mean_pct = 100 <e_max>_t, error_max_peak_pct = 100 max_t e_max. NA where the
    file records neither the attribute nor the series."""
    out = {col: _total(r, attr, var, how) for col, attr, var, how in QUALITY}
    em = np.asarray(r.ds["density_error_mean"].values, dtype=np.float64)
    ex = (np.asarray(r.ds["density_error_max"].values, dtype=np.float64)
          if "density_error_max" in r.ds else np.zeros(0))
    out["error_mean_pct"] = 100.0 * float(np.mean(em)) if em.size else NA
    out["error_max_mean_pct"] = 100.0 * float(np.mean(ex)) if ex.size else NA
    out["error_max_peak_pct"] = 100.0 * float(np.max(ex)) if ex.size else NA
    return out


RUN_NOTE = ("What each run rests on: wall_penetrations (particles found past the first wall "
            "layer, a quality measure of the wall model), wall_clamps (clamp events: a particle "
            "put back on the wall face) and clamp_energy_removed_J (the kinetic energy they "
            "removed; J, in 2D J per metre of depth), particles_lost (fluid particles removed "
            "for leaving the domain, over a wall's top or through it), steps_stalled (the "
            "iteration stopped because the error had stopped falling) and "
            "steps_at_max_iterations; the measured "
            "density error of each step's final positions (summation density, every solver), "
            "in % of rho0: error_mean_pct (time mean of the per-step mean), error_max_mean_pct "
            "(time mean of the per-step max), error_max_peak_pct (largest per-step max). "
            f"{NA}: the run file predates the quantity.")


def no_run_quality() -> dict:
    """The RUN_COLUMNS of a row without a run (not run): empty."""
    return dict.fromkeys(RUN_COLUMNS, math.nan)


def flags(row) -> list[str]:
    """What a table row's run rests on that a verdict must say: its clamp events, stalled
    steps and steps at max_iterations where there are any, and the quantities its file does
    not record (NA), e.g. ['54 clamp events', 'clamp events not recorded']."""
    out = []
    for col, text in FLAGS:
        v = row.get(col, math.nan)
        if isinstance(v, str):
            out.append(f"{text}{NOT_RECORDED}")
        elif isinstance(v, numbers.Real) and math.isfinite(v) and v > 0:
            out.append(f"{float(v):g} {FLAG_ONE[text] if v == 1 else text}")
    return out


ERRORS = {"compression": "density_error_mean", "abs": "density_error_abs_mean"}


def mean_dt(r: Run) -> float:
    """The mean time step of run r [s] (NaN without steps)."""
    return float(np.mean(r.ds["dt"].values)) if r.ds["dt"].size else math.nan


def status_reason(r: Run) -> str:
    """Why run r did not complete (its status_reason attribute; empty for a complete run)."""
    if r.attrs.get("status") == "complete":
        return ""
    return str(r.attrs.get("status_reason", "") or "not recorded")


def failed_text(row) -> str:
    """How a row of a run that did not complete reads where a result would stand: "diverged
    at t = 0.812 s (reason)"; empty for a complete run or one not run."""
    st = str(row.get("status", ""))
    if st in ("complete", "not run", ""):
        return ""
    t = row.get("t_final_s", math.nan)
    at = f" at t = {float(t):.3g} s" if isinstance(t, numbers.Real) and math.isfinite(t) else ""
    why = str(row.get("reason", "") or "")
    return f"{st}{at}" + (f": {why}" if why else "")


# the columns of a row that are results: a run that did not complete shows failed_text there
RESULT_COLUMNS = ("mean_kgm3", "std_kgm3", "avg_iterations", "avg_iterations_divergence",
                  "speedup", "dt_ratio", "step_cost_ratio", "iteration_cost_ratio")
# the ratios to WCSPH's run: no result when WCSPH did not complete
WCSPH_RATIOS = ("speedup", "dt_ratio", "step_cost_ratio", "iteration_cost_ratio")


def as_results(df: pd.DataFrame) -> pd.DataFrame:
    """df as a table shows it: in the RESULT_COLUMNS of a row whose run did not complete,
    "diverged at t = ... : reason" (failed_text) instead of its statistics."""
    cols = [c for c in RESULT_COLUMNS if c in df.columns]
    if "status" not in df.columns or not cols:
        return df
    out = df.copy()
    bad = ~out.status.isin(("complete", "not run"))
    if bad.any():
        out[cols] = out[cols].astype(object)
        for i in out.index[bad]:
            text = failed_text(out.loc[i])
            for c in cols:
                out.at[i, c] = text
    return out


def table1(results: Path | str = "results", log=None, *, error: str = "compression",
           runs: list[Run] | None = None) -> tuple[pd.DataFrame, list[str]]:
    """Table 1; error: compression (max(rho - rho0, 0), the default) or abs (|rho - rho0|,
    both signs) for the mean and std; runs: these runs instead of results/runs/table1."""
    if error not in ERRORS:
        raise LpsphError(f"error must be one of {', '.join(ERRORS)}, got {error!r}")
    runs = collect(results, "table1", log) if runs is None else runs
    rows = []
    for _, p in read_paper("table1").iterrows():
        solver = registry.by_label()[p["method"]]
        lmax, redist = p["lmax"], p["redistance"]
        # every LPSPH row with lmax > 0 twice: the default Dirichlet form and the paper's free
        greens = ("dirichlet", "free") if solver == "lpsph" and lmax != "0" else ("",)
        for green in greens:

            def pred(r, solver=solver, lmax=lmax, redist=redist, green=green):
                if r.params["solver"] != solver:
                    return False
                if solver == "wcsph":
                    return True
                if r.params["lmax"] != lmax or (green and run_green(r) != green):
                    return False
                return lmax == "0" or bool(r.params["redistance"]) == (redist == "yes")

            r = _pick(runs, pred)
            # the lmax 0 row names the Green's function its run used (free unless a reading
            # chose dirichlet); the other rows are one Green's function each
            g = green or (run_green(r) if r is not None and solver == "lpsph" else
                          "free" if solver == "lpsph" else "-")
            row = {"method": p["method"], "lmax": lmax, "redistance": redist, "green": g,
                   "paper_mean_kgm3": _f(p["mean"])}
            if r is None:
                row.update(mean_kgm3=math.nan, paper_std_kgm3=_f(p["std"]), std_kgm3=math.nan,
                           paper_tsim_min=_f(p["tsim_min"]), wall_min=math.nan,
                           paper_dt_s=_f(p.get("dt_s")), dt_s=math.nan,
                           status="not run", reason="", t_final_s=math.nan,
                           **no_run_quality(), run_id="")
            else:
                var = ERRORS[error]
                e = (float(r.attrs["rho0"]) * r.ds[var].values if var in r.ds
                     else np.zeros(0))  # files from before the two-sided error: none
                row.update(mean_kgm3=float(np.mean(e)) if e.size else math.nan,
                           paper_std_kgm3=_f(p["std"]),
                           std_kgm3=float(np.std(e)) if e.size else math.nan,
                           paper_tsim_min=_f(p["tsim_min"]),
                           wall_min=float(r.attrs["wall_seconds"]) / 60.0,
                           paper_dt_s=_f(p.get("dt_s")), dt_s=mean_dt(r),
                           status=r.attrs["status"], reason=status_reason(r),
                           t_final_s=float(r.attrs["t_final"]),
                           **run_quality(r), run_id=r.attrs.get("run_id", r.path.stem))
            rows.append(row)
    notes = [
        "He et al. 2012 Table 1 (paper_*) beside our runs; 2D dam break.",
        "Density error unit (assumption; the paper states none): kg/m^3 = rho0 * mean over "
        "fluid particles of " + ("max(rho - rho0, 0)/rho0 (compression only)" if error ==
                                 "compression" else "|rho - rho0|/rho0 (both signs)")
        + "; mean and std over the time steps.",
        "green: LPSPH rows with lmax > 0 appear twice, with the Dirichlet Green's function "
        "(our default: the free form's correction is indefinite, lpsph.solvers.stability) and with "
        "the paper's free-space one; the paper's numbers are the free form's.",
        "Wall time: ours [min] on this machine vs the paper's tsim [min] on a 2012 dual-core PC.",
        "Our runs: " + _variant(runs) + ". A run that did not complete shows \"diverged at t "
        "= ...: reason\" in mean_kgm3 and std_kgm3 (the CSV keeps the statistics of the steps "
        "before it stopped, t_final_s, with its status and reason).",
        RUN_NOTE,
    ]
    return pd.DataFrame(rows), notes


SOURCE_PAPER, SOURCE_BEYOND = "paper", "beyond the paper"
# a run whose wall time a verdict divides is flagged when more than this fraction of it was
# spent in numba's compiler (compiling, or loading cached kernels): the ratio then measures
# the compile, not the solver
COMPILE_SHARE = 0.01
COMPILE_FLAG = "compile time"  # how compile_flags() names it


def _compile_seconds(r: Run):
    """compile_seconds [s] of run r (the part of wall_seconds in numba's compiler), NA for a
    file that predates the attribute."""
    v = _f(r.attrs.get("compile_seconds"))
    return NA if math.isnan(v) else v


def compile_flags(row) -> list[str]:
    """What a Table 2 row's run says to a verdict that divides its wall time: its compile
    time where it is above COMPILE_SHARE of the wall time, or that the file does not record
    it (NA), e.g. ['12.3 s of its 37.9 s wall time in the compiler']."""
    v = row.get("compile_s", math.nan)
    if isinstance(v, str):
        return [f"{COMPILE_FLAG}{NOT_RECORDED}"]
    v, w = _f(v), 60.0 * _f(row.get("wall_min"))  # (a NaN compares False: no flag)
    return [f"{v:.3g} s of its {w:.3g} s wall time in the compiler"] if v > COMPILE_SHARE * w else []


def step_cost(r: Run) -> float:
    """Run r's wall time per step [s] (NaN without steps)."""
    n = int(r.ds["dt"].size)
    return float(r.attrs["wall_seconds"]) / n if n else math.nan


def timings(results: Path | str, run_id: str) -> list[float]:
    """Every wall time [s] recorded for one run id in the results folder: the files of that
    id in every experiment's folder (the same resolved run, timed by each spec that ran it)."""
    out = []
    for f in sorted(Path(results).glob(f"runs/*/{run_id}.nc")):
        try:
            with xr.open_dataset(f) as ds:
                if ds.attrs.get("status") == "complete":
                    out.append(float(ds.attrs["wall_seconds"]))
        except Exception:  # an unreadable copy is not a timing (open_run warns elsewhere)
            continue
    return out


def timing_spread_pct(results: Path | str, run_id: str):
    """The spread of a run's timings, 100 (max / min - 1) [%], NA with fewer than two."""
    t = [x for x in timings(results, run_id) if x > 0] if run_id else []
    return 100.0 * (max(t) / min(t) - 1.0) if len(t) >= 2 else NA


def paper_factors(p, pw) -> dict:
    """The paper's Table 2 speed-up in factors (its rows p and WCSPH's pw, same simulated
    time): the time-step ratio dt / dt_W, the cost per step against WCSPH's
    (tsim dt) / (tsim_W dt_W), and the cost of one pressure iteration in WCSPH steps (that
    over its iterations per step); speedup = dt_ratio / step_cost_ratio."""
    if p is None or pw is None:
        return dict.fromkeys(("paper_step_cost_ratio", "paper_iteration_cost_ratio"), math.nan)
    sc = _f(p["tsim_min"]) * _f(p["dt_s"]) / (_f(pw["tsim_min"]) * _f(pw["dt_s"]))
    it = _f(p["avg_iterations"])
    return {"paper_step_cost_ratio": sc,
            "paper_iteration_cost_ratio": sc / it if it > 0 else math.nan}


def _table2_row(case: str, method: str, p, r: Run | None, dt_w: float, wall_w: float,
                cost_w: float = math.nan, pw=None, results=None) -> dict:
    """One Table 2 row: the paper's numbers (p, None for a solver beyond the paper; pw: the
    paper's WCSPH row) beside run r's (None: not run); cost_w: our WCSPH's wall time per
    step [s]; results: the folder searched for the run's other timings."""
    pv = (lambda k: _f(p[k])) if p is not None else (lambda k: math.nan)
    row = {"case": case, "method": method,
           "source": SOURCE_PAPER if p is not None else SOURCE_BEYOND,
           "paper_particles": pv("particles")}
    if r is None:
        row.update(particles=math.nan, paper_B_Pa=pv("B_Pa"), B_Pa=math.nan,
                   paper_dt_s=pv("dt_s"), dt_s=math.nan,
                   paper_dt_ratio=pv("dt_ratio"), dt_ratio=math.nan,
                   paper_tsim_min=pv("tsim_min"), wall_min=math.nan, compile_s=math.nan,
                   paper_avg_iterations=pv("avg_iterations"),
                   avg_iterations=math.nan, avg_iterations_divergence=math.nan,
                   paper_speedup=pv("speedup"), speedup=math.nan,
                   **paper_factors(p, pw), step_cost_ratio=math.nan,
                   iteration_cost_ratio=math.nan, wall_spread_pct=math.nan, status="not run",
                   reason="", t_final_s=math.nan, **no_run_quality(), run_id="")
        return row
    dt = float(np.mean(r.ds["dt"].values)) if r.ds["dt"].size else math.nan
    wall = float(r.attrs["wall_seconds"])
    wc = method == "WCSPH"
    its = r.ds["iterations"].values
    itv = r.ds["iterations_divergence"].values if "iterations_divergence" in r.ds else None
    row.update(
        particles=int(r.attrs["n_fluid"]), paper_B_Pa=pv("B_Pa"),
        B_Pa=_f(r.attrs.get("B")) if wc else math.nan,
        paper_dt_s=pv("dt_s"), dt_s=dt, paper_dt_ratio=pv("dt_ratio"),
        dt_ratio=math.nan if wc else dt / dt_w,
        paper_tsim_min=pv("tsim_min"), wall_min=wall / 60.0, compile_s=_compile_seconds(r),
        paper_avg_iterations=pv("avg_iterations"),
        avg_iterations=math.nan if wc or not its.size else float(np.mean(its)),
        avg_iterations_divergence=(float(np.mean(itv)) if itv is not None and np.any(itv)
                                   else math.nan),
        paper_speedup=pv("speedup"), speedup=math.nan if wc else wall_w / wall,
        **paper_factors(p, pw))
    sc = math.nan if wc else step_cost(r) / cost_w
    its = row["avg_iterations"]
    rid = r.attrs.get("run_id", r.path.stem)
    row.update(
        step_cost_ratio=sc, iteration_cost_ratio=sc / its if its > 0 else math.nan,
        wall_spread_pct=timing_spread_pct(results, rid) if results is not None else NA,
        status=r.attrs["status"], reason=status_reason(r), t_final_s=float(r.attrs["t_final"]),
        **run_quality(r), run_id=r.attrs.get("run_id", r.path.stem))
    return row


def table2(results: Path | str = "results", log=None, *,
           runs_by_case: dict | None = None) -> tuple[pd.DataFrame, list[str]]:
    """Table 2; runs_by_case: {case: runs} instead of results/runs/<experiment> (a case
    missing there has no runs)."""
    rows, variants = [], []
    paper = read_paper("table2")
    # the solvers beyond the paper: rows (marked so) where their runs exist
    beyond = {r.label: n for n, r in registry.solvers().items() if not r.paper}
    for case, experiment in TABLE2_CASES.items():
        runs = (collect(results, experiment, log) if runs_by_case is None
                else runs_by_case.get(case, []))
        if runs:
            variants.append(f"{case}: " + _variant(runs))
        methods = {**{m: registry.by_label()[m] for m in paper["method"].unique()},
                   **beyond}
        picked = {m: _pick(runs, lambda r, s=s: r.params["solver"] == s)
                  for m, s in methods.items()}
        w = picked["WCSPH"]
        dt_w = float(np.mean(w.ds["dt"].values)) if w is not None and w.ds["dt"].size else math.nan
        wall_w = float(w.attrs["wall_seconds"]) if w is not None else math.nan
        cost_w = step_cost(w) if w is not None else math.nan
        pc = paper[paper["case"] == case]
        pw = pc[pc.method == "WCSPH"].iloc[0] if (pc.method == "WCSPH").any() else None
        kw = {"cost_w": cost_w, "pw": pw, "results": results}
        for _, p in pc.iterrows():
            rows.append(_table2_row(case, p["method"], p, picked[p["method"]], dt_w, wall_w,
                                    **kw))
        for m in beyond:  # only where the spec ran them
            if picked[m] is not None:
                rows.append(_table2_row(case, m, None, picked[m], dt_w, wall_w, **kw))
        if w is not None and w.attrs["status"] != "complete":  # ratios to a failed run
            for row in rows:
                if row["case"] == case:
                    row.update(dict.fromkeys(WCSPH_RATIOS, math.nan))
    notes = [
        "He et al. 2012 Table 2 (paper_*) beside our runs; eta = 1 %.",
        "dt_s: mean time step (WCSPH adapts it); dt_ratio = dt / dt_WCSPH; speedup = our WCSPH "
        "wall time / our wall time for the same case (ratios of our own run times); compile_s "
        "[s]: the part of the run's wall time spent in numba's compiler (compiling, or loading "
        f"the cached kernels; {NA}: the file predates it), which a speed-up verdict flags above "
        f"{COMPILE_SHARE:.0%} of the wall time.",
        "The speed-up in factors: speedup = dt_ratio / step_cost_ratio, step_cost_ratio = "
        "avg_iterations x iteration_cost_ratio (our wall time per step over WCSPH's, and the "
        "cost of one pressure iteration in WCSPH steps); the paper's (paper_*) from its dt and "
        "tsim at one simulated time: (tsim dt) / (tsim_W dt_W). wall_spread_pct: 100 (max / "
        f"min - 1) of the run's timings, the complete files of its run id in every spec's "
        f"folder ({NA}: timed once).",
        "source: rows marked 'beyond the paper' ("
        + "; ".join(f"{m}, {registry.record(n).reference}" for m, n in beyond.items())
        + ") are not in He et al.'s Table 2 and have no paper numbers; they run on the same "
        "kernel, neighbour search, walls, viscosity, force form and error definition. "
        "avg_iterations_divergence: the iterations of a divergence-free solve, where a solver "
        "has one (avg_iterations is then its constant-density solve).",
        "Our runs: " + ("; ".join(variants) if variants else "none") + ". A run that did not "
        "complete shows \"diverged at t = ...: reason\" in its result columns; the ratios to "
        "a WCSPH run that did not complete are no result (empty).",
        RUN_NOTE,
        "The same eta is not the same accuracy: PCISPH and i-LPSPH stop on the summation "
        "density of their predicted positions, IISPH and DFSPH on their linearised density "
        "prediction, so compare avg_iterations only beside the measured error columns. The "
        "like-for-like comparison is run time against measured error (`make pareto`, "
        "`lpsph figure pareto`; docs/benchmarks.md).",
    ]
    return pd.DataFrame(rows), notes


# the runs at the protocol of the paper's 3D iteration numbers (1.47 and 2.53 "after 4 s of
# simulation", section 5.2, Fig. 5; its Table 2 repeats them): experiments/fig5.toml
ITERATIONS_3D = ("water_drop_3d", "fig5")


def fig5_table(results: Path | str = "results", log=None, *,
               runs: list[Run] | None = None) -> pd.DataFrame | None:
    """The 3D iteration runs at the paper's protocol (experiments/fig5.toml: 4 s of the
    water drop, PCISPH and i-LPSPH) as Table 2's water-drop rows (no WCSPH run: no speed-up);
    runs: these instead of results/runs/fig5; None where there are none."""
    case, experiment = ITERATIONS_3D
    runs = collect(results, experiment, log) if runs is None else runs
    runs = [r for r in runs if r.params["scene"] == case]
    if not runs:
        return None
    t, _ = table2(results, log, runs_by_case={case: runs})
    return t[t.case == case].reset_index(drop=True)


def _cell(v) -> str:
    if isinstance(v, float):
        if math.isnan(v):
            return "-"
        return f"{v:.4g}"
    return str(v) if v != "" else "-"


def to_markdown(df: pd.DataFrame, notes: list[str]) -> str:
    """df as a markdown table (a row whose run did not complete shows failed_text in its
    result columns: as_results) with its notes below."""
    df = as_results(df)
    lines = ["| " + " | ".join(df.columns) + " |", "|" + "---|" * len(df.columns)]
    for _, row in df.iterrows():
        lines.append("| " + " | ".join(_cell(v) for v in row) + " |")
    return "\n".join(lines) + "\n\n" + "\n".join(f"- {n}" for n in notes) + "\n"


def _tex(s: str) -> str:
    return (s.replace("\\", "\\textbackslash{}").replace("_", "\\_").replace("%", "\\%")
            .replace("&", "\\&").replace("#", "\\#").replace("^", "\\^{}"))


def to_latex(df: pd.DataFrame, notes: list[str]) -> str:
    out = ["% " + n for n in notes]
    out.append("\\begin{tabular}{" + "l" * len(df.columns) + "}")
    out.append("\\hline")
    out.append(" & ".join(_tex(c) for c in df.columns) + " \\\\")
    out.append("\\hline")
    for _, row in df.iterrows():
        out.append(" & ".join(_tex(_cell(v)) for v in row) + " \\\\")
    out += ["\\hline", "\\end{tabular}"]
    return "\n".join(out) + "\n"


def build(name: str, results: Path | str = "results", log=None, error: str = "compression"):
    if name == "table1":
        return table1(results, log, error=error)
    if name == "table2":
        return table2(results, log)
    raise LpsphError(f"unknown table {name!r}; choose from {', '.join(TABLES)}")


def write_table(name: str, results: Path | str = "results", log=None,
                error: str = "compression") -> list[Path]:
    """Write results/tables/NAME.csv, .md and .tex (table1 with error abs: table1_abs.*);
    return the paths."""
    df, notes = build(name, results, log, error)
    if name == "table1" and error == "abs":
        name = "table1_abs"
    return write_frame(name, df, notes, results)


def write_frame(name: str, df: pd.DataFrame, notes: list[str],
                results: Path | str = "results") -> list[Path]:
    """Write df with its notes as results/tables/NAME.csv, .md and .tex; return the paths."""
    d = Path(results) / "tables"
    d.mkdir(parents=True, exist_ok=True)
    csv = d / f"{name}.csv"
    with open(csv, "w") as fh:
        fh.write("".join(f"# {n}\n" for n in notes))
        df.to_csv(fh, index=False)
    md = d / f"{name}.md"
    md.write_text(to_markdown(df, notes))
    tex = d / f"{name}.tex"
    tex.write_text(to_latex(df, notes))
    return [csv, md, tex]
