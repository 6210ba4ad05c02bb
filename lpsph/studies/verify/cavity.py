"""The lid-driven cavity against Ghia, Ghia & Shin (1982): `lpsph validate --part cavity`.

Scene ``cavity_2d`` (``lpsph.inputs.cavity_scene``): the unit square of fluid in a closed
box of no-slip walls, the lid y = L moving at U = 1 m/s in +x, no gravity, Re = U L / nu =
100 (the run's mu = rho0 U L / Re), signed pressure, c_s = 10 U, fluid at rest at t = 0. It
runs to t = T_END (in L / U) and is read at the end, when the flow is steady (how steady:
below).

Measured (``centre_lines``, ``rms_against_ghia``), at the end of the run: u along the
vertical centre line x = L / 2 and v along the horizontal centre line y = L / 2, by the
Shepard-normalised SPH interpolation of the probes (``lpsph.run.probes.shepard_pressure``
applied to a velocity component: sum_j V_j v_j W / sum_j V_j W over the fluid particles
within 2h, V_j = m / rho_j) at Ghia et al.'s points (Tables I and II,
lpsph/data/ghia_1982_cavity_re100_re1000.csv) inside the cavity; their points on the walls
(s = 0 and s = 1), where the value is the boundary condition itself and the fluid fills
half a support, are left out. The RMS of u / U - u_Ghia over the vertical line and of
v / U - v_Ghia over the horizontal line, each in % of U; ``error_pct`` (the goal's number,
at most 5 %) is the larger of the two. Steadiness: the change of the kinetic energy over
the last STEADY_WINDOW s, |E(t_end) - E(t_end - 1 s)| / E(t_end) in %.

Every registered solver runs at its defaults with the scene's run defaults except LPSPH and
i-LPSPH (the solvers with a local radius lmax): their Dirichlet p = 0 on the local sphere
is a free-surface condition, which a closed box does not have, so a row says so and they
are not run. No parameter is tuned to the case. Outputs in ``<results>/validation/``:
``cavity.csv``/``.md``, ``cavity_profiles.csv`` (the interpolated profiles at Ghia's points)
and ``cavity.png``/``.pdf`` (both centre lines against Ghia's points).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from lpsph import LpsphError
from lpsph.inputs import registry
from lpsph.pipeline.plotting import finish_axes, pyplot, save_figure

SCENE = "cavity_2d"
DATA = Path(__file__).resolve().parents[2] / "data" / "ghia_1982_cavity_re100_re1000.csv"
T_END = 20.0  # [s] = 20 L / U (measured: the kinetic energy still drifts at 10)
T_QUICK = 2.0  # [s] the quick variant's end (not steady: a smoke run)
STEADY_WINDOW = 1.0  # [s] the kinetic energy's change over this much before the end
GOAL_PCT = 5.0  # [%] the goal's bound on the larger RMS, of U
NOT_RUN = ("its Dirichlet p = 0 on the local sphere is a free-surface condition; the closed "
           "cavity has no free surface")


def load_ghia(reynolds: float, path: Path = DATA) -> dict:
    """Ghia et al.'s centre-line values at ``reynolds`` (100 or 1000): {"u_vertical": (s,
    u / U), "v_horizontal": (s, v / U)}, s = y / L or x / L ascending; LpsphError for a
    Reynolds number the tables do not have."""
    rows: dict = {}
    for line in Path(path).read_text().splitlines():
        line = line.strip()
        if not line or line.startswith("#") or line.startswith("line"):
            continue
        name, re_, s, val = line.split(",")
        if abs(float(re_) - reynolds) <= 1e-9 * reynolds:
            rows.setdefault(name, []).append((float(s), float(val)))
    if not rows:
        raise LpsphError(f"Ghia et al. (1982) tabulate Re = 100 and 1000, not {reynolds:g}")
    return {k: tuple(np.array(c) for c in zip(*sorted(v), strict=True)) for k, v in rows.items()}


def interior(s: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The points strictly inside the cavity (0 < s < 1): the wall points are the boundary
    condition, not a result."""
    m = (s > 0.0) & (s < 1.0)
    return s[m], values[m]


def interpolate_velocity(x: np.ndarray, v: np.ndarray, rho: np.ndarray, fluid,
                         points: np.ndarray, component: int) -> np.ndarray:
    """The Shepard-normalised SPH interpolation of velocity component ``component`` [m/s]
    at ``points`` (k, 2 or 3) [m] from the fluid particles' x (n, 3) [m], v (n, 3) [m/s],
    rho (n,) [kg/m^3] (``probes.shepard_pressure``, NaN without a particle within 2h)."""
    from lpsph.run.probes import shepard_pressure

    pts = np.zeros((len(points), 3))
    pts[:, : np.shape(points)[1]] = points
    out = np.empty(len(points))
    shepard_pressure(np.ascontiguousarray(x), np.ascontiguousarray(rho),
                     np.ascontiguousarray(v[:, component]), fluid.mass, pts, fluid.inv_h,
                     fluid.sig, fluid.support, out)
    return out


