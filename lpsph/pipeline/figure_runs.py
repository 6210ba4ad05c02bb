"""What the runs behind a figure of the published page rest on, which the picture does not
show: one row per run (``figure_runs``, described by ``FIGURE_RUNS_NOTE``)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from lpsph.pipeline.tables import NA, Run, flags, run_quality

# the page names figure_runs by its name in lpsph.pipeline.publish (which exports it), as it
# did before the function moved here: the published page stays the same bytes
FIGURE_RUNS_WHAT = ("what its runs rest on, which the picture does not show (one row per "
                    "run, `lpsph.pipeline.publish.figure_runs`)")
FIGURE_RUNS_NOTE = (
    "t_final_s and t_end_s the simulated time reached and asked "
    "for [s]; iterations_per_step the mean pressure iterations per step (of the "
    "constant-density solve where a solver also has a divergence-free one, whose mean is "
    "iterations_divergence_per_step; - for a solver without iterations); then the columns "
    "of the tables' runs (`lpsph.pipeline.tables.run_quality`): wall_penetrations, "
    "wall_clamps (clamp events), clamp_energy_removed_J, particles_lost (fluid particles "
    "removed for leaving the domain), steps_stalled, steps_at_max_iterations and the measured "
    "density error in % of rho0 (time mean of the per-step mean, of the per-step max, and the largest "
    "per-step max); rests_on the flags a verdict read from the run would have to state "
    f"(clamp events, stalled steps, steps at max_iterations). {NA}: the run file predates "
    "the quantity.")


def _mean_series(r: Run, var: str) -> float:
    x = np.asarray(r.ds[var].values, dtype=np.float64) if var in r.ds else np.zeros(0)
    return float(np.mean(x)) if x.size else math.nan


def figure_runs(runs: list[Run]) -> pd.DataFrame:
    """One row per run behind a figure (FIGURE_RUNS_NOTE): run label, solver, status and its
    reason, t_final_s and t_end_s [s], steps, iterations_per_step and
    iterations_divergence_per_step [1] (NaN where the solver does not iterate, or has no
    divergence-free solve), the columns of ``tables.run_quality`` and
    ``rests_on`` (``tables.flags`` joined, "-" for none)."""
    from lpsph.inputs import registry

    records = registry.solvers()
    rows = []
    for r in runs:
        a = r.attrs
        solver = str(a.get("solver", ""))
        rec = records.get(solver)
        its = _mean_series(r, "iterations")
        iterative = rec.iterative if rec is not None else bool(its > 0)
        itv = _mean_series(r, "iterations_divergence")
        q = run_quality(r)
        row = {"run": str(a.get("label", r.path.stem)), "solver": solver,
               "status": str(a.get("status", "")), "reason": str(a.get("status_reason", "")),
               "t_final_s": float(a.get("t_final", math.nan)),
               "t_end_s": float(a.get("t_end", math.nan)), "steps": int(a.get("steps", 0)),
               "iterations_per_step": its if iterative else math.nan,
               "iterations_divergence_per_step": itv if itv > 0 else math.nan, **q}
        row["rests_on"] = "; ".join(flags(row)) or "-"
        rows.append(row)
    return pd.DataFrame(rows)
