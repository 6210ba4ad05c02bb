"""Compare the run files of two results folders, run by run: is a change of the code
bit-identical on the same specs?

    python benchmarks/compare_runs.py RESULTS_A RESULTS_B [--record FILE]

Runs are matched by experiment and label (run ids change with the parameter set). Every data
variable is compared exactly (NaN equal to NaN), except the wall-clock ones (wall_time), and
so are status, steps, t_final and status_reason. Where two series differ, the first step they
differ at and whether the shorter one equals the start of the longer one are printed (a run
that a new check now stops early has the same steps up to there). A fresh numba compile and
a cached kernel can differ in the last bits (docs/validation.md): compare runs made on the
same cache state, e.g. both on an empty NUMBA_CACHE_DIR.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import xarray as xr

SKIP = {"wall_time"}  # [s] wall-clock per step
ATTRS = ("status", "steps", "t_final", "status_reason")


def runs_by_label(folder: Path) -> dict:
    """{(label, is a snapshot file): path} of one experiment folder."""
    out = {}
    for f in sorted(folder.glob("*.nc")):
        with xr.open_dataset(f) as ds:
            out[(str(ds.attrs.get("label")), f.name.endswith(".snapshots.nc"))] = f
    return out


def compare(fa: Path, fb: Path) -> list[str]:
    """What differs between two run files (empty: bit-identical)."""
    out, shorter = [], []
    with xr.open_dataset(fa) as a, xr.open_dataset(fb) as b:
        for v in a.data_vars:
            if v in SKIP:
                continue
            if v not in b:
                out.append(f"{v}: missing")
                continue
            x, y = a[v].values, b[v].values
            nan = x.dtype.kind == "f"
            if x.shape == y.shape and np.array_equal(x, y, equal_nan=nan):
                continue
            n = min(x.shape[0], y.shape[0]) if x.ndim and y.ndim else 0
            if x.shape != y.shape and n and np.array_equal(x[:n], y[:n], equal_nan=nan):
                shorter.append(n)  # one run stopped earlier, the same up to there
            else:
                out.append(f"{v} differs")
        if shorter:
            out.append(f"one run ends earlier; every series equal for its {min(shorter)} steps")
        for k in ATTRS:
            if str(a.attrs.get(k)) != str(b.attrs.get(k)):
                out.append(f"{k}: {a.attrs.get(k)} -> {b.attrs.get(k)}")
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a", type=Path, help="results folder A (its runs/ is read)")
    ap.add_argument("b", type=Path, help="results folder B")
    ap.add_argument("--record", default="", help="also write the lines here (markdown)")
    args = ap.parse_args()
    lines, n, differ = [], 0, 0
    for ea in sorted(p for p in (args.a / "runs").iterdir() if p.is_dir()):
        lb = runs_by_label(args.b / "runs" / ea.name) if (args.b / "runs" / ea.name).is_dir() else {}
        for key, fa in runs_by_label(ea).items():
            n += 1
            why = compare(fa, lb[key]) if key in lb else ["no such run in B"]
            if why:
                differ += 1
                lines.append(f"- {ea.name} / {key[0]}{' (snapshots)' if key[1] else ''}: "
                             + "; ".join(why))
    lines.append(f"{n} run files compared, {differ} differ")
    text = "\n".join(lines)
    print(text)
    if args.record:
        Path(args.record).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
