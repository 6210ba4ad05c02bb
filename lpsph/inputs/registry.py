"""The solver registry: one record per pressure solver, the one place that lists them.

A record holds what the rest of the code reads about a solver: its name (the ``solver``
parameter's value), its class (an import path, loaded on first use), its label and plot
style, whether it takes an lmax, whether it iterates, whether it is one of the paper's
methods, and its own options (``Param`` rows with unit and default). The parameter table of
a run is the common table (``lpsph.inputs.params.COMMON_PARAMS``) plus the options of its
solver; the CLI, the specs, the tables, the figures, the readings, bench, peers and the tests
all read the records through the functions below.

The built-in records are ``lpsph.inputs.solver_records.BUILTIN``. Other installed packages
add solvers through the entry-point group ``lpsph.solvers``: each entry point names a
``SolverRecord`` (examples/lpsph-solver-example shows one). A plugin whose record cannot be
loaded, whose name is already taken, or whose options clash with another solver's option of
the same name, is skipped with a one-line warning; the built-in solvers always load.
"""

from __future__ import annotations

import dataclasses
import warnings
from functools import cache
from importlib import metadata

from lpsph import LpsphError
from lpsph.inputs.params import COMMON_PARAMS, Param
from lpsph.inputs.record import SolverRecord
from lpsph.inputs.solver_records import BUILTIN

ENTRY_POINT_GROUP = "lpsph.solvers"
__all__ = ["SolverRecord", "solvers", "record", "names", "label", "style", "run_params",
           "param_index", "params_of", "owners"]


def _check(rec, options: dict[str, Param]) -> str | None:
    """Why the record cannot join (None: it can); ``options`` the options seen so far."""
    if not isinstance(rec, SolverRecord):
        return f"not a SolverRecord ({type(rec).__name__})"
    if not rec.name or rec.name != rec.name.strip().lower() or " " in rec.name:
        return f"bad solver name {rec.name!r} (lower case, no spaces)"
    common = {p.name for p in COMMON_PARAMS}
    for p in rec.options:
        if p.name in common:
            return f"option {p.name!r} is a common parameter"
        if p.name in options and options[p.name] != p:
            return f"option {p.name!r} differs from another solver's option of that name"
    return None


def _plugins() -> list:
    try:
        eps = metadata.entry_points(group=ENTRY_POINT_GROUP)
    except Exception as e:  # a broken installation must not break the built-in solvers
        warnings.warn(f"lpsph: cannot read the {ENTRY_POINT_GROUP} entry points ({e})",
                      RuntimeWarning, stacklevel=3)
        return []
    out = []
    for ep in sorted(eps, key=lambda e: e.name):
        try:
            out.append((ep, ep.load()))
        except Exception as e:
            warnings.warn(f"lpsph: skipping solver plugin {ep.name!r} ({ep.value}): "
                          f"{type(e).__name__}: {e}", RuntimeWarning, stacklevel=3)
    return out


@cache
def solvers() -> dict[str, SolverRecord]:
    """Every solver, by name: the built-in ones in their order, then the plugins by name."""
    out: dict[str, SolverRecord] = {}
    options: dict[str, Param] = {}
    for rec in BUILTIN:
        why = _check(rec, options) or ("name taken" if rec.name in out else None)
        if why:
            raise LpsphError(f"built-in solver record {rec.name!r}: {why}")
        out[rec.name] = rec
        options.update({p.name: p for p in rec.options})
    for ep, rec in _plugins():
        why = _check(rec, options)
        if why is None and rec.name in out:
            why = f"the name {rec.name!r} is taken"
        if why:
            warnings.warn(f"lpsph: skipping solver plugin {ep.name!r} ({ep.value}): {why}",
                          RuntimeWarning, stacklevel=2)
            continue
        out[rec.name] = rec
        options.update({p.name: p for p in rec.options})
    return out


def names(**where) -> tuple[str, ...]:
    """Solver names, optionally those whose record fields equal the given values, e.g.
    ``names(takes_lmax=True)``, ``names(iterative=True)``."""
    return tuple(n for n, r in solvers().items()
                 if all(getattr(r, k) == v for k, v in where.items()))


def record(name: str) -> SolverRecord:
    """The record of a solver; LpsphError naming the choices if there is none."""
    recs = solvers()
    if name not in recs:
        raise LpsphError(f"unknown solver {name!r}; choose from {', '.join(recs)}")
    return recs[name]


def label(name: str) -> str:
    """A solver's label (its name if it has no record: an old or foreign run file)."""
    rec = solvers().get(name)
    return rec.label if rec is not None else str(name)


def style(name: str) -> dict:
    """A solver's plot style (grey crosses for a solver without a record)."""
    rec = solvers().get(name)
    return dict(rec.style) if rec is not None and rec.style else {"color": "grey", "marker": "x"}


def by_label() -> dict[str, str]:
    """Label -> name, for tables keyed by the paper's method names."""
    return {r.label: n for n, r in solvers().items()}


def _dt_help(p: Param) -> Param:
    groups: dict[str, list[str]] = {}
    for n, r in solvers().items():
        key = "its own adaptive rule" if r.default_dt is None else f"{r.default_dt:g}"
        groups.setdefault(key, []).append(n)
    auto = "; ".join(f"{k} for {', '.join(v)}" for k, v in groups.items())
    return dataclasses.replace(p, help=f"{p.help}; auto: {auto}")


@cache
def run_params() -> tuple[Param, ...]:
    """The whole parameter table: the common parameters (the ``solver`` choices filled in from
    the registry), then every solver's own options once each."""
    out = []
    for p in COMMON_PARAMS:
        if p.name == "solver":
            p = dataclasses.replace(p, choices=tuple(solvers()))
        elif p.name == "dt":
            p = _dt_help(p)
        out.append(p)
    seen = {p.name for p in out}
    for rec in solvers().values():
        for p in rec.options:
            if p.name not in seen:
                seen.add(p.name)
                out.append(p)
    return tuple(out)


@cache
def param_index() -> dict[str, Param]:
    """Parameter name -> Param over the whole table (``run_params``)."""
    return {p.name: p for p in run_params()}


def params_of(solver: str) -> tuple[Param, ...]:
    """The parameters of a run of this solver: the common ones and the solver's own."""
    own = {p.name for p in record(solver).options}
    common = {p.name for p in COMMON_PARAMS}
    return tuple(p for p in run_params() if p.name in common or p.name in own)


def owners(option: str) -> tuple[str, ...]:
    """The solvers that have this option of their own (empty for a common parameter)."""
    return tuple(n for n, r in solvers().items() if any(p.name == option for p in r.options))


def solver_option_names() -> set[str]:
    """Names of all the solvers' own options."""
    return {p.name for r in solvers().values() for p in r.options}
