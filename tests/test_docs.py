"""The docs pages: docs/robustness.md's tables are what
`benchmarks/experiments/robustness/robustness.py page` renders from the committed records, the
renderer shows the rows and columns it is told, and every page stays short enough to read
(README.md has its own limit)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # the repository root, for benchmarks.harness
    sys.path.insert(0, str(ROOT))
from benchmarks.harness import load_script  # noqa: E402

EXPERIMENTS = ROOT / "benchmarks" / "experiments"
PAGE = ROOT / "docs" / "robustness.md"


rb = load_script(EXPERIMENTS / "robustness" / "robustness.py")


def test_robustness_page_tables_equal_their_records():
    text = PAGE.read_text()
    assert rb.render_page(text) == text, "run: python benchmarks/experiments/robustness/robustness.py page"
    for name, t in rb.PAGE_TABLES.items():
        assert f"<!-- table {name} -->\nRecord: `{t.record}`" in text
        assert (rb.RECORDS / t.record).is_file()


def _record(tmp_path: Path) -> Path:
    rec = tmp_path / "robustness-summary-x-2026-01-01-abc1234.jsonl"
    meta = {"meta": {"study": "summary", "args": {"records": [
        "results/runs/table1/a.nc", "results/runs/fig6/b.nc", "/tmp/elsewhere/c.nc"]}}}
    rows = [
        {"file": "a.nc", "label": "LPSPH lmax=h", "status": "diverged", "t_final": 0.0123456,
         "lost": 3, "reason": "step 5, t = 0.0123 s: density error 1.2 above max_density_error 0.5"},
        {"file": "b.nc", "label": "", "status": "complete", "t_final": 0.002, "lost": 0,
         "reason": ""},
        {"file": "c.nc", "label": "", "status": "complete", "t_final": 4.0, "lost": float("nan"),
         "reason": ""},
    ]
    rec.write_text("\n".join(json.dumps(x) for x in [meta, *rows]) + "\n")
    return rec


def test_render_page_picks_rows_columns_and_reasons(tmp_path):
    rec = _record(tmp_path)
    tables = {"t1": rb.PageTable(rec.name, ("spec", "run", "status", "t_final", "lost"),
                                 (("spec", ("table1", "")),), notes=True)}
    page = "intro\n<!-- table t1 -->\nan old table\n<!-- end table -->\nend\n"
    out = rb.render_page(page, tables, tmp_path)
    assert out == (
        "intro\n<!-- table t1 -->\n"
        f"Record: `{rec.name}`\n\n"
        "| spec | run | status | t_final | lost |\n"
        "|---|---|---|---|---|\n"
        "| table1 | LPSPH lmax=h | diverged | 0.0123 | 3 |\n"
        "|  | c.nc | complete | 4 | nan |\n\n"
        "- LPSPH lmax=h: density error 1.2 above max_density_error 0.5\n"
        "<!-- end table -->\nend\n")
    assert rb.render_page(out, tables, tmp_path) == out  # a rendered page is its own fixed point


@pytest.mark.parametrize("page, message", [
    ("<!-- table t9 -->\n<!-- end table -->\n", "does not define"),
    ("no tables\n", "lacks the tables t1"),
    ("<!-- table t1 -->\nrows\n", "has no '<!-- end table -->'"),
    ("<!-- table t1 -->\n<!-- end table -->\n<!-- table t1 -->\n<!-- end table -->\n", "twice"),
])
def test_render_page_refuses_a_page_that_does_not_match_the_tables(tmp_path, page, message):
    tables = {"t1": rb.PageTable(_record(tmp_path).name, ("status",))}
    with pytest.raises(SystemExit, match=message):
        rb.render_page(page, tables, tmp_path)


def test_render_table_refuses_a_missing_record_or_column(tmp_path):
    rec = _record(tmp_path)
    with pytest.raises(SystemExit, match="not found"):
        rb.render_table(rb.PageTable("robustness-none.jsonl", ("status",)), tmp_path)
    with pytest.raises(SystemExit, match="no column iterations"):
        rb.render_table(rb.PageTable(rec.name, ("status", "iterations")), tmp_path)
    with pytest.raises(SystemExit, match="no row"):
        rb.render_table(rb.PageTable(rec.name, ("status",), (("spec", ("fig9",)),)), tmp_path)


def test_page_check_finds_a_stale_table_and_page_rewrites_it(tmp_path, capsys):
    text = PAGE.read_text()
    row = next(ln for ln in text.splitlines() if ln.startswith("| dam_break_2d_pcisph | akinci"))
    stale = tmp_path / "robustness.md"
    stale.write_text(text.replace(row, row.replace("| complete |", "| diverged |", 1)))
    assert stale.read_text() != text
    assert rb.main(["page", "--check", "--page", str(stale)]) == 1
    assert stale.read_text() != text  # --check writes nothing
    assert rb.main(["page", "--page", str(stale)]) == 0
    assert stale.read_text() == text
    assert rb.main(["page", "--check", "--page", str(stale)]) == 0
    capsys.readouterr()


def test_iisph_dfsph_page_table_equals_its_record():
    """docs/iisph-dfsph.md's table is what
    `benchmarks/experiments/iisph_dfsph_options/iisph_dfsph_options.py page` renders from its
    committed record, and the record holds both stop densities and both relaxations."""
    mod = load_script(EXPERIMENTS / "iisph_dfsph_options" / "iisph_dfsph_options.py")
    text = (ROOT / "docs" / "iisph-dfsph.md").read_text()
    assert mod.render_page(text) == text, \
        "run: python benchmarks/experiments/iisph_dfsph_options/iisph_dfsph_options.py page"
    rows = [json.loads(ln) for ln in (mod.RECORDS / mod.PAGE_RECORD).read_text().splitlines()]
    assert {r["stop_density"] for r in rows} == {"predicted", "measured"}
    assert {r.get("dfsph_relaxation") for r in rows if r["solver"] == "dfsph"} == {0.5, 1.0}


def _doc_tables():
    return load_script(ROOT / "benchmarks" / "doc_tables.py")


@pytest.mark.parametrize("page", ["floors.md", "benchmarks.md", "peers-verification.md",
                                  "time-to-solution.md"])
def test_record_tables_equal_their_records(page):
    """Every table block of the page is what `benchmarks/doc_tables.py` renders from the
    record its marker names (each page holds at least one)."""
    mod = _doc_tables()
    text = (ROOT / "docs" / page).read_text()
    assert mod.BLOCK.search(text), f"no table block in {page}"
    assert mod.render_page(text) == text, f"run: python benchmarks/doc_tables.py docs/{page}"


def test_doc_tables_rewrites_a_stale_block_and_refuses_a_missing_record(tmp_path, capsys):
    mod = _doc_tables()
    rec = "benchmarks/records/ab-2026-12-18-0cc58ef-277c796-9e28060.jsonl"
    page = tmp_path / "p.md"
    page.write_text(f"x\n<!-- table: bench_ab {rec} -->\n| stale |\n<!-- /table -->\ny\n")
    assert mod.main(["--check", str(page)]) == 1
    assert mod.main([str(page)]) == 0
    assert "| stale |" not in page.read_text() and "0cc58ef" in page.read_text()
    assert mod.main(["--check", str(page)]) == 0
    page.write_text("<!-- table: bench_ab benchmarks/records/none.jsonl -->\n<!-- /table -->\n")
    assert mod.main(["--check", str(page)]) == 2
    page.write_text(f"<!-- table: nosuch {rec} -->\n<!-- /table -->\n")
    assert mod.main(["--check", str(page)]) == 2
    capsys.readouterr()


def test_docs_pages_stay_short():
    """Every page under 30 KB; the robustness page, a summary of its records, about 20 KB."""
    sizes = {p.name: len(p.read_bytes()) for p in (ROOT / "docs").glob("*.md")}
    assert sizes and all(n < 30_000 for n in sizes.values()), sizes
    assert sizes["robustness.md"] <= 21_000, sizes["robustness.md"]


def test_readme_stays_a_short_user_guide():
    """README.md, the user guide, at most 15 KB (the claims block `lpsph publish` writes
    included); methods and references live in docs/."""
    assert len((ROOT / "README.md").read_bytes()) <= 15_000


def test_periodic_cost_table_gives_the_ratio_per_pair_term_and_no_ratio_of_a_failed_run():
    mod = load_script(EXPERIMENTS / "periodic_cost" / "periodic_cost.py")
    base = {"solver": "dfsph", "threads": 1, "n_fluid": 1000, "status": "complete",
            "ns_per_pair_term_pressure": 2.0, "steps": 10, "phase_seconds": {"neighbors": 0.05}}
    rows = [dict(base, periodic="xyz", ms_per_step=11.9, pair_terms_per_step=1.2e6),
            dict(base, periodic="none", ms_per_step=10.0, pair_terms_per_step=1.1e6),
            dict(base, threads=2, periodic="xyz", status="failed", reason="timed out"),
            dict(base, threads=2, periodic="none", ms_per_step=6.0, pair_terms_per_step=1.1e6)]
    lines = mod.markdown(rows).splitlines()
    assert "| 9.92 / 9.09 |" in lines[2] and "1.091 (met)" in lines[2]
    assert "xyz: failed timed out" in lines[3] and "(met)" not in lines[3]
    text = (ROOT / "docs" / "periodic.md").read_text()
    assert mod.render_page(text) == text, \
        "run: python benchmarks/experiments/periodic_cost/periodic_cost.py page"
