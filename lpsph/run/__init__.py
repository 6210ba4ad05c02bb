"""One simulation: the parameter table, the scenes, the time loop (``simulate``), probes, the
NetCDF recorder, particle snapshots and checkpoints.
"""
