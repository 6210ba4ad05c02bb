"""The paper's claims in results/REPORT.md (``lpsph.pipeline.claims.claims``): each verdict follows the
numbers, reproduced where they satisfy the claim's criterion and not reproduced where they do
not, on tables of exactly the shape ``lpsph.pipeline.tables.table1`` / ``table2`` return (taken from
those functions on an empty results folder, then filled with chosen numbers)."""

import math

import pytest

from lpsph.pipeline.report import LMAX_ORDER, claims
from lpsph.pipeline.tables import table1, table2

# the order claims() returns
(ITER, MONO, WCSPH, SPEED_2D, SPEED_3D, MONO_D, ITER_3D, PCISPH_3D, STEP_COST, COST_LMAX,
 REDIST, BEYOND_3H, FREE_STABLE) = range(13)
N_CLAIMS = 13


@pytest.fixture
def tables(tmp_path):
    """Table 1 and 2 with every run complete and every claim holding (the paper's numbers)."""
    t1, _ = table1(tmp_path)
    t2, _ = table2(tmp_path)
    t1["mean_kgm3"] = t1["paper_mean_kgm3"]
    t1["status"] = "complete"
    t1["wall_min"] = t1["paper_tsim_min"]
    t2["avg_iterations"] = t2["paper_avg_iterations"]
    t2["speedup"] = t2["paper_speedup"]
    t2["step_cost_ratio"] = t2["paper_step_cost_ratio"]
    t2["status"] = "complete"
    return t1, t2


def _verdicts(t1, t2):
    """The verdicts, the 3D iteration claim on the 3D rows of t2 standing for the runs at the
    paper's protocol (Fig. 5's 4 s)."""
    return [c.verdict for c in claims(t1, t2, t2)]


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
    """The paper's own numbers meet every criterion: all verdicts read reproduced (the
    Dirichlet rows carry the same numbers in the fixture)."""
    assert _verdicts(*tables) == ["reproduced"] * N_CLAIMS
    assert N_CLAIMS >= 12


def test_missing_tables_are_not_measured():
    assert _verdicts(None, None) == ["not measured"] * N_CLAIMS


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


def test_dirichlet_trend_leaves_out_the_free_lmax0_row(tables):
    """Two Green's functions are not one trend: with the Dirichlet rows falling from h to inf
    and the free lmax 0 row far below them, the Dirichlet trend compares h to inf only and
    says that lmax 0 was left out (mixing them in would read 'not reproduced'); a Dirichlet
    lmax 0 row (a reading that ran it so) belongs to the trend again."""
    t1, t2 = tables
    _set_means(t1, [2.0, 9.0, 7.0, 6.0, 5.0])
    c = claims(t1, t2)[MONO_D]
    assert c.verdict == "reproduced", c
    assert "lmax 0 left out" in c.numbers and "0: 2" not in c.numbers
    assert claims(t1, t2)[MONO].verdict == "not reproduced"  # the free trend: 2 -> 9 rises
    t1.loc[_lp_rows(t1, "0", "no"), "green"] = "dirichlet"
    c = claims(t1, t2)[MONO_D]
    assert c.verdict == "not reproduced" and "0: 2" in c.numbers and "left out" not in c.numbers
    f = claims(t1, t2)[MONO]  # now the free trend has no lmax 0 row of its own
    assert "lmax 0 left out" in f.numbers and f.verdict == "reproduced"