def centre_lines(x, v, rho, fluid, ghia: dict, length: float, speed: float) -> dict:
    """u / U at Ghia's interior points of the vertical centre line x = L / 2 and v / U at
    those of the horizontal one y = L / 2: {"u_vertical": (s, sim, ghia), "v_horizontal":
    (s, sim, ghia)}."""
    out = {}
    for name, comp in (("u_vertical", 0), ("v_horizontal", 1)):
        s, ref = interior(*ghia[name])
        pts = (np.stack([np.full_like(s, 0.5), s], 1) if comp == 0
               else np.stack([s, np.full_like(s, 0.5)], 1)) * length
        out[name] = (s, interpolate_velocity(x, v, rho, fluid, pts, comp) / speed, ref)
    return out


def rms_against_ghia(lines: dict) -> dict:
    """The RMS of sim - Ghia per line, in % of U (NaN where a point has no value), and
    error_pct, the larger of the two."""
    r = {}
    for name, (_, sim, ref) in lines.items():
        r[f"rms_{name}_pct"] = float(100.0 * np.sqrt(np.mean((sim - ref) ** 2)))
    r["error_pct"] = max(r.values()) if all(map(math.isfinite, r.values())) else math.nan
    return r


def energy_change_pct(t: np.ndarray, ke: np.ndarray, window: float = STEADY_WINDOW) -> float:
    """|E(t_end) - E(t_end - window)| / E(t_end) [%] from the kinetic-energy series (E at
    t_end - window interpolated); NaN when the run is shorter than the window."""
    t = np.asarray(t, dtype=np.float64)
    ke = np.asarray(ke, dtype=np.float64)
    if t.size < 2 or t[-1] - window < t[0] or not ke[-1] > 0:
        return math.nan
    before = float(np.interp(t[-1] - window, t, ke))
    return float(100.0 * abs(ke[-1] - before) / ke[-1])


def cavity_solvers() -> tuple:
    """(label, run parameters, reason not run or "") of every registered solver: the solvers
    with a local radius (LPSPH, i-LPSPH) are not run (module docstring)."""
    return tuple((rec.label, {"solver": n}, NOT_RUN if rec.takes_lmax else "")
                 for n, rec in registry.solvers().items())


def run_cavity(label: str, params: dict, resolution: str, outdir: Path, t_end: float = T_END,
               threads=None, log=None, not_run: str = "") -> tuple[dict, dict]:
    """One run of the cavity; returns (its table row, its centre lines, {} when not run)."""
    from lpsph.inputs.config import resolve
    from lpsph.inputs.scenes import SCENES
    from lpsph.run.simulate import Outputs, simulate

    cfg = resolve(SCENE, {**params, "resolution": resolution, "t_end": t_end})
    sp = cfg.scene_params
    scene = SCENES[SCENE].make(resolution, **sp)
    row = {"method": label, "solver": params["solver"], "dx": scene.dx, "n": scene.n_fluid,
           "reynolds": sp["reynolds"]}
    if not_run:
        row.update(status="refused", reason=not_run)
        return row, {}
    ghia = load_ghia(sp["reynolds"])
    if log:
        log(f"validate: {SCENE} {params} resolution {resolution}")
    out = Path(outdir) / f"cavity_{params['solver']}_r{resolution}.nc"
    try:
        r = simulate(cfg, Outputs(out, overwrite=True), threads=threads, log=log)
    except LpsphError as e:
        row.update(status="refused", reason=str(e))
        return row, {}
    st = r.state
    lines = centre_lines(np.asarray(st.x), np.asarray(st.v), np.asarray(st.rho), st.fluid, ghia,
                         scene.attrs["cavity_length"], sp["lid_velocity"])
    ds = r.dataset
    t, ke = ds.time.values, ds["kinetic_energy"].values
    row.update(status=r.status, reason=r.reason or "", steps=r.steps,
               t=float(t[-1]) if t.size else 0.0, **rms_against_ghia(lines),
               ke_change_pct=energy_change_pct(t, ke),
               iterations_mean=float(np.mean(ds["iterations"].values)) if t.size else 0.0,
               density_error_abs_max_pct=100.0 * float(ds["density_error_abs_max"].values.max())
               if t.size else 0.0, wall_s=r.wall_seconds)
    row["goal_met"] = str(r.status == "complete" and abs(row["error_pct"]) <= GOAL_PCT)
    return row, lines


