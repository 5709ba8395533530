"""The package's layers import only downward (see each subpackage's docstring)."""

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "handsearch"
LAYERS = ["core", "model", "algebra", "engine", "analysis", "report", "design", "cli"]
ANYWHERE = {"errors", "__init__", "__main__", "__version__", "conftest"}  # handsearch.errors: imported from every layer


def _layer(module: str) -> int | None:
    """Layer index of a dotted handsearch module (``None`` for the top-level modules)."""
    parts = module.split(".")
    if parts[0] != "handsearch" or len(parts) < 2 or parts[1] in ANYWHERE:
        return None
    return LAYERS.index(parts[1])


def _imports(path: Path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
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
