"""Physical validation (`lpsph validate`): hydrostatics, the dam-break surge front, resolution.

Outputs go to ``<results>/validation/`` (the runs' NetCDF files to ``validation/runs/``):

* **Hydrostatics** (hydrostatic_2d, hydrostatic_3d; WCSPH with artificial viscosity
  alpha = 0.3 to damp the start-up sound waves, and every other solver at its defaults; the
  quick variant runs WCSPH alone). Pressure probes (``probes.py``) in the middle of the
  tank at 7 depths z_k = k D / 8 and a height probe there; each probe is averaged over the
  last quarter of the run. Exact: p = rho0 g z with z measured from the measured free
  surface (its level differs from the initial depth D by the compression, O(eta) D).
  Relative error (p - rho0 g z) / (rho0 g z) per depth; velocity residual max |v| at the
  end, also over sqrt(2 g D). ``hydrostatic.csv`` (per depth), ``hydrostatic.md``.
* **Surge front** (dam_break_2d, every solver): ``front_position`` x_f (``probes.py``) in the
  dimensionless form of Koshizuka & Oka (1996), Z = x_f / a against T = t sqrt(2 g / a),
  a = column width, against their experiment (``lpsph/data``). Z_sim is interpolated
  linearly in time at the experiment's T > 0 up to the end of the run or until the simulated
  front reaches the far wall (x_f >= W - dx/2, W the tank width: after that the front cannot
  move, the experiment's can), whichever is first (T = 0 is Z = 1 by construction and left
  out); the table gives the RMS and max of Z_sim - Z_exp, raw and after fitting a start delay
  T0 (``fit_delay``): the experiment's gate took time to lift, so a simulated front leads it by
  a nearly constant time, and the comparison of Z_sim(T - T0) (Z = 1 before T0) with Z_exp(T)
  at the T0 of least RMS says how well the front moves once it moves. The fitted T0 (also in
  seconds) is itself a result. Each row also shows what the run rests on
  (``lpsph.pipeline.tables.RUN_COLUMNS``: wall penetrations, clamp events, stalls, the
  measured density error). ``surge_front.csv``/``.md`` (table), ``surge_front_series.csv``,
  ``surge_front.png``/``.pdf`` (raw and delay-fitted fronts).
* **Elliptical drop** (``--part elliptical_drop``; elliptical_drop_2d, every solver): the
  semi-major axis at t = 0.0076 s against Monaghan's (1994) exact solution
  (``lpsph.studies.verify.elliptical_drop``). ``elliptical_drop.csv``/``.md``,
  ``elliptical_drop.png``/``.pdf``. With ``--study resolution`` it runs at the study's
  resolutions and writes the observed order of convergence per solver
  (``elliptical_drop_convergence.csv``/``.md``/``.png``; ``lpsph.studies.verify.convergence``).
* **Work–precision** (with any exact-solution part): every run's wall time against its true
  error, ``work_precision.csv``/``.md``/``.png``.
* **Goals** (``lpsph.studies.verify.goals``): each case's error against its goal, per solver
  and resolution, from the tables in the folder (also those of earlier calls):
  ``verification_goals.csv``/``.md``.
* **Wall pressure** (``--part wall_pressure``: dam_break_buchner_2d, every solver;
  ``--part wall_pressure_3d``: dam_break_lobovsky_3d, WCSPH and DFSPH): the pressure on the
  downstream wall against Buchner (2002) and Lobovsky et al. (2014): impact time, peak and
  plateau (``lpsph.studies.verify.wall_pressure``). ``wall_pressure_<case>.csv``/``.md``,
  ``wall_pressure_<case>_series.csv``, ``wall_pressure_<case>.png``/``.pdf``.
* **Taylor-Green vortex** (``--part taylor_green``; taylor_green_2d, every solver that runs
  periodic scenes): E(t)/E(0), the fitted decay rate and the L1 velocity error at t = 0.5 s
  against the exact decaying vortex (``lpsph.studies.verify.taylor_green``).
  ``taylor_green.csv``/``.md``, ``taylor_green_series.csv``, ``taylor_green.png``/``.pdf``;
  with ``--study resolution`` at the study's resolution factors.
* **Poiseuille flow** (``--part poiseuille``; poiseuille_2d, every solver that runs periodic
  scenes): v_x(y) binned in y against the exact series of Morris et al. (1997) at t = 0.01 s,
  0.1 s and 1 s (steady), the L2 error in % of v_max (``lpsph.studies.verify.poiseuille``).
  ``poiseuille.csv``/``.md``, ``poiseuille_profiles.csv``, ``poiseuille.png``/``.pdf``.
* **Lid-driven cavity** (``--part cavity``; cavity_2d at Re = 100, every solver but LPSPH and
  i-LPSPH, whose Dirichlet p = 0 is a free-surface condition): u and v on the centre lines
  by Shepard-normalised SPH interpolation at the end of a run to steady state, against Ghia
  et al. (1982), the RMS over their interior points in % of U
  (``lpsph.studies.verify.cavity``). ``cavity.csv``/``.md``, ``cavity_profiles.csv``,
  ``cavity.png``/``.pdf``.
* **Resolution study** (``--study resolution``; WCSPH at three resolution factors): the
  front RMS deviation from the experiment and from the finest run, and the RMS relative
  hydrostatic pressure error (hydrostatic_2d), against dx. ``resolution_study.csv``/``.md``,
  ``resolution_study.png``/``.pdf``.

The solvers run at their default settings (the largest dt of the table1/table2 specs, the
adaptive time step, the default wall model and stop test). No parameter is tuned to the
experiment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lpsph import LpsphError
from lpsph.inputs import registry
from lpsph.pipeline.plotting import finish_axes, pyplot, save_figure
from lpsph.studies.verify.convergence import write_convergence, write_work_precision
from lpsph.studies.verify.goals import write_goals

DATA = Path(__file__).resolve().parents[1] / "data" / "koshizuka_oka_1996_surge_front.csv"
# the resolution study's solver: the paper's baseline, at its defaults
RESOLUTION_SOLVER = "wcsph"


def dam_solvers() -> tuple:
    """(label, run parameters) of every registered solver at its defaults (lmax 0 for those
    that take one), for the surge-front comparison."""
    return tuple((rec.label, {"solver": n}) for n, rec in registry.solvers().items())

HYDRO = {"solver": "wcsph", "alpha": 0.3}
# the parts of ``run_validation`` (the default runs the first two); the exact-solution cases
# are modules of ``lpsph.studies.verify``
PARTS = ("hydrostatic", "surge", "elliptical_drop", "taylor_green", "poiseuille", "cavity",
         "wall_pressure", "wall_pressure_3d")
# the parts with an exact solution, whose tables give the work–precision figure (the
# cavity's reference is Ghia et al.'s multigrid solution, read the same way)
EXACT_PARTS = ("elliptical_drop", "taylor_green", "poiseuille", "cavity")
T_MAX = 3.2  # [1] dimensionless end time of the dam-break runs (experiment up to 3.10)
N_DEPTHS = 7


def load_experiment(path: Path = DATA) -> np.ndarray:
    """(T, Z) rows of the Koshizuka & Oka (1996) surge front."""
    rows = []
    for line in Path(path).read_text().splitlines():
        line = line.strip()
        if line and not line.startswith("#") and line[0] not in "TZ":
            rows.append([float(v) for v in line.split(",")])
    return np.array(rows, dtype=np.float64)


def _settings(quick: bool, resolution: str | None, study_resolutions=None) -> dict:
    if quick:
        s = {"resolution": resolution or "0.5", "t_hydro_2d": 1.0, "t_hydro_3d": 0.3,
             "T_max": 2.0, "study": ("0.25", "0.375", "0.5"),
             "drop_resolution": resolution or "0.25", "wall_resolution": resolution or "0.5",
             "tg_resolution": resolution or "0.5", "flow_resolution": resolution or "0.5"}
    else:
        s = {"resolution": resolution or "1", "t_hydro_2d": 2.0, "t_hydro_3d": 0.5,
             "T_max": T_MAX, "study": ("0.5", "1", "2"), "drop_resolution": resolution or "1",
             "wall_resolution": resolution or "1", "tg_resolution": resolution or "1",
             "flow_resolution": resolution or "1"}
    if study_resolutions:
        s["study"] = tuple(study_resolutions)
    return s


def _run(scene, params, out: Path, threads, log):
    from lpsph.inputs.config import resolve
    from lpsph.run.simulate import Outputs, simulate

    cfg = resolve(scene, params)
    if log:
        log(f"validate: {scene} {params}")
    return simulate(cfg, Outputs(out, overwrite=True), threads=threads, log=log)


# -- hydrostatics -------------------------------------------------------------------------


def hydro_solvers(every: bool = True) -> tuple:
    """(label, run parameters) of the hydrostatic runs: WCSPH with alpha = 0.3 (the start-up
    sound waves damped) and, with ``every``, each other registered solver at its defaults."""
    first = (("WCSPH (alpha 0.3)", HYDRO),)
    if not every:
        return first
    return first + tuple((rec.label, {"solver": n}) for n, rec in registry.solvers().items()
                         if n != HYDRO["solver"])


def hydrostatic(scene: str, resolution: str, t_end: float, outdir: Path, threads=None, log=None,
                label: str = "WCSPH (alpha 0.3)", solver_params: dict = HYDRO):
    """One settled-tank run of one solver; returns (rows per depth, summary dict)."""
    from lpsph.inputs.scenes import SCENES

    sc = SCENES[scene].make(resolution)
    D = sc.attrs["fluid_depth"]
    if sc.dim == 2:
        xc = [0.5 * sc.attrs["tank_width"]]
        zc = []
    else:
        xc, zc = [0.0], [0.0]
    ys = [D - k * D / (N_DEPTHS + 1) for k in range(1, N_DEPTHS + 1)]
    pts = ";".join(",".join(f"{v:.9g}" for v in [*xc, y, *zc]) for y in ys)
    hpt = ",".join(f"{v:.9g}" for v in [*xc, *zc])
    params = {**solver_params, "t_end": t_end, "resolution": resolution, "probe_pressure": pts,
              "probe_height": hpt}
    slug = "" if solver_params is HYDRO else f"_{solver_params['solver']}"
    r = _run(scene, params, outdir / f"{scene}{slug}_r{resolution}.nc", threads, log)
    ds = r.dataset
    t = ds.time.values
    late = t >= 0.75 * t[-1] if t.size else np.zeros(0, bool)
    g, rho0 = float(np.linalg.norm(r.state.fluid.gravity)), r.attrs["rho0"]
    surf = float(np.nanmean(ds["probe_height_0"].values[late]))
    rows = []
    for k, y in enumerate(ys):
        p = float(np.nanmean(ds[f"probe_pressure_{k}"].values[late]))
        z = surf - y
        exact = rho0 * g * z
        rows.append({"scene": scene, "solver": label, "resolution": resolution,
                     "dx_m": r.attrs["dx"], "depth_m": z, "p_sim_Pa": p, "p_exact_Pa": exact,
                     "rel_error": (p - exact) / exact})
    vmax = float(np.sqrt((r.state.v**2).sum(axis=1)).max()) if r.state.n else math.nan
    err = np.array([row["rel_error"] for row in rows])
    summary = {"scene": scene, "solver": label, "resolution": resolution,
               "dx_m": r.attrs["dx"], "n_fluid": r.attrs["n_fluid"], "t_end_s": t_end,
               "status": r.status, "surface_m": surf, "initial_depth_m": D,
               "max_abs_rel_error": float(np.max(np.abs(err))),
               "rms_rel_error": float(np.sqrt(np.mean(err**2))),
               "v_max_m_s": vmax, "v_max_over_sqrt_2gD": vmax / math.sqrt(2 * g * D),
               "wall_s": r.wall_seconds}
    return rows, summary


# -- surge front --------------------------------------------------------------------------


# the start delays fit_delay tries, in T = t sqrt(2 g / a): a gate lifts after the start,
# never before, and by at most about half of the experiment's duration (T up to 3.1)
DELAY_RANGE = (0.0, 1.5)
DELAY_STEP = 1e-3


def front_curve(t, xf, a, g=9.81, z_stop=None):
    """The simulated front (T, Z) from T = 0 (Z = 1, the column's face), up to the first
    sample at or past Z = z_stop (the far wall; None: the whole run), and T at that sample
    (NaN if the front never gets there)."""
    T = np.asarray(t, dtype=np.float64) * math.sqrt(2 * g / a)
    Z = np.asarray(xf, dtype=np.float64) / a
    ok = np.isfinite(Z)
    T, Z = np.concatenate([[0.0], T[ok]]), np.concatenate([[1.0], Z[ok]])
    t_wall = math.nan
    if z_stop is not None:
        hit = np.flatnonzero(Z >= z_stop)
        if hit.size:
            T, Z = T[: hit[0] + 1], Z[: hit[0] + 1]
            t_wall = float(T[-1])
    return T, Z, t_wall


def deviation(T, Z, exp, delay: float = 0.0):
    """Z_sim(T - delay) - Z_exp(T) at the experiment's T in (0, T_sim_end + delay] (Z_sim = 1
    before the delay: the front has not moved): the deviations, one per experiment point."""
    Ts = np.asarray(T) + delay
    sel = (exp[:, 0] > 0) & (exp[:, 0] <= Ts[-1] * (1 + 1e-9) + 1e-12)
    return np.interp(exp[sel, 0], Ts, Z, left=1.0) - exp[sel, 1]


def front_metrics(t, xf, a, exp, g=9.81, z_stop=None):
    """Z_sim - Z_exp at the experiment's T in (0, T_end], T_end the end of the run or the
    time the front reaches Z = z_stop (the far wall): (rms, max |dev|, points, T, Z)."""
    T, Z, _ = front_curve(t, xf, a, g, z_stop)
    dev = deviation(T, Z, exp)
    if not dev.size:
        return math.nan, math.nan, 0, T, Z
    return float(np.sqrt(np.mean(dev**2))), float(np.max(np.abs(dev))), int(dev.size), T, Z


def fit_delay(T, Z, exp, lo: float = DELAY_RANGE[0], hi: float = DELAY_RANGE[1],
              step: float = DELAY_STEP) -> tuple[float, float, float, int]:
    """The start delay T0 in [lo, hi] (dimensionless T) that minimises the RMS of
    Z_sim(T - T0) - Z_exp(T) over the experiment points the shifted front covers (``deviation``;
    at least as many as without a delay, so the fit cannot drop points), searched on a grid
    of the given step: (T0, rms, max |dev|, points); NaNs where nothing is covered."""
    n0 = deviation(T, Z, exp).size
    best = (math.nan, math.inf, math.nan, 0)
    for d in np.arange(lo, hi + 0.5 * step, step):
        dev = deviation(T, Z, exp, float(d))
        if not dev.size or dev.size < n0:
            continue
        rms = float(np.sqrt(np.mean(dev**2)))
        if rms < best[1]:
            best = (float(d), rms, float(np.max(np.abs(dev))), int(dev.size))
    return best if math.isfinite(best[1]) else (math.nan, math.nan, math.nan, 0)


def surge_front(label, params, resolution, T_max, outdir, threads=None, log=None, g=9.81):
    from lpsph.inputs.scenes import SCENES

    sc = SCENES["dam_break_2d"].make(resolution)
    a = sc.attrs["column_width"]
    t_end = T_max / math.sqrt(2 * g / a)
    slug = label.lower().replace(" ", "_").replace("=", "").replace("-", "")
    out = outdir / f"dam_break_2d_{slug}_r{resolution}.nc"
    r = _run("dam_break_2d", {**params, "t_end": t_end, "resolution": resolution}, out, threads,
             log)
    ds = r.dataset
    exp = load_experiment()
    z_stop = (sc.attrs["tank_width"] - 0.5 * sc.dx) / a  # the far wall
    T, Z, t_wall = front_curve(ds.time.values, ds["front_position"].values, a, g, z_stop)
    rms, mx, npts, _, _ = front_metrics(ds.time.values, ds["front_position"].values, a, exp, g,
                                        z_stop)
    delay, rms_f, mx_f, npts_f = fit_delay(T, Z, exp)
    row = {"method": label, "solver": params["solver"], "resolution": resolution,
           "dx_m": r.attrs["dx"], "n_fluid": r.attrs["n_fluid"],
           "dt": "auto" if params.get("dt") is None else params["dt"],
           "status": r.status, "T_end": float(ds.time.values[-1] * math.sqrt(2 * g / a))
           if ds.time.size else 0.0, "T_far_wall": t_wall, "points": npts, "rms_dZ": rms,
           "max_abs_dZ": mx, "delay_T": delay, "delay_s": delay / math.sqrt(2 * g / a),
           "points_fitted": npts_f, "rms_dZ_fitted": rms_f, "max_abs_dZ_fitted": mx_f,
           "Z_at_T_end": float(ds["front_position"].values[-1] / a) if ds.time.size else 1.0,
           "steps": r.steps, "wall_s": r.wall_seconds, **_quality(out)}
    return row, T, Z


def _quality(path: Path) -> dict:
    """What the run in ``path`` rests on (lpsph.pipeline.tables.run_quality)."""
    from lpsph.pipeline.tables import RUN_COLUMNS, open_run, run_quality

    run = open_run(path)
    return run_quality(run) if run is not None else dict.fromkeys(RUN_COLUMNS, math.nan)


# -- output -------------------------------------------------------------------------------


def _md(df, floatfmt=".4g") -> str:
    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, row in df.iterrows():
        cells = []
        for c in cols:
            v = row[c]
            cells.append(format(v, floatfmt) if isinstance(v, float) else str(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _front_figure(curves, exp, path: Path, title: str) -> list[Path]:
    """The fronts against the experiment: as run (left) and shifted by their fitted start
    delays (right); each curve ends where the comparison ends (far wall or end of run)."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for ax, fitted in zip(axes, (False, True), strict=True):
        ax.plot(exp[:, 0], exp[:, 1], "ko", mfc="none",
                label="Koshizuka & Oka 1996 (experiment)")
        for k, (label, solver, T, Z, delay) in enumerate(curves):
            st = registry.style(solver)
            d = delay if fitted and math.isfinite(delay) else 0.0
            ax.plot(np.concatenate([[0.0], T + d]) if d > 0 else T,
                    np.concatenate([[1.0], Z]) if d > 0 else Z, color=st["color"],
                    linestyle=["-", "--", "-.", ":"][k % 4],
                    label=f"{label} (T0 = {delay:.3g})" if fitted else label)
        finish_axes(ax, "T = t sqrt(2 g / a)", "Z = x_front / a",
                    title + (", shifted by the fitted start delay T0" if fitted else
                             ", as run"), legend=7)
    return save_figure(fig, path)


