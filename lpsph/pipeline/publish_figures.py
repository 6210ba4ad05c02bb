"""The published page's sections with figures: Figs. 2 to 9 (each after what the paper's
figure shows, in words, with what its runs rest on), the readings, the validation and the
performance (Pareto and peers)."""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import pandas as pd

from lpsph import LpsphError
from lpsph.inputs.paper import PAPER_DIR
from lpsph.pipeline.figure_files import figure_png, fit_png
from lpsph.pipeline.figure_runs import FIGURE_RUNS_NOTE, FIGURE_RUNS_WHAT, figure_runs
from lpsph.pipeline.markdown import Page, count_statuses, markdown_to_frame, not_run
from lpsph.pipeline.publish_catalogue import newest_record
from lpsph.pipeline.tables import collect, to_markdown

FIGURE_STATEMENTS = PAPER_DIR / "figures.toml"
VALIDATION = (("verification_goals", "Each verification case's error against its goal"),
              ("work_precision", "Work–precision: run time against the true error"),
              ("hydrostatic", "Hydrostatic pressure"),
              ("surge_front", "Dam-break surge front against Koshizuka & Oka (1996)"),
              ("resolution_study", "Resolution study"))


def figure_statements() -> dict:
    """What each of the paper's figures shows ({fig: {caption, section, scene, shows}})."""
    with open(FIGURE_STATEMENTS, "rb") as fh:
        return tomllib.load(fh)


def _makers() -> dict:
    from lpsph.pipeline import figures

    return {**{n: getattr(figures, n) for n in figures.FIGURES},
            "readings": figures.readings_figure}


def section_figures(page: Page, results: Path, log) -> None:
    from lpsph.pipeline.figures import FIGURES, FRAME_FIGURES
    from lpsph.pipeline.report import FIGURE_EXPERIMENT

    said = figure_statements()
    makers = _makers()
    page.add("## Figures 2 to 9", "",
             "Each of the paper's figures in words (its figures are not in the repository; "
             "`lpsph/data/paper/figures.toml`), then ours from the runs of the spec of the "
             f"same name (Fig. 4: of `table1`). Below each figure, {FIGURE_RUNS_WHAT}: "
             + FIGURE_RUNS_NOTE, "")
    behind = []
    for name in FIGURES:
        s = said.get(name)
        spec = FIGURE_EXPERIMENT.get(name, name)
        if s is not None:
            page.add(f"### Fig. {name[3:]}", "",
                     f"**The paper's figure** (section {s['section']}; {s['scene']}): "
                     f"*{s['caption']}* {s['shows']}", "")
        else:  # a further figure of ours (e.g. fig5_2d: Fig. 5's measurement on another scene)
            page.add(f"### Further figure `{name}`", "",
                     f"**Not a figure of the paper**: `experiments/{spec}.toml` beyond the "
                     "paper's figures.", "")
        runs = collect(results, spec, log)
        if not runs:
            page.add(not_run(spec), "")
            continue
        scenes = sorted({str(r.params["scene"]) for r in runs})
        page.add(f"**Ours** (`experiments/{spec}.toml`, "
                 + ("quick variant" if any(r.quick for r in runs) else "full spec")
                 + f"; scene {', '.join(scenes)}; {len(runs)} runs, "
                 + count_statuses(str(r.attrs["status"]) for r in runs) + "):", "")
        try:
            fig = makers[name](results, log)
        except LpsphError as e:
            page.add(f"not produced: {e}", "")
        else:
            page.figure(name, figure_png(fig, name, name not in FRAME_FIGURES, page.figure_limit),
                        f"{name}, ours")
        df = figure_runs(runs)
        page.add(to_markdown(df, []).rstrip("\n"), "")
        behind.append(df.assign(figure=name))
    if behind:
        page.csv("figure_runs", pd.concat(behind, ignore_index=True),
                 [f"For each figure, {FIGURE_RUNS_WHAT}: {FIGURE_RUNS_NOTE}"])
        page.add("CSV of these tables: [figure_runs.csv](figure_runs.csv)", "")
    page.add("Animations of Figs. 8 and 9 stay out of the repository: `lpsph figure fig8 "
             "--results RESULTS` (and `fig9`) writes `RESULTS/figures/fig8.mp4` (`.gif` "
             "without ffmpeg) from the same runs' snapshots, RESULTS being the results folder "
             "this page was published from.", "")


