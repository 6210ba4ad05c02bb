"""What the pipeline tests share: tiny spec texts and sweeps through the CLI, and small
synthetic run files (NetCDF time series with the variables and attributes a run writes: the
resolved spec, status, the per-step series) with chosen numbers, so a table, claim or report
can be checked against values known in advance."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import numpy as np
import xarray as xr
from click.testing import CliRunner
from lpsph.cli.main import cli

from lpsph.inputs.config import resolve

ROOT = Path(__file__).resolve().parents[2]
TINY = 'resolution = "0.3"\nt_end = 0.003\n'
# tiny resolution and time for every frame figure's quick spec (--set)
TINY_SETS = {
    "fig2": ["resolution=0.2", "t_end=0.01", "snapshot_every=0.005"],
    "fig3": ["resolution=0.2", "t_end=0.01", "snapshot_every=0.005"],
    "fig7": ["resolution=0.15", "t_end=0.003", "snapshot_every=0.001"],
    "fig8": ["resolution=0.15", "t_end=0.003", "snapshot_every=0.001"],
    "fig9": ["resolution=0.15", "t_end=0.003", "snapshot_every=0.001"],
}


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def spec_text(body="", fixed=TINY, name="tiny"):
    """A dam-break spec with BODY (top-level keys and tables) before its [fixed] table."""
    return (f'schema_version = 1\nname = "{name}"\nscene = "dam_break_2d"\n'
            f"{textwrap.dedent(body)}\n[fixed]\n{fixed}")


def frame_spec_text(body="", fixed=TINY, name="tiny"):
    """A dam-break spec with BODY (tables such as [output]) after its [fixed] table."""
    return (f'schema_version = 1\nname = "{name}"\nscene = "dam_break_2d"\n[fixed]\n{fixed}'
            f"\n{textwrap.dedent(body)}")


def frame_sweep(results, name, extra=()):
    """Sweep the quick variant of the frame figure spec NAME at TINY_SETS through the CLI."""
    spec = ROOT / "experiments" / f"{name}.toml"
    args = ["sweep", str(spec), "--quick", "--results", str(results)]
    for s in list(TINY_SETS[name]) + list(extra):
        args += ["--set", s]
    r = CliRunner().invoke(cli, args)
    assert r.exit_code == 0, r.output
    return r.output


def tiny_sweep(tmp_path_factory, name="fig5_2d"):
    """A tiny sweep (WCSPH and i-LPSPH, 2 runs) of an experiment NAME through the CLI:
    (spec, results, output)."""
    d = tmp_path_factory.mktemp("sweep")
    spec = d / "tiny.toml"
    spec.write_text(spec_text("[sweep]\nsolver = [\"wcsph\", \"ilpsph\"]\n",
                              fixed=TINY + "dt = 1e-3\n", name=name))
    res = CliRunner().invoke(cli, ["sweep", str(spec), "--results", str(d / "res")])
    assert res.exit_code == 0, res.output
    return spec, d / "res", res.output


_FRAMES: dict = {}  # the frame sweep, made once per pytest run


def every_frame_sweep(tmp_path_factory):
    """Every frame figure's quick spec swept at a tiny resolution and time, through the CLI,
    once per pytest run (the figure and report tests read the same runs)."""
    if _FRAMES.get("results") is None or not _FRAMES["results"].is_dir():
        results = tmp_path_factory.mktemp("frames") / "res"
        for name in TINY_SETS:
            frame_sweep(results, name)
        _FRAMES["results"] = results
    return _FRAMES["results"]

_IDS = iter(range(1, 1 << 30))


def write_run(results: Path, experiment: str, scene: str = "dam_break_2d", *,
              status: str = "complete", steps: int = 4, wall_seconds: float = 60.0,
              step_dt: float = 1e-3, iterations: float = 0.0, error_mean=0.002, error_max=0.009,
              series: dict | None = None, attrs: dict | None = None, quick: bool = False,
              label: str | None = None, **params) -> Path:
    """Write results/runs/EXPERIMENT/<id>.nc for a run of SCENE with these run parameters
    (resolved like a real run, so the spec attribute is complete) and return its path.
    step_dt: every step's dt [s] (the series; the run parameter dt is one of PARAMS);
    error_mean, error_max: the per-step mean and max density error [1] (a number: every
    step; a list: one per step). series: further per-step variables (name -> values);
    attrs: further attributes (they override the defaults)."""
    cfg = resolve(scene, params, foreign="drop")  # a solver's option: its runs only
    n = steps
    em = np.broadcast_to(np.asarray(error_mean, dtype=np.float64), (n,)).copy()
    ex = np.broadcast_to(np.asarray(error_max, dtype=np.float64), (n,)).copy()
    data = {"dt": ("step", np.full(n, step_dt), {"units": "s"}),
            "iterations": ("step", np.full(n, iterations), {"units": "1"}),
            "density_error_mean": ("step", em, {"units": "1"}),
            "density_error_max": ("step", ex, {"units": "1"})}
    for k, v in (series or {}).items():
        data[k] = ("step", np.asarray(v, dtype=np.float64), {"units": "1"})
    rid = f"{next(_IDS):012x}"
    a = {"spec": json.dumps(cfg.to_dict(), sort_keys=True), "status": status,
         "status_reason": "" if status == "complete" else "synthetic", "rho0": 1000.0,
         "wall_seconds": wall_seconds, "t_final": n * step_dt, "steps": n, "n_fluid": 100,
         "run_id": rid, "quick": int(quick), "experiment": experiment,
         "label": label or f"{cfg.get('solver')} {rid}",
         "solver": cfg.get("solver"), "scene": scene, "eta": cfg.get("eta"), "B": 1.0e5}
    g = cfg.get("green")  # the solver resolves auto (LPSPH: free at lmax 0, else dirichlet)
    a["green"] = (("free" if cfg.get("lmax") == "0" else "dirichlet") if g in (None, "auto")
                  and cfg.get("solver") in ("lpsph", "ilpsph") else (g or "auto"))
    a.update(attrs or {})
    ds = xr.Dataset({k: xr.Variable(*v) for k, v in data.items()},
                    coords={"time": ("step", step_dt * np.arange(1, n + 1))}, attrs=a)
    d = Path(results) / "runs" / experiment
    d.mkdir(parents=True, exist_ok=True)
    path = d / f"{rid}.nc"
    ds.to_netcdf(path)
    return path
