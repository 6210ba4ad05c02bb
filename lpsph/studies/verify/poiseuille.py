"""Plane Poiseuille flow from rest (Morris, Fox & Zhu 1997): `lpsph validate --part poiseuille`.

Scene ``poiseuille_2d`` (``lpsph.inputs.poiseuille_scene``): no-slip plates at y = 0 and
y = L = 1e-3 m, periodic in x, rho0 = 1000 kg/m^3, nu = 1e-6 m^2/s (the run's mu = rho0 nu),
a body force F = 1e-4 m/s^2 along x, no gravity, signed pressure, fluid at rest at t = 0.
The exact v_x(y, t) is the series of ``poiseuille_scene.poiseuille_velocity``; its steady
maximum is v_max = F L^2 / (8 nu) = 1.25e-5 m/s, its time scale L^2 / nu = 1 s.

Measured (``profile``, ``l2_error_pct``), at the snapshot frames nearest after t = 0.01 s and
0.1 s (the times Morris et al. compare) and at the end (t = 1 s, where the slowest transient
mode is down to 32 / pi^3 exp(-pi^2) = 5e-5 of v_max: steady): the particles binned in y by
the lattice rows (bins of width dx across the gap), v_x the mean over a bin at the mean y of
its particles, and the L2 error

    e = sqrt(mean_bins (v_x - v_exact(y_bin, t))^2) / v_max   [%]

against the series at the frame's own time. ``error_pct`` is e at the end (the goal's
number: at most 2 %). Also reported: the largest binned v_x over v_max at the end, the
largest |v_y| (a flow along x has none), and how far the profile still moved over the last
STEADY_WINDOW s (the L2 change of the binned profile, % of v_max).

Every registered solver runs at its defaults with the scene's run defaults; LPSPH and
i-LPSPH refuse periodic scenes (a row says so). No parameter is tuned to the case. Outputs
in ``<results>/validation/``: ``poiseuille.csv``/``.md``, ``poiseuille_profiles.csv`` (the
binned profiles and the exact ones) and ``poiseuille.png``/``.pdf`` (profiles against the
exact ones at the three times).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from lpsph import LpsphError
from lpsph.inputs import registry
from lpsph.inputs.poiseuille_scene import poiseuille_velocity
from lpsph.pipeline.plotting import finish_axes, pyplot, save_figure

SCENE = "poiseuille_2d"
T_END = 1.0  # [s] steady state: exp(-pi^2 nu t / L^2) = 5e-5 of the slowest mode's start
TIMES = (0.01, 0.1)  # [s] the transient times compared before the end
SNAPSHOT_EVERY = 0.01  # [s] frames to read the transient times from
STEADY_WINDOW = 0.1  # [s] the profile's change over this much before the end
GOAL_PCT = 2.0  # [%] the goal's bound on the L2 error at the end, of v_max


def profile(x: np.ndarray, v: np.ndarray, dx: float, gap: float) -> tuple[np.ndarray, np.ndarray]:
    """(y, v_x) of the particles binned in y [m] by rows of width dx [m] across the gap [m]
    (bin k: k dx <= y < (k + 1) dx, the particles beyond the plates in the first or last):
    the mean y and the mean v_x [m/s] of each non-empty bin."""
    x = np.asarray(x, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    ok = np.isfinite(x[:, 1]) & np.isfinite(v[:, 0])
    nbins = max(1, int(round(gap / dx)))
    k = np.clip(np.floor(x[ok, 1] / dx).astype(np.int64), 0, nbins - 1)
    cnt = np.bincount(k, minlength=nbins)
    sy = np.bincount(k, weights=x[ok, 1], minlength=nbins)
    sv = np.bincount(k, weights=v[ok, 0], minlength=nbins)
    m = cnt > 0
    return sy[m] / cnt[m], sv[m] / cnt[m]


def l2_error_pct(y: np.ndarray, vx: np.ndarray, t: float, force: float, gap: float,
                 nu: float, v_max: float) -> float:
    """100 sqrt(mean (vx - v_exact(y, t))^2) / v_max [%] (y [m], vx [m/s], t [s]); NaN
    without a bin."""
    y = np.asarray(y, dtype=np.float64)
    if not y.size:
        return math.nan
    ex = poiseuille_velocity(y, t, force, gap, nu)
    return float(100.0 * np.sqrt(np.mean((np.asarray(vx) - ex) ** 2)) / v_max)


def p_solvers() -> tuple:
    """(label, run parameters) of every registered solver at its defaults."""
    return tuple((rec.label, {"solver": n}) for n, rec in registry.solvers().items())


def _frames(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(times [s], positions (frame, n, dim), velocities) of a run's snapshot file."""
    from lpsph.run.snapshots import open_snapshots, snapshot_path

    ds = open_snapshots(snapshot_path(path))
    try:
        return (ds["time"].values.astype(np.float64), ds["position"].values.astype(np.float64),
                ds["velocity"].values.astype(np.float64))
    finally:
        ds.close()


