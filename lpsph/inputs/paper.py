"""The paper's published tables (He et al. 2012, Tables 1 and 2), shipped with the package in
lpsph/data/paper/ (paper_table1.csv, paper_table2.csv; each names its source in its header).

They are inputs as much as references: an experiment spec may take a number parameter from
the paper's Table 2 (``{ paper_table2 = "dt_s" }``), and the tables print the paper's numbers
beside ours.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from lpsph.inputs import registry

PAPER_DIR = Path(__file__).resolve().parents[1] / "data" / "paper"  # shipped with the package


def read_paper(name: str) -> pd.DataFrame:
    """The paper's table ``name`` (table1, table2) as strings, exactly as published."""
    return pd.read_csv(PAPER_DIR / f"paper_{name}.csv", comment="#", dtype=str,
                       keep_default_na=False)


def paper_number(table: str, column: str, case: str, solver: str) -> float:
    """The paper's published number in ``column`` of its table (table1, table2) for a case
    (scene) and solver; NaN where the paper gives none."""
    paper = read_paper(table)
    method = registry.label(solver)
    rows = paper[paper["method"] == method]
    if "case" in paper:
        rows = rows[rows["case"] == case]
    if not (len(rows) and column in rows):
        return math.nan
    try:
        return float(rows[column].iloc[0])
    except (TypeError, ValueError):
        return math.nan
