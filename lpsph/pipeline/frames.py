"""Pictures of particle snapshots for the frame figures (fig2, fig3, fig7, fig8, fig9 in
``lpsph.pipeline.figures``) and their animations.

A run's snapshot file (``<run id>.snapshots.nc``, written when the spec's [output] sets
``snapshot_every``) is drawn as its fluid particles coloured by the signed density error
(rho - rho0)/rho0 (coolwarm) on one shared symmetric scale (the 99th percentile of the
compression over the frames drawn, clipped beyond), walls grey; each run's panels carry its
solver's colour and marker. The frame times are the run files' ``frames`` attribute (the
spec's [output] frames); a frame after the end of a run shows the run's last frame with
"diverged at t = ..." (or "run ends at t = ...") and later ones only that note. 3D runs are
drawn as a side view (projection along z) or a top view (projection along y), the nearest
particles on top.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from lpsph import LpsphError
from lpsph.inputs.registry import style as solver_style
from lpsph.pipeline.plotting import need_runs, pyplot, run_label, subtitle
from lpsph.pipeline.tables import collect
from lpsph.run.snapshots import open_snapshots, snapshot_path

CMAP = "coolwarm"  # diverging, its centre (no error) light grey: visible on white
MAX_ANIMATION_FRAMES = 80


class RunSnapshots:
    """One run's snapshot file, opened once; frames are read on demand (close() when done)."""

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
        self.label = run_label(run)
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


def snap_runs(results, experiment: str, name: str, log=None) -> list[RunSnapshots]:
    """The runs of ``experiment`` that have snapshots, latest per label; one-line error if none."""
    runs = collect(results, experiment, log)
    need_runs(runs, experiment, name)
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
        latest[run_label(r)] = r
    return [RunSnapshots(r) for r in latest.values()]


def frame_times(snaps: list[RunSnapshots], n_default: int = 4) -> list[float]:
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


def _draw(ax, s: RunSnapshots, k, note: str, norm, view: str = "xy", window=None, sized=None):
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


def _mark(ax, s: RunSnapshots):
    """The solver's marker in the panel's lower left corner."""
    st = solver_style(s.solver)
    ax.plot([0.05], [0.08], marker=st["marker"], color=st["color"], transform=ax.transAxes,
            markersize=6, clip_on=False)


def _row_label(ax, s: RunSnapshots, extra: str = ""):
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


def frame_grid(snaps, times, title, views=("xy",), window_of=None, col_titles=None,
               transpose=False):
    """A grid: a row per (run, view), a column per time (transpose: a column per run, a row
    per time, for fig3)."""
    plt = pyplot()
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
    fig.suptitle(f"{title}, {subtitle(runs)}", fontsize=9)
    _size_markers(fig, sized)
    return fig


def ordered(snaps, order):
    """Spec order (the run_index attribute), then by solver and label."""
    return sorted(snaps, key=lambda s: (s.index, order.index(s.solver) if s.solver in order
                                        else 99, s.label))


def write_animation(name: str, results: Path | str = "results", log=None) -> Path:
    """Every snapshot of the runs of experiment ``name`` as an animation (side and top
    view, a column per run): results/figures/NAME.mp4 if ffmpeg is available, else .gif.
    The panels are drawn once; each frame only moves and recolours the particles."""
    plt = pyplot()
    from matplotlib import animation

    snaps = snap_runs(results, name, name, log)
    try:
        snaps = ordered(snaps, ["ilpsph", "lpsph", "pcisph", "wcsph"])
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
            head.set_text(f"{name}: {subtitle(runs)}, t = {times[f]:.3g} s")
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
