"""Experiment specs (lpsph.sweep.spec): validation with one-line errors, expansion
(sweeps, exclusions, rules, explicit runs, variants), run ids, the [output] table, and values
read from the paper's Table 2."""

import hashlib
import json
import re

import pytest
from conftest import assert_one_line_spec_error

from lpsph import LpsphError
from lpsph.sweep.spec import load_runs
from tests.pipeline.runfiles import ROOT, TINY, TINY_SETS, frame_spec_text, spec_text, write


@pytest.mark.parametrize("body, fixed, words", [
    ("colour = 1\n", TINY, ["colour", "allowed"]),
    ("", TINY + "solver = 3\n", ["solver", "must be one of", "wcsph"]),
    ("", TINY + "solver = \"sph\"\n", ["solver", "wcsph, pcisph"]),
    ("", "resolution = \"0.3\"\nt_end = -1.0\n", ["t_end", "positive"]),
    ("", TINY + "bogus = 1\n", ["bogus", "allowed", "t_end"]),
    ("", TINY + 'lmax = "4q"\n', ["lmax", "2h"]),
    ("[sweep]\nsolver = \"wcsph\"\n", TINY, ["solver", "list"]),
    ("[[rule]]\nwhen = { solver = \"wcsph\" }\nmake = 1\n", TINY, ["make", "when, set, drop"]),
])
def test_bad_specs_give_one_line_errors(tmp_path, body, fixed, words):
    p = write(tmp_path, spec_text(body, fixed))
    assert_one_line_spec_error(p, words)



def test_bad_toml_and_schema(tmp_path):
    p = write(tmp_path, "schema_version = 1\nname = [")
    with pytest.raises(LpsphError, match="invalid TOML"):
        load_runs(p)
    p = write(tmp_path, spec_text().replace("schema_version = 1", "schema_version = 2"))
    with pytest.raises(LpsphError, match="schema_version must be 1"):
        load_runs(p)



def test_expansion_exclude_and_rules(tmp_path):
    p = write(tmp_path, spec_text("""
        [sweep]
        solver = ["wcsph", "pcisph", "lpsph"]
        lmax = ["0", "h", "2h"]
        [[exclude]]
        solver = "lpsph"
        lmax = "2h"
        [[rule]]
        when = { solver = ["wcsph", "pcisph"] }
        drop = ["lmax"]
        [quick]
        t_end = 0.002
        lmax = ["0"]
        """))
    runs = load_runs(p)
    # wcsph and pcisph collapse to one run each (lmax meaningless); lpsph 2h is excluded
    assert sorted((r.config.get("solver"), r.config.get("lmax")) for r in runs) == [
        ("lpsph", "0"), ("lpsph", "h"), ("pcisph", "0"), ("wcsph", "0")]
    assert len({r.run_id for r in runs}) == 4
    quick = load_runs(p, quick=True)
    assert len(quick) == 3 and all(r.quick and r.config.get("t_end") == 0.002 for r in quick)



def test_explicit_runs(tmp_path):
    p = write(tmp_path, spec_text("""
        [[runs]]
        solver = "wcsph"
        label = "W"
        [[runs]]
        solver = "lpsph"
        lmax = "h"
        redistance = false
        """))
    runs = load_runs(p)
    assert [r.label for r in runs][0] == "W" and len(runs) == 2
    assert runs[1].config.get("redistance") is False



def test_run_id_stable_and_sensitive(tmp_path):
    p = write(tmp_path, spec_text("[sweep]\nsolver = [\"wcsph\", \"pcisph\"]\n"))
    a = [r.run_id for r in load_runs(p)]
    assert a == [r.run_id for r in load_runs(p)]  # stable across two expansions
    assert all(re.fullmatch(r"[0-9a-f]{12}", i) for i in a), a  # 12 lowercase hex digits
    assert len(set(a)) == len(a) == 2  # one per run
    p2 = write(tmp_path, spec_text("[sweep]\nsolver = [\"wcsph\", \"pcisph\"]\n",
                                   fixed=TINY + "eta = 0.02\n"), "s2.toml")
    b = [r.run_id for r in load_runs(p2)]
    assert not set(a) & set(b)
    assert [r.run_id for r in load_runs(p, sets={"eta": "0.02"})] == b


