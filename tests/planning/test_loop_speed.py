"""The search path's speed profile: corners at the loop speed, straights faster."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from swarmsearch.planning.loop_speed import speed_toward, waypoint_speeds

A = 1.2  # braking deceleration, m/s^2


def square(side: float, spacing: float) -> np.ndarray:
    """A closed counterclockwise square, edges cut every ``spacing`` m."""
    corners = np.array([[0, 0], [side, 0], [side, side], [0, side], [0, 0]], dtype=float)
    out = [corners[0]]
    for a, b in itertools.pairwise(corners):
        n = math.ceil(side / spacing)
        out += [a + (b - a) * k / n for k in range(1, n + 1)]
    return np.array(out)


def test_corners_at_the_loop_speed_straights_at_the_straight_speed():
    path = square(100.0, 10.0)  # waypoints every 10 m, corners at 10, 20, 30
    v = waypoint_speeds(path, loop_mps=4.0, straight_mps=6.0, braking_accel_mps2=A)
    assert v[10] == v[20] == v[30] == 4.0
    assert v[5] == v[15] == v[25] == 6.0  # mid-edge
    assert v[-1] == 4.0  # the end is braked into by the approach rule


def test_every_later_waypoint_can_be_met_at_the_braking_deceleration():
    path = square(30.0, 10.0)
    v = waypoint_speeds(path, loop_mps=4.0, straight_mps=9.0, braking_accel_mps2=A)
    legs = np.hypot(*np.diff(path, axis=0).T)
    assert np.all(v[:-1] ** 2 <= v[1:] ** 2 + 2 * A * legs + 1e-9)
    assert v.min() >= 4.0 and v.max() <= 9.0
    assert v[2] < 9.0  # the waypoint 10 m before a corner is already slowed for it


def test_a_gentle_turn_is_faster_than_a_corner_and_a_reversal_never_slower_than_the_loop():
    gentle = np.array([[0, 0], [50, 0], [100, 20], [150, 20]], dtype=float)  # ~22 deg
    v = waypoint_speeds(gentle, loop_mps=4.0, straight_mps=9.0, braking_accel_mps2=A)
    assert v[1] > 4.0 * math.sqrt(2) and v[2] > 4.0 * math.sqrt(2)
    back = np.array([[0, 0], [50, 0], [0, 0.0]], dtype=float)  # 180 deg
    assert waypoint_speeds(back, loop_mps=4.0, straight_mps=9.0, braking_accel_mps2=A)[1] == 4.0


def test_zero_length_legs_take_the_direction_of_their_neighbours():
    # A loop that closes on its start, then inner passes from the same point.
    path = np.array([[0, 0], [50, 0], [50, 0], [100, 0], [100, 0], [100, 40]], dtype=float)
    v = waypoint_speeds(path, loop_mps=4.0, straight_mps=6.0, braking_accel_mps2=A)
    assert v[1] == v[2] == 6.0  # straight on through the duplicate
    assert v[3] == 4.0  # the corner, seen through the duplicate after it
    assert np.all(np.isfinite(v))


def test_no_faster_than_the_loop_when_the_straights_are_not():
    path = square(100.0, 10.0)
    v = waypoint_speeds(path, loop_mps=4.0, straight_mps=4.0, braking_accel_mps2=A)
    np.testing.assert_array_equal(v, 4.0)


@pytest.mark.parametrize(
    "kw", [dict(loop_mps=0.0), dict(loop_mps=7.0), dict(braking_accel_mps2=0.0)]
)
def test_impossible_speeds_are_refused(kw):
    args = dict(loop_mps=4.0, straight_mps=6.0, braking_accel_mps2=A) | kw
    with pytest.raises(ValueError, match="waypoint_speeds"):
        waypoint_speeds(square(10.0, 10.0), **args)


def test_speed_toward_brakes_so_as_to_arrive_at_the_waypoint_speed():
    kw = dict(radius_m=4.0, straight_mps=6.0, braking_accel_mps2=A)
    assert speed_toward(4.0, 4.0, **kw) == 4.0  # reached: the waypoint's speed
    assert speed_toward(4.0, 100.0, **kw) == 6.0  # far: the straight speed
    mid = speed_toward(4.0, 10.0, **kw)
    assert mid == pytest.approx(math.sqrt(16 + 2 * A * 6.0))
    # The lead brakes sooner by the distance flown in the response time.
    assert speed_toward(4.0, 10.0, lead_m=6.0, **kw) == 4.0
    assert speed_toward(4.0, 16.0, lead_m=6.0, **kw) == pytest.approx(mid)
