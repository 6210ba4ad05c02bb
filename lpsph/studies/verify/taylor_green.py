"""The 2D Taylor-Green vortex (Taylor & Green 1937): `lpsph validate --part taylor_green`.

Scene ``taylor_green_2d`` (``lpsph.inputs.periodic_scenes``): the unit square, periodic in x
and y, no walls, no gravity, U = 1 m/s, Re = 100 (nu = 0.01 m^2/s, the run's mu = rho0 nu),
the exact velocity and pressure at t = 0, signed pressure (pressure_clamp off), to
t = 0.5 s. The exact solution (``periodic_scenes.taylor_green_field``) decays as

    u = -U e^{bt} cos(2 pi x) sin(2 pi y),  v = U e^{bt} sin(2 pi x) cos(2 pi y),
    b = -8 pi^2 nu / L^2,   E(t) / E(0) = exp(-16 pi^2 nu t / L^2)  (0.454 at 0.5 s).

Measured (``measure``), from the run's ``kinetic_energy`` series (1/2 m sum |v|^2 at the end
of every step; equal masses) over E(0) of the initial velocities:
* E(t_end) / E(0) against the exact value, the error in %; the largest E / E0 of the run and
  the RMS over the steps of E / E_exact - 1 in % (a run whose energy rose and fell again
  can end near the exact value: these say whether it followed it);
* the decay rate k of E / E0 = exp(-k t), fitted by least squares to log(E / E0) over every
  step (through the origin), against the exact 16 pi^2 nu / L^2 (1.579 1/s);
* the relative L1 error of the velocity at the end, sum_i |v_i - v_exact(x_i, t)| /
  sum_i |v_exact(x_i, t)| (vector norms, the particles' own positions).

Goal (docs/verification.md): E(0.5 s) / E(0) within 5 % of the exact value for DFSPH and
PCISPH at the default resolution (``goal_met``; ``followed_exact`` says whether the run also
kept the RMS deviation over its steps within 5 %). Every registered solver runs at its defaults with the
scene's run defaults, and again with particle shifting (``VARIANTS``: ``shifting = lind``,
rows labelled "<solver> + shifting" with the same ``solver``, so the goals give a verdict
for each); LPSPH and i-LPSPH refuse periodic scenes (a row says so). No parameter
is tuned to the case. Outputs in ``<results>/validation/``: ``taylor_green.csv``/``.md``,
``taylor_green_series.csv`` (E / E0 against t per solver) and ``taylor_green.png``/``.pdf``
(E / E0 against t with the exact curve).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from lpsph import LpsphError
from lpsph.inputs import registry
from lpsph.inputs.periodic_scenes import taylor_green_energy_ratio, taylor_green_field
from lpsph.pipeline.plotting import finish_axes, pyplot, save_figure

SCENE = "taylor_green_2d"
T_END = 0.5  # [s]
GOAL_PCT = 5.0  # [%] the goal's bound on the error of E(T_END) / E(0)
GOAL_SOLVERS = ("dfsph", "pcisph")


def fitted_decay_rate(t: np.ndarray, ratio: np.ndarray) -> float:
    """k [1/s] of E / E0 = exp(-k t) by least squares on log(E / E0) through the origin
    (t [s]; the positive ratios only); NaN without any."""
    t = np.asarray(t, dtype=np.float64)
    r = np.asarray(ratio, dtype=np.float64)
    ok = np.isfinite(r) & (r > 0) & (t > 0)
    if not ok.any():
        return math.nan
    return float(-(t[ok] * np.log(r[ok])).sum() / (t[ok] ** 2).sum())


def l1_velocity_error(x: np.ndarray, v: np.ndarray, t: float, speed: float, length: float,
                      nu: float) -> float:
    """sum_i |v_i - v_exact(x_i, t)| / sum_i |v_exact(x_i, t)| [1] (x [m], v [m/s], (n, >= 2))."""
    u, w, _ = taylor_green_field(x[:, 0], x[:, 1], t, speed, length, nu)
    err = np.hypot(v[:, 0] - u, v[:, 1] - w).sum()
    return float(err / np.hypot(u, w).sum())


def measure(t: np.ndarray, ke: np.ndarray, e0: float, x: np.ndarray, v: np.ndarray,
            speed: float, length: float, nu: float) -> dict:
    """The measures of the module docstring from the kinetic-energy series ke [J] at times t
    [s], E(0) = e0 [J], and the final positions x and velocities v."""
    t = np.asarray(t, dtype=np.float64)
    ratio = np.asarray(ke, dtype=np.float64) / e0
    t_end = float(t[-1]) if t.size else 0.0
    exact = taylor_green_energy_ratio(t_end, length, nu)
    e_end = float(ratio[-1]) if ratio.size else math.nan
    k = fitted_decay_rate(t, ratio)
    k_exact = 16.0 * math.pi**2 * nu / length**2
    ex = np.exp(-k_exact * t)
    rms = float(np.sqrt(np.mean((ratio / ex - 1.0) ** 2))) if t.size else math.nan
    return {"t": t_end, "E_ratio": e_end, "E_ratio_exact": exact,
            "E_error_pct": 100.0 * (e_end / exact - 1.0),
            "E_ratio_max": float(ratio.max()) if t.size else math.nan,
            "E_rms_error_pct": 100.0 * rms,
            "decay_rate": k, "decay_rate_exact": k_exact,
            "decay_rate_error_pct": 100.0 * (k / k_exact - 1.0),
            "l1_velocity_error": l1_velocity_error(x, v, t_end, speed, length, nu)}


def tg_solvers() -> tuple:
    """(label, run parameters) of every registered solver at its defaults."""
    return tuple((rec.label, {"solver": n}) for n, rec in registry.solvers().items())


# each solver that runs the vortex runs it again with this variant: (label suffix, the
# parameters it adds); its rows keep the solver's ``solver`` value (the goals read it) with
# the label in ``method``
VARIANTS = ((" + shifting", {"shifting": "lind"}),)


def _run_name(params: dict) -> str:
    """The run file's stem part of the parameters: the solver, and each variant parameter."""
    extra = "".join(f"_{k}-{v}" for k, v in params.items() if k != "solver")
    return f"{params['solver']}{extra}"


