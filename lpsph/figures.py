"""The paper's figures from our runs (NetCDF only), as PNG and PDF in results/figures/.

Each solver has one colour and one marker in every figure (SOLVER_STYLE).
fig4: density error [kg/m^3] over time, WCSPH and LPSPH for each lmax (experiment table1).
fig5: pressure iterations per step over time, PCISPH vs i-LPSPH (experiment fig5).
fig6: density error against iteration inside the first traced step, eta drawn (fig6).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import LpsphError
from .tables import collect

SOLVER_STYLE = {
    "wcsph": {"color": "#333333", "marker": "s", "name": "WCSPH"},
    "pcisph": {"color": "#1f77b4", "marker": "o", "name": "PCISPH"},
    "lpsph": {"color": "#d62728", "marker": "^", "name": "LPSPH"},
    "ilpsph": {"color": "#2ca02c", "marker": "D", "name": "i-LPSPH"},
}
LINESTYLES = ["-", "--", "-.", ":", (0, (5, 1)), (0, (3, 1, 1, 1, 1, 1)), (0, (1, 3))]
FIGURES = ("fig4", "fig5", "fig6")
NEEDS_SNAPSHOTS = ("fig2", "fig3", "fig7", "fig8", "fig9")


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _style(solver: str, k: int = 0, n: int = 1) -> dict:
    s = SOLVER_STYLE.get(solver, {"color": "grey", "marker": "x"})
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
    ax.set_xlabel("time [s]")
    ax.set_ylabel("mean density error [kg/m$^3$]")
    ax.set_title("Fig. 4: density error over time, " + _subtitle(runs), fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return fig


def fig5(results, log=None):
    runs = collect(results, "fig5", log)
    _need(runs, "fig5", "fig5")
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for k, r in enumerate(sorted(runs, key=lambda r: r.params["solver"])):
        t = r.ds["time"].values
        it = r.ds["iterations"].values
        s = r.params["solver"]
        name = SOLVER_STYLE.get(s, {}).get("name", s)
        ax.plot(t, it, label=f"{name} (mean {np.mean(it):.2f})" if it.size else name,
                **_style(s, k, t.size))
    ax.set_xlabel("time [s]")
    ax.set_ylabel("pressure iterations per step")
    ax.set_title("Fig. 5: iterations per step, " + _subtitle(runs), fontsize=9)
    ax.legend(fontsize=8)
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
            name = SOLVER_STYLE.get(s, {}).get("name", s)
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


def write_figure(name: str, results: Path | str = "results", log=None) -> list[Path]:
    """Write results/figures/NAME.png and .pdf; return the paths."""
    if name in NEEDS_SNAPSHOTS:
        raise LpsphError(f"{name} needs particle snapshots, which the recorder does not write "
                         f"yet: not available yet")
    makers = {"fig4": fig4, "fig5": fig5, "fig6": fig6}
    if name not in makers:
        raise LpsphError(f"unknown figure {name!r}; choose from "
                         f"{', '.join(FIGURES + NEEDS_SNAPSHOTS)}")
    fig = makers[name](results, log)
    d = Path(results) / "figures"
    d.mkdir(parents=True, exist_ok=True)
    paths = [d / f"{name}.png", d / f"{name}.pdf"]
    fig.tight_layout()
    for p in paths:
        fig.savefig(p, dpi=150)
    _plt().close(fig)
    return paths
