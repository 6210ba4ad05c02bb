"""Numerical stress cases: each runs one short simulation and classifies its end.

Outcomes:
* ``completed``  explicit solver (wcsph, lpsph) ran to t_end;
* ``converged``  iterative solver ran to t_end and met eta in every step;
* ``capped``     iterative solver ran to t_end but hit max_iterations in some steps;
* ``diverged``   the run stopped with status diverged (the reason names step, time, check);
* ``NaN written`` a completed run whose file holds non-finite values: must never happen.

CFL limits used for the "dt k x above the CFL limit" cases (dam break, H the column height):
wcsph, acoustic: dt_cfl = 0.4 h / c_s, c_s = sqrt(2 g H / eta) (its own adaptive dt);
the others (pcisph, lpsph, ilpsph, iisph, dfsph), advective: dt_cfl = 0.4 h / v_ref,
v_ref = sqrt(2 g H), the free-fall speed from the column height, the largest speed of the flow.

The geometry-only cases (0 and 1 fluid particles, particles on cell faces, a huge domain,
neighbour-list overflow) use scenes built here and registered for the run only.
"""

from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass

import numpy as np

from lpsph.inputs.config import resolve
from lpsph.inputs.geometry import box_walls, lattice, wall_layers
from lpsph.inputs.registry import names
from lpsph.inputs.scenes import SCENES, Scene, SceneDef, build_scene

SOLVERS = names()  # every registered solver, for the stress tables


@dataclass
class Outcome:
    case: str
    solver: str
    outcome: str
    reason: str
    steps: int
    wall_seconds: float
    result: object = None


def cfl_dt(solver: str, resolution: str = "0.3", eta: float = 0.01, g: float = 9.81) -> float:
    """The CFL limit [s] of the 2D dam break for ``solver`` (module docstring)."""
    sc = build_scene("dam_break_2d", resolution)
    v = math.sqrt(2 * g * sc.height / eta) if solver == "wcsph" else math.sqrt(2 * g * sc.height)
    return 0.4 * sc.h / v


# -- scenes built for one stress run ---------------------------------------------------------

