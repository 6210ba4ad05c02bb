"""Pressure solvers behind one interface (``Solver.step(state, dt) -> StepInfo``)."""

from .base import Solver, StepInfo


def make_solver(cfg, fluid, scene) -> Solver:
    name = cfg.get("solver")
    if name == "wcsph":
        from .wcsph import WCSPH
        return WCSPH(cfg, fluid, scene)
    if name == "pcisph":
        from .pcisph import PCISPH
        return PCISPH(cfg, fluid, scene)
    if name in ("lpsph", "ilpsph"):
        from .lpsph import LPSPH
        return LPSPH(cfg, fluid, scene, iterative=(name == "ilpsph"))
    from .. import LpsphError
    raise LpsphError(f"unknown solver {name!r}")


__all__ = ["Solver", "StepInfo", "make_solver"]
