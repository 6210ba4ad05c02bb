"""The paper's claims, each with a verdict (reproduced / not reproduced / not measured) and
the numbers behind it, read from Table 1 and Table 2 as ``lpsph.pipeline.tables`` builds them
(the report's claims table and the readings table use the same logic)."""

from __future__ import annotations

import math

LMAX_ORDER = [("0", "no"), ("h", "yes"), ("2h", "yes"), ("3h", "yes"), ("inf", "yes")]


def _num(v) -> bool:
    return isinstance(v, int | float) and math.isfinite(v)


def _trend(t1, green: str) -> tuple[str, str, str]:
    """Claim 2 on the Table 1 rows of one Green's function (lmax 0 has one row)."""
    c = ("Table 1: the mean density error of LPSPH falls as lmax grows (8.96 at 0 to 4.58 at "
         "inf, with redistancing)")
    if green != "free":
        c += f"; with the {green} Green's function (our default, not the paper's)"
    if t1 is None:
        return (c, "not measured", "table1 missing")
    vals, ok_all = [], True
    for lmax, red in LMAX_ORDER:
        row = t1[(t1.method == "LPSPH") & (t1.lmax == lmax) & (t1.redistance == red)
                 & (((t1.green == green) | (t1.lmax == "0")) if "green" in t1 else True)]
        v = float(row.mean_kgm3.iloc[0]) if len(row) else math.nan
        st = row.status.iloc[0] if len(row) else "not run"
        ok_all &= st == "complete"
        vals.append((lmax, v, st))
    if not all(_num(v) for _, v, _ in vals):
        return (c, "not measured", "LPSPH rows of table1 missing")
    mono = all(b <= a * 1.05 for (_, a, _), (_, b, _) in zip(vals, vals[1:], strict=False)) and \
        vals[-1][1] < vals[0][1]
    text = ", ".join(f"{lm}: {v:.3g}" + ("" if st == "complete" else f" ({st})")
                     for lm, v, st in vals) + " kg/m^3"
    verdict = "reproduced" if mono and ok_all else "not reproduced"
    if mono and not ok_all:
        text += "; some runs did not complete, so the trend is not a result"
    return (c, verdict, text + " (criterion: each within 5 % of or below the previous, last "
            "below first, all runs complete)")


def _iterations(t2, case: str, paper: str, bounds: tuple[float, float],
                ratio_paper: float) -> tuple[str, str, str]:
    """i-LPSPH about half the iterations of PCISPH in one Table 2 case: the ratio of the
    mean iterations per step within bounds (the paper's ratio -30 % / +30 %)."""
    c = f"i-LPSPH needs about half the iterations of PCISPH ({paper})"
    if t2 is None:
        return (c, "not measured", "table2 missing")
    d = t2[(t2.case == case)].set_index("method")
    ip, pc = d.loc["i-LPSPH", "avg_iterations"], d.loc["PCISPH", "avg_iterations"]
    done = all(d.loc[m, "status"] == "complete" for m in ("PCISPH", "i-LPSPH"))
    if _num(ip) and _num(pc) and pc > 0 and done:
        ratio = ip / pc
        ok = bounds[0] <= ratio <= bounds[1]
        return (c, "reproduced" if ok else "not reproduced",
                f"{ip:.2f} vs {pc:.2f} (ratio {ratio:.2f}; criterion {bounds[0]:.2f}-"
                f"{bounds[1]:.2f} around the paper's {ratio_paper:.2f})")
    where = "table2" if case == "dam_break_2d" else f"table2 ({case})"
    return (c, "not measured", f"no complete PCISPH/i-LPSPH runs in {where}")


def claims(t1, t2) -> list[tuple[str, str, str]]:
    """(claim, verdict, our numbers) for each claim of the paper we check."""
    out = []
    # 1. iterations: i-LPSPH about half of PCISPH (2D)
    out.append(_iterations(t2, "dam_break_2d", "2D dam break: 1.70 vs 3.35", (0.36, 0.66),
                           0.51))
    # 2. Table 1: mean density error falls as lmax grows (the paper's free form)
    out.append(_trend(t1, "free"))
    # 3. WCSPH error above LPSPH
    c = "Table 1: WCSPH has a larger mean density error than every LPSPH variant (23.28 kg/m^3)"
    if t1 is not None and _num(t1.mean_kgm3.iloc[0]) and t1.status.iloc[0] == "complete":
        w = float(t1.mean_kgm3.iloc[0])
        lp = [float(v) for v, st in zip(t1.mean_kgm3.iloc[1:], t1.status.iloc[1:], strict=True)
              if _num(v) and st == "complete"]
        ok = bool(lp) and all(w > v for v in lp)
        out.append((c, "reproduced" if ok else "not reproduced",
                    f"WCSPH {w:.3g}, LPSPH {min(lp):.3g}-{max(lp):.3g} kg/m^3" if lp
                    else f"WCSPH {w:.3g}"))
    else:
        out.append((c, "not measured", "table1 missing"))
    # 4/5. Table 2 speed-ups
    for case, paper in (("dam_break_2d", "PCISPH 10.39, i-LPSPH 16.38"),
                        ("water_drop_3d", "PCISPH 16.78, i-LPSPH 22.76")):
        c = f"Table 2 ({case}): speed-up over WCSPH {paper}; i-LPSPH faster than PCISPH"
        if t2 is None:
            out.append((c, "not measured", "table2 missing"))
            continue
        d = t2[t2.case == case].set_index("method")
        sp, si = d.loc["PCISPH", "speedup"], d.loc["i-LPSPH", "speedup"]
        done = all(d.loc[m, "status"] == "complete" for m in ("WCSPH", "PCISPH", "i-LPSPH"))
        if _num(sp) and _num(si) and done:
            ok = sp > 1 and si > sp
            out.append((c, "reproduced" if ok else "not reproduced",
                        f"PCISPH {sp:.2f}, i-LPSPH {si:.2f} (criterion: both > 1 and i-LPSPH > "
                        f"PCISPH; magnitudes depend on machine and run length)"))
        else:
            out.append((c, "not measured", f"no complete WCSPH/PCISPH/i-LPSPH runs for {case}"))
    # 6. the Table 1 trend with our default Green's function (a reading, listed last)
    out.append(_trend(t1, "dirichlet"))
    # 7. iterations in 3D (Table 2's water drop, the paper's Fig. 5): 1.47 vs 2.53
    out.append(_iterations(t2, "water_drop_3d", "3D water drop, Table 2 and Fig. 5: 1.47 vs "
                           "2.53", (0.41, 0.75), 0.58))
    return out
