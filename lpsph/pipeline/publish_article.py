"""The published page as an article (``lpsph.pipeline.publish`` writes it as DIR/README.md):
the abstract, the summary table (one row a claim), the departures from the paper, how sure
we are, at most ``MAX_MAIN_FIGURES`` figures and the links to the appendix pages beside it
(``APPENDICES``), which hold the details.

Every sentence is built from the claims (``lpsph.pipeline.claims``) on the page's Tables 1
and 2, the readings study (``lpsph.pipeline.readings``, ``report.supported_by_text``) and the
run files' attributes; no number is typed in here. One density-error convention leads:
``LEAD_ERROR`` (|rho - rho0| / rho0, the time mean of the per-step mean over the fluid
particles, in % of rho0); the others (kg/m^3, compression only) are in the appendix tables.
A number that rests on a diverged run is never shown as a result: it reads "diverged".
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from lpsph.pipeline.markdown import Page, cell, count_runs, count_statuses, markdown_table

# the density error the page leads with (tables.ERRORS key): both signs, as the paper's
# Fig. 3 and its "density fluctuation" suggest (docs/publish.md)
LEAD_ERROR = "abs"
LEAD_ERROR_TEXT = ("the mean relative density error |rho - rho0| / rho0 (time mean of the "
                   "per-step mean over the fluid particles) in % of rho0")
MAX_MAIN_FIGURES = 3
# the figures the article shows, in this order of preference, where drawn (the others are in
# figures.md)
MAIN_FIGURES = ("fig5", "fig5_2d", "pareto", "readings", "fig4", "fig2")
APPENDICES = (("tables", "Tables 1 and 2, and each claim in full"),
              ("figures", "Figures 2 to 9, each with what its runs rest on"),
              ("readings", "The readings study: the verdicts under each reading of the paper"),
              ("validation", "Verification and validation: each case against its goal, "
               "work–precision, hydrostatics, surge front, convergence"),
              ("performance", "Performance: run time against density error, peers"),
              ("runs", "The runs: where they were made, spec by spec, and what each cost"))
MAX_MAIN_BYTES = 20_000  # [B] README.md, the article
MAX_APPENDIX_BYTES = 60_000  # [B] each appendix page
SUMMARY_COLUMNS = ("claim", "paper", "ours", "verdict", "why", "every defensible reading",
                   "details")
DIVERGED = "diverged"


@dataclass
class Article:
    """What the article is built from: the claims (on Table 1 read with LEAD_ERROR, and Table
    2), the tables, the lead error of each Table 1 run ({run_id: %}), the readings study
    (list of readings.Reading), the runs of each spec (publish_catalogue.SpecRuns), the
    validation runs and the page's figures."""

    claims: list
    t1: pd.DataFrame | None  # Table 1 read with LEAD_ERROR (None: not run)
    t2: pd.DataFrame | None
    lead_pct: dict
    study: list
    used: list
    vrows: list
    variant: str
    rho0_paper: float  # [kg/m^3] the rest density the paper's unitless numbers are read at
    figures: dict = field(default_factory=dict)  # name -> alt text, of figures drawn
    t5: pd.DataFrame | None = None  # the 3D iteration runs at the paper's protocol (fig5)
    goals: pd.DataFrame | None = None  # validation/verification_goals.csv (None: not run)


def claim_anchor(k: int) -> str:
    return f"claim-{k + 1}"


def _num(v) -> bool:
    return isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool) \
        and math.isfinite(float(v))


def _g(v, fmt: str = ".3g") -> str:
    return format(float(v), fmt) if _num(v) else "-"


def _row(t2, case: str, method: str):
    if t2 is None:
        return None
    sel = t2[(t2.case == case) & (t2.method == method)]
    return sel.iloc[0] if len(sel) else None


def _status(row) -> str:
    return "not run" if row is None else str(row["status"])


def _criterion(c) -> str:
    m = re.search(r"criterion[^)]*", c.numbers)
    return m.group(0) if m else ""


