"""Free-surface detection and distance to the free surface (redistancing).

The paper takes l_i = min(distance from x_i to the free surface, l_max) and computes the
distance with the redistancing of Adams et al. (2007). We use a practical variant
(docs/physics.md):

1. Surface flag: the kernel-weighted volume sum
       s_i = sum_f (m / rho0) W_if + sum_b (Psi_b / rho0) W_ib   [1]
   is about 1 inside the fluid and next to walls (the boundary particles fill the support,
   so solid walls are not free surface) and about 1/2 at a flat free surface. Particles
   with s_i < threshold (default 0.9) are surface particles. Measured on lattices (2D h =
   1.0-1.2 dx, 3D h = 1.0-1.2 dx): the outermost layer has s = 0.49-0.85, the next >= 0.993.
2. Distance: a multi-source Dijkstra over the fluid neighbour graph with edge length
   |x_ij|, from every surface particle at distance dx / 2 (a surface particle sits half a
   spacing inside the surface). It stops at ``cutoff`` (l_max): farther particles get inf.
"""

from __future__ import annotations

import heapq
import math

import numpy as np

from lpsph._jit import njit
from lpsph.core.sph import density_summation


def volume_sum(x, nf, walls, consts, rho0, out):
    """s_i = sum_f (m / rho0) W_if + sum_b (Psi_b / rho0) W_ib [1]: the summation density
    (``sph.density_summation``, the same pairs and bundles) over rho0 [kg/m^3]."""
    density_summation(x, nf, walls, consts, out)
    out /= rho0


@njit
def _dijkstra(x, nf, is_surface, offset, cutoff, dist):
    """Multi-source Dijkstra over the fluid neighbour graph ``nf`` (edge length |x_ij| [m]):
    dist[i] [m] = offset + the shortest path from a surface particle, inf beyond cutoff."""
    nf_idx, nf_cnt = nf.idx, nf.cnt
    n = x.shape[0]
    for i in range(n):
        dist[i] = np.inf
    heap = [(0.0, np.int64(0))]
    heap.pop()
    for i in range(n):
        if is_surface[i]:
            dist[i] = offset
            heap.append((offset, np.int64(i)))
    heapq.heapify(heap)
    while len(heap) > 0:
        d, i = heapq.heappop(heap)
        if d > dist[i]:
            continue
        for k in range(nf_cnt[i]):
            j = nf_idx[i, k]
            if j == i:
                continue
            e0 = x[i, 0] - x[j, 0]
            e1 = x[i, 1] - x[j, 1]
            e2 = x[i, 2] - x[j, 2]
            nd = d + math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
            if nd < dist[j] and nd <= cutoff:
                dist[j] = nd
                heapq.heappush(heap, (nd, np.int64(j)))


def surface_flags(state, threshold: float) -> np.ndarray:
    f = state.fluid
    s = np.empty(state.n)
    volume_sum(state.x, state.nf, state.walls(), f.consts, f.rho0, s)
    return s < threshold


def surface_distance(state, threshold: float = 0.9, cutoff: float = math.inf) -> np.ndarray:
    """Distance [m] of every fluid particle to the free surface (inf beyond ``cutoff``),
    with the state's current neighbour lists."""
    flags = surface_flags(state, threshold)
    dist = np.empty(state.n)
    if state.n:
        _dijkstra(state.x, state.nf, flags, 0.5 * state.fluid.dx, float(cutoff), dist)
    return dist
