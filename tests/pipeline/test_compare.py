"""`lpsph compare`: a results folder against a page written by `lpsph publish` (the publish
tests' tiny runs of Table 1 and Table 2 specs among others, tests/pipeline/published.py): the
page's own runs compare equal; a changed value, flag or verdict on the page is found where it
was changed; the run times are not compared; bad folders give one line and exit 2."""

import math
import shutil

import pandas as pd
import pytest
from click.testing import CliRunner
from lpsph.cli.main import cli, main

from lpsph.pipeline import compare as cmp


@pytest.fixture
def world(published_world, published_page):
    """The publish tests' results/ and specs/ (tests.pipeline.published: tiny runs of Table 1
    and Table 2 specs among others) and the page published from them (site/). Read only."""
    return {"results": published_world["results"], "specs": published_world["specs"],
            "site": published_page}


def _edit(site, tmp_path, name, edit):
    """A copy of the page with NAME.csv changed by edit(frame)."""
    out = tmp_path / "site"
    shutil.copytree(site, out)
    df = pd.read_csv(out / f"{name}.csv", comment="#")
    edit(df)
    df.to_csv(out / f"{name}.csv", index=False)
    return out


def _row(c, run_id):
    (r,) = [r for r in c["runs"] if r["run_id"] == run_id]
    return r


def test_the_pages_own_runs_compare_equal(world):
    c = cmp.compare(world["results"], world["site"], world["specs"])
    both = [r for r in c["runs"] if r["ours"] != "not in the results"]
    assert len(both) == 5  # 2 of Table 1, 3 of Table 2
    assert all(r["differ"] == 0 and r["columns"] > 5 and r["published"] == r["ours"]
               for r in both), both
    assert c["claims"] and all(r["same"] for r in c["claims"] if r["ours"] != "not measured")
    assert c["ours_at"][0].endswith("(5 runs)")  # '<commit> (5 runs)'
    assert c["published_at"] == c["ours_at"]
    text = cmp.report(c, "R", "D")
    assert "5 with every compared column equal, 0 differing" in text


def test_a_changed_value_and_flag_are_found(world, tmp_path):
    t2 = pd.read_csv(world["site"] / "table2.csv", comment="#")
    rid = t2[t2.method == "PCISPH"].run_id.iloc[0]
    mean = float(t2[t2.method == "PCISPH"].error_mean_pct.iloc[0])
    stalled = int(t2[t2.method == "PCISPH"].steps_stalled.iloc[0])

    def edit(df):
        i = df.index[df.run_id == rid][0]
        df.loc[i, "error_mean_pct"] = mean * 1.1
        df.loc[i, "steps_stalled"] = stalled + 3

    c = cmp.compare(world["results"], _edit(world["site"], tmp_path, "table2", edit),
                    world["specs"])
    r = _row(c, rid)
    assert r["differ"] == 2
    assert r["flags"] == f"steps_stalled {stalled + 3} -> {stalled}"
    assert r["largest"] == pytest.approx(3 / (stalled + 3))
    others = [x for x in c["runs"] if x["run_id"] != rid and x["ours"] != "not in the results"]
    assert all(x["differ"] == 0 for x in others)
    # the claims read the results, not the page's tables: their verdicts stay the same
    assert all(x["same"] for x in c["claims"] if x["ours"] != "not measured")


def test_run_times_are_not_compared(world, tmp_path):
    def edit(df):
        df["wall_min"] = df["wall_min"] * 3 + 1

    c = cmp.compare(world["results"], _edit(world["site"], tmp_path, "table1", edit),
                    world["specs"])
    assert all(r["differ"] == 0 for r in c["runs"] if r["table"] == "table1"
               and r["ours"] != "not in the results")


def test_a_changed_verdict_is_found(world, tmp_path):
    def edit(df):
        df.loc[0, "verdict"] = "reproduced" if df.loc[0, "verdict"] != "reproduced" else "x"

    c = cmp.compare(world["results"], _edit(world["site"], tmp_path, "claims", edit),
                    world["specs"])
    first = c["claims"][0]
    assert first["ours"] != "not measured" and not first["same"]
    assert "| **no** |" in cmp.report(c, "R", "D")


def test_a_run_missing_on_one_side(world, tmp_path):
    def edit(df):
        df.loc[df.method == "WCSPH", "run_id"] = "000000000000"

    c = cmp.compare(world["results"], _edit(world["site"], tmp_path, "table2", edit),
                    world["specs"])
    gone = _row(c, "000000000000")
    assert gone["ours"] == "not in the results" and gone["columns"] == 0
    (new,) = [r for r in c["runs"] if r["published"] == "not on the page"]
    assert new["table"] == "table2" and new["run"].endswith("WCSPH") and new["columns"] == 0
    assert "| - | - | - |" in cmp.report(c, "R", "D")


def test_no_run_on_both_sides_is_said(world, tmp_path):
    site = world["site"]
    for name in ("table1", "table2"):
        site = _edit(site, tmp_path / name, name,
                     lambda df: df.__setitem__("run_id", "x" + df.run_id.astype(str)))
    c = cmp.compare(world["results"], site, world["specs"])
    assert not [r for r in c["runs"] if r["columns"]]
    assert "**No run is on both sides**" in cmp.report(c, "R", "D")
    assert "**No run is on both sides**" not in cmp.report(
        cmp.compare(world["results"], world["site"], world["specs"]), "R", "D")


@pytest.mark.parametrize(("a", "b", "d"), [(1.0, 1.0, 0.0), (2.0, 1.0, 0.5), (0.0, 3.0, 1.0),
                                           (-1.0, 1.0, 2.0), (math.nan, math.nan, 0.0),
                                           (math.nan, 1.0, 1.0)])
def test_relative_difference(a, b, d):
    assert cmp.relative_difference(a, b) == pytest.approx(d)


def test_cli_compare_and_its_errors(world, tmp_path, capsys):
    out = tmp_path / "cmp.md"
    r = CliRunner().invoke(cli, ["compare", str(world["results"]), str(world["site"]),
                                 "--specs", str(world["specs"]), "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert out.read_text().startswith("# ")
    assert "## table2" in out.read_text()
    for args in ([str(tmp_path / "nope"), str(world["site"])],
                 [str(world["results"]), str(tmp_path / "nope")],
                 [str(world["results"]), str(world["results"])]):  # not a page: no claims.csv
        with pytest.raises(SystemExit) as e:
            main(["compare", *args])
        assert e.value.code == 2
        err = capsys.readouterr().err
        assert err.startswith("Error: ") and len(err.strip().splitlines()) == 1, err
