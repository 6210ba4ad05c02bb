"""Peers side by side: lpsph against PySPH (2D dam break) and SPlisHSPlasH (3D dam break).

    .venv/bin/python benchmarks/peers/run_peers.py [--threads 1,2] [--steps 20] [--quick]

(``make bench-peers`` runs it.) The peers live in their own virtual environment,
benchmarks/peers/.venv (created on first use; never a dependency of lpsph): PySPH 1.0b2 from
its sdist (needs a C++ compiler; its build needs cython, compyle, cyarray, mako, pytools,
beaker) and SPlisHSPlasH's ``pysplishsplash`` wheel. A peer that cannot be installed or run
is reported as "not installed: <reason>" / "failed: <reason>" and the rest still runs.

Every case runs in its own process, one after another, with OMP_NUM_THREADS and
NUMBA_NUM_THREADS set to the thread count. Per-step times exclude start-up and compilation
(``--warmup`` steps first) and are the mean over ``--steps`` timed steps.

Density error, for every code the same definition (ours, lpsph.core.sph.density_error):
e_i = max(rho_i / rho0 - 1, 0) over the fluid particles, per step its max and mean over
the particles, then averaged over the timed steps; each code's own density estimate.

Cases
* 2D dam break (scene dam_break_2d, 48 x 96 = 4,608 fluid + 1,746 wall particles): our
  WCSPH and PySPH's WCSPHScheme on the same particle positions (taken from lpsph.inputs.scenes),
  mass rho0 dx^2, h = 1.2 dx, cubic spline, Tait gamma = 7 with c0 = our c_s (so the same
  B), the same fixed dt (our BT07 CFL step at t = 0), alpha as --alpha.
* 3D dam break (scene dam_break_3d, 48^3 = 110,592 fluid, h = dx): SPlisHSPlasH's WCSPH,
  PCISPH, PBF, IISPH and DFSPH with fixed dt (cflMethod 0), particleRadius dx/2 (support
  4 r = 2 dx = 2h), the same 48^3 lattice, cubic spline, no viscosity, Akinci 2012 particle
  walls (boundaryHandlingMethod 0; their own sampling of the tank faces). Ours: every solver
  whose registry record names a SPlisHSPlasH counterpart, at our default walls and with
  Akinci walls as theirs, on the same lattice. See docs/benchmarks.md (peers) for the
  matching of tolerances (their maxError is a mean error in percent) and minimum iterations.
* Verification (``--cases drop,tg``; ``make bench-peers-verify``): PySPH's own examples
  elliptical_drop and taylor_green at their defaults beside every solver of ours, the true
  error of each measured the same way (lpsph.studies.verify.peers) and each code's run time
  without compilation; a CSV record (docs/peers-verification.md).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
PEER_VENV = Path(os.environ.get("LPSPH_PEER_VENV", HERE / ".venv"))  # or --peer-venv
PEER_PY = PEER_VENV / "bin" / "python"

# what each peer needs, in install order (pip arguments)
INSTALL = {
    "pysplishsplash": [["numpy>=2,<3"], ["pysplishsplash"]],
    "pysph": [["numpy>=2,<3"],
              ["cython>=3", "compyle>=0.8", "cyarray", "mako", "pytools", "beaker",
               "setuptools>=42", "wheel"],
              ["--no-build-isolation", "pysph"]],
}
IMPORT = {"pysplishsplash": "import pysplishsplash", "pysph": "import pysph.sph.scheme"}


def peer_env() -> dict:
    """Environment for the peer interpreter. The pysplishsplash 2.19 wheel bundles its own
    libGLdispatch but links the system libGL/libGLX; importing it then segfaults in
    __glDispatchInit (measured here). Preloading the system libGLdispatch fixes the import."""
    env = dict(os.environ)
    for lib in ("/lib/x86_64-linux-gnu/libGLdispatch.so.0", "/usr/lib/x86_64-linux-gnu/libGLdispatch.so.0",
                "/usr/lib64/libGLdispatch.so.0"):
        if os.path.exists(lib):
            env["LD_PRELOAD"] = (lib + " " + env.get("LD_PRELOAD", "")).strip()
            break
    return env


def git_commit() -> str:
    """The checkout's short commit, or 'unknown'."""
    r = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                       text=True)
    return r.stdout.strip() if r.returncode == 0 else "unknown"


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def last_error_line(text: str) -> str:
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    for ln in reversed(lines):
        if "error" in ln.lower():
            return ln[:300]
    return (lines[-1] if lines else "no output")[:300]


