"""results/REPORT.md: every table and figure present, the settings, the machine, versions,
and the paper's claims, each marked reproduced / not reproduced / not measured."""

from __future__ import annotations

import math
import os
import platform
import re
import sys
from pathlib import Path

import numpy as np

from lpsph import LpsphError, __version__
from lpsph.pipeline.claims import (  # noqa: F401 (LMAX_ORDER re-exported)
    LMAX_ORDER,
    claims,
    flag_text,
    rests_on_text,
)
from lpsph.pipeline.figures import ANIMATED, FIGURES, write_figure
from lpsph.pipeline.frames import animation_path
from lpsph.pipeline.tables import TABLES, build, collect, fig5_table, to_markdown, write_table

EXPERIMENTS = ("table1", "table2", "table2_3d", "fig2", "fig3", "fig5", "fig5_2d", "fig6",
               "fig7", "fig8", "fig9", "readings", "readings_3d", "readings_protocols")


def _versions() -> str:
    import matplotlib
    import numba
    import pandas
    import xarray

    return (f"lpsph {__version__}, Python {sys.version.split()[0]}, numpy {np.__version__}, "
            f"numba {numba.__version__}, xarray {xarray.__version__}, pandas {pandas.__version__}, "
            f"matplotlib {matplotlib.__version__}")


def _settings(results, log) -> list[str]:
    lines = ["| experiment | variant | runs | scene | t_end [s] | resolution | statuses |",
             "|---|---|---|---|---|---|---|"]
    for e in EXPERIMENTS:
        runs = collect(results, e, log)
        if not runs:
            continue
        st = {}
        for r in runs:
            st[r.attrs["status"]] = st.get(r.attrs["status"], 0) + 1
        lines.append(
            f"| {e} | {'quick' if any(r.quick for r in runs) else 'full'} | {len(runs)} | "
            f"{runs[0].params['scene']} | "
            f"{', '.join(sorted({str(r.params['t_end']) for r in runs}))} | "
            f"{', '.join(sorted({str(r.params['resolution']) for r in runs}))} | "
            f"{', '.join(f'{k} {v}' for k, v in sorted(st.items()))} |")
    return lines


def _validation(results: Path) -> list[str]:
    """The `lpsph validate` tables and figures, when present."""
    vdir = results / "validation"
    out = []
    for name, title in (("hydrostatic", "Validation: hydrostatic pressure"),
                        ("surge_front", "Validation: dam-break surge front (Koshizuka & Oka 1996)"),
                        ("resolution_study", "Validation: resolution study")):
        if (vdir / f"{name}.md").is_file():
            out += [f"## {title}", "", (vdir / f"{name}.md").read_text().strip(), ""]
            if (vdir / f"{name}.png").is_file():
                out += [f"![{name}](validation/{name}.png)", ""]
    return out


def _performance(results: Path) -> list[str]:
    """Run time against error (``lpsph figure pareto``) and scaling, when present."""
    out = []
    for name, title in (("pareto", "Performance: run time against density error"),
                        ("scaling", "Performance: scaling with the particle count")):
        md = results / "tables" / f"{name}.md"
        if md.is_file():
            out += [f"## {title}", "", md.read_text().strip(), ""]
            if (results / "figures" / f"{name}.png").is_file():
                out += [f"![{name}](figures/{name}.png)", ""]
    bench = sorted((results / "bench").glob("*.md")) if (results / "bench").is_dir() else []
    for b in bench:
        out += [f"## Benchmark `{b.stem}`", "", b.read_text().strip(), ""]
    return out


