"""The stop test of the iterative solvers on Monaghan's elliptical drop (scene
``elliptical_drop_2d``, lpsph/studies/verify/elliptical_drop.py): which stop makes the drop
converge with dx, and what goes wrong with the default one.

    nice .venv/bin/python benchmarks/experiments/drop_stop/drop_stop.py run
        [--resolutions 1,2] [--solvers pcisph,iisph,ilpsph,dfsph] [--variants default,...]
        [--record benchmarks/records/NAME.jsonl]
    .venv/bin/python benchmarks/experiments/drop_stop/drop_stop.py table RECORD
    .venv/bin/python benchmarks/experiments/drop_stop/drop_stop.py e-req
        (the compression PCISPH needs for the drop's pressure in one iteration, ``e_req``)

One line per run (JSON): solver, resolution, variant and its options, status, steps, the
error of the semi-major axis b at t = 0.0076 s [%], the particles more than 2 dx outside the
exact ellipse, iterations per step (mean, max), the steps that stalled or hit
max_iterations, the steps at exactly one iteration, the solver's own largest density error
[%] (compression only), wall time [s] (1 thread, on a shared machine: rough), and the
kinetic energy against the exact drop's.

Exact kinetic energy: the exact velocity is u = -A x, v = A y over the ellipse of semi-axes
a (x), b (y), so per unit depth

    KE = rho0/2 A^2 int (x^2 + y^2) dA = rho0/2 A^2 (pi a^3 b/4 + pi a b^3/4)
       = rho0 pi a b A^2 (a^2 + b^2) / 8                                       [J/m]

(at t = 0: 1000 pi 100^2 2 / 8 = 7.854e6 J/m; ``check_ke`` compares it with the sum
m |v|^2 / 2 over the scene's particles). KE is not conserved (the pressure works on the
fluid); the recorded ``ke_err`` is KE(t)/KE(0) of the run minus the same ratio of the exact
solution (the ratio cancels the lattice's own mass and moment bias), sampled at the first
step, at t_end/4, t_end/2, 3 t_end/4 and t_end, with its largest magnitude and the time of it.

Variants: ``default`` (eta 1 %, min_iterations 1, error_norm max); ``min2``, ``min3``
(min_iterations 2, 3); ``eta01`` (eta 0.1 %); ``mean_max`` (error_norm mean_max: mean <= eta
and max <= 10 eta); ``dt_half`` (largest dt 1e-5 s: the adaptive step is capped well below
the velocity limit's ~2e-5 s); ``warm1``, ``warm05`` (PCISPH only: the first pressure of a
step is 1 or 0.5 times the last step's, instead of 0; a patch of ``PCISPH.begin_pressure`` in
this process, not an option of the solver); ``dt2e-5``, ``dt3e-5`` (PCISPH only: largest dt
2e-5 s, 3e-5 s); ``cfl01`` (cfl_velocity 0.1 instead of 0.3: the compression that carries
a pressure rho0 v_max^2 / 2 in one PCISPH iteration, v_max^2 dt^2 / (2 delta_1), is then
0.5 % at every resolution, delta_1 = delta dt^2 growing as h^2). There is no two-sided norm: the error is
max(rho - rho0, 0)/rho0, because a free surface's particles lack neighbours and sit below
rho0 whatever the pressure.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[3]
RECORDS = ROOT / "benchmarks" / "records"

SOLVERS = ("pcisph", "iisph", "ilpsph", "dfsph")
VARIANTS = {
    "default": {},
    "min2": {"min_iterations": 2},
    "min3": {"min_iterations": 3},
    "warm1": {},  # PCISPH: p^0 = p(t - dt) (patch below)
    "eta01": {"eta": 0.001},
    "mean_max": {"error_norm": "mean_max"},
    "dt_half": {"dt": 1e-5},
    "warm05": {},  # PCISPH: p^0 = 0.5 p(t - dt)
    "dt2e-5": {"dt": 2e-5},  # PCISPH: either side of the dt at which e_req = eta (README)
    "dt3e-5": {"dt": 3e-5},
    "cfl01": {"cfl_velocity": 0.1},  # the velocity limit at which v_max^2 dt^2 / (2 delta_1) < eta
}
WARM = {"warm1": 1.0, "warm05": 0.5}
PCISPH_ONLY = ("warm1", "warm05", "dt2e-5", "dt3e-5")


def exact_series(t: np.ndarray, radius=1.0, strain_rate=100.0, rho0=1000.0) -> np.ndarray:
    """The exact drop's KE [J/m] at times t [s] (module docstring)."""
    from scipy.integrate import solve_ivp

    r4 = radius**4

    def rhs(_, y):
        a, A = y
        return [-A * a, A * A * (a**4 - r4) / (a**4 + r4)]

    tt = np.asarray(t, dtype=float)
    sol = solve_ivp(rhs, (0.0, max(float(tt.max()), 1e-12)), [radius, strain_rate],
                    method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
    a, A = sol.sol(tt)
    b = radius**2 / a
    return rho0 * math.pi * a * b * A * A * (a * a + b * b) / 8.0


def check_ke() -> dict:
    """The exact KE at t = 0 against sum m |v|^2 / 2 of the scene's particles (resolution 2)."""
    from lpsph.inputs.scenes import SCENES

    sc = SCENES["elliptical_drop_2d"].make("2")
    v = np.asarray(sc.v_fluid)
    m = 1000.0 * sc.dx**2
    ke = 0.5 * m * float((v * v).sum())
    return {"exact_ke0": float(exact_series(np.array([0.0]))[0]), "particles_ke0": ke,
            "n": int(sc.n_fluid)}


def patch_warm(w: float) -> None:
    """PCISPH's first pressure of a step: w times the last step's (0: the solver's own)."""
    from lpsph.solvers.pcisph import PCISPH

    def begin_pressure(self, state, dt):
        self.step_delta = self.relax * self._delta(dt)
        state.p *= w
        self.a_p[:] = 0.0

    PCISPH.begin_pressure = begin_pressure


def run_one(solver: str, res: str, variant: str) -> dict:
    from lpsph._jit import set_threads
    from lpsph.inputs.config import resolve
    from lpsph.inputs.scenes import SCENES
    from lpsph.run.simulate import simulate
    from lpsph.studies.verify.elliptical_drop import SCENE, T_END, measure

    set_threads(1)
    if variant in WARM:
        patch_warm(WARM[variant])
    opts = VARIANTS[variant]
    cfg = resolve(SCENE, {"solver": solver, "resolution": res, "t_end": T_END, **opts})
    scene = SCENES[SCENE].make(res, **cfg.scene_params)
    t0 = time.perf_counter()
    r = simulate(cfg, None, threads=1)
    wall = time.perf_counter() - t0
    ds = r.dataset
    x = np.asarray(r.state.x)[:, :2]
    m = measure(scene.x_fluid, x, scene.dx, cfg.scene_params["radius"], r.t,
                cfg.scene_params["strain_rate"])
    it = ds["iterations"].values
    t = ds["time"].values
    ke = ds["kinetic_energy"].values
    v0 = np.asarray(scene.v_fluid)
    ke0 = 0.5 * 1000.0 * scene.dx**2 * float((v0 * v0).sum())
    ex = exact_series(np.concatenate([[0.0], t]))
    err = ke / ke0 - ex[1:] / ex[0]
    samples = {}
    for frac in (0.25, 0.5, 0.75, 1.0):
        k = int(np.searchsorted(t, frac * T_END - 1e-12))
        k = min(k, len(t) - 1)
        samples[f"{frac:g}"] = float(err[k])
    kmax = int(np.argmax(np.abs(err)))

    def count(name):
        return int(ds[name].values.sum()) if name in ds else None

    return {"solver": solver, "resolution": res, "variant": variant, "options": opts,
            "warm_start": WARM.get(variant, 0.0 if solver == "pcisph" else None),
            "status": r.status, "t": float(r.t), "dx": float(scene.dx), "n": int(scene.n_fluid),
            "steps": int(r.steps), "b_error_pct": m["b_error_pct"],
            "outside_2dx": m["outside_2dx"],
            "iterations_mean": float(it.mean()), "iterations_max": int(it.max()),
            "steps_one_iteration": int((it == 1).sum()),
            "stalled_steps": count("stalled"), "cap_steps": count("hit_max_iterations"),
            "density_error_max_pct": 100.0 * float(ds["density_error_max"].values.max()),
            "dt_mean": float(ds["dt"].values.mean()), "wall_s": wall,
            "ke_err_first": float(err[0]), "ke_err_at": samples,
            "ke_err_absmax": float(abs(err[kmax])), "ke_err_absmax_t": float(t[kmax]),
            "ke_err_sign_at_end": float(np.sign(err[-1]))}


CLASSES = {"pcisph": "lpsph.solvers.pcisph:PCISPH", "iisph": "lpsph.solvers.iisph:IISPH",
           "ilpsph": "lpsph.solvers.lpsph:LPSPH", "dfsph": "lpsph.solvers.dfsph:DFSPH"}


def trace_one(solver: str, res: str, variant: str) -> list[dict]:
    """Every step of one run: t, dt, iterations, stalled, the compression error (max) of each
    iterate (0: the prediction) and the signed density error mean over the interior
    particles (those inside the ellipse of the step's second-moment axes shrunk by 4 h) of
    each iterate, and of the accepted state; KE error as in ``run_one``."""
    import importlib

    from lpsph._jit import set_threads
    from lpsph.inputs.config import resolve
    from lpsph.run.simulate import simulate
    from lpsph.solvers.base import Solver
    from lpsph.studies.verify.elliptical_drop import SCENE, T_END

    set_threads(1)
    if variant in WARM:
        patch_warm(WARM[variant])
    mod, name = CLASSES[solver].split(":")
    cls = getattr(importlib.import_module(mod), name)
    rows, cur = [], {}
    plain_errors, plain_step = Solver.errors, cls.step

    def interior(x, h):
        c = x[:, :2] - x[:, :2].mean(axis=0)
        a, b = (math.sqrt(4.0 * (c[:, k] ** 2).mean()) for k in (0, 1))
        shrink = 1.0 - 4.0 * h / min(a, b)
        return (c[:, 0] / a) ** 2 + (c[:, 1] / b) ** 2 < shrink * shrink

    def signed(self, rho):
        mask = cur.get("mask")
        if mask is None or rho.shape[0] < mask.shape[0]:
            return math.nan
        return float(((rho[: mask.shape[0]][mask] - self.fluid.rho0) / self.fluid.rho0).mean())

    def errors(self, rho):
        if "iter_signed" in cur:
            cur["iter_signed"].append(signed(self, rho))
        return plain_errors(self, rho)

    def step(self, state, dt, trace=False):
        cur.clear()
        cur["mask"] = interior(np.asarray(state.x)[: state.n], self.fluid.h)
        cur["iter_signed"] = []
        info = plain_step(self, state, dt, trace=True)
        v = np.asarray(state.v)[: state.n]
        rows.append({"dt": float(dt), "iterations": int(info.iterations),
                     "stalled": bool(info.stalled),
                     "iter_max": [float(m) for _, m in (info.convergence or [])],
                     "iter_signed_interior": cur["iter_signed"],
                     "accepted_signed_interior": signed(self, np.asarray(state.rho)),
                     "ke": 0.5 * self.fluid.mass * float((v * v).sum())})
        cur.pop("iter_signed")
        return info

    Solver.errors = errors
    cls.step = step
    cfg = resolve(SCENE, {"solver": solver, "resolution": res, "t_end": T_END,
                          **VARIANTS[variant]})
    simulate(cfg, None, threads=1)
    t = np.cumsum([r["dt"] for r in rows])
    ke0 = rows[0]["ke"]  # normalised at the end of the first step (its error is ~1e-7)
    ex = exact_series(t)
    for r, tk, e in zip(rows, t, ex, strict=True):
        r["t"] = float(tk)
        r["ke_err"] = r["ke"] / ke0 - e / ex[0]
        r.update(solver=solver, resolution=res, variant=variant)
    return rows


def _rounded(obj):
    """Floats to 6 significant digits (a trace's record stays small)."""
    if isinstance(obj, float):
        return float(f"{obj:.6g}")
    if isinstance(obj, list):
        return [_rounded(v) for v in obj]
    if isinstance(obj, dict):
        return {k: _rounded(v) for k, v in obj.items()}
    return obj


def e_req(resolutions=("1", "2", "4"), dts=(1e-5, 2e-5, 3e-5), eta=0.01) -> list[dict]:
    """The compression one PCISPH iteration from p = 0 needs to carry the exact drop's centre
    pressure p0 (t = 0), e_req = p0 dt^2 / (rho0 delta_1), delta_1 = delta dt^2
    (``pcisph_delta`` on the scene's dx and h): at the adaptive first step (cfl_velocity 0.3,
    |v|max = A0 R0), at cfl_velocity 0.1 and at the fixed largest steps dts; and the step
    dt* = sqrt(eta rho0 delta_1 / p0) at which e_req = eta."""
    from lpsph.inputs.scenes import SCENES
    from lpsph.solvers.pcisph import pcisph_delta
    from lpsph.studies.verify.elliptical_drop import exact

    rho0, vmax = 1000.0, 100.0
    p0 = exact(0.0)["p0"]
    out = []
    for res in resolutions:
        sc = SCENES["elliptical_drop_2d"].make(res)
        d1 = pcisph_delta(sc.dx, sc.h, 2, 1.0, rho0 * sc.dx**2, rho0)
        steps = {"cfl0.3": 0.3 * sc.h / vmax, "cfl0.1": 0.1 * sc.h / vmax,
                 **{f"{dt:g}": dt for dt in dts}}
        out.append({"resolution": res, "dx": sc.dx, "h": sc.h, "delta_1": d1, "p0": p0,
                    "dt_star": math.sqrt(eta * rho0 * d1 / p0),
                    "e_req_pct": {k: 100.0 * p0 * dt * dt / (rho0 * d1)
                                  for k, dt in steps.items()}})
    return out


def commit() -> str:
    return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                          capture_output=True, text=True).stdout.strip()


