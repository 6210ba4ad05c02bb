"""`lpsph bench`: every field present and sane on a tiny scene; JSON valid; bad input.

The tests that load a script under benchmarks/ or its harness (benchmarks/harness.py) are
marked ``bench`` and run with ``make bench-test`` (``pytest -m bench``), not in the default run;
those of the command itself and of its records stay in it."""

import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lpsph.studies.bench import PHASES

ROOT = Path(__file__).resolve().parents[2]
BENCHMARKS = ROOT / "benchmarks"
if str(ROOT) not in sys.path:  # the repository root, for benchmarks.harness
    sys.path.insert(0, str(ROOT))
from benchmarks.harness import load_script  # noqa: E402

NUMERIC = ("n_fluid", "n_boundary", "threads", "steps", "us_per_particle_step",
           "us_per_fluid_particle_step", "us_per_particle_iteration", "ms_per_step",
           "peak_rss_mb", "state_bytes_per_particle", "compile_seconds",
           "wall_seconds", "dt")


def _lpsph(*args, cwd=None):
    return subprocess.run([sys.executable, "-c", "from lpsph.cli.main import main; main()", *args],
                          capture_output=True, text=True, cwd=cwd)


@pytest.mark.fresh_process
def test_bench_json_fields_and_csv(tmp_path):
    """Every field present, finite and positive; the phases fit inside the timed wall time
    and the main ones were timed; the wall, compile and setup times of both configurations
    fit inside the time the command took, measured here; memory figures bounded by the
    process's peak and by the arrays a state must hold at least."""
    t0 = time.perf_counter()
    p = _lpsph("bench", "hydrostatic_2d", "--solver", "wcsph", "--solver", "pcisph",
               "--resolution", "0.25", "--steps", "4", "--warmup", "1", "--format", "json",
               "--results", str(tmp_path), "--tag", "t")
    elapsed = time.perf_counter() - t0
    assert p.returncode == 0, p.stderr
    rows = [json.loads(ln) for ln in p.stdout.splitlines() if ln.strip()]
    assert [r["solver"] for r in rows] == ["wcsph", "pcisph"]
    # the configurations run one after the other, each in its own process
    assert sum(r["compile_seconds"] + r["setup_seconds"] + r["wall_seconds"] for r in rows) < elapsed
    for r in rows:
        assert r["status"] == "complete", r
        for k in NUMERIC:
            assert isinstance(r[k], (int, float)) and math.isfinite(r[k]) and r[k] > 0, (k, r[k])
        assert r["scene"] == "hydrostatic_2d" and r["steps"] == 4
        n = r["n_fluid"] + r["n_boundary"]
        assert (r["n_fluid"], r["n_boundary"]) == (75, 111)  # build_scene("hydrostatic_2d", "0.25")
        # memory: the growth over the warm-up baseline cannot exceed the process's peak; the
        # state holds at least x, v, rho, p per fluid particle and x, Psi per wall particle
        bpp = r["bytes_per_particle"]
        assert isinstance(bpp, (int, float)) and math.isfinite(bpp)
        assert 0 <= bpp <= r["peak_rss_mb"] * 2**20 / n
        assert (8 * 8 * r["n_fluid"] + 4 * 8 * r["n_boundary"]) / n <= r["state_bytes_per_particle"] < 4096
        assert set(PHASES) <= set(r["phase_seconds"])
        ph = r["phase_seconds"]
        timed = {k: v for k, v in ph.items() if k != "other"}  # "other" is the remainder
        assert sum(timed.values()) <= r["wall_seconds"] * (1 + 1e-9)
        assert 0 <= ph["other"] <= r["wall_seconds"]
        for k in ("neighbors", "density", "nonpressure", "pressure", "output"):
            assert ph[k] > 0, k
        # the per-step cost times the steps is the timed loop, inside the command's time
        assert r["us_per_particle_step"] * 1e-6 * n * r["steps"] < elapsed
        assert r["us_per_fluid_particle_step"] > r["us_per_particle_step"]
        assert 0 <= r["density_error_mean"] <= r["density_error_max"] < 0.5
        # the pair terms: every pass over the lists counted in its phase, each phase's time
        # per term finite and positive
        terms = r["pair_terms"]  # (WCSPH's density of a step: its last step's monitor pass)
        assert terms["pressure"] > 0 and terms.get("density", 0) + terms.get("monitor", 0) > 0
        assert r["pair_terms_per_step"] == pytest.approx(sum(terms.values()) / r["steps"])
        assert set(r["ns_per_pair_term"]) == set(terms)
        for k, v in r["ns_per_pair_term"].items():
            assert v == pytest.approx(ph[k] / terms[k] * 1e9) and v > 0
        assert r["ns_per_pair_term_pressure"] == r["ns_per_pair_term"]["pressure"]
    assert rows[0]["iterations_mean"] == 0 and rows[1]["iterations_mean"] >= 1
    # PCISPH's pressure phase: a force and a density pass per iteration over the same lists
    # (at rest the lists do not change), the walls' extrapolation over the wall pairs
    pc = rows[1]
    per_it = pc["pair_terms"]["pressure"] / (pc["iterations_mean"] * pc["steps"] + pc["steps"])
    assert pc["pair_terms"]["density"] / pc["steps"] < per_it
    assert "viscosity" not in rows[0]["passes"]  # alpha = mu = 0: no viscosity pass
    df = pd.read_csv(tmp_path / "bench" / "t.csv")
    assert len(df) == 2 and {"us_per_particle_step", "phase_neighbors_s", "numba"} <= set(df.columns)
    assert (tmp_path / "bench" / "t.md").read_text().count("| hydrostatic_2d |") == 2


