"""lpsph: Local Poisson SPH (He et al. 2012) with WCSPH and PCISPH baselines.

The folders follow the data flow:

- ``lpsph.inputs``: the parameter table, the scenes and the resolved run configuration;
- ``lpsph.core``: kernels, neighbour search, SPH operators, free surface, particle state;
- ``lpsph.solvers``: the pressure solvers on those blocks, and the linear stability analysis;
- ``lpsph.run``: the time loop, probes, the recorder, snapshots, checkpoints;
- ``lpsph.pipeline``: specs and sweeps, tables, figures and the report;
- ``lpsph.studies``: benchmarks, validation and stress tests;
- ``lpsph.cli``: the ``lpsph`` command (the top-level ``cli/`` folder of the source tree).
"""

__version__ = "0.1.0"


class LpsphError(ValueError):
    """A user-facing error: bad input, bad parameter, unwritable output (one-line message)."""


class WriteError(LpsphError):
    """An output could not be written (no space left, a failing disk): one line naming the
    file and the cause. The run's temporary files are removed and its last checkpoint kept."""
