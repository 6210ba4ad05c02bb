"""One SPlisHSPlasH run to its end time at its own adaptive step, for `lpsph bench --to-solution`.

    benchmarks/peers/.venv/bin/python benchmarks/peers/worker_splash_solution.py JOB.json

Run by lpsph.studies.solution in the peer environment (numpy and pysplishsplash only, no
lpsph). The scene is worker_splash.py's (our dam_break_3d lattice, Akinci 2012 particle walls
on our first wall layer, cubic spline, no viscosity), with the time step left to SPlisHSPlasH:
cflMethod 1 (their CFL rule, dt = cflFactor 0.4 (2 r) / |v + a dt|max, between their minimum
and maximum step), their default cflFactor and maximum step unless the job gives them,
maxError in percent (a mean), their default minimum and maximum iterations unless given.

The run is ``runSimulation`` to ``t_end``; a per-step callback records each step's dt (their
TimeManager), pressure iterations, which limit set the step (their maximum step, their
minimum, else their CFL), and at the first step at or past each multiple of ``sample_dt``
[s] the fluid positions (written to ``samples.npz``; lpsph measures their density error
from them with its own kernel and walls; their own density error at those steps is
reported beside it). A step's wall time runs from the end of the
previous callback to the start of this one, so the recording is not counted; their scene
set-up (``initSimulation``: sampling the walls, the first neighbour search) is reported as
``init_seconds`` and not counted either. Prints one line ``RESULT {json}``.
"""

import json
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from worker_splash import BOX_OBJ, geometry, start_simulator  # noqa: E402  (the same scene as the peers')

# SPlisHSPlasH's own parameters read back after the run (Simulation / the solver's TimeStep)
SIM_FLOATS = ("CFL_FACTOR", "CFL_MIN_TIMESTEPSIZE", "CFL_MAX_TIMESTEPSIZE")
SIM_INTS = ("CFL_METHOD", "KERNEL_METHOD", "GRAD_KERNEL_METHOD", "BOUNDARY_HANDLING_METHOD")
STEP_PARAMS = (("MIN_ITERATIONS", int), ("MAX_ITERATIONS", int), ("MAX_ERROR", float),
               ("MAX_ERROR_V", float), ("MAX_ITERATIONS_V", int))


def scene_file(job: dict, tmp: str) -> str:
    c, d, lo, tank_lo, tank_hi = geometry(job)
    with open(os.path.join(tmp, "box.obj"), "w") as fh:
        fh.write(BOX_OBJ)
    conf = {
        "pause": False, "stopAt": job["t_end"], "cflMethod": 1,
        "particleRadius": 0.5 * d, "simulationMethod": job["method"],
        "gravitation": [0.0, -job["gravity"], 0.0], "maxError": job["max_error_percent"],
        "boundaryHandlingMethod": 0, "enableZSort": True, "enablePartioExport": False,
        "enableVTKExport": False, "enableStateExport": False,
        "numberOfStepsPerRenderUpdate": 1,
    }
    for key, name in (("cfl_factor", "cflFactor"), ("cfl_max_dt", "cflMaxTimeStepSize"),
                      ("cfl_min_dt", "cflMinTimeStepSize")):
        if job.get(key) is not None:
            conf[name] = job[key]
    scene = {
        "Configuration": conf,
        "Materials": [{"id": "Fluid", "density0": job["rho0"], "viscosityMethod": 0,
                       "viscosity": 0.0, "surfaceTensionMethod": 0, "vorticityMethod": 0,
                       "dragMethod": 0, "elasticityMethod": 0}],
        "RigidBodies": [{"geometryFile": "box.obj",
                         "translation": (0.5 * (tank_lo + tank_hi)).tolist(),
                         "rotationAxis": [1.0, 0.0, 0.0], "rotationAngle": 0.0,
                         "scale": (tank_hi - tank_lo).tolist(), "isDynamic": False,
                         "isWall": True, "mapInvert": True, "samplingMode": 1,
                         "mapResolution": [40, 30, 15]}],
        "FluidBlocks": [{"denseMode": 0, "start": (lo - 0.5 * d).tolist(),
                         "end": (lo + (c + 0.5) * d).tolist(),
                         "translation": [0.0, 0.0, 0.0], "scale": [1.0, 1.0, 1.0]}],
    }
    path = os.path.join(tmp, "scene.json")
    with open(path, "w") as fh:
        json.dump(scene, fh, indent=1)
    return path


