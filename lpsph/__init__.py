"""lpsph: Local Poisson SPH (He et al. 2012) with WCSPH and PCISPH baselines."""

__version__ = "0.1.0"


class LpsphError(ValueError):
    """A user-facing error: bad input, bad parameter, unwritable output (one-line message)."""
