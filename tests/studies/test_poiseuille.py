"""The Poiseuille part (lpsph.studies.verify.poiseuille): the binned profile and its L2 error
on synthetic fields, and the part with one solver at a coarse resolution."""

import math

import numpy as np
import pytest

from lpsph.inputs.poiseuille_scene import poiseuille_velocity
from lpsph.inputs.scenes import SCENES
from lpsph.studies.verify import poiseuille as po

F, L, NU, VMAX = 1e-4, 1e-3, 1e-6, 1.25e-5


def _exact_field(t, res="1", jitter=0.0):
    sc = SCENES["poiseuille_2d"].make(res)
    x = sc.x_fluid.copy()
    x[:, 1] += jitter * sc.dx * np.sin(np.arange(x.shape[0]))
    v = np.zeros_like(x)
    v[:, 0] = poiseuille_velocity(x[:, 1], t, F, L, NU)
    return sc, x, v


def test_profile_bins_the_rows_and_an_exact_field_has_no_error():
    sc, x, v = _exact_field(0.1)
    y, vx = po.profile(x, v, sc.dx, L)
    assert y.size == 20
    np.testing.assert_allclose(y, (np.arange(20) + 0.5) * sc.dx, rtol=1e-12)
    assert po.l2_error_pct(y, vx, 0.1, F, L, NU, VMAX) < 1e-9
    # particles displaced within their rows: a bin's mean of an exact field is near exact
    sc, x, v = _exact_field(1.0, jitter=0.3)
    y, vx = po.profile(x, v, sc.dx, L)
    assert po.l2_error_pct(y, vx, 1.0, F, L, NU, VMAX) < 0.5
    # 1 % too fast everywhere at steady state: an L2 error of 1 % of the profile's RMS
    y, vx = po.profile(*_exact_field(10.0)[1:], sc.dx, L)
    rms = np.sqrt(np.mean(poiseuille_velocity(y, 10.0, F, L, NU) ** 2)) / VMAX
    assert po.l2_error_pct(y, 1.01 * vx, 10.0, F, L, NU, VMAX) == pytest.approx(rms, rel=1e-9)
    assert math.isnan(po.l2_error_pct(np.zeros(0), np.zeros(0), 1.0, F, L, NU, VMAX))


def test_part_writes_its_table_and_figure(tmp_path, monkeypatch):
    """WCSPH at 10 particles across to 0.12 s: the table with the errors at 0.01 s, 0.1 s and
    the end (error_pct the last), the profiles and the figure; LPSPH refuses the scene."""
    monkeypatch.setattr(po, "p_solvers", lambda: (("WCSPH", {"solver": "wcsph"}),
                                                  ("LPSPH", {"solver": "lpsph"})))
    paths = po.poiseuille_part(tmp_path, ("0.5",), t_end=0.12)
    assert {p.name for p in paths} == {"poiseuille.csv", "poiseuille_profiles.csv",
                                       "poiseuille.md", "poiseuille.png", "poiseuille.pdf"}
    import pandas as pd

    df = pd.read_csv(tmp_path / "poiseuille.csv")
    w, lp = df.iloc[0], df.iloc[1]
    assert w.status == "complete" and w.dx == pytest.approx(1e-4) and w.wall_s > 0
    assert w["t_0.01s"] == pytest.approx(0.01, abs=2e-3) and w["t_0.1s"] == pytest.approx(0.1, abs=2e-3)
    assert w.t_end == pytest.approx(0.12)
    assert w.error_pct == w.l2_pct_end
    for c in ("l2_pct_0.01s", "l2_pct_0.1s", "l2_pct_end"):
        assert 0 < w[c] < 10, c
    assert lp.status == "refused" and "periodic" in lp.reason
    prof = pd.read_csv(tmp_path / "poiseuille_profiles.csv")
    assert set(prof.time) == {"0.01s", "0.1s", "end"} and len(prof) == 3 * 10


def test_validate_runs_the_flow_parts_and_reads_their_tables():
    """Both flow parts are parts of lpsph validate with a function each, their tables feed
    work-precision and the goals read their error_pct."""
    from lpsph.studies.validate import EXACT_PARTS, PART_RUNS, PARTS
    from lpsph.studies.verify.goals import GOALS

    assert tuple(PART_RUNS) == PARTS
    assert {"poiseuille", "cavity"} <= set(EXACT_PARTS) <= set(PARTS)
    assert {(g.case, g.column) for g in GOALS} >= {("poiseuille", "error_pct"),
                                                  ("cavity", "error_pct")}
