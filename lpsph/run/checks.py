"""The divergence checks of the time loop: what ends a run as diverged after a step, each
with the reason recorded in the run file's ``status_reason`` (docs/physics.md)."""

from __future__ import annotations

import math

from lpsph.run import guards
from lpsph.solvers.base import DT_END, DT_MAX


def divergence(loop, info, limited: int) -> str | None:
    """Why the run of ``loop`` (a StepLoop) has diverged after the step whose StepInfo is
    ``info`` and whose dt limit code is ``limited`` (docs/physics.md, divergence), or None:
    a non-finite density or velocity, a density error above max_density_error, more fluid
    lost by any route (only through the walls where the scene declares an open domain) than
    max_lost_fraction, more clamp events than max_clamp_fraction, cap_streak steps in a row
    at max_iterations, stall_streak stalled steps in a row, or a step below min_dt_fraction
    of the first that no dt limit explains."""
    state, cfg, scene = loop.run.state, loop.run.cfg, loop.run.scene
    if not (math.isfinite(info.density_error_max) and math.isfinite(info.density_error_mean)):
        return "non-finite density"
    if state.n and not guards.all_finite(state.v):
        return "non-finite velocity"
    if info.density_error_max > cfg.get("max_density_error"):
        return (f"density error {info.density_error_max:.3g} above max_density_error "
                f"{cfg.get('max_density_error'):g}")
    n_fluid = max(scene.n_fluid, 1)
    # every route counts (over a wall's top too), unless the scene declares its domain
    # open: then only the particles that got out through a wall or the floor
    open_domain = bool(scene.n_boundary and getattr(scene, "open_domain", False))
    lost = loop.lost_through_wall if open_domain else scene.n_fluid - state.n
    if lost / n_fluid > cfg.get("max_lost_fraction"):
        where = ("through the walls" if open_domain or lost == loop.lost_through_wall
                 else "the domain")
        return (f"{lost} fluid particles ({100 * lost / n_fluid:.2g} %) left {where}, "
                f"above max_lost_fraction {cfg.get('max_lost_fraction'):g}")
    if loop.clamps / n_fluid > cfg.get("max_clamp_fraction"):
        return (f"{loop.clamps} wall clamp event{'s' if loop.clamps != 1 else ''} "
                f"({100 * loop.clamps / n_fluid:.2g} % of the fluid particles; particles "
                f"that would have left through the walls), above max_clamp_fraction "
                f"{cfg.get('max_clamp_fraction'):g}")
    if loop.cap_streak >= cfg.get("cap_streak"):
        return f"max_iterations hit in {loop.cap_streak} consecutive steps"
    if loop.stall_streak >= cfg.get("stall_streak"):
        return f"the pressure iteration stalled in {loop.stall_streak} consecutive steps"
    frac = cfg.get("min_dt_fraction")
    dt_first = loop.series["dt"][0]
    if limited not in (DT_MAX, DT_END) and info.dt < frac * dt_first:
        return (f"time step {info.dt:.3g} s below min_dt_fraction {frac:g} of the first step "
                f"({dt_first:.3g} s): the step is collapsing")
    return None
