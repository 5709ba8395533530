"""Our exact hypervolume against optuna's on random fronts, and its conventions."""

import numpy as np
import pytest
from optuna._hypervolume import compute_hypervolume  # the private original, in this test only

from handsearch.design.search.hypervolume import hypervolume
from handsearch.design.search.outputs import hypervolume_curve


def _optunas(points, ref):
    inside = points[(points < ref).all(1)]
    return float(compute_hypervolume(inside, ref)) if len(inside) else 0.0


def _cloud(rng, n, d, integer):
    """Random points, some dominated, some repeated, some beyond the reference."""
    if integer:
        p = rng.integers(0, 8, (n, d)).astype(float)
    else:
        p = rng.uniform(0, 1, (n, d))
        p[: n // 3] = 1 - p[: n // 3] / p[: n // 3].sum(1, keepdims=True)  # near a simplex front
    return np.vstack([p, p[: n // 5]])


@pytest.mark.parametrize(("d", "n"), [(2, 1), (2, 60), (3, 2), (3, 60), (4, 25), (5, 12)])
def test_equal_to_optunas_on_random_fronts(d, n):
    rng = np.random.default_rng(100 * d + n)
    for trial in range(12):
        integer = trial % 2 == 0
        p = _cloud(rng, n, d, integer)
        ref = np.full(d, 8.0 if integer else 1.05) - rng.uniform(0, 0.5, d) * (not integer)
        ours, theirs = hypervolume(p, ref), _optunas(p, ref)
        if integer:  # every product and sum exact in floating point
            assert ours == theirs
        else:
            assert ours == pytest.approx(theirs, rel=1e-12, abs=1e-15)


def test_conventions():
    ref = np.array([0.0, 7.0, 0.0])
    assert hypervolume(np.empty((0, 3)), ref) == 0.0
    assert hypervolume([[1.0, 5.0, -0.1]], ref) == 0.0  # beyond the reference: ignored
    assert hypervolume([[0.0, 5.0, -0.1]], ref) == 0.0  # on it: no volume
    one = hypervolume([[-2.0, 5.0, -0.1]], ref)
    assert one == pytest.approx(0.4)
    assert hypervolume([[-2.0, 5.0, -0.1], [-1.0, 6.0, -0.05], [-2.0, 5.0, -0.1]], ref) == pytest.approx(one)
    assert hypervolume([[-2.0, 5.0, -0.1], [np.nan, 0.0, -1.0]], ref) == pytest.approx(one)
    assert hypervolume([[3.0], [1.0], [5.0]], [4.0]) == 3.0
    assert hypervolume([[0, 0]], [np.inf, 1.0]) == np.inf


@pytest.mark.parametrize(("points", "ref", "message"), [
    ([[1.0, 2.0]], [[3.0, 3.0]], "reference must be a point"),
    ([[1.0, 2.0]], [3.0, 3.0, 3.0], r"points must be an \(n, 3\) array, got shape \(1, 2\)"),
    ([1.0, 2.0], [3.0, 3.0], r"got shape \(2,\)"),
])
def test_bad_shapes_are_refused(points, ref, message):
    with pytest.raises(ValueError, match=message):
        hypervolume(points, ref)


def test_the_curve_grows_and_ends_at_the_fronts_hypervolume():
    rng = np.random.default_rng(7)
    v = rng.uniform(0, 1, (40, 3))
    grid, hv = hypervolume_curve(v, [True, False, True])
    assert grid[-1] == 40 and (np.diff(hv) >= 0).all()
    m = -v * np.array([1.0, -1.0, 1.0])
    assert hv[-1] == pytest.approx(_optunas(m, m.max(0) + 1.0))
    _, one = hypervolume_curve(v[:, :1], [False])
    assert one[-1] == pytest.approx(v[:, 0].max() + 1.0 - v[:, 0].min())
