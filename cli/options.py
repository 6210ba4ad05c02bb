"""Options shared by the `lpsph` commands: one click option per run parameter, --set KEY=VALUE."""

from __future__ import annotations

import click

from lpsph import LpsphError
from lpsph.inputs.registry import owners, run_params


def _opt_name(p):
    return "--" + p.name.replace("_", "-")


def _help(p) -> str:
    """The parameter's help line: unit, text, default, and the solvers of a solver option."""
    who = owners(p.name)
    return p.describe() + (f" [{', '.join(who)}]" if who else "")


def run_param_options(func, skip=()):
    """Decorate a click command with one option per run parameter (unit and default in help;
    a solver's own option names its solvers)."""
    for p in reversed(run_params()):
        if p.name in skip:
            continue
        if p.kind is bool:
            flag = p.name.replace("_", "-")
            opt = click.option(f"--{flag}/--no-{flag}", p.name, default=None, help=_help(p))
        elif p.multi:
            opt = click.option(_opt_name(p), p.name, type=str, multiple=True, metavar="TEXT",
                               help=_help(p) + " (repeatable)")
        elif p.choices:
            opt = click.option(_opt_name(p), p.name, type=click.Choice(p.choices), default=None,
                               help=_help(p))
        else:
            mv = {float: "FLOAT", int: "INT"}.get(p.kind, "TEXT")
            opt = click.option(_opt_name(p), p.name, type=str, default=None, metavar=mv,
                               help=_help(p))
        func = opt(func)
    return func


def parse_sets(values) -> dict:
    out = {}
    for item in values:
        if "=" not in item:
            raise LpsphError(f"--set expects KEY=VALUE, got {item!r}")
        k, v = item.split("=", 1)
        out[k.strip()] = v.strip()
    return out


def collect_overrides(kwargs: dict, sets) -> dict:
    ov = parse_sets(sets)
    for p in run_params():
        v = kwargs.pop(p.name, None)
        if isinstance(v, tuple):  # a repeatable option: values joined with ";"
            v = ";".join(v) if v else None
        if v is not None:
            if p.name in ov:  # --t-end 0.02 --set t_end=0.01: which one was meant?
                raise LpsphError(f"two values for {p.name}: {_opt_name(p)} {v} and --set "
                                 f"{p.name}={ov[p.name]}; give one")
            ov[p.name] = v
    return ov
