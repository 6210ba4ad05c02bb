"""`lpsph` command line. Thin: parse, call the library, print.

Exit codes: 0 complete; 2 bad input (one-line message); 3 run diverged (the NetCDF is
written with status "diverged"); 130 interrupted (NetCDF written with status
"interrupted"); 1 any other failure.
"""

from __future__ import annotations

import sys
from pathlib import Path

import click
from lpsph.cli.options import collect_overrides, parse_sets, run_param_options

from lpsph import LpsphError, __version__


class ThreadsType(click.ParamType):
    """A thread count >= 1, or auto."""

    name = "INT|auto"

    def convert(self, value, param, ctx):
        if value is None or value == "auto" or isinstance(value, int):
            return value
        try:
            n = int(value)
        except ValueError:
            n = 0
        if n < 1:
            self.fail(f"{value!r} is not a thread count >= 1 or auto", param, ctx)
        return n


EXIT_BAD_INPUT = 2
EXIT_DIVERGED = 3
EXIT_INTERRUPTED = 130


class Ctx:
    def __init__(self, verbosity: int):
        self.verbosity = verbosity

    def log(self, msg: str, level: int = 1) -> None:
        if self.verbosity >= level:
            click.echo(msg, err=True)


@click.group(context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="lpsph")
@click.option("-q", "--quiet", count=True, help="less output (repeatable)")
@click.option("-v", "--verbose", count=True, help="more output (repeatable)")
@click.pass_context
def cli(ctx, quiet, verbose):
    """lpsph: Local Poisson SPH (He et al. 2012) with WCSPH, PCISPH, IISPH, DFSPH and other
    baselines (`lpsph solvers`)."""
    ctx.obj = Ctx(1 + verbose - quiet)


@cli.command("solvers")
def solvers_cmd():
    """List the solvers (built-in and from installed plugins) with their own options."""
    from lpsph.inputs import registry

    for name, rec in registry.solvers().items():
        tags = [t for t, on in (("iterative", rec.iterative), ("takes lmax", rec.takes_lmax),
                                ("the paper's", rec.paper)) if on]
        dt = "its own adaptive rule" if rec.default_dt is None else f"{rec.default_dt:g} s"
        click.echo(f"{name:10s} {rec.label}: {rec.reference}")
        click.echo(f"    class {rec.cls}; default dt {dt}" + (f"; {', '.join(tags)}" if tags else ""))
        for p in rec.options:
            click.echo(f"    --{p.name.replace('_', '-')}  {p.describe()}")


@cli.command("scenes")
@click.option("--counts/--no-counts", default=True,
              help="build each scene to count its particles (default: yes)")
def scenes_cmd(counts):
    """List the scenes with their default particle counts and geometry parameters."""
    from lpsph.inputs.scenes import SCENES

    for name, sd in SCENES.items():
        line = f"{name:22s} {sd.dim}D  {sd.description}"
        click.echo(line)
        if counts:
            sc = sd.make("1")
            click.echo(f"    fluid {sc.n_fluid:,}  boundary {sc.n_boundary:,}  dx {sc.dx:.5g} m  "
                       f"h {sc.h:.5g} m  H {sc.height:.4g} m")
        if sd.named_resolutions:
            click.echo("    named resolutions: " + ", ".join(
                f"{k} (x{v:g})" for k, v in sd.named_resolutions.items()))
        for p in sd.params.values():
            click.echo(f"    --set {p.name}=...  {p.describe()}")


@cli.command("run")
@click.argument("scene")
@click.option("--out", "-o", type=click.Path(dir_okay=False), default=None,
              help="NetCDF time-series output (default: runs/<scene>_<solver>.nc)")
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE",
              help="any scene or run parameter, e.g. --set column_width=0.5 (repeatable)")
@click.option("--threads", type=ThreadsType(), default="auto", show_default=True,
              help="[1] numba threads, or auto: chosen step by step from measured step times, up "
                   "to all cores (two threads can be much slower than one on a busy machine)")
@click.option("--progress/--no-progress", default=None,
              help="progress bar with ETA on stderr (default: on when stderr is a terminal)")
@click.option("--convergence-at", default="", metavar="T1,T2,...",
              help="[s] record the density error after every iteration of the steps at these "
                   "times (default: none)")
@click.option("--overwrite/--no-overwrite", default=False,
              help="replace an existing output file (default: no)")
