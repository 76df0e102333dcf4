import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from swarmsearch.geometry.frames import rotation_world_body, wrap_angle

angles = st.floats(-math.pi, math.pi, allow_nan=False)


@given(r=angles, p=angles, y=angles)
def test_rotation_is_orthonormal(r, p, y):
    R = rotation_world_body(r, p, y)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert math.isclose(np.linalg.det(R), 1.0, abs_tol=1e-12)


def test_conventions():
    # yaw counterclockwise from east: 90 deg points the nose north
    np.testing.assert_allclose(
        rotation_world_body(0, 0, math.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-12
    )
    # positive pitch: nose down (FLU, REP 103)
    assert (rotation_world_body(0, 0.2, 0) @ [1, 0, 0])[2] < 0
    # positive roll: right side (-y) down, so the thrust axis tilts right
    assert (rotation_world_body(0.2, 0, 0) @ [0, 0, 1])[1] < 0


@given(a=st.floats(-1e3, 1e3, allow_nan=False))
def test_wrap_angle_range_and_equivalence(a):
    w = wrap_angle(a)
    assert -math.pi <= w < math.pi
    assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9)
    assert math.isclose(math.sin(w), math.sin(a), abs_tol=1e-9)


def test_wrap_angle_arrays():
    out = wrap_angle(np.array([0.0, 3 * math.pi, -3 * math.pi / 2]))
    np.testing.assert_allclose(out, [0.0, -math.pi, math.pi / 2])


def test_wrap_angle_edge_just_below_minus_pi():
    x = float(np.nextafter(-math.pi, -np.inf))  # (x + pi) is a tiny negative number
    assert -math.pi <= wrap_angle(x) < math.pi
    assert -math.pi <= float(wrap_angle(np.array([x]))[0]) < math.pi
