"""Observed order of convergence and work–precision from the verification parts' tables.

Every exact-solution part of `lpsph validate` (the elliptical drop, and the cases that
follow its table format) writes one row per run with at least ``method`` (the solver's
label), ``solver``, ``dx`` [m], ``status``, ``wall_s`` [s] (the run's wall time, compilation
excluded) and ``error_pct`` [%] (the case's true error against its exact solution, signed
where the case defines a sign). This module reads those rows; it runs nothing.

Observed order (``observed_order``): the least-squares slope p of

    log |e(dx)| = log C + p log dx

over the completed runs of one solver with finite, non-zero error, and its coefficient of
determination R^2. With three or more resolutions p is an observed order of convergence
(SPH with these kernels is expected between 1 and 2 for a smooth flow); with two it is the
slope between them, reported with ``points`` = 2. A negative p means that the error grows
as dx shrinks.

Work–precision (``work_precision``): wall time against |error| per solver and case, the
runs of one solver joined in dx order, so a user sees what a given error costs each solver.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from lpsph.inputs import registry
from lpsph.pipeline.plotting import pyplot, save_figure

COLUMNS = ("method", "solver", "dx", "status", "wall_s", "error_pct")


def observed_order(dx, err) -> dict:
    """Least-squares slope of log|err| against log dx: {order, r2, points}; order NaN with
    fewer than two usable points (dx > 0, err finite and non-zero)."""
    dx = np.asarray(dx, float)
    e = np.abs(np.asarray(err, float))
    ok = np.isfinite(dx) & np.isfinite(e) & (dx > 0) & (e > 0)
    n = int(ok.sum())
    if n < 2 or np.unique(dx[ok]).size < 2:
        return {"order": math.nan, "r2": math.nan, "points": n}
    lx, ly = np.log(dx[ok]), np.log(e[ok])
    p, c = np.polyfit(lx, ly, 1)
    res = ly - (p * lx + c)
    tot = ly - ly.mean()
    r2 = 1.0 - float(res @ res) / float(tot @ tot) if float(tot @ tot) > 0 else 1.0
    return {"order": float(p), "r2": r2, "points": n}


def _usable(df):
    return df[df["status"] == "complete"] if "status" in df else df


def convergence_table(df, case: str):
    """One row per solver: the case, its resolutions, the errors at the coarsest and the
    finest dx [%], and the observed order over its completed runs."""
    import pandas as pd

    rows = []
    for (method, solver), g in df.groupby(["method", "solver"], sort=False):
        g = g.sort_values("dx", ascending=False)
        u = _usable(g)
        fit = observed_order(u["dx"], u["error_pct"])
        rows.append({"case": case, "method": method, "solver": solver, "runs": len(g),
                     # runs that did not complete; a solver that refuses the case is not one
                     "diverged": int((~g["status"].isin(["complete", "refused"])).sum())
                     if "status" in g else 0,
                     "dx_coarse": float(g["dx"].iloc[0]), "dx_fine": float(g["dx"].iloc[-1]),
                     "error_coarse_pct": float(g["error_pct"].iloc[0]),
                     "error_fine_pct": float(g["error_pct"].iloc[-1]), **fit})
    return pd.DataFrame(rows)


def convergence_figure(df, table, path: Path, title: str) -> list[Path]:
    """|error| against dx, log–log, one line per solver with its fitted slope in the legend."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.0, 3.8))
    for _, t in table.iterrows():
        # (by method too: a solver's variant rows, e.g. with shifting, are lines of their own)
        g = _usable(df[(df["solver"] == t["solver"]) & (df["method"] == t["method"])])
        g = g.sort_values("dx")
        g = g[np.isfinite(g["error_pct"]) & (g["error_pct"] != 0)]
        if g.empty:
            continue
        st = registry.style(t["solver"])
        lab = t["method"] + (f" (p = {t['order']:.2f})" if math.isfinite(t["order"]) else "")
        ax.loglog(g["dx"], g["error_pct"].abs(), marker=st.get("marker", "o"), color=st["color"],
                  label=lab, lw=1.0, ms=4)
    ax.set_xlabel("dx [m]")
    ax.set_ylabel("|error| [%]")
    ax.grid(True, which="both", lw=0.3, alpha=0.5)
    ax.legend(fontsize=7)
    ax.set_title(title, fontsize=9)
    return save_figure(fig, path)