def _trend_rows(t1, green: str) -> list:
    from lpsph.pipeline.claims import trend_rows

    return trend_rows(t1, green)[0] if t1 is not None else []


# -- each claim: the paper's number, ours, the reason in one line ------------------------------

def _paper_pct(a: Article, v) -> str:
    """A paper's Table 1 number (no unit stated) as printed and read as kg/m^3 in %."""
    return f"{_g(v, '.4g')} ({_g(100.0 * float(v) / a.rho0_paper)} %)" if _num(v) else "-"


def _failed(rows) -> str:
    """How the first row whose run did not complete reads in place of a number: "diverged
    at t = 0.81 s: reason" (tables.failed_text), with its method where rows are several."""
    from lpsph.pipeline.tables import failed_text

    bad = [r for r in rows if r is not None and failed_text(r)]
    if not bad:
        return ""
    text = failed_text(bad[0])
    return text if len(rows) == 1 else f"{bad[0]['method']} {text}"


def _ours_pct(a: Article, row) -> str:
    if row is None or row["status"] == "not run":
        return "not run"
    if row["status"] != "complete":
        return _failed([row])
    v = a.lead_pct.get(str(row.get("run_id", "")), math.nan)
    return f"{_g(v)} %" if _num(v) else "-"


def _iterations(a: Article, case: str, table=None):
    """The iteration claim's numbers on Table 2 (or on table: the 3D runs at the paper's
    protocol, Article.t5; none there: not run)."""
    t = a.t2 if table is None else table
    rows = [_row(t, case, m) for m in ("i-LPSPH", "PCISPH")]
    if table is None and case == "water_drop_3d":
        rows = [None, None]
    paper_rows = [_row(a.t2, case, m) for m in ("i-LPSPH", "PCISPH")]
    paper = " vs ".join(_g(r["paper_avg_iterations"], ".2f") if r is not None else "-"
                        for r in paper_rows)
    if any(r is None or r["status"] != "complete" for r in rows):
        bad = [_status(r) for r in rows if r is None or r["status"] != "complete"]
        return paper, (_failed(rows) or (bad[0] if bad else "-")), None
    ip, pc = (float(r["avg_iterations"]) for r in rows)
    from lpsph.pipeline.claims import same_accuracy

    same = same_accuracy(rows[0], rows[1])
    ours = f"{ip:.2f} vs {pc:.2f}" + (f" (ratio {ip / pc:.2f})" if pc > 0 else "")
    note = {None: "whether both runs reached the same measured accuracy is not known",
            True: "both runs reached the same measured accuracy",
            False: "the two runs did NOT reach the same measured accuracy"}[same]
    pi, pp = (r["paper_avg_iterations"] if r is not None else math.nan for r in paper_rows)
    if _num(pi) and _num(pp) and pp > 0:
        paper += f" (ratio {float(pi) / float(pp):.2f})"
    return paper, ours, note


def _trend(a: Article, green: str):
    used = _trend_rows(a.t1, green)
    if a.t1 is None:
        return "-", "not run", None
    paper = []
    for _lm, row in used:
        if row is not None:
            paper.append(_g(row["paper_mean_kgm3"], ".4g"))
    ours = " / ".join(f"{lm}: {_ours_pct(a, row)}" for lm, row in used)
    first, last = (used[0][1], used[-1][1]) if used else (None, None)
    p = (f"{_paper_pct(a, first['paper_mean_kgm3'])} at lmax {used[0][0]} to "
         f"{_paper_pct(a, last['paper_mean_kgm3'])} at {used[-1][0]}"
         if first is not None and last is not None else "-")
    return p, ours, None


