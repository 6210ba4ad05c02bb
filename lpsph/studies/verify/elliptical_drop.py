"""The elliptical drop (Monaghan 1994, J. Comput. Phys. 110, 399): `lpsph validate --part
elliptical_drop`.

Scene ``elliptical_drop_2d`` (``lpsph.inputs.scenes``): a circle R0 = 1 m, no walls, no
gravity, u = -A0 x, v = A0 y with A0 = 100 1/s, p = 0 at the start. The exact inviscid,
incompressible solution keeps the velocity linear and the drop an ellipse of semi-axes a(t)
(x) and b(t) = R0^2 / a(t) (y):

    da/dt = -A a,   dA/dt = A^2 (a^4 - R0^4) / (a^4 + R0^4),   a(0) = R0, A(0) = A0,

with the centre pressure p0 = rho0 A^2 a^2 b^2 / (a^2 + b^2) (``exact``, integrated by
scipy's solve_ivp to rtol 1e-12). At t = 0.0076 s, b = 1.944517 m.

Measured (``measure``): the semi-axes from the second moments of the particle positions
about their mean, relative to the same measure at t = 0, so that the lattice's own bias
cancels: for a uniform ellipse the variance along an axis is (semi-axis)^2 / 4, hence
b = R0 sqrt(var_y(t) / var_y(0)), a = R0 sqrt(var_x(t) / var_x(0)). Also the particles
more than 2 dx outside the exact ellipse (along the ray from the centre). The centre
pressure p0 is given by ``exact`` but not compared: the solvers' stored pressures are not
alike (LPSPH's is the sum of its corrections).

Every registered solver runs the case at its defaults (the Dirichlet p = 0 at l_i of LPSPH
and i-LPSPH is a free-surface condition, so they run it too); no parameter is tuned to it.
Outputs in ``<results>/validation/``: ``elliptical_drop.csv``/``.md`` (solver, dx, b,
exact, error %, wall time, ...; ``error_pct`` = ``b_error_pct`` and ``wall_s`` for
``lpsph.studies.verify.convergence``) and ``elliptical_drop.png``/``.pdf`` (the particles over the exact
ellipse, one panel per solver).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from lpsph.inputs import registry
from lpsph.pipeline.plotting import pyplot, save_figure

SCENE = "elliptical_drop_2d"
T_END = 0.0076  # [s] Monaghan's and PySPH's comparison time
B_EXACT = 1.944517  # [m] b(0.0076 s) at R0 = 1 m, A0 = 100 1/s (tests check exact() gives it)


def exact(t: float, radius: float = 1.0, strain_rate: float = 100.0,
          rho0: float = 1000.0) -> dict:
    """The exact semi-axes a, b [m], strain rate A [1/s] and centre pressure p0 [Pa] at time
    t [s] (module docstring)."""
    from scipy.integrate import solve_ivp

    r4 = radius**4

    def rhs(_, y):
        a, A = y
        return [-A * a, A * A * (a**4 - r4) / (a**4 + r4)]

    if t > 0:
        sol = solve_ivp(rhs, (0.0, t), [radius, strain_rate], method="DOP853", rtol=1e-12,
                        atol=1e-14)
        a, A = sol.y[0, -1], sol.y[1, -1]
    else:
        a, A = radius, strain_rate
    b = radius**2 / a
    return {"a": a, "b": b, "A": A, "p0": rho0 * A * A * a * a * b * b / (a * a + b * b)}


def second_moment_axes(x: np.ndarray) -> tuple[float, float]:
    """sqrt(4 var) along x and y [m] of positions (n, >= 2) about their mean: the semi-axes
    of a uniformly filled ellipse aligned with the axes."""
    d = x[:, :2] - x[:, :2].mean(axis=0)
    return tuple(float(math.sqrt(4.0 * (d[:, k] ** 2).mean())) for k in (0, 1))


def outside_count(x: np.ndarray, a: float, b: float, dist: float) -> int:
    """Particles farther than ``dist`` [m] outside the ellipse of semi-axes a, b (centred at
    the origin), measured along the ray from the centre."""
    r = np.hypot(x[:, 0], x[:, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        re = 1.0 / np.sqrt((x[:, 0] / (r * a)) ** 2 + (x[:, 1] / (r * b)) ** 2)
    return int(np.count_nonzero(np.where(r > 0, r - re, -1.0) > dist))


def measure(x0: np.ndarray, x: np.ndarray, dx: float, radius: float, t: float,
            strain_rate: float = 100.0) -> dict:
    """The measured semi-axes of positions x against x0 (t = 0), the exact ones, the error of
    b in % and the particles > 2 dx outside the exact ellipse."""
    ex = exact(t, radius, strain_rate)
    a0, b0 = second_moment_axes(x0)
    a1, b1 = second_moment_axes(x)
    a_m = radius * a1 / a0
    b_m = radius * b1 / b0
    return {"a": a_m, "a_exact": ex["a"], "b": b_m, "b_exact": ex["b"],
            "b_error_pct": 100.0 * (b_m / ex["b"] - 1.0),
            "outside_2dx": outside_count(x, ex["a"], ex["b"], 2.0 * dx)}


def drop_solvers() -> tuple:
    """(label, run parameters) of every registered solver at its defaults."""
    return tuple((rec.label, {"solver": n}) for n, rec in registry.solvers().items())


def run_drop(label: str, params: dict, resolution: str, outdir: Path, t_end: float = T_END,
             threads=None, log=None, warm: bool = False) -> tuple[dict, np.ndarray]:
    """One run of the drop; returns (its table row, the final positions (n, 2)). warm: compile
    or load the kernels before the run (``simulate``'s ``warm``), so that ``wall_s`` leaves
    them out (``warmup_s``: that time)."""
    from lpsph.inputs.config import resolve
    from lpsph.inputs.scenes import SCENES
    from lpsph.run.simulate import Outputs, simulate

    cfg = resolve(SCENE, {**params, "resolution": resolution, "t_end": t_end})
    scene = SCENES[SCENE].make(resolution, **cfg.scene_params)
    if log:
        log(f"validate: {SCENE} {params} resolution {resolution}")
    out = Path(outdir) / f"elliptical_drop_{params['solver']}_r{resolution}.nc"
    r = simulate(cfg, Outputs(out, overwrite=True), threads=threads, log=log, warm=warm)
    x = np.asarray(r.state.x)[:, :2]
    m = measure(scene.x_fluid, x, scene.dx, cfg.scene_params["radius"], r.t,
                cfg.scene_params["strain_rate"])
    row = {"method": label, "solver": params["solver"], "dx": scene.dx, "h": scene.h,
           "n": scene.n_fluid,
           "status": r.status, "reason": r.reason or "", "t": r.t, "steps": r.steps, **m,
           "error_pct": m["b_error_pct"],
           "wall_s": float(r.dataset.attrs.get("wall_seconds", math.nan)),
           "warmup_s": float(r.dataset.attrs.get("warmup_seconds", math.nan)),
           "iterations_mean": float(np.mean(r.dataset["iterations"].values)),
           "density_error_max_pct": 100.0 * float(r.dataset["density_error_max"].values.max())}
    return row, x


def _figure(results, path: Path, title: str) -> list[Path]:
    """The particles of each run over the exact ellipse at the end, one panel per solver."""
    plt = pyplot()
    k = len(results)
    cols = min(k, 4)
    rows = (k + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(2.6 * cols, 4.4 * rows), squeeze=False)
    th = np.linspace(0.0, 2.0 * math.pi, 400)
    for ax, (row, x) in zip(axes.flat, results, strict=False):
        st = registry.style(row["solver"])
        ax.plot(x[:, 0], x[:, 1], ".", ms=0.6, color=st["color"])
        ax.plot(row["a_exact"] * np.cos(th), row["b_exact"] * np.sin(th), "k-", lw=0.8)
        ax.set_aspect("equal")
        ax.set_title(f"{row['method']}: b {row['b_error_pct']:+.2f} %", fontsize=8)
        ax.set_xlim(-1.2, 1.2)
        ax.set_ylim(-2.5, 2.5)
        ax.tick_params(labelsize=6)
    for ax in list(axes.flat)[k:]:
        ax.axis("off")
    fig.suptitle(title, fontsize=9)
    return save_figure(fig, path)


def elliptical_drop_part(vdir: Path, resolutions, threads=None, log=None, md=None) -> list[Path]:
    """Every solver at each resolution factor: ``elliptical_drop.csv``/``.md`` and the figure
    of the finest resolution; returns the paths written. md: the table formatter."""
    import pandas as pd

    rdir = Path(vdir) / "runs"
    rdir.mkdir(parents=True, exist_ok=True)
    rows, last = [], []
    for res in resolutions:
        last = []
        for label, params in drop_solvers():
            row, x = run_drop(label, params, res, rdir, threads=threads, log=log)
            rows.append(row)
            last.append((row, x))
    df = pd.DataFrame(rows)
    csv = Path(vdir) / "elliptical_drop.csv"
    df.to_csv(csv, index=False)
    text = (f"Elliptical drop (Monaghan 1994), R0 = 1 m, A0 = 100 1/s, t = {T_END} s: the "
            "semi-major axis b from the particles' second moments relative to t = 0 against "
            f"the exact b = {B_EXACT} m; outside_2dx: particles more than 2 dx outside the "
            "exact ellipse; iterations_mean: pressure iterations per step; "
            "density_error_max_pct: the largest per-step max compression error.\n\n")
    show = df[["method", "dx", "n", "status", "steps", "wall_s", "b", "b_exact", "b_error_pct",
               "outside_2dx", "iterations_mean",
               "density_error_max_pct", "reason"]]
    text += md(show) if md is not None else show.to_string(index=False) + "\n"
    mdp = Path(vdir) / "elliptical_drop.md"
    mdp.write_text(text)
    dx = last[0][0]["dx"] if last else math.nan
    return [csv, mdp] + _figure(last, Path(vdir) / "elliptical_drop",
                                f"Elliptical drop at t = {T_END} s, dx = {dx:g} m, "
                                "over the exact ellipse")
