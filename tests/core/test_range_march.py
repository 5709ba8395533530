"""The batched range estimate (core/range_march.py) on closed forms: a planar finger's reach,
a limit that binds (named), a prismatic finger's travel, rows that cannot start; and the same
floats for a row alone as in a batch."""

import numpy as np
import pytest

from handsearch.core.range_march import follows, limb_step, march

Z = np.array([0.0, 0.0, 1.0])


def _rev(axis, p):
    axis = np.asarray(axis, float)
    return np.concatenate([axis, -np.cross(axis, p)])


def _point(c):
    """A point contact at ``c``: three rotations about the axes through it."""
    return [_rev(e, c) for e in np.eye(3)]


def _planar(c, l1=1.0):
    """Joints about z at the origin and at (l1, 0, 0), a point contact at ``c``."""
    return np.array([_rev(Z, np.zeros(3)), _rev(Z, np.array([l1, 0, 0]))] + _point(np.asarray(c, float)))


def _unlimited(tw):
    lo = np.full(tw.shape[:3], -np.inf)
    return lo, -lo


@pytest.mark.parametrize("c", [(1.5, 0.3, 0.0), (1.2, -0.4, 0.0), (0.8, 0.6, 0.0)])
def test_planar_reach_is_the_straight_finger(c):
    """Pushed along x, the contact goes until ``|c + t x| = l1 + |c − j2|``; with a mirror
    finger about x = 0 beside it, the two-finger hand's range is the smaller of the two."""
    c = np.array(c)
    tw = _planar(c)[None, None]
    lo, hi = _unlimited(tw)
    reach = np.sqrt((1 + np.linalg.norm(c - [1, 0, 0])) ** 2 - c[1] ** 2) - c[0]
    est = march(tw, lo, hi, np.array([[0, 0, 0, 1.0, 0, 0]]), cap=2.0, tol=1e-5)
    assert est.reason_plus[0] == "reach"
    assert reach - 1e-4 <= est.plus[0] <= reach + 1e-9  # located from below, to the tolerance (+ Newton's)


def test_a_binding_limit_ends_the_range_and_is_named():
    tw = _planar((1.5, 0.3, 0.0))[None, None]
    lo, hi = _unlimited(tw)
    free = march(tw, lo, hi, np.array([[0, 0, 0, 1.0, 0, 0]]), cap=1.0, tol=1e-5)
    hi[0, 0, 1] = 0.2
    est = march(tw, lo, hi, np.array([[0, 0, 0, 1.0, 0, 0]]), cap=1.0, tol=1e-5)
    assert (est.reason_minus[0], int(est.coordinate_minus[0]), est.bound_minus[0]) == ("limit", 1, "upper")
    assert -1.0 < est.minus[0] < 0 and est.minus[0] > free.minus[0]
    assert est.theta_minus[0, 1] <= 0.2 and est.theta_minus[0, 1] > 0.2 - 1e-3  # the witness sits at the limit
    assert est.plus[0] == free.plus[0]  # the other sense does not meet it


def test_a_prismatic_finger_travels_its_limits():
    """A finger of one slider along z and a point contact: lift = the slider's travel."""
    c = np.array([0.3, 0.0, 0.5])
    tw = np.array([np.array([0, 0, 0, 0, 0, 1.0])] + _point(c))[None, None]
    lo, hi = _unlimited(tw)
    lo[0, 0, 0], hi[0, 0, 0] = -0.25, 0.4
    est = march(tw, lo, hi, np.array([[0, 0, 0, 0, 0, 1.0]]), cap=1.0, tol=1e-6)
    assert est.minus[0] == pytest.approx(-0.25, abs=1e-6) and est.plus[0] == pytest.approx(0.4, abs=1e-6)
    assert (est.bound_minus[0], est.bound_plus[0]) == ("lower", "upper")
    # sideways it cannot start at all
    side = march(tw, lo, hi, np.array([[0, 0, 0, 1.0, 0, 0]]), cap=1.0, tol=1e-6)
    assert side.minus[0] == side.plus[0] == 0 and side.reason_plus[0] == "reach"
    assert not follows(tw, np.array([[0, 0, 0, 1.0, 0, 0]]))[0]


def test_cap():
    """A finger with a free rotation about the palm normal through O turns the object as far as the cap."""
    tw = np.array([_rev(Z, np.zeros(3))] + _point(np.array([0.5, 0, 0])))[None, None]
    lo, hi = _unlimited(tw)
    est = march(tw, lo, hi, np.array([[0, 0, 1.0, 0, 0, 0]]), cap=np.pi, tol=1e-4)
    assert (est.minus[0], est.plus[0]) == (-np.pi, np.pi) and est.reason_plus[0] == "cap"


def test_a_row_alone_gives_the_floats_of_the_batch():
    rng = np.random.default_rng(0)
    tws = [_planar(np.array([1.0 + 0.6 * rng.random(), 0.6 * rng.random() - 0.3, 0.0]))[None] for _ in range(6)]
    tw = np.stack(tws)
    lo, hi = _unlimited(tw)
    hi[::2, 0, 1] = 0.3
    xi = np.tile([0, 0, 0, 1.0, 0, 0], (6, 1))
    batch = march(tw, lo, hi, xi, cap=1.0, tol=1e-5)
    for i in range(6):
        one = march(tw[i : i + 1], lo[i : i + 1], hi[i : i + 1], xi[i : i + 1], cap=1.0, tol=1e-5)
        assert (one.minus[0], one.plus[0]) == (batch.minus[i], batch.plus[i])
        assert np.array_equal(one.theta_plus[0], batch.theta_plus[i])


def test_limb_step_is_the_minimal_norm_solution():
    rng = np.random.default_rng(1)
    J = rng.standard_normal((5, 9, 6))  # 9 columns: redundant, full rank 6
    r = rng.standard_normal((5, 6))
    dth = limb_step(J, r)
    for k in range(5):
        A = J[k].T
        assert np.allclose(dth[k], -np.linalg.pinv(A) @ r[k], atol=1e-9)