def _wcsph(a: Article):
    if a.t1 is None:
        return "-", "not run", None
    w = a.t1.iloc[0]
    lp = [row for _, row in a.t1.iloc[1:].iterrows() if row.status != "not run"]
    vals = [a.lead_pct.get(str(r.run_id), math.nan) for r in lp if r.status == "complete"]
    div = sum(r.status == DIVERGED for r in lp)
    ours = f"WCSPH {_ours_pct(a, w)}; LPSPH " + (
        f"{_g(min(vals))}-{_g(max(vals))} %" if vals else "no complete run")
    if div:
        ours += f" ({div} LPSPH run{'s' if div != 1 else ''} {DIVERGED})"
    paper_lp = [float(v) for v in a.t1.paper_mean_kgm3.iloc[1:] if _num(v)]
    paper = (f"WCSPH {_paper_pct(a, w['paper_mean_kgm3'])}; LPSPH "
             f"{_g(min(paper_lp), '.4g')}-{_g(max(paper_lp), '.4g')} "
             f"({_g(100 * min(paper_lp) / a.rho0_paper)}-{_g(100 * max(paper_lp) / a.rho0_paper)} %)"
             if paper_lp else "-")
    return paper, ours, None


def _speedup(a: Article, case: str):
    rows = {m: _row(a.t2, case, m) for m in ("WCSPH", "PCISPH", "i-LPSPH")}
    paper = ", ".join(f"{m} {_g(r['paper_speedup'], '.4g')}" for m, r in rows.items()
                      if r is not None and m != "WCSPH")
    st = [_status(r) for r in rows.values()]
    if any(s not in ("complete", "not run") for s in st):
        return paper or "-", _failed(list(rows.values())), None
    if any(s != "complete" for s in st):
        return paper or "-", next(s for s in st if s != "complete"), None
    ours = ", ".join(f"{m} {_g(rows[m]['speedup'], '.3g')}" for m in ("PCISPH", "i-LPSPH"))
    from lpsph.pipeline.claims import dominating_factor

    w = rows["WCSPH"]
    note = (f"our WCSPH ran at a mean dt of {_g(w['dt_s'])} s, the paper's at "
            f"{_g(w['paper_dt_s'])} s" if _num(w["dt_s"]) and _num(w["paper_dt_s"]) else None)
    top = dominating_factor([rows["PCISPH"], rows["i-LPSPH"]], only_top=True)
    note = "; ".join(x for x in (top, note) if x) or None
    return paper or "-", ours, note


def claim_numbers(a: Article) -> list[tuple[str, str, str | None]]:
    """(the paper's number, ours, a note) per claim, in the order of claims.claims()."""
    first = [_iterations(a, "dam_break_2d"), _trend(a, "free"), _wcsph(a),
             _speedup(a, "dam_break_2d"), _speedup(a, "water_drop_3d"), _trend(a, "dirichlet"),
             _iterations(a, "water_drop_3d", a.t5)]
    # the others carry their short numbers (Claim.paper, Claim.ours; a failed run's text)
    rest = [(c.paper or "-", c.ours or _rest_ours(c), None) for c in a.claims[len(first):]]
    return first + rest


def _rest_ours(c) -> str:
    """Ours for a claim without a short number: why it has none (a failed run's text)."""
    if "diverged" in c.numbers or "interrupted" in c.numbers:
        return DIVERGED
    return "not run" if c.verdict == "not measured" else c.numbers.split(" (")[0]


def _why(c, ours: str, note: str | None) -> str:
    """The reason for a verdict in one line."""
    if c.verdict == "not measured":
        return c.numbers.split(";")[0]
    if DIVERGED in ours:
        why = "some of its runs diverged, so it is not a result"
    else:
        crit = _criterion(c)
        why = ("meets " if c.verdict == "reproduced" else "fails ") + (crit or "its criterion")
    if note:
        why += f"; {note}"
    if c.marked:
        why += "; rests on flagged runs"
    return why


# -- the readings study: is each verdict the same in every defensible reading? -----------------

def defensible(a: Article) -> list:
    """The readings the paper's text supports (report.supported_by_text), of the study."""
    from lpsph.pipeline.report import supported_by_text

    return [rd for rd in a.study if supported_by_text(rd.label)]