def _study_figure(df, path: Path) -> list[Path]:
    plt = pyplot()
    fig, axs = plt.subplots(1, 2, figsize=(9, 3.6))
    axs[0].loglog(df.front_dx_m, df.front_rms_dZ_vs_experiment, "s-", label="vs experiment")
    fin = df.front_rms_dZ_vs_finest.values[:-1]
    axs[0].loglog(df.front_dx_m.values[:-1], fin, "o--", label="vs finest run")
    axs[0].set_xlabel("dx [m] (dam_break_2d)")
    axs[0].set_ylabel("RMS of Z deviation")
    axs[0].legend(fontsize=8)
    axs[1].loglog(df.hydro_dx_m, df.hydro_rms_rel_error, "s-")
    axs[1].set_xlabel("dx [m] (hydrostatic_2d)")
    axs[1].set_ylabel("RMS relative pressure error")
    for ax in axs:
        ax.grid(alpha=0.3, which="both")
    fig.suptitle("Resolution study, WCSPH", fontsize=10)
    return save_figure(fig, path)


@dataclass
class Part:
    """What a part of ``run_validation`` is given: the folder, the settings, the flags."""

    vdir: Path
    s: dict
    quick: bool
    study: bool
    tag: str
    threads: int | None
    log: object

    @property
    def rdir(self) -> Path:
        return self.vdir / "runs"


