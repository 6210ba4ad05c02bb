"""The paper's figures from our runs (NetCDF only), as PNG and PDF in results/figures/.

Each solver has one colour and one marker in every figure (its registry record's style).
fig4: density error [kg/m^3] over time, WCSPH and LPSPH for each lmax (experiment table1).
fig5: pressure iterations per step over time, PCISPH vs i-LPSPH, the 3D water drop as in the
  paper, with the per-step max density error of the same runs below (experiment fig5);
  fig5_2d: the same on the 2D dam break (experiment fig5_2d).
fig6: density error against iteration inside the first traced step, eta drawn (fig6).

The frame figures read the runs' particle snapshots (``<run id>.snapshots.nc``, written when
the spec's [output] sets ``snapshot_every``) and draw the fluid particles coloured by the
signed density error (rho - rho0)/rho0 (coolwarm) on one shared symmetric scale (the 99th percentile
of the compression over the frames drawn, clipped beyond), walls grey; each run's panels carry its
solver's colour and marker. The frame times are the run files' ``frames`` attribute (the
spec's [output] frames); a frame after the end of a run shows the run's last frame with
"diverged at t = ..." (or "run ends at t = ...") and later ones only that note.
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

import json
import math
from pathlib import Path

import numpy as np

from lpsph import LpsphError
from lpsph.inputs.registry import label as solver_label
from lpsph.inputs.registry import style as solver_style
from lpsph.pipeline.tables import collect
from lpsph.run.snapshots import open_snapshots, snapshot_path

LINESTYLES = ["-", "--", "-.", ":", (0, (5, 1)), (0, (3, 1, 1, 1, 1, 1)), (0, (1, 3))]
FIGURES = ("fig2", "fig3", "fig4", "fig5", "fig5_2d", "fig6", "fig7", "fig8", "fig9")
FRAME_FIGURES = ("fig2", "fig3", "fig7", "fig8", "fig9")  # need particle snapshots
ANIMATED = ("fig8", "fig9")
CMAP = "coolwarm"  # diverging, its centre (no error) light grey: visible on white
MAX_ANIMATION_FRAMES = 80
# fig3 windows in units of the dam-break column width a (the tank is 4a wide)
FIG3_WINDOWS = (("near the left wall and floor", (-0.1, 1.4), (-0.1, 1.4)),
                ("near the right wall (run-up falling back)", (2.0, 4.1), (-0.1, 2.0)))


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _style(solver: str, k: int = 0, n: int = 1) -> dict:
    s = solver_style(solver)
    return {"color": s["color"], "marker": s["marker"], "linestyle": LINESTYLES[k % len(LINESTYLES)],
            "markevery": max(n // 12, 1), "markersize": 4, "linewidth": 1.2}


def _label(r) -> str:
    return str(r.attrs.get("label") or r.path.stem)


def _subtitle(runs) -> str:
    q = " (quick variant)" if any(r.quick for r in runs) else ""
    res = ", ".join(sorted({str(r.params["resolution"]) for r in runs}))
    return f"{runs[0].params['scene']}, resolution {res}{q}"


def _need(runs, experiment: str, name: str):
    if not runs:
        raise LpsphError(f"{name}: no runs of experiment {experiment} found; run "
                         f"`lpsph sweep experiments/{experiment}.toml` first")


def fig4(results, log=None):
    runs = collect(results, "table1", log)
    _need(runs, "table1", "fig4")
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    order = sorted(runs, key=lambda r: (r.params["solver"] != "wcsph", _label(r)))
    for k, r in enumerate(order):
        t = r.ds["time"].values
        e = float(r.attrs["rho0"]) * r.ds["density_error_mean"].values
        lab = _label(r) + (" (diverged)" if r.attrs["status"] == "diverged" else "")
        ax.plot(t, e, label=lab, **_style(r.params["solver"], k, t.size))
    finish_axes(ax, "time [s]", "mean density error [kg/m$^3$]",
                "Fig. 4: density error over time, " + _subtitle(runs), legend=7)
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
    _need(runs, name, name)
    plt = _plt()
    fig, (ax, ax_e) = plt.subplots(2, 1, figsize=(7, 6.4), sharex=True,
                                   gridspec_kw={"height_ratios": (3, 2)})
    for k, r in enumerate(sorted(runs, key=lambda r: r.params["solver"])):
        t = r.ds["time"].values
        it = r.ds["iterations"].values
        e = 100.0 * r.ds["density_error_max"].values
        s = r.params["solver"]
        name_s = solver_label(s)
        st = "" if r.attrs["status"] == "complete" else f", {r.attrs['status']}"
        ax.plot(t, it, label=(f"{name_s} (mean {np.mean(it):.2f}{st})" if it.size
                              else name_s), **_style(s, k, t.size))
        ax_e.plot(t, e, label=(f"{name_s} (time mean {np.mean(e):.3g} %, largest "
                               f"{np.max(e):.3g} %)" if e.size else name_s),
                  **_style(s, k, t.size))
    eta = float(runs[0].attrs.get("eta", math.nan))
    if math.isfinite(eta):
        ax_e.axhline(100.0 * eta, color="k", linewidth=0.8, linestyle=":",
                     label=f"eta = {100.0 * eta:g} %")
    finish_axes(ax, "", "pressure iterations per step",
                "Fig. 5: iterations per step, " + _subtitle(runs))
    finish_axes(ax_e, "time [s]", "max density error [%]", None, legend=7)
    return fig


def fig5(results, log=None):
    return iterations_figure("fig5", results, log)


def fig5_2d(results, log=None):
    return iterations_figure("fig5_2d", results, log)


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
    plt = _plt()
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
                     "complete),\n" + _subtitle([r for r in runs if r.params["scene"] == scene]),
                     fontsize=8)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    return fig


def fig6(results, log=None):
    runs = [r for r in collect(results, "fig6", log) if "convergence_mean" in r.ds]
    _need(runs, "fig6", "fig6")
    plt = _plt()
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
                          f"particles)", **{**_style(s, k, 12), "markevery": 1})
        ax.axhline(eta, color="k", linewidth=0.8, linestyle=":", label=f"eta = {eta:g}")
        ax.set_yscale("log")
        ax.set_xlabel("iteration (0: after prediction)")
        ax.set_title(f"{title} density error, first traced step", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("density error [1]")
    axes[1].legend(fontsize=7)
    fig.suptitle("Fig. 6: convergence inside one step, " + _subtitle(runs), fontsize=9)
    return fig


# -- frame figures from particle snapshots -------------------------------------------------

class _Snaps:
    """One run's snapshot file, opened once; frames are read on demand."""

    def __init__(self, run):
        self.run = run
        self.path = snapshot_path(run.path)
        self.ds = open_snapshots(self.path)
        a = self.ds.attrs
        self.times = self.ds["time"].values.astype(np.float64)
        self.dim = int(self.ds.sizes["dim"])
        self.dx = float(a.get("dx", run.attrs.get("dx", math.nan)))
        self.xb = (self.ds["boundary_position"].values.astype(np.float64)
                   if "boundary_position" in self.ds else np.zeros((0, self.dim)))
        x0 = self.frame(0)[0]  # the view spans the walls and the initial fluid (a drop above them)
        pts = np.concatenate([self.xb, x0]) if x0.size else self.xb
        self.lo = pts.min(axis=0) if pts.size else np.zeros(self.dim)
        self.hi = pts.max(axis=0) if pts.size else np.ones(self.dim)
        self.solver = str(run.params["solver"])
        self.label = _label(run)
        self.status = str(run.attrs.get("status", ""))
        self.index = int(run.attrs.get("run_index", 99))  # the run's place in its spec
        self.t_final = float(run.attrs.get("t_final", self.times[-1]))
        try:
            self.frames = tuple(float(t) for t in json.loads(str(run.attrs.get("frames", "[]"))))
        except (ValueError, TypeError):
            self.frames = ()

    def close(self):
        self.ds.close()

    def frame(self, k: int):
        """(positions, density errors) of frame k, particles with finite values only."""
        x = self.ds["position"][k].values.astype(np.float64)
        e = self.ds["density_error"][k].values.astype(np.float64)
        ok = np.isfinite(x).all(axis=1) & np.isfinite(e)
        return x[ok], e[ok]

    def end_note(self) -> str:
        if self.status in ("diverged", "interrupted"):
            return f"{self.status} at t = {self.t_final:.3g} s"
        return f"run ends at t = {self.times[-1]:.3g} s"

    def pick(self, times) -> list[tuple[int | None, str]]:
        """For each requested time: (frame index or None for a blank panel, note)."""
        out, past = [], False
        tol = 1e-9 + 1e-6 * max(abs(self.times[-1]), 1.0)
        for t in times:
            if t <= self.times[-1] + tol:
                k = int(np.argmin(np.abs(self.times - t)))
                note = self.end_note() if (k == self.times.size - 1 and self.status == "diverged") else ""
                out.append((k, note))
            elif not past:
                past = True
                out.append((self.times.size - 1, self.end_note()))
            else:
                out.append((None, self.end_note()))
        return out


