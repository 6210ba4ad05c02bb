"""What every figure of lpsph draws with: matplotlib on its Agg backend (``pyplot``), each
solver's colour, marker and a line style per curve (``line_style``, from the solver's registry
record), the label and subtitle of a run's curves, the one-line error of a figure without
runs, the closing lines of a panel (``finish_axes``) and the PNG + PDF files
(``save_figure``)."""

from __future__ import annotations

from pathlib import Path

from lpsph import LpsphError
from lpsph.inputs.registry import style as solver_style

LINESTYLES = ["-", "--", "-.", ":", (0, (5, 1)), (0, (3, 1, 1, 1, 1, 1)), (0, (1, 3))]


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def line_style(solver: str, k: int = 0, n: int = 1) -> dict:
    """The plot keywords of curve k of solver (its colour and marker, the k-th line style; a
    marker every n/12 points of a curve of n)."""
    s = solver_style(solver)
    return {"color": s["color"], "marker": s["marker"], "linestyle": LINESTYLES[k % len(LINESTYLES)],
            "markevery": max(n // 12, 1), "markersize": 4, "linewidth": 1.2}


FAILED_LINESTYLE = "--"  # a run that did not complete: dashed, up to where it stopped


def failed(r) -> bool:
    """Whether run r did not complete (diverged, interrupted, ...)."""
    return str(r.attrs.get("status")) != "complete"


def status_label(r) -> str:
    """' (diverged at t = 0.81 s)' for a run that did not complete, else ''."""
    if not failed(r):
        return ""
    t = r.attrs.get("t_final")
    at = f" at t = {float(t):.3g} s" if t is not None else ""
    return f" ({r.attrs.get('status')}{at})"


def series_style(r, solver: str, k: int = 0, n: int = 1) -> dict:
    """line_style, dashed for a run that did not complete."""
    s = line_style(solver, k, n)
    if failed(r):
        s["linestyle"] = FAILED_LINESTYLE
    return s


def limit_to_complete(ax, values_of_complete, axis: str = "y", pad: float = 0.05) -> None:
    """The axis range of the complete runs' values alone (a diverged run's blow-up is left
    out of the range, its curve clipped); nothing without finite values."""
    import numpy as np

    vals = [np.asarray(v, dtype=np.float64) for v in values_of_complete]
    vals = np.concatenate([v[np.isfinite(v)] for v in vals]) if vals else np.zeros(0)
    if not vals.size:
        return
    lo, hi = float(min(vals.min(), 0.0)), float(vals.max())
    span = (hi - lo) or 1.0
    (ax.set_ylim if axis == "y" else ax.set_xlim)(lo, hi + pad * span)


def run_label(r) -> str:
    """A run's label (its file's name without the label attribute)."""
    return str(r.attrs.get("label") or r.path.stem)


def subtitle(runs) -> str:
    """The scene and resolutions of runs, and whether they are the quick variant."""
    q = " (quick variant)" if any(r.quick for r in runs) else ""
    res = ", ".join(sorted({str(r.params["resolution"]) for r in runs}))
    return f"{runs[0].params['scene']}, resolution {res}{q}"


def need_runs(runs, experiment: str, name: str):
    """The one-line error of figure name when experiment has no runs."""
    if not runs:
        raise LpsphError(f"{name}: no runs of experiment {experiment} found; run "
                         f"`lpsph sweep experiments/{experiment}.toml` first")


def save_figure(fig, stem: Path, tight: bool = True) -> list[Path]:
    """Write fig to STEM.png and STEM.pdf (150 dpi) and close it; return the two paths."""
    paths = [stem.with_suffix(".png"), stem.with_suffix(".pdf")]
    if tight:
        fig.tight_layout()
    for p in paths:
        fig.savefig(p, dpi=150)
    pyplot().close(fig)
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