def _floor_scene(name, x_fluid, dx, h_over_dx=1.2, lo=(0.0, 0.0), hi=(1.0, 1.0), height=0.1):
    """Fluid points over a floor-and-walls tank spanning [lo, hi] (2D)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    counts = np.maximum(np.round((hi - lo) / dx).astype(int), 1)
    xb = box_walls(tuple(lo), tuple(counts), dx, int(counts[1]), wall_layers(h_over_dx, "filled"))
    return Scene(name, 2, dx, h_over_dx * dx, np.asarray(x_fluid, float).reshape(-1, 2), xb,
                 height=height, domain_lo=lo, domain_hi=hi)


def scene_zero_fluid(res=1.0):
    return _floor_scene("stress_zero", np.zeros((0, 2)), 0.02, hi=(0.2, 0.2))


def scene_one_fluid(res=1.0):
    return _floor_scene("stress_one", [[0.1, 0.03]], 0.02, hi=(0.2, 0.2))


def scene_cell_faces(res=1.0):
    """dx = 1/64 m (exact in binary) and h = dx: the grid cell is 2h = 2 dx and grid cells
    are boxes of the global lattice floor(x / 2h), so with columns at x = dx, 2 dx, ... every
    other column of particles lies exactly on a cell face. 15 columns (x = dx .. 15 dx) in the
    16 dx wide tank keep every fluid particle at least dx from the wall particles."""
    dx = 1.0 / 64
    xf = lattice((0.5 * dx, 0.0), (15, 8), dx)
    return _floor_scene("stress_faces", xf, dx, h_over_dx=1.0, hi=(0.25, 0.25), height=8 * dx)


def scene_huge_domain(res=1.0):
    """A 20 x 10 block near the origin and one particle 1 km away, in a 1 km tank whose only
    walls are near the block (the far particle falls freely). The fluid grid spans 1 km with
    cells of 2h = 2.4 cm: without the cell limit 41,667^2 = 1.7e9 cells."""
    dx = 0.01
    block = lattice((0.0, 0.0), (20, 10), dx)
    xf = np.vstack([block, [[1000.0, 1000.0]]])
    xb = box_walls((0.0, 0.0), (40, 20), dx, 20, wall_layers(1.2, "filled"))
    return Scene("stress_huge", 2, dx, 1.2 * dx, xf, xb, height=0.1,
                 domain_lo=np.array([0.0, 0.0]), domain_hi=np.array([1001.0, 1001.0]))


def scene_collapsed(res=1.0, n=300):
    """n fluid particles within 0.05 dx of one point over a floor: every particle has n
    neighbours, above the list capacity (32 in 2D) and, for n > 4096, above its limit."""
    dx = 0.02
    rng = np.random.default_rng(7)
    xf = np.array([0.1, 0.1]) + rng.uniform(-0.05, 0.05, size=(n, 2)) * dx
    return _floor_scene("stress_collapsed", xf, dx, hi=(0.2, 0.2))


@contextlib.contextmanager
def temporary_scene(name: str, build):
    """Register a scene builder (res -> Scene) under ``name`` for the duration of a run."""
    SCENES[name] = SceneDef(name, 2, build, {}, "stress-test scene")
    try:
        yield name
    finally:
        SCENES.pop(name, None)


# -- running and classifying -------------------------------------------------------------------

def classify(res) -> tuple[str, str]:
    ds = res.dataset
    if res.status == "diverged":
        return "diverged", res.reason
    if res.status != "complete":
        return res.status, res.reason
    finite = all(np.isfinite(ds[v].values).all() for v in ds.data_vars)
    n = int(ds.sizes["step"])
    emax = float(ds["density_error_max"].max()) if n else 0.0
    if not finite:
        return "NaN written", "non-finite values in a completed run"
    caps = int(ds["hit_max_iterations"].sum()) if n else 0
    iterative = res.solver.iterative
    note = f"{n} steps, max density error {emax:.3g}, {int(ds.attrs['particles_lost'])} lost"
    if iterative and caps:
        return "capped", f"max_iterations hit in {caps} of {n} steps; {note}"
    return ("converged" if iterative else "completed"), note


def run(case: str, solver: str, scene: str, overrides: dict, build=None, **kw) -> Outcome:
    from lpsph.run.simulate import simulate

    ov = {"solver": solver, **overrides}
    if solver == "lpsph":
        ov.setdefault("lmax", "h")
    t0 = time.perf_counter()
    ctx = temporary_scene(scene, build) if build is not None else contextlib.nullcontext()
    with ctx:
        res = simulate(resolve(scene, ov), None, threads=kw.pop("threads", None), **kw)
    outcome, reason = classify(res)
    return Outcome(case, solver, outcome, reason, res.steps, time.perf_counter() - t0, res)


def case_cfl(solver: str, factor: float, t_end: float = 0.3) -> Outcome:
    dt = factor * cfl_dt(solver)
    return run(f"dt {factor:g}x CFL ({dt:.2g} s)", solver, "dam_break_2d",
               {"resolution": "0.3", "t_end": t_end, "dt": dt, "fixed_dt": True})


def case_jet(solver: str, t_end: float = 0.06) -> Outcome:
    return run("jet 5 m/s into a wall", solver, "jet_2d", {"t_end": t_end})


def case_zero(solver: str) -> Outcome:
    return run("0 fluid particles", solver, "stress_zero", {"t_end": 0.01}, scene_zero_fluid)


def case_one(solver: str) -> Outcome:
    return run("1 fluid particle", solver, "stress_one", {"t_end": 0.1}, scene_one_fluid)


def case_faces(solver: str) -> Outcome:
    return run("particles on cell faces", solver, "stress_faces", {"t_end": 0.02}, scene_cell_faces)


def case_huge(solver: str) -> Outcome:
    o = run("1 km domain, 201 particles", solver, "stress_huge", {"t_end": 0.02,
            "max_lost_fraction": 1.0}, scene_huge_domain)
    st = o.result.state
    o.reason += f"; fluid grid {st.grid.n_cells:,} cells, state {st.nbytes() / 1e6:.2g} MB"
    return o


def case_collapsed(solver: str, n: int = 300) -> Outcome:
    return run(f"{n} particles in one point", solver, "stress_collapsed", {"t_end": 0.01},
               lambda res: scene_collapsed(res, n))


def all_cases(slow: bool = True):
    """(name, function of solver) for every case; the slow ones (physics runs) if asked."""
    out = [("zero", case_zero), ("one", case_one), ("faces", case_faces), ("huge", case_huge),
           ("collapsed", case_collapsed), ("overflow", lambda s: case_collapsed(s, 5000))]
    if slow:
        out += [("cfl2", lambda s: case_cfl(s, 2.0)), ("cfl5", lambda s: case_cfl(s, 5.0)),
                ("jet", case_jet)]
    return out


def markdown(rows: list[Outcome]) -> str:
    lines = ["| case | solver | outcome | steps | reason recorded |", "|---|---|---|---:|---|"]
    for r in rows:
        lines.append(f"| {r.case} | {r.solver} | {r.outcome} | {r.steps} | "
                     f"{r.reason.replace('|', '/')} |")
    return "\n".join(lines)