def _figure(runs, ghia: dict, path: Path, title: str) -> list[Path]:
    """u / U along the vertical centre line and v / U along the horizontal one, each solver's
    interpolation against Ghia's points (a run that ended early with its time)."""
    plt = pyplot()
    fig, (au, av) = plt.subplots(1, 2, figsize=(10, 4.2))
    su, u = ghia["u_vertical"]
    sv, v = ghia["v_horizontal"]
    au.plot(u, su, "ko", mfc="none", label="Ghia et al. 1982")
    av.plot(sv, v, "ko", mfc="none", label="Ghia et al. 1982")
    t_end = max((t for *_, t in runs), default=0.0)
    for k, (label, solver, lines, t) in enumerate(runs):
        st = registry.style(solver)
        ls = ["-", "--", "-.", ":"][k % 4]
        if t < 0.95 * t_end:  # a run that ended early (diverged) says when
            label = f"{label} (t = {t:.3g} s)"
        s, sim, _ = lines["u_vertical"]
        au.plot(sim, s, color=st["color"], linestyle=ls, marker=".", label=label)
        s, sim, _ = lines["v_horizontal"]
        av.plot(s, sim, color=st["color"], linestyle=ls, marker=".", label=label)
    finish_axes(au, "u / U at x = L/2", "y / L", "vertical centre line", legend=7)
    finish_axes(av, "x / L", "v / U at y = L/2", "horizontal centre line", legend=None)
    fig.suptitle(title, fontsize=10)
    return save_figure(fig, path)


def cavity_part(vdir: Path, resolutions, threads=None, log=None, md=None,
                t_end: float | None = None, quick: bool = False) -> list[Path]:
    """Every solver at each resolution factor to t_end [s] (None: T_END, quick: T_QUICK): the
    table, the profiles and the figure of the finest resolution; returns the paths written.
    md: the table formatter."""
    import pandas as pd

    t_end = (T_QUICK if quick else T_END) if t_end is None else t_end
    rdir = Path(vdir) / "runs"
    rdir.mkdir(parents=True, exist_ok=True)
    rows, prof_rows, last = [], [], []
    for res in resolutions:
        last = []
        for label, params, not_run in cavity_solvers():
            row, lines = run_cavity(label, params, res, rdir, t_end, threads, log, not_run)
            rows.append(row)
            if lines:
                last.append((label, params["solver"], lines, row["t"]))
            for name, (s, sim, ref) in lines.items():
                prof_rows.append(pd.DataFrame({"method": label, "resolution": res,
                                               "line": name, "s": s, "value": sim,
                                               "ghia": ref}))
    df = pd.DataFrame(rows)
    csv = Path(vdir) / "cavity.csv"
    df.to_csv(csv, index=False)
    pcsv = Path(vdir) / "cavity_profiles.csv"
    (pd.concat(prof_rows) if prof_rows else pd.DataFrame()).to_csv(pcsv, index=False)
    re_ = float(df["reynolds"].iloc[0]) if len(df) else 100.0
    text = (f"Lid-driven cavity, Re = {re_:g}, to t = {t_end:g} s (L / U = 1 s), against Ghia "
            "et al. (1982), Tables I and II, at their points inside the cavity: u/U along the "
            "vertical centre line and v/U along the horizontal one by Shepard-normalised SPH "
            "interpolation at the end of the run; rms_u_vertical_pct, rms_v_horizontal_pct: "
            "the RMS deviation from Ghia's values, in % of U; error_pct: the larger of the "
            f"two (goal: <= {GOAL_PCT:g} %, goal_met); ke_change_pct: |E(t) - E(t - "
            f"{STEADY_WINDOW:g} s)| / E(t) at the end (steadiness). LPSPH and i-LPSPH are not "
            f"run: {NOT_RUN}.\n\n")
    cols = [c for c in ("method", "dx", "n", "status", "steps", "t", "rms_u_vertical_pct",
                        "rms_v_horizontal_pct", "error_pct", "ke_change_pct",
                        "iterations_mean", "density_error_abs_max_pct", "wall_s", "goal_met",
                        "reason") if c in df.columns]
    show = df[cols]
    text += md(show) if md is not None else show.to_string(index=False) + "\n"
    mdp = Path(vdir) / "cavity.md"
    mdp.write_text(text)
    dx = float(df["dx"].iloc[-1]) if len(df) else math.nan
    return [csv, pcsv, mdp] + _figure(last, load_ghia(re_), Path(vdir) / "cavity",
                                      f"Lid-driven cavity, Re = {re_:g}, dx = {dx:g} m, "
                                      f"t = {t_end:g} s")
