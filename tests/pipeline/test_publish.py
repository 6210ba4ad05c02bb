"""`lpsph publish`: the published page from a small results folder (tiny runs of small specs,
made once per pytest run: tests/pipeline/published.py; synthetic validation outputs; copies
of the committed records), its structure, "not run" for the specs without runs, the CSVs and
figures beside it and their limits, the same bytes on a second publish except the date, the
README's claims block, and the errors."""

import datetime
import io
import re
import shutil
import subprocess
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner
from lpsph.cli.main import cli, main

from lpsph import LpsphError
from lpsph.pipeline import publish as pub
from lpsph.pipeline.figures import FIGURES
from lpsph.pipeline.markdown import Page
from lpsph.pipeline.tables import table1, table2, to_markdown
from lpsph.sweep.spec import provenance
from tests.pipeline.published import ROOT, big_png, publish_world


@pytest.fixture
def world(published_world):
    return published_world


@pytest.fixture
def page(published_page):
    return published_page


def _text(page: Path, name: str = "README") -> str:
    """The text of the article (README.md) or of one of its appendix pages (NAME.md)."""
    return (page / f"{name}.md").read_text()


def _all_text(page: Path) -> str:
    return "\n".join(_text(page, n) for n in ("README", *(a for a, _ in pub.APPENDICES)))


def _sections(text: str) -> list[str]:
    return [ln for ln in text.splitlines() if ln.startswith("#")]


def _section(text: str, heading: str) -> str:
    """The text under one heading, to the next heading of the same or a higher level."""
    level = len(heading) - len(heading.lstrip("#"))
    lines = text.splitlines()
    i = lines.index(heading)
    out = []
    for ln in lines[i + 1:]:
        if ln.startswith("#") and len(ln) - len(ln.lstrip("#")) <= level:
            break
        out.append(ln)
    return "\n".join(out)


PAGE_HEADINGS = {
    "README": ("## Abstract", "## Summary", "## Departures from the paper",
               "## How sure are we", "## Figures", "## Appendices"),
    "runs": ("## Where the runs were made", "## The runs, spec by spec",
             "## What each run cost"),
    "tables": ("## The paper's claims in full",
               "## Table 1: density error against lmax (2D dam break)",
               "## Table 2: dam_break_2d", "## Table 2: water_drop_3d"),
    "figures": ("## Figures 2 to 9",
                *[f"### Fig. {n[3:]}" for n in FIGURES if n in pub.figure_statements()],
                "### Further figure `fig5_2d`"),
    "readings": ("## How the verdicts depend on the reading",
                 "### Is each reading defensible from the paper's text?"),
    "validation": ("## Validation", "### Hydrostatic pressure", "### Resolution study"),
    "performance": ("## Performance", "### Run time against density error (Pareto)",
                    "### Peers: PySPH and SPlisHSPlasH side by side"),
}


def test_every_section_is_there(page):
    assert set(PAGE_HEADINGS) == {"README", *(a for a, _ in pub.APPENDICES)}
    for name, heads in PAGE_HEADINGS.items():
        got = _sections(_text(page, name))
        for h in heads:
            assert h in got, (name, h)
        assert _text(page, name).startswith(pub.PAGE_MARK), name
    text = _text(page)
    # the article's order: abstract, summary, departures, how sure, figures, appendices
    order = [text.index(h + "\n") for h in PAGE_HEADINGS["README"]]
    assert order == sorted(order)