# Why each reading is or is not defensible from the paper's text: argument, not measurement
# (the numbers beside it come from the runs).
DEFENSIBLE = {
    "default": "The derivation's reading: r_j the radius of the ball of volume m/rho*_j (the "
               "paper's eps = 2 r_0 / 3 follows from exactly this ball), the 2D terms integrated "
               "from its eq. 9-10, the summation density, the max error norm, no minimum "
               "iteration count (section 5.2: none for either solver), h = 1.2 dx in 2D and "
               "h = dx in 3D.",
    "particle_radius=rest": "The same ball at the rest volume m/rho0: equal to the default to "
                            "first order, so it cannot change a verdict much; defensible.",
    "particle_radius=half_dx": "Half the spacing, the disc inscribed in a lattice cell: a common "
                               "picture of a particle, but its area is pi/4 of the particle's, "
                               "so the integral of eq. 17 misses part of the source; weakly "
                               "defensible.",
    "particle_radius=h": "The smoothing length as 'the radius of particle j': usual loose "
                         "SPH language, but it integrates each particle's source over a "
                         "ball several times its volume, which eq. 16-17 do not do (the far "
                         "term uses V*_j). Not supported by the derivation; possibly what was "
                         "coded.",
    "particle_radius=support": "The kernel support 2h: overcounts the source by the ratio of "
                               "the support's area or volume to the particle's; the linearised "
                               "correction is unstable at lmax = 0. Not defensible.",
    "lp_form_2d=printed": "The 2D formulas exactly as printed (near: (2 log r - 1) r^2 / 2; far "
                          "with an extra factor rho*_j): negative pressure under compression, "
                          "so the paper's 2D results cannot come from them. Literal, not "
                          "defensible as physics.",
    "green=dirichlet": "Not the paper's (it uses the free-space Phi), but the exact Green's "
                       "function of the local ball with p = 0 on its sphere; a correction of "
                       "the method, not a reading of the text.",
    "density=shepard": "The paper states that it uses the RL96 normalisation (section 3): the "
                       "most defensible departure from our default, which keeps the summation "
                       "for robustness (docs/robustness.md).",
    "error_norm=mean": "The paper's eta is 'the maximally allowed density fluctuation' without "
                       "saying mean or max over particles: defensible.",
    "min_iterations=3": "PCISPH with at least 3 iterations (SP09, SPlisHSPlasH). Section 5.2 "
                        "says the paper does not apply this minimum to either solver, although "
                        "its PCISPH averages (3.35, 2.53) sit near it: contradicted by the text.",
    "h_over_dx=1": "The paper does not state h/dx; 1.0 to 1.5 are all common: defensible.",
    "h_over_dx=1.2": "The paper does not state h/dx; 1.0 to 1.5 are all common: defensible.",
    "h_over_dx=1.5": "The paper does not state h/dx; 1.0 to 1.5 are all common: defensible.",
    "wcsph_dt=paper": "WCSPH held at the time step the paper's Table 2 publishes for it "
                      "(lpsph/data/paper/paper_table2.csv, scaled with dx to the run's resolution: "
                      "the 3D readings run 33k particles, the paper 113k) instead of our BT07 "
                      "adaptive step: "
                      "the paper's own number, so defensible, although the paper's step "
                      "formula (section 5.3) gives a larger step at h = 1.2 dx (docs/physics.md). "
                      "Every speed-up is a ratio to WCSPH's run time, so this reading shows how "
                      "much the speed-up claims rest on WCSPH's step.",
    "table1_dt=paper": "Every Table 1 row at the fixed 5e-4 s that section 5.1 states for "
                       "this comparison (LPSPH without adapting), WCSPH with the sound speed "
                       "that the paper's CFL formula (section 5.3) gives at that step: the "
                       "paper's own protocol, so defensible. Its Table 1 WCSPH (6.36 min) "
                       "costs per step what its Table 2 WCSPH costs at 2.92e-5 s, so it ran "
                       "at about this step with a soft equation of state. A row that cannot "
                       "hold the step is diverged, and its verdicts say so.",
    "table2_dt=paper": "PCISPH and i-LPSPH held at the 1e-3 s of the paper's Table 2 (its dt "
                       "column), where our default caps them there and lets them adapt below: "
                       "the paper's number, so defensible.",
    "error=abs": "Table 1's error read as |rho - rho0| (both signs): the paper's Fig. 3 shows "
                 "under- and over-estimates and it gives no definition; defensible.",
}


# the readings the paper's text supports (DEFENSIBLE: defensible, not weakly or not at all)
SUPPORTED = {"default", "particle_radius=rest", "density=shepard", "error_norm=mean",
             "h_over_dx=1", "h_over_dx=1.2", "h_over_dx=1.5", "error=abs", "wcsph_dt=paper",
             "table1_dt=paper", "table2_dt=paper"}


def supported_by_text(label: str) -> bool:
    """Whether every reading named in label (a reading's label) is one the paper's text
    supports (SUPPORTED)."""
    keys = [k for p in label.split(",") for k in p.split()]
    return all(k in SUPPORTED for k in keys)


