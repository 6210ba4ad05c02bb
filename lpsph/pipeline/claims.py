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
# errors are within this factor of each other (the largest per-step max, one step's spike, is
# shown beside it but is not the criterion)
SAME_ACCURACY = 1.2
ACCURACY_COLUMN = "error_max_mean_pct"  # what same_accuracy compares
# the protocol of the paper's 3D iteration numbers: "after 4 s of simulation" (section 5.2)
PROTOCOL_3D_S = 4.0


class Claim(NamedTuple):
    claim: str
    verdict: str  # reproduced, not reproduced or not measured
    numbers: str  # our numbers and the criterion
    rests_on: tuple = ()  # the runs: "label [run id]" per table row used
    flagged: tuple = ()  # "label: 54 clamp events, 3 stalled steps" per flagged run
    not_recorded: tuple = ()  # "clamp events (5 of 5 runs)": what some runs' files lack
    paper: str = ""  # the paper's number, short (the claims that set it)
    ours: str = ""  # ours, short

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
    """Whether table rows a and b reached the same measured accuracy: the time means of
    their per-step max errors (ACCURACY_COLUMN) within a factor SAME_ACCURACY; None where a
    value is missing. One step's spike (error_max_peak_pct) does not decide it."""
    x, y = a.get(ACCURACY_COLUMN, math.nan), b.get(ACCURACY_COLUMN, math.nan)
    if not (_num(x) and _num(y)):
        return None
    lo, hi = sorted((x, y))
    return bool(hi <= SAME_ACCURACY * lo if lo > 0 else hi == lo)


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
                   "different accuracies") + (" (criterion: the time means of the per-step "
                                              f"max errors within a factor {SAME_ACCURACY:g}; "
                                              "the largest per-step max is one step's spike, "
                                              "shown, not judged)")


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
    from lpsph.pipeline.tables import failed_text

    text = ", ".join(f"{lm}: {v:.3g}" if st == "complete" else
                     f"{lm}: ({failed_text(row) or st})"
                     for (lm, v, st), row in zip(vals, rows, strict=True)) + " kg/m^3"
    verdict = "reproduced" if mono and ok_all else "not reproduced"
    if not ok_all:
        text += "; some runs did not complete, so the trend is not a result"
    return _claim(c, verdict, text + note + " (criterion: each within 5 % of or below the "
                  "previous, last below first, all runs complete)", rows)


def _row(t2, case: str, method: str):
    """The Table 2 row of one case and method (a Series with every column), or None."""
    sel = t2[(t2.case == case) & (t2.method == method)]
    return sel.iloc[0] if len(sel) else None


def _over(rows) -> str:
    """' over 4 s': the simulated time of the runs a claim reads (the shortest)."""
    ts = [float(r.get("t_final_s", math.nan)) for r in rows if r is not None]
    ts = [t for t in ts if math.isfinite(t)]
    return f" over {min(ts):.3g} s" if ts else ""


def _iterations(t2, case: str, paper: str, bounds: tuple[float, float],
                ratio_paper: float, where: str | None = None) -> Claim:
    """i-LPSPH about half the iterations of PCISPH in one Table 2 case: the ratio of the
    mean iterations per step within bounds (the paper's ratio -30 % / +30 %); the numbers say
    whether the two runs reached the same measured accuracy; where: the runs it reads, when
    not Table 2's."""
    c = f"i-LPSPH needs about half the iterations of PCISPH ({paper})"
    if t2 is None:
        return _claim(c, "not measured", f"{where or 'table2'} missing")
    d = t2[(t2.case == case)].set_index("method")
    rows = [_row(t2, case, "i-LPSPH"), _row(t2, case, "PCISPH")]
    ip, pc = d.loc["i-LPSPH", "avg_iterations"], d.loc["PCISPH", "avg_iterations"]
    done = all(d.loc[m, "status"] == "complete" for m in ("PCISPH", "i-LPSPH"))
    if _num(ip) and _num(pc) and pc > 0 and done:
        ratio = ip / pc
        ok = bounds[0] <= ratio <= bounds[1]
        acc = accuracy_text({"i-LPSPH": rows[0], "PCISPH": rows[1]})
        src = f" ({where}{_over(rows)})" if where else _over(rows)
        return _claim(c, "reproduced" if ok else "not reproduced",
                      f"{ip:.2f} vs {pc:.2f}{src} (ratio {ratio:.2f}; criterion {bounds[0]:.2f}-"
                      f"{bounds[1]:.2f} around the paper's {ratio_paper:.2f}); {acc}", rows)
    where = where or ("table2" if case == "dam_break_2d" else f"table2 ({case})")
    return _claim(c, "not measured", f"no complete PCISPH/i-LPSPH runs in {where}"
                  + _failed(rows), rows)


