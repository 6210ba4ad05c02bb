"""`lpsph bench --to-solution`: one scene run to its end time by lpsph and by SPlisHSPlasH, each
at its own adaptive step and tolerance, on the same particle set-up, wall time and result
compared at equal measured accuracy (docs/time-to-solution.md).

Every run is a process of its own (OMP_NUM_THREADS and NUMBA_NUM_THREADS set to its thread
count): ours ``python -m lpsph.studies.solution JOB.json`` (``run_ours``), SPlisHSPlasH's
``benchmarks/peers/worker_splash_solution.py`` in the peers' environment (``run_splash``).

The density error of both codes is measured the same way (``DensityProbe``): the fluid
positions at the first step at or past each multiple of ``sample_dt`` of simulated time,
their summation density with our kernel (cubic spline, h of the scene) against our scene's
wall particles and masses, e_i = max(rho_i / rho0 - 1, 0) per fluid particle, its mean and
max per sample. Reported: the time mean of the per-sample mean (``error_mean``), the time
mean of the per-sample max (``error_max_mean``) and the largest max (``error_max``); each
code's own estimate beside them (``own_*``).

The record, its table and the summary: ``lpsph.studies.solution_record``.

Wall time (``wall_s``): the steps only, the density sampling, start-up, numba's compiling and
SPlisHSPlasH's scene initialisation (wall sampling, first neighbour search) left out.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from lpsph import LpsphError
from lpsph.inputs import registry
from lpsph.studies.solution_record import (  # noqa: F401 - the record side, re-exported
    COLUMNS,
    SUMMARY_COLUMNS,
    lpsph_version,
    markdown,
    matched_on,
    newest_rows,
    read_csv,
    read_settings,
    record_path,
    summary,
    summary_markdown,
    write_csv,
)

# the cases: scene, scene parameters and end time [s] of the full-size and the quick runs
CASES = {
    "dam_break_3d": {"scene": "dam_break_3d", "params": {"particles_across": 48},
                     "t_end": 1.0},
    "dam_break_2d": {"scene": "dam_break_2d", "params": {}, "t_end": 4.0},
}
QUICK = {"scene": "dam_break_3d", "params": {"particles_across": 8}, "t_end": 0.05}
SAMPLES = 50  # density samples per run by default: sample_dt = t_end / SAMPLES
# SPlisHSPlasH's simulationMethod numbers (its Simulation.h) of the methods with a density
# tolerance (maxError); their WCSPH has none and its CFL rule ignores the sound speed
SPLASH_METHODS = {"PCISPH": 1, "PBF": 2, "IISPH": 3, "DFSPH": 4}
SPLASH_MAX_ERROR_PERCENT = 0.1  # their default maxError [%] (a mean density error)
PEERS = Path(__file__).resolve().parents[2] / "benchmarks" / "peers"  # in a source checkout
class DensityProbe:
    """The density error of given fluid positions, measured with our kernel against a scene's
    wall particles (the same for every code's positions):

        rho_i = sum_f m W_if + sum_b Psi_b W_ib   [kg/m^3]   (``sph.density_summation``)
        e_i = max(rho_i / rho0 - 1, 0)            [1]        (``sph.density_error``)

    m = rho0 dx^d the fluid mass [kg] (2D: kg/m), Psi_b the scene's wall masses, W the cubic
    spline of the scene's h [m]. ``measure(x)`` returns (mean, max) of e over the particles
    of x, (n, dim) or (n, 3) [m]."""

    def __init__(self, scene, fluid):
        from lpsph.core.state import State

        self.fluid = fluid
        self.state = State(scene, fluid)  # its walls: sorted, binned and massed once

    def measure(self, x) -> tuple[float, float]:
        from lpsph.core import sph
        from lpsph.core.state import pad3

        st = self.state
        x = np.ascontiguousarray(pad3(np.asarray(x, dtype=np.float64)))
        n = x.shape[0]
        if n == 0:
            return 0.0, 0.0
        if n != st.n:  # other arrays' sizes: fresh lists (the lists' rows follow n)
            st.nf = st.nb = None
        st.x = x.copy()
        st.v = np.zeros((n, 3))
        st.ids = np.arange(n, dtype=np.int64)
        st.rho = np.empty(n)
        st.p = np.zeros(n)
        st.invalidate_lists()
        st.update_neighbors()
        rho = np.empty(n)
        sph.density_summation(st.x, st.nf, st.walls(), self.fluid.consts, rho)
        err = np.empty(n)
        sph.density_error(rho, self.fluid.rho0, err)
        mean, mx = sph.error_norms(err)
        return float(mean), float(mx)


def error_summary(samples: list[tuple[float, float]]) -> dict:
    """Time means over the samples (taken on a uniform grid of simulated time) of the per-
    sample mean and max error, and the largest max [1]."""
    if not samples:
        return {"error_mean": None, "error_max_mean": None, "error_max": None}
    a = np.array(samples, dtype=float)
    return {"error_mean": float(a[:, 0].mean()), "error_max_mean": float(a[:, 1].mean()),
            "error_max": float(a[:, 1].max())}


def sample_due(t: float, next_t: float, t_end: float) -> bool:
    """Whether the step that ended at t [s] is sampled: the first step at or past each multiple
    of sample_dt (next_t the next multiple) and the last step."""
    return t >= next_t * (1 - 1e-9) or t >= t_end * (1 - 1e-9)


def case_setup(case: str, quick: bool, resolution: str | None = None) -> dict:
    """The case's scene, scene parameters and end time (``--quick``: 8^3 particles, 0.05 s)."""
    if quick:
        return dict(QUICK, params=dict(QUICK["params"]))
    if case not in CASES:
        raise LpsphError(f"unknown case {case!r}: one of {', '.join(CASES)}")
    c = dict(CASES[case], params=dict(CASES[case]["params"]))
    if resolution is not None:
        c["resolution"] = resolution
    return c


def scene_overrides(c: dict, overrides: dict | None) -> dict:
    """The run overrides less the scene's own parameters, which go into the case's scene
    parameters ``c["params"]`` (typed), so that SPlisHSPlasH's scene is built from them too.
    Returns the run overrides left."""
    from lpsph.inputs.scenes import SCENES

    over = dict(overrides or {})
    names = set(SCENES[c["scene"]].params)
    scene_keys = [k for k in over if k in names]
    if scene_keys:
        from lpsph.inputs.config import resolve

        cfg = resolve(c["scene"], {**c["params"], **{k: over[k] for k in scene_keys}},
                      where="bench --to-solution")
        for k in scene_keys:
            c["params"][k] = cfg.scene_params[k]
            del over[k]
    return over


def splash_geometry(scene) -> dict:
    """Fluid lattice and tank of our dam_break_3d for SPlisHSPlasH's scene file (their walls
    are particles on the tank faces: the faces go on our first wall layer, dx/2 outside ours,
    so the fluid-wall particle distance is dx as ours)."""
    d = scene.dx
    c = int(round(scene.n_fluid ** (1 / 3)))
    lo = scene.x_fluid.min(axis=0) - 0.5 * d
    a = scene.attrs
    e = 0.5 * d
    return {"c": c, "d": d, "lo": lo.tolist(),
            "tank_lo": [a["wall_x"] - e, -e, -0.5 * a["tank_width"] - e],
            "tank_hi": [-a["wall_x"] + e, a["tank_height"], 0.5 * a["tank_width"] + e],
            "n_fluid": scene.n_fluid, "n_boundary": scene.n_boundary}


def _overrides(job: dict) -> dict:
    over = {**job["params"], **job.get("overrides", {}), "solver": job["solver"],
            "t_end": job["t_end"]}
    if job.get("resolution") is not None:
        over["resolution"] = job["resolution"]
    if job.get("eta") is not None:
        over["eta"] = job["eta"]
    return over


def run_ours(job: dict) -> dict:
    """One run of ours to t_end at its adaptive step (in this process; ``python -m
    lpsph.studies.solution`` runs it in a fresh one): the run's own step loop (``StepLoop``),
    the kernels compiled first (``warm_kernels``), the fluid positions sampled for the shared
    density measurement outside the timed steps."""
    from lpsph._jit import set_threads
    from lpsph.inputs.config import resolve
    from lpsph.run.loop import CompileTimer, StepLoop, setup
    from lpsph.run.warmup import warm_kernels
    from lpsph.solvers.base import DT_LIMIT_NAMES

    threads = set_threads(job["threads"])
    cfg = resolve(job["scene"], _overrides(job), where="bench --to-solution")
    warm_kernels(cfg)
    t0 = time.perf_counter()
    run = setup(cfg)
    loop = StepLoop(run, t_end=float(job["t_end"]))
    probe = DensityProbe(run.scene, run.fluid)
    probe.measure(run.state.x)  # compiles (or loads) the probe's kernels before the timing
    init_s = time.perf_counter() - t0
    sample_dt = float(job["sample_dt"])
    samples: list[tuple[float, float]] = []
    next_t, wall, status, reason = 0.0, 0.0, "complete", ""
    compile_timer = CompileTimer()
    compile_timer.start()
    while not loop.done:
        t1 = time.perf_counter()
        why = loop.advance()
        wall += time.perf_counter() - t1
        if why is not None:
            status, reason = "diverged", why
            break
        t = run.state.t
        if sample_due(t, next_t, loop.t_end):
            samples.append(probe.measure(run.state.x))
            while next_t <= t * (1 + 1e-9):
                next_t += sample_dt
    compile_timer.stop()
    s = loop.series
    codes = np.array(s["dt_limited"], dtype=int)
    limits = {DT_LIMIT_NAMES[k]: int((codes == k).sum()) for k in np.unique(codes)}
    own_mean = [v for v in s["density_error_mean"] if math.isfinite(v)]
    own_max = [v for v in s["density_error_max"] if math.isfinite(v)]
    return {
        "status": status, "reason": reason, "threads": threads, "eta": cfg.get("eta"),
        "n_fluid": run.scene.n_fluid, "n_boundary": run.scene.n_boundary,
        "dt_max": cfg.get("dt") if cfg.get("dt") is not None else run.solver.default_dt(),
        "t_final": run.state.t, "steps": len(s["dt"]),
        "wall_seconds": max(wall - compile_timer.seconds, 0.0),
        "compile_seconds_in_run": compile_timer.seconds, "init_seconds": init_s,
        "dt_mean": float(np.mean(s["dt"])) if s["dt"] else None,
        "dt_min": float(np.min(s["dt"])) if s["dt"] else None, "dt_limits": limits,
        "iterations_mean": float(np.mean(s["iterations"])) if s["iterations"] else None,
        "iterations_divergence_mean": (float(np.mean(s["iterations_divergence"]))
                                       if s["iterations_divergence"] else None),
        "samples": len(samples), **error_summary(samples),
        "own_error_mean": float(np.mean(own_mean)) if own_mean else None,
        "own_error_max_mean": float(np.mean(own_max)) if own_max else None,
        "version": lpsph_version(),
    }


def thread_env(threads: int, base: dict | None = None) -> dict:
    t = str(threads)
    return dict(os.environ if base is None else base, OMP_NUM_THREADS=t, NUMBA_NUM_THREADS=t,
                MKL_NUM_THREADS=t, OPENBLAS_NUM_THREADS=t)


def _result(proc: subprocess.CompletedProcess, prefix: str = "RESULT ") -> dict:
    for ln in proc.stdout.splitlines():
        if ln.startswith(prefix):
            return json.loads(ln[len(prefix):])
    lines = [ln.strip() for ln in (proc.stderr + proc.stdout).splitlines() if ln.strip()]
    errs = [ln for ln in lines if "error" in ln.lower()]
    return {"status": "failed", "reason": ((errs or lines or ["no output"])[-1])[:300]}


def run_ours_isolated(job: dict, timeout: float | None = None) -> dict:
    """``run_ours`` in a fresh process with the job's thread count."""
    with tempfile.TemporaryDirectory(prefix="lpsph-tts-") as tmp:
        jf = Path(tmp) / "job.json"
        jf.write_text(json.dumps(job))
        try:
            p = subprocess.run([sys.executable, "-m", "lpsph.studies.solution", str(jf)],
                               capture_output=True, text=True, timeout=timeout,
                               env=thread_env(job["threads"]))
        except subprocess.TimeoutExpired:
            return {"status": "failed", "reason": f"timed out after {timeout:g} s"}
    return _result(p)


def peer_python(venv: str | None = None) -> Path:
    """The peers' interpreter: VENV, $LPSPH_PEER_VENV or benchmarks/peers/.venv."""
    v = venv or os.environ.get("LPSPH_PEER_VENV") or str(PEERS / ".venv")
    return Path(v) / "bin" / "python"


def peer_env() -> dict:
    """The peer's environment with the system libGLdispatch preloaded: the pysplishsplash 2.19
    wheel bundles its own but links the system libGL, and its import segfaults without it
    (benchmarks/peers/run_peers.py, peer_env)."""
    env = dict(os.environ)
    for lib in ("/lib/x86_64-linux-gnu/libGLdispatch.so.0",
                "/usr/lib/x86_64-linux-gnu/libGLdispatch.so.0", "/usr/lib64/libGLdispatch.so.0"):
        if os.path.exists(lib):
            env["LD_PRELOAD"] = (lib + " " + env.get("LD_PRELOAD", "")).strip()
            break
    return env


def splash_ready(python: Path) -> str | None:
    """None when pysplishsplash imports in the peers' interpreter, else why not."""
    if not (PEERS / "worker_splash_solution.py").is_file():
        return "benchmarks/peers not found (a source checkout is needed)"
    if not python.exists():
        return (f"no peer environment at {python.parents[1]} (create it: python "
                "benchmarks/peers/run_peers.py --cases 3d --install-only)")
    p = subprocess.run([str(python), "-c", "import pysplishsplash"], capture_output=True,
                       text=True, env=peer_env())
    if p.returncode:
        return f"import pysplishsplash failed (exit {p.returncode})"
    return None


def run_splash(job: dict, python: Path, timeout: float | None = None) -> dict:
    """One SPlisHSPlasH run to t_end (worker_splash_solution.py), then its sampled fluid
    positions measured with ``DensityProbe`` against our scene's walls."""
    from lpsph.core.state import make_fluid
    from lpsph.inputs.config import resolve
    from lpsph.inputs.scenes import build_scene

    scene = build_scene(job["scene"], job.get("resolution") or "1", **job["params"])
    if scene.dim != 3:
        # their support is 4 r for particles 2 r apart (twice the spacing); our 2D dam break
        # has h = 1.2 dx (support 2.4 dx): no set-up has both the same particles and support
        return {"status": "not run", "reason": "3D only (their support is twice their particle "
                "spacing, our 2D dam break's 2.4 spacings)"}
    cfg = resolve(job["scene"], {**job["params"], "solver": job["solver"]},
                  where="bench --to-solution")
    wjob = {"t_end": job["t_end"], "sample_dt": job["sample_dt"], "method": job["method"],
            "max_error_percent": job["max_error_percent"], "rho0": cfg.get("rho0"),
            "gravity": cfg.get("gravity"), "geometry": splash_geometry(scene),
            **{k: job.get(k) for k in ("cfl_factor", "cfl_max_dt", "cfl_min_dt",
                                       "min_iterations", "max_iterations")}}
    with tempfile.TemporaryDirectory(prefix="lpsph-tts-peer-") as tmp:
        wjob["tmpdir"] = tmp
        jf = Path(tmp) / "job.json"
        jf.write_text(json.dumps(wjob))
        try:
            p = subprocess.run([str(python), str(PEERS / "worker_splash_solution.py"), str(jf)],
                               capture_output=True, text=True, timeout=timeout, cwd=tmp,
                               env=thread_env(job["threads"], peer_env()))
        except subprocess.TimeoutExpired:
            return {"status": "failed", "reason": f"timed out after {timeout:g} s"}
        out = _result(p)
        if "status" in out:
            return out
        data = np.load(Path(tmp) / "samples.npz")
        xs = ([data["x"][i] for i in range(data["x"].shape[0])] if "x" in data.files
              else [data[f"x{i}"] for i in range(len(data["t"]))])
        x0 = data["x0"]
    out["status"], out["reason"] = "complete", ""
    if x0.shape[0] != scene.n_fluid or not np.allclose(np.sort(x0, axis=0),
                                                       np.sort(scene.x_fluid, axis=0), atol=1e-5):
        out["reason"] = "their initial fluid particles differ from ours"
    if out["t_final"] < job["t_end"] * (1 - 1e-6):
        out["status"], out["reason"] = "incomplete", f"stopped at t = {out['t_final']:.6g} s"
    probe = DensityProbe(scene, make_fluid(scene, cfg.get("rho0"), cfg.get("gravity")))
    out.update(error_summary([probe.measure(x) for x in xs]))
    out["samples"] = len(xs)
    return out


def match_parameter(measure, target: float, x0: float, key: str = "eta", runs: int = 4,
                    rtol: float = 0.05, first: dict | None = None):
    """The value of our parameter ``key`` (eta, or dt: our largest step) whose measured mean
    error is ``target``: a secant on log(error) against log(value) from x0, the first step
    assuming error proportional to the value, each step at most a factor 10. ``measure(x)``
    runs ours and returns its result (``key`` and ``error_mean`` in it); at most ``runs``
    runs, stopping when one is within rtol of the target, or when two runs gave the same
    error (the parameter does not move it there). ``first``: the result at x0 when it is
    already measured (counted among the runs, not returned again). Returns (the result
    nearest the target, every result measured here)."""
    tries = []
    x = x0
    for i in range(max(runs, 1)):
        r = first if (i == 0 and first is not None) else measure(x)
        e = r.get("error_mean")
        tries.append(r)
        if r.get("status") != "complete" or not e or e <= 0:
            break
        if abs(e / target - 1) <= rtol:
            break
        if len(tries) >= 2 and tries[-2].get("error_mean") == e:
            break  # the value does not move the error here (e.g. every step at its minimum)
        ok = [(math.log(t[key]), math.log(t["error_mean"])) for t in tries
              if t.get("status") == "complete" and t.get("error_mean")]
        slope = 1.0
        if len(ok) >= 2:
            (a0, b0), (a1, b1) = ok[-2], ok[-1]
            if a1 != a0 and (b1 - b0) / (a1 - a0) > 0.1:
                slope = (b1 - b0) / (a1 - a0)
        step = max(min((math.log(target) - ok[-1][1]) / slope, math.log(10)), -math.log(10))
        x = math.exp(ok[-1][0] + step)
    done = [t for t in tries if t.get("status") == "complete" and t.get("error_mean")]
    best = min(done, key=lambda t: abs(math.log(t["error_mean"] / target))) if done else tries[-1]
    return best, [t for t in tries if t is not first]


def _pct(v):
    return "" if v is None else 100.0 * v


def to_row(case: str, solver: str, threads: int, code: str, role: str, r: dict,
           t_end: float, max_error_pct=None) -> dict:
    limits = r.get("dt_limits") or {}
    return {
        "case": case, "solver": solver, "threads": threads, "code": code, "role": role,
        "status": r.get("status", ""), "reason": r.get("reason", ""),
        "eta": r.get("eta", ""), "max_error_pct": "" if max_error_pct is None else max_error_pct,
        "dt_max_s": r.get("dt_max", (r.get("read_back") or {}).get("cfl_max_timestepsize", "")),
        "t_end_s": t_end, "t_final_s": r.get("t_final", ""), "wall_s": r.get("wall_seconds", ""),
        "steps": r.get("steps", ""),
        "dt_mean_s": r.get("dt_mean", ""), "dt_min_s": r.get("dt_min", ""),
        "dt_limits": ";".join(f"{k}:{v}" for k, v in sorted(limits.items())),
        "iterations_mean": r.get("iterations_mean", ""),
        "iterations_divergence_mean": r.get("iterations_divergence_mean", ""),
        "error_mean_pct": _pct(r.get("error_mean")),
        "error_max_mean_pct": _pct(r.get("error_max_mean")),
        "error_max_pct": _pct(r.get("error_max")),
        "own_error_mean_pct": _pct(r.get("own_error_mean")),
        "own_error_max_mean_pct": _pct(r.get("own_error_max_mean")),
        "samples": r.get("samples", ""), "n_fluid": r.get("n_fluid", ""),
        "n_boundary": r.get("n_boundary", ""), "init_s": r.get("init_seconds", ""),
        "version": r.get("version", ""),
    }


def time_to_solution(case: str = "dam_break_3d", solvers=("dfsph",), threads=(1, 2),
                     t_end: float | None = None, eta: float | None = None, quick: bool = False,
                     resolution: str | None = None, overrides: dict | None = None,
                     samples: int = SAMPLES, max_error_percent: float = SPLASH_MAX_ERROR_PERCENT,
                     cfl_factor: float | None = None, cfl_max_dt: float | None = None,
                     match_error: bool = False, match_param: str = "eta", match_runs: int = 5,
                     peer_venv: str | None = None,
                     timeout: float | None = None, log=None) -> tuple[list[dict], dict]:
    """Every (solver, thread count): SPlisHSPlasH's counterpart first (the solver registry's
    ``peers["splishsplash"]``), then ours. ``match_error``: at the first thread count, ours is
    rerun with ``match_param`` (eta, then dt where eta does not move the error; or dt alone)
    from ``match_parameter`` until its measured mean error is SPlisHSPlasH's (``_match``; the
    error does not depend on the thread count: results are bit-identical across threads); the
    other thread counts then run at the values found. Returns (rows, settings)."""
    if match_param not in ("eta", "dt"):
        raise LpsphError(f"match_param must be eta or dt, got {match_param!r}")
    c = case_setup(case, quick, resolution)
    overrides = scene_overrides(c, overrides)
    t_end = float(c["t_end"] if t_end is None else t_end)
    label = c["scene"] + ("" if c["params"] == CASES.get(c["scene"], {}).get("params")
                          else "(" + ",".join(f"{k}={v}" for k, v in c["params"].items()) + ")")
    py = peer_python(peer_venv)
    ctx = {"base": {"scene": c["scene"], "params": c["params"], "resolution": c.get("resolution"),
                    "t_end": t_end, "sample_dt": t_end / max(samples, 1),
                    "overrides": dict(overrides or {})},
           "label": label, "eta": eta, "python": py, "why": splash_ready(py),
           "peer": {"max_error_percent": max_error_percent, "cfl_factor": cfl_factor,
                    "cfl_max_dt": cfl_max_dt},
           "match": match_param if match_error else None, "match_runs": match_runs,
           "timeout": timeout, "log": log or (lambda m: print(m, file=sys.stderr, flush=True))}
    settings = {"case": label, "t_end_s": t_end, "sample_dt_s": ctx["base"]["sample_dt"],
                "splishsplash": {"cflMethod": 1, "maxError_pct": max_error_percent,
                                 "cflFactor": cfl_factor or "default",
                                 "cflMaxTimeStepSize": cfl_max_dt or "default",
                                 "boundaryHandlingMethod": "0 (Akinci 2012 particles)"},
                "lpsph": {"eta": eta if eta is not None else "default",
                          "overrides": ctx["base"]["overrides"],
                          "match_error": match_param if match_error else "no"},
                "splishsplash_status": ctx["why"] or "ready"}
    rows = []
    for solver in solvers:
        rows += _solver_rows(ctx, solver, threads, settings)
    return rows, settings


def _splash(ctx: dict, solver: str, th: int) -> dict:
    peer = registry.record(solver).peers.get("splishsplash")
    if peer not in SPLASH_METHODS:
        return {"status": "not run",
                "reason": f"no SPlisHSPlasH counterpart with a density tolerance ({peer or 'none'})"}
    if ctx["why"]:
        return {"status": "not installed", "reason": ctx["why"]}
    ctx["log"](f"[{th} thread(s)] {ctx['label']}: SPlisHSPlasH {peer} to t = "
               f"{ctx['base']['t_end']:g} s")
    job = dict(ctx["base"], solver=solver, threads=th, method=SPLASH_METHODS[peer], **ctx["peer"])
    return run_splash(job, ctx["python"], ctx["timeout"])


def _ours(ctx: dict, solver: str, th: int, eta, dt) -> dict:
    """Our run at eta [1] and largest step dt [s] (None: the defaults, or --eta / --set dt)."""
    ctx["log"](f"[{th} thread(s)] {ctx['label']}: lpsph {solver}, eta "
               f"{eta if eta is not None else 'default'}, dt {dt if dt is not None else 'default'}"
               f", to t = {ctx['base']['t_end']:g} s")
    job = dict(ctx["base"], solver=solver, threads=th, eta=eta)
    if dt is not None:
        job["overrides"] = dict(job["overrides"], dt=dt)
    return run_ours_isolated(job, ctx["timeout"])


def _stuck(tries: list[dict]) -> bool:
    """Whether the last two runs gave the same error (the parameter does not move it)."""
    return len(tries) >= 2 and tries[-1].get("error_mean") == tries[-2].get("error_mean")


def _match(ctx: dict, solver: str, th: int, target: float):
    """``match_parameter`` on eta (then, where eta does not move the error, as where every
    step is at its minimum iterations, on dt at the eta found) or on dt alone (``--match-on
    dt``). Returns (the result nearest the target, every result, eta, dt)."""
    scene, runs = ctx["base"]["scene"], ctx["match_runs"]
    eta, dt = ctx["eta"], ctx["base"]["overrides"].get("dt")
    tries: list[dict] = []
    if ctx["match"] == "eta":
        start = eta if eta is not None else default_value(scene, solver, "eta")
        best, tries = match_parameter(lambda v: _ours(ctx, solver, th, v, dt), target,
                                      float(start), "eta", runs)
        eta = best.get("eta", eta)
        if not (_stuck(tries) and best.get("error_mean")):
            return best, tries, eta, dt
        if abs(math.log(best["error_mean"] / target)) <= math.log(1.05):
            return best, tries, eta, dt
    seed = best if tries else None  # the eta search's nearest run: already at (eta, dt)
    start = seed["dt_max"] if seed else (dt if dt is not None else
                                         default_value(scene, solver, "dt"))
    left = max(runs - len(tries), 1) + (1 if seed else 0)  # --match-runs in all, the seed one
    best_dt, more = match_parameter(lambda v: _ours(ctx, solver, th, eta, v), target,
                                    float(start), "dt_max", left, first=seed)
    tries += more
    done = [t for t in tries if t.get("status") == "complete" and t.get("error_mean")]
    best = min(done, key=lambda t: abs(math.log(t["error_mean"] / target))) if done else best_dt
    return best, tries, best.get("eta", eta), best.get("dt_max", dt)


def _solver_rows(ctx: dict, solver: str, threads, settings: dict) -> list[dict]:
    """SPlisHSPlasH's and our rows of one solver at every thread count (module docstring)."""
    label, t_end = ctx["label"], ctx["base"]["t_end"]
    eta, dt = ctx["eta"], ctx["base"]["overrides"].get("dt")
    rows = []
    for k, th in enumerate(threads):
        p = _splash(ctx, solver, th)
        if p.get("read_back"):
            settings["splishsplash"]["read_back"] = p["read_back"]
        rows.append(to_row(label, solver, th, "splishsplash", "run", p, t_end,
                           ctx["peer"]["max_error_percent"]))
        target = p.get("error_mean") if p.get("status") == "complete" else None
        if ctx["match"] is None or not target:
            rows.append(to_row(label, solver, th, "lpsph", "run",
                               _ours(ctx, solver, th, eta, dt), t_end))
            continue
        if k > 0:
            rows.append(to_row(label, solver, th, "lpsph", "matched",
                               _ours(ctx, solver, th, eta, dt), t_end))
            continue
        best, tries, eta, dt = _match(ctx, solver, th, target)
        rows += [to_row(label, solver, th, "lpsph", "match_try", t, t_end)
                 for t in tries if t is not best]
        if best.get("error_mean"):
            best = dict(best, reason=f"matched: measured mean error "
                        f"{100 * best['error_mean']:.3g} % against SPlisHSPlasH's "
                        f"{100 * target:.3g} % after {len(tries)} run(s)")
        rows.append(to_row(label, solver, th, "lpsph", "matched", best, t_end))
    return rows


def default_value(scene: str, solver: str, param: str) -> float:
    """Our default eta [1], or dt (the largest step [s]: the solver record's default_dt)."""
    from lpsph.inputs.config import resolve

    if param == "dt":
        return registry.record(solver).default_dt or 1e-3
    return float(resolve(scene, {"solver": solver}, where="bench --to-solution").get("eta"))


def _worker(path: str) -> int:
    job = json.loads(Path(path).read_text())
    try:
        out = run_ours(job)
    except LpsphError as e:
        out = {"status": "failed", "reason": str(e)}
    print("RESULT " + json.dumps(out), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(_worker(sys.argv[1]))