@click.option("--snapshot-every", type=float, default=None, metavar="SECONDS",
              help="[s] write particle snapshots every SECONDS of simulated time to "
                   "<out stem>.snapshots.nc (default: none)")
@click.option("--checkpoint-every", type=float, default=None, metavar="SECONDS",
              help="[s] save the full state every SECONDS of simulated time to "
                   "<out stem>.checkpoint.npz (default: none)")
@click.option("--resume/--no-resume", default=False,
              help="continue from <out stem>.checkpoint.npz; the spec must match (default: no)")
@run_param_options
@click.pass_obj
def run_cmd(obj, scene, out, sets, threads, progress, convergence_at, overwrite, snapshot_every,
            checkpoint_every, resume, **kwargs):
    """Run one simulation of SCENE and write its time series to NetCDF."""
    from lpsph.inputs.config import resolve
    from lpsph.run.simulate import simulate

    overrides = collect_overrides(kwargs, sets)
    cfg = resolve(scene, overrides)
    times = []
    if convergence_at.strip():
        try:
            times = [float(t) for t in convergence_at.split(",") if t.strip()]
        except ValueError:
            raise LpsphError(f"--convergence-at expects times in seconds, got "
                             f"{convergence_at!r}") from None
    if out is None:
        out = f"runs/{scene}_{cfg.get('solver')}.nc"
    if snapshot_every is not None and not (0 < snapshot_every < float("inf")):
        raise LpsphError(f"--snapshot-every must be a positive number of seconds, got "
                         f"{snapshot_every}")
    res = simulate(cfg, out, threads=threads, progress=progress, convergence_at=times,
                   overwrite=overwrite, log=obj.log, snapshot_every=snapshot_every,
                   checkpoint_every=checkpoint_every, resume=resume)
    obj.log(f"wrote {out}")
    if res.status == "diverged":
        click.echo(f"Error: run diverged: {res.reason}", err=True)
        sys.exit(EXIT_DIVERGED)
    if res.status == "interrupted":
        click.echo(f"Error: run interrupted: {res.reason}", err=True)
        sys.exit(EXIT_INTERRUPTED)


# -- the experiment pipeline: sweep, table, figure, report ---------------------------------

@cli.command("sweep")
@click.argument("spec", type=click.Path(dir_okay=False))
@click.option("--jobs", "-j", type=click.IntRange(min=1), default=1,
              help="parallel runs (local executor; each run gets one numba thread when > 1) "
                   "(default: 1)")
@click.option("--executor", type=click.Choice(["local", "dask"]), default="local",
              help="local process pool or a dask.distributed scheduler (default: local)")
@click.option("--scheduler", default=None, metavar="ADDR",
              help="dask scheduler address, e.g. tcp://127.0.0.1:8786 (executor dask)")
@click.option("--dry-run", is_flag=True, help="print the expanded runs and run nothing")
@click.option("--quick", is_flag=True, help="the spec's quick variant ([quick] block)")
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE",
              help="override a parameter in every run, or snapshot_every=SECONDS (the "
                   "spec's [output]) (repeatable)")
@click.option("--results", type=click.Path(file_okay=False), default="results",
              help="results directory (default: results)")
@click.option("--checkpoint-every", type=click.FloatRange(min=0.0), default=0.1,
              metavar="SECONDS", show_default=False,
              help="[s of simulated time] each run saves <run>.checkpoint.npz that often, and "
                   "a run interrupted (Ctrl-C, SIGTERM, a crash) resumes from it the next "
                   "time; 0: off (default: 0.1)")
@click.option("--progress/--no-progress", default=None,
              help="each run's progress bar with its time left (--jobs 1) (default: on a "
                   "terminal)")
@click.pass_obj
def sweep_cmd(obj, spec, jobs, executor, scheduler, dry_run, quick, sets, results,
              checkpoint_every, progress):
    """Expand the experiment SPEC (TOML) and run every run not already done (an interrupted
    run resumes from its checkpoint). After each run: the time elapsed and an estimate of the
    time left."""
    from lpsph.pipeline.spec import load_runs

    runs = load_runs(spec, quick=quick, sets=parse_sets(sets))
    if dry_run:
        click.echo(f"{len(runs)} runs of {runs[0].experiment}"
                   + (" (quick variant)" if quick else ""))
        for rs in runs:
            vary = " ".join(f"{k}={'auto' if v is None else v}" for k, v in rs.varying.items())
            click.echo(f"{rs.run_id}  {rs.label:32s}  {vary}")
        return
    from lpsph.pipeline.runner import run_sweep

    summary = run_sweep(runs, results, jobs=jobs, executor=executor, scheduler=scheduler,
                        log=obj.log, checkpoint_every=checkpoint_every or None,
                        progress=progress)
    with __import__("pandas").option_context("display.width", 160, "display.max_colwidth", 60):
        click.echo(summary.to_string(index=False))
    if (summary["status"] == "failed").any():
        return 1