def _failed(rows) -> str:
    """'; i-LPSPH diverged at t = 0.8 s (reason)' for the rows whose runs did not complete."""
    from lpsph.pipeline.tables import failed_text

    out = [f"{_name(r)} {failed_text(r)}" for r in rows if r is not None and failed_text(r)]
    return ("; " + "; ".join(out)) if out else ""


FIG5_WHERE = "the Fig. 5 runs, experiments/fig5.toml"


def _iterations_3d(t2, t5, where: str = FIG5_WHERE) -> Claim:
    """Claim 7 on the runs at the paper's protocol (t5: experiments/fig5.toml, 4 s); without
    them not measured, with the Table 2 3D runs' numbers said to be of another protocol."""
    paper, bounds = "3D water drop, Table 2 and Fig. 5: 1.47 vs 2.53", (0.41, 0.75)
    if t5 is not None:
        return _iterations(t5, "water_drop_3d", paper, bounds, 0.58,
                           where=where)
    c = _iterations(t2, "water_drop_3d", paper, bounds, 0.58)
    other = (f"; the Table 2 runs give {c.numbers.split(' (')[0]}{_over(_rows3(t2))}, which is "
             "not the paper's protocol" if c.verdict != "not measured" else "")
    return c._replace(verdict="not measured", numbers=(
        f"the runs at the paper's protocol ({PROTOCOL_3D_S:g} s of the water drop, "
        f"experiments/fig5.toml) not run{other}"))


def _rows3(t2):
    return [_row(t2, "water_drop_3d", m) for m in ("i-LPSPH", "PCISPH")] if t2 is not None \
        else []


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


# the factors of a speed-up (Table 2's columns): (name, ours, the paper's, how it enters:
# +1 the speed-up grows with it, -1 it falls)
SPEEDUP_FACTORS = (("time-step ratio", "dt_ratio", "paper_dt_ratio", 1),
                   ("iterations per step", "avg_iterations", "paper_avg_iterations", -1),
                   ("cost per iteration (WCSPH steps)", "iteration_cost_ratio",
                    "paper_iteration_cost_ratio", -1))


def speedup_factors(row) -> list[tuple[str, float, float, float]]:
    """A Table 2 row's speed-up against the paper's in factors: (name, ours, the paper's,
    the factor by which it makes ours smaller than the paper's, > 1 a shortfall); the
    product of the factors is paper_speedup / speedup. Factors without numbers are left out."""
    out = []
    for name, col, pcol, sign in SPEEDUP_FACTORS:
        x, p = row.get(col, math.nan), row.get(pcol, math.nan)
        if _num(x) and _num(p) and x > 0 and p > 0:
            out.append((name, float(x), float(p), (p / x) if sign > 0 else (x / p)))
    return out


