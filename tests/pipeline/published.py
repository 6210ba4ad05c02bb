"""What the publish and compare tests share: a small results folder (tiny runs of small
specs, made once per pytest run by the session fixtures in tests/conftest.py; synthetic
validation outputs; copies of the committed records), a README copy, and the page published
from them."""

from __future__ import annotations

import datetime
import io
import shutil
import textwrap
from pathlib import Path

from lpsph.pipeline import publish as pub
from lpsph.sweep.runner import run_sweep
from lpsph.sweep.spec import load_runs

ROOT = Path(__file__).resolve().parents[2]
TINY = 'scene = "dam_break_2d"\n[fixed]\nresolution = "0.3"\nt_end = 0.003\n'
SPECS = {
    # three Table 1 rows; the third is in the spec but never run: a "not run" row
    "table1": TINY + textwrap.dedent("""
        [[runs]]
        solver = "wcsph"
        [[runs]]
        solver = "lpsph"
        lmax = "0"
        [[runs]]
        solver = "lpsph"
        lmax = "h"
        """),
    "table2": TINY + '[sweep]\nsolver = ["wcsph", "pcisph", "ilpsph"]\n',
    "readings": TINY + '[sweep]\nsolver = ["wcsph", "pcisph", "ilpsph"]\n',
    "fig2": ('scene = "dam_break_2d"\n[fixed]\nresolution = "0.2"\nt_end = 0.01\n'
             '[sweep]\nsolver = ["wcsph", "lpsph"]\n'
             "[output]\nsnapshot_every = 0.005\nframes = [0.0, 0.005, 0.01]\n"),
}
RUN = {"table1": 2, "table2": 3, "readings": 3, "fig2": 2}  # how many of each spec's runs
DATE = datetime.date(2030, 1, 2)


def _spec(name: str, body: str) -> str:
    return f'schema_version = 1\nname = "{name}"\n' + body


def big_png() -> bytes:
    """A detailed picture 1400 px wide, too large for MAX_FIGURE_BYTES as a plain PNG and
    with 256 colours."""
    import numpy as np
    from PIL import Image

    y, x = np.mgrid[0:1000, 0:1400]
    rgb = np.stack([(x * 255 // 1400), (y * 255 // 1000), ((x * y) % 251)], axis=-1)
    rgb = (rgb + np.random.default_rng(0).integers(0, 24, rgb.shape)).clip(0, 255)
    buf = io.BytesIO()
    Image.fromarray(rgb.astype("uint8")).save(buf, format="PNG")
    assert buf.tell() > pub.MAX_FIGURE_BYTES
    return buf.getvalue()


def _validation(vdir: Path) -> None:
    """What `lpsph validate` writes, minus the resolution study (not run)."""
    vdir.mkdir(parents=True)
    (vdir / "hydrostatic.md").write_text("Hydrostatic tanks.\n\n| scene | rel_error_pct |\n"
                                         "|---|---|\n| hydrostatic_2d | 1.5 |\n")
    (vdir / "hydrostatic.csv").write_text("scene,rel_error\nhydrostatic_2d,0.015\n")
    (vdir / "hydrostatic_summary.csv").write_text("scene,v_max_m_s\nhydrostatic_2d,0.01\n")
    (vdir / "surge_front.md").write_text("Surge front.\n\n| method | rms_dZ |\n|---|---|\n"
                                         "| WCSPH | 0.1 |\n")
    (vdir / "surge_front.csv").write_text("method,rms_dZ\nWCSPH,0.1\n")
    (vdir / "surge_front_series.csv").write_text("method,T,Z\nWCSPH,0,1\n")
    (vdir / "surge_front.png").write_bytes(big_png())


def publish_world(world, out: Path, date=DATE, readme=True):
    return pub.publish(world["results"], out, records=world["records"], specs=world["specs"],
                       readme=world["readme"] if readme else None, date=date)


def make_world(base: Path) -> dict:
    """results/, specs/ (the small specs and the real fig5, which is not run), records/ (the
    committed pareto and peers records and an older pareto record) and a README copy."""
    specs, results, records = base / "specs", base / "results", base / "records"
    specs.mkdir()
    for name, body in SPECS.items():
        (specs / f"{name}.toml").write_text(_spec(name, body))
        run_sweep(load_runs(specs / f"{name}.toml")[:RUN[name]], results, jobs=1)
    shutil.copy(ROOT / "experiments" / "fig5.toml", specs / "fig5.toml")
    _validation(results / "validation")
    records.mkdir()
    for kind, suffix in (("pareto", ".md"), ("peers", ".jsonl")):
        shutil.copy(sorted((ROOT / "benchmarks" / "records").glob(f"{kind}-*{suffix}"))[-1],
                    records)
    (records / "pareto-old-2020-01-01-abc1234.md").write_text(
        "# an older record\n\n| a | b |\n|---|---|\n| 1 | 2 |\n")
    readme = base / "README.md"
    shutil.copy(ROOT / "README.md", readme)
    return {"base": base, "specs": specs, "results": results, "records": records,
            "readme": readme}