def hydrostatic_part(c: Part) -> list[Path]:
    import pandas as pd

    vdir, s, quick, res = c.vdir, c.s, c.quick, c.s["resolution"]
    rows, summ = [], []
    for label, params in hydro_solvers(every=not quick):
        for scene, t_end in (("hydrostatic_2d", s["t_hydro_2d"]),
                             ("hydrostatic_3d", s["t_hydro_3d"])):
            r, sm = hydrostatic(scene, res, t_end, c.rdir, c.threads, c.log, label, params)
            rows += r
            summ.append(sm)
    per = pd.DataFrame(rows)
    sm = pd.DataFrame(summ)
    per.to_csv(vdir / "hydrostatic.csv", index=False)
    sm.to_csv(vdir / "hydrostatic_summary.csv", index=False)
    show = per.assign(rel_error_pct=100 * per.rel_error).drop(columns=["rel_error"])
    text = (f"Hydrostatic tanks, {c.tag}: WCSPH with alpha = 0.3"
            + (" (the quick variant runs it alone)" if quick else
               " and every other solver at its defaults")
            + ": pressure probes in the middle of the tank, averaged over the last quarter "
            "of the run, against rho0 g z (z below the measured free surface).\n\n"
            + _md(show) + "\nSummary (v_max: largest particle speed at the end):\n\n"
            + _md(sm))
    (vdir / "hydrostatic.md").write_text(text)
    return [vdir / "hydrostatic.csv", vdir / "hydrostatic_summary.csv", vdir / "hydrostatic.md"]


