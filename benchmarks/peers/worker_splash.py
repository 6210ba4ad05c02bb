"""One SPlisHSPlasH case (pysplishsplash) of the 3D dam break for the peer comparison.

    benchmarks/peers/.venv/bin/python benchmarks/peers/worker_splash.py JOB.json

Run by run_peers.py in the peer environment. Writes a scene file (and a box OBJ for the
tank) into the job's temporary folder, initialises SPlisHSPlasH without GUI and runs
warm-up + timed steps in ``runSimulation`` (stopAt just past them; calling timeStepNoGUI
directly segfaults in 2.19 because the deferred init is not exposed to python). A per-step
callback takes time stamps, reads the fluid densities (their own estimate, computed at the
start of the step) and forms our error e_i = max(rho_i / rho0 - 1, 0); the read-out is
outside the timed region. Their Real is single precision (dt 1e-3 reads back 1.00000005e-3).
Prints one line ``RESULT {json}``.

Settings (see docs/benchmarks.md, peers): fixed dt (cflMethod 0), particleRadius = dx/2 (support
4 r = 2 dx, our h = dx), maxError = 100 eta percent (their stop test is on the MEAN density
error), minIterations as given (PCISPH 3 is also their built-in default; IISPH/DFSPH 2),
maxIterations 100, WCSPH stiffness = our Tait B, exponent 7, no viscosity / surface tension
/ vorticity / drag, Akinci 2012 boundary particles (boundaryHandlingMethod 0), z-sort on.
"""

import json
import os
import sys
import time

import numpy as np

# a unit cube centred at the origin, outward faces (they sample the faces with particles)
BOX_OBJ = """v -0.5 -0.5 -0.5
v 0.5 -0.5 -0.5
v 0.5 0.5 -0.5
v -0.5 0.5 -0.5
v -0.5 -0.5 0.5
v 0.5 -0.5 0.5
v 0.5 0.5 0.5
v -0.5 0.5 0.5
f 1 3 2
f 1 4 3
f 5 6 7
f 5 7 8
f 1 2 6
f 1 6 5
f 4 8 7
f 4 7 3
f 1 5 8
f 1 8 4
f 2 3 7
f 2 7 6
"""


def geometry(job):
    """The fluid lattice and tank from our scene (run_peers.py takes them from lpsph.inputs.scenes):
    c^3 particles of spacing d with the first centre at lo + d/2; tank [tank_lo, tank_hi]."""
    g = job["geometry"]
    return (int(g["c"]), float(g["d"]), np.array(g["lo"]), np.array(g["tank_lo"]),
            np.array(g["tank_hi"]))


def start_simulator(sph, scene_file: str, outdir: str, stop_at: float):
    """SPlisHSPlasH's simulator on a scene file, without GUI or cache, to stop at
    ``stop_at`` [s]; returns (the SimulatorBase, the seconds its set-up took)."""
    base = sph.Exec.SimulatorBase()
    t0 = time.perf_counter()
    base.init(useGui=False, outputDir=outdir, sceneFile=scene_file, useCache=False,
              stopAt=stop_at, initialPause=False)
    base.setValueFloat(base.STOP_AT, stop_at)
    base.initSimulation()
    return base, time.perf_counter() - t0


