"""The readings of the paper's open choices: each option changes what it should (particle
radius, printed 2D terms, two-sided density error), the stability of each reading against the
lp_pressure kernel, and the readings spec and table."""

import math

import numpy as np
import pytest

from lpsph import LpsphError
from lpsph.inputs.config import resolve
from lpsph.run.simulate import simulate
from lpsph.solvers.lpsph import fixed_radius
from lpsph.solvers.stability import (
    correction_eigenvalues,
    critical_particle_radius,
    green_symbol,
    k_grid,
    reading_radius,
    reading_summary,
    stability_summary,
)
from tests.solvers.test_stability import DX2, H2, RHO0, _centre_pressure, _lattice_points


@pytest.mark.parametrize("radius,form,green", [("h", "derived", "free"),
                                               ("support", "derived", "dirichlet"),
                                               ("ball", "printed", "free")])
def test_green_symbol_readings_match_lp_pressure(radius, form, green):
    """The symbol of a reading (a fixed radius whose eps reaches the neighbours; the printed
    2D terms) equals a small lattice mode through the real lp_pressure kernel."""
    dim, dx, h = 2, DX2, H2
    l, nk = 3.0 * h, 16
    x = _lattice_points(dim, dx, int(math.ceil(l / dx)) + 2)
    rad = np.full(len(x), reading_radius(radius, dim, dx, h))
    g_hat = green_symbol("lpsph", dim, dx, h, l=l, green=green, nk=nk, radius=radius, form=form)
    ks = k_grid(dim, dx, nk)
    a = 1e-3
    scale = np.abs(g_hat).max()
    for row in (0, 1, 5, 37, len(ks) - 1):
        rho = RHO0 + a * np.cos(x @ ks[row])
        p = _centre_pressure(x, dx, rho, rad, l, dim, green == "dirichlet", h,
                             printed=form == "printed")
        assert p / a == pytest.approx(g_hat[row], rel=1e-4, abs=1e-4 * scale)


def test_radius_readings_scale_the_self_term():
    """lmax = 0: kappa grows as r^2 in 3D (free form), and the fixed radii are dx/2, h, 2h."""
    dx = h = 0.02
    k = {r: stability_summary("lpsph", 3, dx, h, radius=r)["kappa"] for r in
         ("ball", "half_dx", "h", "support")}
    assert k["support"] / k["h"] == pytest.approx(4.0, rel=1e-12)
    assert k["h"] / k["half_dx"] == pytest.approx(4.0, rel=1e-12)
    assert k["ball"] < k["h"]
    assert [fixed_radius(r, dx, 1.2 * dx) for r in ("ball", "half_dx", "h", "support")] == \
        [0.0, 0.5 * dx, pytest.approx(1.2 * dx), pytest.approx(2.4 * dx)]


@pytest.mark.parametrize("dim,h_over_dx,green", [(3, 1.0, "free"), (2, 1.2, "free"),
                                                  (2, 1.2, "dirichlet")])
def test_critical_particle_radius_is_the_stability_limit(dim, h_over_dx, green):
    """Below r_crit the lmax = 0 correction is stable, above it lambda_max passes 2."""
    dx = 0.02 if dim == 3 else DX2
    h = h_over_dx * dx
    rc = critical_particle_radius(dim, dx, h, green)
    assert 0 < rc < 1.0

    def lam_max(r):
        from lpsph.solvers import stability as st
        s = st.gradient_symbol(dim, dx, h, st.default_nk(dim))
        return float((dx ** (2 * dim) * (s * s).sum(1)).max() *
                     st._lp_near(dim, r, 0.0, green == "dirichlet"))

    assert lam_max(rc) == pytest.approx(2.0, rel=1e-9)
    assert lam_max(0.99 * rc) < 2.0 < lam_max(1.01 * rc)
    # the 3D measurement behind the readings: the volume radius is 0.16 delta, 2h unstable
    if dim == 3:
        assert reading_summary(dim, dx, h)["kappa_over_delta"] == pytest.approx(0.1635, abs=1e-3)
        assert not reading_summary(dim, dx, h, radius="support")["stable"]
        assert reading_summary(dim, dx, h, radius="h")["stable"]


def test_printed_form_is_indefinite():
    """The printed 2D terms push the wrong way: negative stiffness, no stable radius."""
    s = reading_summary(2, DX2, H2, form="printed")
    assert s["kappa"] < 0 and not s["stable"] and s["r_crit"] == 0.0
    assert (correction_eigenvalues("lpsph", 2, DX2, H2, form="printed") <= 1e-12).all()
    with pytest.raises(LpsphError, match="free-space"):
        stability_summary("lpsph", 2, DX2, H2, form="printed", green="dirichlet")


def _run(**over):
    base = {"t_end": 2e-3, "resolution": "0.25", "dt": 1e-4, "solver": "ilpsph"}
    return simulate(resolve("dam_break_2d", {**base, **over}), None)


