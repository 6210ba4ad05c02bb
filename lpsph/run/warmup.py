"""The warm-up before a timed run: its kernels compiled, or loaded from numba's cache, on a
tiny scene of the same dimension, so that a run's wall time holds no compile (a sweep's runs,
``lpsph bench``)."""

from __future__ import annotations

import math
import time

from lpsph.inputs.config import RunConfig
from lpsph.inputs.scenes import SCENES
from lpsph.run.loop import StepLoop, setup
from lpsph.run.probes import warm_observers

# the tiny scene and resolution a warm-up runs on, per dimension (warm_kernels)
WARM_SCENES = {2: ("hydrostatic_2d", "0.25"), 3: ("hydrostatic_3d", "0.3")}
# run parameters a warm-up does not take from the run (its own resolution and end; the
# probes name positions of the run's scene)
WARM_DROP = ("resolution", "t_end", "probe_pressure", "probe_height")
WARM_SCENE_PARAMS = ("h_over_dx", "boundary")  # scene parameters it does take
# steps a warm-up takes: the second reaches what the first does not (a Verlet skin's
# displacement check on kept lists, the warm starts from a stored pressure)
WARM_STEPS = 2


def warm_kernels(cfg: RunConfig) -> float:
    """Compile, or load from numba's cache, the kernels a run of cfg calls, before the run
    is timed: WARM_STEPS steps of the same solver with the same options on a tiny scene of
    the same dimension (WARM_SCENES, with the run's h_over_dx and boundary model), then one
    sample of every kind of observer (``probes.warm_observers``: the dam-break front, the
    pressure and height probes, which the tiny scene has none of). Returns its wall time
    [s]. The warm-up's own result is discarded: if it fails (an option the tiny scene
    refuses, a step that diverges), the kernels it reached are compiled all the same, and the
    run itself reports whatever is wrong with its config. Kernels the run reaches only later
    (a path the tiny scene does not take) still compile inside the run, where
    compile_seconds counts them."""
    from lpsph.inputs.config import resolve

    t0 = time.perf_counter()
    tiny, res = WARM_SCENES[SCENES[cfg.scene].dim]
    over = {k: v for k, v in cfg.params.items() if v is not None and k not in WARM_DROP}
    over.update({k: cfg.scene_params[k] for k in WARM_SCENE_PARAMS
                 if k in cfg.scene_params and k in SCENES[tiny].params})
    over["resolution"] = res
    try:
        run = setup(resolve(tiny, over, where="warm-up"))
        loop = StepLoop(run, t_end=math.inf)
        for _ in range(WARM_STEPS):
            loop.advance()
        warm_observers(run.state, run.scene, run.fluid)
    except Exception:  # noqa: BLE001 -- discarded by design (docstring); the run repeats it
        pass
    return time.perf_counter() - t0