def surge_part(c: Part) -> list[Path]:
    import pandas as pd

    vdir = c.vdir
    exp = load_experiment()
    rows, curves, series = [], [], []
    for label, params in dam_solvers():
        row, T, Z = surge_front(label, params, c.s["resolution"], c.s["T_max"], c.rdir,
                                c.threads, c.log)
        rows.append(row)
        curves.append((label, params["solver"], T, Z, row["delay_T"]))
        series.append(pd.DataFrame({"method": label, "T": T, "Z": Z}))
    df = pd.DataFrame(rows)
    df.to_csv(vdir / "surge_front.csv", index=False)
    pd.concat(series).to_csv(vdir / "surge_front_series.csv", index=False)
    (vdir / "surge_front.md").write_text(
        f"Dam-break surge front Z = x/a against T = t sqrt(2g/a), {c.tag}, against Koshizuka "
        "& Oka (1996) at their T in (0, T_end], T_end the end of the run or T_far_wall, "
        "when the simulated front reaches the far wall (x >= W - dx/2), whichever is "
        "first. rms_dZ, max_abs_dZ: RMS and max |Z_sim - Z_exp| as run; delay_T (delay_s "
        "in seconds): the start delay T0 that minimises the RMS of Z_sim(T - T0) - "
        f"Z_exp(T) (T0 in {DELAY_RANGE[0]:g}-{DELAY_RANGE[1]:g}; the experiment's gate "
        "took time to lift), with rms_dZ_fitted, max_abs_dZ_fitted over points_fitted "
        "points. The other columns: what each run rests on, as in Table 1 and 2 "
        "(wall penetrations, clamp events and the energy they removed, stalled steps, "
        "steps at max_iterations, measured density error in %).\n\n" + _md(df))
    return [vdir / "surge_front.csv", vdir / "surge_front_series.csv", vdir / "surge_front.md",
            *_front_figure(curves, exp, vdir / "surge_front", f"2D dam break surge front, {c.tag}")]


