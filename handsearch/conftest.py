"""pytest configuration of the doctests: they run from the repository root.

The examples open the bundled files by their paths in the repository
(``search_spaces/hands/2F-2RR.yaml``), so every doctest runs with the repository root as
its working directory, whatever directory pytest was started from.
"""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def _doctests_run_from_the_repository_root(request, monkeypatch):
    if type(request.node).__name__ == "DoctestItem":
        monkeypatch.chdir(ROOT)
