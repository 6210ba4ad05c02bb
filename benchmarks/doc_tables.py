"""The measured tables of the docs pages, rendered from their committed records.

    python benchmarks/doc_tables.py [--check] [PAGE ...]      (default: docs/floors.md)

A page holds each table between two markers that name its renderer and its record:

    <!-- table: bench_ab benchmarks/records/ab-DATE-A-B.jsonl -->
    | ... the table, as the renderer prints it ... |
    <!-- /table -->

Renderers: ``bench_ab`` (``benchmarks/bench_ab.py --render``: the fastest pass per tree),
``peers`` (``benchmarks/peers/run_peers.py --render``), ``peers_verification`` (the same
``--render`` of a verification record, a CSV), ``floors`` (``benchmarks/floor_probe.py
--render``), ``time_to_solution`` (``lpsph.studies.solution.summary_markdown`` of a
``time_to_solution`` record, a CSV). Without ``--check`` the blocks are rewritten in place
from their records; with it nothing is written and the exit status is 1 when a block differs
from what its record renders (tests/test_docs.py runs the check), 2 for a block whose renderer
or record does not exist.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # the repository root, for benchmarks.harness
    sys.path.insert(0, str(ROOT))
from benchmarks.harness import load_script  # noqa: E402

BLOCK = re.compile(r"(<!-- table: (\S+) (\S+) -->\n)(.*?)(<!-- /table -->)", re.S)
MODULES = {"bench_ab": "benchmarks/bench_ab.py", "peers": "benchmarks/peers/run_peers.py",
           "peers_verification": "benchmarks/peers/run_peers.py",
           "floors": "benchmarks/floor_probe.py",
           "time_to_solution": "lpsph/studies/solution.py"}


def _module(name: str):
    return load_script(ROOT / MODULES[name])


def render(kind: str, record: Path) -> str:
    """The table of ``record`` as the renderer ``kind`` prints it."""
    if kind not in MODULES:
        raise KeyError(f"unknown renderer {kind!r} (one of {', '.join(MODULES)})")
    if not record.is_file():
        raise FileNotFoundError(f"no record {record}")
    if kind == "time_to_solution":
        from lpsph.studies.solution import read_csv, summary_markdown

        return summary_markdown(read_csv(record)) + "\n"
    mod = _module(kind)
    if kind == "bench_ab":
        return mod.render(record)
    if kind == "peers_verification":
        return mod.render_verification(record) + "\n"
    rows = [json.loads(ln) for ln in record.read_text().splitlines() if ln.strip()]
    if kind == "peers":
        return mod.markdown(rows[1:], rows[0]["meta"]) + "\n"
    return mod.markdown(rows) + "\n"


def render_page(text: str) -> str:
    """``text`` with every table block rendered from its record."""
    def sub(m):
        return m.group(1) + render(m.group(2), ROOT / m.group(3)) + m.group(5)

    return BLOCK.sub(sub, text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pages", nargs="*", default=["docs/floors.md"])
    ap.add_argument("--check", action="store_true", help="write nothing; exit 1 on a stale table")
    a = ap.parse_args(argv)
    status = 0
    for page in a.pages:
        path = Path(page) if Path(page).is_absolute() else ROOT / page
        text = path.read_text()
        try:
            new = render_page(text)
        except (KeyError, FileNotFoundError) as e:
            print(f"Error: {page}: {e.args[0]}")
            return 2
        if new == text:
            continue
        if a.check:
            print(f"{page}: a table differs from its record (run: python benchmarks/doc_tables.py {page})")
            status = 1
        else:
            path.write_text(new)
            print(f"rewrote {page}")
    return status


if __name__ == "__main__":
    sys.exit(main())
