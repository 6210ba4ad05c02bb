"""The package layout: no import circles, and each layer imports only the layers below it.

Layers, bottom to top: lpsph (the error type) and lpsph.inputs (the parameter table, the
scenes, the paper's tables and the run configuration that every layer reads), core, solvers,
run (the time loop and its outputs), sweep (specs and the runner: the input side of
experiments), pipeline (the output side: tables, figures, claims, report, publish) and
studies, cli. There are no exceptions.
Every import counts, also those inside functions; imports under ``if TYPE_CHECKING:`` do not
(they never run).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAYER = {"inputs": 0, "core": 1, "solvers": 2, "run": 3, "sweep": 4, "pipeline": 5, "studies": 5, "cli": 6}


def _modules() -> dict[str, Path]:
    mods = {}
    for path in (ROOT / "lpsph").rglob("*.py"):
        rel = path.relative_to(ROOT).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join(parts)] = path
    for path in (ROOT / "cli").glob("*.py"):  # installed as lpsph.cli
        name = "lpsph.cli" if path.stem == "__init__" else f"lpsph.cli.{path.stem}"
        mods[name] = path
    return mods


def _is_type_checking(node: ast.If) -> bool:
    return isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING"


def _imports(path: Path, name: str, mods: dict) -> set[str]:
    tree = ast.parse(path.read_text())
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and _is_type_checking(node):
            skip.update(id(n) for b in node.body for n in ast.walk(b))
    package = name if path.stem == "__init__" else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[: len(anchor) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in node.names]
        else:
            continue
        out.update(t for t in targets if t in mods and t != name)
    return out


GRAPH = {name: _imports(path, name, mods) for mods in [_modules()] for name, path in mods.items()}


def _cycle() -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for m in sorted(GRAPH[n]):
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in state and (c := visit(m)):
                return c
        state[n] = 2
        stack.pop()
        return None

    for n in sorted(GRAPH):
        if n not in state and (c := visit(n)):
            return c
    return None


def test_graph_sees_the_modules():
    assert "lpsph.core.sph" in GRAPH and "lpsph.cli.main" in GRAPH
    assert "lpsph.core.sph" in GRAPH["lpsph.solvers.base"]  # `from lpsph.core import sph`
    assert _layer("lpsph.sweep.spec") < _layer("lpsph.pipeline.tables")  # the sweep never reads
    assert "lpsph.sweep.runner" in GRAPH["lpsph.cli.main"]  # tables back, the CLI runs both


def test_no_import_circle():
    cycle = _cycle()
    assert cycle is None, " -> ".join(cycle)


def _layer(mod: str) -> int:
    parts = mod.split(".")
    return LAYER.get(parts[1], 0) if len(parts) > 1 else 0


@pytest.mark.parametrize("mod", sorted(GRAPH))
def test_imports_go_down_the_layers(mod):
    up = sorted(m for m in GRAPH[mod] if _layer(m) > _layer(mod))
    assert not up, f"{mod} imports higher layers: {', '.join(up)}"


def _private_uses(path: Path, mods: dict) -> list[str]:
    """Where ``path`` imports a private name (one leading underscore) from another lpsph
    module, or reaches one as an attribute of an imported lpsph module or name."""
    tree = ast.parse(path.read_text())
    bound, out = set(), []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.level or (node.module or "").startswith("lpsph")):
            for a in node.names:
                if a.name.startswith("_") and not a.name.startswith("__"):
                    out.append(f"line {node.lineno}: imports {a.name} from {node.module}")
                bound.add(a.asname or a.name)
        elif isinstance(node, ast.Import):
            bound.update((a.asname or a.name).split(".")[0] for a in node.names
                         if a.name.startswith("lpsph"))
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and node.attr.startswith("_")
                and not node.attr.startswith("__") and isinstance(node.value, ast.Name)
                and node.value.id in bound):
            out.append(f"line {node.lineno}: uses {node.value.id}.{node.attr}")
    return out


@pytest.mark.parametrize("mod", sorted(_modules()))
def test_no_private_name_crosses_modules(mod):
    """A helper used by two modules is public in the module where it belongs."""
    used = _private_uses(_modules()[mod], GRAPH)
    assert not used, f"{mod}: " + "; ".join(used)


def test_the_private_name_check_sees_a_crossing(tmp_path):
    bad = tmp_path / "m.py"
    bad.write_text("from lpsph.run.recorder import _x\nfrom lpsph.core import sph\nsph._y\n")
    assert len(_private_uses(bad, GRAPH)) == 2


def test_test_files_have_unique_basenames():
    """pytest imports a test file by its basename (tests/ has no __init__.py): two files of
    one name in two folders stop the collection of the whole suite."""
    seen: dict[str, Path] = {}
    for path in sorted((ROOT / "tests").rglob("test_*.py")):
        assert path.name not in seen, f"{path} and {seen[path.name]} share a basename"
        seen[path.name] = path