def section_readings(page: Page, results: Path, ran: dict, log, st=None) -> None:
    """The readings study (st: its ``readings.study``, if already made): the verdicts per
    reading first, the full table (readings.csv) folded below, the figure, and whether each
    reading is defensible from the paper's text."""
    from lpsph.pipeline.readings import readings_table
    from lpsph.pipeline.report import SUPPORTED, reading_defence, supported_by_text

    page.add("## How the verdicts depend on the reading", "")
    try:
        df, notes = readings_table(results, log, st)
    except LpsphError:
        page.add(not_run("readings", "nor of `experiments/readings_3d.toml`"), "")
        return
    for spec in ("readings", "readings_3d", "readings_protocols"):
        if not ran[spec]:
            page.add(not_run(spec), "")
    page.add("Each reading moves one open choice of the paper (or a named combination) away "
             "from our defaults and reruns the Table 1 and Table 2 rows under it "
             "(`experiments/readings.toml`, `readings_3d.toml`; the paper's fixed time steps: "
             "`readings_protocols.toml`); one row per reading "
             "(`lpsph.pipeline.readings`).", "")
    verdicts = [c for c in df.columns if c.startswith("claim_")]
    short = df[["reading", "runs", "complete", *verdicts]].assign(
        supported=["yes" if supported_by_text(x) else "no" for x in df["reading"]])
    page.add("### The verdicts under each reading", "",
             to_markdown(short, [notes[1], "supported: whether the paper's text supports "
                                 "the reading (below)."]).rstrip("\n"), "",
             "### The numbers behind them", "", "<details><summary>the readings table, "
             f"{len(df.columns)} columns</summary>", "")
    page.table("readings", df, notes)
    page.add("</details>", "")
    try:
        fig = _makers()["readings"](results, log)
        page.figure("readings", figure_png(fig, "readings", True, page.figure_limit), "readings")
    except LpsphError as e:
        page.add(f"Figure not produced: {e}", "")
    page.add('### <a id="iterations-against-the-gain"></a>Iterations against the gain', "",
             "i-LPSPH's mean iterations per step against the linear gain kappa/delta of its "
             "correction, one point per reading, the paper's number as a line "
             "(`lpsph figure iterations_vs_gain`).", "")
    try:
        from lpsph.pipeline.figures import iterations_vs_gain

        fig = iterations_vs_gain(results, log, st)
        page.figure("iterations_vs_gain", figure_png(fig, "iterations_vs_gain", True,
                                                     page.figure_limit), "iterations_vs_gain")
    except LpsphError as e:
        page.add(f"Figure not produced: {e}", "")
    page.add("### Is each reading defensible from the paper's text?", "",
             "Supported by the text: " + ", ".join(f"`{k}`" for k in sorted(SUPPORTED)) + ".",
             "")
    defence = pd.DataFrame({"reading": df["reading"],
                            "supported_by_the_text": ["yes" if supported_by_text(x) else "no"
                                                      for x in df["reading"]],
                            "argument": [reading_defence(x) for x in df["reading"]]})
    page.add(*[f"- `{r.reading}` ({'supported' if r.supported_by_the_text == 'yes' else 'not supported'}"
               f" by the text): {r.argument}" for r in defence.itertuples(index=False)], "")
    page.csv("readings_defensible", defence, ["Is each reading defensible from the paper's "
                                              "text (lpsph.pipeline.report.DEFENSIBLE)."])
    page.add("CSV: [readings_defensible.csv](readings_defensible.csv)", "")


def section_validation(page: Page, results: Path) -> None:
    vdir = results / "validation"
    page.add("## Validation", "")
    known = [n for n, _ in VALIDATION]
    others = sorted(p.stem for p in vdir.glob("*.md") if p.stem not in known) \
        if vdir.is_dir() else []
    titles = dict(VALIDATION)
    for name in known + others:
        page.add(f"### {titles.get(name, name.replace('_', ' ').capitalize())}", "")
        md = vdir / f"{name}.md"
        if not md.is_file():
            page.add(f"**not run**: no `validation/{name}.md` in the results folder "
                     "(`lpsph validate --study resolution` writes it).", "")
            continue
        page.add(md.read_text().strip(), "")
        # NAME.csv and NAME_*.csv (hydrostatic_summary), not the time series (*_series) and
        # not the tables of another section (NAME_x.csv beside its own NAME_x.md)
        csvs = sorted(p for p in vdir.glob(f"{name}*.csv")
                      if p.stem == name or (p.stem.startswith(name + "_")
                                            and not p.stem.endswith("_series")
                                            and p.stem not in known + others))
        for p in csvs:
            page.csvs[f"validation_{p.stem}"] = p.read_text()
        if csvs:
            page.add("CSV: " + ", ".join(f"[validation_{p.stem}.csv](validation_{p.stem}.csv)"
                                         for p in csvs), "")
        png = vdir / f"{name}.png"
        if png.is_file():
            page.figure(f"validation_{name}", fit_png(png.read_bytes(), name, page.figure_limit), name)


