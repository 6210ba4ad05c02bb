"""The solver registry's record type (``lpsph.inputs.registry`` holds the records)."""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field

from lpsph import LpsphError
from lpsph.inputs.params import Param


@dataclass(frozen=True)
class SolverRecord:
    """One solver as the rest of the code sees it.

    name: the value of the ``solver`` parameter (lower case, no spaces);
    cls: "package.module:Class", a ``lpsph.solvers.base.Solver`` subclass constructed as
        ``Class(cfg, fluid, scene, **kwargs)``;
    label: the name in tables and figure legends; reference: the method's publication;
    style: matplotlib line and marker style (color, marker) used in every figure;
    takes_lmax: the solver has a local-domain radius lmax (LPSPH-type solvers);
    iterative: the solver iterates its pressure (iterations per step mean something);
    paper: one of the methods of He et al. 2012 (the others are "beyond the paper");
    default_dt: its largest time step [s] when ``dt = auto`` (None: its own adaptive rule);
    options: its own run parameters (name, type, default, unit, help), beside the common ones;
    peers: the same method's name in peer codes, e.g. {"splishsplash": "DFSPH"}.
    """

    name: str
    cls: str
    label: str
    reference: str = ""
    style: dict = field(default_factory=dict)
    takes_lmax: bool = False
    iterative: bool = False
    paper: bool = False
    default_dt: float | None = 1e-3
    options: tuple[Param, ...] = ()
    kwargs: dict = field(default_factory=dict)
    peers: dict = field(default_factory=dict)

    def load(self):
        """The solver class (imported on first use)."""
        mod, _, attr = self.cls.partition(":")
        try:
            return getattr(importlib.import_module(mod), attr)
        except (ImportError, AttributeError) as e:
            raise LpsphError(f"solver {self.name}: cannot load {self.cls} ({e})") from None

    def make(self, cfg, fluid, scene):
        """A solver instance for this run."""
        return self.load()(cfg, fluid, scene, **self.kwargs)
