"""The inputs of a run, read by every layer above: the parameter table (``params``), the
scene definitions (``scenes``; the periodic ones in ``periodic_scenes``, those with an
exact solution in ``verification_scenes``, the lid-driven cavity in ``cavity_scene``,
the Poiseuille channel in ``poiseuille_scene`` and those
built to an experiment's geometry in ``experiment_scenes``, registered here)
and their resolution into a validated run configuration (``config``). Nothing here
imports the numba core, the solvers or the time loop.
"""

from lpsph.inputs import (
    cavity_scene,  # noqa: F401  (registers the lid-driven cavity)
    experiment_scenes,  # noqa: F401  (registers the scenes of the experiments)
    periodic_scenes,  # noqa: F401  (registers the periodic scenes)
    poiseuille_scene,  # noqa: F401  (registers the Poiseuille channel)
    verification_scenes,  # noqa: F401  (registers the exact-solution scenes)
)