def _solver_pressure(excess=0.01, **over):
    """The LPSPH pressure [Pa] of a uniform density excess on the dam-break column, through
    the solver built from the run parameters (its radius, form and Green's function)."""
    from lpsph.core.state import State, make_fluid
    from lpsph.inputs.scenes import SCENES
    from lpsph.solvers import make_solver

    cfg = resolve("dam_break_2d", {"resolution": "0.25", "solver": "lpsph", **over})
    scene = SCENES[cfg.scene].make(cfg.get("resolution"), **cfg.scene_params)
    fluid = make_fluid(scene, cfg.get("rho0"), cfg.get("gravity"))
    solver = make_solver(cfg, fluid, scene)
    state = State(scene, fluid)
    solver.initialize(state)
    state.update_neighbors()
    solver._dt = 1e-3
    out = np.empty(state.n)
    solver.pressure(state, np.full(state.n, fluid.rho0 * (1 + excess)), out)
    return out, solver, scene


def test_particle_radius_option_changes_the_pressure():
    """lmax = 0, derived 2D free form: p = f (r^2 / 4)(1 - 2 ln r) with r of the reading."""
    p = {r: _solver_pressure(particle_radius=r)[0] for r in ("ball", "rest", "half_dx", "h",
                                                            "support")}
    _, solver, scene = _solver_pressure(particle_radius="support")
    rho = 1010.0
    f = (rho - 1000.0) * rho / (1000.0 * 1e-6)
    for name, r in (("half_dx", 0.5 * scene.dx), ("h", scene.h), ("support", 2 * scene.h)):
        np.testing.assert_allclose(p[name], f * r * r / 4 * (1 - 2 * math.log(r)), rtol=1e-10)
    assert (p["ball"] < p["rest"]).all()  # the compressed ball is smaller than the rest one
    assert (p["half_dx"] < p["rest"]).all() and (p["h"] < p["support"]).all()
    assert solver.attrs()["particle_radius"] == "support"


def test_printed_form_option():
    """The printed 2D terms: negative pressure under compression (zero once clamped), the free
    Green's function forced; dirichlet is refused; a run with them records the choice."""
    p, solver, _ = _solver_pressure(lp_form_2d="printed", clamp_negative=False, lmax="2h")
    assert (p < 0).all() and solver.green == "free"
    assert (_solver_pressure(lp_form_2d="printed")[0] == 0).all()
    assert (_solver_pressure(lmax="2h", green="free", clamp_negative=False)[0] > 0).all()
    with pytest.raises(LpsphError, match="free-space"):
        _solver_pressure(lp_form_2d="printed", green="dirichlet", lmax="h")
    assert _run(solver="lpsph", lp_form_2d="printed").dataset.attrs["lp_form_2d"] == "printed"


def test_abs_error_recorded():
    """Both error definitions are in every run; the two-sided one is never below the
    compression-only one."""
    ds = _run(solver="wcsph").dataset
    for v in ("density_error_abs_mean", "density_error_abs_max"):
        assert ds[v].attrs["units"] == "1"
    assert (ds["density_error_abs_mean"] >= ds["density_error_mean"] - 1e-15).all()
    assert (ds["density_error_abs_max"] >= ds["density_error_max"] - 1e-15).all()
    assert (ds["density_error_abs_mean"] > ds["density_error_mean"]).any()


SPEC = "experiments/readings.toml"


def test_readings_spec_expands(tmp_path):
    """One-axis variants over the Table 1 / Table 2 rows: shared runs once, the printed form
    without Dirichlet rows, the quick and full variants alike; a variant laid over [fixed]
    but under an entry's own keys."""
    from pathlib import Path

    from lpsph.pipeline.spec import load_runs

    root = Path(__file__).resolve().parents[2]
    for quick in (False, True):
        runs = load_runs(root / SPEC, quick=quick)
        by = {}
        for r in runs:
            by.setdefault(r.config.params["solver"], []).append(r)
        # WCSPH enters only density and h/dx: default, shepard, h/dx 1.0 and 1.5
        assert len(by["wcsph"]) == 4
        assert len({r.run_id for r in runs}) == len(runs) < 14 * 12
        printed = [r for r in runs if r.config.params["lp_form_2d"] == "printed"]
        assert printed and all(r.config.params["green"] != "dirichlet" for r in printed)
        # the green variant changes the lmax 0 rows only (the others name their own)
        lp = [r for r in by["lpsph"] if r.config.params["lmax"] != "0"]
        assert {r.config.params["green"] for r in lp} == {"free", "dirichlet"}
        assert all(r.config.params["min_iterations"] == 1 for r in by["ilpsph"])
        assert {r.config.params["min_iterations"] for r in by["pcisph"]} == {1, 3}
    assert {r.config.params["resolution"] for r in runs} == {"0.5"}
    for quick in (False, True):  # the 3D rows: WCSPH enters density and h/dx only
        runs3 = load_runs(root / "experiments/readings_3d.toml", quick=quick)
        assert sum(r.config.params["solver"] == "wcsph" for r in runs3) == 4
        assert len({r.run_id for r in runs3}) == len(runs3)
    spec = tmp_path / "v.toml"
    spec.write_text('schema_version = 1\nname = "v"\nscene = "dam_break_2d"\n'
                    '[fixed]\nt_end = 0.1\neta = 0.02\n[[runs]]\nsolver = "wcsph"\n'
                    '[[runs]]\nsolver = "pcisph"\neta = 0.05\n'
                    '[[variant]]\n[[variant]]\neta = 0.03\n')
    vals = sorted((r.config.params["solver"], r.config.params["eta"]) for r in load_runs(spec))
    assert vals == [("pcisph", 0.05), ("wcsph", 0.02), ("wcsph", 0.03)]
    for bad, words in (('[[variant]]\nparticle_radius = "huge"\n', "particle_radius must be"),
                       ('[[variant]]\nradius = 1\n', "unknown parameter 'radius'"),
                       ('variant = 3\n', "variant must be an array of tables")):
        spec.write_text(bad + 'schema_version = 1\nname = "v"\nscene = "dam_break_2d"\n'
                        if bad.startswith("variant") else
                        'schema_version = 1\nname = "v"\nscene = "dam_break_2d"\n' + bad)
        with pytest.raises(LpsphError, match=words):
            load_runs(spec)


