"""How deep particles get into the walls, and whether they come back (docs/physics.md, walls).

    .venv/bin/python benchmarks/experiments/wall_depth/wall_depth.py table1   [--quick] [--jobs 2]
    .venv/bin/python benchmarks/experiments/wall_depth/wall_depth.py droplet  [--jobs 2]
    .venv/bin/python benchmarks/experiments/wall_depth/wall_depth.py render RECORD.jsonl

Every run goes without the no-penetration clamp (wall_collision = none) and with
max_lost_fraction = 1, so nothing stops a particle that gets into a wall and no loss ends
the run. An *excursion* is what the time loop counts as a wall penetration
(sph.wall_penetrations): it begins when a particle gets past the first wall layer (more than
dx/2 beyond a wall face or the floor) below the walls' top, and ends when the particle is
back (returned) or is removed for leaving the domain while in the wall (lost through the
wall: ``particles_lost_through_wall``); one still in the wall when the run ends is open. A
particle that flew over a wall and falls outside it is not in an excursion. While it lasts,
the excursion's depth is

    depth_i = max(face_lo_y - y_i, face_lo_x - x_i, x_i - face_hi_x [, the same in z])  [m]

taken after every step while the particle is below the walls' top (where the clamp acts).
For each candidate clamp depth T (the centre of each wall layer, (k - 1/2) dx, and the back
of the wall, L dx, L the number of layers) the study counts the excursions that got past T
and how each ended. A clamp at T means "this particle would otherwise have left through the
wall" exactly when no excursion past T returned.

table1: the LPSPH rows of experiments/table1.toml (the full 4 s runs; --quick: the spec's
quick variant). droplet: a lone particle thrown at the left wall and at the floor at 1 to
16 m/s (LPSPH at lmax = inf and PCISPH, the 2D dam break at resolutions 0.5 and 1, 0.1 s).

Each study prints a markdown table and writes its rows, with the machine, versions and
commit, to benchmarks/records/wall-depth-<study>-<date>-<commit>.jsonl.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[2]
SPEEDS = (1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 16.0)  # [m/s] droplet speeds towards the wall


class DepthTracker:
    """Excursions of fluid particles past the first wall layer (module docstring)."""

    def __init__(self, scene):
        self.dim = scene.dim
        self.lo = np.asarray(scene.domain_lo, dtype=float)
        self.hi = np.asarray(scene.domain_hi, dtype=float)
        self.top = float(scene.x_boundary[:, 1].max())
        self.dx = scene.dx
        n = scene.n_fluid
        self.open = np.zeros(n, dtype=bool)
        self.deepest = np.zeros(n)
        self.ended: list[tuple[float, str]] = []  # (deepest [m], "returned" | "lost")

    def depth(self, x: np.ndarray) -> np.ndarray:
        d = self.lo[1] - x[:, 1]
        d = np.maximum(d, self.lo[0] - x[:, 0])
        d = np.maximum(d, x[:, 0] - self.hi[0])
        if self.dim == 3:
            d = np.maximum(d, self.lo[2] - x[:, 2])
            d = np.maximum(d, x[:, 2] - self.hi[2])
        return d

    def update(self, state) -> None:
        """After a step: follow the time loop's wall states (``beyond_wall``: 2 in a wall)."""
        n = self.open.shape[0]
        present = np.zeros(n, dtype=bool)
        present[state.ids] = True
        for i in np.flatnonzero(self.open & ~present):  # removed while in a wall
            self.ended.append((float(self.deepest[i]), "lost"))
        self.open &= present
        inwall = np.zeros(n, dtype=bool)
        inwall[state.ids] = state.persistent["beyond_wall"] == 2.0
        for i in np.flatnonzero(self.open & ~inwall):  # back in the fluid
            self.ended.append((float(self.deepest[i]), "returned"))
        d = np.full(n, -math.inf)
        below = state.x[:, 1] < self.top
        d[state.ids] = np.where(below, self.depth(state.x), -math.inf)
        start = inwall & ~self.open
        self.deepest[start] = d[start]
        self.deepest[inwall] = np.maximum(self.deepest[inwall], d[inwall])
        self.open = inwall

    def counts(self, thresholds: dict) -> dict:
        """{name: {past, returned, lost, open}} for each clamp depth (name -> metres)."""
        ended = np.array([e[0] for e in self.ended]) if self.ended else np.zeros(0)
        how = np.array([e[1] for e in self.ended]) if self.ended else np.zeros(0, dtype=str)
        out = {}
        for name, t in thresholds.items():
            past = ended > t
            out[name] = dict(past=int(past.sum() + np.count_nonzero(self.deepest[self.open] > t)),
                             returned=int(np.count_nonzero(past & (how == "returned"))),
                             lost=int(np.count_nonzero(past & (how == "lost"))),
                             open=int(np.count_nonzero(self.deepest[self.open] > t)))
        return out


def thresholds(scene) -> dict:
    """Candidate clamp depths [m]: each wall layer's centre and the back of the wall."""
    from lpsph.inputs.geometry import wall_layers

    layers = wall_layers(scene.h / scene.dx, scene.boundary_model)
    out = {f"layer{k}": (k - 0.5) * scene.dx for k in range(1, layers + 1)}
    out["back"] = layers * scene.dx
    return out


