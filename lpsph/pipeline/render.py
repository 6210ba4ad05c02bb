"""Pictures of particle snapshots (matplotlib, Agg): fluid particles coloured by the signed
density error (rho - rho0)/rho0 on a diverging colormap, walls grey.

2D runs: all particles. 3D runs: a mid-plane slice |z - z_mid| < dx (top row) and the
projection of all particles onto the x-y plane, nearest (largest z) drawn last (bottom row).
Several runs are drawn side by side at the frame nearest the requested time. The colour
scale is symmetric about 0 and shared, from the largest |error| shown, unless vmin/vmax fix it.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from lpsph import LpsphError
from lpsph.run.snapshots import open_snapshots

CMAP = "RdBu_r"


def _frame(path: Path, t: float) -> dict:
    ds = open_snapshots(path)
    try:
        times = ds.time.values.astype(np.float64)
        tol = 1e-9 + 1e-6 * max(abs(times[-1]), abs(t))
        if not (times[0] - tol <= t <= times[-1] + tol):
            raise LpsphError(f"time {t:g} s is outside the frames of {path} "
                             f"({times[0]:g} to {times[-1]:g} s)")
        k = int(np.argmin(np.abs(times - t)))
        fr = ds.isel(frame=k)
        a = ds.attrs
        x = fr.position.values.astype(np.float64)
        err = fr.density_error.values.astype(np.float64)
        ok = np.isfinite(x).all(axis=1) & np.isfinite(err)
        xb = (ds.boundary_position.values.astype(np.float64) if "boundary_position" in ds
              else np.zeros((0, x.shape[1])))
        dom_lo = np.atleast_1d(np.asarray(a.get("domain_lo", np.nan), dtype=np.float64))
        dom_hi = np.atleast_1d(np.asarray(a.get("domain_hi", np.nan), dtype=np.float64))
        return dict(path=path, t=float(times[k]), x=x[ok], err=err[ok], xb=xb,
                    dim=x.shape[1], dx=float(a.get("dx", np.nan)),
                    label=f"{a.get('scene', path.name)} {a.get('solver', '')}".strip(),
                    dom_lo=dom_lo, dom_hi=dom_hi)
    finally:
        ds.close()


def _limits(f: dict):
    pts = [f["x"][:, :2]] + ([f["xb"][:, :2]] if f["xb"].shape[0] else [])
    allp = np.concatenate(pts)
    if allp.shape[0] == 0:
        return (-1.0, 1.0), (0.0, 1.0)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.02 * float(max(hi - lo)) + (f["dx"] if math.isfinite(f["dx"]) else 0.0)
    return (lo[0] - pad, hi[0] + pad), (lo[1] - pad, hi[1] + pad)


def _colour_norm(frames: list[dict], vmin: float | None, vmax: float | None):
    """The shared colour scale: symmetric about 0 from the largest |error| shown, unless
    vmin/vmax fix it (one of them given: the other is its mirror)."""
    from matplotlib.colors import Normalize

    if vmin is None and vmax is None:
        a = max((float(np.abs(f["err"]).max()) for f in frames if f["err"].size), default=0.0)
        a = a if a > 0 else 1e-3
        vmin, vmax = -a, a
    elif vmin is None:
        vmin = -abs(vmax)
    elif vmax is None:
        vmax = abs(vmin)
    if not vmin < vmax:
        raise LpsphError(f"--vmin ({vmin:g}) must be below --vmax ({vmax:g})")
    return Normalize(vmin=vmin, vmax=vmax)


def _views(f: dict) -> list[tuple]:
    """The panels of one frame, top to bottom: (title, fluid selection, wall selection, draw
    order or None). 2D: all particles; 3D: the mid-plane slice |z - z_mid| < dx, then the
    projection along z with the nearest (largest z) last."""
    if f["dim"] == 2:
        return [("", np.ones(f["x"].shape[0], bool), np.ones(f["xb"].shape[0], bool), None)]
    lo, hi = f["dom_lo"], f["dom_hi"]
    if lo.size == 3 and np.isfinite(lo[2]) and np.isfinite(hi[2]):
        zmid = 0.5 * (lo[2] + hi[2])
    else:
        zmid = float(np.median(f["x"][:, 2])) if f["x"].size else 0.0
    dz = f["dx"] if math.isfinite(f["dx"]) else 0.0
    return [(f"slice |z - {zmid:.3g}| < dx", np.abs(f["x"][:, 2] - zmid) < dz,
             np.abs(f["xb"][:, 2] - zmid) < dz, None),
            ("projection along z", np.ones(f["x"].shape[0], bool),
             np.zeros(f["xb"].shape[0], bool), np.argsort(f["x"][:, 2]))]


def _draw_view(ax, f: dict, view: tuple, norm, limits, sized: list):
    """One panel of frame f (walls grey, fluid coloured by its density error); returns the
    fluid's scatter. sized gets (scatter, axis, spacing) for each scatter drawn."""
    title, sel, selb, order = view
    xs, es = f["x"][sel], f["err"][sel]
    if order is not None:
        xs, es = f["x"][order], f["err"][order]
    if selb.any():
        sb = ax.scatter(f["xb"][selb, 0], f["xb"][selb, 1], s=1, c="0.6", marker="s",
                        linewidths=0)
        sized.append((sb, ax, f["dx"]))
    sc = ax.scatter(xs[:, 0], xs[:, 1], s=1, c=es, cmap=CMAP, norm=norm, marker="o",
                    linewidths=0)
    sized.append((sc, ax, f["dx"]))
    xl, yl = limits
    ax.set_xlim(*xl)
    ax.set_ylim(*yl)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    head = f"{f['label']}, t = {f['t']:.4g} s"
    ax.set_title(head + (f"\n{title}" if title else ""), fontsize=9)
    return sc


