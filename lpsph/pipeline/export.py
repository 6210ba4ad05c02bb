"""Export particle snapshots to VTK for ParaView: one VTU (vertex cells) per frame and a .pvd
time-series collection named after the snapshot stem (runs/drop.snapshots.nc -> drop.pvd).

Particles removed from the run (NaN in the snapshot) are left out of a frame; the point array
``particle_id`` keeps each particle's original index. 2D positions get z = 0. The walls go to
``<stem>_boundary.vtu`` once (not part of the time series).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from lpsph import LpsphError
from lpsph.run.snapshots import open_snapshots, snapshot_stem

POINT_FIELDS = ("velocity", "density", "pressure", "density_error", "local_radius")


def _pad3(a: np.ndarray) -> np.ndarray:
    out = np.zeros((a.shape[0], 3), dtype=np.float64)
    out[:, : a.shape[1]] = a
    return out


def _mesh(points: np.ndarray, point_data: dict):
    import meshio

    cells = [("vertex", np.arange(points.shape[0], dtype=np.int64)[:, None])]
    return meshio.Mesh(points, cells, point_data=point_data)


def export_vtk(snapshots: Path | str, outdir: Path | str) -> list[Path]:
    """Write one VTU per frame and ``<stem>.pvd``; returns the written paths (pvd last)."""
    snapshots = Path(snapshots)
    outdir = Path(outdir)
    stem = snapshot_stem(snapshots)
    ds = open_snapshots(snapshots)
    try:
        outdir.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        ds.close()
        raise LpsphError(f"cannot create {outdir}: {e.strerror or e}") from None
    written = []
    try:
        times = ds.time.values.astype(np.float64)
        fields = [f for f in POINT_FIELDS if f in ds]
        for k in range(times.size):
            fr = ds.isel(frame=k)
            x = fr.position.values.astype(np.float64)
            ok = np.isfinite(x).all(axis=1)
            pd = {"particle_id": np.flatnonzero(ok).astype(np.int64)}
            for f in fields:
                a = fr[f].values[ok].astype(np.float64)
                pd[f] = _pad3(a) if a.ndim == 2 else a
            path = outdir / f"{stem}_{k:05d}.vtu"
            _mesh(_pad3(x[ok]), pd).write(path)
            written.append(path)
        if "boundary_position" in ds and ds.sizes.get("boundary", 0):
            xb = _pad3(ds.boundary_position.values.astype(np.float64))
            path = outdir / f"{stem}_boundary.vtu"
            _mesh(xb, {}).write(path)
            written.append(path)
    finally:
        ds.close()
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    coll = ET.SubElement(root, "Collection")
    for t, path in zip(times, written, strict=False):
        ET.SubElement(coll, "DataSet", timestep=repr(float(t)), group="", part="0",
                      file=path.name)
    pvd = outdir / f"{stem}.pvd"
    tmp = pvd.with_name(pvd.name + ".tmp")
    ET.ElementTree(root).write(tmp, xml_declaration=True, encoding="utf-8")
    os.replace(tmp, pvd)
    written.append(pvd)
    return written