def test_bench_bad_input_one_line(tmp_path):
    p = _lpsph("bench", "no_such_scene", "--results", str(tmp_path))
    assert p.returncode == 2
    assert p.stderr.count("\n") == 1 and "unknown scene" in p.stderr
    p = _lpsph("bench", "hydrostatic_2d", "--solver", "lpsph", "--lmax", "4q", "--results",
               str(tmp_path))
    assert p.returncode == 2 and p.stderr.startswith("Error:") and "Traceback" not in p.stderr


def test_records_carry_the_machine_and_render_side_by_side(tmp_path):
    from lpsph.studies.bench import render_records, write_record

    row = {"scene": "dam_break_2d", "solver": "pcisph", "lmax": "0", "resolution": "1",
           "threads": 1, "status": "complete", "ms_per_step": 4.0, "n_fluid": 10, "n_boundary": 2,
           "steps": 5, "us_per_particle_step": 1.0, "us_per_fluid_particle_step": 1.2,
           "iterations_mean": 3.0, "us_per_particle_iteration": 0.1, "density_error_mean": 0.01,
           "density_error_max": 0.02, "phase_seconds": {"pressure": 0.01},
           "bytes_per_particle": 100.0, "compile_seconds": 1.0}
    a = write_record([row], tmp_path / "a", "t")
    b = write_record([{**row, "ms_per_step": 6.0}], tmp_path / "b", "t")
    env = json.loads(a.read_text().splitlines()[0])["environment"]
    assert a.name == f"bench-t-{env['date'][:10]}-{env['commit']}.jsonl"
    assert {"host", "cpu_count", "python", "numba", "numpy", "commit"} <= set(env)
    again = write_record([row], tmp_path / "a", "t")  # one commit, one day: a record of its own
    assert again.name == a.name.replace(".jsonl", "-2.jsonl") and a.read_text() != ""
    text = render_records([a, b])
    assert text.count(f"host {env['host']}") == 2
    last = text.strip().splitlines()[-1]
    assert last.startswith("| dam_break_2d | pcisph |  | 1 | 1 | 4.000 | 6.000 | 1.50 |")