def test_run_id_counts_every_parameter_of_the_resolved_config():
    """A config without any one parameter (a run made before it existed) or with any one at
    another value (a run made before its default changed) has another id: none is left out
    at its default (as wall_collision was, so that results from before the clamp existed
    were reused as clamp runs)."""
    from lpsph.inputs.config import RunConfig, resolve
    from lpsph.sweep.spec import run_id

    for solver in ("wcsph", "pcisph", "lpsph"):
        cfg = resolve("dam_break_2d", {"solver": solver})
        ids = {run_id(cfg)}
        for k, v in cfg.params.items():
            without = RunConfig(cfg.scene, {q: w for q, w in cfg.params.items() if q != k},
                                cfg.scene_params)
            other = RunConfig(cfg.scene, {**cfg.params, k: f"not {v!r}"}, cfg.scene_params)
            ids |= {run_id(without), run_id(other)}
        assert len(ids) == 1 + 2 * len(cfg.params)
        assert {"wall_collision", "max_clamp_fraction", "stall_streak"} <= set(cfg.params)
        assert run_id(resolve("dam_break_2d", {"solver": solver, "wall_collision": "clamp"})) \
            == run_id(cfg)



@pytest.mark.parametrize("body, words", [
    ("[output]\nsnapshot = 0.1\n", ["snapshot", "[output]", "snapshot_every, frames"]),
    ("[output]\nsnapshot_every = -0.1\n", ["output.snapshot_every", "positive number of seconds"]),
    ("[output]\nsnapshot_every = \"often\"\n", ["output.snapshot_every", "'often'"]),
    ("[output]\nsnapshot_every = true\n", ["output.snapshot_every", "positive"]),
    ("[output]\nsnapshot_every = 0.1\nframes = [0.1, -1]\n", ["output.frames", "non-negative"]),
    ("[output]\nframes = [0.1]\n", ["output.frames needs output.snapshot_every"]),
    ("output = 3\n", ["output must be a table"]),
    ("[quick.output]\nevery = 1\n", ["every", "[quick.output]"]),
])
def test_bad_output_tables(tmp_path, body, words):
    if body.startswith("output ="):  # a top-level key must precede the tables
        text = frame_spec_text(fixed=TINY).replace("[fixed]", body + "[fixed]")
    else:
        text = frame_spec_text(body)
    p = write(tmp_path, text)
    assert_one_line_spec_error(p, words)



def test_set_snapshot_every_is_validated(tmp_path):
    p = write(tmp_path, frame_spec_text())
    with pytest.raises(LpsphError, match="--set snapshot_every must be a positive"):
        load_runs(p, sets={"snapshot_every": "0"})
    assert load_runs(p, sets={"snapshot_every": "0.01"})[0].snapshot_every == 0.01



def test_run_ids_without_output_unchanged_and_with_it_new(tmp_path):
    plain = load_runs(write(tmp_path, frame_spec_text(), "a.toml"))[0]
    # the id of a spec without [output] is the hash of the resolved config alone: every
    # parameter, defaults included
    d = plain.config.to_dict()
    text = json.dumps(d, sort_keys=True, separators=(",", ":"), default=str)
    assert plain.run_id == hashlib.sha256(text.encode()).hexdigest()[:12]
    assert plain.snapshot_every is None and "frames" not in plain.attrs()
    snap = load_runs(write(tmp_path, frame_spec_text("[output]\nsnapshot_every = 0.001\n"), "b.toml"))[0]
    assert snap.run_id != plain.run_id and snap.snapshot_every == 0.001
    other = load_runs(write(tmp_path, frame_spec_text("[output]\nsnapshot_every = 0.002\n"), "c.toml"))[0]
    assert other.run_id not in (plain.run_id, snap.run_id)
    framed = load_runs(write(tmp_path, frame_spec_text(
        "[output]\nsnapshot_every = 0.001\nframes = [0.0, 0.002]\n"), "d.toml"))[0]
    assert framed.run_id == snap.run_id  # frames choose what is drawn, not what is run
    assert json.loads(framed.attrs()["frames"]) == [0.0, 0.002]
    quick = load_runs(write(tmp_path, frame_spec_text(
        "[output]\nsnapshot_every = 0.001\n[quick]\nt_end = 0.002\n[quick.output]\n"
        "snapshot_every = 0.0005\nframes = [0.001]\n"), "e.toml"), quick=True)[0]
    assert quick.snapshot_every == 0.0005 and quick.frames == (0.001,)



