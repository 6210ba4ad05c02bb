"""A results folder against a published reproduction: ``lpsph compare RESULTS [DIR]``.

Someone who reruns ``make paper`` wants to know whether their runs give the published
answer. This module rebuilds what the published page's claims rest on from the runs in
RESULTS (Tables 1 and 2 through ``lpsph.pipeline.tables``, the claims through
``lpsph.pipeline.claims``, as ``lpsph publish`` does) and sets them beside the CSVs of the
published page in DIR (``claims.csv``, ``table1.csv``, ``table2.csv``, ``table2_3d.csv``,
``runs.csv``):

* per claim, the published verdict and flags against ours;
* per run (matched by run id), how many of the table's numeric columns differ, the largest
  relative difference |ours - published| / max(|ours|, |published|) with its column, and the
  flag columns the verdicts rest on (stalled steps, steps at max_iterations, clamp events,
  wall penetrations) where they differ.

The run-time columns (``wall_min``, ``compile_s``, ``speedup``) measure the machine, not the
physics, and the paper's columns are the same on both sides: neither is compared. Both folders are only
read. Equal physics and equal code give equal tables only where the compiled kernels are the
same: another processor (or numba version) vectorises the sums in another order, and a
chaotic flow grows that rounding over a long run (docs/validation.md, Determinism).
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from lpsph import LpsphError

TABLES = ("table1", "table2", "table2_3d")  # the tables the claims read
# columns that measure the machine: not compared
TIMING = ("wall_min", "compile_s", "speedup", "step_cost_ratio", "iteration_cost_ratio",
          "wall_spread_pct")
FLAGS = ("steps_stalled", "steps_at_max_iterations", "wall_clamps", "wall_penetrations")
LABEL_COLUMNS = ("case", "method", "lmax", "redistance", "green")


def relative_difference(a: float, b: float) -> float:
    """|b - a| / max(|a|, |b|): 0 for equal values (NaN with NaN included), 1 where one side
    is missing (NaN) or zero and the other is not, never more than 2."""
    a_nan, b_nan = math.isnan(a), math.isnan(b)
    if a_nan or b_nan:
        return 0.0 if a_nan and b_nan else 1.0
    if a == b:
        return 0.0
    return abs(b - a) / max(abs(a), abs(b))


def _number(v) -> float | None:
    """v as a float, or None for a value that is not a number (text)."""
    try:
        return float(v)
    except (TypeError, ValueError):
        return None


def _label(row: pd.Series) -> str:
    parts = []
    for c in LABEL_COLUMNS:
        v = row.get(c)
        if v is None or (isinstance(v, float) and math.isnan(v)) or str(v) in ("", "-"):
            continue
        parts.append(f"{c}={v}" if c in ("lmax", "redistance", "green") else str(v))
    return " ".join(parts)


def _compared(columns) -> list[str]:
    return [c for c in columns if not c.startswith("paper_") and c not in TIMING
            and c not in ("run_id", "source", "status", "reason", "t_final_s") + LABEL_COLUMNS]


def _fmt(v) -> str:
    x = _number(v)
    if x is None:
        return str(v)
    return "n/a" if math.isnan(x) else f"{x:.4g}"


def compare_table(name: str, published: pd.DataFrame, ours: pd.DataFrame) -> list[dict]:
    """One dict per run of either table (matched by run_id): table, run_id, run, the two
    statuses, columns (how many numeric columns were compared), differ (how many differ),
    largest (the largest relative difference, 0 if none), at (its column and the two
    values), flags (the flag columns that differ, 'col a -> b')."""
    pub = published[published.run_id.notna()].set_index("run_id")
    new = ours[ours.run_id.notna() & (ours.status != "not run")].set_index("run_id")
    cols = [c for c in _compared(pub.columns) if c in new.columns]
    rows = []
    for rid in list(pub.index) + [r for r in new.index if r not in pub.index]:
        p = pub.loc[rid] if rid in pub.index else None
        o = new.loc[rid] if rid in new.index else None
        row = {"table": name, "run_id": rid, "run": _label(p if p is not None else o),
               "published": str(p["status"]) if p is not None else "not on the page",
               "ours": str(o["status"]) if o is not None else "not in the results",
               "columns": 0, "differ": 0, "largest": 0.0, "at": "", "flags": ""}
        if p is not None and o is not None:
            flags = []
            for c in cols:
                a, b = _number(p[c]), _number(o[c])
                if a is None or b is None:  # text columns: equal or not
                    d = 0.0 if str(p[c]) == str(o[c]) else 1.0
                else:
                    d = relative_difference(a, b)
                row["columns"] += 1
                if d > 0:
                    row["differ"] += 1
                    if c in FLAGS:
                        flags.append(f"{c} {_fmt(p[c])} -> {_fmt(o[c])}")
                if d > row["largest"]:
                    row["largest"] = d
                    row["at"] = f"{c} {_fmt(p[c])} -> {_fmt(o[c])}"
            row["flags"] = "; ".join(flags)
        rows.append(row)
    return rows


def _blank(df: pd.DataFrame) -> pd.DataFrame:
    """df as text columns with "" for missing values (a CSV reads an empty column as NaN)."""
    return df.astype(object).where(df.notna(), "")


def compare_claims(published: pd.DataFrame, ours: pd.DataFrame) -> list[dict]:
    """One dict per claim of either side (matched by the claim's text): claim, the two
    verdicts, same (the verdicts agree), and the two sides' flagged runs."""
    pub = {r["claim"]: r for _, r in _blank(published).iterrows()}
    new = {r["claim"]: r for _, r in _blank(ours).iterrows()}
    rows = []
    for claim in list(pub) + [c for c in new if c not in pub]:
        p, o = pub.get(claim), new.get(claim)
        rows.append({"claim": claim,
                     "published": p["verdict"] if p is not None else "not on the page",
                     "ours": o["verdict"] if o is not None else "not measured",
                     "same": p is not None and o is not None and p["verdict"] == o["verdict"],
                     "published_flags": (p["flagged runs"] if p is not None else "") or "-",
                     "our_flags": (o["flagged runs"] if o is not None else "") or "-"})
    return rows


def _read(d: Path, name: str) -> pd.DataFrame:
    path = d / f"{name}.csv"
    if not path.is_file():
        raise LpsphError(f"{path}: no such file; DIR must be a page written by lpsph publish")
    return pd.read_csv(path, comment="#")


def _provenance(runs: pd.DataFrame) -> tuple[str, str]:
    from lpsph.pipeline.markdown import count_runs

    runs = runs[runs.status.isin(["complete", "diverged", "interrupted"])]
    return (count_runs(str(v) for v in runs.commit.fillna("not recorded")) or "-",
            count_runs(str(v) for v in runs.machine.fillna("not recorded")) or "-")


def compare(results: Path | str, published: Path | str, specs: Path | str = "experiments",
            log=None) -> dict:
    """Everything the report shows: {"claims": [...], "runs": [...], "published_at",
    "ours_at": (commits, machines) of the runs of TABLES on each side}."""
    from lpsph.pipeline.publish_article import LEAD_ERROR
    from lpsph.pipeline.publish_catalogue import spec_runs
    from lpsph.pipeline.publish_tables import claims_frame, ran_table
    from lpsph.pipeline.tables import TABLE2_CASES, fig5_table, table1, table2

    results, published = Path(results), Path(published)
    if not results.is_dir():
        raise LpsphError(f"{results}: no such results folder")
    if not published.is_dir():
        raise LpsphError(f"{published}: no such published page folder")
    pub = {n: _read(published, n) for n in (*TABLES, "claims", "runs")}
    t1, _ = table1(results, log)
    t2, _ = table2(results, log)
    ours = {"table1": t1}
    for case, spec in TABLE2_CASES.items():
        ours[spec] = t2[t2.case == case].reset_index(drop=True)
    runs = []
    for name in TABLES:
        runs += compare_table(name, pub[name], ours[name])
    # the claims as the page reads them: Table 1 with the article's density error
    tl, _ = table1(results, log, error=LEAD_ERROR)
    claims = compare_claims(pub["claims"], claims_frame(ran_table(tl), ran_table(t2),
                                                        fig5_table(results, log)))
    mine = pd.DataFrame([r for s in TABLES for r in spec_runs(results, s, Path(specs)).rows])
    if mine.empty:
        mine = pd.DataFrame(columns=["status", "commit", "machine"])
    return {"claims": claims, "runs": runs,
            "published_at": _provenance(pub["runs"][pub["runs"].spec.isin(TABLES)]),
            "ours_at": _provenance(mine)}


def _table(head: list[str], rows: list[list]) -> list[str]:
    from lpsph.pipeline.markdown import cell

    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(cell(v) for v in r) + " |" for r in rows]
    return out


