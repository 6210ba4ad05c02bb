"""Pressure solvers behind one interface (``Solver.step(state, dt) -> StepInfo``).

The solver names are ``lpsph.params.SOLVERS``; ``make_solver`` maps each to its class.
"""

from .base import Solver, StepInfo


def _registry() -> dict:
    from functools import partial

    from .lpsph import LPSPH
    from .pcisph import PCISPH
    from .wcsph import WCSPH

    return {"wcsph": WCSPH, "pcisph": PCISPH, "lpsph": partial(LPSPH, iterative=False),
            "ilpsph": partial(LPSPH, iterative=True)}


def make_solver(cfg, fluid, scene) -> Solver:
    name = cfg.get("solver")
    registry = _registry()
    if name not in registry:
        from .. import LpsphError
        raise LpsphError(f"unknown solver {name!r}")
    return registry[name](cfg, fluid, scene)


__all__ = ["Solver", "StepInfo", "make_solver"]
