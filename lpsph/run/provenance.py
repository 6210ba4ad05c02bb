"""Where a run is made: the source commit, the machine and the versions, stored in every run
file (``lpsph.run.simulate.run_attrs``, a sweep's failure records) and in benchmark records."""

from __future__ import annotations

import functools
import os
import platform
import subprocess
from pathlib import Path


def source_commit() -> str:
    """The short git commit of the source tree this package runs from ("+dirty" with local
    changes to tracked files), or "unknown" outside a git checkout."""
    here = Path(__file__).resolve().parent
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=here, capture_output=True,
                             text=True, timeout=10)
        if rev.returncode != 0:
            return "unknown"
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                               capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return rev.stdout.strip() + ("+dirty" if dirty else "")


@functools.cache
def provenance() -> dict:
    """Where a process's runs are made: ``lpsph_commit`` (``source_commit``), ``machine``
    (processor, CPU count, operating system), ``python_version`` and ``numpy_version``; once
    per process (the code a process runs is the code it imported)."""
    import numpy

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next((ln.split(":", 1)[1].strip() for ln in fh
                        if ln.startswith("model name")), cpu)
    except OSError:
        pass
    return {"lpsph_commit": source_commit(),
            "machine": f"{cpu}, {os.cpu_count()} CPUs, {platform.system()} {platform.machine()}",
            "python_version": platform.python_version(), "numpy_version": numpy.__version__}


def new_record_path(directory: Path | str, kind: str, suffix: str) -> Path:
    """``<directory>/<kind>-<date>-<commit><suffix>`` (today's date, ``source_commit``), with
    ``-2``, ``-3``, ... before the suffix where a record of that name exists already: a second
    record made at one commit on one day never replaces the first."""
    import time

    stem = Path(directory) / f"{kind}-{time.strftime('%Y-%m-%d')}-{source_commit()}"
    path = stem.with_name(stem.name + suffix)
    k = 2
    while path.exists():
        path = stem.with_name(f"{stem.name}-{k}{suffix}")
        k += 1
    return path


def write_record_csv(path: Path | str, header: dict, columns, rows) -> Path:
    """A record as CSV: each header item as a '# key: value' line first (a dict or list as
    JSON), then the rows under ``columns`` (a missing key empty); through a temporary file,
    so that an interrupted write leaves no half record."""
    import csv
    import json

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="") as fh:
        for k, v in header.items():
            fh.write(f"# {k}: {json.dumps(v) if isinstance(v, (dict, list)) else v}\n")
        w = csv.DictWriter(fh, fieldnames=list(columns), extrasaction="ignore")
        w.writeheader()
        w.writerows({k: r.get(k, "") for k in columns} for r in rows)
    tmp.replace(path)
    return path


def read_record_csv(path: Path | str) -> list[dict]:
    """The rows of a record written by ``write_record_csv`` (its comment lines skipped)."""
    import csv

    with open(path) as fh:
        return list(csv.DictReader(ln for ln in fh if not ln.startswith("#")))