def dominating_factor(rows, only_top: bool = False) -> str:
    """The factor that most separates the speed-ups of these Table 2 rows from the paper's
    (the largest |log| of speedup_factors, summed over the rows), in words, with each
    factor's numbers (only_top: that factor's alone); empty without numbers."""
    total: dict[str, float] = {}
    parts = []
    for row in rows:
        for name, x, p, f in speedup_factors(row):
            total[name] = total.get(name, 0.0) + abs(math.log(f))
            parts.append((row["method"], name, x, p, f))
    if not total:
        return ""
    top = max(total, key=lambda k: (total[k], k))
    detail = "; ".join(f"{m} {n} {x:.3g} vs the paper's {p:.3g} (x{f:.2g})"
                       for m, n, x, p, f in parts if not only_top or n == top)
    return f"the {top} dominates the gap to the paper's speed-ups ({detail})"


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
        why = dominating_factor([rows[1], rows[2]])
        return _claim(c, "reproduced" if ok else "not reproduced",
                      f"PCISPH {sp:.2f}, i-LPSPH {si:.2f} (criterion: both > 1 and i-LPSPH > "
                      f"PCISPH){'; ' + why if why else ''}{step}", rows, timed=True)
    return _claim(c, "not measured", f"no complete WCSPH/PCISPH/i-LPSPH runs for {case}"
                  + _failed(rows), rows, timed=True)


def _between(x: float, p: float, lo: float, hi: float) -> bool:
    return _num(x) and _num(p) and p > 0 and lo <= x / p <= hi


def _pcisph_iterations_3d(t5, where: str = FIG5_WHERE) -> Claim:
    """PCISPH's mean iterations per step on the 3D water drop at the paper's protocol (t5)
    within -20 % / +20 % of the paper's 2.53."""
    c = "PCISPH needs 2.53 iterations per step on the 3D water drop (Fig. 5, after 4 s)"
    row = _row(t5, "water_drop_3d", "PCISPH") if t5 is not None else None
    if row is None or row["status"] != "complete" or not _num(row["avg_iterations"]):
        why = (f"the runs at the paper's protocol ({PROTOCOL_3D_S:g} s, experiments/fig5.toml) "
               "not run" if t5 is None else f"no complete PCISPH run in {where}")
        return _claim(c, "not measured", why + _failed([row]), [row])._replace(paper="2.53")
    x, p = float(row["avg_iterations"]), float(row["paper_avg_iterations"])
    ok = _between(x, p, 0.8, 1.2)
    return _claim(c, "reproduced" if ok else "not reproduced",
                  f"{x:.3g} ({where}{_over([row])}; criterion: within 20 % of the paper's "
                  f"{p:.3g})", [row])._replace(paper=f"{p:.3g}", ours=f"{x:.3g}")


def _step_cost_3d(t2) -> Claim:
    """PCISPH's cost per step against WCSPH's on Table 2's water drop (the paper's 3.06:
    (tsim dt) / (tsim_W dt_W)) within -20 % / +25 %."""
    c = ("Table 2 (water_drop_3d): a PCISPH step costs about 3.06 WCSPH steps (its tsim and "
         "dt)")
    rows = [_row(t2, "water_drop_3d", m) for m in ("WCSPH", "PCISPH")] if t2 is not None \
        else []
    if len(rows) < 2 or any(r is None or r["status"] != "complete" for r in rows) or \
            not _num(rows[1].get("step_cost_ratio", math.nan)):
        return _claim(c, "not measured", "no complete WCSPH/PCISPH runs in table2 "
                      "(water_drop_3d)" + _failed(rows), rows, timed=True)._replace(paper="3.06")
    x, p = float(rows[1]["step_cost_ratio"]), float(rows[1]["paper_step_cost_ratio"])
    ok = _between(x, p, 0.8, 1.25)
    return _claim(c, "reproduced" if ok else "not reproduced",
                  f"{x:.3g} WCSPH steps (our wall time per step over WCSPH's; criterion: "
                  f"0.8-1.25 x the paper's {p:.3g})", rows,
                  timed=True)._replace(paper=f"{p:.3g}", ours=f"{x:.3g}")


