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
from handsearch.design import cluster as _cluster
from handsearch.design import exhaustive as ec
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


#: a LocalCluster of 2 worker processes (one thread each) over TCP on loopback, in a process of
#: its own: its processes (and multiprocessing's resource tracker) are not this one's children,
#: which the tests of tests/design/test_orphans.py count
_SERVE = """
import sys, distributed
with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", protocol="tcp",
                              dashboard_address=None, silence_logs=50) as c:
    print(c.scheduler_address, flush=True)
    sys.stdin.read()  # until the test closes it
"""


class _Cluster:
    def __init__(self, address: str) -> None:
        self.scheduler_address = address


@pytest.fixture(scope="module")
def cluster():
    """A LocalCluster of 2 worker processes over TCP on loopback (its ``scheduler_address``)."""
    p = subprocess.Popen([sys.executable, "-c", _SERVE], cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)},
                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        address = p.stdout.readline().strip()
        assert address.startswith("tcp://127.0.0.1:"), address
        with distributed.Client(address, set_as_default=False) as c:
            c.wait_for_workers(2, timeout=60)
        yield _Cluster(address)
    finally:
        p.stdin.close()
        try:
            p.wait(timeout=30)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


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


# ---------------------------------------------------------------- bounded mode, the plan
def _head(out: Path, n: int) -> list[str]:
    return (out / "ranked.csv").read_text().splitlines()[: n + 1]


def test_bounded_mode_gives_the_top_and_histogram_of_keep_all(ref, tmp_path):
    # a depth this small makes the refinement need rows it did not keep: the chunks are screened again
    run = ec.enumerate_space(SPACE, tmp_path, jobs=1, keep="top", depth=16, **RUN)
    assert run.counts["depth"] > 16
    assert _head(tmp_path, RUN["top"]) == _head(ref, RUN["top"])
    assert (tmp_path / "histogram.csv").read_bytes() == (ref / "histogram.csv").read_bytes()
    n = len(pd.read_csv(ref / "ranked.csv"))
    assert run.counts["screened"] == n and run.counts["kept"] < n
    hist = pd.read_csv(tmp_path / "histogram.csv")
    assert hist["count"].sum() == n and run.counts["best_screen_score_rows"] == hist["count"].iloc[0]


def test_bounded_mode_on_a_cluster_resumes_after_a_kill(ref, cluster, tmp_path, monkeypatch):
    from handsearch.design.exhaustive import _bounded

    monkeypatch.setattr(_bounded, "FOLD", 2)  # fold the checkpoint every 2 chunks
    addr = cluster.scheduler_address
    real = _bounded.Bounded.add
    calls = {"n": 0}

    class Killed(BaseException):
        pass

    def dying(self, *a, **k):
        calls["n"] += 1
        if calls["n"] == 4:
            raise Killed
        return real(self, *a, **k)

    monkeypatch.setattr(_bounded.Bounded, "add", dying)
    with pytest.raises(Killed):
        ec.enumerate_space(SPACE, tmp_path, cluster=addr, keep="top", depth=256, **RUN)
    assert (tmp_path / "checkpoint" / "state.json").exists()
    monkeypatch.setattr(_bounded.Bounded, "add", real)
    run = ec.enumerate_space(SPACE, tmp_path, cluster=addr, keep="top", depth=256, **RUN)
    assert 0 < run.counts["screened_now"] < run.counts["screened"]
    assert _head(tmp_path, RUN["top"]) == _head(ref, RUN["top"])
    assert (tmp_path / "histogram.csv").read_bytes() == (ref / "histogram.csv").read_bytes()
    assert not list((tmp_path / "checkpoint").glob("chunk-*.parquet"))  # all folded into the state


def test_the_plan_counts_the_unique_layouts_of_the_run(ref, tmp_path, monkeypatch, capsys):
    from handsearch.design.exhaustive import _plan

    n = len(pd.read_csv(ref / "ranked.csv"))
    path = tmp_path / "p.json"
    assert enumerate_cli.main([SPACE, "--limit", str(RUN["limit"]), "--chunk-size", str(RUN["chunk_size"]),
                               "--plan", "--plan-json", str(path)]) == 0
    import json

    p = json.loads(path.read_text())
    assert p["unique"] == n and p["unique_exact"] and p["candidates"] == 194400 and p["chunks"] == CHUNKS
    assert p["rate_per_core"] > 0
    assert p["core_hours"] == pytest.approx(RUN["limit"] / p["rate_per_core"] / 3600, rel=1e-3)
    assert "unique layouts after symmetries" in capsys.readouterr().out
    # the whole space, its unique layouts estimated from 4096 candidates drawn: the interval holds the count
    from handsearch.design import layouts

    exact = layouts.counts(layouts.catalog(load_space(SPACE))).unique
    monkeypatch.setattr(_plan, "EXACT_BELOW", 0)
    monkeypatch.setattr(_plan, "UNIQUE_SAMPLE", 4096)
    monkeypatch.setattr(_plan, "RATE_SAMPLE", 1)
    monkeypatch.setattr(_plan, "RATE_ROWS", 1)
    est = ec.plan(SPACE)
    assert not est.unique_exact and est.unique_error > 0 and abs(est.unique - exact) <= est.unique_error
    assert est.unique_error < 0.05 * exact and est.bytes_per_row > 0


