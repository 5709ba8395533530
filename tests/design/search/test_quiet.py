"""A search's terminal: its progress bar, its summary and real problems, on every storage.

What optuna warns of and handsearch expects (heartbeats outside ``Study.optimize``, the
experimental heartbeat check it chose) is silenced at the call that causes it, never for the
whole process: a user's own warnings still show.

What stderr may hold (:func:`unexpected` says what else it holds):

* progress-bar frames: ``search NAME:  40%|████      | 16/40 [00:02<00:03, 6.1trial/s, ...]``,
  each drawn over the last after a ``\\r`` (tqdm);
* one-line notices: handsearch logs them bare (``%(message)s``, Python's last-resort handler
  when the command line sets none up), one line flush left, such as ``SQLite is not for
  parallel writers: ...``; one logged while the bar is drawn follows the frame on its line.

Anything else is not allowed: an indented line (a warning's source line, a traceback's
frames: what goes on over several lines), or a line naming a warning, an error, an exception
or a traceback (``.../study.py:580: UserWarning: ...``).
"""

import os
import re
import subprocess
import sys
import textwrap

import pytest

from tests.paths import ROOT

QS = "search_spaces/quickstart.yaml"
BAR = re.compile(r"search \S+: +\d+%\|[^|]*\| +\d+/\d+ \[[^\]]*\]")
NOTICE = re.compile(r"\S.*")
NOT_A_NOTICE = re.compile(r"warning|error|exception|traceback", re.IGNORECASE)
SQLITE = "SQLite is not for parallel writers: use it with one worker, or PostgreSQL"


def unexpected(stderr: str) -> list[str]:
    """The pieces of ``stderr`` that are neither progress-bar frames nor one-line notices."""
    bad = []
    for line in stderr.split("\n"):
        for piece in line.split("\r"):
            frame = BAR.match(piece)
            rest = piece[frame.end():] if frame else piece  # a notice may follow a frame
            if rest and not (NOTICE.fullmatch(rest) and not NOT_A_NOTICE.search(rest)):
                bad.append(piece)
    return bad


def _run(*args, cwd=ROOT, code=None):
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    cmd = [sys.executable, "-c", code] if code else [sys.executable, "-m", "handsearch", "search", QS, *args]
    return subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_the_check_tells_bar_and_notices_from_warnings():
    ok = ("SQLite is not for parallel writers: use it with one worker, or PostgreSQL\n"
          "\rsearch quickstart:   0%|          | 0/8 [00:00<?, ?trial/s]"
          "\rsearch quickstart:  50%|█████     | 4/8 [00:01<00:01,  3.1trial/s]storage x back after 3 s\n"
          "\rsearch quickstart: 100%|██████████| 8/8 [00:01<00:00,  4.62trial/s, best=0 prim, 5 act, distinct=6]\n")
    assert unexpected(ok) == []
    noisy = ("\rsearch quickstart:   0%|          | 0/8 [00:00<?, ?trial/s]/work/venv/lib/python3.11/site-packages/"
             "optuna/study/study.py:580: UserWarning: Heartbeat of storage is supposed to be used with "
             "Study.optimize.\n  optuna_warn(\"Heartbeat of storage is supposed to be used with Study.optimize.\")\n"
             "storage.py:186: ExperimentalWarning: fail_stale_trials is experimental\n"
             "Traceback (most recent call last):\n  File \"x.py\", line 1, in <module>\n")
    assert len(unexpected(noisy)) == 5


@pytest.mark.slow
@pytest.mark.parametrize("where", ["journal", "sqlite", "postgres"])
def test_a_search_shows_its_bar_and_notices_only(where, tmp_path, request):
    storage = []
    if where == "sqlite":
        storage = ["--storage", f"sqlite:///{tmp_path}/s.db"]
    elif where == "postgres":
        storage = ["--storage", request.getfixturevalue("postgres")]
    args = ["--trials", "8", "--seed", "3", "--top", "1", "--batch", "8", "--study", f"quiet-{where}",
            "--out", str(tmp_path / "run"), *storage]
    workers = [_run(*args) for _ in range(1 if where == "sqlite" else 2)]  # SQLite: one writer
    for p in workers:
        out, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
        assert "8 trials" in out and "wrote " in err  # the summary; the files written on stderr
        assert BAR.search(err), err  # the progress bar
        assert unexpected(err) == [], err
        assert err.count(SQLITE) == (where == "sqlite")


USER = """
import threading, warnings
import optuna
from handsearch.design.search import search

warnings.warn("mine before the search")
stop = threading.Event()


def nag():
    while not stop.wait(0.05):
        warnings.warn("mine during the search")


threading.Thread(target=nag, daemon=True).start()
search("search_spaces/quickstart.yaml", trials=8, seed=3, top=1, batch=8, out=OUT, storage=URL, report=False)
stop.set()
warnings.warn("mine after the search")
with warnings.catch_warnings():  # the user's own heartbeats, outside Study.optimize: optuna says so to them
    warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
    storage = optuna.storages.RDBStorage(URL, heartbeat_interval=60)
optuna.load_study(study_name="quickstart", storage=storage).ask()
"""


@pytest.mark.slow
def test_a_users_own_warnings_still_show(tmp_path):
    code = f"OUT = {str(tmp_path / 'run')!r}\nURL = {f'sqlite:///{tmp_path}/s.db'!r}\n" + textwrap.dedent(USER)
    p = _run(code=code)
    _, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    assert "UserWarning: mine before the search" in err and "UserWarning: mine after the search" in err
    assert "UserWarning: mine during the search" in err
    assert "UserWarning: Heartbeat of storage is supposed to be used with Study.optimize" in err
    assert "ExperimentalWarning" not in err
