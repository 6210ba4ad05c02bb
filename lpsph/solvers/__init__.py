"""Pressure solvers behind one interface (``Solver.step(state, dt) -> StepInfo``).

The solver names are ``lpsph.inputs.params.SOLVERS``; ``make_solver`` maps each to its class.
"""

from lpsph.solvers.base import Solver, StepInfo


def _registry() -> dict:
    from functools import partial

    from lpsph.solvers.dfsph import DFSPH
    from lpsph.solvers.iisph import IISPH
    from lpsph.solvers.lpsph import LPSPH
    from lpsph.solvers.pcisph import PCISPH
    from lpsph.solvers.wcsph import WCSPH

    return {"wcsph": WCSPH, "pcisph": PCISPH, "lpsph": partial(LPSPH, iterative=False),
            "ilpsph": partial(LPSPH, iterative=True), "iisph": IISPH, "dfsph": DFSPH}


def make_solver(cfg, fluid, scene) -> Solver:
    name = cfg.get("solver")
    registry = _registry()
    if name not in registry:
        from lpsph import LpsphError
        raise LpsphError(f"unknown solver {name!r}")
    return registry[name](cfg, fluid, scene)


__all__ = ["Solver", "StepInfo", "make_solver"]
