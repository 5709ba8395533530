import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HANDS = ROOT / "search_spaces" / "hands"


@pytest.fixture(autouse=True)
def _at_root(monkeypatch):
    """Tests (and doctests) use paths relative to the repository root."""
    monkeypatch.chdir(ROOT)


def pytest_configure(config):
    os.environ.setdefault("MPLBACKEND", "Agg")
