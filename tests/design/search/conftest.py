"""Fixtures of the search tests: a throw-away PostgreSQL server on loopback.

``postgres`` (one per test module) is the URL of a running server; ``pg_server`` (one per
test) is a :class:`PgServer` that a test may also stop, start and restart.  Both need the
server binaries (``/usr/lib/postgresql/*/bin``) and psycopg2, and are skipped without them.
"""

import glob
import os
import shutil
import socket
import subprocess
import tempfile
from pathlib import Path

import pytest


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class PgServer:
    """A PostgreSQL server in a temporary folder (initdb, pg_ctl), its database ``hs`` owned by ``hs``."""

    def __init__(self) -> None:
        bins = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"))
        if not bins:
            pytest.skip("PostgreSQL server binaries not installed (Debian package postgresql; .ci/run installs it)")
        pytest.importorskip("psycopg2", reason="psycopg2-binary not installed")
        self.bindir = Path(bins[-1]).parent
        self.root = Path(tempfile.mkdtemp(prefix="hs-pg-"))
        self._as_user: list[str] = []
        if os.geteuid() == 0:  # initdb refuses root: run the server as the postgres user
            shutil.chown(self.root, "postgres")
            # runuser lives in /usr/sbin, which a non-login PATH may lack
            runuser = shutil.which("runuser") or shutil.which("runuser", path="/usr/sbin:/sbin") or "runuser"
            self._as_user = [runuser, "-u", "postgres", "--"]
        self.port = _free_port()
        self.data = self.root / "data"
        self.url = f"postgresql+psycopg2://hs@127.0.0.1:{self.port}/hs"
        self._run("initdb", "-D", self.data, "-A", "trust", "-U", "hs", "--no-sync", "-E", "UTF8")
        self.start()
        self._run("createdb", "-h", "127.0.0.1", "-p", self.port, "-U", "hs", "hs")

    def _run(self, tool, *args):
        return subprocess.run([*self._as_user, str(self.bindir / tool), *map(str, args)], check=True,
                              capture_output=True)

    def start(self) -> None:
        self._run("pg_ctl", "-D", self.data, "-l", self.root / "log", "-w", "-o",
                  f"-p {self.port} -k {self.root} -c listen_addresses=127.0.0.1 -c fsync=off", "start")

    def stop(self, mode: str = "fast") -> None:
        """Stop the server (``fast``: sessions are terminated, as by an administrator)."""
        self._run("pg_ctl", "-D", self.data, "-m", mode, "-w", "stop")

    def restart(self, mode: str = "fast") -> None:
        # (-l: the server must not hold the pipe of this call's output open)
        self._run("pg_ctl", "-D", self.data, "-l", self.root / "log", "-m", mode, "-w", "-o",
                  f"-p {self.port} -k {self.root} -c listen_addresses=127.0.0.1 -c fsync=off", "restart")

    def running(self) -> bool:
        return subprocess.run([*self._as_user, str(self.bindir / "pg_ctl"), "-D", str(self.data), "status"],
                              check=False, capture_output=True).returncode == 0

    def close(self) -> None:
        if self.running():
            self.stop("immediate")
        shutil.rmtree(self.root, ignore_errors=True)


@pytest.fixture(scope="module")
def postgres():
    """The URL of a throw-away PostgreSQL server on loopback (one per test module)."""
    server = PgServer()
    try:
        yield server.url
    finally:
        server.close()


@pytest.fixture
def pg_server():
    """A throw-away PostgreSQL server the test may stop, start and restart (:class:`PgServer`)."""
    server = PgServer()
    try:
        yield server
    finally:
        server.close()