def test_readings_quick_subset_runs_to_table_figure_report(tmp_path):
    """A few readings of the quick spec, a few steps each, through the sweep, the readings
    table (one row per reading, the claims' verdicts, computed stiffness), the figure and the
    report section."""
    from pathlib import Path

    from click.testing import CliRunner
    from lpsph.cli.main import cli

    from lpsph.pipeline.readings import readings_table
    from lpsph.pipeline.runner import run_sweep
    from lpsph.pipeline.spec import load_runs

    root = Path(__file__).resolve().parents[2]
    runs = load_runs(root / SPEC, quick=True, sets={"t_end": 0.003})
    keep = [r for r in runs if r.config.params["solver"] != "lpsph"
            and r.config.params["particle_radius"] in ("ball", "h")
            and r.config.params["density"] == "summation"
            and r.config.params["lp_form_2d"] == "derived"
            and r.config.params["green"] in ("auto", "free")
            and r.config.params["error_norm"] == "max"
            and r.config.scene_params["h_over_dx"] == 1.2]
    assert len(keep) == 5  # WCSPH, PCISPH (min 1 and 3), i-LPSPH (ball, h)
    res = tmp_path / "res"
    run_sweep(keep, res, jobs=1)
    df, notes = readings_table(res)
    rows = df.set_index("reading")
    assert list(rows.index) == ["default", "default, error=abs", "particle_radius=h",
                                "min_iterations=3"]
    assert (rows.runs == 3).all()  # WCSPH shared by every reading
    assert rows.loc["min_iterations=3", "pcisph_iterations"] == 3.0
    assert rows.loc["particle_radius=h", "kappa_over_delta"] > \
        3 * rows.loc["default", "kappa_over_delta"]
    assert rows.loc["default", "linear_stable"] == "yes"
    # the two-sided error counts the under-density too: a larger WCSPH mean in Table 1
    assert rows.loc["default, error=abs", "wcsph_mean_kgm3"] > rows.loc["default",
                                                                         "wcsph_mean_kgm3"] > 0
    assert rows.loc["default", "claim_trend_free"] == "-"  # no Table 1 LPSPH rows here
    # a verdict resting on a run with clamps, stalls or steps at the cap, or on one whose file
    # does not record them, carries a *
    assert rows.loc["default", "claim_iterations"] in ("yes", "no", "yes*", "no*")
    # a 3D run (the water drop's WCSPH at its default h = dx) joins the readings it belongs
    # to (default and h/dx = 1 here) but never Table 1, which is the 2D dam break
    wd = [r for r in load_runs(root / "experiments/readings_3d.toml", quick=True,
                               sets={"t_end": 0.002}) if r.config.params["solver"] == "wcsph"
          and r.config.params["density"] == "summation"
          and r.config.scene_params["h_over_dx"] == 1.0]
    run_sweep(wd, res, jobs=1)
    rows3 = readings_table(res)[0].set_index("reading")
    assert rows3.loc["default", "runs"] == 4
    assert rows3.loc["default", "wcsph_mean_kgm3"] == rows.loc["default", "wcsph_mean_kgm3"]
    r = CliRunner().invoke(cli, ["table", "readings", "--results", str(res)])
    assert r.exit_code == 0, r.output
    assert (res / "tables" / "readings.md").read_text().count("\n| ") >= 4
    assert CliRunner().invoke(cli, ["figure", "readings", "--results", str(res)]).exit_code == 0
    assert (res / "figures" / "readings.png").stat().st_size > 1000
    r = CliRunner().invoke(cli, ["report", "--results", str(res)])
    assert r.exit_code == 0, r.output
    text = (res / "REPORT.md").read_text()
    assert "## How the verdicts depend on the reading" in text
    assert "no reading becomes a default" in text and "figures/readings.png" in text
    r = CliRunner().invoke(cli, ["table", "readings", "--results", str(tmp_path / "none")])
    assert isinstance(r.exception, LpsphError) and "readings.toml" in str(r.exception)
    r = CliRunner().invoke(cli, ["table", "table1", "--error", "abs", "--results", str(res)])
    assert r.exit_code == 0 and (res / "tables" / "table1_abs.md").is_file()
