"""The published page's sections of tables: where the runs were made, the paper's claims,
Tables 1 and 2, the runs spec by spec and what each run cost."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from lpsph.pipeline.figure_files import FIGURE_DPI, MAX_FIGURE_BYTES
from lpsph.pipeline.markdown import Page, count_runs, count_statuses, markdown_table, not_run
from lpsph.pipeline.publish_catalogue import RUN_COLUMNS, VERSION_ATTRS, SpecRuns, variants_text
from lpsph.pipeline.tables import TABLE2_CASES, to_markdown

# the columns of the run-cost table on the page (runs.csv has RUN_COLUMNS)
COST_COLUMNS = ("spec", "run_id", "label", "status", "n_fluid", "t_final_s", "steps", "threads",
                "wall_s", "compile_s", "commit")
CLAIMS_BEGIN, CLAIMS_END = "<!-- claims:begin -->", "<!-- claims:end -->"
CLAIM_COLUMNS = ("claim", "verdict", "our numbers", "rests on", "what the flags do", "runs",
                 "flagged runs", "not recorded")


def claims_frame(t1, t2, t5=None) -> pd.DataFrame:
    """claims() as a DataFrame: the claim, its verdict, our numbers with the criterion, and
    what it rests on (``claims.rests_on_text``: the flags first, then the runs), as the report
    shows them; and the same in parts (the runs, the flagged runs, what some files do not
    record), each list joined with "; "; t5: the 3D iteration runs at the paper's protocol
    (``tables.fig5_table``)."""
    from lpsph.pipeline.claims import claims, flag_effects, rests_on_text

    return pd.DataFrame([{"claim": c.claim, "verdict": c.verdict, "our numbers": c.numbers,
                          "rests on": rests_on_text(c), "what the flags do": flag_effects(c),
                          "runs": "; ".join(c.rests_on),
                          "flagged runs": "; ".join(c.flagged),
                          "not recorded": "; ".join(c.not_recorded)}
                         for c in claims(t1, t2, t5)], columns=CLAIM_COLUMNS)


def section_provenance(page: Page, used: list[SpecRuns], vrows: list[dict]) -> None:
    """Where the runs were made: how many files, their commits, machines and versions, how
    the figures were drawn and encoded, and which variant the runs are."""
    import matplotlib
    import PIL

    limit = MAX_FIGURE_BYTES if page.figure_limit is None else page.figure_limit
    rows = [r for s in used for r in s.rows] + vrows
    files = [r for r in rows if r["status"] not in ("not run", "failed", "unreadable")]
    page.add("## Where the runs were made", "")
    if not files:
        page.add("No run files in the results folder: every spec below is **not run**.", "")
    versions = "; ".join(
        f"{name} " + (" / ".join(sorted({r["_versions"][key] for r in files
                                          if r["_versions"].get(key)})) or "not recorded")
        for name, key in VERSION_ATTRS)
    page.add(f"- run files read: {len(files)}"
             + (f" ({count_statuses(r['status'] for r in files)})" if files else ""),
             "- commit the runs were made at (the run files' `lpsph_commit`): "
             + (count_runs(r["commit"] for r in files) or "-"),
             "- machine (the run files' `machine`): "
             + (count_runs(r["machine"] for r in files) or "-"),
             "- versions (the run files' attributes): " + (versions if files else "-"),
             f"- figures drawn with matplotlib {matplotlib.__version__} and encoded with Pillow "
             f"{PIL.__version__} at {FIGURE_DPI} dpi (with 256 colours, and smaller, where a "
             f"figure would exceed {limit / 1000:g} kB)",
             "- variant: " + variants_text(used), "")


def section_specs(page: Page, used: list[SpecRuns]) -> None:
    """The runs spec by spec: how many of each spec's runs have a file, how they ended, and
    the wall time they took (specs.csv)."""
    page.add("## The runs, spec by spec", "")
    rows = []
    for s in used:
        st: dict[str, int] = {}
        for r in s.rows:
            st[r["status"]] = st.get(r["status"], 0) + 1
        in_spec = [r for r in s.rows if r["in_current_spec"] == "yes"]
        extra = len(s.rows) - len(in_spec)
        wall = sum(r["wall_s"] for r in s.rows if not math.isnan(r["wall_s"]))
        ran = [r for r in s.rows if r["status"] not in ("not run",)]
        rows.append({
            "spec": s.spec,
            "variant": ("-" if not ran else "quick" if s.quick else "full"),
            "runs_in_spec": len(in_spec) if s.spec_found else math.nan,
            "not_run": sum(r["status"] == "not run" for r in in_spec),
            "complete": st.get("complete", 0), "diverged": st.get("diverged", 0),
            "interrupted": st.get("interrupted", 0), "failed": st.get("failed", 0),
            "files_not_in_current_spec": extra,
            "wall_h": wall / 3600.0 if ran else math.nan,
            "state": ("not run" if not ran else "complete" if not any(
                r["status"] == "not run" for r in in_spec) else "partly run")})
    df = pd.DataFrame(rows)
    page.table("specs", df, [
        "One row per spec the page draws on: its runs (the full variant when any full run "
        "is in the results folder, else the quick one), how many of them have a file and "
        "how each ended; not run: no file. files_not_in_current_spec: run files of the "
        "spec's folder whose run id the current spec does not produce (another version of "
        "the spec, or runs made with --set); the tables and figures still read them.",
        "wall_h: the run files' wall time, summed [h]; each run's cost is in runs.csv "
        "(section 'What each run cost')."])


def section_claims(page: Page, t1, t2, variant: str, t5=None) -> pd.DataFrame:
    """The paper's claims in full (the appendix the article's summary links to, one anchor
    per claim: ``publish_article.claim_anchor``), and claims.csv; t1: Table 1 read with the
    article's density error (``publish_article.LEAD_ERROR``); returns claims_frame(t1, t2)."""
    from lpsph.pipeline.publish_article import claim_anchor

    df = claims_frame(t1, t2, t5)
    page.add("## The paper's claims in full", "",
             "Each claim of the paper we check, its verdict on these runs (reproduced, not "
             "reproduced, not measured) and what the verdict rests on: our numbers and the "
             "criterion (`lpsph.pipeline.claims`, read from Table 1 as the article reads it, "
             "|rho - rho0| / rho0, and Table 2, below), the flagged runs first.", "",
             f"Runs: {variant}.", "")
    head = list(CLAIM_COLUMNS[:5])  # (the CSV has the runs and flags apart as well)
    rows = [[(f"**{v}**" if c == "verdict" else v) for c, v in zip(head, r, strict=True)]
            for r in df[head].itertuples(index=False)]
    for k, r in enumerate(rows):
        r[0] = f'<a id="{claim_anchor(k)}"></a>{k + 1}. {r[0]}'
    page.add(*markdown_table(rows, head), "", "CSV: [claims.csv](claims.csv)", "")
    page.csv("claims", df, ["The paper's claims: verdict and what it rests on "
                            "(lpsph.pipeline.claims; Table 1 read as |rho - rho0|/rho0)."])
    return df