def test_missing_specs_are_marked_not_run(page):
    text = _text(page, "figures")
    for fig, spec in (("3", "fig3"), ("5", "fig5"), ("6", "fig6"), ("7", "fig7"),
                      ("8", "fig8"), ("9", "fig9")):
        assert f"**not run**: no runs of `experiments/{spec}.toml`" in \
            _section(text, f"### Fig. {fig}"), fig
    tables = _text(page, "tables")
    assert "**not run**" in _section(tables, "## Table 2: water_drop_3d")
    assert "**not run**" not in _section(tables, "## Table 2: dam_break_2d")
    assert "**not run**" in _section(_text(page, "validation"), "### Resolution study")
    assert "`experiments/readings_3d.toml`" in _section(
        _text(page, "readings"), "## How the verdicts depend on the reading")
    specs = pd.read_csv(page / "specs.csv", comment="#").set_index("spec")
    for spec in ("table2_3d", "fig3", "fig5", "readings_3d", "pareto", "pareto_3d"):
        assert specs.loc[spec, "state"] == "not run", spec
    assert specs.loc["fig5", "runs_in_spec"] == 2 and specs.loc["fig5", "not_run"] == 2
    assert specs.loc["table1", "state"] == "partly run"  # its third run has no file
    assert specs.loc["table1", "not_run"] == 1 and specs.loc["table1", "complete"] == 2
    assert specs.loc["table2", "state"] == "complete"
    runs = pd.read_csv(page / "runs.csv", comment="#")
    assert (runs[runs.spec == "fig5"].status == "not run").all()
    # the drawn figures are there, the others are not
    assert (page / "figures" / "fig2.png").is_file() and (page / "figures" / "fig4.png").is_file()
    assert not (page / "figures" / "fig5.png").exists()


def test_csvs_beside_the_page_and_links(page):
    text = _all_text(page)
    csvs = sorted(p.name for p in page.glob("*.csv"))
    linked = sorted(set(re.findall(r"\]\(([\w.-]+\.csv)\)", text)))
    assert csvs == linked
    for name in ("claims", "table1", "table2", "table2_3d", "readings", "readings_defensible",
                 "validation_hydrostatic", "validation_hydrostatic_summary",
                 "validation_surge_front", "pareto", "peers", "specs", "runs"):
        assert f"{name}.csv" in csvs, name
    assert "validation_surge_front_series.csv" not in csvs  # a series, not a page table
    for png in re.findall(r"\]\((figures/[\w.-]+\.png)\)", text):
        assert (page / png).is_file(), png
    assert sorted(f"figures/{p.name}" for p in (page / "figures").glob("*.png")) == \
        sorted(set(re.findall(r"\]\((figures/[\w.-]+\.png)\)", text)))
    for f in page.glob("*.csv"):
        pd.read_csv(f, comment="#")  # every CSV reads back


def test_figures_within_the_limits(page):
    pngs = list((page / "figures").glob("*.png"))
    assert {"fig2.png", "fig4.png", "readings.png", "validation_surge_front.png"} <= \
        {p.name for p in pngs}
    for p in pngs:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert 1000 < p.stat().st_size <= pub.MAX_FIGURE_BYTES, p
    assert sum(p.stat().st_size for p in pngs) <= pub.MAX_TOTAL_FIGURE_BYTES
    assert not list(page.rglob("*.gif")) and not list(page.rglob("*.mp4"))
    assert "Animations of Figs. 8 and 9 stay out of the repository" in _text(page, "figures")
    # the article shows at most three figures; every figure is in an appendix page
    main = set(re.findall(r"\]\((figures/[\w.-]+\.png)\)", _text(page)))
    assert 0 < len(main) <= pub.MAX_MAIN_FIGURES
    apx = "\n".join(_text(page, a) for a, _ in pub.APPENDICES)
    assert main <= set(re.findall(r"\]\((figures/[\w.-]+\.png)\)", apx))