def _snap_runs(results, experiment: str, name: str, log=None) -> list[_Snaps]:
    """The runs of ``experiment`` that have snapshots, latest per label; one-line error if none."""
    runs = collect(results, experiment, log)
    _need(runs, experiment, name)
    with_snaps = [r for r in runs if snapshot_path(r.path).exists()]
    if not with_snaps:
        raise LpsphError(f"{name}: the runs of experiment {experiment} have no particle snapshots "
                         f"(no {snapshot_path(runs[0].path).name}); run `lpsph sweep "
                         f"experiments/{experiment}.toml` with [output] snapshot_every set")
    for r in runs:
        if r not in with_snaps and log:
            log(f"warning: {name}: {r.path.name} has no snapshot file; not drawn")
    latest = {}
    for r in with_snaps:  # collect() sorts by mtime: the last of a label wins
        latest[_label(r)] = r
    return [_Snaps(r) for r in latest.values()]


def _frame_times(snaps: list[_Snaps], n_default: int = 4) -> list[float]:
    """The requested frame times: the runs' frames attribute, else n evenly spaced times."""
    for s in snaps:
        if s.frames:
            return list(s.frames)
    t_end = max(float(s.run.params["t_end"]) for s in snaps)
    return [float(t) for t in np.linspace(0.0, t_end, n_default)]