@cli.command("table")
@click.argument("name", type=click.Choice(["table1", "table2", "readings"]))
@click.option("--results", type=click.Path(file_okay=False), default="results",
              help="results directory (default: results)")
@click.option("--error", type=click.Choice(["compression", "abs"]), default="compression",
              help="table1's density error: compression max(rho - rho0, 0)/rho0, or abs "
                   "|rho - rho0|/rho0 (both signs; writes table1_abs); readings lists both "
                   "(default: compression)")
@click.pass_obj
def table_cmd(obj, name, results, error):
    """Aggregate the runs into NAME: writes results/tables/NAME.csv, .md and .tex. readings:
    one row per reading of the paper's open choices (experiments/readings.toml), and
    readings_runs: one row per run of the study."""
    from lpsph.pipeline.tables import write_table

    if name == "readings":
        from lpsph.pipeline.readings import write_readings

        paths = write_readings(results, log=obj.log)
    else:
        paths = write_table(name, results, log=obj.log, error=error)
    for p in paths:
        obj.log(f"wrote {p}")


@cli.command("figure")
@click.argument("name")
@click.option("--results", type=click.Path(file_okay=False), default="results",
              help="results directory (default: results)")
@click.pass_obj
def figure_cmd(obj, name, results):
    """Plot figure NAME (fig2 to fig9, fig5_2d; pareto, scaling; readings: i-LPSPH iterations against the
    particle radius, from the readings runs): writes results/figures/NAME.png and
    .pdf (fig8 and fig9 also an animation, NAME.mp4 with ffmpeg, else NAME.gif; pareto and
    scaling also results/tables/NAME.csv, .md). fig2, fig3, fig7-fig9 need the runs' particle
    snapshots (the spec's [output] snapshot_every)."""
    from lpsph.pipeline.figures import write_figure

    if name in ("pareto", "scaling"):
        from lpsph.pipeline.figures import _plt
        from lpsph.pipeline.perf_figures import MAKERS, write_table_md

        fig = MAKERS[name](results, log=obj.log)
        d = Path(results) / "figures"
        d.mkdir(parents=True, exist_ok=True)
        fig.tight_layout()
        for ext in ("png", "pdf"):
            fig.savefig(d / f"{name}.{ext}", dpi=150)
            obj.log(f"wrote {d / f'{name}.{ext}'}")
        _plt().close(fig)
        for p in write_table_md(name, results, log=obj.log):
            obj.log(f"wrote {p}")
        return
    for p in write_figure(name, results, log=obj.log):
        obj.log(f"wrote {p}")


@cli.command("report")
@click.option("--results", type=click.Path(file_okay=False), default="results",
              help="results directory (default: results)")
@click.pass_obj
def report_cmd(obj, results):
    """Write results/REPORT.md: tables, figures, settings, machine, the paper's claims."""
    from lpsph.pipeline.report import write_report

    obj.log(f"wrote {write_report(results, log=obj.log)}")


@cli.command("publish")
@click.argument("results", type=click.Path(file_okay=False))
@click.argument("outdir", metavar="DIR", type=click.Path(file_okay=False))
@click.option("--readme", type=click.Path(dir_okay=False), default=None,
              help="also rewrite the claims block of this README (between its "
                   "<!-- claims:begin ... --> and <!-- claims:end --> lines) from the page "
                   "(default: none; make publish: README.md)")
@click.option("--records", type=click.Path(file_okay=False), default="benchmarks/records",
              help="committed records: the newest pareto and peers records are used where the "
                   "results folder has no such runs (default: benchmarks/records)")
@click.option("--specs", type=click.Path(file_okay=False), default="experiments",
              help="the specs folder: each spec's runs are listed against its expansion "
                   "(default: experiments)")
