"""`lpsph bench`: per-step cost, phases and memory of one solver on one scene.

Every measured configuration (scene, solver, threads, resolution) runs in its own Python
process, so its peak memory and its numba start-up are its own:

1. a warm-up run of the same solver and options on a tiny scene of the same dimension
   (``lpsph.run.warmup.warm_kernels``, as every run of a sweep) loads or compiles every
   kernel: its first step's wall time is ``compile_seconds`` (seconds; a cold numba cache
   compiles, a warm one loads the cached machine code);
2. the resident set size after that is the baseline for ``bytes_per_particle``;
3. the scene is built as ``lpsph run`` builds it (``lpsph.run.loop.setup``) and steps
   with the run's own step loop (``StepLoop.advance``: time-step choice, the solver's step,
   the recorded series, lost-particle and divergence checks). ``warmup`` steps run untimed,
   then ``steps`` steps are timed with the solvers' phase timer (phases: neighbors, density,
   nonpressure, divergence (DFSPH's divergence-free solve), pressure, redistance, integrate,
   monitor) plus ``output`` (writing the run's NetCDF to a temporary file at the end) and
   ``other`` (the rest of the step loop).

Reported per configuration (JSON keys; units in the names or below):

* ``us_per_particle_step``: wall time per step / (fluid + boundary particles) [us]
  (the peers' convention); ``us_per_fluid_particle_step``: per fluid particle [us];
* ``us_per_particle_iteration``: the ``pressure`` phase per pressure iteration per fluid
  particle [us] (explicit solvers count their single pressure pass as one iteration);
* ``iterations_mean``: pressure iterations per step (0 for WCSPH and LPSPH's explicit form;
  DFSPH: its constant-density solve); ``iterations_divergence_mean``: DFSPH's divergence-free
  solve per step (0 for the others);
* ``phase_seconds``: seconds per phase over the timed steps (they sum to ``wall_seconds``);
* ``peak_rss_mb``: the process's peak resident set [MiB]; ``bytes_per_particle``: (the
  larger of the process peak and the resident set sampled after every timed step, minus the
  baseline) / (fluid + boundary particles) [B] (0 for scenes too small to show above the
  warm-up's own peak); ``state_bytes_per_particle``: the arrays
  the state and solver hold / (fluid + boundary) [B];
* ``pair_terms``: per phase, the pair terms the passes over the neighbour lists evaluated in
  the timed steps (each pass adds its lists' fluid and/or wall pairs, self pairs included:
  ``Solver.count_pass``; LPSPH's local Poisson integral and the redistancing are not list
  passes and are not counted); ``pair_terms_per_step``; ``ns_per_pair_term``: per phase, its
  seconds over its pair terms [ns] (the phase's elementwise work included), the figure to set
  beside the floors of ``benchmarks/floor_probe.py``; ``ns_per_pair_term_pressure`` that of
  the pressure phase (the iterations, DFSPH's density solve);
* ``passes``: the optional passes that ran (viscosity, redistance, far_field, ...);
* ``neighbor_skin`` [1] and ``neighbor_rebuilds``: the Verlet skin and how many of the timed
  steps rebuilt the neighbour lists (a run from rest rebuilds rarely: the per-step time of a
  whole run, ``lpsph run``'s ``wall_time`` series, is the fairer figure for WCSPH).

Numbers are wall times on a shared machine: compare ratios measured in one run.
"""

from __future__ import annotations

import csv
import json
import math
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from lpsph import LpsphError
from lpsph.inputs import registry
from lpsph.run.provenance import source_commit

PHASES = ("neighbors", "density", "nonpressure", "divergence", "pressure", "redistance",
          "integrate", "monitor", "output", "other")
FIELDS = ("scene", "solver", "lmax", "resolution", "threads", "n_fluid", "n_boundary", "steps",
          "dt", "us_per_particle_step", "us_per_fluid_particle_step", "us_per_particle_iteration",
          "ms_per_step", "iterations_mean", "iterations_divergence_mean", "density_error_mean",
          "density_error_max",
          "compile_seconds", "setup_seconds", "wall_seconds", "peak_rss_mb", "bytes_per_particle",
          "state_bytes_per_particle", "pair_terms_per_step", "ns_per_pair_term_pressure", "passes",
          "neighbor_skin", "neighbor_rebuilds", "status", "reason")


def _rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def _peak_rss_bytes() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: KiB


def _array_bytes(obj) -> int:
    total = 0
    for v in vars(obj).values():
        if isinstance(v, np.ndarray):
            total += v.nbytes
    return total