def _norm(values):
    """Symmetric scale +-a, a the 99th percentile of the compression (error > 0) over the
    frames drawn: the free-surface particles' density deficit of the summation estimate
    (down to -0.5 and below) would otherwise wash out the interior pattern."""
    from matplotlib.colors import Normalize

    pos = np.concatenate([v[v > 0] for v in values if v.size] or [np.zeros(0)])
    a = float(np.percentile(pos, 99)) if pos.size else 0.0
    a = a if a > 0 else 1e-3
    return Normalize(vmin=-a, vmax=a)


_VIEWS = {"xy": (0, 1, 2, "side view (projection along z)"),
          "xz": (0, 2, 1, "top view (projection along y)")}


def _draw(ax, s: _Snaps, k, note: str, norm, view: str = "xy", window=None, sized=None):
    """Draw frame k of run s into ax (k None: a blank panel with the note)."""
    st = solver_style(s.solver)
    for sp in ax.spines.values():
        sp.set_edgecolor(st["color"])
        sp.set_linewidth(1.5)
    ax.set_xticks([])
    ax.set_yticks([])
    i, j, depth, _ = _VIEWS[view]
    xb = s.xb
    if s.dim == 3 and xb.shape[0]:
        lo, hi = xb.min(axis=0), xb.max(axis=0)
        ax.plot([lo[i], hi[i], hi[i], lo[i], lo[i]], [lo[j], lo[j], hi[j], hi[j], lo[j]],
                color="0.6", linewidth=0.8)
    elif xb.shape[0]:
        sb = ax.scatter(xb[:, i], xb[:, j], s=1, c="0.65", marker="s", linewidths=0)
        if sized is not None:
            sized.append((sb, ax, s.dx))
    if window is not None:
        xl, yl = window
    else:
        pad = (0.02 * float(max(s.hi[i] - s.lo[i], s.hi[j] - s.lo[j]))
               + (0.5 * s.dx if math.isfinite(s.dx) else 0.0))  # whole particles at the edge
        xl = (s.lo[i] - pad, s.hi[i] + pad)
        yl = (s.lo[j] - pad, s.hi[j] + pad)
    sc = None
    if k is not None:
        x, e = s.frame(k)
        if s.dim == 3:
            order = np.argsort(x[:, depth])  # nearest (largest depth coordinate) last
            x, e = x[order], e[order]
        sc = ax.scatter(x[:, i], x[:, j], s=1, c=e, cmap=CMAP, norm=norm, marker="o",
                        linewidths=0)
        if sized is not None:
            sized.append((sc, ax, s.dx))
        ax.set_title(f"t = {s.times[k]:.3g} s", fontsize=8)
    ax.set_xlim(*xl)
    ax.set_ylim(*yl)
    ax.set_aspect("equal", adjustable="box")
    if note:
        ax.text(0.5, 0.5 if k is None else 0.9, note, transform=ax.transAxes, ha="center",
                va="center", fontsize=8, color="#b00000",
                bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "#b00000"})
    return sc