def _size_markers(fig, sized: list, dpi: int) -> None:
    """Markers one particle spacing across, once the layout is known."""
    fig.canvas.draw()
    for art, ax, dx in sized:
        bb = ax.get_window_extent()
        xr = ax.get_xlim()
        ppm = bb.width / max(xr[1] - xr[0], 1e-12)  # pixels per metre
        d = dx if math.isfinite(dx) else 0.0
        art.set_sizes([max((d * ppm * 72.0 / dpi) ** 2, 0.05)])


def _save_png(fig, out: Path, dpi: int) -> None:
    """fig as the PNG out, through a temporary name (one-line error if it cannot be written)."""
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_name(out.name + ".tmp.png")
        fig.savefig(tmp, dpi=dpi, format="png")
        tmp.replace(out)
    except OSError as e:
        raise LpsphError(f"cannot write {out}: {e.strerror or e}") from None


def _checked(paths, out, width_px: int, height_px: int) -> tuple[list[Path], Path]:
    paths = [Path(p) for p in paths]
    if not paths:
        raise LpsphError("render needs at least one snapshot file")
    if width_px < 16 or height_px < 16:
        raise LpsphError("the picture must be at least 16 x 16 pixels")
    out = Path(out)
    if out.suffix.lower() != ".png":
        raise LpsphError(f"render writes PNG; give an output ending in .png, got {out}")
    return paths, out


def render(paths, time: float, out: Path | str, vmin: float | None = None,
           vmax: float | None = None, width_px: int = 1600, height_px: int = 900,
           dpi: int = 100) -> Path:
    """Draw the snapshot files ``paths`` at ``time`` [s] side by side into a PNG ``out``."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    paths, out = _checked(paths, out, width_px, height_px)
    frames = [_frame(p, float(time)) for p in paths]
    norm = _colour_norm(frames, vmin, vmax)

    nrows = 2 if any(f["dim"] == 3 for f in frames) else 1
    fig = Figure(figsize=(width_px / dpi, height_px / dpi), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, len(frames), squeeze=False)
    sized = []  # (scatter, axis, spacing) to size markers to dx once the layout is known
    sm = None
    for j, f in enumerate(frames):
        limits = _limits(f)
        views = _views(f)
        for i in range(nrows):
            if i >= len(views):
                axes[i][j].set_axis_off()
                continue
            sm = _draw_view(axes[i][j], f, views[i], norm, limits, sized)
    if sm is not None:
        fig.colorbar(sm, ax=axes.ravel().tolist(), label="density error (rho - rho0)/rho0",
                     shrink=0.8)
    _size_markers(fig, sized, dpi)
    _save_png(fig, out, dpi)
    return out
