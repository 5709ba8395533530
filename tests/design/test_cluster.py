"""``enumerate --cluster``: a Dask cluster of worker processes over TCP on loopback gives the
table of a local ``--jobs 1`` run, through a worker killed, the client killed, a wrong
scheduler address and a scheduler lost mid-run."""

import dataclasses
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest

distributed = pytest.importorskip("distributed")

from handsearch.cli import enumerate as enumerate_cli
from handsearch.design import exhaustive as ec
from handsearch.design.exhaustive import _cluster
from handsearch.design.space import load_space

ROOT = Path(__file__).resolve().parents[2]
SPACE = "search_spaces/two_finger.yaml"  #: relative to ROOT (a hand file's header names it as given)
RUN = {"limit": 12288, "chunk_size": 2048, "top": 2, "progress": False, "report": False}
CHUNKS = 6


def _cli(out, *extra):
    return [SPACE, "--out", str(out), "--limit", str(RUN["limit"]),
            "--chunk-size", str(RUN["chunk_size"]), "--top", str(RUN["top"]), "--no-progress", *extra]


def _same(a: Path, b: Path) -> None:
    """The two runs' ranked table, Markdown table and top hand files are the same bytes (a
    hand file names its own folder in its header: that line aside)."""
    assert (a / "ranked.csv").read_bytes() == (b / "ranked.csv").read_bytes()
    assert (a / "ranked.md").read_bytes() == (b / "ranked.md").read_bytes()
    files = sorted(p.name for p in (a / "hands").iterdir())
    assert files and files == sorted(p.name for p in (b / "hands").iterdir())
    for f in files:
        ta, tb = (x.read_text().replace(str(d), "OUT") for x, d in ((a / "hands" / f, a), (b / "hands" / f, b)))
        assert ta == tb, f


@pytest.fixture(scope="module")
def ref(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref")
    with pytest.MonkeyPatch.context() as m:
        m.chdir(ROOT)
        ec.enumerate_space(SPACE, out, jobs=1, **RUN)
    return out


@pytest.fixture(scope="module")
def cluster():
    """A LocalCluster of 2 worker processes (one thread each) over TCP on loopback."""
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  protocol="tcp", dashboard_address=None, silence_logs=50) as c:
        yield c


def _when_chunks(ck: Path, n: int, then, timeout: float = 120) -> threading.Thread:
    """Call ``then()`` from a thread once ``ck`` holds ``n`` chunk files."""
    def watch():
        t0 = time.time()
        while len(list(ck.glob("chunk-*.parquet"))) < n and time.time() - t0 < timeout:
            time.sleep(0.02)
        then()

    th = threading.Thread(target=watch, daemon=True)
    th.start()
    return th


def test_a_cluster_gives_the_table_of_jobs_1(ref, cluster, tmp_path, capsys):
    rc = enumerate_cli.main(_cli(tmp_path, "--cluster", cluster.scheduler_address))
    assert rc == 0, capsys.readouterr().err
    _same(ref, tmp_path)
    import json

    man = json.loads((tmp_path / "manifest.json").read_text())
    assert man["cluster"] == cluster.scheduler_address and man["jobs"] == 2
    assert man["counts"]["screened"] == len(pd.read_csv(ref / "ranked.csv"))


def test_a_worker_killed_mid_run_changes_nothing(ref, cluster, tmp_path):
    with distributed.Client(cluster.scheduler_address, set_as_default=False) as c:
        pids = c.run(os.getpid)
    victim = min(pids.values())
    th = _when_chunks(tmp_path / "checkpoint", 2, lambda: os.kill(victim, signal.SIGKILL))
    run = ec.enumerate_space(SPACE, tmp_path, cluster=cluster.scheduler_address, **RUN)
    th.join()
    with distributed.Client(cluster.scheduler_address, set_as_default=False) as c:
        assert victim not in c.run(os.getpid).values()  # it was killed (its nanny started another)
    _same(ref, tmp_path)
    # no row counted twice: every key once, as many rows as the local run
    assert run.table["key"].is_unique and len(run.table) == len(pd.read_csv(ref / "ranked.csv"))
    assert len(list((tmp_path / "checkpoint").glob("chunk-*.parquet"))) == CHUNKS


def test_a_client_killed_mid_run_resumes(ref, cluster, tmp_path):
    args = [sys.executable, "-m", "handsearch.cli.enumerate", *_cli(tmp_path, "--cluster", cluster.scheduler_address)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.Popen(args, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _when_chunks(tmp_path / "checkpoint", 2, lambda: os.kill(p.pid, signal.SIGKILL)).join()
    p.wait()
    assert not (tmp_path / "ranked.csv").exists()
    done = len(list((tmp_path / "checkpoint").glob("chunk-*.parquet")))
    assert 2 <= done < CHUNKS
    run = ec.enumerate_space(SPACE, tmp_path, cluster=cluster.scheduler_address, **RUN)
    assert run.counts["screened_now"] < run.counts["screened"]  # the checkpoint's chunks were not screened again
    _same(ref, tmp_path)


def test_a_wrong_scheduler_address_is_one_line_exit_2(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(_cluster, "CONNECT_S", 1)
    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    rc = enumerate_cli.main(_cli(tmp_path, "--cluster", f"tcp://127.0.0.1:{port}"))
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "cannot reach the Dask scheduler" in err, err
    assert enumerate_cli.main(_cli(tmp_path, "--cluster", "local:0")) == 2
    assert "local:N" in capsys.readouterr().err


def test_a_worker_of_another_version_is_named(cluster, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(_cluster, "package_version", lambda: "0.0.0-other")  # the client only
    rc = enumerate_cli.main(_cli(tmp_path, "--cluster", cluster.scheduler_address))
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1, err
    assert "worker" in err and "127.0.0.1" in err and "0.0.0-other" in err and "same version" in err


def test_a_worker_with_another_space_file_is_named(cluster):
    sp = load_space(SPACE)
    other = dataclasses.replace(sp, digest="0" * 64)
    with ec.ClusterPool(cluster.scheduler_address, SPACE, other, None) as pool, \
            pytest.raises(ec.ClusterMismatch, match=r"worker .*127\.0\.0\.1.* differs from the client's"):
        pool.submit(len, [1]).result()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_a_scheduler_lost_mid_run_is_one_line_exit_2_and_resumes(ref, cluster, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(_cluster, "CONNECT_S", 2)
    addr = f"tcp://127.0.0.1:{_free_port()}"
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    sched = subprocess.Popen([*dask, "--host", "127.0.0.1", "--port", addr.rsplit(":", 1)[1], "--no-dashboard"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    worker = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", addr, "--nthreads", "1",
                               "--no-dashboard"], env={**os.environ, "PYTHONPATH": str(ROOT)},
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        with distributed.Client(addr, timeout=30, set_as_default=False) as c:
            c.wait_for_workers(1, timeout=60)
        th = _when_chunks(tmp_path / "checkpoint", 2, lambda: sched.kill())
        rc = enumerate_cli.main(_cli(tmp_path, "--cluster", addr))
        th.join()
        err = capsys.readouterr().err.strip()
        assert rc == 2 and len(err.splitlines()) == 1 and "lost the Dask scheduler" in err and "resume" in err, err
        assert not (tmp_path / "ranked.csv").exists()
    finally:
        for p in (worker, sched):
            p.kill()
            p.wait()
    assert enumerate_cli.main(_cli(tmp_path, "--cluster", cluster.scheduler_address)) == 0
    _same(ref, tmp_path)
