"""Resolve a run: a scene name and overrides become a complete, validated RunConfig.

This sits above both the parameter table (lpsph.inputs.params) and the scenes
(lpsph.inputs.scenes), which know nothing of each other's use here.
"""

from __future__ import annotations

from lpsph import LpsphError
from lpsph.inputs.params import RUN_PARAM_INDEX, RUN_PARAMS, RunConfig, check_lmax_text, parse_points
from lpsph.inputs.scenes import SCENES


def resolve(scene: str, overrides: dict, where: str = "") -> RunConfig:
    """Validate overrides (run or scene parameter names) and return a RunConfig.

    Every run parameter is filled with its default so the resolved config is complete.
    """
    if scene not in SCENES:
        raise LpsphError(f"unknown scene {scene!r}; choose from {', '.join(SCENES)}")
    sdef = SCENES[scene]
    params = {p.name: p.default for p in RUN_PARAMS}
    sparams = {k: v.default for k, v in sdef.params.items()}
    for key, value in overrides.items():
        if key in RUN_PARAM_INDEX:
            params[key] = RUN_PARAM_INDEX[key].parse(value, where)
        elif key in sdef.params:
            sparams[key] = sdef.params[key].parse(value, where)
        else:
            allowed = sorted(list(RUN_PARAM_INDEX) + list(sdef.params))
            raise LpsphError(
                f"{where + ': ' if where else ''}unknown parameter {key!r} for scene {scene}; "
                f"allowed: {', '.join(allowed)}")
    params["lmax"] = check_lmax_text(params["lmax"])
    sdef.check_resolution(params["resolution"])
    parse_points(params["probe_pressure"], sdef.dim, "probe_pressure")
    parse_points(params["probe_height"], sdef.dim - 1, "probe_height")
    if params["min_iterations"] > params["max_iterations"]:
        raise LpsphError("min_iterations must not exceed max_iterations")
    return RunConfig(scene, params, sparams)
