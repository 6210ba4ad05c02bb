"""The paper's claims, each with a verdict (reproduced / not reproduced / not measured), the
numbers behind it and the runs it rests on, read from Table 1 and Table 2 as
``lpsph.pipeline.tables`` builds them (the report's claims table and the readings table use
the same logic).

Every verdict names the table rows (runs) it rests on and flags those with clamp events,
stalled steps or steps at max_iterations, or whose file does not record them
(``lpsph.pipeline.tables.flags``); a speed-up verdict, which divides wall times, also flags a
run whose compile time is above 1 % of its wall time or not recorded
(``lpsph.pipeline.tables.compile_flags``): the verdict itself follows the claim's criterion,
the flags say what it rests on. A claim that compares iterations per step between solvers also says
whether the two runs reached the same measured accuracy (``same_accuracy``): the same eta is
not the same accuracy when the stop tests differ.
"""

from __future__ import annotations

import math
import numbers
from typing import NamedTuple

from lpsph.pipeline.tables import MEASURED, NA, NOT_RECORDED, compile_flags, flags

LMAX_ORDER = [("0", "no"), ("h", "yes"), ("2h", "yes"), ("3h", "yes"), ("inf", "yes")]
# two runs reached the same measured accuracy when the time means of their per-step max
# errors, and their largest per-step max errors, are each within this factor of each other
SAME_ACCURACY = 1.2


class Claim(NamedTuple):
    claim: str
    verdict: str  # reproduced, not reproduced or not measured
    numbers: str  # our numbers and the criterion
    rests_on: tuple = ()  # the runs: "label [run id]" per table row used
    flagged: tuple = ()  # "label: 54 clamp events, 3 stalled steps" per flagged run
    not_recorded: tuple = ()  # "clamp events (5 of 5 runs)": what some runs' files lack

    @property
    def marked(self) -> bool:
        """Whether the verdict rests on a flagged run or on one that does not record them."""
        return bool(self.flagged or self.not_recorded)


def _num(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)


def _name(row) -> str:
    """A table row's run, short: method with lmax, redistancing and Green's function (Table
    1) or the case (Table 2)."""
    if "case" in row:
        return f"{row['method']} ({row['case']})"
    if row["method"] != "LPSPH":
        return str(row["method"])
    red = "" if row["lmax"] == "0" else (", redistance" if row["redistance"] == "yes" else
                                         ", no redistance")
    return f"LPSPH lmax={row['lmax']}{red}, {row['green']}"


def _claim(claim: str, verdict: str, numbers: str, rows=(), timed: bool = False) -> Claim:
    """A Claim resting on the runs of these table rows (rows without a run are left out);
    timed: the verdict divides the runs' wall times, so their compile time is flagged too
    (``tables.compile_flags``)."""
    rests, flagged, missing = [], [], {}
    for row in rows:
        if row is None or row["status"] == "not run":
            continue
        rid = row.get("run_id", "")
        rests.append(f"{_name(row)} [{rid}]" if rid else _name(row))
        f = flags(row) + (compile_flags(row) if timed else [])
        for x in f:
            if x.endswith(NOT_RECORDED):
                q = x[: -len(NOT_RECORDED)]
                missing[q] = missing.get(q, 0) + 1
        events = [x for x in f if not x.endswith(NOT_RECORDED)]
        if events:
            flagged.append(f"{_name(row)}: {', '.join(events)}")
    lacks = tuple(f"{q} ({k} of {len(rests)} runs)" for q, k in missing.items())
    return Claim(claim, verdict, numbers, tuple(rests), tuple(flagged), lacks)


def _pct(v) -> str:
    return f"{v:.3g}" if _num(v) else NA


def same_accuracy(a, b) -> bool | None:
    """Whether table rows a and b reached the same measured accuracy: their time-mean max
    errors and their largest max errors each within a factor SAME_ACCURACY; None where a
    value is missing."""
    out = True
    for col in ("error_max_mean_pct", "error_max_peak_pct"):
        x, y = a.get(col, math.nan), b.get(col, math.nan)
        if not (_num(x) and _num(y)):
            return None
        lo, hi = sorted((x, y))
        out &= hi <= SAME_ACCURACY * lo if lo > 0 else hi == lo
    return bool(out)


def accuracy_text(rows: dict) -> str:
    """The measured errors of the runs whose iterations a claim compares ({name: row}, two
    rows) and whether they reached the same measured accuracy."""
    parts = [f"{n} " + " / ".join(_pct(row.get(c, math.nan)) for c in MEASURED) + " %"
             for n, row in rows.items()]
    text = ("measured error (time mean of the per-step mean / of the per-step max / largest "
            "per-step max): " + ", ".join(parts))
    a, b = rows.values()
    same = same_accuracy(a, b)
    if same is None:
        return text + "; whether they reached the same measured accuracy is not known"
    return text + ("; the same measured accuracy" if same else
                   "; NOT the same measured accuracy, so the iteration counts compare "
                   "different accuracies") + f" (criterion: max errors within a factor " \
                                             f"{SAME_ACCURACY:g})"


