"""Dam-break pressure on the downstream wall against experiments: `lpsph validate --part
wall_pressure` (2D, Buchner 2002) and `--part wall_pressure_3d` (3D, Lobovsky et al. 2014).

Scenes ``dam_break_buchner_2d`` and ``dam_break_lobovsky_3d``
(``lpsph.inputs.experiment_scenes``); data in ``lpsph/data/`` (digitised points, sources in
the files' headers). Every run records the scene's wall sensors as ``sensor_pressure_<k>``
[Pa] (``lpsph.run.probes.WallSensors``: the Shepard-normalised fluid pressure within 2h of
the sensor moved dx/2 into the fluid). Compared (sensor 0: 0.2H in 2D, 3 mm in 3D):

    P = p / (rho0 g H)  against  T = t sqrt(g / H)     (H the column height)

* impact time T_i: the first time P reaches P_th = IMPACT_FRACTION (1/2) of the
  experiment's plateau level (linear interpolation between samples). A threshold on the
  plateau rather than on the peak: a simulated peak is smoothed by the probe's support and
  may stay far below the experiment's (2.8 at 3 mm in 3D), while the plateau is the level
  both must reach; half of it is above the experiment's noise before the impact (|P| up to
  0.16 in 2D). The experiment's T_i is measured the same way on its points (sorted by T).
* peak: max P over [T_i, T_i + PEAK_WINDOW] (0.5), the first impact;
* plateau: the time-weighted mean of P over T in PLATEAU (3 to 5), after the impact and
  before the reflected wave returns (near T = 5.5-6).

Goals (docs/VERIFICATION.md): impact time within 5 %, plateau within 10 %; the peak is
reported, not held to a goal. Every solver runs at its defaults (as in the surge part); no
parameter is tuned to the experiment. Outputs in ``<results>/validation/``:
``wall_pressure_<case>.csv``/``.md`` (one row per solver), ``wall_pressure_<case>_series.csv``
and ``wall_pressure_<case>.png``/``.pdf`` (P against T with the experiment).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lpsph.inputs import registry
from lpsph.pipeline.plotting import finish_axes, pyplot, save_figure

DATA = Path(__file__).resolve().parents[2] / "data"
IMPACT_FRACTION = 0.5  # [1] impact threshold over the experiment's plateau level
PEAK_WINDOW = 0.5  # [1] the first impact's peak: max P over [T_i, T_i + this]
PLATEAU = (3.0, 5.0)  # [1] the plateau window in T
IMPACT_GOAL_PCT = 5.0
PLATEAU_GOAL_PCT = 10.0


@dataclass(frozen=True)
class Case:
    name: str  # the part's case name, in the file names
    scene: str
    data: str  # file in lpsph/data
    reference: str
    T_max: float  # [1] dimensionless end time (the data's extent)
    solvers: tuple | None  # solver names; None: every registered solver
    sensor: int = 0  # the compared sensor (sensor_pressure_<k>)


CASES = {
    "buchner_2d": Case("buchner_2d", "dam_break_buchner_2d", "buchner_2002_wall_pressure_2d.csv",
                       "Buchner 2002 (experiment, 0.2H)", 7.4, None),
    # the 3D case runs two solvers by default, one weakly compressible (WCSPH, the paper's
    # baseline) and one incompressible (DFSPH), to keep the slower part to two runs
    # (measured at resolution 1, one thread: 77 s and 44 s); wall_pressure_part(solvers=)
    # runs any others
    "lobovsky_3d": Case("lobovsky_3d", "dam_break_lobovsky_3d",
                        "lobovsky_2014_wall_pressure_3mm.csv",
                        "Lobovsky et al. 2014 (experiment, 3 mm)", 7.0, ("wcsph", "dfsph")),
}


def load_experiment(path) -> np.ndarray:
    """(T, P) rows of a digitised wall-pressure file, sorted by T and, at equal T, by P (the
    points of a vertical rise then climb)."""
    rows = []
    for line in Path(path).read_text().splitlines():
        line = line.strip()
        if line and not line.startswith("#") and line[0] not in "TP":
            rows.append([float(v) for v in line.split(",")])
    a = np.array(rows, dtype=np.float64).reshape(-1, 2)
    return a[np.lexsort((a[:, 1], a[:, 0]))]


def _finite(T, P):
    T = np.asarray(T, dtype=np.float64)
    P = np.asarray(P, dtype=np.float64)
    ok = np.isfinite(T) & np.isfinite(P)
    return T[ok], P[ok]


def impact_time(T, P, threshold: float) -> float:
    """The first T at which P reaches ``threshold``, interpolated linearly between the
    samples before and at the crossing (NaN samples, e.g. no fluid at the probe yet, are
    skipped); NaN if P never reaches it."""
    T, P = _finite(T, P)
    hit = np.flatnonzero(P >= threshold)
    if not hit.size:
        return math.nan
    k = int(hit[0])
    if k == 0 or P[k] == P[k - 1]:
        return float(T[k])
    return float(T[k - 1] + (threshold - P[k - 1]) * (T[k] - T[k - 1]) / (P[k] - P[k - 1]))


def peak(T, P, t_impact: float, window: float = PEAK_WINDOW) -> tuple[float, float]:
    """(max P, its T) over [t_impact, t_impact + window]; NaNs if no sample lies there."""
    T, P = _finite(T, P)
    sel = (T >= t_impact) & (T <= t_impact + window)
    if not math.isfinite(t_impact) or not sel.any():
        return math.nan, math.nan
    k = int(np.argmax(np.where(sel, P, -np.inf)))
    return float(P[k]), float(T[k])


def plateau(T, P, lo: float = PLATEAU[0], hi: float = PLATEAU[1]) -> float:
    """The time-weighted mean of P over [lo, hi]: the trapezoid integral of the piecewise
    linear P(T) (values at lo and hi interpolated; samples at equal T averaged) over
    hi - lo. NaN unless the samples cover [lo, hi]."""
    T, P = _finite(T, P)
    if not T.size or T[0] > lo or T[-1] < hi:
        return math.nan
    Tu, inv = np.unique(T, return_inverse=True)
    Pu = np.bincount(inv, weights=P) / np.bincount(inv)
    inner = (Tu > lo) & (Tu < hi)
    t = np.concatenate([[lo], Tu[inner], [hi]])
    p = np.concatenate([[np.interp(lo, Tu, Pu)], Pu[inner], [np.interp(hi, Tu, Pu)]])
    return float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(t)) / (hi - lo))


def metrics(T, P, threshold: float) -> dict:
    """Impact time, first peak (and its T) and plateau of one series (module docstring)."""
    ti = impact_time(T, P, threshold)
    pk, tpk = peak(T, P, ti)
    return {"T_impact": ti, "P_peak": pk, "T_peak": tpk, "P_plateau": plateau(T, P)}


def reference(case: Case) -> tuple[np.ndarray, dict, float]:
    """The experiment of ``case``: its (T, P) points, its metrics and the impact threshold."""
    exp = load_experiment(DATA / case.data)
    thr = IMPACT_FRACTION * plateau(exp[:, 0], exp[:, 1])
    return exp, metrics(exp[:, 0], exp[:, 1], thr), thr


def compare(sim: dict, exp: dict) -> dict:
    """Errors in % of the simulated metrics against the experiment's, and the goals met."""
    ti = 100.0 * (sim["T_impact"] / exp["T_impact"] - 1.0)
    pl = 100.0 * (sim["P_plateau"] / exp["P_plateau"] - 1.0)
    return {"T_impact_error_pct": ti, "plateau_error_pct": pl,
            "peak_ratio": sim["P_peak"] / exp["P_peak"],
            "impact_within_goal": bool(abs(ti) <= IMPACT_GOAL_PCT),
            "plateau_within_goal": bool(abs(pl) <= PLATEAU_GOAL_PCT)}


