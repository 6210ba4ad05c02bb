"""Performance figures and tables: run time against error, and scaling.

pareto: wall time per simulated second [s/s] against the time-averaged density error
  [1] (mean and max norms, one panel each) of every run of the experiments ``pareto`` (2D dam
  break) and ``pareto_3d`` (reduced 3D water drop); the non-dominated runs of all solvers are
  joined as the Pareto front; diverged runs are drawn as crosses at the cost and error they
  had reached, labelled, never dropped. ``pareto_table`` lists every run and, for a few error
  levels, the cheapest run of each solver that stayed below it (cost ratios between our own
  runs on one machine).
scaling: per-step wall time and bytes per particle against the particle count from
  ``results/bench/scaling.csv`` (``make bench-scaling``), with the least-squares slope of
  log(time) against log(N) per solver.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from lpsph import LpsphError
from lpsph.inputs.registry import label as solver_label
from lpsph.inputs.registry import style as solver_style
from lpsph.pipeline.plotting import pyplot
from lpsph.pipeline.tables import collect, to_markdown

PARETO_EXPERIMENTS = ("pareto", "pareto_3d")
ERROR_FLOOR = 1e-6  # errors below this are drawn at it (log axes; an exact lattice reads 0)
ERROR_LEVELS = {"density_error_max": (0.01, 0.02, 0.05), "density_error_mean": (0.001, 0.003, 0.01)}


def _run_rows(results, log=None) -> pd.DataFrame:
    rows = []
    for exp in PARETO_EXPERIMENTS:
        for r in collect(results, exp, log):
            ds = r.ds
            t_final = float(r.attrs.get("t_final", 0.0))
            n = int(ds.sizes.get("step", 0))
            rows.append({
                "experiment": exp, "scene": r.attrs["scene"], "solver": r.params["solver"],
                "dt": r.params.get("dt"), "eta": r.params.get("eta"), "lmax": r.params.get("lmax"),
                "n_fluid": int(r.attrs["n_fluid"]), "status": r.attrs["status"],
                "reason": r.attrs.get("status_reason", ""), "t_final": t_final, "steps": n,
                "wall_per_sim_second": float(r.attrs["wall_seconds"]) / t_final if t_final > 0 else np.nan,
                "density_error_mean": float(ds["density_error_mean"].mean()) if n else np.nan,
                "density_error_max": float(ds["density_error_max"].mean()) if n else np.nan,
                "iterations_mean": float(ds["iterations"].mean()) if n else np.nan,
                "quick": r.quick, "file": r.path.name,
            })
    return pd.DataFrame(rows)


def pareto_front(cost: np.ndarray, err: np.ndarray) -> np.ndarray:
    """Indices of the non-dominated points (no other point is both cheaper and more
    accurate), sorted by error."""
    order = np.lexsort((cost, err))
    front = []
    best = np.inf
    for i in order:
        if cost[i] < best:
            front.append(i)
            best = cost[i]
    return np.array(front, dtype=int)


def pareto_table(results="results", log=None) -> tuple[pd.DataFrame, list[str]]:
    df = _run_rows(results, log)
    if df.empty:
        raise LpsphError("pareto: no runs of experiments pareto / pareto_3d found; run "
                         "`lpsph sweep experiments/pareto.toml` (and pareto_3d.toml) first")
    notes = []
    for scene, d in df.groupby("scene"):
        ok = d[d.status == "complete"]
        div = d[d.status != "complete"]
        notes.append(f"{scene}: {len(ok)} complete, {len(div)} diverged or interrupted runs"
                     + (" (quick variant)" if d.quick.any() else ""))
        for norm, levels in ERROR_LEVELS.items():
            for lev in levels:
                best = {}
                for s, g in ok[ok[norm] <= lev].groupby("solver"):
                    best[s] = g.sort_values("wall_per_sim_second").iloc[0]
                if not best:
                    notes.append(f"  {norm} <= {lev:g}: no run of any solver")
                    continue
                ranked = sorted(best.items(), key=lambda kv: kv[1]["wall_per_sim_second"])
                w0 = ranked[0][1]["wall_per_sim_second"]
                parts = [f"{solver_label(s)} "
                         f"{r['wall_per_sim_second']:.3g} s/s "
                         f"(x{r['wall_per_sim_second'] / w0:.2f}; "
                         f"dt {r['dt'] if pd.notna(r['dt']) else 'adaptive'}, "
                         f"eta {r['eta']})"
                         for s, r in ranked]
                missing = sorted(set(d.solver) - set(best))
                notes.append(f"  {norm} <= {lev:g}: cheapest " + "; ".join(parts)
                             + (f"; none of {', '.join(missing)} reached it" if missing else ""))
    return df, notes


def pareto(results="results", log=None):
    df, notes = pareto_table(results, log)
    plt = pyplot()
    scenes = sorted(df.scene.unique())
    fig, axes = plt.subplots(len(scenes), 2, figsize=(11, 4.2 * len(scenes)), squeeze=False)
    for row, scene in zip(axes, scenes, strict=True):
        d = df[df.scene == scene]
        for ax, norm in zip(row, ("density_error_max", "density_error_mean"), strict=True):
            for s, g in d.groupby("solver"):
                st = {**solver_style(s), "name": solver_label(s)}
                ok = g[g.status == "complete"]
                ax.scatter(ok[norm].clip(lower=ERROR_FLOOR), ok.wall_per_sim_second, color=st["color"],
                           marker=st["marker"],
                           label=st["name"], s=28, zorder=3)
                bad = g[g.status != "complete"]
                if len(bad):
                    ax.scatter(bad[norm].fillna(1.0).clip(lower=ERROR_FLOOR),
                               bad.wall_per_sim_second.fillna(0.0).clip(lower=1e-3), color=st["color"],
                               marker="x", s=40, zorder=3, label=f"{st['name']} diverged")
                    for _, b in bad.iterrows():
                        e = b[norm] if np.isfinite(b[norm]) else 1.0
                        ax.annotate(f"diverged t={b.t_final:.2g} s", (max(e, ERROR_FLOOR),
                                    max(b.wall_per_sim_second, 1e-3)), fontsize=6, color=st["color"])
            ok = d[d.status == "complete"]
            if len(ok):
                f = pareto_front(ok.wall_per_sim_second.values, ok[norm].values)
                ax.plot(np.maximum(ok[norm].values[f], ERROR_FLOOR), ok.wall_per_sim_second.values[f], "k--",
                        lw=0.8,
                        label="Pareto front", zorder=2)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel(f"time-averaged {norm.split('_')[-1]} density error [1] (below {ERROR_FLOOR:g}: "
                          f"drawn at {ERROR_FLOOR:g})")
            ax.set_ylabel("wall time per simulated second [s/s]")
            ax.set_title(f"{scene} (n = {int(d.n_fluid.iloc[0])})"
                         + (" (quick variant)" if d.quick.any() else ""), fontsize=9)
            ax.grid(alpha=0.3, which="both")
            ax.legend(fontsize=7)
    fig.suptitle("Run time against density error (dt and eta swept per solver)", fontsize=10)
    return fig


def scaling_table(results="results") -> tuple[pd.DataFrame, list[str]]:
    path = Path(results) / "bench" / "scaling.csv"
    if not path.exists():
        raise LpsphError(f"scaling: {path} not found; run `make bench-scaling` first")
    df = pd.read_csv(path)
    df = df[df.status == "complete"].copy()
    if df.empty:
        raise LpsphError(f"scaling: no complete rows in {path}")
    df["n_total"] = df.n_fluid + df.n_boundary
    notes = []
    for (s, th), g in df.groupby(["solver", "threads"]):
        if len(g) >= 2:
            slope = np.polyfit(np.log(g.n_total), np.log(g.ms_per_step), 1)[0]
            # the walls grow as N^(2/3): against the fluid count alone the slope is lower
            slope_f = np.polyfit(np.log(g.n_fluid), np.log(g.ms_per_step), 1)[0]
            big = g.sort_values("n_total").iloc[-1]
            notes.append(f"{s}, {th} thread(s): slope of log(time per step) against log(N) = {slope:.3f} "
                         f"over N = {int(g.n_total.min()):,}..{int(g.n_total.max()):,} fluid + wall "
                         f"particles, {slope_f:.3f} against the fluid count "
                         f"{int(g.n_fluid.min()):,}..{int(g.n_fluid.max()):,}; "
                         f"{big.bytes_per_particle:.0f} B/particle (peak RSS above baseline) and "
                         f"{big.state_bytes_per_particle:.0f} B/particle (arrays) at N = {int(big.n_total):,}")
    return df, notes


def scaling(results="results", log=None):
    df, notes = scaling_table(results)
    plt = pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    for (s, th), g in df.groupby(["solver", "threads"]):
        g = g.sort_values("n_total")
        st = {**solver_style(s), "name": solver_label(s)}
        lab = f"{st['name']}, {th} thread(s)"
        ls = "-" if th == 1 else "--"
        a1.plot(g.n_total, g.us_per_particle_step, color=st["color"], marker=st["marker"], ls=ls, label=lab)
        a2.plot(g.n_total, g.bytes_per_particle, color=st["color"], marker=st["marker"], ls=ls, label=lab)
    for a in (a1, a2):
        a.set_xscale("log")
        a.set_xlabel("fluid + boundary particles")
        a.grid(alpha=0.3, which="both")
        a.legend(fontsize=7)
    a1.set_ylabel("wall time per particle-step [us]")
    a2.set_ylabel("peak memory above baseline per particle [B]")
    fig.suptitle("Scaling, " + str(df.scene.iloc[0]) + ": " + "; ".join(n.split(":")[0] + ": slope "
                 + n.split("= ")[1].split(" ")[0] for n in notes), fontsize=8)
    return fig


def write_table_md(name: str, results="results", log=None) -> list[Path]:
    df, notes = pareto_table(results, log) if name == "pareto" else scaling_table(results)
    d = Path(results) / "tables"
    d.mkdir(parents=True, exist_ok=True)
    csv_p, md_p = d / f"{name}.csv", d / f"{name}.md"
    df.to_csv(csv_p, index=False)
    md_p.write_text(to_markdown(df, notes))
    return [csv_p, md_p]


MAKERS = {"pareto": pareto, "scaling": scaling}
