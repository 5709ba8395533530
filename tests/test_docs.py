"""Every ```python example of README.md and docs/*.md runs (```sh examples are not run).

Each example runs on its own: a fresh namespace, in a temporary working directory that
holds a link to the repository's ``search_spaces/``, so the examples' relative paths work
and whatever they write (``results/…``) lands in the temporary directory.  A traceback
names the page and the line of the Markdown file.
"""

from __future__ import annotations

import importlib.metadata
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```python[ \t]*\n(.*?)^```[ \t]*$", re.MULTILINE | re.DOTALL)
#: robot files named ``DIST:SUFFIX`` in an example need that distribution (``pip install '.[hands]'``)
DISTRIBUTIONS = ("example-robot-data", "robot-properties-fingers")


def _examples() -> list:
    out = []
    for page in PAGES:
        text = page.read_text(encoding="utf-8")
        for m in FENCE.finditer(text):
            line = text.count("\n", 0, m.start()) + 1  # the line of the opening fence
            name = f"{page.relative_to(ROOT).as_posix()}:{line}"
            out.append(pytest.param(name, line, m.group(1), id=name))
    return out


EXAMPLES = _examples()


def test_readme_and_docs_have_python_examples():
    pages = {p.values[0].partition(":")[0] for p in EXAMPLES}
    assert "README.md" in pages, "README.md must show the Python API in a ```python block"
    assert len(pages) > 1


@pytest.mark.parametrize(("name", "line", "code"), EXAMPLES)
def test_example_runs(name, line, code, tmp_path, monkeypatch):
    for dist in DISTRIBUTIONS:
        if f"{dist}:" in code:
            try:
                importlib.metadata.distribution(dist)
            except importlib.metadata.PackageNotFoundError:
                pytest.skip(f"{name} needs {dist} (pip install '.[hands]')")
    (tmp_path / "search_spaces").symlink_to(ROOT / "search_spaces", target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    # padded so that a traceback's line numbers are the Markdown file's; running the
    # repository's own examples is the point of this test
    exec(compile("\n" * line + code, name, "exec"), {"__name__": "__docs__"})  # noqa: S102


#: every Markdown page of the repository that names modules and files
NAMING = [*PAGES, ROOT / "results" / "README.md", *sorted((ROOT / "search_spaces").rglob("README.md"))]
DOTTED = re.compile(r"\bhandsearch(?:\.[A-Za-z_][A-Za-z0-9_]*)+")
FILE = re.compile(r"\b(?:handsearch|tests)/[A-Za-z0-9_/]+\.py\b")


def _resolves(name: str) -> bool:
    """``handsearch.a.b.c``: a module, or attributes of the longest importable prefix."""
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for attr in parts[i:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


@pytest.mark.parametrize("page", NAMING, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_named_modules_and_files_exist(page):
    text = page.read_text(encoding="utf-8")
    missing = sorted({m for m in DOTTED.findall(text) if not _resolves(m)}
                     | {f for f in FILE.findall(text) if not (ROOT / f).exists()})
    assert not missing, f"{page.relative_to(ROOT)} names what does not exist: {', '.join(missing)}"


ROLE = re.compile(r":(?:func|mod|class|meth|data|attr|exc):`~?(handsearch(?:\.[A-Za-z_][A-Za-z0-9_]*)+)`")


def test_docstring_cross_references_resolve():
    missing = sorted({f"{p.relative_to(ROOT).as_posix()}: {m}"
                      for p in (ROOT / "handsearch").rglob("*.py")
                      for m in ROLE.findall(p.read_text(encoding="utf-8")) if not _resolves(m)})
    assert not missing, "cross-references to what does not exist:\n" + "\n".join(missing)
