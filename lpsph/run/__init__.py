"""One simulation: the time loop (``simulate``), probes, the NetCDF recorder, particle
snapshots, checkpoints and the thread tuner.
"""
