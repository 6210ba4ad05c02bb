"""One PySPH case (WCSPHScheme, 2D dam break) for the peer comparison.

    benchmarks/peers/.venv/bin/python benchmarks/peers/worker_pysph.py JOB.json

Run by run_peers.py in the peer environment. The particles are ours (an .npz written from
lpsph.inputs.scenes: fluid and wall positions, dx, h); mass rho0 dx^2, rho = rho0 at rest.
PySPH's WCSPHScheme with its defaults (continuity density for fluid and walls, PEC
integrator: one force evaluation per step, XSPH) except: c0 = our c_s (so the Tait B
rho0 c0^2 / gamma is ours), gamma 7, alpha as given (ours: 0), beta 0, gy = -g, cubic
spline with h = 1.2 dx, fixed dt (ours at t = 0), no output. Threads: serial build for 1
thread, ``--openmp`` otherwise (OMP_NUM_THREADS set by the driver).

Per-step time: from the end of one ``post_step`` callback to the start of the next, so the
density read-out in the callback is not counted. Prints one line ``RESULT {json}``.
"""

import json
import os
import sys
import time

import numpy as np


def main(path: str) -> None:
    job = json.loads(open(path).read())
    from pysph.base.kernels import CubicSpline
    from pysph.base.utils import get_particle_array_wcsph
    from pysph.solver.application import Application
    from pysph.sph.scheme import WCSPHScheme

    data = np.load(job["particles"])
    dx, h = float(data["dx"]), float(data["h"])
    rho0, dt = job["rho0"], float(job["dt"])
    total = job["warmup"] + job["steps"]
    rec = {"k": 0, "last": None, "wall": [], "emax": [], "emean": []}

    class DamBreak(Application):
        def create_scheme(self):
            return WCSPHScheme(["fluid"], ["boundary"], dim=2, rho0=rho0, c0=job["c0"], h0=h,
                               hdx=h / dx, gamma=job["gamma"], gy=-job["gravity"],
                               alpha=job["alpha"], beta=0.0)

        def configure_scheme(self):
            self.scheme.configure_solver(kernel=CubicSpline(dim=2), dt=dt, tf=total * dt,
                                         adaptive_timestep=False, pfreq=10**9)

        def create_particles(self):
            m = rho0 * dx**2
            arrays = []
            for name, x in (("fluid", data["x_fluid"]), ("boundary", data["x_boundary"])):
                n = x.shape[0]
                arrays.append(get_particle_array_wcsph(
                    name=name, x=x[:, 0].copy(), y=x[:, 1].copy(), m=np.full(n, m),
                    rho=np.full(n, rho0), h=np.full(n, h)))
            self.scheme.setup_properties(arrays)
            return arrays

        def post_step(self, solver):
            now = time.perf_counter()
            rec["k"] += 1
            if rec["k"] > job["warmup"] and len(rec["wall"]) < job["steps"]:
                rec["wall"].append(now - rec["last"])
                rho = self.particles[0].get("rho")
                e = np.maximum(rho / rho0 - 1.0, 0.0)
                rec["emax"].append(float(e.max()))
                rec["emean"].append(float(e.mean()))
            rec["last"] = time.perf_counter()

    tmp = job["tmpdir"]
    app = DamBreak(fname="peer_dam_break_2d", output_dir=os.path.join(tmp, "out"))
    argv = ["--disable-output", "-q"]
    if job["threads"] > 1:
        argv.append("--openmp")
    t0 = time.perf_counter()
    app.setup(argv)  # builds and compiles (cached in ~/.pysph)
    setup_s = time.perf_counter() - t0
    rec["last"] = time.perf_counter()
    app.solver.solve(show_progress=False)
    run_s = time.perf_counter() - rec["last"]
    wall = rec["wall"]
    if not wall:
        raise SystemExit(f"no timed steps recorded ({rec['k']} steps ran)")
    nf, nb = data["x_fluid"].shape[0], data["x_boundary"].shape[0]
    ms = 1e3 * float(np.mean(wall))
    try:
        from importlib.metadata import version
        ver = version("pysph")
    except Exception:  # noqa: BLE001
        ver = "?"
    out = {
        "n_fluid": nf, "n_boundary": nb, "threads": job["threads"], "dt": dt,
        "steps": len(wall), "steps_run": rec["k"], "setup_seconds": setup_s,
        "run_seconds": run_s, "ms_per_step": ms,
        "ms_per_step_median": 1e3 * float(np.median(wall)),
        "us_per_particle_step": 1e3 * ms / (nf + nb), "us_per_fluid_particle_step": 1e3 * ms / nf,
        "iterations_mean": None, "err_max": float(np.mean(rec["emax"])),
        "err_mean": float(np.mean(rec["emean"])), "err_max_final": rec["emax"][-1],
        "finite": bool(np.isfinite(app.particles[0].get("x")).all()), "version": ver,
        "openmp": job["threads"] > 1,
    }
    print("RESULT " + json.dumps(out), flush=True)


if __name__ == "__main__":
    main(sys.argv[1])