def _mark(ax, s: _Snaps):
    """The solver's marker in the panel's lower left corner."""
    st = solver_style(s.solver)
    ax.plot([0.05], [0.08], marker=st["marker"], color=st["color"], transform=ax.transAxes,
            markersize=6, clip_on=False)


def _row_label(ax, s: _Snaps, extra: str = ""):
    st = solver_style(s.solver)
    ax.set_ylabel(s.label + (f"\n{extra}" if extra else ""), color=st["color"], fontsize=8)


def _size_markers(fig, sized):
    """Markers one particle spacing across (in points, so any output dpi), once the
    layout is fixed."""
    fig.canvas.draw()
    for art, ax, dx in sized:
        bb = ax.get_window_extent()  # pixels at fig.dpi
        xr = ax.get_xlim()
        ppm = bb.width / max(xr[1] - xr[0], 1e-12)
        d = dx if math.isfinite(dx) else 0.0
        art.set_sizes([max((d * ppm * 72.0 / fig.dpi) ** 2, 0.05)])
    fig.set_layout_engine("none")


def _frame_grid(snaps, times, title, views=("xy",), window_of=None, col_titles=None,
                transpose=False):
    """A grid: a row per (run, view), a column per time (transpose: a column per run, a row
    per time, for fig3)."""
    plt = _plt()
    picks = [s.pick(times) for s in snaps]
    errs = [s.frame(k)[1] for s, pk in zip(snaps, picks, strict=True) for k, _ in pk
            if k is not None and s.status == "complete"]
    if not errs:
        errs = [s.frame(k)[1] for s, pk in zip(snaps, picks, strict=True) for k, _ in pk
                if k is not None]
    norm = _norm(errs)
    nr, nc = len(snaps) * len(views), len(times)
    if transpose:
        nr, nc = nc, nr
    fig, axes = plt.subplots(nr, nc, figsize=(2.7 * nc + 1.2, 2.5 * nr + 0.6), squeeze=False,
                             layout="constrained")
    sized, sm = [], None
    for a, s in enumerate(snaps):
        for v, view in enumerate(views):
            for c, (k, note) in enumerate(picks[a]):
                r = a * len(views) + v
                ax = axes[c][r] if transpose else axes[r][c]
                win = window_of(s, c) if window_of else None
                sc = _draw(ax, s, k, note, norm, view, win, sized)
                sm = sc or sm
                _mark(ax, s)
                if transpose:  # a column per run, a row per time
                    ax.set_title(s.label + (f", t = {s.times[k]:.3g} s" if k is not None else ""),
                                 fontsize=8, color=solver_style(s.solver)["color"])
                    if r == 0 and col_titles:
                        ax.set_ylabel(col_titles[min(c, len(col_titles) - 1)], fontsize=8)
                elif c == 0:
                    _row_label(ax, s, _VIEWS[view][3] if s.dim == 3 else "")
    if sm is not None:
        fig.colorbar(sm, ax=axes.ravel().tolist(), shrink=0.8, extend="both",
                     label="density error (rho - rho0)/rho0")
    runs = [s.run for s in snaps]
    fig.suptitle(f"{title}, {_subtitle(runs)}", fontsize=9)
    _size_markers(fig, sized)
    return fig


