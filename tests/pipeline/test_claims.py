"""The paper's claims in results/REPORT.md (``lpsph.pipeline.claims.claims``): each verdict follows the
numbers, reproduced where they satisfy the claim's criterion and not reproduced where they do
not, on tables of exactly the shape ``lpsph.pipeline.tables.table1`` / ``table2`` return (taken from
those functions on an empty results folder, then filled with chosen numbers)."""

import math

import pytest

from lpsph.pipeline.report import LMAX_ORDER, claims
from lpsph.pipeline.tables import table1, table2

ITER, MONO, WCSPH, SPEED_2D, SPEED_3D, MONO_D, ITER_3D = range(7)  # the order claims() returns


@pytest.fixture
def tables(tmp_path):
    """Table 1 and 2 with every run complete and every claim holding (the paper's numbers)."""
    t1, _ = table1(tmp_path)
    t2, _ = table2(tmp_path)
    t1["mean_kgm3"] = t1["paper_mean_kgm3"]
    t1["status"] = "complete"
    t2["avg_iterations"] = t2["paper_avg_iterations"]
    t2["speedup"] = t2["paper_speedup"]
    t2["status"] = "complete"
    return t1, t2


def _verdicts(t1, t2):
    return [v for _, v, _ in claims(t1, t2)]


def _lp_rows(t1, lmax, redistance):
    """Table 1 rows of one LPSPH variant (both Green's functions when lmax > 0)."""
    return (t1.method == "LPSPH") & (t1.lmax == lmax) & (t1.redistance == redistance)


def _set(t2, case, method, col, value):
    t2.loc[(t2.case == case) & (t2.method == method), col] = value


def test_tables_have_the_expected_shape(tables):
    """The rows the claims look up exist: WCSPH first in Table 1, every lmax of the claim,
    two Green's functions for lmax > 0; Table 2 has the three methods for both cases."""
    t1, t2 = tables
    assert t1.method.iloc[0] == "WCSPH" and "green" in t1.columns
    for lmax, red in LMAX_ORDER:
        greens = sorted(t1[_lp_rows(t1, lmax, red)].green)
        assert greens == (["free"] if lmax == "0" else ["dirichlet", "free"]), (lmax, greens)
    for case in ("dam_break_2d", "water_drop_3d"):
        assert sorted(t2[t2.case == case].method) == ["PCISPH", "WCSPH", "i-LPSPH"]


def test_paper_numbers_reproduce_every_claim(tables):
    """The paper's own numbers meet every criterion: all seven verdicts read reproduced (the
    Dirichlet rows carry the same numbers in the fixture)."""
    assert _verdicts(*tables) == ["reproduced"] * 7


def test_missing_tables_are_not_measured():
    assert _verdicts(None, None) == ["not measured"] * 7


@pytest.mark.parametrize("ratio,verdict", [(0.36, "reproduced"), (0.66, "reproduced"),
                                           (0.30, "not reproduced"), (0.90, "not reproduced"),
                                           (1.5, "not reproduced")])
def test_iteration_ratio_verdict(tables, ratio, verdict):
    """i-LPSPH / PCISPH iterations (2D) within 0.36-0.66: reproduced; outside: not."""
    t1, t2 = tables
    _set(t2, "dam_break_2d", "PCISPH", "avg_iterations", 4.0)
    _set(t2, "dam_break_2d", "i-LPSPH", "avg_iterations", 4.0 * ratio)
    c = claims(t1, t2)[ITER]
    assert c[1] == verdict, c
    assert f"ratio {ratio:.2f}" in c[2]
    _set(t2, "dam_break_2d", "i-LPSPH", "avg_iterations", math.nan)
    assert claims(t1, t2)[ITER][1] == "not measured"


def _set_means(t1, values):
    """LPSPH mean errors along LMAX_ORDER (both Green's functions alike)."""
    for (lmax, red), v in zip(LMAX_ORDER, values, strict=True):
        t1.loc[_lp_rows(t1, lmax, red), "mean_kgm3"] = v


@pytest.mark.parametrize("values,verdict", [
    ([9.0, 7.0, 6.0, 5.0, 4.5], "reproduced"),
    ([9.0, 9.4, 6.0, 5.0, 4.5], "reproduced"),  # a rise within 5 % is tolerated
    ([9.0, 9.6, 6.0, 5.0, 4.5], "not reproduced"),  # a rise of 6.7 %
    ([9.0, 7.0, 6.0, 5.0, 5.5], "not reproduced"),  # rises 10 % at the end
    ([9.0, 9.0, 9.0, 9.0, 9.0], "not reproduced"),  # flat: the last is not below the first
    ([4.0, 5.0, 6.0, 7.0, 9.0], "not reproduced"),  # grows
])
def test_table1_trend_verdict(tables, values, verdict):
    t1, t2 = tables
    _set_means(t1, values)
    c = claims(t1, t2)[MONO]
    assert c[1] == verdict, c


