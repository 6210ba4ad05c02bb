"""Per-kernel wall times of the shared SPH operators on one state (min of 25 calls, ms).

dam_break_3d at resolution 0.7 (39,304 fluid particles) after 30 WCSPH steps, 1 thread
unless NUMBA_NUM_THREADS says otherwise. To compare two commits, run it alternately from both
trees on the same machine and compare the minima:

    git worktree add /tmp/before <rev>
    for t in /tmp/before .; do PYTHONPATH=$t NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/kernel_times.py; done

The kernels take their neighbour lists, wall data and constants as bundles
(``lpsph.core.bundles``); trees from before the bundles (0fb4a2e and earlier) take the same
arrays one by one. This script calls whichever the imported lpsph has, deliberately, so that
one script times both sides of that change on the same inputs.
"""

import inspect
import json
import time

import numpy as np

from lpsph.core import sph
from lpsph.inputs.config import resolve
from lpsph.run.simulate import StepLoop, setup

ALPHA, C_S, MU = 0.1, 30.0, 0.0


def _calls_bundled(run, x, p, pw, out1, out3) -> dict:
    from lpsph.core.bundles import Viscosity

    st, f, walls = run.state, run.fluid, run.solver.walls
    c, g = f.consts, f.g
    w = st.walls(pw, 1e-6, 1.0)
    visc = Viscosity(ALPHA, C_S, MU)
    calls = {
        "density_summation": lambda: sph.density_summation(x, st.nf, w, c, out1),
        "viscosity_accel": lambda: sph.viscosity_accel(x, st.v, st.rho, st.nf, c, visc, g, out3),
        "pressure_accel": lambda: sph.pressure_accel(x, st.rho, p, st.nf, w, c, out3),
        "wcsph_accel": lambda: sph.wcsph_accel(x, st.v, st.rho, p, st.nf, w, c, visc, g, out3),
    }
    wf = getattr(walls, "wf", None)
    if wf is not None:
        calls["wall_pressure_adami"] = lambda: sph.wall_pressure_adami(st.xb, wf, x, st.rho, p, g,
                                                                       c, pw)
    return calls


def _calls_positional(run, x, p, pw, out1, out3) -> dict:
    st, f = run.state, run.fluid
    g0, g1, g2 = f.gravity
    nf, nb = (st.nf.idx, st.nf.cnt), (st.xb, st.nb.start, st.nb.idx, st.nb.cnt, st.psi)
    calls = {
        "density_summation": lambda: sph.density_summation(x, *nf, *nb, f.mass, f.inv_h, f.sig, out1),
        "viscosity_accel": lambda: sph.viscosity_accel(x, st.v, st.rho, *nf, f.mass, f.h, f.inv_h, f.sig,
                                                       ALPHA, C_S, MU, f.dim, g0, g1, g2, out3),
        "pressure_accel": lambda: sph.pressure_accel(x, st.rho, p, *nf, *nb, pw, 1e-6, f.mass, f.inv_h,
                                                     f.sig, 1.0, out3),
        "wcsph_accel": lambda: sph.wcsph_accel(x, st.v, st.rho, p, *nf, *nb, pw, 1e-6, f.mass, f.h,
                                               f.inv_h, f.sig, 1.0, ALPHA, C_S, g0, g1, g2, out3),
    }
    if getattr(st, "wf", None) is not None:
        calls["wall_pressure_adami"] = lambda: sph.wall_pressure_adami(
            st.xb, st.wf.start, st.wf.idx, st.wf.cnt, x, st.rho, p, g0, g1, g2, f.inv_h, f.sig, pw)
    return calls


def main() -> None:
    run = setup(resolve("dam_break_3d", {"solver": "wcsph", "resolution": "0.7", "alpha": "0.1"}))
    loop = StepLoop(run)
    for _ in range(30):
        loop.advance()
    st = run.state
    x, n = st.x, st.x.shape[0]
    out3, out1 = np.empty((n, 3)), np.empty(n)
    pw = np.empty(st.xb.shape[0])
    p = np.abs(st.p) + 1.0  # every pair term active
    bundled = len(inspect.signature(sph.density_summation.py_func).parameters) < 6
    calls = (_calls_bundled if bundled else _calls_positional)(run, x, p, pw, out1, out3)
    res = {}
    for name, call in calls.items():
        call()
        times = []
        for _ in range(25):
            t0 = time.perf_counter()
            call()
            times.append(time.perf_counter() - t0)
        res[name] = round(min(times) * 1e3, 3)
    print(json.dumps({"n_fluid": n, "bundles": bundled, **res}))


if __name__ == "__main__":
    main()