def test_real_frame_specs_load():
    for name in TINY_SETS:
        for quick in (False, True):
            runs = load_runs(ROOT / "experiments" / f"{name}.toml", quick=quick)
            assert runs and all(r.snapshot_every and r.frames for r in runs)
            assert all(r.quick == quick for r in runs)


def _paper_dt(case: str) -> float:
    """WCSPH's time step in the paper's Table 2 file for a case [s], read here on its own."""
    import csv

    rows = csv.DictReader(line for line in (ROOT / "lpsph/data/paper/paper_table2.csv")
                          .read_text().splitlines() if not line.startswith("#"))
    return float(next(r["dt_s"] for r in rows if r["case"] == case and r["method"] == "WCSPH"))


def test_value_from_the_papers_table(tmp_path):
    """dt = { paper_table2 = "dt_s" } takes the paper's number for the run's scene and solver
    when the spec is expanded: the run is the same run (same id) as one that names the number;
    an entry's own value still wins over a variant's."""
    body = ('[[runs]]\nsolver = "wcsph"\nlabel = "W"\n[[runs]]\nsolver = "pcisph"\ndt = 1e-3\n'
            '[[variant]]\nfixed_dt = true\ndt = { paper_table2 = "dt_s" }\n')
    runs = load_runs(write(tmp_path, frame_spec_text(body)))
    by = {r.config.get("solver"): r for r in runs}
    assert by["wcsph"].config.get("dt") == _paper_dt("dam_break_2d")
    assert by["wcsph"].config.get("fixed_dt") is True
    assert by["wcsph"].label == "W [fixed_dt=True dt=paper]"
    assert by["pcisph"].config.get("dt") == 1e-3
    named = load_runs(write(tmp_path, frame_spec_text(
        f'[[runs]]\nsolver = "wcsph"\nfixed_dt = true\ndt = {_paper_dt("dam_break_2d")!r}\n'),
        "n.toml"))[0]
    assert named.run_id == by["wcsph"].run_id
    drop = write(tmp_path, frame_spec_text(body).replace(
        'scene = "dam_break_2d"', 'scene = "water_drop_3d"').replace(TINY, 't_end = 0.003\n'
                                                                      'resolution = "0.2"\n'),
        "w.toml")
    w = [r for r in load_runs(drop) if r.config.get("solver") == "wcsph"][0]
    assert w.config.get("dt") == _paper_dt("water_drop_3d") != _paper_dt("dam_break_2d")


@pytest.mark.parametrize("value, words", [
    ('{ paper_table2 = "dt" }', ["paper_table2 column 'dt'", "dt_s"]),
    ('{ paper = "dt_s" }', ["paper_table2 = \"COLUMN\""]),
    ('{ paper_table2 = 3 }', ["paper_table2 = \"COLUMN\""]),
])
def test_bad_paper_values_give_one_line_errors(tmp_path, value, words):
    p = write(tmp_path, frame_spec_text(f'[[runs]]\nsolver = "wcsph"\ndt = {value}\n'))
    assert_one_line_spec_error(p, words)