def robust(a: Article, k: int) -> str:
    """Whether claim k's verdict is the same under every reading the paper's text supports."""
    ok = defensible(a)
    if not ok:
        return "not known (no readings runs)"
    verdicts = {rd.label: rd.claims[k].verdict for rd in ok}
    main = a.claims[k].verdict
    other = sorted(f"{v} under `{lab}`" for lab, v in verdicts.items() if v != main)
    if not other:
        return f"yes ({main} in all {len(ok)})"
    return f"no: {'; '.join(other[:3])}" + (f" (+{len(other) - 3})" if len(other) > 3 else "")


# -- the sections ------------------------------------------------------------------------------

def _count(verdicts: list[str], v: str) -> int:
    return sum(x == v for x in verdicts)


def section_abstract(page: Page, a: Article) -> None:
    nums = claim_numbers(a)
    cs = a.claims
    vs = [c.verdict for c in cs]
    it, tr, wc, sp = nums[0], nums[1], nums[2], nums[3]
    rows = [r for s in a.used for r in s.rows] + a.vrows
    files = [r for r in rows if r["status"] not in ("not run", "failed", "unreadable")]
    ok = defensible(a)
    same = [k for k in range(len(cs)) if ok and all(rd.claims[k].verdict == cs[k].verdict
                                                    for rd in ok)]
    s1 = (f"Of the {len(cs)} claims of the paper we check, {_count(vs, 'reproduced')} "
          f"reproduce, {_count(vs, 'not reproduced')} do not and "
          f"{_count(vs, 'not measured')} are not measured on these runs ({a.variant}).")
    s2 = (f"i-LPSPH took {it[1]} pressure iterations per step against PCISPH's in the 2D dam "
          f"break, where the paper has {it[0]}: **{cs[0].verdict}**"
          + (f" ({it[2]})" if it[2] else "") + ".")
    s3 = (f"The mean density error |rho - rho0| / rho0 is {wc[1]}, against the paper's "
          f"{wc[0]} (no unit given; in brackets read as kg/m^3): WCSPH above every LPSPH "
          f"variant is **{cs[2].verdict}**, and the fall of LPSPH's error with lmax "
          f"(ours {tr[1]}) is **{cs[1].verdict}**.")
    s4 = (f"The speed-ups over WCSPH in the 2D dam break are {sp[1]} against the paper's "
          f"{sp[0]}: **{cs[3].verdict}**; in the 3D water drop **{cs[4].verdict}**.")
    s5 = (f"Under the {len(ok)} readings of the paper's open choices that its text supports, "
          f"{len(same)} of the {len(cs)} verdicts stay the same"
          + ("" if len(same) == len(cs) else
             " (those that change: " + ", ".join(f"claim {k + 1}" for k in range(len(cs))
                                                 if k not in same) + ")")
          + "." if ok else
          "The readings study was not run, so whether a verdict holds under every reading "
          "the paper's text supports is not known.")
    flagged = sum(c.marked for c in cs)
    div = sum(r["status"] == DIVERGED for r in files)
    page.add("## Abstract", "",
             "**Question.** Does Local Poisson SPH (He et al. 2012) do what the paper says, "
             "and how does it compare with WCSPH and PCISPH?", "",
             "**Answer.** " + " ".join((s1, s2, s3, s4, s5)), "",
             f"**What it rests on.** {len(files)} run files"
             + (f" ({count_statuses(r['status'] for r in files)})" if files else "")
             + (f", made at {count_runs(r['commit'] for r in files)}" if files else "")
             + f"; {flagged} of the {len(cs)} verdicts rest on runs with clamp events, stalled "
             "steps or steps at max_iterations, or whose files do not record them"
             + (f"; {div} run{'s' if div != 1 else ''} diverged, and no number on this page "
                "rests on one" if div else "")
             + ". The criteria and the runs of each claim are in [tables.md](tables.md).", "")