def run_vortex(label: str, params: dict, resolution: str, outdir: Path, t_end: float = T_END,
               threads=None, log=None) -> tuple[dict, np.ndarray, np.ndarray]:
    """One run of the vortex; returns (its table row, times [s], E / E0 per step). A solver
    that refuses the scene gives a row with status 'refused' and its reason."""
    from lpsph.inputs.config import resolve
    from lpsph.inputs.scenes import SCENES
    from lpsph.run.simulate import Outputs, simulate

    cfg = resolve(SCENE, {**params, "resolution": resolution, "t_end": t_end})
    sp = cfg.scene_params
    scene = SCENES[SCENE].make(resolution, **sp)
    nu = scene.attrs["kinematic_viscosity"]
    row = {"method": label, "solver": params["solver"], "dx": scene.dx, "n": scene.n_fluid,
           "nu": cfg.params["mu"] / cfg.params["rho0"], "shifting": cfg.params["shifting"]}
    if log:
        log(f"validate: {SCENE} {params} resolution {resolution}")
    out = Path(outdir) / f"taylor_green_{_run_name(params)}_r{resolution}.nc"
    try:
        r = simulate(cfg, Outputs(out, overwrite=True), threads=threads, log=log)
    except LpsphError as e:
        row.update(status="refused", reason=str(e))
        return row, np.zeros(0), np.zeros(0)
    mass = cfg.params["rho0"] * scene.dx ** scene.dim
    e0 = 0.5 * mass * float((scene.v_fluid**2).sum())
    ds = r.dataset
    t, ke = ds.time.values, ds["kinetic_energy"].values
    m = measure(t, ke, e0, np.asarray(r.state.x), np.asarray(r.state.v), sp["speed"],
                scene.attrs["box_length"], nu)
    row.update(status=r.status, reason=r.reason or "", steps=r.steps, **m, error_pct=m["E_error_pct"],
               iterations_mean=float(np.mean(ds["iterations"].values)) if t.size else 0.0,
               density_error_abs_max_pct=100.0 * float(ds["density_error_abs_max"].values.max())
               if t.size else 0.0, wall_s=r.wall_seconds)
    row["goal_met"] = (str(r.status == "complete" and abs(m["E_error_pct"]) <= GOAL_PCT)
                       if params["solver"] in GOAL_SOLVERS else "")
    # the goal reads the end alone: whether the run followed the exact decay on its way
    row["followed_exact"] = bool(r.status == "complete" and m["E_rms_error_pct"] <= GOAL_PCT)
    return row, np.asarray(t), np.asarray(ke) / e0


