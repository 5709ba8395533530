"""The screen's kernel path is said and recorded: a loud one-line notice when the numpy
path runs, a ``kernels`` field in manifests, checkpoints and studies, and no resume across
paths without screening afresh (enumerate) or a one-line refusal (search)."""

import json
import os
import subprocess
import sys

import optuna
import pytest

from handsearch.core import kernels
from tests.paths import ROOT

QS = "search_spaces/quickstart.yaml"


def _run(*args, numpy: bool):
    env = {k: v for k, v in os.environ.items() if k != "HANDSEARCH_KERNELS"}
    env.update(PYTHONPATH=str(ROOT), MPLBACKEND="Agg", OPENBLAS_NUM_THREADS="1")
    if numpy:
        env["HANDSEARCH_KERNELS"] = "numpy"
    return subprocess.run([sys.executable, "-m", "handsearch", *args], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=900, check=False)


def _notices(err: str) -> list[str]:
    return [line for line in err.splitlines() if "screen kernels:" in line]


def test_the_notice_names_the_path_the_reason_and_the_slowdown(monkeypatch):
    monkeypatch.setattr(kernels, "_KERNELS", None)
    monkeypatch.setattr(kernels, "_STATUS", "numpy: HANDSEARCH_KERNELS=numpy")
    text = kernels.fallback_notice()
    assert "numpy path" in text and "HANDSEARCH_KERNELS=numpy" in text and "slower" in text
    assert "\n" not in text and kernels.path() == "numpy"
    monkeypatch.setattr(kernels, "_STATUS", "numpy: numba is not installed (No module named 'numba')")
    assert "pip install numba" in kernels.fallback_notice()


@pytest.mark.skipif(kernels.compiled() is None, reason=f"screen kernels: {kernels.status()}")
def test_no_notice_where_the_kernels_run():
    assert kernels.fallback_notice() is None and kernels.path() == "compiled"


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_enumerate_says_and_records_the_numpy_path(tmp_path, jobs):
    """One stderr line at the start, ``kernels`` in the manifest and the checkpoint; a
    resume on the other path screens afresh (with a warning naming the change)."""
    out = tmp_path / "q"
    p = _run("enumerate", QS, "--out", str(out), "--no-progress", "--jobs", jobs, numpy=True)
    assert p.returncode == 0, p.stderr
    notes = _notices(p.stderr)
    assert len(notes) == 1 and "numpy path" in notes[0] and "HANDSEARCH_KERNELS=numpy" in notes[0]
    assert p.stderr.splitlines()[0] == notes[0]  # at the start
    assert json.loads((out / "manifest.json").read_text())["kernels"] == "numpy"
    assert json.loads((out / "checkpoint" / "meta.json").read_text())["kernels"] == "numpy"
    if kernels.compiled() is None:
        return
    table = (out / "ranked.csv").read_bytes()
    p = _run("enumerate", QS, "--out", str(out), "--no-progress", "--jobs", jobs, numpy=False)
    assert p.returncode == 0, p.stderr
    assert not _notices(p.stderr)
    assert "kernels 'numpy' (now 'compiled')" in p.stderr and "starting afresh" in p.stderr
    assert json.loads((out / "manifest.json").read_text())["kernels"] == "compiled"
    assert (out / "ranked.csv").read_bytes() == table  # the same floats on both paths


@pytest.mark.skipif(kernels.compiled() is None, reason=f"screen kernels: {kernels.status()}")
def test_search_records_the_path_and_refuses_another(tmp_path):
    out = tmp_path / "s"
    args = ("search", QS, "--trials", "16", "--seed", "2", "--top", "1", "--out", str(out), "--no-progress")
    p = _run(*args, numpy=True)
    assert p.returncode == 0, p.stderr
    assert len(_notices(p.stderr)) == 1
    assert json.loads((out / "manifest.json").read_text())["kernels"] == "numpy"
    p = _run(*args[:3], "32", *args[4:], numpy=False)
    assert p.returncode == 2 and p.stderr.count("\n") == 1, p.stderr
    assert "kernels 'numpy' (now 'compiled')" in p.stderr and "HANDSEARCH_KERNELS=numpy" in p.stderr
    st = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(out / "study.log")))
    assert len(optuna.load_study(study_name="quickstart", storage=st).trials) == 16  # no trial added


def test_bench_says_and_reports_the_path():
    p = _run("bench", QS, "--layouts", "64", "--repeat", "1", "--json", numpy=True)
    assert p.returncode == 0, p.stderr
    assert len(_notices(p.stderr)) == 1
    r = json.loads(p.stdout)
    assert r["kernels"] == "numpy" and r["kernels_status"] == "numpy: HANDSEARCH_KERNELS=numpy"