def main(path: str) -> None:
    job = json.loads(open(path).read())
    import pysplishsplash as sph

    tmp = job["tmpdir"]
    sf = scene_file(job, tmp)
    t_end = float(job["t_end"])
    base, init_s = start_simulator(sph, sf, os.path.join(tmp, "out"), t_end)
    sim = sph.Simulation.getCurrent()
    # the scene file's solver parameters are not all applied by 2.19 (worker_splash.py): set
    # them on the objects, read them back after the run
    tstep = sim.getTimeStep()
    cls = type(tstep)
    tstep.setValueFloat(cls.MAX_ERROR, float(job["max_error_percent"]))
    for key, name in (("min_iterations", "MIN_ITERATIONS"), ("max_iterations", "MAX_ITERATIONS")):
        if job.get(key) is not None:
            tstep.setValueUInt(getattr(cls, name), int(job[key]))
    if getattr(cls, "MAX_ERROR_V", None) is not None and job.get("max_error_v_percent"):
        tstep.setValueFloat(cls.MAX_ERROR_V, float(job["max_error_v_percent"]))
    sim.setValueInt(sph.Simulation.CFL_METHOD, 1)
    for key, name in (("cfl_factor", "CFL_FACTOR"), ("cfl_max_dt", "CFL_MAX_TIMESTEPSIZE"),
                      ("cfl_min_dt", "CFL_MIN_TIMESTEPSIZE")):
        if job.get(key) is not None:
            sim.setValueFloat(getattr(sph.Simulation, name), float(job[key]))
    dt_max = sim.getValueFloat(sph.Simulation.CFL_MAX_TIMESTEPSIZE)
    dt_min = sim.getValueFloat(sph.Simulation.CFL_MIN_TIMESTEPSIZE)
    fluid = sim.getFluidModel(0)
    tm = sph.TimeManager.getCurrent()
    n = fluid.numActiveParticles()

    def positions() -> np.ndarray:
        m = fluid.numActiveParticles()
        try:  # a view of their position field (the first m entries are the active ones)
            # their Real: float32 (kept so: half the memory, nothing lost)
            x = np.array(np.asarray(fluid.getFieldBuffer("position"))[:m], dtype=np.float32)
            if x.shape == (m, 3):
                return x
        except Exception:  # noqa: BLE001 - fall back to one call per particle
            pass
        return np.array([fluid.getPosition(i) for i in range(m)], dtype=np.float32)

    rho0 = fluid.getDensity0()

    def own_error() -> tuple[float, float]:
        """(mean, max) of max(rho_i / rho0 - 1, 0) from their own density field (computed
        at the start of their step, before the positions moved)."""
        m = fluid.numActiveParticles()
        try:
            rho = np.array(np.asarray(fluid.getFieldBuffer("density"))[:m], dtype=float)
        except Exception:  # noqa: BLE001 - one call per particle
            rho = np.fromiter((fluid.getDensity(i) for i in range(m)), float, m)
        e = np.maximum(rho / rho0 - 1.0, 0.0)
        return (float(e.mean()), float(e.max())) if m else (0.0, 0.0)

    sample_dt = float(job["sample_dt"])
    rec = {"k": 0, "last": None, "wall": [], "dt": [], "its": [], "its_v": [], "limit": [],
           "t_samples": [], "x_samples": [], "own": [], "next": 0.0,
           "t": float(tm.getTime())}
    get_v = getattr(tstep, "getNumIterationsV", None)

    def on_step():
        now = time.perf_counter()
        rec["k"] += 1
        rec["wall"].append(now - rec["last"])
        # the step just taken: their time's advance (getTimeStepSize already holds the next
        # step's size, which their CFL rule sets at the end of a step; measured)
        t = float(tm.getTime())
        dt = t - rec["t"]
        rec["t"] = t
        rec["dt"].append(dt)
        rec["limit"].append("initial" if rec["k"] == 1  # their timeStepSize before any CFL
                            else "dt_max" if dt >= dt_max * (1 - 1e-4)
                            else "dt_min" if dt <= dt_min * (1 + 1e-4) else "cfl")
        try:
            rec["its"].append(float(tstep.getNumIterations()))
        except Exception:  # noqa: BLE001 - not every solver exposes it
            rec["its"].append(float("nan"))
        rec["its_v"].append(float(get_v()) if get_v is not None else float("nan"))
        if t >= rec["next"] * (1 - 1e-9) or t >= t_end * (1 - 1e-9):
            rec["t_samples"].append(t)
            rec["x_samples"].append(positions())
            rec["own"].append(own_error())
            while rec["next"] <= t * (1 + 1e-9):
                rec["next"] += sample_dt
        rec["last"] = time.perf_counter()

    base.setTimeStepCB(on_step)
    x0 = positions()
    t1 = time.perf_counter()
    rec["last"] = t1
    base.runSimulation()
    run_s = time.perf_counter() - t1
    read_back = {}
    for key in SIM_INTS:
        read_back[key.lower()] = sim.getValueInt(getattr(sph.Simulation, key))
    for key in SIM_FLOATS:
        read_back[key.lower()] = sim.getValueFloat(getattr(sph.Simulation, key))
    for key, kind in STEP_PARAMS:
        pid = getattr(cls, key, None)
        if pid is not None:  # the getter must match the parameter's type (no checks there)
            read_back[key.lower()] = (tstep.getValueUInt(pid) if kind is int
                                      else tstep.getValueFloat(pid))
    nb = 0
    for k in range(sim.numberOfBoundaryModels()):
        bm = sim.getBoundaryModel(k)
        nb += bm.numberOfParticles() if hasattr(bm, "numberOfParticles") else 0
    try:
        from importlib.metadata import version
        ver = version("pysplishsplash")
    except Exception:  # noqa: BLE001
        ver = "?"
    if not rec["dt"]:
        raise SystemExit("no steps recorded")
    lens = {x.shape[0] for x in rec["x_samples"]}
    if len(lens) > 1:  # particles removed mid-run: keep the samples as a list of arrays
        np.savez(os.path.join(tmp, "samples.npz"), t=np.array(rec["t_samples"]), x0=x0,
                 **{f"x{i}": x for i, x in enumerate(rec["x_samples"])})
    else:
        np.savez(os.path.join(tmp, "samples.npz"), t=np.array(rec["t_samples"]), x0=x0,
                 x=np.stack(rec["x_samples"]))
    limits: dict[str, int] = {}
    for lim in rec["limit"]:
        limits[lim] = limits.get(lim, 0) + 1
    its = np.array(rec["its"])
    its_v = np.array(rec["its_v"])
    out = {
        "n_fluid": n, "n_boundary": nb, "threads": int(os.environ.get("OMP_NUM_THREADS", 0)),
        "t_final": float(tm.getTime()), "steps": rec["k"], "wall_seconds": float(sum(rec["wall"])),
        "run_seconds": run_s, "init_seconds": init_s,
        "dt_mean": float(np.mean(rec["dt"])), "dt_min": float(np.min(rec["dt"])),
        "dt_max_used": float(np.max(rec["dt"])), "dt_limits": limits,
        "iterations_mean": float(np.nanmean(its)) if np.isfinite(its).any() else None,
        "iterations_divergence_mean": (float(np.nanmean(its_v)) if np.isfinite(its_v).any()
                                       else None),
        "samples": len(rec["t_samples"]), "version": ver,
        "own_error_mean": float(np.mean([e[0] for e in rec["own"]])),
        "own_error_max_mean": float(np.mean([e[1] for e in rec["own"]])), "read_back": read_back,
        "finite": bool(all(np.isfinite(x).all() for x in rec["x_samples"])),
    }
    base.cleanup()
    print("RESULT " + json.dumps(out), flush=True)


if __name__ == "__main__":
    main(sys.argv[1])