# ---------------------------------------------------------------- search on the cluster
def test_search_workers_run_as_dask_tasks_on_a_shared_journal(cluster, tmp_path, capsys):
    import optuna

    from handsearch.cli import search as search_cli

    journal = tmp_path / "shared" / "study.log"
    journal.parent.mkdir()
    rc = search_cli.main(["search_spaces/quickstart.yaml", "--cluster", cluster.scheduler_address, "--storage",
                          str(journal), "--trials", "24", "--top", "2", "--batch", "4", "--out", str(tmp_path / "out"),
                          "--no-progress"])
    out = capsys.readouterr().out
    assert rc == 0 and "2 search workers" in out, out
    from handsearch.design.search._optuna.storage import open_storage

    st = open_storage(str(journal), tmp_path / "probe")
    trials = optuna.load_study(study_name="quickstart", storage=st.storage).trials
    done = [t for t in trials if t.state == optuna.trial.TrialState.COMPLETE]
    assert len(done) == 24  # the study-wide cap, whatever the number of workers
    assert len({t.system_attrs.get("hs:worker") for t in done}) == 2  # both workers took part
    assert (tmp_path / "out" / "ranked.csv").exists() and (tmp_path / "out" / "report.html").exists()


def test_search_on_a_remote_cluster_needs_a_shared_storage(cluster, tmp_path, capsys):
    from handsearch.cli import search as search_cli

    rc = search_cli.main(["search_spaces/quickstart.yaml", "--cluster", cluster.scheduler_address, "--trials", "4",
                          "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2 and "needs --storage" in err


@pytest.mark.slow
def test_search_workers_on_a_cluster_share_a_postgresql_study(cluster, tmp_path, capsys):
    import optuna

    from handsearch.cli import search as search_cli
    from tests.design.search.conftest import PgServer

    server = PgServer()  # skips without the server binaries or psycopg2
    try:
        rc = search_cli.main(["search_spaces/quickstart.yaml", "--cluster", cluster.scheduler_address, "--storage",
                              server.url, "--study", "night1", "--trials", "24", "--top", "2", "--batch", "4",
                              "--heartbeat", "1", "--out", str(tmp_path), "--no-progress"])
        out = capsys.readouterr().out
        assert rc == 0 and "2 search workers" in out, out
        trials = optuna.load_study(study_name="night1", storage=server.url).trials
        done = [t for t in trials if t.state == optuna.trial.TrialState.COMPLETE]
        assert len(done) == 24 and len({t.system_attrs.get("hs:worker") for t in done}) == 2
        assert "postgresql" in (tmp_path / "manifest.json").read_text()
    finally:
        server.close()


def test_bench_cluster_merge_keeps_the_depth(capsys):
    from handsearch.cli import bench_cluster

    assert bench_cluster.main(["--merge", "40000", "--chunk-size", "4096", "--json"]) == 0
    import json

    (r,) = json.loads(capsys.readouterr().out)
    assert r["chunks"] == 10 and r["candidates"] == 40960 and 0 < r["rows_kept"] <= 16384 and r["peak_rss_mb"] > 0


@_cluster.per_layout
def _spin(seconds: float) -> str:
    """A task of one layout that computes for ``seconds`` (Python code: the timeout can stop it)."""
    t0 = time.time()
    try:
        while time.time() - t0 < seconds:
            sum(range(1000))
        return "done"
    except Exception as exc:  # noqa: BLE001 - as full_task records a failed layout
        return f"{type(exc).__name__}: {exc}"


def test_the_per_layout_time_limit_holds_on_a_cluster(cluster):
    sp = load_space(SPACE)
    with ec.ClusterPool(cluster.scheduler_address, SPACE, sp, 1.0) as pool:
        t0 = time.time()
        got = list(pool.map(_spin, [30, 0.1]))
        assert time.time() - t0 < 20
        assert got == ["LayoutTimeout: ran past the per-layout time limit of 1 s", "done"]
        assert list(pool.map(len, [[1, 2]])) == [2]  # an unmarked task: no limit, the worker fine


@pytest.mark.slow
def test_local_n_starts_its_own_cluster(ref, tmp_path):
    # in a process of its own: the LocalCluster it starts is that process's children
    res = subprocess.run([sys.executable, "-m", "handsearch", "enumerate", *_cli(tmp_path, "--cluster", "local:2")],
                         cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)}, capture_output=True, text=True,
                         timeout=300, check=False)
    assert res.returncode == 0, res.stderr
    _same(ref, tmp_path)