def test_verdicts_name_their_rows_and_flag_clamps_stalls_and_caps(tables):
    """Each verdict names the rows it rests on; a row with clamp events, stalled steps or
    steps at max_iterations is flagged with its counts, a quantity some files do not record
    is named with how many runs lack it, a clean run is not flagged; the verdict itself is
    unchanged."""
    t1, t2 = tables
    for t in (t1, t2):
        t["run_id"] = [f"{i:012x}" for i in range(len(t))]
        for col in ("wall_clamps", "steps_stalled", "steps_at_max_iterations"):
            t[col] = 0
    before = _verdicts(t1, t2)
    _set(t2, "dam_break_2d", "i-LPSPH", "wall_clamps", 54)
    _set(t2, "dam_break_2d", "PCISPH", "steps_at_max_iterations", 2)
    t1["steps_stalled"] = t1["steps_stalled"].astype(object)
    t1.loc[_lp_rows(t1, "2h", "yes") & (t1.green == "free"), "steps_stalled"] = "n/a"
    cs = claims(t1, t2, t2)
    assert [c.verdict for c in cs] == before
    it = cs[ITER]
    assert len(it.rests_on) == 2 and all("dam_break_2d" in r for r in it.rests_on)
    assert set(it.flagged) == {"i-LPSPH (dam_break_2d): 54 clamp events",
                               "PCISPH (dam_break_2d): 2 steps at max_iterations"}
    assert cs[MONO].flagged == () and cs[MONO].marked
    assert cs[MONO].not_recorded == ("stalled steps (1 of 5 runs)",)
    assert not cs[MONO_D].marked  # the Dirichlet rows are clean
    assert len(cs[MONO_D].rests_on) == 4  # h, 2h, 3h, inf (lmax 0 is the free form)
    assert len(cs[SPEED_3D].rests_on) == 3 and not cs[SPEED_3D].marked
    assert any("000000000000" in r for r in cs[WCSPH].rests_on)  # the WCSPH row, first


def test_speedup_verdicts_flag_compile_time_and_only_they(tables):
    """A speed-up divides wall times: a run that spent more than 1 % of its wall time in
    numba's compiler is flagged with its seconds, one whose file does not record it is named
    as not recorded; the iteration claim on the same rows is not flagged for either, and the
    verdicts stay as the numbers say."""
    t1, t2 = tables
    t2["run_id"] = [f"{i:012x}" for i in range(len(t2))]
    t2["wall_min"] = 1.0
    t2["compile_s"] = 0.1
    before = _verdicts(t1, t2)
    assert not claims(t1, t2)[SPEED_2D].marked
    _set(t2, "dam_break_2d", "PCISPH", "compile_s", 16.7)
    t2["compile_s"] = t2["compile_s"].astype(object)
    _set(t2, "dam_break_2d", "i-LPSPH", "compile_s", "n/a")
    cs = claims(t1, t2, t2)
    assert [c.verdict for c in cs] == before
    assert cs[SPEED_2D].flagged == (
        "PCISPH (dam_break_2d): 16.7 s of its 60 s wall time in the compiler",)
    assert cs[SPEED_2D].not_recorded == ("compile time (1 of 3 runs)",)
    assert not cs[ITER].marked and not cs[SPEED_3D].marked


@pytest.mark.parametrize("peak,max_mean,same", [(1.05, 0.95, True), (3.5, 0.95, True),
                                                (1.0, 1.2, False)])
def test_iteration_claims_say_whether_the_accuracy_was_the_same(tables, peak, max_mean, same):
    """The same measured accuracy is the time means of the per-step max errors within a
    factor 1.2: one step's spike (the largest per-step max, 3.5 % against 1.0 %) does not
    make it different, time means of 1.2 % against 0.95 % do, and the claim says so; missing
    errors: not known."""
    t1, t2 = tables
    for m, p, mm in (("PCISPH", 1.0, 0.95), ("i-LPSPH", peak, max_mean)):
        _set(t2, "dam_break_2d", m, "error_mean_pct", 0.3)
        _set(t2, "dam_break_2d", m, "error_max_mean_pct", mm)
        _set(t2, "dam_break_2d", m, "error_max_peak_pct", p)
    c = claims(t1, t2)[ITER]
    assert ("NOT the same measured accuracy" in c.numbers) is not same
    assert ("; the same measured accuracy" in c.numbers) is same
    assert f"{peak:.3g}" in c.numbers  # the spike is shown, not judged
    assert "not known" in claims(t1, t2, t2)[ITER_3D].numbers  # no errors in the 3D rows


