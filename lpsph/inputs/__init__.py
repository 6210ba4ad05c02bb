"""The inputs of a run, read by every layer above: the parameter table (``params``), the
scene definitions (``scenes``) and their resolution into a validated run configuration
(``config``). Nothing here imports the numba core, the solvers or the time loop.
"""