def _ordered(snaps, order):
    """Spec order (the run_index attribute), then by solver and label."""
    return sorted(snaps, key=lambda s: (s.index, order.index(s.solver) if s.solver in order
                                        else 99, s.label))


def fig2(results, log=None):
    snaps = _snap_runs(results, "fig2", "fig2", log)
    try:
        snaps = _ordered(snaps, ["wcsph", "lpsph", "ilpsph"])
        return _frame_grid(snaps, _frame_times(snaps), "Fig. 2: 2D dam break frames")
    finally:
        for s in snaps:
            s.close()


def fig3(results, log=None):
    snaps = _snap_runs(results, "fig3", "fig3", log)
    try:
        snaps = _ordered(snaps, ["wcsph", "lpsph", "ilpsph"])
        times = _frame_times(snaps, 2)[:2]

        def window(s, c):
            a = float(s.run.attrs.get("column_width", s.run.params.get("column_width", 0.323)))
            _, xw, yw = FIG3_WINDOWS[min(c, len(FIG3_WINDOWS) - 1)]
            return (xw[0] * a, xw[1] * a), (yw[0] * a, yw[1] * a)

        return _frame_grid(snaps, times, "Fig. 3: density-error pattern (zoomed)",
                           window_of=window, col_titles=[w[0] for w in FIG3_WINDOWS],
                           transpose=True)
    finally:
        for s in snaps:
            s.close()


def fig7(results, log=None):
    snaps = _snap_runs(results, "fig7", "fig7", log)
    try:
        snaps = _ordered(snaps, ["wcsph", "pcisph", "ilpsph", "lpsph"])
        n = snaps[0].run.attrs.get("n_fluid", "?")
        return _frame_grid(snaps, _frame_times(snaps),
                           f"Fig. 7: 3D water drop, {n} fluid particles, side view")
    finally:
        for s in snaps:
            s.close()


def _strip(experiment, title):
    def make(results, log=None):
        snaps = _snap_runs(results, experiment, experiment, log)
        try:
            snaps = _ordered(snaps, ["ilpsph", "lpsph", "pcisph", "wcsph"])
            n = snaps[0].run.attrs.get("n_fluid", "?")
            return _frame_grid(snaps, _frame_times(snaps, 5), f"{title}, {n} fluid particles",
                               views=("xy", "xz"))
        finally:
            for s in snaps:
                s.close()
    return make


fig8 = _strip("fig8", "Fig. 8: drop splash")
fig9 = _strip("fig9", "Fig. 9: double dam break")