def test_iterations_3d_read_the_runs_at_the_papers_protocol(tables):
    """Claim 7 reads the runs at the paper's protocol (Fig. 5's 4 s, t5), not Table 2's 2 s
    runs; without them it is not measured and names what the Table 2 runs give."""
    t1, t2 = tables
    t5 = t2.copy()
    _set(t5, "water_drop_3d", "i-LPSPH", "avg_iterations", 17.16)
    _set(t5, "water_drop_3d", "PCISPH", "avg_iterations", 2.79)
    t5["t_final_s"] = 4.0
    c = claims(t1, t2, t5)[ITER_3D]
    assert c.verdict == "not reproduced" and "17.16 vs 2.79" in c.numbers
    assert "fig5" in c.numbers and "over 4 s" in c.numbers
    assert claims(t1, t5, t2)[ITER_3D].verdict == "reproduced"  # t2 as the protocol runs
    c = claims(t1, t2)[ITER_3D]
    assert c.verdict == "not measured" and "not the paper's protocol" in c.numbers
    assert "1.47 vs 2.53" in c.numbers


def test_flags_count_in_words_one_and_many():
    from lpsph.pipeline.tables import flags

    row = {"wall_clamps": 1, "steps_stalled": 24, "steps_at_max_iterations": 1}
    assert flags(row) == ["1 clamp event", "24 stalled steps", "1 step at max_iterations"]
    assert flags({"wall_clamps": 0, "steps_stalled": "n/a", "steps_at_max_iterations": 2}) == [
        "stalled steps not recorded", "2 steps at max_iterations"]


def test_flag_effects_say_what_each_flag_does_to_the_verdict(tables):
    """A flag never turns a verdict: the accuracy flag says the verdict compares different
    accuracies, a flagged run that the numbers include it, a missing quantity that it is not
    known; a claim without a verdict has no flag acting on one."""
    from lpsph.pipeline.claims import flag_effects

    t1, t2 = tables
    for m, mm in (("PCISPH", 0.9), ("i-LPSPH", 1.5)):
        _set(t2, "dam_break_2d", m, "error_mean_pct", 0.3)
        _set(t2, "dam_break_2d", m, "error_max_mean_pct", mm)
        _set(t2, "dam_break_2d", m, "error_max_peak_pct", mm)
    t2["wall_clamps"] = 0
    _set(t2, "dam_break_2d", "i-LPSPH", "wall_clamps", 3)
    c = claims(t1, t2, t2)[ITER]
    text = flag_effects(c)
    assert c.verdict == "reproduced"
    assert "the verdict stays reproduced" in text and "different accuracies" in text
    assert "flagged runs (1)" in text
    assert flag_effects(claims(None, None)[ITER]) == "no verdict, so no flag acts on one"


def test_speedup_reason_names_the_dominating_factor(tables):
    """The speed-up claims say which factor of Table 2 (time-step ratio, iterations per step,
    cost per iteration) separates our speed-ups from the paper's, from the numbers: our time-
    step ratio 7.1 against 34.25 dominates; with the paper's step ratio and a tenfold cost
    per iteration, that cost does."""
    t1, t2 = tables
    t2["dt_ratio"] = t2["paper_dt_ratio"]
    t2["iteration_cost_ratio"] = t2["paper_iteration_cost_ratio"]
    for m in ("PCISPH", "i-LPSPH"):
        _set(t2, "dam_break_2d", m, "dt_ratio", 7.1)
    c = claims(t1, t2, t2)[SPEED_2D]
    assert "the time-step ratio dominates" in c.numbers and "machine" not in c.numbers
    assert "7.1 vs the paper's 34.2" in c.numbers
    t2["dt_ratio"] = t2["paper_dt_ratio"]
    for m in ("PCISPH", "i-LPSPH"):
        row = (t2.case == "water_drop_3d") & (t2.method == m)
        t2.loc[row, "iteration_cost_ratio"] = 10 * t2.loc[row, "paper_iteration_cost_ratio"]
    c3 = claims(t1, t2, t2)[SPEED_3D]
    assert "the cost per iteration (WCSPH steps) dominates" in c3.numbers