def main(path: str) -> None:
    job = json.loads(open(path).read())
    import pysplishsplash as sph

    c, d, lo, tank_lo, tank_hi = geometry(job)
    tmp = job["tmpdir"]
    with open(os.path.join(tmp, "box.obj"), "w") as fh:
        fh.write(BOX_OBJ)
    # their block sampling: round(L / 2r) - 1 particles per axis from start + 2r, so a block
    # [lo - d/2, lo + (c + 1/2) d] puts c particles per axis at lo + (i + 1/2) d, as ours
    start = (lo - 0.5 * d).tolist()
    end = (lo + (c + 0.5) * d).tolist()
    conf = {
        "pause": False, "stopAt": (job["warmup"] + job["steps"] - 0.5) * job["dt"],
        "timeStepSize": job["dt"], "cflMethod": 0,
        "particleRadius": 0.5 * d, "simulationMethod": job["method"],
        "gravitation": [0.0, -job["gravity"], 0.0], "maxIterations": job["max_iterations"],
        "maxError": 100.0 * job["eta"], "boundaryHandlingMethod": 0, "enableZSort": True,
        "enablePartioExport": False, "enableVTKExport": False, "enableStateExport": False,
        "numberOfStepsPerRenderUpdate": 1,
    }
    if job.get("min_iterations") is not None:
        conf["minIterations"] = job["min_iterations"]
    if job["method"] == 0:
        conf.update(stiffness=job["stiffness"], exponent=job["gamma"])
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
        "FluidBlocks": [{"denseMode": 0, "start": start, "end": end,
                         "translation": [0.0, 0.0, 0.0], "scale": [1.0, 1.0, 1.0]}],
    }
    sf = os.path.join(tmp, "scene.json")
    with open(sf, "w") as fh:
        json.dump(scene, fh, indent=1)

    stop_at = conf["stopAt"]  # they step while t <= stopAt
    base, init_s = start_simulator(sph, sf, os.path.join(tmp, "out"), stop_at)
    sim = sph.Simulation.getCurrent()
    # the solver's own parameters in the scene file are not applied by 2.19 (measured: the
    # WCSPH stiffness stayed at its default 50); set them on the solver object instead and
    # read them back after the run
    tstep = sim.getTimeStep()
    cls = type(tstep)
    if job["method"] == 0:
        tstep.setValueFloat(cls.STIFFNESS, float(job["stiffness"]))
        tstep.setValueFloat(cls.EXPONENT, float(job["gamma"]))
    else:
        tstep.setValueFloat(cls.MAX_ERROR, 100.0 * job["eta"])
        tstep.setValueUInt(cls.MAX_ITERATIONS, int(job["max_iterations"]))
        if job.get("min_iterations") is not None:
            tstep.setValueUInt(cls.MIN_ITERATIONS, int(job["min_iterations"]))
        if getattr(cls, "MAX_ERROR_V", None) is not None and job.get("max_error_v_percent"):
            tstep.setValueFloat(cls.MAX_ERROR_V, float(job["max_error_v_percent"]))
    fluid = sim.getFluidModel(0)
    tm = sph.TimeManager.getCurrent()
    n = fluid.numActiveParticles()
    rho0 = fluid.getDensity0()

    def densities():
        try:  # a view of their density field (first n entries are the active particles)
            return np.array(np.asarray(fluid.getFieldBuffer("density"))[:n], dtype=float)
        except Exception:  # noqa: BLE001 - fall back to one call per particle
            return np.fromiter((fluid.getDensity(i) for i in range(n)), float, n)

    # Their python binding has no separate deferred init, so the steps run inside
    # runSimulation(); the per-step callback (called after every step) takes the time
    # stamps. A step's time is from the end of the previous callback to the start of this
    # one, so the read-out below is not counted.
    rec = {"k": 0, "last": None, "wall": [], "emax": [], "emean": [], "its": [], "its_v": [],
           "dt": []}

    def on_step():
        now = time.perf_counter()
        rec["k"] += 1
        if rec["k"] > job["warmup"] and len(rec["wall"]) < job["steps"]:
            rec["wall"].append(now - rec["last"])
            e = np.maximum(densities() / rho0 - 1.0, 0.0)
            rec["emax"].append(float(e.max()))
            rec["emean"].append(float(e.mean()))
            try:
                rec["its"].append(float(sim.getTimeStep().getNumIterations()))
            except Exception:  # noqa: BLE001 - not every solver exposes it
                rec["its"].append(float("nan"))
            get_v = getattr(sim.getTimeStep(), "getNumIterationsV", None)  # DFSPH, if bound
            rec["its_v"].append(float(get_v()) if get_v is not None else float("nan"))
            rec["dt"].append(float(tm.getTimeStepSize()))
        rec["last"] = time.perf_counter()

    base.setTimeStepCB(on_step)
    t1 = time.perf_counter()
    rec["last"] = t1
    base.runSimulation()
    run_s = time.perf_counter() - t1
    nb = 0
    for k in range(sim.numberOfBoundaryModels()):
        bm = sim.getBoundaryModel(k)
        nb += bm.numberOfParticles() if hasattr(bm, "numberOfParticles") else 0
    wall, emax, emean, its = rec["wall"], rec["emax"], rec["emean"], rec["its"]
    read_back = {}  # their parameters as the solver holds them (check that ours arrived)
    tstep = sim.getTimeStep()
    for key in ("KERNEL_METHOD", "GRAD_KERNEL_METHOD", "BOUNDARY_HANDLING_METHOD", "CFL_METHOD"):
        read_back[key.lower()] = sim.getValueInt(getattr(sph.Simulation, key))
    for key, kind in (("MIN_ITERATIONS", int), ("MAX_ITERATIONS", int), ("MAX_ERROR", float),
                      ("MAX_ERROR_V", float), ("STIFFNESS", float), ("EXPONENT", float)):
        pid = getattr(type(tstep), key, None)
        if pid is not None:  # the getter must match the parameter's type (no checks there)
            read_back[key.lower()] = (tstep.getValueUInt(pid) if kind is int
                                      else tstep.getValueFloat(pid))
    try:
        from importlib.metadata import version
        ver = version("pysplishsplash")
    except Exception:  # noqa: BLE001
        ver = "?"
    if not wall:
        raise SystemExit(f"no timed steps recorded ({rec['k']} steps ran)")
    x = np.array([fluid.getPosition(i) for i in range(0, n, max(1, n // 1000))])
    ms = 1e3 * float(np.mean(wall))
    out = {
        "n_fluid": n, "n_boundary": nb, "threads": int(os.environ.get("OMP_NUM_THREADS", 0)),
        "dt": job["dt"], "dt_used": float(np.mean(rec["dt"])), "steps": len(wall),
        "steps_run": rec["k"], "init_seconds": init_s, "run_seconds": run_s,
        "ms_per_step": ms, "ms_per_step_median": 1e3 * float(np.median(wall)),
        "us_per_particle_step": 1e3 * ms / max(n + nb, 1),
        "us_per_fluid_particle_step": 1e3 * ms / max(n, 1),
        "iterations_mean": float(np.nanmean(its)) if np.isfinite(its).any() else None,
        "iterations_divergence_mean": (float(np.nanmean(rec["its_v"]))
                                       if np.isfinite(rec["its_v"]).any() else None),
        "err_max": float(np.mean(emax)), "err_mean": float(np.mean(emean)),
        "err_max_final": emax[-1], "finite": bool(np.isfinite(x).all()),
        "expected_fluid": c**3, "version": ver, "read_back": read_back,
        "min_iterations": job.get("min_iterations"), "max_error_percent": 100.0 * job["eta"],
    }
    base.cleanup()
    print("RESULT " + json.dumps(out), flush=True)


if __name__ == "__main__":
    main(sys.argv[1])
