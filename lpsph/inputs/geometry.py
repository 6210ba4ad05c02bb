"""Particle geometry of the scenes: cell-centred lattices and the layers of wall particles
around a box (lpsph.inputs.scenes builds its scenes from them; lpsph.studies.stress too)."""

from __future__ import annotations

import math

import numpy as np


def lattice(lo, counts, dx) -> np.ndarray:
    """Cell-centred lattice points lo + (i + 1/2) dx, i < counts, in len(lo) dimensions."""
    axes = [lo[k] + (np.arange(counts[k]) + 0.5) * dx for k in range(len(lo))]
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1)


def wall_layers(h_over_dx: float, model: str) -> int:
    """Boundary layers: ``filled`` uses the layers that fill the kernel support seen from the
    first fluid row (layer k sits k dx from it; W vanishes at 2h) and one more behind them;
    ``akinci`` one.

    The spare layer does nothing to a fluid that stays inside (it is beyond the support of
    every fluid particle in front of the first layer), but a particle pushed past the first
    layer still has a wall behind it: with none, the wall's pressure force pushes it out.
    Measured: 3D water drop at 14k particles (h = dx: one layer fills the support), 1.5 s,
    particles out through the walls with one layer -> two: LPSPH lmax 0 25 -> 0, WCSPH
    alpha 0.02 20 -> 0; 2D dam break (h = 1.2 dx), LPSPH lmax 2h, 1.2 s, particles past the
    first layer with two layers -> three: 7 -> 1 (docs/robustness.md)."""
    if model == "akinci":
        return 1
    return int(math.ceil(2.0 * h_over_dx - 1e-9))


def box_walls(lo, counts, dx, wall_height_cells, layers=1, lid=False) -> np.ndarray:
    """Boundary particles in ``layers`` layers around a box of counts[k] cells of size dx
    from lo, at the cell centres just outside the box (indices -layers..-1 and
    counts[k]..counts[k]+layers-1, corners filled). The side walls rise wall_height_cells
    cells above the floor (axis 1 is up); no lid unless asked.
    """
    dim = len(lo)
    ranges = []
    for k in range(dim):
        top = wall_height_cells if k == 1 else counts[k]
        extra = layers if (k != 1 or lid) else 0
        ranges.append(np.arange(-layers, top + extra))
    mesh = np.meshgrid(*ranges, indexing="ij")
    idx = np.stack([m.ravel() for m in mesh], axis=1)
    on = np.zeros(idx.shape[0], bool)
    for k in range(dim):
        hi = wall_height_cells if k == 1 else counts[k]
        on |= idx[:, k] < 0
        if k != 1 or lid:
            on |= idx[:, k] >= hi
    idx = idx[on]
    return np.asarray(lo)[None, :] + (idx + 0.5) * dx