def _figure(curves, nu: float, length: float, t_end: float, path: Path,
            title: str) -> list[Path]:
    """E / E0 against t of every run, over the exact exp(-16 pi^2 nu t / L^2)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    tt = np.linspace(0.0, t_end, 200)
    ax.plot(tt, [taylor_green_energy_ratio(s, length, nu) for s in tt], "k-", lw=1.6,
            label="exact")
    for k, (label, solver, t, ratio) in enumerate(curves):
        st = registry.style(solver)
        ax.plot(np.concatenate([[0.0], t]), np.concatenate([[1.0], ratio]), color=st["color"],
                linestyle=["-", "--", "-.", ":"][k % 4], label=label)
    finish_axes(ax, "t [s]", "E(t) / E(0)", title, legend=8)
    return save_figure(fig, path)


def taylor_green_part(vdir: Path, resolutions, threads=None, log=None, md=None,
                      t_end: float = T_END) -> list[Path]:
    """Every solver at each resolution factor to t_end [s]: the tables, the series and the
    figure of the finest resolution; returns the paths written. md: the table formatter."""
    import pandas as pd

    rdir = Path(vdir) / "runs"
    rdir.mkdir(parents=True, exist_ok=True)
    rows, series, last = [], [], []
    for res in resolutions:
        last = []
        for base_label, base in tg_solvers():
            runs = [(base_label, base)] + [(base_label + suffix, {**base, **extra})
                                           for suffix, extra in VARIANTS]
            for label, params in runs:
                row, t, ratio = run_vortex(label, params, res, rdir, t_end, threads, log)
                rows.append(row)
                if row["status"] == "refused":  # (the variants would be refused too)
                    break
                if t.size:
                    last.append((label, params["solver"], t, ratio))
                    series.append(pd.DataFrame({"method": label, "resolution": res, "t": t,
                                                "E_ratio": ratio}))
    df = pd.DataFrame(rows)
    csv = Path(vdir) / "taylor_green.csv"
    df.to_csv(csv, index=False)
    scsv = Path(vdir) / "taylor_green_series.csv"
    (pd.concat(series) if series else pd.DataFrame()).to_csv(scsv, index=False)
    nu = float(df["nu"].iloc[0]) if len(df) else 0.01
    text = (f"Taylor-Green vortex, Re = 100 (nu = {nu:g} m^2/s), periodic unit square, to "
            f"t = {t_end:g} s: E_ratio = E(t)/E(0) from the kinetic-energy series against the "
            f"exact exp(-16 pi^2 nu t) (E_ratio_exact = "
            f"{taylor_green_energy_ratio(t_end, 1.0, nu):.4f}), E_error_pct its error; "
            "decay_rate: k of E/E0 = exp(-k t) fitted to log(E/E0) over every step, against "
            "16 pi^2 nu; E_ratio_max: the largest E/E0 of the run; E_rms_error_pct: the RMS of "
            "E/E_exact - 1 over the steps (an energy that rose and fell can end near the exact "
            "value); l1_velocity_error: sum |v - v_exact| / sum |v_exact| at the end. "
            f"Goal: |E_error_pct| <= {GOAL_PCT:g} for {' and '.join(GOAL_SOLVERS)} "
            f"(goal_met); followed_exact: complete with E_rms_error_pct <= {GOAL_PCT:g} (the "
            "goal reads the end alone). Each solver runs at its defaults and again with "
            "particle shifting (shifting = lind, the rows '+ shifting').\n\n")
    cols = [c for c in ("method", "shifting", "dx", "n", "status", "steps", "E_ratio", "E_ratio_exact",
                        "E_error_pct", "E_ratio_max", "E_rms_error_pct", "decay_rate",
                        "decay_rate_exact", "decay_rate_error_pct",
                        "l1_velocity_error", "iterations_mean", "density_error_abs_max_pct",
                        "goal_met", "followed_exact", "reason") if c in df.columns]
    show = df[cols]
    text += md(show) if md is not None else show.to_string(index=False) + "\n"
    mdp = Path(vdir) / "taylor_green.md"
    mdp.write_text(text)
    dx = float(df["dx"].iloc[-1]) if len(df) else math.nan
    return [csv, scsv, mdp] + _figure(last, nu, 1.0, t_end, Path(vdir) / "taylor_green",
                                      f"Taylor-Green vortex, Re = 100, dx = {dx:g} m")
