"""Every broken input file gives one stderr line naming the file, key and rule; exit 2.

The corpus is ``tests/bad_inputs/``: each file's first line reads
``# expect: KEY | RULE`` -- the key path the error must name (``<file>`` for an error about
the whole file) and a fragment of the rule it must state.  Files starting ``hand_`` are
hand files (run through ``analyze``), ``space_`` design spaces (run through ``enumerate``).
Files that cannot carry a comment (empty, binary, not UTF-8, a directory, an unreadable
path) are listed in :data:`FILE_LEVEL`.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from handsearch.cli import main

ROOT = Path(__file__).resolve().parents[1]
CORPUS = ROOT / "tests" / "bad_inputs"

#: files without an ``# expect:`` line: name -> rule fragment (the key path is empty)
FILE_LEVEL = {
    "empty.yaml": "must hold a mapping at top level, got nothing",
    "comment_only.yaml": "must hold a mapping at top level, got nothing",
    "binary.yaml": "is not a UTF-8 text file",
    "latin1.toml": "is not a UTF-8 text file",
}


def _expectation(path: Path) -> tuple[str, str]:
    first = path.read_text(encoding="utf-8").splitlines()[0]
    assert first.startswith("# expect: "), f"{path.name}: first line must be '# expect: KEY | RULE'"
    key, rule = (s.strip() for s in first[len("# expect: "):].split("|", 1))
    return ("" if key == "<file>" else key), rule


def _argv(path: str, tmp: Path) -> list[str]:
    if Path(path).name.startswith("space_"):
        return ["enumerate", path, "--out", str(tmp / "out"), "--no-progress"]
    return ["analyze", path]


def _corpus() -> list[Path]:
    return sorted(p for p in CORPUS.iterdir() if p.name not in FILE_LEVEL)


def _assert_one_line(err: str, path: str, key: str, rule: str) -> None:
    lines = err.splitlines()
    assert len(lines) == 1, f"expected one stderr line, got:\n{err}"
    line = lines[0]
    assert "Traceback" not in err
    prefix = f"handsearch: error: {path}: " + (f"{key}: " if key else "")
    assert line.startswith(prefix), f"{line!r} does not start with {prefix!r}"
    assert rule in line, f"{line!r} does not state {rule!r}"


def test_corpus_is_large_enough():
    files = _corpus()
    assert len([p for p in files if p.name.startswith("hand_")]) >= 40
    assert len([p for p in files if p.name.startswith("space_")]) >= 15


@pytest.mark.parametrize("path", _corpus(), ids=lambda p: p.name)
def test_corpus_file(path, tmp_path, capsys):
    key, rule = _expectation(path)
    rel = str(path.relative_to(ROOT))
    assert main(_argv(rel, tmp_path)) == 2
    out = capsys.readouterr()
    _assert_one_line(out.err, rel, key, rule)
    assert not (tmp_path / "out").exists(), "a rejected space must not create its output folder"


@pytest.mark.parametrize("name", sorted(FILE_LEVEL))
def test_file_level(name, tmp_path, capsys):
    rel = str((CORPUS / name).relative_to(ROOT))
    assert main(["analyze", rel]) == 2
    _assert_one_line(capsys.readouterr().err, rel, "", FILE_LEVEL[name])


def test_directory(tmp_path, capsys):
    d = tmp_path / "hand.yaml"
    d.mkdir()
    assert main(["analyze", str(d)]) == 2
    _assert_one_line(capsys.readouterr().err, str(d), "", "is a directory, not a file")


def test_missing_file(tmp_path, capsys):
    p = str(tmp_path / "nope.yaml")
    assert main(["check", p, "--motion", "D"]) == 2
    _assert_one_line(capsys.readouterr().err, p, "", "file not found")


def test_path_through_a_file(tmp_path, capsys):
    # An unreadable path that fails even as root (chmod 000 does not stop root): a
    # path that runs *through* a regular file.
    f = tmp_path / "plain"
    f.write_text("x")
    p = str(f / "hand.yaml")
    assert main(["actuators", p, "--size", "1"]) == 2
    _assert_one_line(capsys.readouterr().err, p, "", "cannot read file")


def test_unreadable_file(tmp_path, capsys, monkeypatch):
    # Tests run as root, where chmod 000 does not make a file unreadable: make the read
    # fail the way it does for an ordinary user instead.
    p = tmp_path / "locked.yaml"
    p.write_text("fingers: []\n")

    def denied(self, *a, **k):
        raise PermissionError(13, "Permission denied", str(self))

    monkeypatch.setattr(Path, "read_bytes", denied)
    monkeypatch.setattr(Path, "read_text", denied)
    assert main(["analyze", str(p)]) == 2
    _assert_one_line(capsys.readouterr().err, str(p), "", "cannot read file: permission denied")


SUBPROCESS_SAMPLE = [
    "hand_huge_point.yaml",
    "hand_unknown_top_key.yaml",
    "hand_toml_nan.toml",
    "space_unknown_finger_key.yaml",
    "binary.yaml",
]


@pytest.mark.parametrize("name", SUBPROCESS_SAMPLE)
def test_subprocess_sample(name, tmp_path):
    path = CORPUS / name
    rel = str(path.relative_to(ROOT))
    if name in FILE_LEVEL:
        key, rule = "", FILE_LEVEL[name]
    else:
        key, rule = _expectation(path)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    r = subprocess.run(
        [sys.executable, "-m", "handsearch", *_argv(rel, tmp_path)],
        check=False, cwd=ROOT, env=env, capture_output=True, text=True, timeout=120,
    )
    assert r.returncode == 2, r.stderr
    assert r.stdout == ""
    _assert_one_line(r.stderr, rel, key, rule)