def elliptical_drop_runs(c: Part) -> list[Path]:
    from lpsph.studies.verify.elliptical_drop import elliptical_drop_part

    drop_res = c.s["study"] if c.study else (c.s["drop_resolution"],)
    out = elliptical_drop_part(c.vdir, drop_res, c.threads, c.log, md=_md)
    return out + (write_convergence(c.vdir, "elliptical_drop", md=_md) if c.study else [])


def taylor_green_runs(c: Part) -> list[Path]:
    """At the study's factors with the resolution study (rows per factor, the figure of the
    finest), and the observed orders."""
    from lpsph.inputs.scenes import SCENES
    from lpsph.studies.verify.taylor_green import taylor_green_part

    factor = SCENES["taylor_green_2d"].resolution_factor
    tg_res = tuple(sorted(c.s["study"], key=factor)) if c.study else (c.s["tg_resolution"],)
    out = taylor_green_part(c.vdir, tg_res, c.threads, c.log, md=_md)
    return out + (write_convergence(c.vdir, "taylor_green", md=_md) if c.study else [])


def poiseuille_runs(c: Part) -> list[Path]:
    """At the study's factors with the resolution study, and the observed orders."""
    from lpsph.inputs.scenes import SCENES
    from lpsph.studies.verify.poiseuille import poiseuille_part

    factor = SCENES["poiseuille_2d"].resolution_factor
    res = tuple(sorted(c.s["study"], key=factor)) if c.study else (c.s["flow_resolution"],)
    out = poiseuille_part(c.vdir, res, c.threads, c.log, md=_md)
    return out + (write_convergence(c.vdir, "poiseuille", md=_md) if c.study else [])


