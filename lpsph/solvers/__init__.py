"""Pressure solvers behind one interface (``Solver.step(state, dt) -> StepInfo``).

Which solvers exist is the registry's to say (``lpsph.inputs.registry``): ``make_solver``
builds the class of the run's solver record.
"""

from lpsph.inputs.registry import record
from lpsph.solvers.base import Solver, StepInfo
from lpsph.solvers.iterative import IterativeSolver


def make_solver(cfg, fluid, scene) -> Solver:
    """The solver of the run (cfg's ``solver``), from its registry record."""
    return record(cfg.get("solver")).make(cfg, fluid, scene)


__all__ = ["IterativeSolver", "Solver", "StepInfo", "make_solver"]
