"""No orphans: the worker processes of ``enumerate`` and ``search`` (one :class:`~handsearch.design.workers.Pool`)
exit by themselves when their parent dies, SIGKILL included; a worker that dies is replaced."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from handsearch.design import workers
from handsearch.design.space import load_space
from handsearch.errors import HandsearchError
from tests.paths import ROOT

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")

ENV = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg", OPENBLAS_NUM_THREADS="1")
ENUMERATE = [sys.executable, "-m", "handsearch", "enumerate", "search_spaces/two_finger.yaml", "--jobs", "2",
             "--limit", "2000", "--chunk-size", "250", "--top", "3", "--no-progress"]


def _stat(pid: int) -> list[str] | None:
    """Fields of ``/proc/PID/stat`` after the command name (state, ppid, ...); ``None`` when gone."""
    try:
        s = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return s[s.rindex(")") + 2 :].split()


def _children(pid: int) -> list[int]:
    """Processes whose parent is ``pid`` (a scan of ``/proc/*/stat``)."""
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit() and (f := _stat(int(d))) is not None and int(f[1]) == pid:
            out.append(int(d))
    return sorted(out)


def _alive(pid: int) -> bool:
    f = _stat(pid)
    return f is not None and f[0] != "Z"  # a zombie is dead (its reaper may be slow in a container)


def _wait_for(cond, timeout: float, what: str):
    t0 = time.time()
    while time.time() - t0 < timeout:
        got = cond()
        if got:
            return got
        time.sleep(0.02)
    raise AssertionError(f"timed out waiting for {what}")


def _kill_and_count_survivors(p: subprocess.Popen, pids: list[int], wait: float = 10.0) -> list[int]:
    """SIGKILL ``p``; the ``pids`` (its workers, recorded before) still alive ``wait`` s later."""
    os.kill(p.pid, signal.SIGKILL)
    p.wait(timeout=30)
    t0 = time.time()
    while time.time() - t0 < wait and any(_alive(q) for q in pids):
        time.sleep(0.05)
    left = [q for q in pids if _alive(q)]
    for q in left:  # do not leave them to the next test
        os.kill(q, signal.SIGKILL)
    return left


_POOL_SCRIPT = textwrap.dedent("""
    import sys, threading, time
    from handsearch.design.space import load_space
    from handsearch.design.workers import Pool

    def run():
        pool = Pool(2, load_space("search_spaces/quickstart.yaml"))
        list(pool.map(time.sleep, [0.01, 0.01]))  # both workers up
        print("ready", flush=True)
        list(pool.map(time.sleep, [600, 600]))

    if sys.argv[1] == "thread":  # started off the main thread: no parent-death signal, the watch alone
        t = threading.Thread(target=run)
        t.start()
        t.join()
    else:
        run()
""")


@pytest.mark.parametrize("where", ["main", "thread"])
def test_pool_workers_die_with_their_parent(where):
    p = subprocess.Popen([sys.executable, "-c", _POOL_SCRIPT, where], cwd=ROOT, env=ENV, stdout=subprocess.PIPE,
                         stderr=subprocess.DEVNULL, text=True)
    try:
        assert p.stdout.readline().strip() == "ready"
        kids = _children(p.pid)
        assert len(kids) == 2
        t0 = time.time()
        assert _kill_and_count_survivors(p, kids) == []
        # the signal is at once; the watch polls every WATCH_S (margins for a loaded machine)
        assert time.time() - t0 < (3.0 if where == "main" else workers.WATCH_S + 4.0)
    finally:
        p.kill()


def _suicide(marker: str) -> int:
    """Kill this worker the first time (``marker`` does not exist yet), else return its pid."""
    m = Path(marker)
    if not m.exists():
        m.write_text("x")
        os.kill(os.getpid(), signal.SIGKILL)
    return os.getpid()


def test_a_worker_that_dies_is_replaced(tmp_path, caplog):
    with workers.Pool(2, load_space("search_spaces/quickstart.yaml")) as pool:
        got = list(pool.map(_suicide, [str(tmp_path / "m")] * 4))
        assert len(got) == 4 and pool.restarts == 1
    assert "a worker process died" in caplog.text


def _always_die(_) -> None:
    os.kill(os.getpid(), signal.SIGKILL)


def test_workers_dying_again_and_again_stop_the_run(monkeypatch):
    monkeypatch.setattr(workers, "RESTARTS", 1)
    with workers.Pool(2, load_space("search_spaces/quickstart.yaml")) as pool, \
            pytest.raises(HandsearchError, match="a worker process died 2 times"):
        list(pool.map(_always_die, [0, 1]))


@pytest.mark.slow
def test_enumerate_killed_leaves_no_worker_and_resumes_to_the_same_table(tmp_path):
    clean, killed = tmp_path / "clean", tmp_path / "killed"
    subprocess.run([*ENUMERATE, "--out", str(clean)], cwd=ROOT, env=ENV, check=True, capture_output=True)
    p = subprocess.Popen([*ENUMERATE, "--out", str(killed)], cwd=ROOT, env=ENV, stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)
    try:  # killed mid-screen: its workers are up and the first chunks are written
        _wait_for(lambda: list((killed / "checkpoint").glob("chunk-*.parquet")), 60, "a checkpoint chunk")
        kids = _wait_for(lambda: (k := _children(p.pid)) and len(k) >= 2 and k, 60, "two workers")
        assert p.poll() is None, "the run ended before it could be killed"
        assert _kill_and_count_survivors(p, kids) == []
    finally:
        p.kill()
    assert not (killed / "ranked.csv").exists()
    subprocess.run([*ENUMERATE, "--out", str(killed)], cwd=ROOT, env=ENV, check=True, capture_output=True)
    assert (killed / "ranked.csv").read_bytes() == (clean / "ranked.csv").read_bytes()


@pytest.mark.slow
def test_search_killed_leaves_no_worker(tmp_path):
    p = subprocess.Popen([sys.executable, "-m", "handsearch", "search", "search_spaces/two_finger.yaml", "--jobs", "2",
                          "--trials", "2000", "--out", str(tmp_path / "s"), "--no-progress"], cwd=ROOT, env=ENV,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        kids = _wait_for(lambda: (k := _children(p.pid)) and len(k) >= 2 and k, 120, "two workers")
        time.sleep(1.0)  # trials in flight
        assert p.poll() is None, "the search ended before it could be killed"
        assert _kill_and_count_survivors(p, kids) == []
    finally:
        p.kill()


def test_an_error_stops_the_workers_at_once():
    class Stop(Exception):
        pass

    t0 = time.time()
    with pytest.raises(Stop), workers.Pool(2, load_space("search_spaces/quickstart.yaml")) as pool:
        pool.queue(time.sleep, [600, 600])  # running layouts
        _wait_for(lambda: len(_children(os.getpid())) >= 2, 30, "two workers")
        kids = _children(os.getpid())
        raise Stop
    assert time.time() - t0 < 30 and not any(_alive(q) for q in kids)
