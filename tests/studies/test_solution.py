"""`lpsph bench --to-solution` (lpsph.studies.solution): the shared density-error measurement
against a NumPy reference and on the sampled-positions path, the time means, the eta secant,
the record; the quick run of both codes end to end is marked ``bench`` (make bench-test)."""

import math
import re
import subprocess
import sys

import numpy as np
import pytest

from lpsph.studies import solution as tts


def _run(scene="dam_break_3d", steps=3, **params):
    from lpsph.inputs.config import resolve
    from lpsph.run.loop import StepLoop, setup

    run = setup(resolve(scene, {"solver": "dfsph", **params}))
    loop = StepLoop(run, t_end=1.0)
    for _ in range(steps):
        assert loop.advance() is None
    return run


def _reference_error(x, xb, psi, m, h, dim, rho0):
    """(mean, max) of max(rho_i/rho0 - 1, 0), rho_i = sum_f m W + sum_b psi_b W, all pairs
    (NumPy, cubic spline of Monaghan 1992: sigma 1/(pi h^3) in 3D, 10/(7 pi h^2) in 2D)."""
    sig = 1.0 / (math.pi * h**3) if dim == 3 else 10.0 / (7.0 * math.pi * h**2)

    def w(r):
        q = r / h
        return sig * np.where(q < 1, 1 - 1.5 * q**2 + 0.75 * q**3,
                              np.where(q < 2, 0.25 * (2 - q) ** 3, 0.0))

    rf = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    rb = np.linalg.norm(x[:, None, :] - xb[None, :, :], axis=2)
    rho = m * w(rf).sum(1) + (psi[None, :] * w(rb)).sum(1)
    e = np.maximum(rho / rho0 - 1.0, 0.0)
    return e.mean(), e.max()


@pytest.mark.parametrize("scene, params", [("dam_break_3d", {"particles_across": 4}),
                                           ("dam_break_2d", {"resolution": "0.25"})])
def test_density_probe_equals_the_numpy_reference_on_moved_positions(scene, params):
    """The probe's error of a run's positions after some steps (compressed at the walls) is
    the all-pairs NumPy sum's, with the scene's wall particles and masses."""
    run = _run(scene, steps=5, **params)
    st, fl = run.state, run.fluid
    x = st.x.copy()
    probe = tts.DensityProbe(run.scene, fl)
    mean, mx = probe.measure(x)
    ref = _reference_error(x, st.xb, st.psi, fl.mass, fl.h, fl.dim, fl.rho0)
    assert mx > 0  # something to measure
    assert (mean, mx) == pytest.approx(ref, rel=1e-9, abs=1e-15)


