"""The cavity part (lpsph.studies.verify.cavity): Ghia's data, the centre-line interpolation
and its RMS on synthetic fields, and the part with one solver at a coarse resolution."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from lpsph import LpsphError
from lpsph.core.kernels import sigma
from lpsph.studies.verify import cavity as cv


def test_ghia_tables_have_17_points_per_line_from_wall_to_wall():
    g = cv.load_ghia(100.0)
    for name in ("u_vertical", "v_horizontal"):
        s, val = g[name]
        assert s.size == 17 and s[0] == 0.0 and s[-1] == 1.0 and (np.diff(s) > 0).all()
    assert g["u_vertical"][1][-1] == 1.0 and g["u_vertical"][1][0] == 0.0
    assert cv.load_ghia(1000.0)["u_vertical"][1].min() < g["u_vertical"][1].min()
    with pytest.raises(LpsphError, match="100 and 1000"):
        cv.load_ghia(400.0)
    s, v = cv.interior(*g["v_horizontal"])
    assert s.size == 15 and (s > 0).all() and (s < 1).all()


def _lattice_fluid(n=50, h_over_dx=1.2):
    dx = 1.0 / n
    g = (np.arange(n) + 0.5) * dx
    xx, yy = np.meshgrid(g, g, indexing="ij")
    x = np.stack([xx.ravel(), yy.ravel(), np.zeros(n * n)], 1)
    h = h_over_dx * dx
    return x, SimpleNamespace(mass=1000.0 * dx * dx, inv_h=1.0 / h, sig=sigma(h, 2),
                              support=2 * h)


def test_a_field_through_ghias_points_gives_a_small_rms_and_a_shift_its_size():
    """A velocity field linear in x and y is interpolated exactly by the Shepard sum away
    from the walls; a field that passes through Ghia's points (piecewise linear between
    them) gives an RMS of the interpolation's smoothing only, and adding 0.03 U to it adds
    3 % to the RMS."""
    x, fluid = _lattice_fluid()
    rho = np.full(x.shape[0], 1000.0)
    v = np.zeros_like(x)
    v[:, 0] = 0.3 * x[:, 0] - 0.2 * x[:, 1]
    pts = np.array([[0.5, 0.3], [0.4, 0.6]])
    got = cv.interpolate_velocity(x, v, rho, fluid, pts, 0)
    np.testing.assert_allclose(got, 0.3 * pts[:, 0] - 0.2 * pts[:, 1], atol=1e-12)
    g = cv.load_ghia(100.0)
    v[:, 0] = np.interp(x[:, 1], *g["u_vertical"])
    v[:, 1] = np.interp(x[:, 0], *g["v_horizontal"])
    lines = cv.centre_lines(x, v, rho, fluid, g, 1.0, 1.0)
    r = cv.rms_against_ghia(lines)
    assert r["error_pct"] == max(r["rms_u_vertical_pct"], r["rms_v_horizontal_pct"]) < 1.5
    v[:, 0] += 0.03
    assert cv.rms_against_ghia(cv.centre_lines(x, v, rho, fluid, g, 1.0, 1.0))[
        "rms_u_vertical_pct"] == pytest.approx(np.hypot(3.0, r["rms_u_vertical_pct"]), abs=0.5)


def test_energy_change_over_the_last_second():
    t = np.linspace(0.0, 5.0, 501)
    assert cv.energy_change_pct(t, np.full_like(t, 2.0)) == 0.0
    assert cv.energy_change_pct(t, 1.0 + 0.01 * t) == pytest.approx(100 * 0.01 / 1.05)
    assert math.isnan(cv.energy_change_pct(t[:50], np.ones(50)))


def test_part_writes_its_table_and_figure(tmp_path, monkeypatch):
    """WCSPH at 20 x 20 particles to 0.05 s (far from steady: the table's shape, not a
    result); the LPSPH-type solvers' row says why they are not run."""
    monkeypatch.setattr(cv, "cavity_solvers", lambda: (
        ("WCSPH", {"solver": "wcsph"}, ""), ("LPSPH", {"solver": "lpsph"}, cv.NOT_RUN)))
    paths = cv.cavity_part(tmp_path, ("0.4",), t_end=0.05)
    assert {p.name for p in paths} == {"cavity.csv", "cavity_profiles.csv", "cavity.md",
                                       "cavity.png", "cavity.pdf"}
    import pandas as pd

    df = pd.read_csv(tmp_path / "cavity.csv")
    w, lp = df.iloc[0], df.iloc[1]
    assert w.status == "complete" and w.t == pytest.approx(0.05) and w.wall_s > 0
    assert w.error_pct == max(w.rms_u_vertical_pct, w.rms_v_horizontal_pct) > 0
    assert math.isnan(w.ke_change_pct)  # shorter than the 1 s window
    assert lp.status == "refused" and "free-surface" in lp.reason
    assert {n for n, rec in cv.registry.solvers().items() if rec.takes_lmax} == {"lpsph", "ilpsph"}
    prof = pd.read_csv(tmp_path / "cavity_profiles.csv")
    assert len(prof) == 30 and prof.value.notna().all()