def section_summary(page: Page, a: Article, begin: str, end: str) -> None:
    """The summary table between begin and end (the block the project's README copies)."""
    nums = claim_numbers(a)
    rows = []
    for k, (c, (paper, ours, note)) in enumerate(zip(a.claims, nums, strict=True)):
        rows.append([c.claim, paper, ours, f"**{c.verdict}**", _why(c, ours, note),
                     robust(a, k), f"[claim {k + 1}](tables.md#{claim_anchor(k)})"])
    page.add("## Summary", "",
             "One row a claim: the paper's number, ours (density errors: "
             f"{LEAD_ERROR_TEXT}; the paper's, which have no unit, as printed and in brackets "
             "read as kg/m^3), the verdict (`lpsph.pipeline.claims`), why, and whether the "
             "verdict is the same under every reading of the paper's open choices that its "
             "text supports ([readings.md](readings.md)).", "",
             begin, f"Runs: {a.variant}.", "", *markdown_table(rows, list(SUMMARY_COLUMNS)),
             end, "", "CSV: [claims.csv](claims.csv) (each claim with its numbers and runs)", "")


def _reading_line(a: Article, label: str) -> str:
    """How many verdicts change under the reading label (none found: '')."""
    rd = next((x for x in a.study if x.label == label), None)
    base = next((x for x in a.study if x.label == "default"), None)
    if rd is None or base is None:
        return " (not run in the readings study)"
    n = sum(x.verdict != y.verdict for x, y in zip(rd.claims, base.claims, strict=True))
    return (f" (under the reading `{label}`, {n} of {len(rd.claims)} verdicts change: "
            "[readings.md](readings.md))")


def section_departures(page: Page, a: Article) -> None:
    """Where our runs depart from the paper, each with its evidence (docs/physics.md and the
    readings study)."""
    w2 = _row(a.t2, "dam_break_2d", "WCSPH")
    dt = (f": our mean dt {_g(w2['dt_s'])} s against the paper's {_g(w2['paper_dt_s'])} s "
          "(Table 2, [tables.md](tables.md))" if w2 is not None and _num(w2["dt_s"])
          and _num(w2["paper_dt_s"]) else "")
    page.add("## Departures from the paper", "",
             "- **Green's function**: LPSPH with lmax > 0 uses the Dirichlet form by default; "
             "the paper's free-space form makes the correction indefinite "
             "(`lpsph.solvers.stability`, [docs/physics.md](../physics.md#lpsph-and-i-lpsph-the-paper)); "
             "Table 1 shows both, the claims read the paper's form."
             + _reading_line(a, "green=dirichlet"),
             "- **2D formulas**: derived from the paper's eq. 9-10, not as printed (the printed "
             "ones give a compressed fluid negative pressure; "
             "[docs/physics.md](../physics.md#lpsph-and-i-lpsph-the-paper))."
             + _reading_line(a, "lp_form_2d=printed"),
             "- **Density**: the summation density, where the paper uses the RL96 "
             "normalisation (section 3; [docs/robustness.md](../robustness.md))."
             + _reading_line(a, "density=shepard"),
             "- **WCSPH's time step**: the adaptive BT07 step, not the paper's fixed one" + dt
             + "; every speed-up is a ratio to WCSPH's run time."
             + _reading_line(a, "wcsph_dt=paper"),
             "- **Table 1's time step**: section 5.1 fixes 5e-4 s for every row; our Table 1 "
             "runs adapt (LPSPH below 5e-4 s, WCSPH at its own CFL step with the stiff B)"
             + _t1_dt(a) + "." + _reading_line(a, "table1_dt=paper") + _diverged_in(a,
                                                                            "table1_dt=paper"),
             "- **Table 2's time step**: PCISPH and i-LPSPH adapt below the paper's 1e-3 s."
             + _reading_line(a, "table2_dt=paper") + _diverged_in(a, "table2_dt=paper"),
             "- **h/dx**: 1.2 in 2D and 1 in 3D; the paper does not state it."
             + _reading_line(a, "h_over_dx=1.5"),
             "- **Redistancing** every step, where the paper redistances every 20 steps at "
             "its fixed dt ([docs/physics.md](../physics.md#lpsph-and-i-lpsph-the-paper)).",
             "- **Density error**: the paper gives neither its definition nor its unit; this "
             f"page leads with {LEAD_ERROR_TEXT}; the compression-only error and kg/m^3 are in "
             "the appendix tables ([docs/physics.md](../physics.md#density-error))."
             + _reading_line(a, "default, error=abs"), "")
    reach = reaching_paragraph(a)
    if reach:
        page.add(reach, "")


