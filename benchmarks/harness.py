"""The benchmark scripts' harness: timing a call and loading a script as a module.

Not package code: the scripts under benchmarks/ and their tests import it as
``benchmarks.harness`` with the repository root on ``sys.path``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path


def fastest_call(call, repeats: int = 15) -> float:
    """The fastest of ``repeats`` timed calls of ``call()`` [s], after one untimed call (which
    compiles or loads its kernels): the machine's noise only ever slows a call."""
    call()
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        call()
        best = min(best, time.perf_counter() - t0)
    return best


def load_script(path: Path | str):
    """The Python file ``path`` (a script under benchmarks/) as a module named by its file
    stem, registered in ``sys.modules`` before it runs, once per process. numba's disk cache
    stores the module a kernel's globals come from and imports it again when a later process
    loads the kernel: a module missing from ``sys.modules`` is stored as "<dynamic>", which
    cannot be imported, and that later load fails."""
    import importlib.util

    path = Path(path).resolve()
    name = path.stem
    mod = sys.modules.get(name)
    if mod is not None:
        if Path(getattr(mod, "__file__", "") or "").resolve() != path:
            raise ValueError(f"cannot load {path} as module {name!r}: another module has "
                             f"that name ({getattr(mod, '__file__', None) or 'built in'})")
        return mod
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    try:
        spec.loader.exec_module(mod)
    except BaseException:
        del sys.modules[name]
        raise
    return mod


def scene_options(ap) -> None:
    """The --scene, --resolution and --threads options of the scripts that measure one scene's
    particle set-up (an argparse parser)."""
    ap.add_argument("--scene", default="dam_break_3d", help="scene (default dam_break_3d)")
    ap.add_argument("--resolution", default="1", help="linear resolution factor (default 1)")
    ap.add_argument("--threads", type=int, action="append", help="repeatable (default 1)")
