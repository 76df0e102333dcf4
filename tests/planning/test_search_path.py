"""Perimeter loops round a detected rectangle."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from swarmsearch.planning.search_path import perimeter_waypoints, rectangle_corners


def _distance_to_path(p, path):
    a, b = path[:-1], path[1:]
    ab = b - a
    t = np.clip(
        np.einsum("ij,ij->i", np.asarray(p) - a, ab)
        / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12),
        0.0,
        1.0,
    )
    return float(np.min(np.hypot(*(a + t[:, None] * ab - p).T)))


def _inside_rect(p, c, length, width, heading):
    u = np.array([math.cos(heading), math.sin(heading)])
    v = np.array([-u[1], u[0]])
    d = np.asarray(p) - c
    return abs(d @ u) <= length / 2 and abs(d @ v) <= width / 2


@given(
    cx=st.floats(-100, 100),
    cy=st.floats(-100, 100),
    length=st.floats(3, 40),
    width=st.floats(3, 20),
    heading=st.floats(0, math.pi),
    standoff=st.floats(0, 10),
    sx=st.floats(-200, 200),
    sy=st.floats(-200, 200),
)
def test_loop_is_closed_outside_the_building_and_keeps_the_standoff(
    cx, cy, length, width, heading, standoff, sx, sy
):
    c = np.array([cx, cy])
    w = perimeter_waypoints(
        c, length, width, heading, start_xy=[sx, sy], standoff_m=standoff, spacing_m=7.0
    )
    np.testing.assert_allclose(w[0], w[-1])
    assert np.all(np.hypot(*np.diff(w, axis=0).T) <= 7.0 + 1e-9)
    # every waypoint lies on the grown rectangle's boundary: outside the building by the stand-off
    for p in w:
        assert not _inside_rect(
            p, c, length + 2 * standoff - 1e-6, width + 2 * standoff - 1e-6, heading
        )
        assert _inside_rect(
            p, c, length + 2 * standoff + 1e-6, width + 2 * standoff + 1e-6, heading
        )


def test_starts_at_the_nearest_corner_and_goes_counterclockwise():
    w = perimeter_waypoints([0, 0], 20, 10, 0.0, start_xy=[-50, -50], standoff_m=5, spacing_m=100)
    assert w[0].tolist() == [-15.0, -10.0]
    assert w[1].tolist() == [15.0, -10.0]  # east along the south side: counterclockwise


def test_every_point_of_a_narrow_building_is_within_the_radius_of_the_loop():
    length, width, standoff, radius = 30.0, 18.0, 5.0, 15.0
    w = perimeter_waypoints(
        [0, 0],
        length,
        width,
        0.3,
        start_xy=[0, -100],
        standoff_m=standoff,
        spacing_m=2.0,
        coverage_radius_m=radius,
    )
    corners = rectangle_corners([0, 0], length, width, 0.3)
    pts = np.array(
        [corners.mean(0)] + [0.5 * (corners[i] + corners[(i + 1) % 4]) for i in range(4)]
    )
    d = np.min(np.hypot(*(pts[:, None, :] - w[None, :, :]).transpose(2, 0, 1)), axis=1)
    assert d.max() <= radius


def test_a_wide_building_gets_inner_passes():
    w_plain = perimeter_waypoints([0, 0], 40, 40, 0.0, start_xy=[0, -100], standoff_m=5)
    w = perimeter_waypoints(
        [0, 0], 40, 40, 0.0, start_xy=[0, -100], standoff_m=5, coverage_radius_m=15.0
    )
    assert len(w) > len(w_plain)
    # every point of the 40 m square is now within 15 m of the path (not so before)
    grid = [np.array([x, y]) for x in np.linspace(-20, 20, 9) for y in np.linspace(-20, 20, 9)]
    assert max(_distance_to_path(p, w) for p in grid) <= 15.0
    assert max(_distance_to_path(p, w_plain) for p in grid) > 15.0


def test_bad_sizes_are_refused():
    with pytest.raises(ValueError, match="positive length"):
        perimeter_waypoints([0, 0], 0.0, 5.0, 0.0, start_xy=[0, 0])