def write_animation(name: str, results: Path | str = "results", log=None) -> Path:
    """Every snapshot of the runs of experiment ``name`` as an animation (side and top
    view, a column per run): results/figures/NAME.mp4 if ffmpeg is available, else .gif.
    The panels are drawn once; each frame only moves and recolours the particles."""
    plt = _plt()
    from matplotlib import animation

    snaps = _snap_runs(results, name, name, log)
    try:
        snaps = _ordered(snaps, ["ilpsph", "lpsph", "pcisph", "wcsph"])
        t_all = np.asarray(sorted({float(t) for s in snaps for t in s.times}))
        times = t_all[np.linspace(0, t_all.size - 1, min(t_all.size, MAX_ANIMATION_FRAMES))
                      .round().astype(int)]
        picks = [s.pick(times) for s in snaps]
        errs = [s.frame(k)[1] for s, pk in zip(snaps, picks, strict=True)
                for k, _ in pk[:: max(len(pk) // 8, 1)] if k is not None]
        norm = _norm(errs)
        dpi = 80
        w = 4.0 * len(snaps) + 2.2
        fig, axes = plt.subplots(2, len(snaps), figsize=(w, 6.4), squeeze=False, dpi=dpi)
        fig.subplots_adjust(left=0.5 / w, right=1 - 1.9 / w, top=0.9, bottom=0.03, hspace=0.15)
        cax = fig.add_axes([1 - 1.6 / w, 0.15, 0.12 / w, 0.7])
        runs = [s.run for s in snaps]
        panels, sized = [], []  # (run, view, scatter, title, note)
        for c, s in enumerate(snaps):
            for r, view in enumerate(("xy", "xz")):
                ax = axes[r][c]
                sc = _draw(ax, s, 0, "", norm, view, None, sized)
                _mark(ax, s)
                if c == 0:
                    _row_label(ax, s, _VIEWS[view][3])
                note = ax.text(0.5, 0.9, "", transform=ax.transAxes, ha="center", fontsize=8,
                               color="#b00000")
                panels.append((s, view, sc, ax.title, note))
        fig.colorbar(panels[0][2], cax=cax, extend="both", label="density error (rho - rho0)/rho0")
        head = fig.suptitle("", fontsize=9)
        _size_markers(fig, sized)

        def draw(f):
            for s, view, sc, title, note in panels:
                k, why = picks[snaps.index(s)][f]
                i, j, depth, _ = _VIEWS[view]
                if k is None:
                    sc.set_offsets(np.zeros((0, 2)))
                    sc.set_array(np.zeros(0))
                    title.set_text("")
                else:
                    x, e = s.frame(k)
                    order = np.argsort(x[:, depth]) if s.dim == 3 else slice(None)
                    sc.set_offsets(x[order][:, [i, j]])
                    sc.set_array(e[order])
                    title.set_text(f"t = {s.times[k]:.3g} s")
                note.set_text(why)
            head.set_text(f"{name}: {_subtitle(runs)}, t = {times[f]:.3g} s")
            return []

        anim = animation.FuncAnimation(fig, draw, frames=len(times), blit=False, repeat=False)
        d = Path(results) / "figures"
        d.mkdir(parents=True, exist_ok=True)
        if animation.writers.is_available("ffmpeg"):
            out, writer = d / f"{name}.mp4", animation.FFMpegWriter(fps=10)
        else:
            out, writer = d / f"{name}.gif", animation.PillowWriter(fps=10)
        other = out.with_suffix(".gif" if out.suffix == ".mp4" else ".mp4")
        tmp = out.with_name(out.stem + ".tmp" + out.suffix)
        try:
            anim.save(tmp, writer=writer, dpi=dpi)
            tmp.replace(out)
        except OSError as e:
            raise LpsphError(f"cannot write {out}: {e.strerror or e}") from None
        finally:
            tmp.unlink(missing_ok=True)
            plt.close(fig)
        other.unlink(missing_ok=True)  # a stale animation of the other format
        return out
    finally:
        for s in snaps:
            s.close()


def animation_path(name: str, results: Path | str = "results") -> Path | None:
    d = Path(results) / "figures"
    for ext in (".mp4", ".gif"):
        if (d / f"{name}{ext}").exists():
            return d / f"{name}{ext}"
    return None


def save_figure(fig, stem: Path, tight: bool = True) -> list[Path]:
    """Write fig to STEM.png and STEM.pdf (150 dpi) and close it; return the two paths."""
    paths = [stem.with_suffix(".png"), stem.with_suffix(".pdf")]
    if tight:
        fig.tight_layout()
    for p in paths:
        fig.savefig(p, dpi=150)
    _plt().close(fig)
    return paths


def finish_axes(ax, xlabel: str, ylabel: str, title: str | None = None, legend: int | None = 8):
    """Labels, an optional small title, the legend (font size; None: no legend) and a light
    grid: the closing lines of every time-series panel."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title is not None:
        ax.set_title(title, fontsize=9)
    if legend is not None:
        ax.legend(fontsize=legend)
    ax.grid(alpha=0.3)


def write_figure(name: str, results: Path | str = "results", log=None) -> list[Path]:
    """Write results/figures/NAME.png and .pdf (and the animation for fig8/fig9); return
    the paths."""
    makers = {"fig2": fig2, "fig3": fig3, "fig4": fig4, "fig5": fig5, "fig5_2d": fig5_2d,
              "fig6": fig6,
              "fig7": fig7, "fig8": fig8, "fig9": fig9, "readings": readings_figure}
    if name not in makers:
        raise LpsphError(f"unknown figure {name!r}; choose from "
                         f"{', '.join(FIGURES + ('readings',))}")
    fig = makers[name](results, log)
    d = Path(results) / "figures"
    d.mkdir(parents=True, exist_ok=True)
    paths = save_figure(fig, d / name, tight=name not in FRAME_FIGURES)
    if name in ANIMATED:
        paths.append(write_animation(name, results, log))
    return paths
