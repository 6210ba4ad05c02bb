"""Example lpsph solver plugin: the registry record of a linear equation-of-state solver.

lpsph reads ``RECORD`` through the ``lpsph.solvers`` entry point (pyproject.toml); the class
itself (``lpsph_solver_example.solver.LinearEOS``) is imported only when a run uses it.
"""

from lpsph.inputs.params import Param
from lpsph.inputs.registry import SolverRecord

RECORD = SolverRecord(
    name="linear_eos",
    cls="lpsph_solver_example.solver:LinearEOS",
    label="linear-EOS SPH",
    reference="Morris, Fox & Zhu 1997, J. Comput. Phys. 136, 214-226 (linear equation of state)",
    style={"color": "#8c564b", "marker": "X"},
    default_dt=None,  # its own sound-speed limit (LinearEOS.choose_dt)
    options=(
        Param("eos_cfl", float, 0.4, "1", "linear_eos sound-speed time-step factor: dt <= "
              "eos_cfl h / c_s", positive=True),
    ),
)