def test_paper_value_without_a_number_is_an_error(tmp_path):
    """The paper gives no dt for non-iterative LPSPH (not in its Table 2), and a run
    parameter that is not a number cannot take a table value."""
    p = write(tmp_path, frame_spec_text('[[runs]]\nsolver = "lpsph"\n'
                                        'dt = { paper_table2 = "dt_s" }\n'))
    assert_one_line_spec_error(p, ["has no dt_s for solver lpsph in dam_break_2d"])
    p = write(tmp_path, frame_spec_text('[[runs]]\nsolver = "wcsph"\n'
                                        'error_norm = { paper_table2 = "dt_s" }\n'), "e.toml")
    assert_one_line_spec_error(p, ["error_norm", "number parameter"])


def test_a_spec_is_counted_before_it_is_expanded(tmp_path, capsys):
    """300 x 300 x 5 entries x 10 variants is refused at once with its count (it used to
    expand for minutes while memory grew); --max-runs raises the limit; --dry-run prints
    the count first."""
    import time

    from click.testing import CliRunner
    from lpsph.cli.main import cli

    from lpsph.sweep.spec import MAX_RUNS, count_runs, load

    alphas = ", ".join(f"{0.001 * k:g}" for k in range(300))
    gammas = ", ".join(f"{7 + 0.01 * k:g}" for k in range(300))
    runs = "".join(f'[[runs]]\nsolver = "wcsph"\ncfl = {0.1 + 0.01 * k:g}\n' for k in range(5))
    variants = "".join(f"[[variant]]\nrho0 = {1000 + k}\n" for k in range(10))
    p = write(tmp_path, spec_text(f"[sweep]\nalpha = [{alphas}]\ngamma = [{gammas}]\n{runs}"
                                  f"{variants}"))
    t0 = time.perf_counter()
    with pytest.raises(LpsphError) as e:
        load_runs(p)
    assert time.perf_counter() - t0 < 5
    msg = str(e.value)
    assert "\n" not in msg and "4,500,000 runs" in msg and f"--max-runs {MAX_RUNS}" in msg
    assert count_runs(load(p, max_runs=10**9, expand_runs=False)) == 4_500_000
    from lpsph.cli.main import main

    def exit_and_error(argv):
        with pytest.raises(SystemExit) as e:
            main(argv)
        return e.value.code, capsys.readouterr().err.strip()

    code, err = exit_and_error(["sweep", str(p), "--dry-run"])
    assert code == 2 and "4,500,000 runs" in err and err.startswith("Error:") and "\n" not in err
    small = write(tmp_path, spec_text("[sweep]\nsolver = [\"wcsph\", \"pcisph\"]\n"), "s2.toml")
    code, err = exit_and_error(["sweep", str(small), "--dry-run", "--max-runs", "1"])
    assert code == 2 and "2 runs" in err and "--max-runs 1" in err
    res = CliRunner().invoke(cli, ["sweep", str(small), "--dry-run"])
    assert res.exit_code == 0
    assert res.output.splitlines()[0].startswith("the spec counts 2 runs")
    res = CliRunner().invoke(cli, ["sweep", "--help"])
    assert f"(default: {MAX_RUNS})" in " ".join(res.output.split())


@pytest.mark.parametrize("body, words", [
    ("runs = []\n", ["runs is empty"]),
    ('[[runs]]\nsolver = "wcsph"\nlabel = "A"\n[[runs]]\nsolver = "wcsph"\nlabel = "B"\n',
     ["'A'", "'B'", "the same run"]),
    ('[[runs]]\nsolver = "wcsph"\nlabel = "A\\u0000B"\n', ["label", "control character"]),
])
def test_empty_runs_duplicate_labels_and_control_characters_are_errors(tmp_path, body, words):
    assert_one_line_spec_error(write(tmp_path, spec_text(body)), words)


@pytest.mark.parametrize("content", [b"\xff\xfe\x00\x01binary\x80", b"name = \"\xe9\"\n"])
def test_a_binary_or_non_utf8_spec_is_one_line(tmp_path, content):
    p = tmp_path / "s.toml"
    p.write_bytes(content)
    assert_one_line_spec_error(p, ["not a UTF-8 text file"])


def test_every_experiment_spec_has_distinct_labels_and_loads():
    for p in sorted((ROOT / "experiments").glob("*.toml")):
        for quick in (False, True):
            load_runs(p, quick=quick)