def _setup(scene_name: str, over: dict):
    """The run as ``simulate`` sets it up, and its step loop (no end time: bench counts steps)."""
    from lpsph.inputs.config import resolve
    from lpsph.run.loop import StepLoop, setup

    run = setup(resolve(scene_name, over, where="bench"))
    return run, StepLoop(run, t_end=math.inf)


def measure(scene: str, solver: str, threads: int = 1, resolution: str = "1", steps: int = 20,
            warmup: int = 2, overrides: dict | None = None) -> dict:
    """Measure one configuration in this process (see the module docstring)."""
    from lpsph._jit import set_threads
    from lpsph.inputs.scenes import SCENES
    from lpsph.run.recorder import build_dataset, write_atomic

    over = {**(overrides or {}), "solver": solver, "resolution": str(resolution)}
    if scene not in SCENES:
        raise LpsphError(f"unknown scene {scene!r}")
    nthreads = set_threads(threads)
    # 1. warm-up on a tiny scene of the same dimension: compile / load every kernel
    from lpsph.inputs.config import resolve
    from lpsph.run.warmup import warm_kernels

    cfg = resolve(scene, over, where="bench")  # bad options fail here, before the warm-up
    dim = SCENES[scene].dim
    t0 = time.perf_counter()
    warm_kernels(cfg)  # the warm-up a sweep's runs make
    with tempfile.TemporaryDirectory() as tmp:  # load xarray / netCDF4 outside the timing
        write_atomic(build_dataset({"time": [0.0]}, {}, dim, []), Path(tmp) / "warm.nc")
    compile_seconds = time.perf_counter() - t0
    base_rss = _rss_bytes()
    # 2. the measured scene
    t0 = time.perf_counter()
    run, loop = _setup(scene, over)
    setup_seconds = time.perf_counter() - t0
    cfg, sc, s, st = run.cfg, run.scene, run.solver, run.state
    n_total = sc.n_fluid + sc.n_boundary
    row = {"scene": scene, "solver": solver, "lmax": cfg.get("lmax"), "resolution": str(resolution),
           "threads": nthreads, "n_fluid": sc.n_fluid, "n_boundary": sc.n_boundary, "steps": 0,
           "status": "complete", "reason": "", "compile_seconds": compile_seconds,
           "setup_seconds": setup_seconds}
    for _ in range(warmup):
        if (why := loop.advance()) is not None:
            row.update(status="diverged", reason=why)
            return row
    s.timer.seconds.clear()
    s.passes.clear()
    s.pair_terms.clear()
    rebuilds0 = st.rebuilds
    first = len(loop.series["time"])
    rss_max = _rss_bytes()
    t_start = time.perf_counter()
    for _ in range(steps):  # the same step as a run's, recording and checks included
        if (why := loop.advance()) is not None:
            row.update(status="diverged", reason=why)
            return row
        rss_max = max(rss_max, _rss_bytes())
    t1 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        ds = build_dataset(loop.series, {"scene": scene, "solver": solver}, sc.dim, [])
        write_atomic(ds, Path(tmp) / "bench.nc")
    out_s = time.perf_counter() - t1
    wall = time.perf_counter() - t_start
    its = loop.series["iterations"][first:]
    errs = list(zip(loop.series["density_error_mean"][first:],
                    loop.series["density_error_max"][first:], strict=True))
    dts = loop.series["dt"][first:]
    its_div = loop.series["iterations_divergence"][first:]
    ph = {k: float(v) for k, v in s.timer.seconds.items()}
    ph["output"] = out_s
    ph["other"] = max(wall - sum(ph.values()), 0.0)
    for k in PHASES:
        ph.setdefault(k, 0.0)
    it_mean = float(np.mean(its))
    per_step = wall / steps
    terms = {k: int(v) for k, v in s.pair_terms.items() if v}
    ns_pair = {k: ph.get(k, 0.0) / v * 1e9 for k, v in terms.items()}
    n_it = steps * max(it_mean, 1.0)
    row.update({
        "steps": steps, "dt": float(np.mean(dts)),
        "us_per_particle_step": per_step / n_total * 1e6,
        "us_per_fluid_particle_step": per_step / sc.n_fluid * 1e6,
        "us_per_particle_iteration": ph["pressure"] / n_it / sc.n_fluid * 1e6,
        "ms_per_step": per_step * 1e3, "iterations_mean": it_mean,
        "iterations_divergence_mean": float(np.mean(its_div)),
        "density_error_mean": float(np.mean([e[0] for e in errs])),
        "density_error_max": float(np.mean([e[1] for e in errs])),
        "wall_seconds": wall, "phase_seconds": ph,
        "peak_rss_mb": _peak_rss_bytes() / 2**20,
        "bytes_per_particle": max(_peak_rss_bytes() - base_rss, rss_max - base_rss, 0) / n_total,
        "state_bytes_per_particle": (st.nbytes() + _array_bytes(s) + s.walls.nbytes()
                                     + s.nbytes()) / n_total,
        "pair_terms": terms, "pair_terms_per_step": sum(terms.values()) / steps,
        "ns_per_pair_term": ns_pair, "ns_per_pair_term_pressure": ns_pair.get("pressure", 0.0),
        "passes": ",".join(sorted(s.passes)) or "none",
        "neighbor_skin": s.skin, "neighbor_rebuilds": st.rebuilds - rebuilds0,
    })
    return row