def section_performance(page: Page, results: Path, ran: dict, records: Path,
                         records_name: str, log) -> None:
    from lpsph.pipeline.perf_figures import pareto, pareto_table

    page.add("## Performance", "", "### Run time against density error (Pareto)", "")
    if ran["pareto"] or ran["pareto_3d"]:
        df, notes = pareto_table(results, log)
        page.add("From the runs of `experiments/pareto.toml` and `pareto_3d.toml` in the "
                 "results folder (`lpsph.pipeline.perf_figures`).", "")
        for spec in ("pareto", "pareto_3d"):
            if not ran[spec]:
                page.add(not_run(spec), "")
        page.table("pareto", df, notes)
        page.figure("pareto", figure_png(pareto(results, log), "pareto", True,
                                       page.figure_limit),
                    "pareto")
    else:
        rec = newest_record(records, "pareto", ".md")
        if rec is None:
            page.add(not_run("pareto", "nor a pareto record in " + records_name), "")
        else:
            text = rec.read_text()
            df = markdown_to_frame(text)
            page.add(f"No Pareto runs in the results folder: the newest committed record, "
                     f"`{records_name}/{rec.name}`, as it is (`make pareto` makes the runs "
                     "and the figure).", "")
            page.add(*[("####" + ln[1:] if ln.startswith("# ") else ln)
                       for ln in text.strip().splitlines()], "")
            if df is not None:
                page.csv("pareto", df, [f"The table of {records_name}/{rec.name}."])
                page.add("CSV: [pareto.csv](pareto.csv)", "")
    section_time_to_solution(page, records, records_name)
    page.add("### Peers: PySPH and SPlisHSPlasH side by side", "")
    local = results / "bench" / "peers.csv"
    if local.is_file():
        df = pd.read_csv(local, dtype=str, keep_default_na=False)
        page.table("peers", df, ["From results/bench/peers.csv (`make bench-peers`); its "
                                 "machine and settings are in results/bench/peers.md."])
        return
    rec = newest_record(records, "peers", ".jsonl")
    if rec is None:
        page.add("**not run**: no results/bench/peers.csv and no peers record in "
                 f"{records_name} (`make bench-peers`).", "")
        return
    lines = [json.loads(ln) for ln in rec.read_text().splitlines() if ln.strip()]
    meta = lines[0].get("meta", {}) if lines else {}
    df = pd.DataFrame([{k: math.nan if v is None else v for k, v in r.items()}
                       for r in lines[1:]])
    page.table("peers", df, [
        f"The newest committed peers record, {records_name}/{rec.name} (`make bench-peers`; "
        "columns as the record holds them: ms per step, error max and mean [1], iterations).",
        "Record: " + "; ".join(f"{k} {meta[k]}" for k in sorted(meta)) + "."])


def section_time_to_solution(page: Page, records: Path, records_name: str) -> None:
    """The newest committed time-to-solution rows of each case, solver and match route
    (``lpsph bench --to-solution``; ``solution.newest_rows``): SPlisHSPlasH's run beside ours
    at the matched eta or dt, per thread count, with the record each line comes from."""
    from lpsph.studies.solution import newest_rows, summary

    page.add("### Time to solution against SPlisHSPlasH", "")
    found = newest_rows(records)
    if not found:
        page.add(f"**not run**: no time_to_solution record in {records_name} "
                 "(`make bench-solution`).", "")
        return
    df = pd.DataFrame([{**row, "record": rec.name} for rec, rows in found
                       for row in summary(rows)], dtype=str)
    page.table("time_to_solution", df, [
        f"From the newest committed records in {records_name} of each case and solver "
        "(`make bench-solution`; the record column): one scene run to its end by each code at "
        "its own adaptive step; ours at the eta, or in a record matched on dt the largest "
        "step, whose measured mean density error matches SPlisHSPlasH's (both measured from "
        "the particle positions with one kernel; docs/time-to-solution.md). Every run, the "
        "match's tries included, is in the records."])
