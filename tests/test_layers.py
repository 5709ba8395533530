"""The package's layers import only downward (see each subpackage's docstring), and no two
modules import each other, directly or round a loop."""

import ast
from pathlib import Path

import networkx as nx
import pytest

PKG = Path(__file__).resolve().parents[1] / "handsearch"
LAYERS = ["core", "model", "algebra", "engine", "analysis", "report", "design", "bench", "cli"]
ANYWHERE = {"errors", "__init__", "__main__", "__version__", "conftest"}  # handsearch.errors: imported from every layer


def _layer(module: str) -> int | None:
    """Layer index of a dotted handsearch module (``None`` for the top-level modules)."""
    parts = module.split(".")
    if parts[0] != "handsearch" or len(parts) < 2 or parts[1] in ANYWHERE:
        return None
    return LAYERS.index(parts[1])


def _type_checking_only(tree: ast.AST) -> set[int]:
    """Ids of the nodes under ``if TYPE_CHECKING:`` (imports never run)."""
    return {id(d) for n in ast.walk(tree)
            if isinstance(n, ast.If) and "TYPE_CHECKING" in ast.unparse(n.test)
            for c in n.body for d in ast.walk(c)}


def _imports(path: Path, runtime: bool = False):
    """(line, module) of every handsearch import of ``path``, at any depth (function bodies too);
    ``runtime``: without the ``if TYPE_CHECKING:`` ones."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    skip = _type_checking_only(tree) if runtime else set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.ImportFrom):
            if node.level:
                raise AssertionError(f"{path}: relative import (use absolute handsearch.… imports)")
            if node.module and node.module.startswith("handsearch"):
                yield node.lineno, node.module
                for a in node.names:  # from handsearch.core import linalg
                    yield node.lineno, f"{node.module}.{a.name}"
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("handsearch"):
                    yield node.lineno, a.name


MODULES = sorted(p for p in PKG.rglob("*.py") if p.parent != PKG)


def _name(path: Path, root: Path) -> str:
    """Dotted module name of a file of the package at ``root`` (a package: its ``__init__``)."""
    parts = path.relative_to(root.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph(paths, root: Path = PKG) -> nx.DiGraph:
    """Module -> module it imports (``from pkg import name``: ``pkg.name`` when that is a module,
    else ``pkg``); a package's implicit import of its parents is not an edge."""
    names = {_name(p, root) for p in paths}
    g = nx.DiGraph()
    for p in paths:
        g.add_node(_name(p, root))
        for _, module in _imports(p, runtime=True):
            if module in names:
                g.add_edge(_name(p, root), module)
            elif module.rpartition(".")[0] in names and not (root.parent / module.replace(".", "/")).is_dir():
                # from pkg import function (a namespace package is no module: no edge)
                g.add_edge(_name(p, root), module.rpartition(".")[0])
    g.remove_edges_from(list(nx.selfloop_edges(g)))
    return g


def test_every_subpackage_is_a_layer():
    subs = sorted(p.name for p in PKG.iterdir() if p.is_dir() and (p / "__init__.py").exists())
    assert sorted(LAYERS) == subs


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PKG)))
def test_imports_only_downward(path):
    own = LAYERS.index(path.relative_to(PKG).parts[0])
    for line, module in _imports(path):
        layer = _layer(module)
        assert layer is None or layer <= own, (
            f"{path.relative_to(PKG)}:{line} imports {module}: layer {LAYERS[own]} may not import "
            f"from the layer above it ({LAYERS[layer]})"
        )


def test_the_checker_catches_an_upward_import(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("from handsearch.design import screen\n")
    layers = [_layer(m) for _, m in _imports(bad)]
    assert max(layers) == LAYERS.index("design")


def test_no_import_cycles():
    g = import_graph(sorted(PKG.rglob("*.py")))
    loops = [sorted(c) for c in nx.strongly_connected_components(g) if len(c) > 1]
    assert not loops, "modules importing each other (import from the submodule, not the package): " + "; ".join(
        " -> ".join(u for u, _ in nx.find_cycle(g.subgraph(c))) for c in loops)


def test_the_checker_catches_a_cycle(tmp_path):
    pkg = tmp_path / "handsearch" / "design" / "screen"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("from handsearch.design.screen.finite import finite_refuted\n")
    (pkg / "finite.py").write_text("def f():\n    from handsearch.design.screen import choice_arrays\n")
    g = import_graph(sorted(pkg.glob("*.py")), root=tmp_path / "handsearch")
    assert not nx.is_directed_acyclic_graph(g)