def test_write_rows_writes_every_row_with_the_environment_and_no_temporary_file(tmp_path):
    from lpsph.studies.bench import write_rows

    path = write_rows([{"a": 1}, {"a": 2}], tmp_path / "r.jsonl")
    rows = [json.loads(ln) for ln in path.read_text().splitlines()]
    assert [r["a"] for r in rows] == [1, 2]
    assert {"commit", "python", "numba"} <= set(rows[0]["environment"])
    assert write_rows([{"a": 3}], path, {"tag": "x"}) == path
    assert json.loads(path.read_text()) == {"a": 3, "environment": {"tag": "x"}}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.jsonl"]


@pytest.mark.bench
def test_paper_cost_extrapolates_an_interrupted_run_and_measures_a_finished_one(tmp_path):
    """benchmarks/paper_cost.py: a run stopped at a segment is extrapolated to its t_end at
    its own cost per simulated second; a complete one is measured; a missing one is not run."""
    from lpsph.run.loop import Stop
    from lpsph.run.simulate import Outputs, simulate
    from lpsph.sweep.runner import run_path
    from lpsph.sweep.spec import load_runs

    pc = load_script(BENCHMARKS / "paper_cost.py")
    toml = tmp_path / "tiny.toml"
    toml.write_text('schema_version = 1\nname = "tiny"\nscene = "dam_break_2d"\n'
                    '[sweep]\nsolver = ["pcisph", "wcsph", "ilpsph"]\n'
                    '[fixed]\nresolution = "0.3"\nt_end = 0.01\n')
    runs = load_runs(toml)
    res = tmp_path / "res"
    a = simulate(runs[0].config, Outputs(run_path(res, runs[0]), attrs=runs[0].attrs()),
                 threads=1, stop=Stop(time=0.004))
    b = simulate(runs[1].config, Outputs(run_path(res, runs[1]), attrs=runs[1].attrs()),
                 threads=1)
    ra, rb, rc = (pc._row("tiny", r, run_path(res, r)) for r in runs)
    assert ra["status"] == "interrupted" and ra["basis"].startswith("extrapolated")
    assert ra["cost_seconds"] == pytest.approx(a.wall_seconds * 0.01 / a.t)
    assert rb["basis"] == "measured" and rb["cost_seconds"] == pytest.approx(b.wall_seconds)
    assert rc["status"] == "not run"


@pytest.mark.bench
def test_paper_cost_render_sets_each_run_beside_an_older_record(tmp_path):
    """benchmarks/paper_cost.py render --compare: runs matched by run id, the ratio new / old
    per run and over the runs both records cost; the segments paragraph only when a run is
    extrapolated."""
    pc = load_script(BENCHMARKS / "paper_cost.py")
    meta = {"study": "paper-cost", "name": "x", "commit": "abc", "date": "2026-01-01",
            "machine": "x86_64", "cpus": 2, "python": "3.11", "numba": "0.68"}

    def row(rid, cost, basis="measured", status="complete"):
        return {"spec": "s", "run_id": rid, "label": rid, "t_end": 1.0, "status": status,
                "n_fluid": 10, "t_final": 1.0, "steps": 5, "threads": 1, "wall_seconds": cost,
                "iterations_mean": 1.0, "basis": basis, "cost_seconds": cost}

    def write(name, m, rows):
        p = tmp_path / name
        p.write_text("\n".join(json.dumps(r) for r in [{"meta": m}, *rows]) + "\n")
        return p

    old = write("old.jsonl", meta, [row("a", 100.0), row("b", 50.0),
                                    {"spec": "s", "run_id": "c", "label": "c", "t_end": 1.0,
                                     "status": "not run", "basis": "not run"}])
    new = write("new.jsonl", {**meta, "cpu": "Some CPU", "how": "one at a time"},
                [row("a", 80.0), row("b", 60.0), row("c", 7200.0)])
    md = pc.render([new], old)
    line_a = next(ln for ln in md.splitlines() if ln.startswith("| s | a |"))
    assert line_a.endswith("| 100 | 0.80 |")
    line_c = next(ln for ln in md.splitlines() if ln.startswith("| s | c |"))
    assert line_c.endswith("| | |")  # not costed before: no ratio
    total = next(ln for ln in md.splitlines() if ln.startswith("| all |"))
    assert total.endswith(f"| {150 / 3600:.2f} | {140 / 150:.2f} |")  # a and b only
    assert "Some CPU" in md and "one at a time" in md
    assert pc.SEGMENTS not in pc.page([new], old)
    ext = write("ext.jsonl", meta, [row("a", 80.0, basis="extrapolated from t = 0..0.5 s",
                                        status="interrupted")])
    assert pc.SEGMENTS in pc.page([ext])