def _cost_lmax(t1) -> Claim:
    """Table 1's wall time rising with lmax on the paper's free-form rows (8.26 to 29.64 min):
    each at least 0.95 x the previous, the last above the first, all runs complete."""
    c = "Table 1: the cost of LPSPH rises with lmax (8.26 min at 0 to 29.64 min at inf)"
    if t1 is None:
        return _claim(c, "not measured", "table1 missing", timed=True)._replace(
            paper="8.26 to 29.64 min")
    used, _ = trend_rows(t1, "free")
    rows = [r for _, r in used]
    if any(r is None or r["status"] != "complete" for r in rows) or \
            not all(_num(r["wall_min"]) for r in rows):
        return _claim(c, "not measured", "complete LPSPH rows of table1 (free) missing"
                      + _failed(rows), rows, timed=True)._replace(paper="8.26 to 29.64 min")
    w = [float(r["wall_min"]) for r in rows]
    ok = all(b >= 0.95 * a for a, b in zip(w, w[1:], strict=False)) and w[-1] > w[0]
    text = " / ".join(f"{lm}: {v:.3g}" for (lm, _), v in zip(used, w, strict=True))
    return _claim(c, "reproduced" if ok else "not reproduced",
                  f"{text} min, the free form (criterion: each at least 0.95 x the previous, "
                  "the last above the first)", rows, timed=True)._replace(
        paper="8.26 to 29.64 min", ours=f"{w[0]:.3g} to {w[-1]:.3g} min")


def _t1_row(t1, lmax: str, redistance: str, green: str = "free"):
    if t1 is None:
        return None
    sel = t1[(t1.method == "LPSPH") & (t1.lmax == lmax) & (t1.redistance == redistance)
             & (t1.green == green)]
    return sel.iloc[0] if len(sel) else None


def _t1_pair(t1, c: str, paper: str, a, b):
    """The two Table 1 rows a claim compares, or the not-measured Claim."""
    rows = [a, b]
    if t1 is None or any(r is None for r in rows):
        return None, _claim(c, "not measured", "table1 missing" if t1 is None else
                            "the Table 1 rows it compares are not in table1", rows)._replace(
            paper=paper)
    if any(r["status"] == "not run" for r in rows):
        return None, _claim(c, "not measured", "the Table 1 rows it compares were not run: "
                            + "; ".join(_name(r) for r in rows if r["status"] == "not run"),
                            rows)._replace(paper=paper)
    if any(r["status"] != "complete" or not _num(r["mean_kgm3"]) for r in rows):
        return None, _claim(c, "not measured", "the Table 1 rows it compares did not complete"
                            + _failed(rows), rows)._replace(paper=paper)
    return (float(a["mean_kgm3"]), float(b["mean_kgm3"])), None


def _redistance_gain(t1) -> Claim:
    """The small gain from redistancing at lmax = h (6.84 against 7.44: 8 %): the mean error
    with redistancing below the one without, by at most 25 %."""
    c = ("Table 1: redistancing at lmax = h gives a minor gain (6.84 with against 7.44 "
         "without)")
    pair, nm = _t1_pair(t1, c, "6.84 vs 7.44", _t1_row(t1, "h", "yes"), _t1_row(t1, "h", "no"))
    if nm is not None:
        return nm
    y, n = pair
    gain = 1.0 - y / n if n > 0 else math.nan
    ok = _num(gain) and 0.0 < gain <= 0.25
    return _claim(c, "reproduced" if ok else "not reproduced",
                  f"{y:.3g} with, {n:.3g} without, a gain of {100 * gain:.3g} % (the paper's "
                  "8.1 %; criterion: with below without, by at most 25 %)",
                  [_t1_row(t1, "h", "yes"), _t1_row(t1, "h", "no")])._replace(
        paper="6.84 vs 7.44", ours=f"{y:.3g} vs {n:.3g}")


def _beyond_3h(t1) -> Claim:
    """No further gain beyond lmax = 3h (4.57 at 3h, 4.58 at inf): the mean error at inf not
    more than 10 % below the one at 3h."""
    c = "Table 1: no significant further gain beyond lmax = 3h (4.57 at 3h, 4.58 at inf)"
    a, b = _t1_row(t1, "3h", "yes"), _t1_row(t1, "inf", "yes")
    pair, nm = _t1_pair(t1, c, "4.57 vs 4.58", a, b)
    if nm is not None:
        return nm
    x3, xi = pair
    ok = xi >= 0.9 * x3
    return _claim(c, "reproduced" if ok else "not reproduced",
                  f"3h: {x3:.3g}, inf: {xi:.3g} (criterion: inf not more than 10 % below 3h)",
                  [a, b])._replace(paper="4.57 vs 4.58", ours=f"{x3:.3g} vs {xi:.3g}")