def reading_defence(label: str) -> str:
    """The argument from the paper's text for the reading label (DEFENSIBLE; a combination
    joins those of its parts)."""
    parts = [p.strip() for p in label.split(",")]
    keys = [k for p in parts for k in (p.split() if p != "default" else ["default"])]
    if len(keys) > 1:
        keys = [k for k in keys if k != "default"]
    texts = [DEFENSIBLE[k] for k in keys if k in DEFENSIBLE]
    if len(keys) > 1 and all(k in DEFENSIBLE for k in keys):
        return "A combination: " + " ".join(texts)
    return " ".join(texts) or "A combination of the readings above."


def _compact(k: int, row, c=None) -> str:
    """The numbers behind claim k of one readings-table row, short (claims after the seventh:
    the claim's own numbers, c)."""
    if k >= 7:
        return (c.numbers if c is not None else "-").split(" (criterion")[0]
    if k == 0:
        return (f"{_n(row.ilpsph_iterations, '.2f')} vs {_n(row.pcisph_iterations, '.2f')} "
                f"(ratio {_n(row.iteration_ratio, '.2f')}; largest per-step max error "
                f"{_pct(row.ilpsph_error_max_peak_pct)} vs {_pct(row.pcisph_error_max_peak_pct)} "
                f"%, same measured accuracy: {row.same_accuracy})")
    if k in (1, 5):
        t = row.trend_free_kgm3 if k == 1 else row.trend_dirichlet_kgm3
        return f"lmax 0 / h / 2h / 3h / inf: {t} kg/m^3"
    if k == 2:
        lp = ("no complete LPSPH run" if math.isnan(row.lpsph_mean_min_kgm3) else
              f"LPSPH {_n(row.lpsph_mean_min_kgm3, '.3g')}-{_n(row.lpsph_mean_max_kgm3, '.3g')} kg/m^3")
        return f"WCSPH {_n(row.wcsph_mean_kgm3, '.3g')}, {lp}"
    if k == 3:
        return (f"PCISPH {_n(row.speedup_pcisph_2d, '.3g')}, i-LPSPH {_n(row.speedup_ilpsph_2d, '.3g')} "
                f"(WCSPH mean dt {_n(row.wcsph_dt_s_2d, '.3g')} s)")
    if k == 4:
        return (f"PCISPH {_n(row.speedup_pcisph_3d, '.3g')}, i-LPSPH {_n(row.speedup_ilpsph_3d, '.3g')} "
                f"(WCSPH mean dt {_n(row.wcsph_dt_s_3d, '.3g')} s)")
    return (f"{_n(row.ilpsph_iterations_3d, '.2f')} vs {_n(row.pcisph_iterations_3d, '.2f')} "
            f"(ratio {_n(row.iteration_ratio_3d, '.2f')}; largest per-step max error "
            f"{_pct(row.ilpsph_error_max_peak_pct_3d)} vs "
            f"{_pct(row.pcisph_error_max_peak_pct_3d)} %, same measured accuracy: "
            f"{row.same_accuracy_3d})")


def _n(v, fmt: str) -> str:
    """A readings number, or the text that stands in its place ("diverged at t = ...")."""
    return v if isinstance(v, str) else format(float(v), fmt)


def _pct(v) -> str:
    return v if isinstance(v, str) else f"{v:.3g}"


def _rests(c) -> str:
    """What a reading's verdict rests on, when it must be said (claims.flag_text)."""
    return f" ({flag_text(c)})" if c.marked else ""