@pytest.mark.bench
def test_pair_layouts_each_pair_once_passes_match_numpy():
    """benchmarks/experiments/pair_layouts/: the density, force and divergence passes that
    visit each pair once give the sums over the full rows, computed in NumPy from the same
    lists and stored F (3D tank, slabs of both parities)."""
    from lpsph.core.kernels import f_cubic_r2, w_cubic_r2
    from lpsph.solvers.pairs import slab_starts

    fp_mod = load_script(BENCHMARKS / "experiments" / "pair_layouts" / "pair_layouts.py")
    run = load_script(BENCHMARKS / "floor_probe.py").probe_state("hydrostatic_3d", "0.3")
    st, c = run.state, run.fluid.consts
    st.mark_lists()
    x, n, idx, cnt, k0 = st.x, st.n, st.nf.idx, st.nf.cnt, st.nf.k0
    slabs = slab_starts(st.grid)
    assert slabs.shape[0] - 1 >= 4
    off = np.zeros(n, np.int64)
    off[1:] = np.cumsum(cnt)[:-1]
    rng = np.random.default_rng(1)
    q = rng.uniform(1e-4, 2e-3, n)
    u = rng.normal(size=(n, 3))
    i_of = np.repeat(np.arange(n), cnt)
    j_of = np.concatenate([idx[i, : cnt[i]] for i in range(n)])
    d = x[i_of] - x[j_of]
    r2 = (d * d).sum(1)
    w = np.array([w_cubic_r2(v, c.inv_h, c.sig) for v in r2])
    f = np.array([f_cubic_r2(v, c.inv_h, c.sig) for v in r2])
    rho = np.bincount(i_of, w, n)
    force = np.stack([np.bincount(i_of, -c.m * (q[i_of] + q[j_of]) * f * d[:, a], n)
                      for a in range(3)], 1)
    rate = c.m * np.bincount(i_of, f * ((u[i_of] - u[j_of]) * d).sum(1), n)
    out1, out3 = np.zeros(n), np.zeros((n, 3))
    fp_mod.density_once(x, idx, cnt, k0, slabs, c.inv_h, c.sig, out1)
    np.testing.assert_allclose(out1, rho, rtol=1e-12)
    fp_mod.force_f_once(x, q, idx, cnt, off, k0, slabs, c.m, f, out3)
    np.testing.assert_allclose(out3, force, rtol=1e-9, atol=1e-12 * np.abs(force).max())
    fp_mod.rate_f_once(x, u, idx, cnt, off, k0, slabs, c.m, f, out1)
    np.testing.assert_allclose(out1, rate, rtol=1e-9, atol=1e-12 * np.abs(rate).max())