def _free_stable(t1) -> Claim:
    """The paper's LPSPH rows (the free-space Green's function) run stably to the end: every
    such Table 1 row complete."""
    c = ("Table 1: every LPSPH row with the paper's free-space Green's function runs stably "
         "to the end")
    rows = [] if t1 is None else [r for _, r in t1[(t1.method == "LPSPH") & (t1.green == "free")
                                                    & (t1.status != "not run")].iterrows()]
    if not rows:
        return _claim(c, "not measured", "no LPSPH rows of table1 (free) were run")._replace(
            paper="all stable")
    bad = [r for r in rows if r["status"] != "complete"]
    text = (f"{len(rows) - len(bad)} of {len(rows)} complete" + _failed(bad)
            + " (criterion: every run complete)")
    return _claim(c, "not reproduced" if bad else "reproduced", text, rows)._replace(
        paper="all stable", ours=f"{len(rows) - len(bad)} of {len(rows)} complete")


def claims(t1, t2, t5=None, t5_where: str = FIG5_WHERE) -> list[Claim]:
    """The claims of the paper we check, each a Claim (claim, verdict, numbers, rests_on,
    flagged); t5: the 3D iteration runs at the paper's protocol (``tables.fig5_table``), which
    the 3D iteration claims read (None: not run); t5_where: what those runs are."""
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
        _iterations_3d(t2, t5, t5_where),
        # 8. PCISPH's 3D iterations (2.53)
        _pcisph_iterations_3d(t5, t5_where),
        # 9. PCISPH's cost per step against WCSPH's, 3D (3.06)
        _step_cost_3d(t2),
        # 10. Table 1's cost rising with lmax (8.26 to 29.64 min)
        _cost_lmax(t1),
        # 11. the small gain from redistancing at lmax = h (6.84 vs 7.44)
        _redistance_gain(t1),
        # 12. no further gain beyond 3h (4.57 vs 4.58)
        _beyond_3h(t1),
        # 13. the free-space LPSPH rows are stable
        _free_stable(t1),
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


def flag_effects(c: Claim) -> str:
    """What each flag of a claim does to its verdict, in words: the verdict follows the
    claim's criterion, so a flag never turns it; it says what the verdict compares (the
    accuracy flag) or rests on (flagged runs, quantities not recorded, compile time)."""
    if c.verdict == "not measured":
        return "no verdict, so no flag acts on one"
    keep = f"the verdict stays {c.verdict} (its criterion does not read it)"
    out = []
    if "NOT the same measured accuracy" in c.numbers:
        out.append(f"accuracy (the time means of the per-step max errors differ by more than "
                   f"a factor {SAME_ACCURACY:g}): {keep}, but it compares iteration counts at "
                   "different accuracies")
    elif "the same measured accuracy" in c.numbers:
        out.append("accuracy: the same measured accuracy, nothing to qualify")
    elif "same measured accuracy is not known" in c.numbers:
        out.append(f"accuracy not known (errors not recorded): {keep}")
    if c.flagged:
        out.append(f"flagged runs ({len(c.flagged)}): {keep}; its numbers include those runs' "
                   "clamp events, stalled or capped steps or compile time")
    if c.not_recorded:
        out.append(f"not recorded ({', '.join(c.not_recorded)}): {keep}; whether its runs "
                   "carry such events is not known")
    return "; ".join(out) or "no flags"


def rests_on_text(c: Claim) -> str:
    """The runs a verdict rests on, for a table cell: what must be said first, in bold."""
    if not c.rests_on:
        return "no runs"
    head = (f"**{flag_text(c)}**. " if c.marked else "no clamp events, stalled steps or steps "
            "at max_iterations. ")
    return head + "Runs: " + ", ".join(c.rests_on)
