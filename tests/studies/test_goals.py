"""Each verification case's error against its goal (lpsph.studies.verify.goals): synthetic
tables, no runs."""

import pandas as pd

from lpsph.studies.verify import goals as vg


def test_verdicts_by_solver_status_and_limit(tmp_path):
    pd.DataFrame({"method": ["DFSPH", "PCISPH", "IISPH", "WCSPH", "PBF"],
                  "solver": ["dfsph", "pcisph", "iisph", "wcsph", "pbf"],
                  "dx": 0.025, "status": ["complete", "complete", "diverged", "complete",
                                          "complete"],
                  "error_pct": [0.34, -1.16, 0.5, 0.3, float("nan")]}
                 ).to_csv(tmp_path / "elliptical_drop.csv", index=False)
    t = vg.goal_table(tmp_path)
    drop = t[t.case == "elliptical_drop"].set_index("solver")["verdict"].to_dict()
    # |+0.34| <= 1 met; |-1.16| > 1 missed (a signed error counts by its magnitude); a run
    # that did not complete is diverged whatever its number; WCSPH has no goal on the drop
    assert drop == {"dfsph": "met", "pcisph": "missed", "iisph": "diverged", "wcsph": "no goal",
                    "pbf": "no goal"}
    assert set(t[t.case == "poiseuille"].verdict) == {"not run"}
    paths = vg.write_goals(tmp_path)
    assert [p.name for p in paths] == ["verification_goals.csv", "verification_goals.md"]
    md = paths[1].read_text()
    assert "1 met, 1 missed, 1 diverged" in md and "no goal" not in md.split("\n\n", 1)[1]


def test_a_goal_without_its_column_is_not_measured_and_no_table_writes_nothing(tmp_path):
    assert vg.write_goals(tmp_path) == []
    pd.DataFrame({"method": ["DFSPH"], "solver": ["dfsph"], "dx_m": [0.02],
                  "status": ["complete"], "T_impact_error_pct": [3.0]}
                 ).to_csv(tmp_path / "wall_pressure_buchner_2d.csv", index=False)
    t = vg.goal_table(tmp_path)
    wp = t[t.case == "wall_pressure_buchner_2d"]
    assert sorted(wp.verdict) == ["met", "not measured"] and (wp.dx == 0.02).all()