def case_solvers(case: Case, solvers=None) -> tuple:
    """(label, run parameters) of the case's solvers at their defaults (``solvers``: names
    that replace the case's own list; every registered solver when both are None)."""
    names = solvers or case.solvers or tuple(registry.solvers())
    return tuple((registry.label(n), {"solver": n}) for n in names)


def run_case(case: Case, label: str, params: dict, resolution: str, outdir: Path,
             T_max: float | None = None, threads=None, log=None) -> tuple[dict, np.ndarray,
                                                                          np.ndarray]:
    """One run of ``case``; returns (its table row, T, P of the compared sensor)."""
    from lpsph.inputs.config import resolve
    from lpsph.inputs.scenes import SCENES
    from lpsph.run.simulate import Outputs, simulate

    cfg = resolve(case.scene, {**params, "resolution": resolution})
    g, rho0 = cfg.params["gravity"], cfg.params["rho0"]
    scene = SCENES[case.scene].make(resolution, **cfg.scene_params)
    H = scene.attrs["column_height"]
    tscale = math.sqrt(g / H)
    t_end = (T_max or case.T_max) / tscale
    cfg = resolve(case.scene, {**params, "resolution": resolution, "t_end": t_end})
    if log:
        log(f"validate: {case.scene} {params} resolution {resolution}")
    out = Path(outdir) / f"wall_pressure_{case.name}_{params['solver']}_r{resolution}.nc"
    r = simulate(cfg, Outputs(out, overwrite=True), threads=threads, log=log)
    ds = r.dataset
    T = ds.time.values * tscale
    P = ds[f"sensor_pressure_{case.sensor}"].values / (rho0 * g * H)
    _, exp_m, thr = reference(case)
    sim = metrics(T, P, thr)
    row = {"method": label, "solver": params["solver"], "resolution": resolution,
           "dx_m": scene.dx, "n_fluid": scene.n_fluid, "status": r.status,
           "T_end": float(T[-1]) if T.size else 0.0, "steps": r.steps,
           "sensor": ds.attrs.get(f"sensor_pressure_{case.sensor}_position", ""),
           "probe_radius_m": 2.0 * scene.h, **sim, **compare(sim, exp_m),
           "wall_s": r.wall_seconds}
    return row, T, P


