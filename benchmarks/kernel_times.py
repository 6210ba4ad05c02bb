"""Per-kernel wall times of the shared SPH operators on one state (min of 25 calls, ms).

dam_break_3d at resolution 0.7 (39,304 fluid particles) after 30 WCSPH steps, 1 thread
unless NUMBA_NUM_THREADS says otherwise. To compare two commits, run it alternately from both
trees on the same machine and compare the minima:

    git worktree add /tmp/before <rev>
    for t in /tmp/before .; do PYTHONPATH=$t NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/kernel_times.py; done
"""

import json
import time

import numpy as np

from lpsph.core import sph
from lpsph.inputs.config import resolve
from lpsph.run.simulate import StepLoop, setup


def main() -> None:
    run = setup(resolve("dam_break_3d", {"solver": "wcsph", "resolution": "0.7", "alpha": "0.1"}))
    loop = StepLoop(run)
    for _ in range(30):
        loop.advance()
    st, f = run.state, run.fluid
    x, n = st.x, st.x.shape[0]
    out3, out1 = np.empty((n, 3)), np.empty(n)
    pw = np.empty(st.xb.shape[0])
    p = np.abs(st.p) + 1.0  # every pair term active
    g0, g1, g2 = f.gravity
    nf, nb = (st.nf.idx, st.nf.cnt), (st.xb, st.nb.start, st.nb.idx, st.nb.cnt, st.psi)
    calls = {
        "density_summation": lambda: sph.density_summation(x, *nf, *nb, f.mass, f.inv_h, f.sig, out1),
        "viscosity_accel": lambda: sph.viscosity_accel(x, st.v, st.rho, *nf, f.mass, f.h, f.inv_h, f.sig,
                                                       0.1, 30.0, 0.0, f.dim, g0, g1, g2, out3),
        "pressure_accel": lambda: sph.pressure_accel(x, st.rho, p, *nf, *nb, pw, 1e-6, f.mass, f.inv_h,
                                                     f.sig, 1.0, out3),
        "wcsph_accel": lambda: sph.wcsph_accel(x, st.v, st.rho, p, *nf, *nb, pw, 1e-6, f.mass, f.h,
                                               f.inv_h, f.sig, 1.0, 0.1, 30.0, g0, g1, g2, out3),
    }
    if getattr(st, "wf", None) is not None:
        calls["wall_pressure_adami"] = lambda: sph.wall_pressure_adami(
            st.xb, st.wf.start, st.wf.idx, st.wf.cnt, x, st.rho, p, g0, g1, g2, f.inv_h, f.sig, pw)
    res = {}
    for name, call in calls.items():
        call()
        times = []
        for _ in range(25):
            t0 = time.perf_counter()
            call()
            times.append(time.perf_counter() - t0)
        res[name] = round(min(times) * 1e3, 3)
    print(json.dumps({"n_fluid": n, **res}))


if __name__ == "__main__":
    main()