def run_channel(label: str, params: dict, resolution: str, outdir: Path, t_end: float = T_END,
                threads=None, log=None) -> tuple[dict, list]:
    """One run of the channel; returns (its table row, [(name, t, y, v_x) at each compared
    time: name 0.01s, 0.1s, end; t the frame's time [s]]).
    A solver that refuses the scene gives a row with status 'refused' and its reason."""
    from lpsph.inputs.config import resolve
    from lpsph.inputs.scenes import SCENES
    from lpsph.run.simulate import Outputs, simulate

    cfg = resolve(SCENE, {**params, "resolution": resolution, "t_end": t_end})
    sp = cfg.scene_params
    scene = SCENES[SCENE].make(resolution, **sp)
    a = scene.attrs
    gap, force, vmax = a["gap"], a["body_force"], a["v_max"]
    nu = cfg.params["mu"] / cfg.params["rho0"]
    row = {"method": label, "solver": params["solver"], "dx": scene.dx, "n": scene.n_fluid,
           "nu": nu, "v_max": vmax}
    if log:
        log(f"validate: {SCENE} {params} resolution {resolution}")
    out = Path(outdir) / f"poiseuille_{params['solver']}_r{resolution}.nc"
    try:
        r = simulate(cfg, Outputs(out, overwrite=True, snapshot_every=SNAPSHOT_EVERY),
                     threads=threads, log=log)
    except LpsphError as e:
        row.update(status="refused", reason=str(e))
        return row, []
    times, pos, vel = _frames(out)
    profiles = []
    for name, target in [*((f"{t:g}s", t) for t in TIMES if t < t_end), ("end", math.inf)]:
        k = int(np.searchsorted(times, target * (1 - 1e-9))) if math.isfinite(target) else -1
        if k >= times.size:
            continue
        y, vx = profile(pos[k], vel[k], scene.dx, gap)
        row[f"t_{name}"] = float(times[k])
        row[f"l2_pct_{name}"] = l2_error_pct(y, vx, float(times[k]), force, gap, nu, vmax)
        profiles.append((name, float(times[k]), y, vx))
    y, vx = profile(np.asarray(r.state.x), np.asarray(r.state.v), scene.dx, gap)
    before = int(np.searchsorted(times, times[-1] - STEADY_WINDOW * (1 + 1e-9)))
    yb, vb = profile(pos[before], vel[before], scene.dx, gap)
    moved = (float(100.0 * np.sqrt(np.mean((vx - vb) ** 2)) / vmax)
             if vb.size == vx.size and times[-1] - times[before] > 0 else math.nan)
    ds = r.dataset
    steps = ds.sizes["step"]
    row.update(status=r.status, reason=r.reason or "", steps=r.steps,
               error_pct=row.get("l2_pct_end", math.nan),
               vx_max_over_v_max=float(vx.max() / vmax) if vx.size else math.nan,
               vy_abs_max_over_v_max=float(np.abs(np.asarray(r.state.v)[:, 1]).max() / vmax)
               if r.state.n else math.nan,
               profile_change_pct=moved,
               iterations_mean=float(np.mean(ds["iterations"].values)) if steps else 0.0,
               density_error_abs_max_pct=100.0 * float(ds["density_error_abs_max"].values.max())
               if steps else 0.0, wall_s=r.wall_seconds)
    row["goal_met"] = str(r.status == "complete" and abs(row["error_pct"]) <= GOAL_PCT)
    return row, profiles


