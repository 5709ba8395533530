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