def ensure_peer(name: str, install: bool) -> str | None:
    """Make ``name`` importable in the peer venv; None when it is, else the reason."""
    if not PEER_PY.exists():
        if not install:
            return "peer environment missing (run without --no-install)"
        log(f"creating {PEER_VENV}")
        r = subprocess.run([sys.executable, "-m", "venv", str(PEER_VENV)],
                           capture_output=True, text=True)
        if r.returncode:
            return "venv: " + last_error_line(r.stderr + r.stdout)
        subprocess.run([str(PEER_PY), "-m", "pip", "install", "--quiet", "--upgrade", "pip"],
                       capture_output=True, text=True)
    ok = subprocess.run([str(PEER_PY), "-c", IMPORT[name]], capture_output=True, text=True,
                        env=peer_env())
    if ok.returncode == 0:
        return None
    if not install:
        return f"import failed (exit {ok.returncode}): " + last_error_line(ok.stderr)
    logfile = PEER_VENV / f"install-{name}.log"
    with open(logfile, "w") as fh:
        for args in INSTALL[name]:
            log(f"pip install {' '.join(args)} (log: {logfile})")
            r = subprocess.run([str(PEER_PY), "-m", "pip", "install", *args],
                               stdout=fh, stderr=subprocess.STDOUT, text=True)
            if r.returncode:
                fh.flush()
                return f"pip install {args[-1]}: " + last_error_line(logfile.read_text())
    ok = subprocess.run([str(PEER_PY), "-c", IMPORT[name]], capture_output=True, text=True,
                        env=peer_env())
    if ok.returncode == 0:
        return None
    return f"import failed (exit {ok.returncode}): " + last_error_line(ok.stderr)


def run_worker(python: Path | str, script: str, job: dict, threads: int, timeout: float) -> dict:
    """Run one case in a fresh process; its result dict or {"status": "failed: ..."}."""
    env = dict(peer_env() if str(python) == str(PEER_PY) else os.environ,
               OMP_NUM_THREADS=str(threads), NUMBA_NUM_THREADS=str(threads),
               MKL_NUM_THREADS=str(threads), OPENBLAS_NUM_THREADS=str(threads))
    with tempfile.TemporaryDirectory(prefix="lpsph-peers-") as tmp:
        job = dict(job, tmpdir=tmp)
        jf = Path(tmp) / "job.json"
        jf.write_text(json.dumps(job))
        t0 = time.perf_counter()
        try:
            r = subprocess.run([str(python), str(HERE / script), str(jf)], capture_output=True,
                               text=True, env=env, cwd=tmp, timeout=timeout)
        except subprocess.TimeoutExpired:
            return {"status": f"failed: timed out after {timeout:.0f} s"}
        total = time.perf_counter() - t0
    for ln in r.stdout.splitlines():
        if ln.startswith("RESULT "):
            out = json.loads(ln[len("RESULT "):])
            out.update(status="ok", process_seconds=total)
            return out
    return {"status": "failed: " + last_error_line(r.stderr + r.stdout)}


def geometry_3d(particles_across: int) -> dict:
    """Fluid lattice and tank of our dam_break_3d, for the SPlisHSPlasH scene file: their walls
    are particles ON the tank faces; ours sit in layers from half a spacing outside the faces.
    Putting their faces on our first wall layer keeps the fluid-wall particle distance dx of
    ours (their faces through our faces would put the first fluid row dx/2 from the wall
    particles: 45 % over-dense at 8^3, measured). The same as ``lpsph bench --to-solution``'s
    (lpsph.studies.solution.splash_geometry)."""
    from lpsph.inputs.scenes import build_scene
    from lpsph.studies.solution import splash_geometry

    return splash_geometry(build_scene("dam_break_3d", "1", particles_across=particles_across))


