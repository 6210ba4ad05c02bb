"""`lpsph validate`: physical validation against exact solutions and the dam-break experiment."""

from __future__ import annotations

import click

from lpsph import LpsphError


@click.command("validate")
@click.option("--results", type=click.Path(file_okay=False), default="results",
              help="results directory; writes <results>/validation/ (default: results)")
@click.option("--quick", is_flag=True,
              help="coarse and short (resolution 0.5, 2D tank 0.3 s, front to T = 2): seconds, "
                   "for tests; not a validation result (default: no)")
@click.option("--resolution", default=None, metavar="FACTOR",
              help="[1] linear resolution factor of every scene (default: 1; quick: 0.5)")
@click.option("--study", type=click.Choice(["none", "resolution"]), default="none",
              help="also run the resolution study (WCSPH at factors 0.5, 1, 2; quick: 0.25, "
                   "0.375, 0.5) (default: none)")
@click.option("--study-resolutions", default=None, metavar="R1,R2,R3",
              help="[1] resolution factors of the study (default: 0.5,1,2; quick: 0.25,0.375,0.5)")
@click.option("--part", "parts", multiple=True,
              type=click.Choice(["hydrostatic", "surge", "elliptical_drop", "taylor_green",
                                 "poiseuille", "cavity", "wall_pressure", "wall_pressure_3d"]),
              help="run only these parts (repeatable); elliptical_drop: every solver against "
                   "Monaghan's (1994) exact drop at t = 0.0076 s, at --resolution (quick: "
                   "0.25, dx = 0.1 m); taylor_green: every solver's kinetic-energy decay "
                   "against the exact Taylor-Green vortex (Re = 100) to t = 0.5 s (quick: 0.5, "
                   "25 x 25 particles); poiseuille: every solver's v_x(y) against the exact "
                   "series of Morris et al. (1997) at 0.01 s, 0.1 s and 1 s (quick: 0.5, 10 "
                   "particles across); cavity: every solver but LPSPH and i-LPSPH on the "
                   "centre lines of the Re = 100 lid-driven cavity at t = 20 s against Ghia et "
                   "al. (1982) (quick: 0.5, to 2 s); wall_pressure: every solver's pressure on the far wall "
                   "of Buchner's (2002) 2D dam break; wall_pressure_3d: WCSPH and DFSPH against "
                   "Lobovsky et al. (2014), slower (quick: resolution 0.5) (default: "
                   "hydrostatic and surge)")
@click.option("--threads", type=click.IntRange(min=1), default=None,
              help="[1] numba threads (default: auto, chosen step by step from measured step times)")
@click.pass_obj
def validate_cmd(obj, results, quick, resolution, study, study_resolutions, parts, threads):
    """Hydrostatic pressure (2D, 3D) against rho0 g z and the 2D dam-break surge front of every
    solver against Koshizuka & Oka (1996): tables and figures in <results>/validation/."""
    from lpsph.inputs.scenes import SCENES
    from lpsph.studies.validate import run_validation

    if resolution is not None:
        SCENES["dam_break_2d"].check_resolution(resolution)
    sres = None
    if study_resolutions:
        sres = [r.strip() for r in study_resolutions.split(",") if r.strip()]
        for r in sres:
            SCENES["dam_break_2d"].check_resolution(r)
        if len(sres) < 2:
            raise LpsphError("--study-resolutions needs at least two factors")
    log = obj.log if obj is not None else None
    paths = run_validation(results, quick=quick, resolution=resolution,
                           study=study == "resolution", parts=parts or ("hydrostatic", "surge"),
                           threads=threads, log=log, study_resolutions=sres)
    for p in paths:
        if p.suffix == ".md":
            click.echo(p.read_text())
    if log:
        for p in paths:
            log(f"wrote {p}")