def test_the_tables_are_the_pipelines(world, page):
    """The page renders the DataFrames of lpsph.pipeline.tables as they are returned."""
    text = _text(page, "tables")
    res = world["results"]
    t1, n1 = table1(res)
    assert to_markdown(t1, n1).rstrip("\n") in text
    t2, n2 = table2(res)
    d2 = t2[t2.case == "dam_break_2d"].reset_index(drop=True)
    assert to_markdown(d2, n2).rstrip("\n") in text
    back = pd.read_csv(page / "table1.csv", comment="#", keep_default_na=False)
    assert list(back.columns) == list(t1.columns) and len(back) == len(t1)
    assert list(back.status) == list(t1.status)
    assert (t1.status == "complete").sum() == 2  # the two runs made
    # the claims table is claims() on those tables, verdict for verdict
    from lpsph.pipeline.claims import claims, rests_on_text

    got = pd.read_csv(page / "claims.csv", comment="#", keep_default_na=False)
    tl, nl = table1(res, error=pub.LEAD_ERROR)  # the claims read Table 1 as the article does
    assert "|rho - rho0|/rho0 (both signs)" in " ".join(nl)
    cs = claims(tl, t2)
    assert list(got.verdict) == [c.verdict for c in cs]
    assert tuple(got.columns) == pub.CLAIM_COLUMNS
    assert list(got["our numbers"]) == [c.numbers for c in cs]
    assert list(got["rests on"]) == [rests_on_text(c) for c in cs]
    assert list(got["runs"]) == ["; ".join(c.rests_on) for c in cs]
    assert "| claim | verdict | our numbers | rests on |" in text  # the claims in full
    claims_in_full = _section(text, "## The paper's claims in full")
    assert "()" not in claims_in_full and "('" not in claims_in_full  # no Python tuples
    for k in range(len(cs)):
        assert f'<a id="claim-{k + 1}"></a>' in claims_in_full
    block = _text(page).split(pub.CLAIMS_BEGIN)[1].split(pub.CLAIMS_END)[0]
    assert "| claim | paper | ours | verdict | why | every defensible reading | details |" \
        in block
    assert "()" not in block and "('" not in block  # no Python tuples in the cells
    # the paper's figures in words come from the package's data file, beside ours
    said = pub.figure_statements()
    assert set(said) == set(FIGURES) - {"fig5_2d"}  # fig5_2d: a further figure of ours
    for name in said:
        assert said[name]["shows"] in _section(_text(page, "figures"), f"### Fig. {name[3:]}")


def test_each_figure_lists_what_its_runs_rest_on(world, page):
    """Below each drawn figure, one row per run behind it (figure_runs), the same rows in
    figure_runs.csv with the figure's name."""
    from lpsph.pipeline.tables import collect, run_quality

    text = _text(page, "figures")
    runs = collect(world["results"], "fig2")
    df = pub.figure_runs(runs)
    assert len(df) == 2 and set(df.solver) == {"wcsph", "lpsph"}
    assert to_markdown(df, []).rstrip("\n") in _section(text, "### Fig. 2")
    for r, row in zip(runs, df.itertuples(index=False), strict=True):
        assert row.steps == int(r.attrs["steps"]) and row.status == r.attrs["status"]
        assert row.error_max_peak_pct == run_quality(r)["error_max_peak_pct"]
    assert df.set_index("solver").loc["wcsph", "iterations_per_step"] != \
        df.set_index("solver").loc["wcsph", "iterations_per_step"]  # NaN: no iterations
    back = pd.read_csv(page / "figure_runs.csv", comment="#")
    assert set(back.figure) == {"fig2", "fig4"}  # fig4: the table1 runs
    assert (back.figure == "fig2").sum() == 2 and (back.figure == "fig4").sum() == 2
    assert "figure_runs.csv" in _section(text, "## Figures 2 to 9")


def test_figure_runs_states_the_flags(world):
    """A run that stalled and hit max_iterations says so in rests_on, with its means."""
    import numpy as np
    import xarray as xr

    from lpsph.pipeline.tables import Run

    ds = xr.Dataset({"iterations": ("step", np.array([1.0, 3.0, 100.0])),
                     "iterations_divergence": ("step", np.zeros(3)),
                     "density_error_mean": ("step", np.array([0.001, 0.002, 0.003])),
                     "density_error_max": ("step", np.array([0.01, 0.02, 0.04]))})
    attrs = {"solver": "ilpsph", "label": "i-LPSPH", "status": "complete", "t_final": 0.3,
             "t_end": 0.3, "steps": 3, "steps_stalled": 5, "steps_at_max_iterations": 1,
             "wall_clamps": 0, "particles_lost": 7}
    df = pub.figure_runs([Run(Path("x.nc"), ds, attrs, {}, False)])
    row = df.iloc[0]
    assert row.rests_on == "5 stalled steps; 1 step at max_iterations"
    assert row.iterations_per_step == pytest.approx(104.0 / 3)
    assert np.isnan(row.iterations_divergence_per_step)
    assert row.particles_lost == 7 and row.error_max_peak_pct == pytest.approx(4.0)
    assert row.wall_penetrations == "n/a"  # neither attribute nor series: not recorded