def _t1_dt(a: Article) -> str:
    """': our LPSPH lmax 0 at a mean dt of ... s' from Table 1 (empty without it)."""
    if a.t1 is None or "dt_s" not in a.t1:
        return ""
    sel = a.t1[(a.t1.method == "LPSPH") & (a.t1.lmax == "0")]
    if not len(sel) or not _num(sel.dt_s.iloc[0]):
        return ""
    return f": our LPSPH at lmax 0 ran at a mean dt of {_g(sel.dt_s.iloc[0])} s"


def _diverged_in(a: Article, label: str) -> str:
    """' Under it, 2 runs did not hold the step: WCSPH diverged at t = ...: reason.' (the
    reading's runs that did not complete; empty where all did or it was not run)."""
    from lpsph.pipeline.tables import failed_text

    rd = next((x for x in a.study if x.label == label), None)
    if rd is None:
        return ""
    bad = [r for r in rd.runs if r.attrs.get("status") != "complete"]
    if not bad:
        return ""
    texts = [f"{r.attrs.get('label', r.path.stem)} "
             + failed_text({"status": r.attrs.get("status"), "t_final_s":
                            float(r.attrs.get("t_final", math.nan)),
                            "reason": r.attrs.get("status_reason", "")}) for r in bad]
    return (f" Under it, {len(bad)} run{'s' if len(bad) != 1 else ''} did not hold the step: "
            + "; ".join(sorted(texts)) + ".")


def reaching_paragraph(a: Article) -> str:
    """Which reading reaches the paper's i-LPSPH iteration counts (readings.reaching_text on
    the readings study); empty without readings runs."""
    from lpsph.pipeline.readings import reaching_text, readings_table

    if not a.study:
        return ""
    return reaching_text(readings_table("", None, a.study)[0])


def _timing_spread(a: Article) -> list[str]:
    """The runs timed twice: the same run id (the same resolved spec) in two specs' folders."""
    by_id: dict = {}
    for s in a.used:
        for r in s.rows:
            if r["status"] == "complete" and _num(r["wall_s"]) and r["wall_s"] > 0:
                by_id.setdefault(r["run_id"], []).append(r)
    pairs = [v for v in by_id.values() if len(v) > 1]
    if not pairs:
        return ["- **Timing spread**: no run was timed twice, so how much a wall time (and a "
                "speed-up, a ratio of two) varies on this machine is not known."]
    spread = sorted((max(x["wall_s"] for x in v) / min(x["wall_s"] for x in v) - 1.0, v)
                    for v in pairs)
    worst = spread[-1]
    med = float(np.median([s for s, _ in spread]))
    return [f"- **Timing spread**: {len(pairs)} runs were timed twice (the same run id in "
            "two specs' folders): their wall times differ by "
            f"{_pct(med)} (median), at most {_pct(worst[0])} "
            f"(`{worst[1][0]['label']}`, in {', '.join(x['spec'] for x in worst[1])}); a "
            "speed-up, a ratio of two wall times, is no surer than that ([runs.md](runs.md))."]


def _pct(fraction: float) -> str:
    v = 100.0 * fraction
    return f"{v:.0f} %" if v >= 10 else f"{v:.2g} %"