def trend_rows(t1, green: str) -> tuple[list, list]:
    """The Table 1 LPSPH rows of one Green's function along LMAX_ORDER, and the lmax values
    left out because their row uses the other Green's function (the lmax 0 row is one run,
    whose Green's function the run names): ([(lmax, row or None)], [lmax left out])."""
    used, out = [], []
    for lmax, red in LMAX_ORDER:
        sel = t1[(t1.method == "LPSPH") & (t1.lmax == lmax) & (t1.redistance == red)]
        match = sel[sel.green == green] if "green" in sel else sel
        if len(match):
            used.append((lmax, match.iloc[0]))
        elif len(sel) and lmax == "0":
            out.append(lmax)  # one row, of the other Green's function: not this trend
        else:
            used.append((lmax, None))
    return used, out


def _trend(t1, green: str) -> Claim:
    """Claim 2 on the Table 1 rows of one Green's function; a row of the other Green's
    function (the lmax 0 row, unless a reading ran it with dirichlet) is left out and said so,
    never mixed into the trend."""
    c = ("Table 1: the mean density error of LPSPH falls as lmax grows (8.96 at 0 to 4.58 at "
         "inf, with redistancing)")
    if green != "free":
        c += f"; with the {green} Green's function (our default, not the paper's)"
    if t1 is None:
        return _claim(c, "not measured", "table1 missing")
    used, left = trend_rows(t1, green)
    vals, rows, ok_all = [], [], True
    for lmax, row in used:
        v = float(row.mean_kgm3) if row is not None and _num(row.mean_kgm3) else math.nan
        st = row.status if row is not None else "not run"
        ok_all &= st == "complete"
        vals.append((lmax, v, st))
        rows.append(row)
    note = (f"; lmax {', '.join(left)} left out: its row uses the other Green's function, and "
            "two Green's functions are not one trend" if left else "")
    if not all(_num(v) for _, v, _ in vals) or len(vals) < 2:
        return _claim(c, "not measured", "LPSPH rows of table1 missing" + note, rows)
    mono = all(b <= a * 1.05 for (_, a, _), (_, b, _) in zip(vals, vals[1:], strict=False)) and \
        vals[-1][1] < vals[0][1]
    text = ", ".join(f"{lm}: {v:.3g}" + ("" if st == "complete" else f" ({st})")
                     for lm, v, st in vals) + " kg/m^3"
    verdict = "reproduced" if mono and ok_all else "not reproduced"
    if mono and not ok_all:
        text += "; some runs did not complete, so the trend is not a result"
    return _claim(c, verdict, text + note + " (criterion: each within 5 % of or below the "
                  "previous, last below first, all runs complete)", rows)


def _row(t2, case: str, method: str):
    """The Table 2 row of one case and method (a Series with every column), or None."""
    sel = t2[(t2.case == case) & (t2.method == method)]
    return sel.iloc[0] if len(sel) else None


def _iterations(t2, case: str, paper: str, bounds: tuple[float, float],
                ratio_paper: float) -> Claim:
    """i-LPSPH about half the iterations of PCISPH in one Table 2 case: the ratio of the
    mean iterations per step within bounds (the paper's ratio -30 % / +30 %); the numbers say
    whether the two runs reached the same measured accuracy."""
    c = f"i-LPSPH needs about half the iterations of PCISPH ({paper})"
    if t2 is None:
        return _claim(c, "not measured", "table2 missing")
    d = t2[(t2.case == case)].set_index("method")
    rows = [_row(t2, case, "i-LPSPH"), _row(t2, case, "PCISPH")]
    ip, pc = d.loc["i-LPSPH", "avg_iterations"], d.loc["PCISPH", "avg_iterations"]
    done = all(d.loc[m, "status"] == "complete" for m in ("PCISPH", "i-LPSPH"))
    if _num(ip) and _num(pc) and pc > 0 and done:
        ratio = ip / pc
        ok = bounds[0] <= ratio <= bounds[1]
        acc = accuracy_text({"i-LPSPH": rows[0], "PCISPH": rows[1]})
        return _claim(c, "reproduced" if ok else "not reproduced",
                      f"{ip:.2f} vs {pc:.2f} (ratio {ratio:.2f}; criterion {bounds[0]:.2f}-"
                      f"{bounds[1]:.2f} around the paper's {ratio_paper:.2f}); {acc}", rows)
    where = "table2" if case == "dam_break_2d" else f"table2 ({case})"
    return _claim(c, "not measured", f"no complete PCISPH/i-LPSPH runs in {where}", rows)