def test_table1_trend_needs_complete_runs(tables):
    """A falling trend with one diverged run is not a result: not reproduced, and said so."""
    t1, t2 = tables
    t1.loc[_lp_rows(t1, "2h", "yes"), "status"] = "diverged"
    c = claims(t1, t2)[MONO]
    assert c[1] == "not reproduced" and "did not complete" in c[2] and "(diverged)" in c[2]
    t1.loc[_lp_rows(t1, "2h", "yes"), "mean_kgm3"] = math.nan
    assert claims(t1, t2)[MONO][1] == "not measured"


def test_table1_trend_counts_the_papers_free_form(tables):
    """The claim quotes the paper's numbers, which are the free form's: when only the
    Dirichlet rows fall and the free-form rows grow, the claim is not reproduced."""
    t1, t2 = tables
    _set_means(t1, [9.0, 7.0, 6.0, 5.0, 4.5])
    free = (t1.method == "LPSPH") & (t1.green == "free") & (t1.lmax != "0")
    t1.loc[free, "mean_kgm3"] = [9.5, 10.0, 11.0, 12.0, 13.0]
    assert claims(t1, t2)[MONO][1] != "reproduced"


@pytest.mark.parametrize("wcsph,verdict", [(23.28, "reproduced"), (12.0, "not reproduced"),
                                           (8.0, "not reproduced")])
def test_wcsph_error_above_lpsph_verdict(tables, wcsph, verdict):
    """WCSPH's mean error above every LPSPH row (here 4.57-8.96 kg/m^3): reproduced; below
    any one of them (12 is above all but one row set to 15): not."""
    t1, t2 = tables
    t1.loc[0, "mean_kgm3"] = wcsph
    if wcsph == 12.0:
        t1.loc[_lp_rows(t1, "h", "no"), "mean_kgm3"] = 15.0
    c = claims(t1, t2)[WCSPH]
    assert c[1] == verdict, c
    assert f"WCSPH {wcsph:.3g}" in c[2]


@pytest.mark.parametrize("case,index", [("dam_break_2d", SPEED_2D), ("water_drop_3d", SPEED_3D)])
@pytest.mark.parametrize("pcisph,ilpsph,verdict", [
    (10.0, 16.0, "reproduced"),
    (1.2, 1.3, "reproduced"),  # magnitudes are not part of the criterion
    (10.0, 8.0, "not reproduced"),  # i-LPSPH slower than PCISPH
    (0.8, 1.5, "not reproduced"),  # PCISPH slower than WCSPH
])
def test_speedup_verdict(tables, case, index, pcisph, ilpsph, verdict):
    t1, t2 = tables
    _set(t2, case, "PCISPH", "speedup", pcisph)
    _set(t2, case, "i-LPSPH", "speedup", ilpsph)
    c = claims(t1, t2)[index]
    assert c[1] == verdict, c
    assert f"PCISPH {pcisph:.2f}, i-LPSPH {ilpsph:.2f}" in c[2]
    other = SPEED_3D if index == SPEED_2D else SPEED_2D
    assert claims(t1, t2)[other][1] == "reproduced"  # the other case keeps the paper's numbers


def test_speedup_needs_complete_runs(tables):
    """The claim's own fallback reads "no complete WCSPH/PCISPH/i-LPSPH runs": a speed-up of
    a run that diverged (it stopped before t_end) is no result."""
    t1, t2 = tables
    _set(t2, "dam_break_2d", "i-LPSPH", "status", "diverged")
    assert claims(t1, t2)[SPEED_2D][1] != "reproduced"


@pytest.mark.parametrize("ratio,verdict", [(0.58, "reproduced"), (0.40, "not reproduced"),
                                           (0.76, "not reproduced")])
def test_iterations_3d_criterion(tables, ratio, verdict):
    """The 3D iteration claim (Table 2 water drop, Fig. 5): the ratio within 0.41-0.75."""
    t1, t2 = tables
    _set(t2, "water_drop_3d", "PCISPH", "avg_iterations", 2.5)
    _set(t2, "water_drop_3d", "i-LPSPH", "avg_iterations", 2.5 * ratio)
    assert _verdicts(t1, t2)[ITER_3D] == verdict