def cavity_runs(c: Part) -> list[Path]:
    """At --resolution alone (a run to steady state is long; no resolution study)."""
    from lpsph.studies.verify.cavity import cavity_part

    return cavity_part(c.vdir, (c.s["flow_resolution"],), c.threads, c.log, md=_md,
                       quick=c.quick)


def wall_pressure_runs(case: str):
    def run(c: Part) -> list[Path]:
        from lpsph.studies.verify.wall_pressure import wall_pressure_part

        return wall_pressure_part(c.vdir, case, c.s["wall_resolution"], threads=c.threads,
                                  log=c.log, md=_md, tag=c.tag)
    return run


# what each part runs, in the order of PARTS
PART_RUNS = {"hydrostatic": hydrostatic_part, "surge": surge_part,
             "elliptical_drop": elliptical_drop_runs, "taylor_green": taylor_green_runs,
             "poiseuille": poiseuille_runs, "cavity": cavity_runs,
             "wall_pressure": wall_pressure_runs("buchner_2d"),
             "wall_pressure_3d": wall_pressure_runs("lobovsky_3d")}


def run_validation(results: Path | str = "results", quick: bool = False,
                   resolution: str | None = None, study: bool = False, parts=("hydrostatic", "surge"),
                   threads: int | None = None, log=None, study_resolutions=None) -> list[Path]:
    """Run the validation cases and write the tables and figures; returns the paths."""
    bad = [p for p in parts if p not in PARTS]
    if bad:
        raise LpsphError(f"unknown validation part {bad[0]!r}; choose from {', '.join(PARTS)}")
    s = _settings(quick, resolution, study_resolutions)
    vdir = Path(results) / "validation"
    (vdir / "runs").mkdir(parents=True, exist_ok=True)
    tag = f"resolution {s['resolution']}" + (" (quick)" if quick else "")
    c = Part(vdir, s, quick, study, tag, threads, log)
    written = []
    for name in PARTS:
        if name in parts:
            written += PART_RUNS[name](c)
    if study:
        written += resolution_study(vdir, s, threads, log, quick)
    written += write_work_precision(vdir, [p for p in EXACT_PARTS if p in parts], md=_md)
    written += write_goals(vdir, md=_md)
    return written