def test_density_probe_same_numbers_on_the_sampled_positions_path(tmp_path):
    """Our own positions sent down SPlisHSPlasH's path (float32, another particle order, saved
    and loaded as samples.npz) give our numbers: in another order to the sums' rounding, in
    float32 to its own; a second probe of the same scene agrees; fewer particles are measured too."""
    run = _run("dam_break_3d", steps=5, particles_across=4)
    c = run.state.x.mean(axis=0)
    x = c + 0.98 * (run.state.x - c)  # squeezed: errors of some per cent to compare
    a = tts.DensityProbe(run.scene, run.fluid)
    ref = a.measure(x)
    perm = np.random.default_rng(3).permutation(x.shape[0])
    np.savez(tmp_path / "samples.npz", x=np.stack([x[perm].astype(np.float32)] * 2))
    loaded = np.load(tmp_path / "samples.npz")["x"]
    b = tts.DensityProbe(run.scene, run.fluid)
    got = [b.measure(xi) for xi in loaded]
    assert got[0] == got[1]
    # float32 positions (SPlisHSPlasH's Real) move rho by about 1e-6 rho0: the floor of the
    # measurement, three orders below their default maxError of 0.1 %
    assert ref[0] > 1e-2 and got[0] == pytest.approx(ref, abs=1e-6)
    assert a.measure(x[perm]) == pytest.approx(ref, rel=1e-12)
    assert a.measure(x) == ref  # the probe keeps no state between calls
    fewer = a.measure(x[: x.shape[0] // 2])
    assert fewer != ref and a.measure(x) == ref


def test_error_summary_and_sampling_rule():
    s = tts.error_summary([(0.01, 0.1), (0.03, 0.5), (0.02, 0.3)])
    assert s == pytest.approx({"error_mean": 0.02, "error_max_mean": 0.3, "error_max": 0.5})
    assert tts.error_summary([])["error_mean"] is None
    assert tts.sample_due(0.0101, 0.01, 1.0) and not tts.sample_due(0.0099, 0.01, 1.0)
    assert tts.sample_due(1.0, 2.0, 1.0)  # the last step always


def test_match_parameter_finds_the_target_and_stops_where_eta_does_not_move_the_error():
    runs = []

    def measure(eta):  # error = 0.05 eta^0.6
        runs.append(eta)
        return {"status": "complete", "eta": eta, "error_mean": 0.05 * eta**0.6}

    best, tries = tts.match_parameter(measure, target=1e-3, x0=0.01, runs=6)
    assert abs(best["error_mean"] / 1e-3 - 1) <= 0.05 and len(tries) <= 4
    assert best["eta"] == pytest.approx((1e-3 / 0.05) ** (1 / 0.6), rel=0.1)
    best, tries = tts.match_parameter(
        lambda e: {"status": "complete", "dt_max": e, "error_mean": 2e-4}, target=1e-3, x0=0.01,
        key="dt_max", runs=6)
    assert len(tries) == 2 and best["dt_max"] == 0.01
    best, tries = tts.match_parameter(lambda e: {"status": "failed", "reason": "x"}, 1e-3, 0.01)
    assert len(tries) == 1 and best["status"] == "failed"


def test_record_csv_has_the_columns_and_the_settings_in_its_header(tmp_path):
    r = {"status": "complete", "eta": 0.01, "wall_seconds": 1.5, "steps": 10, "dt_mean": 1e-3,
         "dt_min": 5e-4, "dt_limits": {"velocity": 7, "dt_max": 3}, "iterations_mean": 2.0,
         "error_mean": 1e-3, "error_max_mean": 1e-2, "error_max": 2e-2}
    rows = [tts.to_row("dam_break_3d", "dfsph", 1, "lpsph", "run", r, 1.0),
            tts.to_row("dam_break_3d", "dfsph", 1, "splishsplash", "run",
                       {"status": "not installed", "reason": "no venv"}, 1.0, 0.1)]
    path = tts.write_csv(rows, tmp_path / "t.csv", {"splishsplash": {"cflMethod": 1}})
    text = path.read_text()
    assert "# splishsplash: {\"cflMethod\": 1}" in text and "# commit: " in text
    assert "# lpsph_version: " in text and "# splishsplash_version: not run" in text
    back = tts.read_csv(path)
    need = {"case", "solver", "threads", "code", "wall_s", "steps", "dt_mean_s",
            "iterations_mean", "error_mean_pct", "error_max_mean_pct"}
    assert need <= set(back[0]) and [b["code"] for b in back] == ["lpsph", "splishsplash"]
    assert float(back[0]["error_mean_pct"]) == pytest.approx(0.1)
    assert back[0]["dt_limits"] == "dt_max:3;velocity:7" and back[1]["wall_s"] == ""
    assert tts.record_path(tmp_path).name.startswith("time_to_solution-")
    assert "| dfsph |" in tts.markdown(back)


def test_summary_sets_the_matched_run_beside_theirs_and_no_ratio_of_a_failed_run(tmp_path):
    done = {"status": "complete", "steps": 10, "dt_mean": 1e-3, "iterations_mean": 2.0,
            "error_mean": 1e-3, "error_max_mean": 1e-2, "error_max": 2e-2}
    rows = [tts.to_row("c", "dfsph", 1, "splishsplash", "run", dict(done, wall_seconds=10.0), 1.0,
                       0.1),
            tts.to_row("c", "dfsph", 1, "lpsph", "match_try", dict(done, wall_seconds=2.0,
                                                                   eta=0.01), 1.0),
            tts.to_row("c", "dfsph", 1, "lpsph", "matched", dict(done, wall_seconds=4.0,
                                                                 eta=0.005, steps=12), 1.0),
            tts.to_row("c", "dfsph", 2, "splishsplash", "run",
                       {"status": "diverged", "reason": "nan"}, 1.0, 0.1),
            tts.to_row("c", "dfsph", 2, "lpsph", "matched", dict(done, wall_seconds=3.0,
                                                                 eta=0.005), 1.0)]
    back = tts.read_csv(tts.write_csv(rows, tmp_path / "t.csv", {}))
    one, two = tts.summary(back)
    cols = tts.SUMMARY_COLUMNS
    assert one[cols[3]] == "10" and one[cols[4]] == "4" and one[cols[5]] == "0.40"
    assert one[cols[6]] == "10 / 12" and "(eta 0.005)" in one[cols[9]]
    assert two[cols[3]] == "diverged" and two[cols[5]] == "-" and two[cols[4]] == "3"
    table = tts.summary_markdown(back).splitlines()
    assert len(table) == 4 and len(table[0].split(" | ")) == len(cols) <= 10


def test_newest_rows_order_one_days_records_by_their_time_and_keep_each_match_route(tmp_path):
    """Of one day's records the later written wins (not the later name), and a solver matched
    on eta and on dt keeps the newest record of each."""
    done = {"status": "complete", "steps": 10, "dt_mean": 1e-3, "iterations_mean": 2.0,
            "error_mean": 1e-3, "wall_seconds": 1.0}

    def record(name, when, route, eta):
        rows = [tts.to_row("c", "dfsph", 1, "splishsplash", "run", done, 1.0, 0.1),
                tts.to_row("c", "dfsph", 1, "lpsph", "matched", dict(done, eta=eta), 1.0)]
        p = tts.write_csv(rows, tmp_path / name, {"lpsph": {"match_error": route}})
        p.write_text(re.sub(r"# date: \S+", f"# date: 2026-01-01T{when}", p.read_text()))
        return p

    record("time_to_solution-2026-01-01-fff0000.csv", "09:00:00", "eta", 0.003)  # older
    record("time_to_solution-2026-01-01-0000aaa.csv", "10:00:00", "eta", 0.002)  # newer
    record("time_to_solution-2026-01-01-bbb1111.csv", "11:00:00", "dt", 0.01)
    found = {p.name: rows for p, rows in tts.newest_rows(tmp_path)}
    assert set(found) == {"time_to_solution-2026-01-01-0000aaa.csv",
                          "time_to_solution-2026-01-01-bbb1111.csv"}
    assert tts.matched_on(tts.read_settings(tmp_path / "time_to_solution-2026-01-01-bbb1111.csv")) == "dt"
    assert tts.matched_on({}) == "none"


def test_to_solution_refuses_an_unknown_case():
    with pytest.raises(Exception, match="unknown case"):
        tts.case_setup("nope", quick=False)


@pytest.mark.bench
def test_quick_time_to_solution_end_to_end(tmp_path):
    """`lpsph bench --to-solution --quick --threads 1 --record DIR`: our row complete to t_end
    with its measured and own errors equal (DFSPH's final density is the summation of the
    probe); SPlisHSPlasH's row complete and measured where pysplishsplash is installed in the
    peers' environment, said why not otherwise; a quick run writes no record."""
    p = subprocess.run([sys.executable, "-c", "from lpsph.cli.main import main; main()",
                        "bench", "--to-solution", "--quick", "--threads", "1",
                        "--results", str(tmp_path), "--record", str(tmp_path / "rec")],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert not (tmp_path / "rec").exists() and "no record written" in p.stderr
    rows = {r["code"]: r for r in tts.read_csv(tmp_path / "bench" / "time_to_solution-quick.csv")}
    o, s = rows["lpsph"], rows["splishsplash"]
    assert o["status"] == "complete" and float(o["t_final_s"]) == pytest.approx(0.05)
    assert int(o["steps"]) > 0 and float(o["wall_s"]) > 0 and int(o["samples"]) > 1
    assert float(o["error_mean_pct"]) == pytest.approx(float(o["own_error_mean_pct"]), rel=1e-6)
    if tts.splash_ready(tts.peer_python()) is None:
        assert s["status"] == "complete", s["reason"]
        assert int(s["steps"]) > 0 and float(s["error_max_pct"]) >= float(s["error_mean_pct"])
        assert s["n_fluid"] == o["n_fluid"] and "initial" in s["dt_limits"]
        assert "2.19" in s["version"]
    else:
        assert s["status"] == "not installed" and s["reason"]


def test_bench_needs_a_scene_without_to_solution_and_a_known_case_with_it():
    from click.testing import CliRunner
    from lpsph.cli.main import cli

    r = CliRunner().invoke(cli, ["bench"])
    assert r.exit_code == 2 and "missing argument SCENE" in r.output
    r = CliRunner().invoke(cli, ["bench", "--to-solution", "water_drop_3d", "--threads", "1",
                                 "--peer-venv", "/nonexistent"])
    assert r.exit_code != 0 and "unknown case 'water_drop_3d'" in r.output + str(r.exception)


def test_scene_parameters_set_on_the_command_line_build_both_codes_scenes():
    c = tts.case_setup("dam_break_3d", quick=True)
    left = tts.scene_overrides(c, {"particles_across": "6", "eta": "0.02"})
    assert c["params"] == {"particles_across": 6} and left == {"eta": "0.02"}


def test_match_parameter_starts_from_a_result_already_measured():
    runs = []

    def measure(dt):
        runs.append(dt)
        return {"status": "complete", "dt_max": dt, "error_mean": 0.5 * dt}

    first = {"status": "complete", "dt_max": 1e-3, "error_mean": 5e-4}
    best, tries = tts.match_parameter(measure, 2e-3, 1e-3, "dt_max", runs=4, first=first)
    assert runs[0] == pytest.approx(4e-3) and first not in tries
    assert best["dt_max"] == pytest.approx(4e-3)


def test_match_goes_on_over_dt_where_eta_does_not_move_the_error(monkeypatch):
    """A solver at its minimum iterations: the error follows dt alone. The eta secant stops
    after two runs, the dt secant starts from the nearest of them and meets the target; no
    more runs than --match-runs in all; --match-on dt skips eta."""
    jobs = []

    def fake(job, timeout=None):
        jobs.append(job)
        dt = job["overrides"].get("dt", 1e-3)
        return {"status": "complete", "eta": job["eta"] or 0.01, "dt_max": dt,
                "error_mean": 0.1 * dt**1.5}

    monkeypatch.setattr(tts, "run_ours_isolated", fake)
    ctx = {"base": {"scene": "dam_break_3d", "overrides": {}, "t_end": 1.0}, "label": "x",
           "eta": None, "match": "eta", "match_runs": 5, "timeout": None, "log": lambda m: None}
    target = 0.1 * 4e-3**1.5
    best, tries, eta, dt = tts._match(ctx, "dfsph", 1, target)
    assert abs(best["error_mean"] / target - 1) <= 0.05 and dt == pytest.approx(4e-3, rel=0.04)
    assert len(jobs) == len(tries) <= 5 and "dt" not in jobs[0]["overrides"]
    assert jobs[1]["eta"] != jobs[0]["eta"] and "dt" in jobs[2]["overrides"]
    jobs.clear()
    best, tries, eta, dt = tts._match(dict(ctx, match="dt"), "dfsph", 1, target)
    assert all(j["eta"] is None for j in jobs) and dt == pytest.approx(4e-3, rel=0.04)
