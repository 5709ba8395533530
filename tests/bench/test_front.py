"""The front bench's dominance shares (its hypervolume: tests/design/search/test_hypervolume.py),
and its refusal of a space without objectives."""

import numpy as np
import pytest

from handsearch.bench.front import bench_front, dominated_share
from handsearch.errors import HandsearchError


def test_dominated_share_edges():
    a = np.array([[-2.0, 5.0, -0.1]])
    assert dominated_share(a, np.empty((0, 3))) == 1.0
    assert dominated_share(np.empty((0, 3)), a) == 0.0
    assert dominated_share(a, a) == 1.0  # equal counts as dominated


def test_bench_front_needs_objectives():
    with pytest.raises(HandsearchError, match="objectives"):
        bench_front("search_spaces/quickstart.yaml", samples=1)
