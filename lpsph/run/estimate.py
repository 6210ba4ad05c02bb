"""A run's cost, estimated before it starts: enough to tell a run of days from one of
minutes (``lpsph run`` says so in its first line when it is over a day).

steps >= t_end / dt_max, with dt_max the run's dt option, else its solver's default largest
step, else (a solver with its own adaptive rule) DT_BOUND; wall time >= steps x particles x
SECONDS_PER_PARTICLE_STEP (a low per-core cost: the runs of docs/benchmarks.md take more).
"""

from __future__ import annotations

from lpsph.inputs.registry import record
from lpsph.inputs.scenes import SCENES

DT_BOUND = 1e-3  # [s] an upper bound of an adaptive time step (the solvers' largest default)
SECONDS_PER_PARTICLE_STEP = 1e-6  # [s] a low estimate of one particle's share of a step
DAY = 86400.0  # [s]


def estimate_seconds(cfg) -> tuple[float, float, float]:
    """(wall seconds at least, steps at least, particles) of the run of ``cfg``."""
    dt = cfg.get("dt") or record(cfg.get("solver")).default_dt or DT_BOUND
    steps = cfg.get("t_end") / dt
    nf, nb = SCENES[cfg.scene].estimate(cfg.get("resolution"), cfg.scene_params)
    return steps * (nf + nb) * SECONDS_PER_PARTICLE_STEP, steps, nf + nb


def cost_warning(cfg) -> str | None:
    """One line when the run is estimated to take more than a day, else None."""
    seconds, steps, n = estimate_seconds(cfg)
    if seconds <= DAY:
        return None
    return (f"this run is estimated to take at least {seconds / DAY:.3g} days on one core "
            f"({steps:.3g} steps x {n:.3g} particles at {SECONDS_PER_PARTICLE_STEP:g} s per "
            "particle and step)")