def run_isolated(scene: str, solver: str, threads: int, resolution: str, steps: int,
                 warmup: int, overrides: dict, timeout: float | None = None) -> dict:
    """``measure`` in a fresh Python process (its own peak memory and numba start-up)."""
    job = json.dumps({"scene": scene, "solver": solver, "threads": threads,
                      "resolution": resolution, "steps": steps, "warmup": warmup,
                      "overrides": overrides})
    env = {**os.environ, "NUMBA_NUM_THREADS": str(max(threads, 1))}
    base = {"scene": scene, "solver": solver, "threads": threads, "resolution": resolution,
            "steps": 0, "status": "failed"}
    try:
        p = subprocess.run([sys.executable, "-m", "lpsph.studies.bench", job], capture_output=True,
                           text=True, timeout=timeout, env=env)
    except subprocess.TimeoutExpired:
        return {**base, "reason": f"timed out after {timeout:g} s"}
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("{")]
    if p.returncode != 0 or not lines:
        err = (p.stderr.strip().splitlines() or ["no output"])[-1]
        return {**base, "reason": err[:300]}
    return json.loads(lines[-1])


def environment() -> dict:
    import numba

    return {"host": platform.node(), "cpu_count": os.cpu_count(), "python": platform.python_version(),
            "numba": numba.__version__, "numpy": np.__version__,
            "date": time.strftime("%Y-%m-%dT%H:%M:%S")}


def write_record(rows: list[dict], directory: Path, tag: str) -> Path:
    """Write a benchmark record: DIRECTORY/bench-TAG-<date>-<commit>[-k].jsonl (a name no
    record has yet, ``provenance.new_record_path``), one measured configuration per line with
    the commit, the date, the machine and the versions."""
    from lpsph.run.provenance import new_record_path

    env = {**environment(), "commit": source_commit(), "tag": tag}
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    return write_rows(rows, new_record_path(directory, f"bench-{tag}", ".jsonl"), env)


def write_rows(rows: list[dict], path: Path | str, env: dict | None = None) -> Path:
    """Write rows as JSON lines to path, each with ``"environment"``: env, by default the
    commit, the date, the machine and the versions (``environment``, ``source_commit``);
    through a temporary file, so that an interrupted write leaves no half record."""
    env = {**environment(), "commit": source_commit()} if env is None else env
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("".join(json.dumps({**r, "environment": env}) + "\n" for r in rows))
    tmp.replace(path)
    return path


def _record_env(path: Path, rows: list[dict]) -> dict:
    env = next((r["environment"] for r in rows if "environment" in r), None)
    if env is not None:
        return env
    parts = path.stem.split("-")  # records without the environment: from the file name
    return {"commit": parts[-1], "date": "-".join(parts[-4:-1]), "host": "?", "cpu_count": "?",
            "python": "?", "numba": "?", "numpy": "?"}


def _key(r: dict) -> tuple:
    rec = registry.solvers().get(r.get("solver"))
    lmax = r.get("lmax", "") if rec is not None and rec.takes_lmax else ""
    return (r.get("scene"), r.get("solver"), lmax, str(r.get("resolution")), r.get("threads"))


