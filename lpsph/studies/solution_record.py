"""The record side of `lpsph bench --to-solution` (lpsph.studies.solution): the CSV record
(its columns, the settings in its header), its markdown table, and the summary that sets
SPlisHSPlasH's run beside ours at the matched eta (docs/time-to-solution.md)."""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

import numpy as np

COLUMNS = ("case", "solver", "threads", "code", "role", "status", "reason", "eta",
           "max_error_pct", "dt_max_s", "t_end_s", "t_final_s", "wall_s", "steps", "dt_mean_s", "dt_min_s",
           "dt_limits", "iterations_mean", "iterations_divergence_mean", "error_mean_pct",
           "error_max_mean_pct", "error_max_pct", "own_error_mean_pct", "own_error_max_mean_pct",
           "samples", "n_fluid", "n_boundary", "init_s", "version")


def lpsph_version() -> str:
    from lpsph.run.provenance import source_commit

    try:
        from importlib.metadata import version
        ver = version("lpsph")
    except Exception:  # noqa: BLE001 - not installed: the source tree only
        ver = "?"
    return f"{ver} ({source_commit()})"


def write_csv(rows: list[dict], path: Path | str, settings: dict) -> Path:
    """The rows as CSV (COLUMNS), with the machine, the versions and both codes' settings in
    '#' comment lines first; through a temporary file."""
    import numba

    from lpsph.run.provenance import source_commit, write_record_csv

    head = {"generated_by": "lpsph bench --to-solution", "commit": source_commit(),
            "date": time.strftime("%Y-%m-%dT%H:%M:%S"), "host": platform.node(),
            "cpu_count": os.cpu_count(), "python": platform.python_version(),
            "numba": numba.__version__, "numpy": np.__version__,
            "lpsph_version": lpsph_version(),
            "splishsplash_version": next((r["version"] for r in rows
                                  if r["code"] == "splishsplash" and r["version"]), "not run")}
    return write_record_csv(path, {**head, **settings}, COLUMNS, rows)


def record_path(directory: Path | str) -> Path:
    """``<directory>/time_to_solution-<date>-<commit>[-k].csv``, a name no record has yet
    (``provenance.new_record_path``)."""
    from lpsph.run.provenance import new_record_path

    return new_record_path(directory, "time_to_solution", ".csv")


def read_csv(path: Path | str) -> list[dict]:
    """The rows of a record written by ``write_csv`` (its comment lines skipped)."""
    from lpsph.run.provenance import read_record_csv

    return read_record_csv(path)


def read_settings(path: Path | str) -> dict:
    """The '# key: value' header of a record written by ``write_csv`` (a JSON value parsed)."""
    out = {}
    with open(path) as fh:
        for ln in fh:
            if not ln.startswith("#"):
                break
            key, _, value = ln[1:].strip().partition(": ")
            try:
                out[key] = json.loads(value) if value.startswith("{") else value
            except ValueError:
                out[key] = value
    return out


def matched_on(settings: dict) -> str:
    """What ours was matched on in a record (its header's ``lpsph.match_error``): ``eta``,
    ``dt``, or ``none`` (one run of ours at the given settings)."""
    ours = settings.get("lpsph")
    return str(ours.get("match_error") or "none") if isinstance(ours, dict) else "none"


def _f(v, spec=".3g"):
    try:
        return format(float(v), spec)
    except (TypeError, ValueError):
        return "-"


def markdown(rows: list[dict]) -> str:
    head = ("| case | solver | threads | code | role | status | eta / maxError [%] | "
            "dt max [s] | wall [s] | steps | dt mean [s] | dt min [s] | dt limits | iterations | "
            "error mean [%] | error max, time mean [%] | error max [%] | "
            "own error mean / max [%] |")
    lines = [head, "|" + "---|" * 18]
    for r in rows:
        tol = _f(r["eta"]) if r["code"] == "lpsph" else _f(r["max_error_pct"])
        st = r["status"] + (f": {r['reason']}" if r["reason"] else "")
        lines.append(
            f"| {r['case']} | {r['solver']} | {r['threads']} | {r['code']} | {r['role']} | {st} | "
            f"{tol} | {_f(r['dt_max_s'])} | {_f(r['wall_s'])} | {r['steps'] or '-'} | {_f(r['dt_mean_s'])} | "
            f"{_f(r['dt_min_s'])} | {r['dt_limits'] or '-'} | {_f(r['iterations_mean'])} | "
            f"{_f(r['error_mean_pct'])} | {_f(r['error_max_mean_pct'])} | "
            f"{_f(r['error_max_pct'])} | {_f(r['own_error_mean_pct'])} / "
            f"{_f(r['own_error_max_mean_pct'])} |")
    return "\n".join(lines)


