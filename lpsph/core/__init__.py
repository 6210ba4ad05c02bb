"""The numba core: SPH kernels, the uniform-grid neighbour search, the SPH operators
(density, forces, walls), the free-surface distance and the particle state.

Nothing here knows about solvers, runs or the pipeline.
"""
