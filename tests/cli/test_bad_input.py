"""Every broken input file gives one stderr line naming the file, key and rule; exit 2.

The corpus is ``tests/bad_inputs/``: each file's first line reads
``# expect: KEY | RULE`` -- the key path the error must name (``<file>`` for an error about
the whole file) and a fragment of the rule it must state.  Files starting ``hand_`` are
hand files (run through ``analyze``), ``space_`` design spaces (run through ``enumerate``).
Files that cannot carry a comment (empty, binary, not UTF-8, a directory, an unreadable
path) are listed in :data:`FILE_LEVEL`; URDF files (``urdf_``, analysed with ``--palm`` and
``--tip`` options) in :data:`URDF`.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from handsearch.cli import main
from tests.paths import ROOT

CORPUS = ROOT / "tests" / "bad_inputs"

#: files without an ``# expect:`` line: name -> rule fragment (the key path is empty)
FILE_LEVEL = {
    "empty.yaml": "must hold a mapping at top level, got nothing",
    "comment_only.yaml": "must hold a mapping at top level, got nothing",
    "binary.yaml": "is not a UTF-8 text file",
    "latin1.toml": "is not a UTF-8 text file",
}


#: URDF cases: name -> (options, key path, rule fragment); ``<file>``: the whole file
URDF = {
    "urdf_not_xml.urdf": ("--palm palm --tip l2", "<file>", "is not a URDF file Pinocchio can read"),
    "urdf_unknown_tip.urdf": ("--palm palm --tip nowhere", "--tip", "no link or frame 'nowhere'"),
    "urdf_unknown_palm.urdf": ("--palm hand --tip l2", "--palm", "no link or frame 'hand'"),
    "urdf_tip_not_below_palm.urdf": ("--palm l2 --tip l1", "--tip", "is not a descendant of the palm"),
    "urdf_mimic_unknown.urdf": ("--palm palm --tip l2", "joints.j2.mimic", "names joint 'j9', which does not exist"),
    "urdf_mimic_not_number.urdf": ("--palm palm --tip l2", "<file>", "multiplier value (two) is not a valid float"),
    "urdf_q_unknown.urdf": ("--palm palm --tip l2 --q j7=0.1", "--q", "unknown joint 'j7'"),
    "urdf_q_outside_limits.urdf": ("--palm palm --tip l2 --q j1=3", "--q", "j1=3 is outside the joint limits"),
    "urdf_tip_twice.urdf": ("--palm palm --tip l2 --tip l2", "--tip", "each tip must be named once"),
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
    return sorted(p for p in CORPUS.iterdir() if p.name not in FILE_LEVEL and p.name not in URDF)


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


@pytest.mark.parametrize("name", sorted(URDF))
def test_urdf_file(name, capsys):
    pytest.importorskip("pinocchio")
    opts, key, rule = URDF[name]
    rel = str((CORPUS / name).relative_to(ROOT))
    assert main(["analyze", rel, *opts.split()]) == 2
    _assert_one_line(capsys.readouterr().err, rel, "" if key == "<file>" else key, rule)


def test_urdf_corpus_is_listed():
    assert sorted(p.name for p in CORPUS.glob("urdf_*")) == sorted(URDF)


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