def cmd_run(args) -> None:
    rec = Path(args.record) if args.record else RECORDS / (
        f"drop-stop-{time.strftime('%Y-%m-%d')}-{commit()}.jsonl")
    done, last = set(), None
    if rec.exists():
        for line in rec.read_text().splitlines():
            d = json.loads(line)
            if "solver" in d:
                done.add((d["solver"], d["resolution"], d["variant"]))
            else:
                last = d.get("commit")
        if last != commit():  # the runs below come from another commit of the script
            with rec.open("a") as f:
                f.write(json.dumps({"header": True, "commit": commit(), "threads": 1}) + "\n")
    else:
        rec.write_text(json.dumps({"header": True, "commit": commit(), "ke_check": check_ke(),
                                   "threads": 1}) + "\n")
    for res in args.resolutions.split(","):
        for solver in args.solvers.split(","):
            for variant in args.variants.split(","):
                if variant in PCISPH_ONLY and solver != "pcisph":
                    continue
                if (solver, res, variant) in done:
                    continue
                # each run in its own process: the warm-start patch must not leak
                out = subprocess.run([sys.executable, __file__, "one", solver, res, variant],
                                     capture_output=True, text=True)
                line = out.stdout.strip().splitlines()[-1] if out.stdout.strip() else None
                if out.returncode or not line:
                    line = json.dumps({"solver": solver, "resolution": res, "variant": variant,
                                       "status": "error", "stderr": out.stderr[-2000:]})
                with rec.open("a") as f:
                    f.write(line + "\n")
                d = json.loads(line)
                print(f"{solver:7s} r{res} {variant:9s} b {d.get('b_error_pct', math.nan):+8.2f} % "
                      f"out {d.get('outside_2dx')} it {d.get('iterations_mean', math.nan):.2f} "
                      f"stalled {d.get('stalled_steps')} KEmax {d.get('ke_err_absmax', math.nan):.4f}"
                      f" wall {d.get('wall_s', math.nan):.0f} s", flush=True)
    print(rec)