def test_records_the_newest_of_each_kind_named(world, page):
    text = _text(page, "performance")
    newest = sorted((ROOT / "benchmarks" / "records").glob("pareto-*.md"))[-1].name
    assert pub.newest_record(world["records"], "pareto", ".md").name == newest
    assert newest in _section(text, "### Run time against density error (Pareto)")
    assert "pareto-old" not in _all_text(page)
    peers = sorted((ROOT / "benchmarks" / "records").glob("peers-*.jsonl"))[-1].name
    assert peers in (page / "peers.csv").read_text()
    assert len(pd.read_csv(page / "pareto.csv", comment="#")) > 10


def test_provenance_from_the_run_files(world, page):
    text = _section(_text(page, "runs"), "## Where the runs were made")
    prov = provenance()
    assert f"{prov['lpsph_commit']} (10 runs)" in text  # 2 + 3 + 3 + 2 run files
    assert prov["machine"] in text and f"Python {prov['python_version']}" in text
    assert "**quick variants**" not in text and "the full specs" in text
    import netCDF4

    one = sorted((world["results"] / "runs" / "table2").glob("*.nc"))[0]
    with netCDF4.Dataset(one) as ds:  # the sweep stores where the run was made
        assert {k: ds.getncattr(k) for k in prov} == prov
    assert re.fullmatch(r"[0-9a-f]{7,}(\+dirty)?|unknown", prov["lpsph_commit"])
    runs = pd.read_csv(world["base"] / "site" / "runs.csv", comment="#")
    made = runs[runs.status == "complete"]
    assert len(made) == 10 and (made.wall_s > 0).all() and (made.steps > 0).all()


def test_second_publish_same_bytes_except_the_date(world, page, tmp_path):
    # over a copy of the page and of the README (the shared ones stay as published)
    again, readme = tmp_path / "site", tmp_path / "README.md"
    shutil.copytree(page, again)
    shutil.copy(world["readme"], readme)
    before = {p.relative_to(page): p.read_bytes() for p in page.rglob("*") if p.is_file()}
    publish_world({**world, "readme": readme}, again, date=datetime.date(2031, 5, 6))
    after = {p.relative_to(again): p.read_bytes() for p in again.rglob("*") if p.is_file()}
    assert sorted(before) == sorted(after)
    for k in before:
        if k.name == "README.md" and k.parent == Path("."):
            a, b = before[k].decode().splitlines(), after[k].decode().splitlines()
            diff = [(x, y) for x, y in zip(a, b, strict=True) if x != y]
            assert len(diff) == 1 and all(s.startswith(pub.DATE_PREFIX) for s in diff[0])
        else:
            assert before[k] == after[k], k


def test_readme_block_equals_the_page(world, page):
    text = world["readme"].read_text()
    block = text[text.index(pub.README_BEGIN):text.index(pub.README_END) + len(pub.README_END)]
    got = pd.read_csv(page / "claims.csv", comment="#")
    rows = [ln for ln in block.splitlines() if ln.startswith("| ") and "---" not in ln][1:]
    assert len(rows) == len(got)
    for ln, (claim, verdict) in zip(rows, zip(got["claim"], got["verdict"], strict=True),
                                    strict=True):
        assert ln == f"| {claim} | **{verdict}** |"
    # the rest of the README is as it was
    orig = (ROOT / "README.md").read_text()
    ob, oe = orig.index(pub.README_BEGIN), orig.index(pub.README_END) + len(pub.README_END)
    assert text.startswith(orig[:ob]) and text.endswith(orig[oe:])
    assert block == pub.readme_block((page / "README.md").read_text(),
                                     pub.readme_link(world["readme"], page / "README.md"))


def test_committed_readme_block_matches_the_committed_page():
    """README.md's claims block is the one `make publish` writes from docs/reproduction/
    (before the page is published: the block that says so)."""
    readme = (ROOT / "README.md").read_text()
    page = ROOT / "docs" / "reproduction" / "README.md"
    want = pub.readme_block(page.read_text() if page.is_file() else None,
                            "docs/reproduction/README.md")
    assert want in readme
    assert "## What reproduces" in readme.split(pub.README_BEGIN)[0]


