"""The runs the published page draws on: for each spec, every run of its expansion matched to
its file by run id (or "not run", or "failed" with the sweep's failure record) and the files
of its folder the current spec does not produce, with each run's status and cost from its
file's attributes (``spec_runs``); the runs of ``lpsph validate``; the newest committed
record of a kind (``newest_record``); which variant (quick or full) the runs are."""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

CLAIM_SPECS = ("table1", "table2", "table2_3d")  # the specs the claims read
RECORD_DATE = re.compile(r"-(\d{4}-\d{2}-\d{2})-")
RECORD_TIME = re.compile(r"\d{4}-\d{2}-\d{2}[T ]\d{2}:\d{2}(:\d{2})?")
VERSION_ATTRS = (("lpsph", "lpsph_version"), ("numba", "numba_version"),
                 ("Python", "python_version"), ("NumPy", "numpy_version"))
RUN_COLUMNS = ("spec", "run_id", "label", "in_current_spec", "variant", "status", "reason",
               "n_fluid", "t_end_s", "t_final_s", "steps", "threads", "wall_s", "compile_s", "commit",
               "machine")


def record_time(path: Path) -> str:
    """The first date and time (``YYYY-MM-DD[T ]HH:MM[:SS]``) in the first 4 KB of a record,
    where its writer put when it was made (a header line, a JSON ``when``); '' if none."""
    try:
        with open(path, errors="replace") as fh:
            m = RECORD_TIME.search(fh.read(4096))
    except OSError:
        return ""
    return m.group(0).replace(" ", "T") if m else ""


def newest_record(records: Path, kind: str, suffix: str) -> Path | None:
    """The newest record ``KIND-...-<YYYY-MM-DD>-<commit>.SUFFIX`` in records: by the date in
    its name, then, among one day's records, by the time written in it (``record_time``),
    then by name; or None."""
    if not records.is_dir():
        return None
    found = []
    for p in records.glob(f"{kind}-*{suffix}"):
        m = RECORD_DATE.search(p.name)
        if m:
            found.append((m.group(1), record_time(p), p.name, p))
    return max(found)[3] if found else None


def _attrs(path: Path) -> dict | None:
    """The attributes of one run file (netCDF4, no data read), or None if unreadable."""
    try:
        import netCDF4

        with netCDF4.Dataset(path) as ds:
            return {k: ds.getncattr(k) for k in ds.ncattrs()}
    except Exception:  # a truncated or foreign file: listed as unreadable
        return None


def _run_files(d: Path) -> list[Path]:
    return [f for f in sorted(d.glob("*.nc")) if not f.name.endswith(".snapshots.nc")]


@dataclass
class SpecRuns:
    """The runs of one spec the page uses: each run of the spec's expansion with its file
    (or not run), and the files of the folder that are not in the current spec."""

    spec: str
    quick: bool = False
    spec_found: bool = True
    rows: list = field(default_factory=list)  # dicts, one per run

    @property
    def found(self) -> int:
        """Runs with a file (or a failure record)."""
        return sum(r["status"] != "not run" for r in self.rows)


def _row(spec: str, run_id: str, label: str, t_end, a: dict | None, in_spec: bool,
         failed: dict | None = None) -> dict:
    """One run's line of the cost table (a: its file's attributes, None: no file, {}: an
    unreadable file; failed: its failure record); "_versions" is not a column."""
    row = {"spec": spec, "run_id": run_id, "label": label,
           "in_current_spec": "yes" if in_spec else "no", "variant": "-", "status": "not run",
           "reason": "", "n_fluid": math.nan,
           "t_end_s": float(t_end) if t_end is not None else math.nan, "t_final_s": math.nan,
           "steps": math.nan, "threads": "", "wall_s": math.nan, "compile_s": math.nan,
           "commit": "", "machine": "",
           "_versions": {}}
    if failed is not None:
        row.update(status="failed", reason=str(failed.get("status_reason", "")))
        return row
    if a is None:
        return row
    if "status" not in a:
        row.update(status="unreadable", reason="not a readable lpsph run file")
        return row
    row.update(variant="quick" if int(a.get("quick", 0)) else "full", status=str(a["status"]),
               reason=str(a.get("status_reason", "")), n_fluid=int(a.get("n_fluid", 0)),
               t_end_s=float(a.get("t_end", row["t_end_s"])),
               t_final_s=float(a.get("t_final", math.nan)), steps=int(a.get("steps", 0)),
               threads=f"{a.get('threads', '')} ({a.get('threads_mode', '')})",
               wall_s=float(a.get("wall_seconds", math.nan)),
               compile_s=float(a.get("compile_seconds", math.nan)),
               commit=str(a.get("lpsph_commit", "")) or "not recorded",
               machine=str(a.get("machine", "")) or "not recorded",
               _versions={k: str(a[k]) for _, k in VERSION_ATTRS if a.get(k)})
    return row


def spec_runs(results: Path, spec: str, specs_dir: Path) -> SpecRuns:
    """Every run of SPECS_DIR/SPEC.toml (its full variant when any full run of it is in the
    results, as the tables choose, else the quick one) with its file's status and cost, then
    the files of the spec's folder that the current spec does not produce."""
    from lpsph.sweep.runner import failed_path
    from lpsph.sweep.spec import load_runs

    d = results / "runs" / spec
    files = {f.stem: (_attrs(f) or {}) for f in _run_files(d)} if d.is_dir() else {}
    quick = bool(files) and not any("status" in a and not int(a.get("quick", 0))
                                    for a in files.values())
    files = {k: a for k, a in files.items()
             if "status" not in a or bool(int(a.get("quick", 0))) == quick}
    out = SpecRuns(spec, quick)
    path = specs_dir / f"{spec}.toml"
    expected = load_runs(path, quick=quick) if path.is_file() else []
    out.spec_found = path.is_file()
    for rs in expected:
        failed = None
        fp = failed_path(d / f"{rs.run_id}.nc")
        if rs.run_id not in files and fp.is_file():
            try:
                failed = json.loads(fp.read_text())
            except (OSError, ValueError):
                failed = {"status_reason": "unreadable failure record"}
        out.rows.append(_row(spec, rs.run_id, rs.label, rs.config.get("t_end"),
                             files.get(rs.run_id), True, failed))
    ids = {rs.run_id for rs in expected}
    for k in sorted(set(files) - ids):
        out.rows.append(_row(spec, k, str(files[k].get("label", k)), None, files[k], False))
    return out


def validation_runs(results: Path) -> list[dict]:
    """The runs `lpsph validate` made (RESULTS/validation/runs/), for the cost table."""
    d = results / "validation" / "runs"
    rows = []
    for f in _run_files(d) if d.is_dir() else []:
        a = _attrs(f) or {}
        rows.append(_row("validation", f.stem, str(a.get("title", f.stem)), None, a, True))
    return rows


def variants_text(used: list[SpecRuns]) -> str:
    """Which variant the runs of used are: "no runs", "the full specs", or the specs run
    as quick variants (said in bold)."""
    ran = [s for s in used if s.found]
    quick = [s.spec for s in ran if s.quick]
    if not ran:
        return "no runs"
    if quick:
        return ("**quick variants** (short, coarse; the verdicts are indicative only) for "
                + ", ".join(quick) + ("; full specs for the others" if len(quick) < len(ran)
                                      else ""))
    return "the full specs"


def claims_variant(used: list[SpecRuns]) -> str:
    """The variant line of the claims: that of the specs the claims read (CLAIM_SPECS)."""
    return variants_text([s for s in used if s.spec in CLAIM_SPECS])
