"""Resolve a run: a scene name and overrides become a complete, validated RunConfig.

This sits above the parameter table (lpsph.inputs.params), the solver registry
(lpsph.inputs.registry) and the scenes (lpsph.inputs.scenes), which know nothing of each
other's use here. A run's parameters are the common ones and its solver's own options.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from lpsph import LpsphError
from lpsph.inputs.params import parse_points
from lpsph.inputs.registry import owners, param_index, params_of
from lpsph.inputs.registry import record as solver_record
from lpsph.inputs.scenes import SCENES


@dataclass
class RunConfig:
    """A fully resolved run: scene, scene parameters and run parameters."""

    scene: str
    params: dict = field(default_factory=dict)  # the run's parameters: common and its solver's
    scene_params: dict = field(default_factory=dict)

    def get(self, name: str):
        """The run's value of a parameter; a parameter the run does not have (another
        solver's option) gives that option's default."""
        if name in self.params:
            return self.params[name]
        return param_index()[name].default

    def to_dict(self) -> dict:
        return {"scene": self.scene, "params": dict(self.params),
                "scene_params": dict(self.scene_params)}


def resolve(scene: str, overrides: dict, where: str = "", foreign: str = "error") -> RunConfig:
    """Validate overrides (run or scene parameter names) and return a RunConfig.

    Every parameter of the run (the common ones and its solver's options) is filled with its
    default, so the resolved config is complete. foreign: what to do with another solver's
    option ("error": a one-line LpsphError naming the solvers that have it; "drop": leave it
    out, for the values an experiment spec shares between runs of several solvers).
    """
    if scene not in SCENES:
        raise LpsphError(f"unknown scene {scene!r}; choose from {', '.join(SCENES)}")
    loc = f"{where}: " if where else ""
    sdef = SCENES[scene]
    index = param_index()
    solver = index["solver"].parse(overrides.get("solver", index["solver"].default), where)
    solver_record(solver)
    own = params_of(solver)
    params = {p.name: p.default for p in own}
    allowed = {p.name: p for p in own}
    sparams = {k: v.default for k, v in sdef.params.items()}
    for key, value in overrides.items():
        if key in allowed:
            params[key] = allowed[key].parse(value, where)
        elif key in sdef.params:
            sparams[key] = sdef.params[key].parse(value, where)
        elif key in index:
            if foreign == "drop":
                index[key].parse(value, where)  # still a valid value of that option
                continue
            raise LpsphError(f"{loc}{key} is an option of {', '.join(owners(key))}, "
                             f"not of solver {solver}")
        else:
            names = sorted(list(allowed) + list(sdef.params))
            raise LpsphError(
                f"{loc}unknown parameter {key!r} for solver {solver} in scene {scene}; "
                f"allowed: {', '.join(names)}")
    if sdef.run_defaults is not None:
        for key, value in sdef.run_defaults(dict(sparams), dict(params)).items():
            if key in allowed and key not in overrides:
                params[key] = allowed[key].parse(value, where)
    _check(sdef, params, sparams, loc)
    return RunConfig(scene, params, sparams)


def _check(sdef, params: dict, sparams: dict, loc: str) -> None:
    """The checks of a resolved run that join several parameters (LpsphError)."""
    sdef.check_resolution(params["resolution"])
    try:
        sdef.check_particles(params["resolution"], sparams)
    except LpsphError as e:
        raise LpsphError(f"{loc}{e}") from None
    if params.get("fixed_dt") and params.get("cfl_velocity") is not None:
        raise LpsphError(f"{loc}cfl_velocity has no effect with fixed_dt (the step stays at "
                         "dt): give one of them")
    parse_points(params["probe_pressure"], sdef.dim, "probe_pressure")
    parse_points(params["probe_height"], sdef.dim - 1, "probe_height")
    if len(parse_points(params["body_force"], sdef.dim, "body_force")) > 1:
        raise LpsphError(f"{loc}body_force is one vector FX,FY{',FZ' if sdef.dim == 3 else ''} "
                         f"[m/s^2], got {params['body_force']!r}")
    if "min_iterations" in params and params["min_iterations"] > params["max_iterations"]:
        raise LpsphError("min_iterations must not exceed max_iterations")