@pytest.fixture
def small(world, tmp_path):
    """A results folder with the validation outputs alone (no runs): quick to publish."""
    results = tmp_path / "results"
    shutil.copytree(world["results"] / "validation", results / "validation")
    return {**world, "results": results}


def test_a_figure_that_cannot_fit_fails_and_leaves_the_page(small, tmp_path, monkeypatch):
    page = tmp_path / "site"
    publish_world(small, page, readme=False)
    assert "No run files in the results folder" in _text(page, "runs")
    assert "**not run**" in _text(page, "tables")
    before = {p: p.read_bytes() for p in page.rglob("*") if p.is_file()}
    monkeypatch.setattr(pub, "MAX_FIGURE_BYTES", 400)
    with pytest.raises(LpsphError, match="does not fit in 0.4 kB") as e:
        publish_world(small, page, readme=False)
    assert "\n" not in str(e.value)
    assert {p: p.read_bytes() for p in page.rglob("*") if p.is_file()} == before
    assert not list(tmp_path.glob(".*publish-tmp"))


def test_total_limit(small, tmp_path, monkeypatch):
    monkeypatch.setattr(pub, "MAX_TOTAL_FIGURE_BYTES", 100_000)
    with pytest.raises(LpsphError, match="MB a published page may hold"):
        publish_world(small, tmp_path / "site", readme=False)
    assert not (tmp_path / "site").exists()


def test_fit_png_downscales_to_the_limit():
    from PIL import Image

    big = big_png()
    out = pub.fit_png(big, "big")
    assert len(out) <= pub.MAX_FIGURE_BYTES < len(big)
    with Image.open(io.BytesIO(out)) as im:
        assert im.format == "PNG" and 0 < im.width < 1400  # downscaled to fit
    with pytest.raises(LpsphError, match="figure big does not fit"):
        pub.fit_png(big, "big", limit=100)


def test_cli_publish_and_its_errors(small, tmp_path, capsys):
    world = small
    out = tmp_path / "site"
    r = CliRunner().invoke(cli, ["publish", str(world["results"]), str(out), "--records",
                                 str(world["records"]), "--specs", str(world["specs"])])
    assert r.exit_code == 0, r.output
    assert (out / "README.md").is_file() and (out / "claims.csv").is_file()
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    noblock = tmp_path / "README.md"
    noblock.write_text("# no block\n")
    for args, words in (([str(tmp_path / "nothing"), str(tmp_path / "o")], "not found"),
                        ([str(world["results"]), str(foreign)], "not empty"),
                        ([str(world["results"]), str(tmp_path / "o2"), "--readme",
                          str(noblock)], "has no claims block")):
        with pytest.raises(SystemExit) as e:
            main(["publish", *args])
        assert e.value.code == 2
        err = capsys.readouterr().err
        assert err.startswith("Error:") and words in err and err.count("\n") == 1, err
    assert (foreign / "notes.txt").read_text() == "mine" and len(list(foreign.iterdir())) == 1
    assert not (tmp_path / "o2").exists()


def test_newest_record_by_the_date_in_its_name(tmp_path):
    for n in ("peers-2026-12-18-aaaaaaa.jsonl", "peers-2027-01-02-bbbbbbb.jsonl",
              "peers-notes.jsonl", "pareto-2028-01-01-ccccccc.md"):
        (tmp_path / n).write_text("{}\n")
    assert pub.newest_record(tmp_path, "peers", ".jsonl").name == \
        "peers-2027-01-02-bbbbbbb.jsonl"
    assert pub.newest_record(tmp_path / "none", "peers", ".jsonl") is None


def test_newest_record_of_one_day_by_the_time_written_in_it(tmp_path):
    """Two records of one day: the later written wins, whatever their commits' names."""
    (tmp_path / "peers-2026-12-22-0000aaa.jsonl").write_text(
        '{"meta": {"when": "2026-12-22 06:42, 182 s in all"}}\n')
    (tmp_path / "peers-2026-12-22-fff0000.jsonl").write_text(
        '{"meta": {"when": "2026-12-22 00:56, 182 s in all"}}\n')
    assert pub.newest_record(tmp_path, "peers", ".jsonl").name == "peers-2026-12-22-0000aaa.jsonl"
    assert pub.record_time(tmp_path / "peers-2026-12-22-fff0000.jsonl") == "2026-12-22T00:56"