def particles_2d(particles_across: int, path: Path) -> None:
    """Our dam_break_2d particles (fluid, walls), spacing and h, for PySPH."""
    import numpy as np

    from lpsph.inputs.scenes import build_scene

    sc = build_scene("dam_break_2d", "1", particles_across=particles_across)
    np.savez(path, x_fluid=sc.x_fluid, x_boundary=sc.x_boundary, dx=sc.dx, h=sc.h)


def fmt(v, spec=".3g") -> str:
    if v is None or v == "":
        return "-"
    if isinstance(v, float):
        return format(v, spec)
    return str(v)


def pct(v) -> str:
    return "-" if v is None else f"{100 * v:.3g}"


COLUMNS = ["case", "threads", "ours", "peer", "ours_ms", "peer_ms", "ratio", "ours_us_p",
           "peer_us_p", "ours_err_max", "ours_err_mean", "peer_err_max", "peer_err_mean",
           "ours_iters", "peer_iters", "ours_iters_divergence", "peer_iters_divergence",
           "ours_particles", "peer_particles", "dt", "peer_status", "peer_version"]


def row(case, threads, ours_name, peer_name, o: dict, p: dict, dt) -> dict:
    ok_o = o.get("status") == "ok"
    ok_p = p.get("status") == "ok"
    return {
        "case": case, "threads": threads, "ours": ours_name, "peer": peer_name,
        "ours_ms": o.get("ms_per_step") if ok_o else None,
        "peer_ms": p.get("ms_per_step") if ok_p else None,
        "ratio": (o["ms_per_step"] / p["ms_per_step"]) if ok_o and ok_p else None,
        "ours_us_p": o.get("us_per_particle_step") if ok_o else None,
        "peer_us_p": p.get("us_per_particle_step") if ok_p else None,
        "ours_err_max": o.get("err_max") if ok_o else None,
        "ours_err_mean": o.get("err_mean") if ok_o else None,
        "peer_err_max": p.get("err_max") if ok_p else None,
        "peer_err_mean": p.get("err_mean") if ok_p else None,
        "ours_iters": o.get("iterations_mean") if ok_o else None,
        "peer_iters": p.get("iterations_mean") if ok_p else None,
        "ours_iters_divergence": o.get("iterations_divergence_mean") if ok_o else None,
        "peer_iters_divergence": p.get("iterations_divergence_mean") if ok_p else None,
        "ours_particles": (f"{o['n_fluid']}+{o['n_boundary']}" if ok_o else o.get("status")),
        "peer_particles": (f"{p['n_fluid']}+{p['n_boundary']}" if ok_p else None),
        "dt": dt, "peer_status": p.get("status"), "peer_version": p.get("version"),
    }


