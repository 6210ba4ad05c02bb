"""The paper's figures from our runs (NetCDF only), as PNG and PDF in results/figures/.

Each solver has one colour and one marker in every figure (its registry record's style,
``lpsph.pipeline.plotting.line_style``).
fig4: density error [kg/m^3] over time, WCSPH and LPSPH for each lmax (experiment table1).
  In fig4 and fig5 a run that did not complete is drawn dashed up to where it stopped,
  labelled with its status and time, and left out of the axis range (no statistic of it).
fig5: pressure iterations per step over time, PCISPH vs i-LPSPH, the 3D water drop as in the
  paper, with the per-step max density error of the same runs below (experiment fig5);
  fig5_2d: the same on the 2D dam break (experiment fig5_2d).
fig6: density error against iteration inside the first traced step, eta drawn (fig6).

The frame figures draw the runs' particle snapshots (``lpsph.pipeline.frames``: the colour
scale, the frame times and what a panel after the end of a run shows are described there).
fig2: 2D dam break, a row per run (WCSPH, LPSPH global domain, LPSPH local domain), a
  column per frame (experiment fig2).
fig3: WCSPH vs LPSPH (columns) zoomed near the left wall and floor at the first frame and
  near the right wall, where the run-up falls back into the flow, at the second (fig3).
fig7: 3D water drop side view (projection along z, nearest particles on top), rows WCSPH,
  PCISPH, i-LPSPH, a column per frame (fig7).
readings: i-LPSPH's mean iterations per step against its particle radius r/dx, one point per
  reading of the particle radius and h/dx (experiment readings), PCISPH's mean as a
  horizontal line and the linear stability limit r_crit/dx of the correction as a vertical
  one, per h/dx.
fig8, fig9: frame strips of the drop splash and the double dam break, side view
  (projection along z) and top view (projection along y), plus an animation of every
  snapshot: MP4 when matplotlib finds ffmpeg, else GIF (PillowWriter) (fig8, fig9).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from lpsph import LpsphError
from lpsph.inputs.registry import label as solver_label
from lpsph.inputs.registry import style as solver_style
from lpsph.pipeline.frames import frame_grid, frame_times, ordered, snap_runs, write_animation
from lpsph.pipeline.plotting import (
    LINESTYLES,
    failed,
    finish_axes,
    limit_to_complete,
    line_style,
    need_runs,
    pyplot,
    run_label,
    save_figure,
    series_style,
    status_label,
    subtitle,
)
from lpsph.pipeline.tables import collect

FIGURES = ("fig2", "fig3", "fig4", "fig5", "fig5_2d", "fig6", "fig7", "fig8", "fig9")
FRAME_FIGURES = ("fig2", "fig3", "fig7", "fig8", "fig9")  # need particle snapshots
ANIMATED = ("fig8", "fig9")
# fig3 windows in units of the dam-break column width a (the tank is 4a wide)
FIG3_WINDOWS = (("near the left wall and floor", (-0.1, 1.4), (-0.1, 1.4)),
                ("near the right wall (run-up falling back)", (2.0, 4.1), (-0.1, 2.0)))


def fig4(results, log=None):
    runs = collect(results, "table1", log)
    need_runs(runs, "table1", "fig4")
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    order = sorted(runs, key=lambda r: (r.params["solver"] != "wcsph", run_label(r)))
    done = []
    for k, r in enumerate(order):
        t = r.ds["time"].values
        e = float(r.attrs["rho0"]) * r.ds["density_error_mean"].values
        ax.plot(t, e, label=run_label(r) + status_label(r),
                **series_style(r, r.params["solver"], k, t.size))
        if not failed(r):
            done.append(e)
    limit_to_complete(ax, done)  # a diverged run: dashed to where it stopped, off the range
    finish_axes(ax, "time [s]", "mean density error [kg/m$^3$]",
                "Fig. 4: density error over time, " + subtitle(runs), legend=7)
    return fig


# the scene of each iterations figure: fig5 is the paper's (the 3D water drop), fig5_2d the
# 2D dam break
ITERATION_FIGURES = {"fig5": "water_drop_3d", "fig5_2d": "dam_break_2d"}


def iterations_figure(name: str, results, log=None):
    """Iterations per step over time (top) and the per-step max density error of the same
    runs (bottom, eta dotted): the iteration counts beside the accuracy they reached. Runs of
    another scene in the experiment's folder (made before the spec changed scene) are left
    out with a warning."""
    scene = ITERATION_FIGURES[name]
    runs = collect(results, name, log)
    other = [r for r in runs if r.params["scene"] != scene]
    if other:
        msg = (f"warning: {name}: leaving out {len(other)} run(s) of "
               f"{', '.join(sorted({r.params['scene'] for r in other}))} in "
               f"{Path(results) / 'runs' / name} ({name} is the {scene})")
        if log:
            log(msg)
        else:
            import warnings

            warnings.warn(msg, RuntimeWarning, stacklevel=2)
    runs = [r for r in runs if r.params["scene"] == scene]
    need_runs(runs, name, name)
    plt = pyplot()
    fig, (ax, ax_e) = plt.subplots(2, 1, figsize=(7, 6.4), sharex=True,
                                   gridspec_kw={"height_ratios": (3, 2)})
    done_it, done_e = [], []
    for k, r in enumerate(sorted(runs, key=lambda r: r.params["solver"])):
        t = r.ds["time"].values
        it = r.ds["iterations"].values
        e = 100.0 * r.ds["density_error_max"].values
        s = r.params["solver"]
        name_s = solver_label(s)
        sty = series_style(r, s, k, t.size)
        if failed(r):  # no statistic of a failed run: its status where the mean would be
            ax.plot(t, it, label=name_s + status_label(r), **sty)
            ax_e.plot(t, e, label=name_s + status_label(r), **sty)
            continue
        done_it.append(it)
        done_e.append(e)
        ax.plot(t, it, label=(f"{name_s} (mean {np.mean(it):.2f})" if it.size
                              else name_s), **sty)
        ax_e.plot(t, e, label=(f"{name_s} (time mean {np.mean(e):.3g} %, largest "
                               f"{np.max(e):.3g} %)" if e.size else name_s), **sty)
    limit_to_complete(ax, done_it)
    limit_to_complete(ax_e, done_e)
    eta = float(runs[0].attrs.get("eta", math.nan))
    if math.isfinite(eta):
        ax_e.axhline(100.0 * eta, color="k", linewidth=0.8, linestyle=":",
                     label=f"eta = {100.0 * eta:g} %")
    finish_axes(ax, "", "pressure iterations per step",
                "Fig. 5: iterations per step, " + subtitle(runs))
    finish_axes(ax_e, "time [s]", "max density error [%]", None, legend=7)
    return fig


def fig5(results, log=None):
    return iterations_figure("fig5", results, log)


def fig5_2d(results, log=None):
    return iterations_figure("fig5_2d", results, log)


def iterations_vs_gain(results, log=None, st=None):
    """i-LPSPH's mean iterations per step against the linear gain kappa/delta of its
    correction (lmax 0), one point per reading and scene (the readings table; a reading whose
    i-LPSPH run did not complete has no point), the paper's iterations as a horizontal line
    per scene."""
    from lpsph.pipeline.readings import gain_points, readings_table

    df, _ = readings_table(results, log, st)
    pts = gain_points(df)
    if not pts:
        raise LpsphError("iterations_vs_gain: no reading with a complete i-LPSPH run and its "
                         "kappa/delta; run `lpsph sweep experiments/readings.toml` first")
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.4))
    for k, scene in enumerate(sorted({p["scene"] for p in pts})):
        mine = sorted((p for p in pts if p["scene"] == scene),
                      key=lambda p: (p["kappa_over_delta"], p["reading"]))
        st_ = solver_style("ilpsph")
        ax.plot([p["kappa_over_delta"] for p in mine], [p["iterations"] for p in mine],
                marker="oD"[k % 2], linestyle="none", color=["#2ca02c", "#9467bd"][k % 2],
                label=f"i-LPSPH, {scene}")
        for p in mine:
            ax.annotate(p["reading"], (p["kappa_over_delta"], p["iterations"]), fontsize=5,
                        xytext=(3, 3), textcoords="offset points")
        if math.isfinite(mine[0]["paper"]):
            ax.axhline(mine[0]["paper"], color=["#2ca02c", "#9467bd"][k % 2],
                       linestyle=LINESTYLES[1 + k], linewidth=1.0,
                       label=f"the paper's {mine[0]['paper']:.3g} ({scene})")
        del st_
    ax.set_xscale("symlog", linthresh=0.1)
    finish_axes(ax, "kappa / delta (LPSPH's dp/drho over PCISPH's delta, lmax 0)",
                "mean pressure iterations per step",
                "i-LPSPH iterations against the gain of its correction, per reading", legend=7)
    return fig


def readings_figure(results, log=None):
    """i-LPSPH iterations per step against r/dx (readings of particle_radius and h_over_dx),
    one panel per scene."""
    from lpsph.pipeline.readings import EXPERIMENTS, iteration_points

    pts, pcisph = iteration_points(results, log)
    if not pts:
        raise LpsphError("readings: no i-LPSPH runs of experiment readings found; run "
                         "`lpsph sweep experiments/readings.toml` first")
    runs = [r for e in EXPERIMENTS for r in collect(results, e, log)]
    scenes = sorted({p["scene"] for p in pts})
    plt = pyplot()
    fig, axes = plt.subplots(1, len(scenes), figsize=(7 * len(scenes), 4.4), squeeze=False)
    colours = ["#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#17becf"]
    for ax, scene in zip(axes[0], scenes, strict=True):
        mine_all = [p for p in pts if p["scene"] == scene]
        lines = {h: v for (sc, h), v in pcisph.items() if sc == scene}
        hdxs = sorted({p["h_over_dx"] for p in mine_all} | set(lines))
        for k, hdx in enumerate(hdxs):
            c = colours[k % len(colours)]
            mine = sorted((p for p in mine_all if p["h_over_dx"] == hdx),
                          key=lambda p: p["r_over_dx"])
            for p in mine:
                done = p["status"] == "complete"
                ax.plot(p["r_over_dx"], p["iterations"], marker="D", linestyle="none", color=c,
                        markerfacecolor=c if done else "none", markersize=7)
                if not done:
                    ax.annotate(f"{p['status']} at {p['t_final']:.2g} s",
                                (p["r_over_dx"], p["iterations"]), fontsize=6,
                                xytext=(4, 4), textcoords="offset points")
            if mine:
                ax.plot([p["r_over_dx"] for p in mine], [p["iterations"] for p in mine],
                        color=c, linewidth=0.8, label=f"i-LPSPH, h = {hdx:g} dx")
                rc = mine[0]["r_crit_over_dx"]
                if math.isfinite(rc) and rc > 0:
                    ax.axvline(rc, color=c, linestyle=":", linewidth=1.0,
                               label=f"linear stability limit r/dx = {rc:.3g} (h = {hdx:g} dx)")
            if hdx in lines:
                ax.axhline(lines[hdx], color=solver_style("pcisph")["color"],
                           linestyle=LINESTYLES[k % len(LINESTYLES)], linewidth=1.2,
                           label=f"PCISPH, h = {hdx:g} dx (mean {lines[hdx]:.2f})")
        ax.set_xlabel("LPSPH particle radius r / dx")
        ax.set_ylabel("mean pressure iterations per step")
        ax.set_title("i-LPSPH iterations against the particle radius (open: did not "
                     "complete),\n" + subtitle([r for r in runs if r.params["scene"] == scene]),
                     fontsize=8)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    return fig


def fig6(results, log=None):
    runs = [r for r in collect(results, "fig6", log) if "convergence_mean" in r.ds]
    need_runs(runs, "fig6", "fig6")
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
    resolutions = sorted({str(r.params["resolution"]) for r in runs})
    eta = float(runs[0].attrs["eta"])
    for ax, var, title in zip(axes, ("convergence_mean", "convergence_max"),
                              ("mean", "max"), strict=True):
        for r in sorted(runs, key=lambda r: (r.params["solver"], str(r.params["resolution"]))):
            tr = r.ds[var].values[0]
            tr = tr[np.isfinite(tr)]
            k = resolutions.index(str(r.params["resolution"]))
            s = r.params["solver"]
            name = solver_label(s)
            ax.plot(np.arange(tr.size), np.maximum(tr, 1e-8),
                    label=f"{name}, resolution {r.params['resolution']} ({r.attrs['n_fluid']} "
                          f"particles)", **{**line_style(s, k, 12), "markevery": 1})
        ax.axhline(eta, color="k", linewidth=0.8, linestyle=":", label=f"eta = {eta:g}")
        ax.set_yscale("log")
        ax.set_xlabel("iteration (0: after prediction)")
        ax.set_title(f"{title} density error, first traced step", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("density error [1]")
    axes[1].legend(fontsize=7)
    fig.suptitle("Fig. 6: convergence inside one step, " + subtitle(runs), fontsize=9)
    return fig


# -- the frame figures (lpsph.pipeline.frames)

def fig2(results, log=None):
    snaps = snap_runs(results, "fig2", "fig2", log)
    try:
        snaps = ordered(snaps, ["wcsph", "lpsph", "ilpsph"])
        return frame_grid(snaps, frame_times(snaps), "Fig. 2: 2D dam break frames")
    finally:
        for s in snaps:
            s.close()


def fig3(results, log=None):
    snaps = snap_runs(results, "fig3", "fig3", log)
    try:
        snaps = ordered(snaps, ["wcsph", "lpsph", "ilpsph"])
        times = frame_times(snaps, 2)[:2]

        def window(s, c):
            a = float(s.run.attrs.get("column_width", s.run.params.get("column_width", 0.323)))
            _, xw, yw = FIG3_WINDOWS[min(c, len(FIG3_WINDOWS) - 1)]
            return (xw[0] * a, xw[1] * a), (yw[0] * a, yw[1] * a)

        return frame_grid(snaps, times, "Fig. 3: density-error pattern (zoomed)",
                          window_of=window, col_titles=[w[0] for w in FIG3_WINDOWS],
                          transpose=True)
    finally:
        for s in snaps:
            s.close()


def fig7(results, log=None):
    snaps = snap_runs(results, "fig7", "fig7", log)
    try:
        snaps = ordered(snaps, ["wcsph", "pcisph", "ilpsph", "lpsph"])
        n = snaps[0].run.attrs.get("n_fluid", "?")
        return frame_grid(snaps, frame_times(snaps),
                          f"Fig. 7: 3D water drop, {n} fluid particles, side view")
    finally:
        for s in snaps:
            s.close()


def _strip(experiment, title):
    def make(results, log=None):
        snaps = snap_runs(results, experiment, experiment, log)
        try:
            snaps = ordered(snaps, ["ilpsph", "lpsph", "pcisph", "wcsph"])
            n = snaps[0].run.attrs.get("n_fluid", "?")
            return frame_grid(snaps, frame_times(snaps, 5), f"{title}, {n} fluid particles",
                              views=("xy", "xz"))
        finally:
            for s in snaps:
                s.close()
    return make


fig8 = _strip("fig8", "Fig. 8: drop splash")
fig9 = _strip("fig9", "Fig. 9: double dam break")


def write_figure(name: str, results: Path | str = "results", log=None) -> list[Path]:
    """Write results/figures/NAME.png and .pdf (and the animation for fig8/fig9); return
    the paths."""
    makers = {"fig2": fig2, "fig3": fig3, "fig4": fig4, "fig5": fig5, "fig5_2d": fig5_2d,
              "fig6": fig6,
              "fig7": fig7, "fig8": fig8, "fig9": fig9, "readings": readings_figure,
              "iterations_vs_gain": iterations_vs_gain}
    if name not in makers:
        raise LpsphError(f"unknown figure {name!r}; choose from "
                         f"{', '.join(FIGURES + ('readings', 'iterations_vs_gain'))}")
    fig = makers[name](results, log)
    d = Path(results) / "figures"
    d.mkdir(parents=True, exist_ok=True)
    paths = save_figure(fig, d / name, tight=name not in FRAME_FIGURES)
    if name in ANIMATED:
        paths.append(write_animation(name, results, log))
    return paths