def test_reproduction_folder_is_not_ignored():
    if not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    for p in ("docs/reproduction/README.md", "docs/reproduction/table1.csv",
              "docs/reproduction/figures/fig2.png"):
        r = subprocess.run(["git", "check-ignore", "-q", p], cwd=ROOT)
        assert r.returncode == 1, f"{p} is ignored by .gitignore"


def test_the_claims_variant_is_that_of_the_tables_specs():
    """Quick readings do not make the claims, read from Tables 1 and 2, 'indicative only'."""
    used = [pub.SpecRuns("table1", rows=[{"status": "complete"}]),
            pub.SpecRuns("readings", quick=True, rows=[{"status": "complete"}])]
    assert pub.claims_variant(used) == "the full specs"
    used.append(pub.SpecRuns("table2", quick=True, rows=[{"status": "complete"}]))
    assert "**quick variants**" in pub.claims_variant(used) and "table2" in pub.claims_variant(used)


def test_article_and_appendix_sizes_and_links(page):
    """README.md at most MAX_MAIN_BYTES, each appendix page at most MAX_APPENDIX_BYTES; every
    link of a page to a file beside it resolves, and so does its anchor."""
    assert len((page / "README.md").read_bytes()) <= pub.MAX_MAIN_BYTES
    for name, _ in pub.APPENDICES:
        assert 0 < len((page / f"{name}.md").read_bytes()) <= pub.MAX_APPENDIX_BYTES, name
    appendix_links = set()
    for md in ["README.md", *(f"{a}.md" for a, _ in pub.APPENDICES)]:
        text = (page / md).read_text()
        for target in re.findall(r"\]\(([^)\s]+)\)", text):
            if target.startswith(("http://", "https://")):
                continue
            path, _, anchor = target.partition("#")
            if path.startswith("../"):  # the project's docs, beside docs/reproduction/
                assert (ROOT / "docs" / path[3:]).is_file(), (md, target)
                continue
            assert (page / path).is_file(), (md, target)
            if anchor and path.endswith(".md"):
                assert f'id="{anchor}"' in (page / path).read_text(), (md, target)
            if md == "README.md" and path.endswith(".md"):
                appendix_links.add(path)
    assert appendix_links == {f"{a}.md" for a, _ in pub.APPENDICES}


def test_abstract_and_summary_are_built_from_the_claims(world, page):
    """The abstract counts the verdicts of claims(); the summary has one row a claim with its
    verdict, its link to the claim in full, and density errors in the lead convention only."""
    from lpsph.pipeline.claims import claims

    res = world["results"]
    t2, _ = table2(res)
    cs = claims(table1(res, error=pub.LEAD_ERROR)[0], t2)
    text = _text(page)
    abstract = _section(text, "## Abstract")
    n = {v: sum(c.verdict == v for c in cs) for v in ("reproduced", "not reproduced",
                                                      "not measured")}
    assert (f"Of the {len(cs)} claims of the paper we check, {n['reproduced']} reproduce, "
            f"{n['not reproduced']} do not and {n['not measured']} are not measured") in abstract
    assert abstract.count("**Question.**") == 1 and "**What it rests on.**" in abstract
    block = text.split(pub.CLAIMS_BEGIN)[1].split(pub.CLAIMS_END)[0]
    rows = [ln for ln in block.splitlines() if ln.startswith("| ")][1:]  # after the head
    assert len(rows) == len(cs)
    for k, (ln, c) in enumerate(zip(rows, cs, strict=True)):
        assert ln.startswith(f"| {c.claim} |") and f"| **{c.verdict}** |" in ln
        assert f"(tables.md#claim-{k + 1})" in ln
    # one convention leads: % of rho0 on the article, kg/m^3 only in the appendix tables
    head = text.split("## Departures from the paper")[0]
    assert "kg/m^3 =" not in head and "compression" not in head.split(pub.CLAIMS_BEGIN)[1]
    assert "|rho - rho0| / rho0" in abstract
    wcsph = table1(res, error=pub.LEAD_ERROR)[0].iloc[0]
    import xarray as xr

    f = res / "runs" / "table1" / f"{wcsph.run_id}.nc"
    with xr.open_dataset(f) as ds:
        pct = 100.0 * float(ds.density_error_abs_mean.mean())
    assert f"WCSPH {pct:.3g} %" in block