def markdown(rows: list[dict], meta: dict) -> str:
    head = ("| case | threads | ours | peer | ours ms/step | peer ms/step | ratio ours/peer | "
            "ours us/p-step | peer us/p-step | ours err max / mean [%] | "
            "peer err max / mean [%] | ours / peer iterations | particles ours / peer "
            "(fluid+wall) | dt [s] |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        peer_ms = fmt(r["peer_ms"]) if r["peer_ms"] is not None else r["peer_status"]
        lines.append(
            f"| {r['case']} | {r['threads']} | {r['ours']} | {r['peer']} | {fmt(r['ours_ms'])} | "
            f"{peer_ms} | {fmt(r['ratio'], '.2f')} | {fmt(r['ours_us_p'])} | "
            f"{fmt(r['peer_us_p'])} | {pct(r['ours_err_max'])} / {pct(r['ours_err_mean'])} | "
            f"{pct(r['peer_err_max'])} / {pct(r['peer_err_mean'])} | "
            f"{fmt(r['ours_iters'], '.2f')} / {fmt(r['peer_iters'], '.2f')}"
            + (f" (divergence {fmt(r['ours_iters_divergence'], '.2f')} / "
               f"{fmt(r['peer_iters_divergence'], '.2f')})" if r.get("ours_iters_divergence") else "")
            + " | "
            f"{r['ours_particles']} / {r['peer_particles'] or '-'} | {fmt(r['dt'])} |")
    versions = sorted({f"{r['peer'].split()[0]} {r['peer_version']}" for r in rows
                       if r.get("peer_version")})
    notes = [
        "",
        "Peers: " + (", ".join(versions) or "none ran") + ".",
        f"Machine: {meta['machine']}; {meta['steps']} timed steps after {meta['warmup']} "
        f"warm-up steps (2D: {meta['steps_2d']}); eta = {meta['eta']}; {meta['when']}.",
        "ratio < 1: ours is faster per step. Density error e_i = max(rho_i/rho0 - 1, 0), "
        "max and mean over the fluid, averaged over the timed steps, each code's own density.",
        "DFSPH rows: our eta_divergence 1 /s against their maxErrorV = 100 eta_divergence dt % "
        "(both bound the mean density change from the velocity divergence; theirs per step).",
        "Ours '(mean)': stop test on the mean error <= eta, as SPlisHSPlasH's maxError "
        f"= {100 * meta['eta']:g} % (a mean, in percent), at SPlisHSPlasH's minimum iterations.",
        "Walls: ours '(mean)' at our default wall model, '(mean, akinci walls)' with Akinci "
        "et al. 2012's, as SPlisHSPlasH's boundaryHandlingMethod 0: compare density errors "
        "only between rows with the same walls.",
    ]
    return "\n".join(lines + notes) + "\n"


def run_2d(a, th: int, n2d: int, status: dict) -> list[dict]:
    """2D dam break: our WCSPH, then PySPH's WCSPHScheme with our dt, c_s and particles."""
    base = {"scene": "dam_break_2d", "scene_params": {"particles_across": n2d},
            "warmup": a.warmup, "steps": a.steps_2d, "threads": th}
    log(f"[{th} thread(s)] 2D dam break: ours wcsph")
    o = run_worker(sys.executable, "worker_ours.py",
                   dict(base, solver="wcsph", dt="auto",
                        overrides={"eta": a.eta, "alpha": a.alpha}), th, a.timeout)
    if status.get("pysph"):
        p = {"status": status["pysph"]}
    elif o.get("status") != "ok":
        p = {"status": "skipped: ours failed (the peer needs our dt and B)"}
    else:
        log(f"[{th} thread(s)] 2D dam break: PySPH WCSPHScheme")
        with tempfile.TemporaryDirectory(prefix="lpsph-peers-") as tmp:
            pf = Path(tmp) / "particles.npz"
            particles_2d(n2d, pf)
            p = run_worker(PEER_PY, "worker_pysph.py",
                           dict(base, dt=o["dt"], c0=o["c_s"], rho0=1000.0, gravity=9.81,
                                alpha=a.alpha, gamma=7.0, particles=str(pf)), th, a.timeout)
    return [row("dam_break_2d", th, "wcsph", "PySPH WCSPHScheme", o, p, o.get("dt"))]


# SPlisHSPlasH's simulationMethod numbers (its Simulation.h, SimulationMethods) and the minimum
# iterations it uses (its TimeStep default 2; PCISPH 3). Which of our solvers runs beside
# which of theirs is the solver registry's to say (a record's peers["splishsplash"]).
SPLASH_METHODS = {"WCSPH": 0, "PCISPH": 1, "PBF": 2, "IISPH": 3, "DFSPH": 4}
SPLASH_MIN_ITERATIONS = {"PCISPH": 3, "PBF": 2, "IISPH": 2, "DFSPH": 2}
# our options that set a solver as SPlisHSPlasH does it, where our default differs (a third row
# of ours, with Akinci walls: "as SPlisHSPlasH"): IISPH and DFSPH stop on their linearised
# (predicted) density there, ours by default on the measured one (docs/iisph-dfsph.md)
SPLASH_AS_THEIRS: dict[str, dict] = {"IISPH": {"stop_density": "predicted"},
                                     "DFSPH": {"stop_density": "predicted"}}


def pairs_3d() -> list[tuple]:
    """(their method name, their method number, our solver, minimum iterations) for every
    registered solver whose record names a SPlisHSPlasH counterpart."""
    from lpsph.inputs import registry

    out = []
    for name, rec in registry.solvers().items():
        peer = rec.peers.get("splishsplash")
        if peer in SPLASH_METHODS:
            out.append((peer, SPLASH_METHODS[peer], name, SPLASH_MIN_ITERATIONS.get(peer)))
    return out


# DFSPH's divergence tolerance: their maxErrorV [%] bounds the mean density change per time
# step, ours eta_divergence [1/s] per second, so maxErrorV = 100 eta_divergence dt (their
# default 0.1 % at dt = 1 ms is our default 1 /s)
ETA_DIVERGENCE = 1.0


def run_3d(a, th: int, n3d: int, status: dict) -> list[dict]:
    """3D dam break: SPlisHSPlasH's four solvers, each next to the matching runs of ours."""
    base = {"scene": "dam_break_3d", "scene_params": {"particles_across": n3d},
            "warmup": a.warmup, "steps": a.steps, "threads": th}
    ours: dict[str, dict] = {}

    def our(key, solver, dt, **ov):
        if key not in ours:  # one run per setting, shared by the rows that use it
            log(f"[{th} thread(s)] 3D dam break: ours {key}")
            ours[key] = run_worker(sys.executable, "worker_ours.py",
                                   dict(base, solver=solver, dt=dt,
                                        overrides={"eta": a.eta, **ov}), th, a.timeout)
        return ours[key]

    ow = our("wcsph", "wcsph", "auto")
    geo = dict(base, eta=a.eta, rho0=1000.0, gravity=9.81, gamma=7.0,
               geometry=geometry_3d(n3d))
    rows = []
    for peer_name, method, solver, min_it in pairs_3d():
        if peer_name == "WCSPH":  # the same Tait B and our CFL step, held fixed, for both
            dt = ow.get("dt") if ow.get("status") == "ok" else None
        else:
            dt = a.dt_3d
        if status.get("pysplishsplash"):
            p = {"status": status["pysplishsplash"]}
        elif dt is None:
            p = {"status": "skipped: ours failed (the peer needs our dt and B)"}
        else:
            log(f"[{th} thread(s)] 3D dam break: SPlisHSPlasH {peer_name}")
            p = run_worker(PEER_PY, "worker_splash.py",
                           dict(geo, method=method, name=peer_name, dt=dt,
                                stiffness=ow.get("B"), min_iterations=min_it,
                                max_iterations=100,
                                max_error_v_percent=100.0 * ETA_DIVERGENCE * dt),
                           th, a.timeout)
        peer = f"SPlisHSPlasH {peer_name}"
        if peer_name == "WCSPH":
            # WCSPH at alpha = 0 has SPlisHSPlasH's Akinci walls by default; also ours
            # rebuilding its lists every step, as theirs do: 20 steps from rest keep the
            # Verlet lists almost for free (docs/benchmarks.md)
            rows.append(row("dam_break_3d", th, solver, peer, ow, p, dt))
            o0 = our(f"{solver}, skin 0", solver, "auto", neighbor_skin=0.0)
            rows.append(row("dam_break_3d", th, f"{solver}, skin 0", peer, o0, p, dt))
            continue
        from lpsph.inputs import registry

        stop = {"error_norm": "mean", "min_iterations": min_it, "max_iterations": 100}
        if "eta_divergence" in {o.name for o in registry.record(solver).options}:
            stop["eta_divergence"] = ETA_DIVERGENCE
        # ours at our default walls, ours with their (Akinci) walls: errors compare only there
        variants = [(f"{solver} (mean)", {}),
                    (f"{solver} (mean, akinci walls)", {"wall_pressure": "akinci"})]
        if peer_name in SPLASH_AS_THEIRS:
            variants.append((f"{solver} (mean, akinci walls, as SPlisHSPlasH)",
                             {"wall_pressure": "akinci", **SPLASH_AS_THEIRS[peer_name]}))
        for label, ov in variants:
            o = our(label, solver, a.dt_3d, **stop, **ov)
            rows.append(row("dam_break_3d", th, label, peer, o, p, dt))
    return rows


# The verification cases beside PySPH's own examples (docs/peers-verification.md): the
# example module, its extra arguments (full size: its defaults; --quick: a coarse lattice)
# and the array holding the fluid. Ours at the matching resolution factor of our scene.
VERIFY = {
    "drop": {"case": "elliptical_drop", "example": "elliptical_drop", "args": [],
             "quick_args": ["--nx", "10"], "resolution": "1", "quick_resolution": "0.25"},
    "tg": {"case": "taylor_green", "example": "taylor_green", "args": ["--tf", "0.5"],
           "quick_args": ["--nx", "10", "--tf", "0.05"], "resolution": "1",
           "quick_resolution": "0.2"},
}


def pysph_verify_row(key: str, a, th: int, status: dict) -> tuple[dict, dict]:
    """PySPH's example of a verification case, at its defaults: a build-only process first
    (code generation and compilation, cached in ~/.pysph), then the timed run; its first and
    last output files measured by lpsph.studies.verify.peers. (row, the worker's result)."""
    from lpsph.studies.verify import peers

    v = VERIFY[key]
    row = {"code": "pysph", "case": v["case"], "solver": "", "threads": th}
    if status.get("pysph"):
        return {**row, "status": "not run", "reason": status["pysph"]}, {}
    args = v["quick_args"] if a.quick else v["args"]
    with tempfile.TemporaryDirectory(prefix="lpsph-peers-verify-") as keep:
        job = {"example": v["example"], "args": args, "keep": keep}
        log(f"[{th} thread(s)] {v['case']}: PySPH example, build")
        b = run_worker(PEER_PY, "worker_pysph_verify.py", dict(job, build_only=True), th,
                       a.timeout)
        if b.get("status") != "ok":
            return {**row, "status": "failed", "reason": b.get("status")}, b
        log(f"[{th} thread(s)] {v['case']}: PySPH example, timed run")
        p = run_worker(PEER_PY, "worker_pysph_verify.py", job, th, a.timeout)
        if p.get("status") != "ok":
            return {**row, "status": "failed", "reason": p.get("status")}, p
        first, last = peers.read_pysph_npz(p["first"]), peers.read_pysph_npz(p["last"])
    if v["case"] == "elliptical_drop":
        m = peers.drop_measure(first, last, p["dx"])
        measured, exact, err = m["b"], m["b_exact"], m["b_error_pct"]
    else:
        m = peers.taylor_green_measure(peers.velocities(first["arrays"]),
                                       peers.velocities(last["arrays"]), last["t"])
        measured, exact, err = m["energy_ratio"], m["energy_ratio_exact"], m["error_pct"]
    n = len(peers.positions(last["arrays"]))  # real particles (the files hold no ghosts)
    row.update(solver=p.get("scheme") or "", status="complete", dx_m=p["dx"], h_m=p["h"],
               n_particles=n, steps=p["steps"], t_s=last["t"],
               wall_s=p["cpu_time"], compile_s=b.get("setup_seconds"), measured=measured,
               exact=exact, error_pct=err, version=p.get("version"))
    return row, p


def ours_verify_rows(key: str, a, th: int) -> list[dict]:
    """Every registered solver of ours at its defaults on the case (each in its own
    process): lpsph.studies.verify.peers.ours_drop / ours_taylor_green."""
    from lpsph.inputs import registry
    from lpsph.inputs.scenes import SCENES
    from lpsph.studies.verify import peers

    v = VERIFY[key]
    rows = []
    for solver in registry.solvers():
        if v["case"] == "taylor_green" and peers.TG_SCENE not in SCENES:  # a "not run" row
            rows.append({**peers.ours_taylor_green(solver), "threads": th})
            continue
        log(f"[{th} thread(s)] {v['case']}: ours {solver}")
        job = {"case": v["case"], "solver": solver, "threads": th,
               "resolution": v["quick_resolution"] if a.quick else v["resolution"]}
        o = run_worker(sys.executable, "worker_ours_verify.py", job, th, a.timeout)
        r = o.get("row") or {"code": "lpsph", "case": v["case"], "solver": solver,
                             "status": "failed", "reason": o.get("status")}
        rows.append({**r, "threads": th})
    return rows


def render_verification(record: Path | str) -> str:
    """The markdown table of a verification record (a CSV written by run_verify), with the
    PySPH version and the settings of its examples from the record's header."""
    from lpsph.studies.verify import peers

    head = {}
    for ln in Path(record).read_text().splitlines():
        if ln.startswith("# ") and ": " in ln:
            k, v = ln[2:].split(": ", 1)
            head[k] = v
    notes = [f"PySPH {head.get('pysph_version', '?')}, lpsph {head.get('lpsph_version', '?')}; "
             f"{head.get('cpu_count', '?')} CPUs; threads {head.get('threads', '?')}; "
             f"{head.get('date', '?')}."]
    for k, v in head.items():
        if k.startswith("pysph_") and k != "pysph_version":
            notes.append(f"{k[len('pysph_'):]}: {v}")
    return peers.markdown(peers.read_csv(record)) + "\n" + "\n".join(notes) + "\n"


def run_verify(a, threads: list[int], keys: list[str], status: dict) -> int:
    """The verification rows (PySPH's example, then ours) per case and thread count; the
    table in --out and, with --record, benchmarks/records/peers-verification-DATE-COMMIT.csv."""
    from lpsph.studies.verify import peers

    rows, settings = [], {}
    t_all = time.perf_counter()
    for th in threads:
        for key in keys:
            prow, p = pysph_verify_row(key, a, th, status)
            rows.append(prow)
            if p.get("argv"):
                settings[f"pysph_{VERIFY[key]['example']}"] = {
                    k: p.get(k) for k in ("argv", "scheme", "kernel", "integrator",
                                          "adaptive_timestep", "n_files")}
            rows += ours_verify_rows(key, a, th)
    pver = next((r["version"] for r in rows if r.get("version")), "not run")
    settings = {"pysph_version": pver, "lpsph_version": peers.lpsph_version(),
                "threads": threads, "quick": a.quick, **settings,
                "method": "docs/peers-verification.md",
                "seconds_in_all": round(time.perf_counter() - t_all)}
    out = Path(a.out)
    stem = "peers-verification-quick" if a.quick else "peers-verification"
    peers.write_csv(rows, out / f"{stem}.csv", settings)
    md = peers.markdown(rows)
    (out / f"{stem}.md").write_text(md)
    print(md)
    log(f"wrote {out / (stem + '.csv')} and {out / (stem + '.md')}")
    if a.record and not a.quick:
        log(f"wrote {peers.write_csv(rows, peers.record_path(a.record), settings)}")
    return 0


def main(argv=None) -> int:
    global PEER_VENV, PEER_PY
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", default="1,2",
                    help="comma-separated thread counts (OMP_NUM_THREADS / numba) (default 1,2)")
    ap.add_argument("--steps", type=int, default=20, help="timed steps per 3D case (default 20)")
    ap.add_argument("--steps-2d", type=int, default=5500,
                    help="timed steps per 2D case (default 5500: the collapse's first 0.5 s at "
                         "our BT07 step, so our Verlet lists are rebuilt as often as in a run)")
    ap.add_argument("--warmup", type=int, default=3, help="untimed steps first (default 3)")
    ap.add_argument("--eta", type=float, default=0.01,
                    help="density-error tolerance, fraction (default 0.01 = 1 %%)")
    ap.add_argument("--dt-3d", type=float, default=1e-3,
                    help="fixed time step of the iterative 3D solvers [s] (default 1e-3)")
    ap.add_argument("--alpha", type=float, default=0.1,
                    help="artificial viscosity of both 2D WCSPH codes (default 0.1: without it "
                         "PySPH's run breaks down within 2000 steps, measured)")
    ap.add_argument("--cases", default="2d,3d",
                    help="which cases, comma-separated: 2d, 3d (per-step tables) or the "
                         "verification cases drop (elliptical drop) and tg (Taylor-Green "
                         "vortex) against PySPH's own examples (default 2d,3d)")
    ap.add_argument("--quick", action="store_true",
                    help="smoke test: tiny scenes (2D 12 x 24, 3D 8^3), 3 steps, 1 warm-up")
    ap.add_argument("--install-only", action="store_true",
                    help="create the peer environment and install the peers of --cases, then "
                         "stop (lpsph bench --to-solution uses pysplishsplash from it)")
    ap.add_argument("--no-install", action="store_true",
                    help="do not create or install the peer environment; use what is there")
    ap.add_argument("--peer-venv", default=str(PEER_VENV),
                    help="the peers' virtual environment, created if missing "
                         "(default benchmarks/peers/.venv or $LPSPH_PEER_VENV)")
    ap.add_argument("--out", default=str(ROOT / "results" / "bench"),
                    help="output folder for peers.csv and peers.md (default results/bench)")
    ap.add_argument("--render", default="", metavar="RECORD",
                    help="print the markdown table of a record written by --record (.jsonl; "
                         "a verification record: .csv), run nothing")
    ap.add_argument("--record", default="",
                    help="also write the rows as JSON lines to DIR/peers-DATE-COMMIT.jsonl "
                    "(make bench-peers: benchmarks/records; default: none)")
    ap.add_argument("--timeout", type=float, default=900.0,
                    help="per-case process time limit [s] (default 900)")
    a = ap.parse_args(argv)
    if a.render.endswith(".csv"):
        try:
            print(render_verification(a.render))
        except (OSError, ValueError, KeyError) as e:
            print(f"Error: {a.render} is not a verification record ({type(e).__name__})")
            return 2
        return 0
    if a.render:
        try:
            recs = [json.loads(ln) for ln in open(a.render) if ln.strip()]
            print(markdown(recs[1:], recs[0]["meta"]))
        except (OSError, ValueError, KeyError, IndexError) as e:
            print(f"Error: {a.render} is not a peers record ({type(e).__name__})")
            return 2
        return 0

    try:
        threads = [int(t) for t in a.threads.split(",") if t.strip()]
    except ValueError:
        print(f"Error: --threads must be comma-separated integers, got {a.threads!r}")
        return 2
    if not threads or min(threads) < 1 or a.steps < 1 or a.steps_2d < 1 or a.warmup < 1:
        print("Error: --threads, --steps, --steps-2d and --warmup must be positive")
        return 2
    cases = {c.strip() for c in a.cases.split(",") if c.strip()}
    if not cases or cases - {"2d", "3d", *VERIFY}:
        print(f"Error: --cases must list 2d, 3d, drop or tg, got {a.cases!r}")
        return 2
    if a.quick:
        a.steps, a.steps_2d, a.warmup = 3, 3, 1
    PEER_VENV = Path(a.peer_venv).resolve()
    PEER_PY = PEER_VENV / "bin" / "python"
    n2d = 12 if a.quick else 48
    n3d = 8 if a.quick else 48

    status = {}
    for peer, needed in (("pysph", {"2d", *VERIFY}), ("pysplishsplash", {"3d"})):
        if needed & cases:
            why = ensure_peer(peer, not a.no_install)
            status[peer] = None if why is None else f"not installed: {why}"
            log(f"{peer}: {'ready' if why is None else status[peer]}")
    if a.install_only:
        return 1 if any(status.values()) else 0

    verify = [k for k in VERIFY if k in cases]
    if verify:
        run_verify(a, threads, verify, status)
        if not cases & {"2d", "3d"}:
            return 0
    rows: list[dict] = []
    t_all = time.perf_counter()
    for th in threads:
        if "2d" in cases:
            rows += run_2d(a, th, n2d, status)
        if "3d" in cases:
            rows += run_3d(a, th, n3d, status)
    elapsed = time.perf_counter() - t_all

    meta = {"machine": f"{os.cpu_count()} CPUs, {os.uname().nodename}", "steps": a.steps,
            "steps_2d": a.steps_2d, "warmup": a.warmup, "eta": a.eta,
            "when": time.strftime("%Y-%m-%d %H:%M") + f", {elapsed:.0f} s in all"
            + (" (--quick: tiny scenes, not a benchmark)" if a.quick else "")}
    md = markdown(rows, meta)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = "peers-quick" if a.quick else "peers"
    with open(out / f"{stem}.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)
    (out / f"{stem}.md").write_text(md)
    print(md)
    log(f"wrote {out / (stem + '.csv')} and {out / (stem + '.md')}")
    if a.record and not a.quick:
        rec = Path(a.record)
        rec.mkdir(parents=True, exist_ok=True)
        path = rec / f"peers-{time.strftime('%Y-%m-%d')}-{git_commit()}.jsonl"
        with open(path, "w") as fh:
            fh.write(json.dumps({"meta": meta, "threads": threads, "cases": sorted(cases)}) + "\n")
            for r in rows:
                fh.write(json.dumps(r) + "\n")
        log(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