def resolution_study(vdir: Path, s: dict, threads=None, log=None, quick=False) -> list[Path]:
    import pandas as pd

    from lpsph.inputs.scenes import SCENES

    rdir = vdir / "runs"
    exp = load_experiment()
    label, params = registry.label(RESOLUTION_SOLVER), {"solver": RESOLUTION_SOLVER}
    rows, fronts = [], []
    order = sorted(s["study"], key=lambda r: SCENES["dam_break_2d"].resolution_factor(r))
    for res in order:
        fr, T, Z = surge_front(label, params, res, s["T_max"], rdir, threads, log)
        _, hs = hydrostatic("hydrostatic_2d", res, s["t_hydro_2d"], rdir, threads, log)
        fronts.append((T, Z))
        rows.append({"resolution": res, "front_dx_m": fr["dx_m"], "front_status": fr["status"],
                     "front_rms_dZ_vs_experiment": fr["rms_dZ"],
                     "front_max_abs_dZ_vs_experiment": fr["max_abs_dZ"],
                     "hydro_dx_m": hs["dx_m"], "hydro_status": hs["status"],
                     "hydro_rms_rel_error": hs["rms_rel_error"],
                     "hydro_max_abs_rel_error": hs["max_abs_rel_error"],
                     "hydro_v_max_m_s": hs["v_max_m_s"]})
    # self-convergence: deviation from the finest run on the experiment's T points
    Tf, Zf = fronts[-1]
    sel = (exp[:, 0] > 0) & (exp[:, 0] <= Tf[-1])
    for row, (T, Z) in zip(rows, fronts, strict=True):
        m = sel & (exp[:, 0] <= T[-1])
        d = np.interp(exp[m, 0], T, Z) - np.interp(exp[m, 0], Tf, Zf)
        row["front_rms_dZ_vs_finest"] = float(np.sqrt(np.mean(d**2))) if m.any() else math.nan
    df = pd.DataFrame(rows)
    df.to_csv(vdir / "resolution_study.csv", index=False)

    def falls(c):
        return bool(np.all(np.diff(df[c].values) < 0))

    def change(c):
        v = df[c].values
        return f"{v[0]:.4g} -> {v[-1]:.4g} (x{v[-1] / v[0]:.2f} from the coarsest to the finest)"

    verdict = (f"Front RMS deviation from the experiment: {change('front_rms_dZ_vs_experiment')}, "
               f"falls at every refinement: {falls('front_rms_dZ_vs_experiment')}. Hydrostatic RMS "
               f"error: {change('hydro_rms_rel_error')}, falls at every refinement: "
               f"{falls('hydro_rms_rel_error')}.")
    (vdir / "resolution_study.md").write_text(
        f"Resolution study, WCSPH{' (quick)' if quick else ''}: dam_break_2d to T = {s['T_max']}, "
        f"hydrostatic_2d to t = {s['t_hydro_2d']} s.\n\n" + _md(df) + f"\n{verdict}\n")
    return [vdir / "resolution_study.csv", vdir / "resolution_study.md",
            *_study_figure(df, vdir / "resolution_study")]