def test_the_claims_beside_the_disagreements(tables):
    """The agreements are rows too: PCISPH's 3D iterations within 20 % of 2.53 (2.528 is,
    2.79 is), its step within 0.8-1.25 x the paper's 3.06 WCSPH steps (3.13 is), Table 1's
    cost rising with lmax, redistancing's minor gain at lmax = h (a loss or a gain above 25 %
    is not), nothing gained beyond 3h (inf 20 % below 3h is a gain), every free-space row
    stable (a diverged one is not, and its time and reason are named)."""
    t1, t2 = tables
    t5 = t2.copy()
    _set(t5, "water_drop_3d", "PCISPH", "avg_iterations", 2.528)
    c = claims(t1, t2, t5)
    assert c[PCISPH_3D].verdict == "reproduced" and c[PCISPH_3D].paper == "2.53"
    _set(t5, "water_drop_3d", "PCISPH", "avg_iterations", 3.2)
    assert claims(t1, t2, t5)[PCISPH_3D].verdict == "not reproduced"
    assert claims(t1, t2)[PCISPH_3D].verdict == "not measured"  # no runs at the protocol
    assert c[STEP_COST].paper == "3.06"
    _set(t2, "water_drop_3d", "PCISPH", "step_cost_ratio", 3.13)
    assert claims(t1, t2, t2)[STEP_COST].verdict == "reproduced"
    _set(t2, "water_drop_3d", "PCISPH", "step_cost_ratio", 4.5)
    assert claims(t1, t2, t2)[STEP_COST].verdict == "not reproduced"
    free = (t1.method == "LPSPH") & (t1.green == "free")
    t1.loc[free & (t1.lmax == "inf"), "wall_min"] = 5.0  # cheaper than lmax 0
    assert claims(t1, t2, t2)[COST_LMAX].verdict == "not reproduced"
    for yes, verdict in ((6.84, "reproduced"), (7.6, "not reproduced"),
                         (4.0, "not reproduced")):
        t1.loc[free & (t1.lmax == "h") & (t1.redistance == "yes"), "mean_kgm3"] = yes
        assert claims(t1, t2, t2)[REDIST].verdict == verdict, yes
    t1.loc[free & (t1.lmax == "inf"), "mean_kgm3"] = 0.8 * 4.57
    assert claims(t1, t2, t2)[BEYOND_3H].verdict == "not reproduced"
    t1.loc[free & (t1.lmax == "2h"), ["status", "t_final_s", "reason"]] = \
        ["diverged", 1.25, "max density error 0.6"]
    st = claims(t1, t2, t2)[FREE_STABLE]
    assert st.verdict == "not reproduced" and "diverged at t = 1.25 s" in st.numbers
    assert "5 of 6 complete" in st.numbers


def test_a_claim_on_rows_not_run_says_which(tables):
    """A Table 1 comparison whose rows were not run is not measured and names them; one whose
    row diverged says so with its time."""
    t1, t2 = tables
    no = (t1.method == "LPSPH") & (t1.lmax == "h") & (t1.redistance == "no")
    t1.loc[no, "status"] = "not run"
    c = claims(t1, t2, t2)[REDIST]
    assert c.verdict == "not measured" and "were not run: LPSPH lmax=h, no redistance" in c.numbers
    t1.loc[no, ["status", "t_final_s"]] = ["diverged", 0.5]
    c = claims(t1, t2, t2)[REDIST]
    assert c.verdict == "not measured" and "diverged at t = 0.5 s" in c.numbers