def run_case(case: dict) -> dict:
    """One run without the clamp; the excursion counts at every candidate depth."""
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    from lpsph.inputs.config import resolve
    from lpsph.run.loop import StepLoop, setup

    params = {**case["params"], "wall_collision": "none", "max_lost_fraction": 1.0}
    run = setup(resolve(case["scene"], params))
    st, sc = run.state, run.scene
    if "throw" in case:  # a lone droplet: lifted above the column (or put in the empty tank)
        speed, target = case["throw"]
        if target == "left":
            i = int(np.argmin(st.x[:, 0] - st.x[:, 1]))  # the column's top left particle
            st.x[i, 1] += 0.3
            st.v[i, 0] = -speed
        else:
            i = int(np.argmax(st.x[:, 1] - st.x[:, 0]))
            st.x[i, 0] = 0.75 * sc.domain_hi[0]
            st.x[i, 1] = 0.05
            st.v[i, 1] = -speed
    tracker = DepthTracker(sc)
    loop = StepLoop(run)
    t0 = time.perf_counter()
    why = None
    while not loop.done:
        why = loop.advance()
        tracker.update(st)
        if why is not None:
            break
    th = thresholds(sc)
    excursions = len(tracker.ended) + int(tracker.open.sum())
    lost = sum(1 for _, how in tracker.ended if how == "lost")
    if (excursions, lost) != (loop.penetrations, loop.lost_through_wall):
        raise RuntimeError(f"{case['label']}: {excursions} excursions, {lost} lost, but the loop "
                           f"counted {loop.penetrations} and {loop.lost_through_wall}")
    return dict(label=case["label"], scene=case["scene"], solver=params.get("solver"),
                status="diverged" if why else "complete", reason=why or "", steps=st.step,
                t_final=st.t, wall_s=round(time.perf_counter() - t0, 1),
                penetrations=loop.penetrations, lost_through_wall=loop.lost_through_wall,
                depths_m={k: round(v, 6) for k, v in th.items()},
                excursions=excursions,
                counts=tracker.counts(th))


def table1_cases(quick: bool) -> list[dict]:
    from lpsph.sweep.spec import load_runs

    runs = load_runs(ROOT / "experiments" / "table1.toml", quick=quick)
    return [dict(label=r.label, scene=r.config.scene, params=dict(r.config.params))
            for r in runs if r.config.get("solver") == "lpsph"]


def droplet_cases() -> list[dict]:
    solvers = {"LPSPH lmax=inf": {"solver": "lpsph", "lmax": "inf", "dt": 5e-4},
               "PCISPH": {"solver": "pcisph"}}
    return [dict(label=f"{name}, resolution {res}, {target} {v:g} m/s", scene="dam_break_2d",
                 params={"resolution": res, "t_end": 0.1, **p}, throw=(v, target))
            for res in ("0.5", "1") for name, p in solvers.items()
            for target in ("left", "floor") for v in SPEEDS]


def render(rows: list[dict]) -> str:
    names = list(rows[0]["counts"])
    head = ("| run | status | steps | excursions | "
            + " | ".join(f"past {n} (returned/lost/open)" for n in names) + " |")
    out = [head, "|" + "---|" * (4 + len(names))]
    for r in rows:
        cells = [f"{r['counts'][n]['past']} ({r['counts'][n]['returned']}/"
                 f"{r['counts'][n]['lost']}/{r['counts'][n]['open']})" for n in names]
        out.append(f"| {r['label']} | {r['status']} | {r['steps']} | {r['excursions']} | "
                   + " | ".join(cells) + " |")
    d = rows[0]["depths_m"]
    out.append("")
    out.append("depths: " + ", ".join(f"{k} {v * 1e3:.2f} mm" for k, v in d.items()))
    return "\n".join(out)


def _record(study: str, rows: list[dict], wall: float, args: dict) -> Path:
    """benchmarks/records/wall-depth-STUDY-DATE-COMMIT.jsonl (robustness.py's record format)."""
    import sys

    if str(ROOT) not in sys.path:  # the repository root, for benchmarks.harness
        sys.path.insert(0, str(ROOT))
    from benchmarks.harness import load_script

    record = load_script(HERE.parent / "robustness" / "robustness.py")._record

    return record(study, rows, wall, args, prefix="wall-depth")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("study", choices=("table1", "droplet", "render"))
    ap.add_argument("records", nargs="*", type=Path, help="render: records to print")
    ap.add_argument("--quick", action="store_true", help="table1: the spec's quick variant")
    ap.add_argument("--jobs", type=int, default=2, help="processes (each one numba thread)")
    a = ap.parse_args(argv)
    if a.study == "render":
        for rec in a.records:
            lines = [json.loads(s) for s in rec.read_text().splitlines() if s.strip()]
            meta = lines[0]["meta"]
            print(f"`{rec.as_posix()}`: {meta['study']}, commit {meta['commit']}\n")
            print(render(lines[1:]) + "\n")
        return
    cases = table1_cases(a.quick) if a.study == "table1" else droplet_cases()
    t0 = time.perf_counter()
    os.environ["NUMBA_NUM_THREADS"] = "1"
    with ProcessPoolExecutor(max_workers=a.jobs) as pool:
        rows = list(pool.map(run_case, cases))
    path = _record(a.study, rows, time.perf_counter() - t0, vars(a) | {"records": []})
    print(render(rows))
    print(f"\nwrote {path}")


if __name__ == "__main__":
    main()