@pytest.mark.bench
@pytest.mark.parametrize("dim", [2, 3])
def test_query_variants_find_the_library_pairs(dim):
    """benchmarks/experiments/query_variants/query_variants.py: every variant it times finds the
    pairs of the library's query (the half stencil its rows entry for entry, k0 too), and the
    library's pairs are the NumPy brute-force pairs closer than the radius (jittered lattice,
    2D and 3D)."""
    qv = load_script(BENCHMARKS / "experiments" / "query_variants" / "query_variants.py")
    rng = np.random.default_rng(3)
    side = 11 if dim == 3 else 36
    axes = [np.arange(side) * 0.1] * dim + [np.zeros(1)] * (3 - dim)
    x = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    x[:, :dim] += rng.uniform(-0.03, 0.03, (x.shape[0], dim))
    radius = 0.2
    cases, pairs = qv.variants(x, radius, capacity=64)
    d2 = ((x[:, None, :] - x[None, :, :]) ** 2).sum(-1)
    assert pairs == int((d2 < radius * radius).sum())
    for name, setup in cases:
        call, check = setup()
        call()
        assert check().startswith("same"), name


@pytest.mark.bench
def test_fastest_call_keeps_the_fastest_timed_call(monkeypatch):
    """One untimed call, then repeats timed ones; the shortest interval is returned."""
    from benchmarks import harness as bm

    ticks = iter([0.0, 3.0, 10.0, 11.5, 20.0, 22.0])  # intervals 3.0, 1.5, 2.0
    monkeypatch.setattr(bm.time, "perf_counter", lambda: next(ticks))
    calls = []
    assert bm.fastest_call(lambda: calls.append(1), repeats=3) == 1.5
    assert len(calls) == 4


@pytest.mark.bench
def test_load_script_kernels_load_from_the_cache_in_a_later_process():
    """A cached kernel of a script loaded with load_script runs in a later process, which
    loads it from numba's disk cache: a script module left out of sys.modules is cached as
    "<dynamic>" (or by a name the later process cannot import), and there that load fails
    (pair_layouts' each-pair-once density on a two-particle row, which imports floor_probe)."""
    code = (f"import sys; sys.path.insert(0, {str(ROOT)!r}); import numpy as np; "
            "from benchmarks.harness import load_script; "
            f"m = load_script({str(BENCHMARKS / 'experiments' / 'pair_layouts' / 'pair_layouts.py')!r}); "
            "x = np.zeros((2, 3)); x[1, 0] = 0.5; o = np.zeros(2); "
            "i1 = lambda *v: np.array(v, np.int64); "
            "m.density_once(x, np.array([[1], [0]], np.int64), i1(1, 1), i1(0, 1), i1(0, 1, 2), "
            "1.0, 1.0, o); print(o[0], o[1])")
    outs = [subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           timeout=300) for _ in range(2)]
    for o in outs:
        assert o.returncode == 0, o.stderr[-2000:]
    assert outs[0].stdout == outs[1].stdout
    a, b = map(float, outs[0].stdout.split())
    assert a == b > 0  # w(0) + w(0.5) at each end of the pair


@pytest.mark.bench
def test_compare_runs_finds_a_changed_run_and_one_stopped_earlier(tmp_path):
    """benchmarks/compare_runs.py: equal run files are equal; a changed value is named; a run
    stopped earlier with the same steps up to there is reported as such."""
    from tests.pipeline.runfiles import write_run

    cr = load_script(BENCHMARKS / "compare_runs.py")
    for res, err, steps in (("a", 0.002, 6), ("b", [0.002] * 3 + [0.003] * 3, 6)):
        write_run(tmp_path / res, "e", solver="wcsph", label="W", error_mean=err, steps=steps)
        write_run(tmp_path / res, "e", solver="pcisph", label="P", steps=6 if res == "a" else 4,
                  status="complete" if res == "a" else "diverged")
    fa = cr.runs_by_label(tmp_path / "a" / "runs" / "e")
    fb = cr.runs_by_label(tmp_path / "b" / "runs" / "e")
    assert cr.compare(fa[("W", False)], fa[("W", False)]) == []
    assert any("density_error_mean differs" in w for w in cr.compare(fa[("W", False)], fb[("W", False)]))
    stopped = cr.compare(fa[("P", False)], fb[("P", False)])
    assert any("every series equal for its 4 steps" in w for w in stopped)
    assert any(w.startswith("status: complete -> diverged") for w in stopped)