def _readings(results: Path, log=None) -> list[str]:
    """The section 'How the verdicts depend on the reading', from the readings runs."""
    from lpsph.pipeline.readings import CLAIM_KEYS, SHORT, readings_table, study, write_readings

    st = study(results, log)
    out = ["## How the verdicts depend on the reading", ""]
    if not st:
        return out + ["Not measured: no runs of `experiments/readings.toml` (run `lpsph sweep "
                      "experiments/readings.toml --quick`).", ""]
    write_readings(results, log, st)
    df, _ = readings_table(results, log, st)
    quick = any(r.quick for rd in st for r in rd.runs)
    out += ["Each reading moves one open choice of the paper (or a named combination) away "
            "from our defaults and reruns the Table 1 and Table 2 (2D) rows "
            "(`experiments/readings.toml`) and the Table 2 3D rows at a reduced size "
            "(`experiments/readings_3d.toml`); `lpsph table readings`. The defaults stay those of "
            "the derivation: no reading becomes a default because it reproduces a claim."
            + (" These are the quick runs (coarse and short): the verdicts are indicative "
               "only." if quick else ""), "",
            "| reading | runs complete | runs flagged | " + " | ".join(CLAIM_KEYS) + " | "
            "i-LPSPH / PCISPH iterations 2D | 3D | same measured accuracy 2D | 3D | "
            "kappa/delta 2D | 3D | stable (lmax 0) 2D | 3D | r/dx (r_crit/dx) 2D | 3D |",
            "|---|---|---|" + "---|" * (len(CLAIM_KEYS) + 10)]
    rows = [row for _, row in df.iterrows()]
    for rd, row in zip(st, rows, strict=True):
        v = " | ".join(SHORT[c.verdict] + ("*" if c.marked else "") for c in rd.claims)
        g = row.get
        unrec = f" ({row.runs_not_recorded} not recorded)" if row.runs_not_recorded else ""
        out.append(f"| {rd.label} | {row.complete} of {row.runs} | {row.runs_flagged}{unrec} | "
                   f"{v} | {_n(row.ilpsph_iterations, '.2f')} / "
                   f"{_n(row.pcisph_iterations, '.2f')} | "
                   f"{_n(row.ilpsph_iterations_3d, '.2f')} / "
                   f"{_n(row.pcisph_iterations_3d, '.2f')} | "
                   f"{row.same_accuracy} | {row.same_accuracy_3d} | "
                   f"{row.kappa_over_delta:.3g} | {g('kappa_over_delta_3d', math.nan):.3g} | "
                   f"{row.linear_stable} | {g('linear_stable_3d', '-')} | "
                   f"{row.r_over_dx:.3g} ({row.r_crit_over_dx:.3g}) | "
                   f"{g('r_over_dx_3d', math.nan):.3g} ({g('r_crit_over_dx_3d', math.nan):.3g}) |")
    out += ["", "yes: reproduced, no: not reproduced, -: not measured; *: the verdict rests on "
            "a run with clamp events, stalled steps or steps at max_iterations (or one whose "
            "file does not record them; named below). Full numbers in `tables/readings.md`, "
            "each run with what it rests on in `tables/readings_runs.md`. kappa/delta, "
            "stability and r_crit/dx are computed (`lpsph.solvers.stability`) for the "
            "reading's i-LPSPH correction at lmax 0.", ""]
    for k in range(len(CLAIM_KEYS)):
        claim = st[0].claims[k][0]
        crit = next((m.group(0) for rd in st
                     if (m := re.search(r"criterion[^)]*", rd.claims[k][2]))), "")
        out += [f"**{claim}**" + (f" ({crit})" if crit else ""), ""]
        yes = [(rd, row) for rd, row in zip(st, rows, strict=True)
               if rd.claims[k][1] == "reproduced"]
        no = [(rd, row) for rd, row in zip(st, rows, strict=True)
              if rd.claims[k][1] == "not reproduced"]
        for rd, row in yes:
            part = "" if row.complete == row.runs else \
                f" ({row.complete} of the reading's {row.runs} runs complete)"
            out.append(f"- reproduced under `{rd.label}`: {_compact(k, row, rd.claims[k])}{part}"
                       f"{_rests(rd.claims[k])}")
        if not yes:
            out.append("- reproduced under no reading" + ("" if no else
                                                          " (not measured under any)"))
        else:
            sup = [rd.label for rd, _ in yes if supported_by_text(rd.label)]
            out.append("- of these, readings the paper's text supports: "
                       + (", ".join(f"`{x}`" for x in sup) if sup else "none"))
        if no:
            out.append("- not reproduced under: " + "; ".join(
                f"`{rd.label}` {_compact(k, row, rd.claims[k])}{_rests(rd.claims[k])}"
                for rd, row in no))
        out.append("")
    out += ["### Is each reading defensible from the paper's text?", "",
            "Supported by the text (counted above): " + ", ".join(f"`{k}`" for k in
                                                                 sorted(SUPPORTED)) + ".", ""]
    out += [f"- `{rd.label}`: {reading_defence(rd.label)}" for rd in st]
    out.append("")
    try:
        write_figure("readings", results, log)
        out += ["![readings](figures/readings.png)", "",
                "i-LPSPH's mean iterations per step against its particle radius r/dx (each "
                "particle radius and h/dx reading), PCISPH's mean as horizontal lines and the "
                "linear stability limit of the lmax = 0 correction as dotted vertical lines.",
                ""]
    except LpsphError as e:
        out += [f"Figure not produced: {e}", ""]
    return out