@click.pass_obj
def publish_cmd(obj, results, outdir, readme, records, specs):
    """Write the published reproduction DIR/README.md from the RESULTS folder: the claims,
    Tables 1 and 2 beside the paper's numbers, Figs. 2-9 beside what the paper's figures
    show, the readings, the validation, the Pareto and the peers, the machine, versions,
    commit and each run's cost; every table also as DIR/NAME.csv, the figures as
    DIR/figures/NAME.png (at most 250 kB each, 6 MB in all). RESULTS is only read."""
    from lpsph.pipeline.publish import publish

    for p in publish(results, outdir, records=records, specs=specs, readme=readme,
                     log=obj.log):
        obj.log(f"wrote {p}", 2)
    obj.log(f"wrote {Path(outdir) / 'README.md'}")


from lpsph.cli.validate import validate_cmd  # noqa: E402  (lpsph validate)

cli.add_command(validate_cmd)


@cli.group("export")
def export_grp():
    """Export particle snapshots to other formats."""


@export_grp.command("vtk")
@click.argument("snapshots", metavar="SNAPSHOTS.nc")
@click.argument("outdir", metavar="OUTDIR")
@click.pass_obj
def export_vtk_cmd(obj, snapshots, outdir):
    """Write one VTU per frame of SNAPSHOTS.nc and a <stem>.pvd time series into OUTDIR
    (open the .pvd in ParaView)."""
    from lpsph.pipeline.export import export_vtk

    written = export_vtk(snapshots, outdir)
    obj.log(f"wrote {len(written) - 1} VTU files and {written[-1]}")


@cli.command("render")
@click.argument("snapshots", nargs=-1, required=True, metavar="SNAP1.nc [SNAP2.nc ...]")
@click.option("--time", "time_", type=float, required=True, metavar="SECONDS",
              help="[s] simulated time to draw; the nearest frame of each run (required)")
@click.option("--out", "-o", type=click.Path(dir_okay=False), required=True,
              help="PNG output file (required)")
@click.option("--vmin", type=float, default=None,
              help="[1] density error at the low end of the colour scale "
                   "(default: auto, symmetric: -max |error|)")
@click.option("--vmax", type=float, default=None,
              help="[1] density error at the high end of the colour scale "
                   "(default: auto, symmetric: max |error|)")
@click.option("--width-px", type=click.IntRange(min=16), default=1600,
              help="[px] picture width (default: 1600)")
@click.option("--height-px", type=click.IntRange(min=16), default=900,
              help="[px] picture height (default: 900)")
@click.pass_obj
def render_cmd(obj, snapshots, time_, out, vmin, vmax, width_px, height_px):
    """Draw snapshot files side by side at one time: 2D runs as particles, 3D runs as a
    mid-plane slice and a projection, coloured by the density error."""
    from lpsph.pipeline.render import render

    obj.log(f"wrote {render(snapshots, time_, out, vmin, vmax, width_px, height_px)}")


from lpsph.cli.bench import bench_cmd, bench_records_cmd  # noqa: E402  (registered after the group exists)

cli.add_command(bench_cmd)
cli.add_command(bench_records_cmd)


def main(argv=None):
    """Entry point: every error is one line on stderr and a non-zero exit, never a traceback."""
    try:
        rv = cli.main(args=argv, prog_name="lpsph", standalone_mode=False)
    except click.exceptions.Exit as e:
        sys.exit(e.exit_code)
    except click.exceptions.Abort:
        click.echo("Error: interrupted", err=True)
        sys.exit(EXIT_INTERRUPTED)
    except click.ClickException as e:
        click.echo(f"Error: {e.format_message()}", err=True)
        sys.exit(EXIT_BAD_INPUT if isinstance(e, click.UsageError) else e.exit_code)
    except LpsphError as e:
        click.echo(f"Error: {e}", err=True)
        sys.exit(EXIT_BAD_INPUT)
    except KeyboardInterrupt:
        click.echo("Error: interrupted", err=True)
        sys.exit(EXIT_INTERRUPTED)
    except Exception as e:  # a bug, not bad input: still one line (set LPSPH_TRACEBACK=1 for it)
        import os

        if os.environ.get("LPSPH_TRACEBACK"):
            raise
        msg = str(e).strip().splitlines()[0] if str(e).strip() else ""
        click.echo(f"Error: internal error {type(e).__name__}: {msg} (set LPSPH_TRACEBACK=1 to "
                   "see where)", err=True)
        sys.exit(1)
    if isinstance(rv, int) and rv:
        sys.exit(rv)


if __name__ == "__main__":
    main()
