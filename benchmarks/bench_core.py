"""Core benchmark: microseconds per particle per step for WCSPH, 1 and 2 threads, with the
split between neighbour search, density and forces .

    .venv/bin/python benchmarks/bench_core.py [--steps N] [--n3d SIDE]

Cases: the 2D dam break (4,608 fluid + 1,160 wall particles) and a 3D block of SIDE^3
fluid particles (default 47^3 = 103,823) on a floor, h = dx. Per-particle numbers divide by
fluid + boundary particles (the peers' convention). Compile time is excluded (one warm-up
step first). Noisy machine: report ratios from one run.
"""

import argparse
import time

import numba
import numpy as np

from lpsph.core.state import State, make_fluid
from lpsph.inputs.config import resolve
from lpsph.inputs.scenes import Scene, box_walls, build_scene, lattice
from lpsph.solvers import make_solver


def block_3d(side: int) -> Scene:
    dx = 0.01
    xf = lattice((0.0, 0.0, 0.0), (side, side, side), dx)
    xb = box_walls((0.0, 0.0, 0.0), (side, side, side), dx, side, layers=1)
    return Scene("block_3d", 3, dx, dx, xf, xb, height=side * dx,
                 domain_lo=np.zeros(3), domain_hi=np.full(3, 2 * side * dx))


def bench(scene: Scene, solver: str, steps: int, threads: int) -> dict:
    numba.set_num_threads(threads)
    cfg = resolve("dam_break_2d", {"solver": solver})
    fl = make_fluid(scene, 1000.0, 9.81)
    st = State(scene, fl)
    s = make_solver(cfg, fl, scene)
    s.initialize(st)
    dt, _ = s.choose_dt(st, None)
    s.step(st, dt)  # warm-up (compile)
    s.timer.seconds.clear()
    t0 = time.perf_counter()
    for _ in range(steps):
        dt, _ = s.choose_dt(st, None)
        s.step(st, dt)
    wall = time.perf_counter() - t0
    n = scene.n_fluid + scene.n_boundary
    ph = {k: v / steps / n * 1e6 for k, v in s.timer.seconds.items()}
    return {"scene": scene.name, "threads": threads, "n_fluid": scene.n_fluid,
            "n_boundary": scene.n_boundary, "us_per_particle_step": wall / steps / n * 1e6,
            "us_per_fluid_particle_step": wall / steps / scene.n_fluid * 1e6,
            "ms_per_step": wall / steps * 1e3, "phases_us_per_particle": ph}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=50, help="timed steps per case (default 50)")
    ap.add_argument("--n3d", type=int, default=47, help="3D block side in particles (default 47)")
    a = ap.parse_args()
    scenes = [build_scene("dam_break_2d"), block_3d(a.n3d)]
    print("| scene | threads | fluid | wall | ms/step | us/p-step | neighbours | density | "
          "nonpressure | pressure | integrate | monitor |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for sc in scenes:
        for t in (1, 2):
            r = bench(sc, "wcsph", a.steps if sc.dim == 3 else 4 * a.steps, t)
            ph = r["phases_us_per_particle"]
            cols = " | ".join(f"{ph.get(k, 0.0):.3f}" for k in
                              ("neighbors", "density", "nonpressure", "pressure", "integrate",
                               "monitor"))
            print(f"| {r['scene']} | {t} | {r['n_fluid']} | {r['n_boundary']} | "
                  f"{r['ms_per_step']:.2f} | {r['us_per_particle_step']:.3f} | {cols} |")


if __name__ == "__main__":
    main()
