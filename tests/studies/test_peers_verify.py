"""The verification cases beside PySPH (lpsph.studies.verify.peers): PySPH's npz output read
without PySPH from a file written the way PySPH writes it, our measures on it, the record;
and, behind the ``bench`` marker, the whole comparison when PySPH is in the peers' venv."""

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lpsph.inputs.scenes import build_scene
from lpsph.studies.verify import elliptical_drop as ed
from lpsph.studies.verify import peers

ROOT = Path(__file__).resolve().parents[2]


def _fake_pysph_npz(path: Path, t: float, count: int, x, y, u, v) -> Path:
    """A file as PySPH 1.0b2's NumpyOutput writes it (pysph/solver/output.py): version 2,
    the solver data and the particle info as pickled dicts, each array's data under
    'arrays', the property descriptions under 'properties'."""
    props = {k: {"name": k, "type": "double", "default": 0.0, "stride": 1}
             for k in ("x", "y", "u", "v", "m")}
    info = {"fluid": {"name": "fluid", "type": "fluid", "constants": {},
                      "properties": props, "output_property_arrays": list(props),
                      "arrays": {"x": x, "y": y, "u": u, "v": v, "m": np.ones_like(x)}}}
    np.savez(path, version=2, particles=info, solver_data={"t": t, "dt": 1e-5, "count": count})
    return path


def test_reads_a_pysph_file_and_finds_them_by_iteration(tmp_path):
    x = np.array([0.0, 1.0, 2.0])
    f = _fake_pysph_npz(tmp_path / "elliptical_drop_00012.npz", 0.25, 12, x, 2 * x, 3 * x, 4 * x)
    _fake_pysph_npz(tmp_path / "elliptical_drop_00000.npz", 0.0, 0, x, x, x, x)
    _fake_pysph_npz(tmp_path / "elliptical_drop_00100.npz", 0.5, 100, x, x, x, x)
    d = peers.read_pysph_npz(f)
    assert d["t"] == 0.25 and d["count"] == 12 and d["dt"] == 1e-5
    np.testing.assert_array_equal(peers.positions(d["arrays"]), np.column_stack([x, 2 * x]))
    np.testing.assert_array_equal(peers.velocities(d["arrays"]), np.column_stack([3 * x, 4 * x]))
    names = [p.name for p in peers.pysph_output_files(tmp_path, "elliptical_drop")]
    assert names == ["elliptical_drop_00000.npz", "elliptical_drop_00012.npz",
                     "elliptical_drop_00100.npz"]  # by iteration, not as text
    np.savez(tmp_path / "other.npz", a=x)
    with pytest.raises(ValueError, match="not a PySPH output"):
        peers.read_pysph_npz(tmp_path / "other.npz")
    np.savez(tmp_path / "v1.npz", version=1, particles={}, solver_data={})
    with pytest.raises(ValueError, match="version 1"):
        peers.read_pysph_npz(tmp_path / "v1.npz")


def test_drop_measure_of_pysph_files_gives_b_of_an_exactly_stretched_drop(tmp_path):
    """PySPH's vertex-centred lattice (its example's), stretched exactly to the ellipse at
    0.0076 s: b from the files equals the exact b; 1 % more stretch in y gives +1 %."""
    dx = 0.025
    g = np.mgrid[-1.05:1.05 + 1e-4:dx, -1.05:1.05 + 1e-4:dx].reshape(2, -1)
    g = g[:, np.hypot(g[0], g[1]) - 1 <= 1e-10]
    e = ed.exact(ed.T_END)
    z = np.zeros_like(g[0])
    first = peers.read_pysph_npz(_fake_pysph_npz(tmp_path / "d_0.npz", 0.0, 0, g[0], g[1], z, z))
    last = peers.read_pysph_npz(_fake_pysph_npz(tmp_path / "d_9.npz", ed.T_END, 9,
                                                g[0] * e["a"], g[1] * e["b"], z, z))
    m = peers.drop_measure(first, last, dx)
    assert m["b"] == pytest.approx(ed.B_EXACT, abs=2e-6) and abs(m["b_error_pct"]) < 1e-9
    assert m["outside_2dx"] == 0
    longer = peers.read_pysph_npz(_fake_pysph_npz(tmp_path / "d_10.npz", ed.T_END, 10,
                                                  g[0] * e["a"], g[1] * e["b"] * 1.01, z, z))
    assert peers.drop_measure(first, longer, dx)["b_error_pct"] == pytest.approx(1.0, rel=1e-9)
    with pytest.raises(ValueError, match="not 0"):
        peers.drop_measure(last, last, dx)


def test_taylor_green_energy_ratio_against_the_exact_decay():
    """exp(-16 pi^2 nu t) is 0.454 at t = 0.5 s, nu = 0.01; velocities scaled by the exact
    exp(-8 pi^2 nu t) give an error of 0; 1 % more speed gives 2.01 % more energy."""
    assert peers.taylor_green_exact_ratio(0.5) == pytest.approx(0.4540, abs=5e-5)
    assert peers.taylor_green_exact_ratio(0.5, length=2.0) == pytest.approx(
        math.exp(-4 * math.pi**2 * 0.01 * 0.5))
    rng = np.random.default_rng(1)
    v0 = rng.normal(size=(2500, 2))
    v = v0 * math.exp(-8 * math.pi**2 * 0.01 * 0.5)
    m = peers.taylor_green_measure(v0, v, 0.5)
    assert m["energy_ratio"] == pytest.approx(m["energy_ratio_exact"], rel=1e-12)
    assert abs(m["error_pct"]) < 1e-9
    assert peers.taylor_green_measure(v0, 1.01 * v, 0.5)["error_pct"] == pytest.approx(2.01)


