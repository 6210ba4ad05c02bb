"""The experiment pipeline: spec validation and expansion, run ids, the sweep cache, the CLI
from spec to table and figure, stacking runs with xarray, the dask executor."""

import re
import textwrap

import pytest
import xarray as xr
from click.testing import CliRunner
from conftest import assert_one_line_spec_error
from lpsph.cli.main import cli

from lpsph import LpsphError
from lpsph.pipeline.runner import run_path, run_sweep
from lpsph.pipeline.spec import load_runs

TINY = 'resolution = "0.3"\nt_end = 0.003\n'


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def spec_text(body="", fixed=TINY, name="tiny"):
    return (f'schema_version = 1\nname = "{name}"\nscene = "dam_break_2d"\n'
            f"{textwrap.dedent(body)}\n[fixed]\n{fixed}")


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
    from lpsph.inputs.config import resolve
    from lpsph.inputs.params import RUN_PARAMS, RunConfig
    from lpsph.pipeline.spec import run_id

    cfg = resolve("dam_break_2d", {})
    ids = {run_id(cfg)}
    for p in RUN_PARAMS:
        without = RunConfig(cfg.scene, {k: v for k, v in cfg.params.items() if k != p.name},
                            cfg.scene_params)
        other = RunConfig(cfg.scene, {**cfg.params, p.name: f"not {cfg.params[p.name]!r}"},
                          cfg.scene_params)
        ids |= {run_id(without), run_id(other)}
    assert len(ids) == 1 + 2 * len(RUN_PARAMS)
    assert run_id(resolve("dam_break_2d", {"wall_collision": "clamp"})) == run_id(cfg)


def test_sweep_reruns_a_cached_run_whose_stored_config_differs(tmp_path):
    """A finished run file under the run's id is reused only when the config stored in it
    (its spec attribute) is the run's resolved config, every parameter counted; a file from
    before wall_collision existed is run again."""
    import json

    import netCDF4

    p = write(tmp_path, spec_text(fixed=TINY + 'solver = "pcisph"\n'))
    runs = load_runs(p)
    res = tmp_path / "res"
    assert list(run_sweep(runs, res)["status"]) == ["complete"]
    nc = run_path(res, runs[0])
    assert run_sweep(runs, res)["cached"].all()
    with netCDF4.Dataset(nc, "a") as ds:
        spec = json.loads(ds.getncattr("spec"))
        del spec["params"]["wall_collision"]
        ds.setncattr("spec", json.dumps(spec, sort_keys=True))
    lines = []
    again = run_sweep(runs, res, log=lines.append)
    assert not again["cached"].any() and list(again["status"]) == ["complete"]
    assert any("stored config differs" in s for s in lines)
    with xr.open_dataset(nc) as ds:
        assert json.loads(ds.attrs["spec"]) == runs[0].config.to_dict()
    assert run_sweep(runs, res)["cached"].all()


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """A tiny sweep run once through the CLI (2 runs)."""
    d = tmp_path_factory.mktemp("sweep")
    spec = d / "tiny.toml"
    spec.write_text(spec_text("[sweep]\nsolver = [\"wcsph\", \"ilpsph\"]\n",
                              fixed=TINY + "dt = 1e-3\n", name="fig5"))
    res = CliRunner().invoke(cli, ["sweep", str(spec), "--results", str(d / "res")])
    assert res.exit_code == 0, res.output
    return spec, d / "res", res.output


def test_sweep_cli_then_cache_skip(swept):
    spec, results, out = swept
    assert "2 to run" in out and "failed" not in out
    runs = load_runs(spec)
    files = [run_path(results, r) for r in runs]
    assert all(f.exists() for f in files)
    mtimes = [f.stat().st_mtime_ns for f in files]
    summary = run_sweep(runs, results)
    assert summary["cached"].all() and list(summary["status"]) == ["complete"] * 2
    assert [f.stat().st_mtime_ns for f in files] == mtimes
    ds = xr.open_dataset(files[0])
    assert ds.attrs["run_id"] == runs[0].run_id and ds.attrs["quick"] == 0
    ds.close()


def test_dry_run_lists_runs(swept):
    spec, results, _ = swept
    res = CliRunner().invoke(cli, ["sweep", str(spec), "--dry-run", "--results", str(results)])
    assert res.exit_code == 0 and "2 runs" in res.output and "solver=ilpsph" in res.output


def test_table_figure_report_and_foreign_file(swept):
    _, results, _ = swept
    (results / "runs" / "fig5" / "junk.nc").write_bytes(b"not a netcdf file")
    r = CliRunner().invoke(cli, ["figure", "fig5", "--results", str(results)])
    assert r.exit_code == 0, r.output
    assert "junk.nc" in r.output  # the warning names the file
    assert (results / "figures" / "fig5.png").stat().st_size > 0
    assert (results / "figures" / "fig5.pdf").exists()
    r = CliRunner().invoke(cli, ["table", "table2", "--results", str(results)])
    assert r.exit_code == 0, r.output
    for ext in ("csv", "md", "tex"):
        assert (results / "tables" / f"table2.{ext}").exists()
    r = CliRunner().invoke(cli, ["figure", "fig2", "--results", str(results)])
    assert r.exit_code != 0 and "no runs of experiment fig2" in str(r.exception)
    r = CliRunner().invoke(cli, ["report", "--results", str(results)])
    assert r.exit_code == 0, r.output
    text = (results / "REPORT.md").read_text()
    assert "cpu count" in text and "not measured" in text and "fig5.png" in text
    (results / "runs" / "fig5" / "junk.nc").unlink()


def test_open_mfdataset_stacks_a_sweep(swept):
    spec, results, _ = swept
    files = [run_path(results, r) for r in load_runs(spec)]
    ds = xr.open_mfdataset(files, combine="nested", concat_dim="run")
    assert ds.sizes["run"] == 2 and "density_error_mean" in ds
    ds.close()


def test_failed_run_is_recorded(tmp_path, monkeypatch):
    import lpsph.run.simulate

    def boom(*a, **k):
        raise RuntimeError("boom")

    monkeypatch.setattr(lpsph.run.simulate, "simulate", boom)
    runs = load_runs(write(tmp_path, spec_text()))
    summary = run_sweep(runs, tmp_path / "res")
    assert list(summary["status"]) == ["failed"] and "boom" in summary["reason"][0]
    nc = run_path(tmp_path / "res", runs[0])
    assert nc.with_name(nc.stem + ".failed.json").exists()


def test_dask_executor(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    runs = load_runs(write(tmp_path, spec_text("[sweep]\nsolver = [\"wcsph\", \"pcisph\"]\n",
                                               fixed=TINY + "dt = 1e-3\n")))
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  protocol="tcp", host="127.0.0.1", dashboard_address=None) as cluster:
        summary = run_sweep(runs, tmp_path / "res", executor="dask", scheduler=cluster.scheduler_address)
    assert list(summary["status"]) == ["complete", "complete"]
    assert all(run_path(tmp_path / "res", r).exists() for r in runs)
