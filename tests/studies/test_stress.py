"""Stress tests: every case ends in a recorded outcome (completed, converged,
capped iterations or diverged with a reason), never hangs, never writes NaN silently; where
the outcome of a case is deterministic, the test asserts that outcome."""

import re
import time

import numpy as np
import pytest

from lpsph.core.neighbors import build_grid, query
from lpsph.core.state import State, make_fluid, pad3
from lpsph.inputs import registry
from lpsph.studies import stress

SOLVERS = stress.SOLVERS
RECORDED = {"completed", "converged", "capped", "diverged"}


def ended(solver: str) -> str:
    """The outcome of a run that reaches t_end normally: iterative solvers also met eta."""
    return "converged" if registry.record(solver).iterative else "completed"


def check_recorded(o: stress.Outcome):
    assert o.outcome in RECORDED, (o.outcome, o.reason)
    ds = o.result.dataset
    if o.outcome == "diverged":
        assert o.reason.startswith("step ") and " s: " in o.reason
        assert ds.attrs["status"] == "diverged" and ds.attrs["status_reason"] == o.reason
    else:  # a run that ends normally holds finite numbers only
        for v in ds.data_vars:
            assert np.isfinite(ds[v].values).all(), v
        assert ds.attrs["status"] == "complete"


@pytest.mark.parametrize("solver", SOLVERS)
def test_zero_fluid_particles(solver):
    o = stress.case_zero(solver)
    check_recorded(o)
    assert o.outcome == ended(solver), o.reason
    assert o.steps == 0 and o.result.dataset.sizes["step"] == 0


@pytest.mark.parametrize("solver", SOLVERS)
def test_one_fluid_particle(solver):
    o = stress.case_one(solver)
    check_recorded(o)
    assert o.outcome == ended(solver), o.reason
    assert o.result.dataset.attrs["t_final"] == pytest.approx(0.1)
    st = o.result.state
    # it fell onto the floor (face y = 0, first wall layer at y = -dx/2 = -0.01 m) and stays
    # above the wall particles; measured: a lone particle sinks up to 6 mm past the face
    # (pressure-only walls push only once its density exceeds rho0)
    assert st.n == 1 and -0.01 < st.x[0, 1] < 0.05


def brute_force(x, r):
    d2 = ((x[:, None, :] - x[None, :, :]) ** 2).sum(-1)
    return [set(np.nonzero(row < r * r)[0]) for row in d2]


def test_cell_face_neighbours_match_brute_force():
    sc = stress.scene_cell_faces()
    x = pad3(sc.x_fluid)
    r = 2 * sc.h
    g = build_grid(x, r)
    assert g.cell == r
    on_face = np.isclose(np.mod(x[:, 0] - g.origin[0], g.cell), 0.0)
    assert on_face.sum() == 7 * 8  # every other column (7 of 15, 8 rows) sits exactly on a face
    xs = np.ascontiguousarray(x[g.order])
    nb = query(xs, xs, g, r)
    ref = brute_force(xs, r)
    for i in range(xs.shape[0]):
        assert set(nb.idx[i, :nb.cnt[i]]) == ref[i]


@pytest.mark.parametrize("solver", SOLVERS)
def test_particles_on_cell_faces(solver):
    o = stress.case_faces(solver)
    check_recorded(o)
    assert o.outcome == ended(solver), o.reason
    assert o.result.dataset.attrs["t_final"] == pytest.approx(0.02)


def test_cell_face_scene_clears_the_walls():
    """Like every built-in scene, the cell-face scene starts its fluid a full spacing dx from
    the nearest wall particle (cell-centred fluid and walls on either side of a face)."""
    sc = stress.scene_cell_faces()
    d = np.sqrt(((sc.x_fluid[:, None, :] - sc.x_boundary[None, :, :]) ** 2).sum(-1)).min()
    assert d >= sc.dx * (1 - 1e-9)
    assert (sc.x_fluid > sc.domain_lo).all() and (sc.x_fluid < sc.domain_hi).all()


@pytest.mark.parametrize("solver", SOLVERS)
def test_huge_domain_few_particles(solver):
    o = stress.case_huge(solver)
    check_recorded(o)
    assert o.outcome == ended(solver), o.reason
    st = o.result.state
    assert st.n == 201 and st.x[:, 0].max() > 999.0  # the far particle is still there
    assert st.grid.n_cells <= max(4 * st.n, 1 << 16)  # not the 1.7e9 cells of 2h edges
    assert st.nbytes() < 20e6


@pytest.mark.parametrize("solver", SOLVERS)
def test_neighbour_lists_regrow(solver):
    """300 neighbours per particle (initial rows hold 24): the lists regrow to hold all of
    them; the collapsed cluster then explodes and the run stops on that (the density error,
    particles leaving the domain, or, with the walls' clamp at the defaults, the clamp events
    of the particles it throws through the walls), not on the list capacity."""
    sc = stress.scene_collapsed(1.0, 300)
    st = State(sc, make_fluid(sc, 1000.0, 9.81))
    st.update_neighbors()
    assert (st.nf.cnt == 300).all() and st.nf.capacity >= 300
    o = stress.case_collapsed(solver, 300)
    check_recorded(o)
    assert o.outcome == "diverged"
    assert re.search(r"left (the domain|through the walls), above max_lost_fraction|density "
                     r"error [0-9.e+]+ above max_density_error|wall clamp events .* above "
                     r"max_clamp_fraction", o.reason), o.reason
    assert "neighbour count" not in o.reason


@pytest.mark.parametrize("solver", SOLVERS)
def test_neighbour_count_above_capacity_limit(solver):
    o = stress.case_collapsed(solver, 5000)
    check_recorded(o)
    assert o.outcome == "diverged" and o.steps == 0
    assert "neighbour count 5000 exceeds the list capacity limit 4096" in o.reason, o.reason


@pytest.mark.slow
@pytest.mark.parametrize("factor", [2.0, 5.0])
@pytest.mark.parametrize("solver", SOLVERS)
def test_dt_above_cfl(solver, factor):
    t0 = time.perf_counter()
    o = stress.case_cfl(solver, factor)
    check_recorded(o)
    assert time.perf_counter() - t0 < 900  # bounded: t_end / dt steps, max_iterations each
    ds = o.result.dataset
    dt = ds["dt"].values  # fixed_dt: every step at dt, the last one cut to end at t_end
    assert np.allclose(dt[:-1], factor * stress.cfl_dt(solver))
    assert 0 < dt[-1] <= factor * stress.cfl_dt(solver) * (1 + 1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("solver", SOLVERS)
def test_fast_jet_into_a_wall(solver):
    o = stress.case_jet(solver)
    check_recorded(o)
    ds = o.result.dataset
    if o.outcome != "diverged":  # it reached the wall (0.15 m at 5 m/s: t = 0.03 s)
        assert float(ds["time"][-1]) == pytest.approx(0.06)
