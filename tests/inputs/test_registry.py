"""The solver registry: one record per solver, options per solver, plugins through entry
points (a plugin's failures skip the plugin, never the built-in solvers)."""

from __future__ import annotations

import warnings
from importlib import metadata

import pytest

from lpsph import LpsphError
from lpsph.inputs import registry
from lpsph.inputs.config import resolve
from lpsph.inputs.params import COMMON_PARAMS, Param
from lpsph.inputs.registry import SolverRecord


def test_builtin_solvers_and_their_records():
    names = registry.names()
    assert names[:6] == ("wcsph", "pcisph", "lpsph", "ilpsph", "iisph", "dfsph")
    assert registry.names(takes_lmax=True) == ("lpsph", "ilpsph")
    assert set(registry.names(paper=True)) == {"wcsph", "pcisph", "lpsph", "ilpsph"}
    for n in names:
        rec = registry.record(n)
        assert rec.label and rec.reference and rec.style.get("color") and rec.style.get("marker")
        cls = rec.load()  # the class path resolves
        assert cls.__name__ in rec.cls
    labels = [registry.label(n) for n in names]
    assert len(set(labels)) == len(labels)
    assert registry.by_label()["i-LPSPH"] == "ilpsph"


def test_unknown_solver_is_one_line():
    with pytest.raises(LpsphError, match="unknown solver 'nope'; choose from wcsph"):
        registry.record("nope")
    assert registry.label("nope") == "nope"  # an old or foreign run file keeps its name
    assert registry.style("nope")["color"] == "grey"


def test_a_run_has_the_common_parameters_and_its_solvers_own():
    common = {p.name for p in COMMON_PARAMS}
    for n, rec in registry.solvers().items():
        cfg = resolve("dam_break_2d", {"solver": n})
        assert set(cfg.params) == common | {p.name for p in rec.options}
    assert "lmax" not in resolve("dam_break_2d", {"solver": "pcisph"}).params
    assert resolve("dam_break_2d", {"solver": "ilpsph", "lmax": "2H"}).params["lmax"] == "2h"
    # another solver's option: one line naming the solvers that have it, or dropped (specs)
    with pytest.raises(LpsphError, match="relaxation is an option of pcisph, not of solver dfsph"):
        resolve("dam_break_2d", {"solver": "dfsph", "relaxation": 0.5})
    cfg = resolve("dam_break_2d", {"solver": "dfsph", "relaxation": 0.5}, foreign="drop")
    assert "relaxation" not in cfg.params
    with pytest.raises(LpsphError, match="relaxation must be positive"):  # still validated
        resolve("dam_break_2d", {"solver": "dfsph", "relaxation": -1}, foreign="drop")
    assert cfg.get("relaxation") == 1.0  # a parameter the run does not have: its default


def test_the_parameter_table_names_each_option_once():
    names = [p.name for p in registry.run_params()]
    assert len(names) == len(set(names))
    assert registry.param_index()["solver"].choices == registry.names()
    assert "auto: its own adaptive rule for wcsph" in registry.param_index()["dt"].help
    assert registry.owners("lmax") == ("lpsph", "ilpsph")
    assert registry.owners("eta") == ()


class _EP:
    """A stand-in entry point."""

    def __init__(self, name, obj=None, error=None):
        self.name, self.value, self._obj, self._error = name, f"fake:{name}", obj, error

    def load(self):
        if self._error:
            raise self._error
        return self._obj


@pytest.fixture
def fake_plugins(monkeypatch):
    """Install stand-in entry points; the registry's caches are cleared before and after."""
    def install(*eps):
        monkeypatch.setattr(metadata, "entry_points", lambda group=None: list(eps))
        for f in (registry.solvers, registry.run_params, registry.param_index):
            f.cache_clear()

    yield install
    for f in (registry.solvers, registry.run_params, registry.param_index):
        f.cache_clear()


def test_plugins_join_and_bad_ones_are_skipped_with_a_warning(fake_plugins):
    opt = Param("my_gain", float, 2.0, "1", "a plugin option", positive=True)
    good = SolverRecord("mysolver", "lpsph.solvers.wcsph:WCSPH", "Mine", options=(opt,))
    clash_name = SolverRecord("pcisph", "x:y", "Clash")
    clash_opt = SolverRecord("other", "x:y", "Other",
                             options=(Param("lmax", float, 1.0, "m", "not LPSPH's lmax"),))
    common_opt = SolverRecord("third", "x:y", "Third",
                              options=(Param("eta", float, 1.0, "1", "a common name"),))
    fake_plugins(_EP("good", good), _EP("broken", error=ImportError("no module")),
                 _EP("clash", clash_name), _EP("opt", clash_opt), _EP("common", common_opt),
                 _EP("junk", object()))
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        recs = registry.solvers()
    said = " | ".join(str(x.message) for x in w)
    assert "mysolver" in recs and recs["pcisph"].label == "PCISPH"
    for n in ("other", "third"):
        assert n not in recs
    for why in ("'broken'", "ImportError", "'clash'", "is taken", "'opt'", "differs",
                "common parameter", "'junk'", "not a SolverRecord"):
        assert why in said, said
    cfg = resolve("dam_break_2d", {"solver": "mysolver", "my_gain": "3"})
    assert cfg.params["my_gain"] == 3.0 and registry.owners("my_gain") == ("mysolver",)


def test_a_broken_entry_point_table_leaves_the_builtins(fake_plugins, monkeypatch):
    def boom(group=None):
        raise RuntimeError("corrupt metadata")

    fake_plugins()
    monkeypatch.setattr(metadata, "entry_points", boom)
    with pytest.warns(RuntimeWarning, match="cannot read the lpsph.solvers entry points"):
        assert registry.names()[:2] == ("wcsph", "pcisph")
