"""The paper's published tables (lpsph.inputs.paper)."""

import numpy as np

from lpsph.inputs.paper import paper_number, read_paper


def test_paper_number_reads_the_paper_tables():
    """The paper's numbers come from its files (lpsph/data/paper/), NaN where it has none."""
    p2 = read_paper("table2")
    w2 = p2[(p2.case == "water_drop_3d") & (p2.method == "WCSPH")].iloc[0]
    assert paper_number("table2", "dt_s", "water_drop_3d", "wcsph") == float(w2.dt_s)
    assert paper_number("table2", "speedup", "dam_break_2d", "ilpsph") == float(
        p2[(p2.case == "dam_break_2d") & (p2.method == "i-LPSPH")].speedup.iloc[0])
    assert np.isnan(paper_number("table2", "dt_s", "dam_break_2d", "lpsph"))
    assert np.isnan(paper_number("table2", "B_Pa", "dam_break_2d", "pcisph"))