FIGURE_EXPERIMENT = {"fig4": "table1"}  # else the figure's own name


def _fresh(name: str, results: Path) -> bool:
    """The figure's PNG (and animation) exist and are newer than every file of its runs
    (then the report links it without drawing it again)."""
    png = results / "figures" / f"{name}.png"
    runs = [f for f in (results / "runs" / FIGURE_EXPERIMENT.get(name, name)).glob("*")
            if f.suffix in (".nc", ".json")]
    if not png.exists() or not runs or (name in ANIMATED and animation_path(name, results) is None):
        return False
    return png.stat().st_mtime >= max(f.stat().st_mtime for f in runs)


def _tables_section(results: Path, log) -> tuple[dict, list[str]]:
    """The paper's tables that have runs, written to tables/ (None for one without), and their
    report sections."""
    tabs, md = {}, []
    for name in TABLES:
        df, notes = build(name, results, log)
        has = (df.status != "not run").any()
        tabs[name] = df if has else None
        if has:
            write_table(name, results, log)
            md += [f"## {name}", "", to_markdown(df, notes),
                   f"Files: `tables/{name}.csv`, `.md`, `.tex`.", ""]
    return tabs, md


def _figures_section(results: Path, log) -> list[str]:
    """Every figure's section: the picture (made unless fresh), or why it is missing."""
    md = []
    for name in FIGURES:
        try:
            if not _fresh(name, results):
                write_figure(name, results, log)
        except LpsphError as e:
            if log:
                log(f"{name}: {e}")
            md += [f"## {name}", "", f"not produced: {e}", ""]
            continue
        md += [f"## {name}", "", f"![{name}](figures/{name}.png)", ""]
        anim = animation_path(name, results) if name in ANIMATED else None
        if anim is not None:
            md += [f"Animation: [{anim.name}](figures/{anim.name}).", ""]
    return md


def write_report(results: Path | str = "results", log=None) -> Path:
    results = Path(results)
    if not results.is_dir():  # a mistyped folder is bad input, not an empty report
        raise LpsphError(f"results folder {results} not found" if not results.exists()
                         else f"results {results} is not a folder")
    md = ["# lpsph reproduction report",
          "",
          "He et al. 2012, *Local Poisson SPH for Viscous Incompressible Fluids*: our runs "
          "beside the paper's published numbers. Generated by `lpsph report` from the NetCDF "
          "files under `runs/`; rerun it after new sweeps.",
          "",
          "## Machine and versions",
          "",
          f"- platform: {platform.platform()}; processor: {platform.processor() or 'unknown'}; "
          f"cpu count: {os.cpu_count()}",
          f"- versions: {_versions()}",
          "",
          "## Settings",
          "",
          *_settings(results, log),
          ""]
    tabs, sections = _tables_section(results, log)
    md += sections
    md += _figures_section(results, log)
    md += _performance(results)
    md += _validation(results)
    quick = any(r.quick for e in EXPERIMENTS for r in collect(results, e))
    md += ["## The paper's claims", ""]
    if quick:
        md += ["Some runs are the quick variants (short, coarse): the verdicts below are "
               "indicative only.", ""]
    md += ["Each verdict follows its criterion; the last column names the runs it rests on and "
           "flags those with clamp events, stalled steps or steps at max_iterations (or whose "
           "files do not record them). Where a claim compares iterations per step, its numbers "
           "say whether the two solvers reached the same measured accuracy.", "",
           "| claim | verdict | our numbers | rests on |", "|---|---|---|---|"]
    for c in claims(tabs.get("table1"), tabs.get("table2"), fig5_table(results, log)):
        md.append(f"| {c.claim} | **{c.verdict}** | {c.numbers} | {rests_on_text(c)} |")
    md.append("")
    md += _readings(results, log)
    out = results / "REPORT.md"
    results.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(md) + "\n")
    return out
