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


# CI runs hypothesis derandomized: the same examples every run, so a red CI is reproducible
# (locally the default profile explores new examples each run and keeps failures in .hypothesis/).
from hypothesis import settings as _hyp_settings

_hyp_settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True)
if os.environ.get("CI"):
    _hyp_settings.load_profile("ci")