def work_precision(tables: dict):
    """The rows of every case's table (``{case: DataFrame}``) in one frame: case, method,
    solver, dx, status, wall_s, error_pct, abs_error_pct."""
    import pandas as pd

    parts = []
    for case, df in tables.items():
        missing = [c for c in COLUMNS if c not in df]
        if missing:
            raise ValueError(f"{case}: table has no column {missing[0]!r}")
        d = df[list(COLUMNS)].copy()
        d.insert(0, "case", case)
        d["abs_error_pct"] = d["error_pct"].abs()
        parts.append(d)
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(
        columns=["case", *COLUMNS, "abs_error_pct"])


def work_precision_figure(wp, path: Path) -> list[Path]:
    """Wall time [s] against |error| [%], log–log, one panel per case and one curve per
    solver (its completed runs joined in dx order)."""
    plt = pyplot()
    cases = list(dict.fromkeys(wp["case"]))
    k = max(len(cases), 1)
    fig, axes = plt.subplots(1, k, figsize=(4.2 * k, 3.6), squeeze=False)
    for ax, case in zip(axes.flat, cases, strict=False):
        d = _usable(wp[wp["case"] == case])
        for (method, solver), g in d.groupby(["method", "solver"], sort=False):
            g = g[(g["abs_error_pct"] > 0) & np.isfinite(g["abs_error_pct"])].sort_values(
                "dx", ascending=False)
            if g.empty:
                continue
            st = registry.style(solver)
            ax.loglog(g["abs_error_pct"], g["wall_s"], marker=st.get("marker", "o"),
                      color=st["color"], label=method, lw=1.0, ms=4)
        ax.set_title(case, fontsize=9)
        ax.set_xlabel("|error| [%]")
        ax.set_ylabel("wall time [s]")
        ax.grid(True, which="both", lw=0.3, alpha=0.5)
        ax.legend(fontsize=6)
    fig.suptitle("Work–precision: run time against the true error", fontsize=10)
    return save_figure(fig, path)


def write_work_precision(vdir: Path, cases, md=None) -> list[Path]:
    """``work_precision.csv``/``.md`` and its figure from the tables ``<vdir>/<case>.csv``
    that exist (cases: their names); nothing when none does."""
    import pandas as pd

    vdir = Path(vdir)
    tables = {c: pd.read_csv(vdir / f"{c}.csv") for c in cases if (vdir / f"{c}.csv").exists()}
    if not tables:
        return []
    wp = work_precision(tables)
    csv = vdir / "work_precision.csv"
    wp.to_csv(csv, index=False)
    text = ("Work–precision: each verification run's wall time (compilation excluded) against "
            "its true error, |error| in % (each case's measure, docs/verification.md).\n\n")
    text += md(wp) if md is not None else wp.to_string(index=False) + "\n"
    mdp = vdir / "work_precision.md"
    mdp.write_text(text)
    return [csv, mdp, *work_precision_figure(wp, vdir / "work_precision")]


def write_convergence(vdir: Path, case: str, md=None) -> list[Path]:
    """``<case>_convergence.csv``/``.md`` and the log–log figure from ``<vdir>/<case>.csv``."""
    import pandas as pd

    vdir = Path(vdir)
    df = pd.read_csv(vdir / f"{case}.csv")
    table = convergence_table(df, case)
    csv = vdir / f"{case}_convergence.csv"
    table.to_csv(csv, index=False)
    text = (f"Observed order of convergence, {case}: the least-squares slope p of log|error| "
            "against log dx over each solver's completed runs (points: how many; r2: the fit's "
            "R^2; a negative p: the error grows as dx shrinks).\n\n")
    text += md(table) if md is not None else table.to_string(index=False) + "\n"
    mdp = vdir / f"{case}_convergence.md"
    mdp.write_text(text)
    return [csv, mdp, *convergence_figure(df, table, vdir / f"{case}_convergence",
                                          f"{case}: |error| against dx")]
