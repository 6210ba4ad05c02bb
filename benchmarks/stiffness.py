"""Effective stiffness dp/drho [Pa per kg/m^3] of PCISPH (delta) and of LPSPH for each l_max
and Green's function, for an interior particle of a resting lattice with a uniform density
excess of 1 kg/m^3 (issue 4, item 6). dt = 1e-3 s; the 2D dam-break spacing and h.

    .venv/bin/python benchmarks/stiffness.py [--dim 2|3] [--dt 1e-3]
"""

import argparse
import math

import numpy as np

from lpsph.neighbors import build_grid
from lpsph.params import parse_lmax
from lpsph.scenes import build_scene
from lpsph.solvers.lpsph import lp_pressure
from lpsph.solvers.pcisph import pcisph_delta
from lpsph.state import pad3


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dim", type=int, default=2)
    ap.add_argument("--dt", type=float, default=1e-3)
    a = ap.parse_args()
    dim, dt, rho0 = a.dim, a.dt, 1000.0
    if dim == 2:
        sc = build_scene("dam_break_2d")
        dx, h = sc.dx, sc.h
    else:
        dx, h = 1.0 / 48, 1.0 / 48
    m = rho0 * dx**dim
    n = 61 if dim == 2 else 25
    k = (np.arange(n) - n // 2) * dx
    x = np.stack(np.meshgrid(*([k] * dim), indexing="ij"), -1).reshape(-1, dim)
    x3 = pad3(x)
    g = build_grid(x3, 2 * h)
    xs = np.ascontiguousarray(x3[g.order])
    c = int(np.argmin(np.linalg.norm(xs, axis=1)))
    rho = np.full(len(xs), rho0 + 1.0)
    V = m / rho
    rad = (3 * V / (4 * math.pi)) ** (1 / 3) if dim == 3 else np.sqrt(V / math.pi)
    print(f"dim {dim}, dx {dx:.5g} m, h {h:.5g} m, dt {dt:g} s, lattice {n}^{dim}")
    print(f"PCISPH delta: {pcisph_delta(dx, h, dim, dt, m, rho0):.4g} Pa/(kg/m^3)")
    for lm in ("0", "h", "2h", "3h", "10h"):
        lval = parse_lmax(lm, h)
        out = np.empty(len(xs))
        for green in ("free", "dirichlet"):
            lrad = np.full(len(xs), lval)
            lp_pressure(xs, rho, rad, lrad, g.cell_start, g.origin, 1 / g.cell, g.dims, m, rho0,
                        dt, dim, green == "dirichlet", False, out)
            print(f"LPSPH lmax={lm:>3s} green={green:9s}: {out[c]:.4g} Pa/(kg/m^3)")


if __name__ == "__main__":
    main()
