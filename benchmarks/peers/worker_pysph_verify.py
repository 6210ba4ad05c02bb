"""One of PySPH's own verification examples, at its defaults, for the verification table.

    benchmarks/peers/.venv/bin/python benchmarks/peers/worker_pysph_verify.py JOB.json

Run by run_peers.py (``--cases drop,tg``) in the peer environment. JOB keys: example
(``elliptical_drop`` or ``taylor_green``: the module in ``pysph.examples``), args (extra
command-line arguments of the example, e.g. ``["--tf", "0.5"]``), keep (a folder that the
first and last output files are copied to), build_only (true: ``setup()`` alone, which
generates and compiles the equations into PySPH's cache ``~/.pysph``, then stop).

The example runs through its own Application: ``setup()`` (parsing, particles, code
generation and compilation), then ``solve()``, whose duration PySPH writes to its info file
as ``cpu_time`` (wall-clock seconds of the solver loop, compilation excluded); ``--no-openmp``
and OMP_NUM_THREADS = 1 make it serial. Output: PySPH's own files (npz without h5py; hdf5
files are written again as npz through PySPH's own load and dump, so that the reader in
lpsph.studies.verify.peers sees one format). Prints one line ``RESULT {json}``.
"""

import importlib
import json
import os
import shutil
import sys
import time

APPS = {"elliptical_drop": "EllipticalDrop", "taylor_green": "TaylorGreen"}


def _npz(path: str, keep: str) -> str:
    """Copy (or, for hdf5, rewrite as npz) one output file into ``keep``."""
    from pysph.solver.output import dump, load

    base = os.path.splitext(os.path.basename(path))[0]
    target = os.path.join(keep, base + ".npz")
    if path.endswith(".npz"):
        shutil.copy(path, target)
    else:
        data = load(path)
        dump(target, list(data["arrays"].values()), data["solver_data"])
    return target


def main(path: str) -> None:
    job = json.loads(open(path).read())
    from pysph.solver.utils import get_files

    mod = importlib.import_module(f"pysph.examples.{job['example']}")
    out_dir = os.path.join(job["tmpdir"], "out")
    app = getattr(mod, APPS[job["example"]])(output_dir=out_dir)
    argv = ["-d", out_dir, "--no-openmp", "-q", *job.get("args", [])]
    t0 = time.perf_counter()
    app.setup(argv)
    setup_s = time.perf_counter() - t0
    try:
        from importlib.metadata import version
        ver = version("pysph")
    except Exception:  # noqa: BLE001
        ver = "?"
    out = {"version": ver, "setup_seconds": setup_s, "argv": argv,
           "scheme": getattr(app.options, "scheme", None)}
    if job.get("build_only"):
        print("RESULT " + json.dumps(out), flush=True)
        return
    app.solve()
    info = json.loads(open(app.info_filename).read())
    files = get_files(out_dir, app.fname)
    if not files:
        raise SystemExit(f"no output files in {out_dir}")
    keep = job["keep"]
    os.makedirs(keep, exist_ok=True)
    first, last = _npz(files[0], keep), _npz(files[-1], keep)
    pa = app.particles
    solver = app.solver
    out.update({
        "cpu_time": float(info["cpu_time"]), "steps": int(solver.count), "t": float(solver.t),
        "n_particles_with_ghosts": int(sum(a.get_number_of_particles() for a in pa)),
        "dx": float(getattr(app, "dx", float("nan"))),
        "h": float(pa[0].get("h")[0]), "kernel": type(solver.kernel).__name__
        if getattr(solver, "kernel", None) is not None else None,
        "integrator": type(solver.integrator).__name__,
        "adaptive_timestep": bool(getattr(solver, "adaptive_timestep", False)),
        "first": first, "last": last, "n_files": len(files),
    })
    print("RESULT " + json.dumps(out), flush=True)


if __name__ == "__main__":
    main(sys.argv[1])
