"""Each verification case's error against its goal, from the parts' tables.

The goals are those of the project's verification plan (docs/verification.md, Goals); they are
fixed here, never tuned to a result, and a goal that is not met is reported with its number.
Each goal names the column of its case's table (``<results>/validation/<case>.csv``) that
holds the measured error, the limit on its magnitude, and the solvers it is set for (every
other solver's row is reported as ``no goal``). A run that did not complete is ``diverged``
(its status; ``refused`` where the solver does not run the case), a case without a table
``not run``.

``goal_table`` gives one row per goal, solver and resolution; ``write_goals`` writes
``verification_goals.csv``/``.md``, which the published validation page shows first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Goal:
    case: str  # the part, and the stem of its table
    measure: str  # what is compared, in words
    column: str  # the table's column of the measured error [%]
    limit_pct: float  # [%] the goal: |error| <= limit
    solvers: tuple = ()  # the solvers the goal is set for (empty: every solver)


GOALS = (
    Goal("elliptical_drop", "semi-major axis b at t = 0.0076 s against 1.944517 m", "error_pct",
         1.0, ("pcisph", "iisph", "dfsph")),
    Goal("taylor_green", "E(0.5 s) / E(0) against exp(-16 pi^2 nu t)", "error_pct", 5.0,
         ("dfsph", "pcisph")),
    # the goal above reads the end alone; a run may leave the exact decay and come back
    Goal("taylor_green", "E(t) / E(0) over the whole run, RMS against the exact decay",
         "E_rms_error_pct", 5.0, ("dfsph", "pcisph")),
    Goal("poiseuille", "L2 error of v_x(y) at steady state (t = 1 s), % of v_max", "error_pct",
         2.0),
    Goal("cavity", "the larger RMS of u (vertical) and v (horizontal centre line) over "
         "Ghia's interior points at t = 20 s, % of U", "error_pct", 5.0),
) + tuple(
    g for case in ("wall_pressure_buchner_2d", "wall_pressure_lobovsky_3d") for g in (
        Goal(case, "first impact's time at sensor 0 against the experiment's",
             "T_impact_error_pct", 5.0),
        Goal(case, "mean plateau pressure (T 3 to 5) against the experiment's",
             "plateau_error_pct", 10.0)))


def _verdict(goal: Goal, row) -> str:
    if goal.solvers and row["solver"] not in goal.solvers:
        return "no goal"
    if "status" in row and row["status"] != "complete":
        return "refused" if row["status"] == "refused" else "diverged"
    v = row.get(goal.column, math.nan)
    if v is None or not math.isfinite(float(v)):
        return "not measured"
    return "met" if abs(float(v)) <= goal.limit_pct else "missed"


def goal_table(vdir: Path):
    """One row per goal and run (solver, dx) of the tables in ``vdir``; a case without a
    table gives one ``not run`` row per goal."""
    import pandas as pd

    rows = []
    for goal in GOALS:
        path = Path(vdir) / f"{goal.case}.csv"
        base = {"case": goal.case, "measure": goal.measure, "goal": f"|error| <= {goal.limit_pct:g} %",
                "solvers with the goal": ", ".join(goal.solvers) or "every"}
        if not path.is_file():
            rows.append({**base, "method": "", "solver": "", "dx": math.nan,
                         "error_pct": math.nan, "verdict": "not run"})
            continue
        df = pd.read_csv(path)
        for _, r in df.iterrows():
            r = r.to_dict()
            v = r.get(goal.column, math.nan)
            rows.append({**base, "method": r.get("method", r.get("solver", "")),
                         "solver": r.get("solver", ""), "dx": r.get("dx", r.get("dx_m", math.nan)),
                         "error_pct": v, "verdict": _verdict(goal, r)})
    return pd.DataFrame(rows)


def write_goals(vdir: Path, md=None) -> list[Path]:
    """``verification_goals.csv``/``.md`` in ``vdir``; nothing when no case's table exists."""
    vdir = Path(vdir)
    if not any((vdir / f"{g.case}.csv").is_file() for g in GOALS):
        return []
    t = goal_table(vdir)
    csv = vdir / "verification_goals.csv"
    t.to_csv(csv, index=False)
    counts = t["verdict"].value_counts()
    summary = ", ".join(f"{counts.get(k, 0)} {k}" for k in ("met", "missed", "diverged",
                                                           "not measured", "not run"))
    text = ("Each verification case's error against its goal (docs/verification.md, Goals), per "
            "solver and resolution: met, missed (the number is the measured error), diverged "
            f"(the run did not complete), no goal (reported only), not run. {summary}.\n\n")
    show = t[t["verdict"] != "no goal"][["case", "measure", "goal", "method", "dx", "error_pct",
                                           "verdict"]]
    text += md(show) if md is not None else show.to_string(index=False) + "\n"
    mdp = vdir / "verification_goals.md"
    mdp.write_text(text)
    return [csv, mdp]
