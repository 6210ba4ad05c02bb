"""Thread counts on a quiet and on a busy machine: the wall time of whole runs with 1 thread,
all threads, and ``--threads auto`` (docs/benchmarks.md, Threads).

    .venv/bin/python benchmarks/experiments/threads/threads.py [--t-end 0.3] [--solver wcsph --solver pcisph]

For each solver the same `lpsph run dam_break_2d` runs with each thread setting, first on
the machine as it is ("quiet"), then with one core kept busy by another process (``yes >
/dev/null``, "busy"), each in a fresh process. The wall time is the run's ``wall_seconds``
(numba compilation excluded: the first, untimed run of each solver warms the cache). Writes
benchmarks/records/threads-<date>-<commit>.jsonl and prints a markdown table with the ratio
of each setting to 1 thread in the same condition.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
RECORDS = HERE.parents[1] / "records"
LPSPH = [sys.executable, "-m", "lpsph.cli.main"]


def run(solver: str, threads: str, t_end: float, out: Path) -> dict:
    cmd = [*LPSPH, "-q", "run", "dam_break_2d", "--solver", solver, "--t-end", str(t_end),
           "--threads", threads, "--out", str(out), "--overwrite"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode not in (0, 3):
        return {"status": "failed", "reason": (p.stderr.strip().splitlines() or ["?"])[-1]}
    import xarray as xr

    with xr.open_dataset(out) as ds:
        a = ds.attrs
        used = sorted({int(x) for x in ds["threads"].values}) if "threads" in ds else []
        return {"status": a["status"], "wall_seconds": float(a["wall_seconds"]),
                "steps": int(a["steps"]), "threads_used": used}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--solver", action="append", default=None,
                    help="solver (repeatable; default: wcsph and pcisph)")
    ap.add_argument("--t-end", type=float, default=0.3, help="[s] simulated time (default 0.3)")
    a = ap.parse_args()
    solvers = a.solver or ["wcsph", "pcisph"]
    most = os.cpu_count() or 1
    settings = ["1", str(most), "auto"]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run.nc"
        for s in solvers:
            run(s, "1", 0.01, out)  # compile / load the kernels
        for condition in ("quiet", "busy"):
            hog = subprocess.Popen(["yes"], stdout=subprocess.DEVNULL) if condition == "busy" else None
            try:
                for s in solvers:
                    for th in settings:
                        r = run(s, th, a.t_end, out)
                        rows.append({"condition": condition, "solver": s, "threads": th, **r})
                        print(json.dumps(rows[-1]), flush=True)
            finally:
                if hog is not None:
                    hog.kill()
                    hog.wait()
    base = {(r["condition"], r["solver"]): r.get("wall_seconds") for r in rows if r["threads"] == "1"}
    for r in rows:
        b = base.get((r["condition"], r["solver"]))
        r["ratio_to_1_thread"] = (r["wall_seconds"] / b) if b and r.get("wall_seconds") else None
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=HERE, capture_output=True,
                            text=True).stdout.strip() or "unknown"
    day = datetime.date.today().isoformat()
    meta = {"study": "threads", "date": day, "commit": commit, "cpu_count": most,
            "machine": platform.machine(), "python": platform.python_version(),
            "t_end": a.t_end, "scene": "dam_break_2d"}
    path = RECORDS / f"threads-{day}-{commit}.jsonl"
    path.write_text("".join(json.dumps(x) + "\n" for x in [{"meta": meta}, *rows]))
    print(render(path))
    print(f"record: {path}")
    return 0


def render(path: Path) -> str:
    """The record as a markdown table."""
    lines = [json.loads(x) for x in Path(path).read_text().splitlines() if x.strip()]
    meta, rows = lines[0]["meta"], lines[1:]
    out = [f"`{Path(path).name}`: commit {meta['commit']}, {meta['date']}, {meta['cpu_count']} "
           f"CPUs, {meta['scene']} for {meta['t_end']} s", "",
           "| condition | solver | threads | status | wall [s] | / 1 thread | counts used |",
           "|---|---|---|---|---|---|---|"]
    for r in rows:
        ratio = f"{r['ratio_to_1_thread']:.2f}" if r.get("ratio_to_1_thread") else "-"
        wall = f"{r['wall_seconds']:.1f}" if r.get("wall_seconds") is not None else "-"
        out.append(f"| {r['condition']} | {r['solver']} | {r['threads']} | {r['status']} | {wall} | "
                   f"{ratio} | {','.join(map(str, r.get('threads_used', [])))} |")
    return "\n".join(out)


if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[1] == "render":
        print(render(Path(sys.argv[2])))
        sys.exit(0)
    sys.exit(main())
