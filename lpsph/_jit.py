"""The one place that decides numba compilation flags.

Every kernel is compiled with ``cache=True`` (a second process starts in seconds) and the
fast-math flags that reorder and contract arithmetic (reassoc, contract, arcp, nsz, afn) but
NOT ``nnan``/``ninf``: with those, LLVM may assume no NaN or infinity exists, which breaks
the divergence checks (NaN detection) and the inf sentinels (l_max = inf, empty probes).
Parallel loops are gather-style (each iteration writes only its own
output), so the results do not depend on the number of threads.
"""

import numba

FASTMATH = {"reassoc", "contract", "arcp", "nsz", "afn"}
FLAGS = dict(cache=True, fastmath=FASTMATH, nogil=True, error_model="numpy")


def njit(func=None, **kw):
    """Serial numba kernel with the project's flags."""
    opts = {**FLAGS, **kw}
    if func is None:
        return numba.njit(**opts)
    return numba.njit(**opts)(func)


def pjit(func):
    """Parallel numba kernel (prange) with the project's flags."""
    return numba.njit(parallel=True, **FLAGS)(func)


def set_threads(n: int | None) -> int:
    """Set the number of numba threads (None: leave as is). Returns the count in use."""
    if n is not None:
        n = max(1, min(int(n), numba.config.NUMBA_NUM_THREADS))
        numba.set_num_threads(n)
    return numba.get_num_threads()