def cmd_table(args) -> None:
    rows = [json.loads(s) for s in Path(args.record).read_text().splitlines()]
    order = list(VARIANTS)
    rows = sorted((d for d in rows if "solver" in d), key=lambda d: (
        SOLVERS.index(d["solver"]), float(d["resolution"]), order.index(d["variant"])))
    print("| solver | res | variant | status | b error % | outside 2dx | iterations mean | steps | "
          "stalled | max density error % | KE err end | max \\|KE err\\| (t) | wall s |")
    print("|" + "---|" * 13)
    for d in rows:
        if "solver" not in d or d.get("status") == "error":
            continue
        status = d["status"] if d["status"] == "complete" else f"{d['status']} at {1000 * d['t']:.1f} ms"
        print(f"| {d['solver']} | {d['resolution']} | {d['variant']} | {status} | "
              f"{d['b_error_pct']:+.2f} | "
              f"{d['outside_2dx']} | {d['iterations_mean']:.2f} | {d['steps']} | "
              f"{d['stalled_steps']} | {d['density_error_max_pct']:.2f} | "
              f"{d['ke_err_at']['1']:+.4f} | "
              f"{d['ke_err_absmax']:.4f} ({1000 * d['ke_err_absmax_t']:.1f} ms) | "
              f"{d['wall_s']:.0f} |")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--resolutions", default="1,2")
    r.add_argument("--solvers", default=",".join(SOLVERS))
    r.add_argument("--variants", default=",".join(VARIANTS))
    r.add_argument("--record")
    o = sub.add_parser("one")
    o.add_argument("solver")
    o.add_argument("resolution")
    o.add_argument("variant")
    tr = sub.add_parser("trace")
    tr.add_argument("solver")
    tr.add_argument("resolution")
    tr.add_argument("variant")
    tr.add_argument("--record", required=True)
    t = sub.add_parser("table")
    t.add_argument("record")
    sub.add_parser("check-ke")
    sub.add_parser("e-req")
    args = ap.parse_args(argv)
    if args.cmd == "run":
        cmd_run(args)
    elif args.cmd == "one":
        print(json.dumps(run_one(args.solver, args.resolution, args.variant)))
    elif args.cmd == "trace":
        with Path(args.record).open("a") as f:
            for row in trace_one(args.solver, args.resolution, args.variant):
                f.write(json.dumps(_rounded(row)) + "\n")
    elif args.cmd == "table":
        cmd_table(args)
    elif args.cmd == "e-req":
        for row in e_req():
            print(json.dumps(_rounded(row)))
    else:
        print(json.dumps(check_ke()))


if __name__ == "__main__":
    main()