SMOOTH_T = 0.1  # [1] the figure's running mean (for the eye only; the metrics use the raw series)


def running_mean(T, P, width: float = SMOOTH_T) -> tuple[np.ndarray, np.ndarray]:
    """P(T) interpolated on a uniform grid of step width / 10 (NaN samples skipped) and
    averaged over a box of ``width`` in T: (T grid, mean)."""
    T, P = _finite(T, P)
    if T.size < 2:
        return T, P
    step = width / 10.0
    grid = np.arange(T[0], T[-1], step)
    pg = np.interp(grid, T, P)
    return grid, np.convolve(pg, np.ones(10) / 10.0, mode="same")


def _figure(case: Case, exp, exp_m, thr, curves, path: Path, title: str) -> list[Path]:
    """P against T with the experiment: the raw series (left; the axis clipped to twice the
    experiment's range) and their running means over SMOOTH_T (right)."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.4), sharey=True)
    top = 2.0 * float(exp[:, 1].max())
    for ax, smooth in zip(axes, (False, True), strict=True):
        ax.plot(exp[:, 0], exp[:, 1], "ko", mfc="none", ms=4, label=case.reference, zorder=5)
        for k, (label, solver, T, P) in enumerate(curves):
            st = registry.style(solver)
            t, p = running_mean(T, P) if smooth else (T, P)
            ax.plot(t, p, color=st["color"], lw=0.8, linestyle=["-", "--", "-.", ":"][k % 4],
                    label=label)
        ax.axvspan(*PLATEAU, color="0.92", zorder=0)
        ax.axhline(thr, color="0.5", lw=0.6, ls=":")
        ax.axvline(exp_m["T_impact"], color="k", lw=0.6, ls=":")
        ax.set_ylim(-0.2 * top, top)
        finish_axes(ax, "T = t sqrt(g / H)", "P = p / (rho0 g H)",
                    title + (f", running mean over T {SMOOTH_T:g}" if smooth else
                             ", as recorded (clipped)"), legend=7)
    return save_figure(fig, path)


def wall_pressure_part(vdir: Path, case_name: str, resolution: str, T_max: float | None = None,
                       threads=None, log=None, md=None, solvers=None, tag: str = "") -> list[Path]:
    """Every solver of the case: the table, the series and the figure; returns the paths."""
    import pandas as pd

    case = CASES[case_name]
    rdir = Path(vdir) / "runs"
    rdir.mkdir(parents=True, exist_ok=True)
    exp, exp_m, thr = reference(case)
    rows, curves, series = [], [], []
    for label, params in case_solvers(case, solvers):
        row, T, P = run_case(case, label, params, resolution, rdir, T_max, threads, log)
        rows.append(row)
        curves.append((label, params["solver"], T, P))
        series.append(pd.DataFrame({"method": label, "T": T, "P": P}))
    df = pd.DataFrame(rows)
    stem = Path(vdir) / f"wall_pressure_{case.name}"
    csv = stem.with_suffix(".csv")
    df.to_csv(csv, index=False)
    ser = stem.with_name(stem.name + "_series.csv")
    pd.concat(series).to_csv(ser, index=False)
    show = df[["method", "dx_m", "status", "steps", "T_impact", "T_impact_error_pct",
               "impact_within_goal", "P_peak", "T_peak", "P_plateau", "plateau_error_pct",
               "plateau_within_goal", "wall_s"]]
    text = (f"Dam-break wall pressure, {case.scene} {tag}, sensor {rows[0]['sensor'] if rows else ''}"
            f" m against {case.reference}: P = p / (rho0 g H) against T = t sqrt(g / H). "
            f"Experiment: impact T_i = {exp_m['T_impact']:.4g} (first P >= {thr:.4g}, half its "
            f"plateau), peak {exp_m['P_peak']:.4g} at T = {exp_m['T_peak']:.4g}, plateau "
            f"(mean over T {PLATEAU[0]:g}-{PLATEAU[1]:g}) {exp_m['P_plateau']:.4g}. Goals: "
            f"impact time within {IMPACT_GOAL_PCT:g} %, plateau within {PLATEAU_GOAL_PCT:g} %; "
            "peaks reported, not held to a goal. Probe: Shepard-normalised fluid pressure "
            "within 2h of the sensor moved dx/2 into the fluid (probe_radius_m = 2h in the "
            "csv).\n\n")
    text += md(show) if md is not None else show.to_string(index=False) + "\n"
    mdp = stem.with_suffix(".md")
    mdp.write_text(text)
    dx = rows[0]["dx_m"] if rows else math.nan
    return [csv, ser, mdp] + _figure(case, exp, exp_m, thr, curves, stem,
                                     f"Wall pressure, {case.scene}, dx = {dx:g} m {tag}")
