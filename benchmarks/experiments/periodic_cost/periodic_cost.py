"""What the periodic boundaries cost: the time per pair term with periodic axes against the
same box without them (docs/periodic.md).

    python benchmarks/experiments/periodic_cost/periodic_cost.py run [--resolution R]
        [--solver S ...] [--threads N ...] [--steps N] [--record DIR]
    python benchmarks/experiments/periodic_cost/periodic_cost.py page     (docs/periodic.md)

``run`` measures ``periodic_box_3d`` (a box of fluid at rest, no walls, no gravity) with
``periodic = xyz`` and ``periodic = none`` for each solver and thread count, ``--repeats``
times alternating, the fastest of each kept, every run in its own process
(``lpsph.studies.bench.run_isolated``: warm-up steps, then timed steps), and writes
``RECORD/periodic-cost-<date>-<commit>[-k].jsonl``. The pair terms are what the passes over the
neighbour lists evaluated (``Solver.count_pass``), so the figure compared is the step's wall
time over its pair terms [ns], which takes out that a box without periodic axes has fewer
pairs at its faces (its surface particles lack neighbours). The pressure phase's own figure
(``ns_per_pair_term_pressure``) is beside it. Goal: the periodic figure at most 1.1 times
the other.

``page`` renders the newest record into docs/periodic.md between ``<!-- table
periodic-cost -->`` and ``<!-- /table -->``.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
RECORDS = ROOT / "benchmarks" / "records"
PAGE = ROOT / "docs" / "periodic.md"
GOAL = 1.1  # [1] the periodic box's ns per pair term over the other's, at most
BLOCK = re.compile(r"(<!-- table periodic-cost -->\n)(.*?)(<!-- /table -->)", re.S)


def run(resolution: str, solvers, threads, steps: int, warmup: int, repeats: int,
        record: Path) -> Path:
    """Each configuration ``repeats`` times, the two boxes alternating, the fastest kept
    (the machine's noise only ever slows a run; ``repeats`` in each row)."""
    from lpsph.studies.bench import run_isolated, write_rows

    rows = []
    for solver in solvers:
        for th in threads:
            best: dict[str, dict] = {}
            for _ in range(repeats):
                for per in ("xyz", "none"):
                    r = run_isolated("periodic_box_3d", solver, th, resolution, steps, warmup,
                                     {"periodic": per})
                    r.update(periodic=per, repeats=repeats)
                    print(f"{solver} {th} thread(s) periodic={per}: {r.get('status')} "
                          f"{r.get('ms_per_step', float('nan')):.2f} ms/step", file=sys.stderr)
                    old = best.get(per)
                    if old is None or (r.get("status") == "complete" and (
                            old.get("status") != "complete"
                            or r["ms_per_step"] < old["ms_per_step"])):
                        best[per] = r
            rows += [best["xyz"], best["none"]]
    from lpsph.run.provenance import new_record_path

    record.mkdir(parents=True, exist_ok=True)
    return write_rows(rows, new_record_path(record, "periodic-cost", ".jsonl"))


def ns_per_pair(r: dict) -> float:
    """The step's wall time over its pair terms [ns] (nan without pair terms)."""
    terms = r.get("pair_terms_per_step") or 0.0
    return r["ms_per_step"] * 1e6 / terms if terms else float("nan")


def _search_ms(r: dict) -> float:
    """The neighbour-search phase per step [ms]."""
    return r.get("phase_seconds", {}).get("neighbors", float("nan")) * 1e3 / max(r["steps"], 1)


def markdown(rows: list[dict]) -> str:
    """One line per solver and thread count: both boxes' particles, pair terms per step, ms
    per step and ns per pair term (the step's and the pressure phase's), and the ratio."""
    head = ("| solver | threads | fluid particles | pair terms per step, xyz / none | "
            "ms per step, xyz / none | neighbour search ms per step, xyz / none | "
            "ns per pair term, xyz / none | "
            "pressure phase ns per pair term, xyz / none | ratio (goal <= 1.1) |")
    lines = [head, "|" + "---|" * 9]
    keys = []
    for r in rows:
        if (r["solver"], r["threads"]) not in keys:
            keys.append((r["solver"], r["threads"]))
    for solver, th in keys:
        grp = {r["periodic"]: r for r in rows if (r["solver"], r["threads"]) == (solver, th)}
        a, b = grp.get("xyz"), grp.get("none")
        if not (a and b and a["status"] == b["status"] == "complete"):
            st = " / ".join(f"{k}: {v['status']} {v.get('reason', '')}".strip()
                            for k, v in grp.items())
            lines.append(f"| {solver} | {th} | - | - | - | - | - | - | {st} |")
            continue
        ratio = ns_per_pair(a) / ns_per_pair(b)
        lines.append(
            f"| {solver} | {th} | {a['n_fluid']} | {a['pair_terms_per_step']:.4g} / "
            f"{b['pair_terms_per_step']:.4g} | {a['ms_per_step']:.2f} / {b['ms_per_step']:.2f} | "
            f"{_search_ms(a):.2f} / {_search_ms(b):.2f} | "
            f"{ns_per_pair(a):.2f} / {ns_per_pair(b):.2f} | "
            f"{a['ns_per_pair_term_pressure']:.2f} / {b['ns_per_pair_term_pressure']:.2f} | "
            f"{ratio:.3f} ({'met' if ratio <= GOAL else 'missed'}) |")
    return "\n".join(lines)


def newest(records: Path = RECORDS) -> Path | None:
    """The record measured last (by the date and time in its rows' environment: two records
    of one day differ only by their commits in their names)."""
    def when(p: Path) -> str:
        first = next((ln for ln in p.read_text().splitlines() if ln.strip()), "{}")
        return json.loads(first).get("environment", {}).get("date", "")

    found = sorted(records.glob("periodic-cost-*.jsonl"), key=lambda p: (when(p), p.name))
    return found[-1] if found else None


def render(path: Path) -> str:
    rows = [json.loads(ln) for ln in path.read_text().splitlines() if ln.strip()]
    env = rows[0].get("environment", {}) if rows else {}
    return (f"Record [{path.name}](../benchmarks/records/{path.name}) (commit "
            f"{env.get('commit', '?')}, {env.get('cpu_count', '?')} CPUs, numba "
            f"{env.get('numba', '?')}; resolution {rows[0]['resolution'] if rows else '?'}):\n\n"
            + markdown(rows) + "\n")


def render_page(text: str, records: Path = RECORDS) -> str:
    """``text`` with its periodic-cost block rendered from the newest record."""
    rec = newest(records)
    if rec is None:
        raise FileNotFoundError(f"no periodic-cost record in {records}")
    if not BLOCK.search(text):
        raise FileNotFoundError("no periodic-cost table block")
    return BLOCK.sub(lambda m: m.group(1) + render(rec) + m.group(3), text)


def page(path: Path = PAGE) -> int:
    try:
        path.write_text(render_page(path.read_text()))
    except FileNotFoundError as e:
        print(f"Error: {path}: {e}", file=sys.stderr)
        return 2
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--resolution", default="2.5", help="[1] resolution factor (default 2.5)")
    r.add_argument("--solver", action="append", help="solver (repeatable; default dfsph)")
    r.add_argument("--threads", type=int, action="append", help="threads (default 1)")
    r.add_argument("--steps", type=int, default=20, help="[steps] timed steps (default 20)")
    r.add_argument("--warmup", type=int, default=3, help="[steps] untimed steps (default 3)")
    r.add_argument("--repeats", type=int, default=3,
                   help="runs of each configuration, the fastest kept (default 3)")
    r.add_argument("--record", type=Path, default=RECORDS, help="record directory")
    sub.add_parser("page")
    a = ap.parse_args(argv)
    if a.cmd == "page":
        return page()
    print(run(a.resolution, a.solver or ["dfsph"], a.threads or [1], a.steps, a.warmup,
              a.repeats, a.record))
    return 0


if __name__ == "__main__":
    sys.exit(main())