def test_a_diverged_run_shows_diverged_not_a_number():
    """A speed-up or an iteration count resting on a diverged run reads "diverged", with the
    run, where it stopped and why."""
    from lpsph.pipeline import publish_article as art
    from lpsph.pipeline.claims import claims

    def row(method, status, case="dam_break_2d", **kw):
        return {"case": case, "method": method, "status": status, "avg_iterations": 2.0,
                "paper_avg_iterations": 3.0, "speedup": 5.0, "paper_speedup": 10.0,
                "dt_s": 1e-4, "paper_dt_s": 3e-5, "error_max_mean_pct": 1.0,
                "error_max_peak_pct": 2.0, "run_id": method, **kw}

    t2 = pd.DataFrame([row("WCSPH", "complete"), row("PCISPH", "complete"),
                       row("i-LPSPH", "diverged", t_final_s=0.25, reason="max density error")]
                      + [row(m, "not run", "water_drop_3d") for m in ("WCSPH", "PCISPH",
                                                                     "i-LPSPH")])
    a = art.Article(claims=claims(None, t2), t1=None, t2=t2, lead_pct={}, study=[], used=[],
                    vrows=[], variant="the full specs", rho0_paper=1000.0)
    nums = art.claim_numbers(a)
    # iterations, speed-up 2D
    assert nums[0][1] == nums[3][1] == "i-LPSPH diverged at t = 0.25 s: max density error"
    assert "5" not in nums[3][1].replace("0.25", "")
    page = Page()
    art.section_summary(page, a, pub.CLAIMS_BEGIN, pub.CLAIMS_END)
    speed = next(ln for ln in page.lines if ln.startswith("| Table 2 (dam_break_2d)"))
    assert "| i-LPSPH diverged at t = 0.25 s: max density error |" in speed
    assert "| 5 " not in speed and "5.00" not in speed


def test_the_true_error_line_counts_the_verification_goals():
    """The article's 'how sure' section says that the density error is against the solvers'
    own target and counts the verification goals (those without a goal left out)."""
    import pandas as pd

    from lpsph.pipeline.publish_article import true_error_line

    assert "were not run" in true_error_line(None)
    goals = pd.DataFrame({"verdict": ["met", "missed", "no goal", "diverged", "met"]})
    line = true_error_line(goals)
    assert "own target" in line and "2 met, 1 missed, 1 diverged of 4" in line


def test_time_to_solution_section_from_the_newest_record_or_not_run(tmp_path):
    from lpsph.pipeline.markdown import Page
    from lpsph.pipeline.publish_figures import section_time_to_solution
    from lpsph.studies import solution as tts

    empty = Page()
    section_time_to_solution(empty, tmp_path, "records")
    assert "**not run**: no time_to_solution record in records" in "\n".join(empty.lines)
    done = {"status": "complete", "wall_seconds": 8.0, "steps": 10, "dt_mean": 1e-3,
            "iterations_mean": 2.0, "error_mean": 1e-3}

    def record(name, solver, ours):
        rows = [tts.to_row("c", solver, 1, "splishsplash", "run", done, 1.0, 0.1),
                tts.to_row("c", solver, 1, "lpsph", "matched", dict(done, wall_seconds=ours),
                           1.0)]
        tts.write_csv(rows, tmp_path / name, {})

    record("time_to_solution-2026-01-01-abc1234.csv", "dfsph", 4.0)  # older DFSPH rows
    record("time_to_solution-2026-01-02-def5678.csv", "dfsph", 2.0)
    record("time_to_solution-2026-01-01-0aa1111.csv", "pcisph", 1.0)  # the only PCISPH rows
    page = Page()
    section_time_to_solution(page, tmp_path, "records")
    text = "\n".join(page.lines)
    assert "| 0.25 |" in text and "| 0.12 |" in text and "| 0.50 |" not in text
    csv = page.csvs["time_to_solution"]
    assert "time_to_solution-2026-01-02-def5678.csv" in csv and "abc1234" not in csv