def report(c: dict, results: str, published: str) -> str:
    """The comparison as markdown."""
    runs = [r for r in c["runs"] if r["published"] != "not on the page"
            and r["ours"] != "not in the results"]
    same = sum(r["differ"] == 0 for r in runs)
    status = sum(r["published"] != r["ours"] for r in runs)
    verdicts = [r for r in c["claims"] if r["ours"] != "not measured"]
    lines = [
        f"# {results} against the published page {published}", "",
        f"- published runs of {', '.join(TABLES)} made at: {c['published_at'][0]}; "
        f"on: {c['published_at'][1]}",
        f"- these runs made at: {c['ours_at'][0]}; on: {c['ours_at'][1]}",
        f"- runs on both sides: {len(runs)}, {same} with every compared column equal, "
        f"{len(runs) - same} differing, {status} with another status; verdicts: "
        f"{sum(r['same'] for r in verdicts)} of {len(verdicts)} measured claims the same",
        "- compared: every numeric column of the tables but the paper's and the run times "
        f"({', '.join(TIMING)}); relative difference |ours - published| / max of the two", ""]
    if not runs:
        lines += ["**No run is on both sides**: runs match by run id, and a spec's quick "
                  "variant (`make quick`, `--quick`) has run ids of its own; the published "
                  "page is made from the full specs (`make paper`).", ""]
    lines += ["## The claims", ""]
    lines += _table(["claim", "published verdict", "our verdict", "same", "published flags",
                     "our flags"],
                    [[r["claim"], r["published"], r["ours"],
                      "-" if r["ours"] == "not measured" else "yes" if r["same"] else "**no**",
                      r["published_flags"], r["our_flags"]] for r in c["claims"]])
    for name in TABLES:
        rows = [r for r in c["runs"] if r["table"] == name]
        lines += ["", f"## {name}", ""]
        if not rows:
            lines.append("no runs on either side")
            continue
        lines += _table(["run", "run_id", "published", "ours", "columns differing",
                         "largest relative difference", "flags that differ"],
                        [[r["run"], r["run_id"], r["published"], r["ours"],
                          f"{r['differ']} of {r['columns']}" if r["columns"] else "-",
                          f"{r['largest']:.2g}: {r['at']}" if r["differ"]
                          else "0" if r["columns"] else "-",
                          r["flags"] or "-"] for r in rows])
    return "\n".join(lines) + "\n"