def _figure(runs, force: float, gap: float, nu: float, vmax: float, path: Path,
            title: str) -> list[Path]:
    """v_x / v_max against y / L, one panel per compared time (the first run's frame time):
    the exact series and each solver's binned profile (a run's end before the panel's time,
    a diverged one, with its own time in the legend)."""
    plt = pyplot()
    names = [name for name, *_ in runs[0][2]] if runs else []
    ncol = max(1, len(names))
    fig, axes = plt.subplots(1, ncol, figsize=(4.0 * ncol, 3.8), sharey=True, squeeze=False)
    yy = np.linspace(0.0, gap, 101)
    for i, ax in enumerate(axes[0]):
        if not names:
            break
        ti = runs[0][2][i][1]
        ax.plot(poiseuille_velocity(yy, ti, force, gap, nu) / vmax, yy / gap, "k-", lw=1.4,
                label="exact")
        for k, (label, solver, profs) in enumerate(runs):
            for name, t, y, vx in profs:
                if name == names[i]:  # a run that ended early says when
                    off = abs(t - ti) > 0.05 * ti
                    ax.plot(vx / vmax, y / gap, linestyle="none", marker="osd^v<>"[k % 7],
                            mfc="none", color=registry.style(solver)["color"], ms=4,
                            label=f"{label} (t = {t:.3g} s)" if off else label)
        finish_axes(ax, "v_x / v_max", "y / L" if i == 0 else "", f"t = {ti:.3g} s",
                    legend=7 if i == ncol - 1 else None)
    fig.suptitle(title, fontsize=10)
    return save_figure(fig, path)


def poiseuille_part(vdir: Path, resolutions, threads=None, log=None, md=None,
                    t_end: float = T_END) -> list[Path]:
    """Every solver at each resolution factor to t_end [s]: the table, the profiles and the
    figure of the finest resolution; returns the paths written. md: the table formatter."""
    import pandas as pd

    from lpsph.inputs.scenes import SCENES

    rdir = Path(vdir) / "runs"
    rdir.mkdir(parents=True, exist_ok=True)
    rows, prof_rows, last = [], [], []
    sc = SCENES[SCENE].make(resolutions[-1] if resolutions else "1")
    a = sc.attrs
    for res in resolutions:
        last = []
        for label, params in p_solvers():
            row, profs = run_channel(label, params, res, rdir, t_end, threads, log)
            rows.append(row)
            if profs:
                last.append((label, params["solver"], profs))
            for name, t, y, vx in profs:
                prof_rows.append(pd.DataFrame({
                    "method": label, "resolution": res, "time": name, "t": t, "y": y, "v_x": vx,
                    "v_x_exact": poiseuille_velocity(y, t, a["body_force"], a["gap"], row["nu"])}))
    df = pd.DataFrame(rows)
    csv = Path(vdir) / "poiseuille.csv"
    df.to_csv(csv, index=False)
    pcsv = Path(vdir) / "poiseuille_profiles.csv"
    (pd.concat(prof_rows) if prof_rows else pd.DataFrame()).to_csv(pcsv, index=False)
    nu = a["kinematic_viscosity"]
    text = (f"Plane Poiseuille flow from rest (Morris et al. 1997): gap L = {a['gap']:g} m, "
            f"nu = {nu:g} m^2/s, body force F = {a['body_force']:g} m/s^2, v_max = F L^2 / "
            f"(8 nu) = {a['v_max']:.4g} m/s, to t = {t_end:g} s. l2_pct_<t>: the L2 error of "
            "v_x(y), the particles binned in y by lattice rows, against the exact series at "
            "the snapshot t_<t> (the first frame at or after 0.01 s and 0.1 s, and the end), "
            f"in % of v_max; error_pct = l2_pct_end (goal: <= {GOAL_PCT:g} %, goal_met); "
            "vx_max_over_v_max: the largest binned v_x at the end; vy_abs_max_over_v_max: the "
            "largest |v_y| at the end; profile_change_pct: the L2 change of the binned profile "
            f"over the last {STEADY_WINDOW:g} s (steadiness), % of v_max.\n\n")
    cols = [c for c in ("method", "dx", "n", "status", "steps", "t_0.01s", "l2_pct_0.01s",
                        "t_0.1s", "l2_pct_0.1s", "t_end", "l2_pct_end", "error_pct",
                        "vx_max_over_v_max", "vy_abs_max_over_v_max", "profile_change_pct",
                        "iterations_mean", "density_error_abs_max_pct", "wall_s", "goal_met",
                        "reason") if c in df.columns]
    show = df[cols]
    text += md(show) if md is not None else show.to_string(index=False) + "\n"
    mdp = Path(vdir) / "poiseuille.md"
    mdp.write_text(text)
    return [csv, pcsv, mdp] + _figure(last, a["body_force"], a["gap"], nu, a["v_max"],
                                      Path(vdir) / "poiseuille",
                                      f"Poiseuille flow, dx = {sc.dx:g} m")