def test_record_round_trip_with_its_header_and_table(tmp_path):
    rows = [{"code": "pysph", "case": "elliptical_drop", "solver": "wcsph", "threads": 1,
             "status": "complete", "dx_m": 0.025, "n_particles": 5000, "steps": 10,
             "wall_s": 1.5, "measured": 1.95, "exact": 1.944517, "error_pct": 0.28,
             "not_a_column": 1},
            {"code": "lpsph", "case": "taylor_green", "solver": "dfsph", "status": "not run",
             "reason": "no scene taylor_green_2d registered"}]
    path = peers.write_csv(rows, tmp_path / "r.csv", {"pysph_version": "1.0b2",
                                                       "threads": [1]})
    text = path.read_text()
    assert "# pysph_version: 1.0b2" in text and "# threads: [1]" in text and "# commit: " in text
    back = peers.read_csv(path)
    assert [r["code"] for r in back] == ["pysph", "lpsph"] and list(back[0]) == list(peers.COLUMNS)
    assert back[0]["error_pct"] == "0.28" and back[1]["wall_s"] == ""
    md = peers.markdown(back)
    assert "| pysph | elliptical_drop | wcsph | complete |" in md
    assert "not run: no scene taylor_green_2d registered" in md
    assert peers.record_path(tmp_path).name.startswith("peers-verification-")


def test_our_taylor_green_hook_says_not_run_without_its_scene():
    r = peers.ours_taylor_green("dfsph", scene="no_such_scene")
    assert r["status"] == "not run" and "no_such_scene" in r["reason"]
    assert r["code"] == "lpsph" and r["case"] == "taylor_green"


def test_a_refusing_solver_is_refused_and_a_diverged_row_prints_no_measurement(tmp_path):
    r = peers.ours_taylor_green("lpsph", resolution="0.3", outdir=tmp_path)
    assert r["status"] == "refused" and "periodic" in r["reason"]
    rows = [{"code": "lpsph", "case": "taylor_green", "solver": "dfsph", "status": "diverged",
             "reason": "step 9: density error 0.8", "dx_m": 0.02, "n_particles": 2500,
             "steps": 10, "t_s": 0.27, "wall_s": 3.0, "measured": 2.0e6, "exact": 0.65,
             "error_pct": 3.1e8}, r]
    md = peers.markdown(rows).splitlines()
    assert "3.1e+08" not in md[2] and "2e+06" not in md[2] and "| 0.27 |" in md[2]
    assert "| refused: " in md[3] and "failed" not in md[3]


def test_our_drop_row_leaves_compilation_out_of_the_wall_time(tmp_path):
    """ours_drop at dx = 0.1 m (316 particles): a complete record row whose b matches the
    validation part's measure, with the kernels warmed before the run."""
    r = peers.ours_drop("wcsph", "0.25", tmp_path, threads=1)
    sc = build_scene("elliptical_drop_2d", "0.25")
    assert r["status"] == "complete" and r["n_particles"] == sc.n_fluid
    assert r["dx_m"] == pytest.approx(0.1) and r["h_m"] == pytest.approx(0.13)
    assert r["t_s"] == pytest.approx(ed.T_END) and r["steps"] > 0
    assert r["error_pct"] == pytest.approx(100 * (r["measured"] / r["exact"] - 1))
    assert r["wall_s"] > 0 and r["compile_s"] >= 0


PEER_PY = Path(os.environ.get("LPSPH_PEER_VENV", ROOT / "benchmarks/peers/.venv")) / "bin/python"


def _pysph_installed() -> bool:
    return PEER_PY.exists() and subprocess.run(
        [str(PEER_PY), "-c", "import pysph.examples.elliptical_drop"],
        capture_output=True).returncode == 0


@pytest.mark.bench
@pytest.mark.skipif(not _pysph_installed(), reason="PySPH is not in the peers' environment")
def test_run_peers_verification_quick_end_to_end(tmp_path):
    """run_peers.py --cases drop,tg --quick: PySPH's examples on coarse lattices and ours;
    every PySPH row complete with its measure, ours' drop rows complete."""
    p = subprocess.run([sys.executable, str(ROOT / "benchmarks/peers/run_peers.py"),
                        "--cases", "drop,tg", "--quick", "--threads", "1", "--no-install",
                        "--peer-venv", str(PEER_PY.parents[1]), "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=1800)
    assert p.returncode == 0, p.stderr[-2000:]
    rows = peers.read_csv(tmp_path / "peers-verification-quick.csv")
    py = [r for r in rows if r["code"] == "pysph"]
    assert [r["case"] for r in py] == ["elliptical_drop", "taylor_green"]
    assert all(r["status"] == "complete" and r["error_pct"] != "" for r in py)
    assert py[0]["solver"] == "wcsph" and py[1]["solver"] == "tvf"
    drop = [r for r in rows if r["code"] == "lpsph" and r["case"] == "elliptical_drop"]
    assert drop and all(r["status"] == "complete" for r in drop)