def render_records(paths: list[Path]) -> str:
    """Markdown for benchmark records: each record's table under its commit, date, machine and
    versions, then (for two or more records) ms per step side by side with the ratio of each
    record to the first."""
    recs = []
    for path in paths:
        path = Path(path)
        try:
            rows = [json.loads(ln) for ln in path.read_text().splitlines() if ln.strip()]
        except (OSError, json.JSONDecodeError) as e:
            raise LpsphError(f"{path}: not a benchmark record ({e})") from None
        recs.append((path, _record_env(path, rows), rows))
    out = []
    for path, env, rows in recs:
        out.append(f"### {path.name}\n\ncommit {env['commit']}, {env['date']}, host {env['host']} "
                   f"({env['cpu_count']} CPUs), Python {env['python']}, numba {env['numba']}, "
                   f"NumPy {env['numpy']}\n\n{markdown(rows)}\n")
    if len(recs) > 1:
        keys = []
        for _, _, rows in recs:
            keys += [_key(r) for r in rows if _key(r) not in keys]
        ms = [{_key(r): r.get("ms_per_step") for r in rows if r.get("status") == "complete"}
              for _, _, rows in recs]
        head = "| scene | solver | lmax | resolution | threads | " + " | ".join(
            f"{env['commit']} ms/step" for _, env, _ in recs) + " | " + " | ".join(
            f"{env['commit']} / {recs[0][1]['commit']}" for _, env, _ in recs[1:]) + " |"
        lines = [f"### ms per step, record against record (the first is {recs[0][0].name})\n",
                 head, "|" + "---|" * (5 + 2 * len(recs) - 1)]
        for k in keys:
            vals = [m.get(k) for m in ms]
            cells = [f"{v:.3f}" if v is not None else "-" for v in vals]
            ratios = [f"{v / vals[0]:.2f}" if v is not None and vals[0] else "-" for v in vals[1:]]
            lines.append("| " + " | ".join(str(x) for x in k) + " | " + " | ".join(cells + ratios)
                         + " |")
        out.append("\n".join(lines) + "\n")
    return "\n".join(out)


def flat_row(r: dict) -> dict:
    out = {k: r.get(k, "") for k in FIELDS}
    for k in PHASES:
        out[f"phase_{k}_s"] = r.get("phase_seconds", {}).get(k, "")
    return out


def write_csv(rows: list[dict], path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    env = environment()
    recs = [{**flat_row(r), **env} for r in rows]
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(recs[0]))
        w.writeheader()
        w.writerows(recs)
    tmp.replace(path)
    return path


def markdown(rows: list[dict]) -> str:
    head = ("| scene | solver | threads | fluid | wall | ms/step | us/p-step | us/fluid-p-step | "
            "it/step | us/p-it | err mean | err max | nbr | dens | press | ns/pair press | B/p | "
            "compile s | status |")
    lines = [head, "|" + "---|" * 19]
    for r in rows:
        if r.get("status") != "complete":
            lines.append(f"| {r['scene']} | {r['solver']} | {r['threads']} | {r.get('n_fluid', '')} | "
                         f"{r.get('n_boundary', '')} |" + " |" * 13 + f" {r['status']}: {r.get('reason', '')} |")
            continue
        ph = r["phase_seconds"]
        n = r["n_fluid"] + r["n_boundary"]
        per = {k: ph.get(k, 0.0) / r["steps"] / n * 1e6 for k in ("neighbors", "density", "pressure")}
        rec = registry.solvers().get(r["solver"])
        name = r["solver"] + (f" {r['lmax']}" if rec is not None and rec.takes_lmax else "")
        lines.append(
            f"| {r['scene']} | {name} "
            f"| {r['threads']} | {r['n_fluid']} | {r['n_boundary']} | {r['ms_per_step']:.2f} | "
            f"{r['us_per_particle_step']:.3f} | {r['us_per_fluid_particle_step']:.3f} | "
            f"{r['iterations_mean']:.2f} | {r['us_per_particle_iteration']:.3f} | "
            f"{100 * r['density_error_mean']:.3f} % | {100 * r['density_error_max']:.2f} % | "
            f"{per['neighbors']:.3f} | {per['density']:.3f} | {per['pressure']:.3f} | "
            f"{r.get('ns_per_pair_term_pressure', 0.0):.2f} | "
            f"{r['bytes_per_particle']:.0f} | {r['compile_seconds']:.1f} | {r['status']} |")
    return "\n".join(lines)


def _worker(job: str) -> int:
    a = json.loads(job)
    try:
        r = measure(a["scene"], a["solver"], a["threads"], a["resolution"], a["steps"], a["warmup"],
                    a["overrides"])
    except LpsphError as e:
        print(json.dumps({"scene": a["scene"], "solver": a["solver"], "threads": a["threads"],
                          "resolution": a["resolution"], "steps": 0, "status": "failed",
                          "reason": str(e)}))
        return 0
    print(json.dumps(r))
    return 0


if __name__ == "__main__":
    sys.exit(_worker(sys.argv[1]))
