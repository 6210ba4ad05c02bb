"""One lpsph case for the peer comparison: warm-up, timed steps, density error (JSON out).

    .venv/bin/python benchmarks/peers/worker_ours.py JOB.json

Run by run_peers.py with the project's own environment. JOB keys: scene, scene_params,
solver, overrides (run parameters, see lpsph/inputs/params.py), dt [s] or "auto" (the solver's own
choice at t = 0, then held fixed), warmup, steps, threads.
Prints one line ``RESULT {json}``.

Per-step wall time is measured around ``solver.step`` only (no output, no particle
removal); the density error is ours: e_i = max(rho_i / rho0 - 1, 0) over the fluid
particles after each step (lpsph.core.sph.density_error / error_norms), averaged over the timed
steps (max norm and mean norm).
"""

import json
import sys
import time

import numpy as np


def main(path: str) -> None:
    job = json.loads(open(path).read())
    from lpsph._jit import set_threads
    from lpsph.core.state import State, make_fluid
    from lpsph.inputs.config import resolve
    from lpsph.inputs.scenes import build_scene
    from lpsph.solvers import make_solver

    threads = set_threads(job["threads"])
    scene = build_scene(job["scene"], "1", **job["scene_params"])
    cfg = resolve(job["scene"], {"solver": job["solver"], **job["scene_params"], **job["overrides"]})
    fl = make_fluid(scene, cfg.get("rho0"), cfg.get("gravity"))
    st = State(scene, fl)
    s = make_solver(cfg, fl, scene)
    s.initialize(st)
    if job["dt"] == "auto":  # our CFL step at t = 0 (wcsph: BT07), then held fixed
        dt = float(s.choose_dt(st, None)[0])
    else:
        dt = float(job["dt"])
    t0 = time.perf_counter()
    for _ in range(job["warmup"]):
        s.step(st, dt)
        st.t += dt
        st.step += 1
    warm = time.perf_counter() - t0
    s.timer.seconds.clear()
    wall, emax, emean, its, its_div = [], [], [], [], []
    for _ in range(job["steps"]):
        t1 = time.perf_counter()
        info = s.step(st, dt)
        wall.append(time.perf_counter() - t1)
        st.t += dt
        st.step += 1
        emax.append(info.density_error_max)
        emean.append(info.density_error_mean)
        its.append(info.iterations)
        its_div.append(info.iterations_divergence)
    n = scene.n_fluid + scene.n_boundary
    ms = 1e3 * float(np.mean(wall))
    out = {
        "n_fluid": scene.n_fluid, "n_boundary": scene.n_boundary, "threads": threads,
        "dt": dt, "steps": len(wall), "warmup_seconds": warm,
        "ms_per_step": ms, "ms_per_step_median": 1e3 * float(np.median(wall)),
        "us_per_particle_step": 1e3 * ms / n,
        "us_per_fluid_particle_step": 1e3 * ms / scene.n_fluid,
        "iterations_mean": float(np.mean(its)),
        "iterations_divergence_mean": float(np.mean(its_div)),
        "err_max": float(np.mean(emax)), "err_mean": float(np.mean(emean)),
        "err_max_final": float(emax[-1]), "finite": bool(np.isfinite(st.x).all()),
        "B": float(getattr(s, "B", float("nan"))), "c_s": float(s.c_s),
        "h": scene.h, "dx": scene.dx,
    }
    print("RESULT " + json.dumps(out), flush=True)


if __name__ == "__main__":
    main(sys.argv[1])