SUMMARY_COLUMNS = ("case", "solver", "threads", "SPlisHSPlasH wall [s]", "lpsph wall [s]",
                   "wall ratio (lpsph / SPlisHSPlasH)", "steps (SPlisHSPlasH / lpsph)",
                   "dt mean [s] (SPlisHSPlasH / lpsph)",
                   "iterations (SPlisHSPlasH / lpsph)",
                   "measured error mean [%] (SPlisHSPlasH / lpsph, lpsph's eta and dt max)")


def _done(r: dict | None) -> bool:
    return r is not None and r["status"] == "complete"


def _wall(r: dict | None) -> str:
    if r is None:
        return "not run"
    return _f(r["wall_s"]) if _done(r) else r["status"]


def _pair(them: dict | None, us: dict | None, key: str, spec: str = ".3g") -> str:
    return " / ".join(_f(r[key], spec) if _done(r) else "-" for r in (them, us))


def summary(rows: list[dict]) -> list[dict]:
    """One row per (case, solver, thread count): SPlisHSPlasH's run beside ours at the matched
    eta or dt (role ``matched``, else ``run``), the wall ratio lpsph / SPlisHSPlasH where both
    completed (otherwise each status, never a ratio of a failed run)."""
    keys = []
    for r in rows:
        k = (r["case"], r["solver"], str(r["threads"]))
        if k not in keys:
            keys.append(k)
    out = []
    for k in keys:
        grp = [r for r in rows if (r["case"], r["solver"], str(r["threads"])) == k]
        them = next((r for r in grp if r["code"] == "splishsplash"), None)
        us = next((r for r in grp if r["code"] == "lpsph" and r["role"] == "matched"),
                  next((r for r in grp if r["code"] == "lpsph" and r["role"] == "run"), None))

        both = _done(them) and _done(us)
        ratio = _f(float(us["wall_s"]) / float(them["wall_s"]), ".2f") if both else "-"
        err = _pair(them, us, "error_mean_pct")
        if _done(us):
            dt = f", dt max {_f(us['dt_max_s'])} s" if us.get("dt_max_s") else ""
            err += f" (eta {_f(us['eta'])}{dt})"
        out.append(dict(zip(SUMMARY_COLUMNS, (
            *k, _wall(them), _wall(us), ratio, _pair(them, us, "steps", ".0f"),
            _pair(them, us, "dt_mean_s"), _pair(them, us, "iterations_mean"), err), strict=True)))
    return out


def newest_rows(directory: Path | str) -> list[tuple[Path, list[dict]]]:
    """The committed records of ``directory`` (``time_to_solution-<date>-<commit>.csv``) that
    hold the newest rows of some (case, solver, what ours was matched on: ``matched_on``):
    for each, the record written last wins (the date and time in its header, else the date
    in its name). A solver matched on eta and on dt keeps a record of each. Returns
    [(record, its rows for those keys)], oldest first; [] without records."""
    import re

    found = []
    for p in Path(directory).glob("time_to_solution-*.csv"):
        m = re.search(r"-(\d{4}-\d{2}-\d{2})-", p.name)
        if m and not p.name.startswith("time_to_solution-quick"):
            settings = read_settings(p)
            found.append((str(settings.get("date") or m.group(1)), p.name, p,
                          matched_on(settings)))
    found.sort()
    best: dict[tuple, Path] = {}
    for _, _, p, route in found:
        for r in read_csv(p):
            best[(r["case"], r["solver"], route)] = p
    out = []
    for _, _, p, route in found:
        keep = [r for r in read_csv(p) if best.get((r["case"], r["solver"], route)) == p]
        if keep:
            out.append((p, keep))
    return out


def summary_markdown(rows: list[dict]) -> str:
    """``summary`` as a markdown table."""
    lines = ["| " + " | ".join(SUMMARY_COLUMNS) + " |", "|" + "---|" * len(SUMMARY_COLUMNS)]
    lines += ["| " + " | ".join(str(v) for v in r.values()) + " |" for r in summary(rows)]
    return "\n".join(lines)