def section_tables(page: Page, results: Path, log, lead: str = "abs") -> tuple:
    """Table 1 (read with the compression error, and with the density error ``lead`` the
    claims read), Table 2 per case, the paper's numbers beside ours, and the 3D iteration
    runs at the paper's protocol (Fig. 5's 4 s); returns Table 1 read with lead, Table 2 and
    those runs as claims() takes them (ran_table; None for runs not made)."""
    from lpsph.pipeline.tables import fig5_table, table1, table2

    t1, n1 = table1(results, log)
    page.add("## Table 1: density error against lmax (2D dam break)", "")
    if not (t1.status != "not run").any():
        page.add(not_run("table1", "the paper's numbers alone below"), "")
    page.table("table1", t1, n1)
    tl, nl = table1(results, log, error=lead)
    page.add(f"### Table 1 read with the error the claims read (`--error {lead}`)", "",
             "The same runs; mean_kgm3 and std_kgm3 of the error the article leads with "
             "(the claims of Table 1 read these columns).", "")
    page.table(f"table1_{lead}", tl[["method", "lmax", "redistance", "green",
                                     "paper_mean_kgm3", "mean_kgm3", "paper_std_kgm3",
                                     "std_kgm3", "status", "run_id"]], nl[:3])
    t2, n2 = table2(results, log)
    for case, spec in TABLE2_CASES.items():
        d = t2[t2.case == case].reset_index(drop=True)
        page.add(f"## Table 2: {case}", "")
        if not (d.status != "not run").any():
            page.add(not_run(spec, "the paper's numbers alone below"), "")
        page.table(spec, d, n2)
    t5 = fig5_table(results, log)
    page.add("## The 3D iterations at the paper's protocol (Fig. 5: 4 s of the water drop)", "",
             "The paper's 3D iteration numbers (1.47 and 2.53) are \"after 4 s of simulation\" "
             "(section 5.2); its Table 2 repeats them. The claims on them read these runs "
             "(`experiments/fig5.toml`), not the 2 s Table 2 runs above.", "")
    if t5 is None:
        page.add(not_run("fig5", "the claims on the 3D iterations are not measured"), "")
    else:
        page.table("fig5_iterations", t5, n2[:1] + n2[-3:])
    return ran_table(tl), ran_table(t2), t5


def ran_table(df: pd.DataFrame) -> pd.DataFrame | None:
    """The table as claims() takes it: None when none of its rows ran."""
    return df if (df.status != "not run").any() else None


def section_cost(page: Page, used: list[SpecRuns], vrows: list[dict]) -> None:
    """What each run cost: one row per run of the specs and of `lpsph validate` (runs.csv)."""
    rows = [r for s in used for r in s.rows] + vrows
    page.add("## What each run cost", "",
             "Every run of every spec above and of `lpsph validate`: status, particles, "
             "simulated time reached, steps, threads and wall time, from the run files' "
             "attributes (`benchmarks/paper_cost.py summary` writes the same as a record).", "")
    df = pd.DataFrame(rows, columns=list(RUN_COLUMNS))
    notes = ["One row per run: wall_s is the run's wall time [s] on the machine named in its "
             "file, compile_s the part of it spent in numba's compiler (compiling, or loading "
             "the cached kernels; - for a file that predates the attribute); threads: the most "
             "used count (mode)."]
    page.add(f"{len(df)} runs; on this page {', '.join(COST_COLUMNS)}; runs.csv has every "
             "column (" + ", ".join(RUN_COLUMNS) + ").", "")
    page.add(to_markdown(df[list(COST_COLUMNS)], notes).rstrip("\n"), "",
             "CSV: [runs.csv](runs.csv)", "")
    page.csv("runs", df, notes)
    gone = df[df.status.isin(("diverged", "failed", "interrupted"))]
    if len(gone):
        page.add("### Runs that did not complete", "",
                 *[f"- `{r.spec}` {r.label} [{r.run_id}]: {r.status}, {r.reason or '-'}"
                   for r in gone.itertuples(index=False)], "")
