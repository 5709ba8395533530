"""Screw maths: known values and laws."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from handsearch.core import screws

vec6 = st.lists(st.floats(-2, 2), min_size=6, max_size=6).map(np.array)


def test_rotation_about_offset_axis_moves_origin():
    g = screws.exp6(screws.rotation_twist([0, 0, 1], [1, 0, 0]) * np.pi / 2)
    assert np.allclose(screws.act(g, [0, 0, 0]), [1, -1, 0])


def test_screw_pitch_advances_along_axis():
    g = screws.exp6(screws.screw_twist([0, 0, 1], [0, 0, 0], 2.0) * np.pi)
    assert np.allclose(g[:3, 3], [0, 0, 2 * np.pi])


@settings(max_examples=200, deadline=None)
@given(vec6)
def test_log_inverts_exp(xi):
    if np.linalg.norm(xi[:3]) >= np.pi - 1e-3:
        return
    assert np.allclose(screws.log6(screws.exp6(xi)), xi, atol=1e-8)


@settings(max_examples=100, deadline=None)
@given(vec6, vec6)
def test_adjoint_conjugates(a, b):
    g = screws.exp6(a)
    lhs = g @ screws.exp6(0.3 * b) @ screws.inv(g)
    rhs = screws.exp6(0.3 * screws.adjoint(g) @ b)
    assert np.allclose(lhs, rhs, atol=1e-9)


def test_point_velocity_matches_finite_difference():
    xi = screws.rotation_twist([1, 2, 3], [0.5, -1, 2])
    p = np.array([1.0, 1.0, 1.0])
    h = 1e-6
    fd = (screws.act(screws.exp6(h * xi), p) - screws.act(screws.exp6(-h * xi), p)) / (2 * h)
    assert np.allclose(fd, screws.point_velocity(xi, p), atol=1e-6)


def _exp6_plain(xi):
    """exp6 as the formula reads (identity matrices and norm per call): the reference."""
    xi = np.asarray(xi, dtype=float)
    w, v = xi[:3], xi[3:]
    th = np.linalg.norm(w)
    W = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    g = np.eye(4)
    if th < 1e-12:
        g[:3, :3] = np.eye(3) + W
        g[:3, 3] = v + 0.5 * W @ v
        return g
    a, b, c = np.sin(th) / th, (1.0 - np.cos(th)) / th**2, (th - np.sin(th)) / th**3
    g[:3, :3] = np.eye(3) + a * W + b * (W @ W)
    g[:3, 3] = (np.eye(3) + b * W + c * (W @ W)) @ v
    return g


def test_exp6_is_the_plain_formula_bit_for_bit():
    rng = np.random.default_rng(5)
    X = rng.standard_normal((2000, 6)) * rng.choice([1e-14, 1e-9, 1e-3, 1.0, 30.0], size=(2000, 1))
    X[::5, :3] = 0.0
    for x in X:
        assert screws.exp6(x).tobytes() == _exp6_plain(x).tobytes()
        w = x[:3]
        assert screws.hat3(w).tobytes() == np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]],
                                                     [-w[1], w[0], 0.0]]).tobytes()