def _wcsph_above(t1) -> Claim:
    c = "Table 1: WCSPH has a larger mean density error than every LPSPH variant (23.28 kg/m^3)"
    if t1 is None or not _num(t1.mean_kgm3.iloc[0]) or t1.status.iloc[0] != "complete":
        return _claim(c, "not measured", "table1 missing",
                      [t1.iloc[0]] if t1 is not None else [])
    w = float(t1.mean_kgm3.iloc[0])
    lp_rows = [row for _, row in t1.iloc[1:].iterrows()
               if _num(row.mean_kgm3) and row.status == "complete"]
    lp = [float(row.mean_kgm3) for row in lp_rows]
    ok = bool(lp) and all(w > v for v in lp)
    return _claim(c, "reproduced" if ok else "not reproduced",
                  f"WCSPH {w:.3g}, LPSPH {min(lp):.3g}-{max(lp):.3g} kg/m^3" if lp
                  else f"WCSPH {w:.3g}", [t1.iloc[0], *lp_rows])


def _speedup(t2, case: str, paper: str) -> Claim:
    c = f"Table 2 ({case}): speed-up over WCSPH {paper}; i-LPSPH faster than PCISPH"
    if t2 is None:
        return _claim(c, "not measured", "table2 missing")
    d = t2[t2.case == case].set_index("method")
    rows = [_row(t2, case, m) for m in ("WCSPH", "PCISPH", "i-LPSPH")]
    sp, si = d.loc["PCISPH", "speedup"], d.loc["i-LPSPH", "speedup"]
    done = all(d.loc[m, "status"] == "complete" for m in ("WCSPH", "PCISPH", "i-LPSPH"))
    if _num(sp) and _num(si) and done:
        ok = sp > 1 and si > sp
        dt_w, dt_p = d.loc["WCSPH", "dt_s"], d.loc["WCSPH", "paper_dt_s"]
        step = (f"; every speed-up is a ratio to our WCSPH run, at a mean dt of {dt_w:.3g} s "
                f"against the paper's {dt_p:.3g} s (the reading wcsph_dt=paper runs WCSPH at "
                "the paper's step)" if _num(dt_w) and _num(dt_p) else "")
        return _claim(c, "reproduced" if ok else "not reproduced",
                      f"PCISPH {sp:.2f}, i-LPSPH {si:.2f} (criterion: both > 1 and i-LPSPH > "
                      f"PCISPH; magnitudes depend on machine and run length){step}", rows,
                      timed=True)
    return _claim(c, "not measured", f"no complete WCSPH/PCISPH/i-LPSPH runs for {case}", rows,
                  timed=True)


def claims(t1, t2) -> list[Claim]:
    """The claims of the paper we check, each a Claim (claim, verdict, numbers, rests_on,
    flagged)."""
    return [
        # 1. iterations: i-LPSPH about half of PCISPH (2D)
        _iterations(t2, "dam_break_2d", "2D dam break: 1.70 vs 3.35", (0.36, 0.66), 0.51),
        # 2. Table 1: mean density error falls as lmax grows (the paper's free form)
        _trend(t1, "free"),
        # 3. WCSPH error above LPSPH
        _wcsph_above(t1),
        # 4/5. Table 2 speed-ups
        _speedup(t2, "dam_break_2d", "PCISPH 10.39, i-LPSPH 16.38"),
        _speedup(t2, "water_drop_3d", "PCISPH 16.78, i-LPSPH 22.76"),
        # 6. the Table 1 trend with our default Green's function (a reading, listed last)
        _trend(t1, "dirichlet"),
        # 7. iterations in 3D (Table 2's water drop, the paper's Fig. 5): 1.47 vs 2.53
        _iterations(t2, "water_drop_3d", "3D water drop, Table 2 and Fig. 5: 1.47 vs 2.53",
                    (0.41, 0.75), 0.58),
    ]


def flag_text(c: Claim) -> str:
    """What a verdict must say about its runs, short: the flagged runs with their counts, and
    the quantities some runs' files do not record (empty when there is nothing to say)."""
    parts = []
    if c.flagged:
        parts.append("flagged: " + "; ".join(c.flagged))
    if c.not_recorded:
        parts.append("not recorded: " + ", ".join(c.not_recorded))
    return ". ".join(parts)


def rests_on_text(c: Claim) -> str:
    """The runs a verdict rests on, for a table cell: what must be said first, in bold."""
    if not c.rests_on:
        return "no runs"
    head = (f"**{flag_text(c)}**. " if c.marked else "no clamp events, stalled steps or steps "
            "at max_iterations. ")
    return head + "Runs: " + ", ".join(c.rests_on)