def section_how_sure(page: Page, a: Article) -> None:
    from lpsph.pipeline.claims import SAME_ACCURACY

    rows = [r for s in a.used for r in s.rows] + a.vrows
    div = [r for r in rows if r["status"] == DIVERGED]
    its = [(k, c) for k, c in enumerate(a.claims) if "iterations of PCISPH" in c.claim]
    acc = []
    for k, c in its:
        note = claim_numbers(a)[k][2]
        acc.append(f"claim {k + 1}: {note or c.verdict}")
    page.add("## How sure are we", "", *_timing_spread(a),
             f"- **Accuracy**: iterations per step compare only at the same measured accuracy; "
             f"two runs count as reaching it when the time means of their per-step max errors, "
             f"and their largest per-step max errors, are each within a factor "
             f"{SAME_ACCURACY:g} (`lpsph.pipeline.claims.SAME_ACCURACY`)"
             + (": " + "; ".join(acc) if acc else "") + ".",
             f"- **Diverged runs**: {len(div)} of {len(rows)} runs"
             + (" (" + count_runs(r["spec"] for r in div) + ")" if div else "")
             + "; a number resting on one reads \"diverged\" here, and the appendix tables "
             "show its statistics only over the steps before it stopped "
             "([runs.md](runs.md) lists each with its reason).",
             f"- **Flagged runs**: {sum(c.marked for c in a.claims)} of {len(a.claims)} "
             "verdicts rest on runs with clamp events, stalled steps or steps at "
             "max_iterations, or whose files do not record them (each named in "
             "[tables.md](tables.md)).", true_error_line(a.goals), "")


def true_error_line(goals) -> str:
    """How far the solvers come from the true flow, beside the density error the claims use:
    the count of verification goals met (``validation/verification_goals.csv``), and that
    the iteration claims rest on the paper's stop, which the elliptical drop shows to be
    blind to a flow gone wrong."""
    text = ("- **True error**: the density error above is against each solver's own target, "
            "not the true flow. At the paper's stop (eta = 1 %, one iteration allowed), on "
            "Monaghan's elliptical drop, PCISPH's, IISPH's and i-LPSPH's flow leaves the exact "
            "one as dx shrinks while their density error stays within eta "
            "(docs/verification.md, the drop's stop study); the iteration claims rest on that "
            "stop.")
    if goals is None or not len(goals):
        return text + " The verification cases were not run for this page."
    g = goals[goals["verdict"] != "no goal"]
    n = g["verdict"].value_counts()
    return (text + f" Verification goals: {n.get('met', 0)} met, {n.get('missed', 0)} missed, "
            f"{n.get('diverged', 0)} diverged of {len(g)} ([validation.md](validation.md)).")


def section_main_figures(page: Page, a: Article, pngs: dict) -> None:
    """At most MAX_MAIN_FIGURES of the page's figures (MAIN_FIGURES, where drawn)."""
    names = [n for n in MAIN_FIGURES if n in pngs][:MAX_MAIN_FIGURES]
    page.add("## Figures", "")
    if not names:
        page.add("No figure was drawn from these runs ([figures.md](figures.md) says why).", "")
        return
    for n in names:
        where = ("performance.md" if n == "pareto" else "readings.md" if n == "readings"
                 else "figures.md")
        page.add(f"![{n}](figures/{n}.png)", "",
                 f"*{cell(a.figures.get(n, n))}*; with its runs in [{where}]({where}).", "")


def section_appendices(page: Page) -> None:
    page.add("## Appendices", "", *[f"- [{name}.md]({name}.md): {what}"
                                    for name, what in APPENDICES], "")


def lead_error_pct(runs) -> dict:
    """{run_id: LEAD_ERROR's time mean of the per-step mean [% of rho0]} of the runs."""
    from lpsph.pipeline.tables import ERRORS

    var = ERRORS[LEAD_ERROR]
    out = {}
    for r in runs:
        if var in r.ds and r.ds[var].size:
            out[str(r.attrs.get("run_id", r.path.stem))] = \
                100.0 * float(np.mean(np.asarray(r.ds[var].values, dtype=np.float64)))
    return out
