"""SearchLoop: waypoint advance, skipping a blocked waypoint, the end of the loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarmsearch.agent.counters import AgentCounters
from swarmsearch.agent.search import SearchParams
from swarmsearch.agent.search_loop import SearchLoop

PATH = np.array([[0.0, 0.0], [20.0, 0.0], [20.0, 20.0]])


def loop(**kw) -> tuple[SearchLoop, AgentCounters]:
    c = AgentCounters()
    return SearchLoop(PATH, 0.0, SearchParams(**kw), c), c


def test_full_speed_toward_a_middle_waypoint_and_advance_within_the_radius():
    lp, _ = loop()
    v = lp.velocity(0.5, np.array([-10.0, 0.0]), 3.0, braking_accel_mps2=1.2)
    np.testing.assert_allclose(v, [3.0, 0.0])
    assert lp.waypoint == 0
    v = lp.velocity(2.0, np.array([1.0, -3.0]), 3.0, braking_accel_mps2=1.2)  # within 4 m
    assert lp.waypoint == 1 and lp.since == 2.0
    np.testing.assert_allclose(v, 3.0 * np.array([19.0, 3.0]) / np.hypot(19.0, 3.0))
    assert not lp.done(np.array([20.0, 0.0]), 2.0)  # a middle waypoint does not end the loop


def test_the_last_waypoint_is_braked_into_and_ends_the_loop():
    lp, _ = loop()
    lp.velocity(1.0, np.array([0.5, 0.0]), 3.0, braking_accel_mps2=1.2)
    lp.velocity(2.0, np.array([20.0, 1.0]), 3.0, braking_accel_mps2=1.2)
    assert lp.waypoint == 2
    near = np.array([20.0, 19.0])
    slow = lp.velocity(3.0, near, 3.0, braking_accel_mps2=1.2)
    assert 0.0 <= slow[1] < 3.0 and abs(slow[0]) < 1e-12  # braking: slower than cruise
    assert lp.done(near, 3.0) and not lp.done(np.array([20.0, 10.0]), 3.0)


def test_a_loop_is_not_over_at_the_instant_it_began():
    # A cover path of one point the aircraft is already at: done only at a later
    # plan update, so the aircraft is seen in SEARCH (the fugitive's surrender test).
    c = AgentCounters()
    here = np.array([5.0, 5.0])
    lp = SearchLoop(here[None, :].copy(), 10.0, SearchParams(loop="cover"), c)
    lp.velocity(10.0, here, 3.0, braking_accel_mps2=1.2)
    assert not lp.done(here, 10.0)
    assert lp.done(here, 11.0) and c.waypoints_skipped == 0


def test_a_waypoint_not_reached_in_time_is_skipped_and_counted():
    lp, c = loop(waypoint_timeout_s=10.0)
    far = np.array([-100.0, 0.0])
    lp.velocity(10.0, far, 3.0, braking_accel_mps2=1.2)
    assert lp.waypoint == 0 and c.waypoints_skipped == 0  # not yet over the timeout
    lp.velocity(10.5, far, 3.0, braking_accel_mps2=1.2)
    assert lp.waypoint == 1 and lp.since == 10.5 and c.waypoints_skipped == 1
    lp.velocity(21.0, far, 3.0, braking_accel_mps2=1.2)
    # Skipping the last one ends the loop: zero velocity, done from anywhere.
    v = lp.velocity(32.0, far, 3.0, braking_accel_mps2=1.2)
    assert c.waypoints_skipped == 3 and lp.waypoint == len(PATH)
    np.testing.assert_array_equal(v, [0.0, 0.0])
    assert lp.done(far, 32.0)
    np.testing.assert_array_equal(lp.velocity(40.0, far, 3.0, braking_accel_mps2=1.2), [0, 0])
    assert c.waypoints_skipped == 3


def test_a_cover_waypoint_is_allowed_its_flight_before_it_is_skipped():
    lp, c = loop(waypoint_timeout_s=10.0, loop="cover")
    far = np.array([-100.0, 0.0])  # 100 m from waypoint 0: 33.3 s at 3 m/s, +10 s
    lp.velocity(0.0, far, 3.0, braking_accel_mps2=1.2)
    assert lp.allowed_s == pytest.approx(10.0 + 100.0 / 3.0)
    lp.velocity(43.0, far, 3.0, braking_accel_mps2=1.2)
    assert lp.waypoint == 0 and c.waypoints_skipped == 0  # not yet over its allowance
    lp.velocity(43.5, far, 3.0, braking_accel_mps2=1.2)
    assert lp.waypoint == 1 and lp.since == 43.5 and c.waypoints_skipped == 1
    # The next one's allowance is measured from where the skip found the aircraft.
    assert lp.allowed_s == pytest.approx(10.0 + 120.0 / 3.0)
    lp.velocity(94.0, far, 3.0, braking_accel_mps2=1.2)
    assert c.waypoints_skipped == 2 and lp.waypoint == 2
    t = 94.0 + 10.0 + np.hypot(120.0, 20.0) / 3.0 + 0.1
    lp.velocity(t, far, 3.0, braking_accel_mps2=1.2)
    # Each skipped cover waypoint is flown once more after the rest, in the same order.
    assert c.waypoints_skipped == 3 and lp.waypoint == len(PATH) and not lp.done(far, t)
    np.testing.assert_array_equal(lp.path, np.vstack([PATH, PATH]))
    while lp.waypoint < len(lp.path):  # the second tries are skipped too: then it ends
        t += 1.0
        v = lp.velocity(t, far, 3.0, braking_accel_mps2=1.2)
    assert c.waypoints_skipped == 6 and len(lp.path) == 2 * len(PATH)
    np.testing.assert_array_equal(v, [0.0, 0.0])
    assert lp.done(far, t)
    np.testing.assert_array_equal(lp.velocity(t + 400.0, far, 3.0, braking_accel_mps2=1.2), [0, 0])
    assert c.waypoints_skipped == 6


def test_a_skipped_cover_waypoint_is_reached_on_its_second_try():
    # A two-point cover whose first point is blocked (a teammate searching next door)
    # until after the second is reached: it is flown to then, and only then is it over.
    path = np.array([[0.0, 0.0], [-40.0, -40.0]])
    c = AgentCounters()
    lp = SearchLoop(path, 0.0, SearchParams(waypoint_timeout_s=10.0, loop="cover"), c)
    p, t, visits = np.array([-40.0, -60.0]), 0.0, []
    while not lp.done(p, t) and t < 300.0:
        v = lp.velocity(t, p, 4.0, braking_accel_mps2=1.2)
        # No nearer than 20 m to the first point until 50 s.
        blocked = t < 50.0 and math.dist(p + v, path[0]) < 20.0
        p = p + (0.0 if blocked else 1.0) * v
        visits += [k for k, q in enumerate(path) if math.dist(p, q) <= 4.0]
        t += 1.0
    assert c.waypoints_skipped == 1 and len(lp.path) == 3
    assert lp.done(p, t) and math.dist(p, path[0]) <= 4.0 and set(visits) == {0, 1}
    assert visits.index(1) < visits.index(0)  # the second point first, then the retry
    # The paper's loop skips it for good (its corners overlap in what they reach).
    rect = SearchLoop(path, 0.0, SearchParams(waypoint_timeout_s=10.0), AgentCounters())
    for k in range(12):
        rect.velocity(float(k), np.array([0.0, -50.0]), 4.0, braking_accel_mps2=1.2)
    assert rect.waypoint == 1 and len(rect.path) == 2


@pytest.mark.parametrize("shape", ["rectangle", "cover"])
def test_a_far_first_cover_waypoint_is_not_skipped_on_the_way_to_it(shape):
    # The loop's start 100 m off at 4 m/s takes 25 s: with the 30 s timeout alone, any
    # detour of 5 s on the way (the separation rule) skips it before it is reached,
    # which the paper's loop does (and its later corners make up for), a cover not.
    lp, c = loop(loop=shape)
    p = np.array([-100.0, 0.0])
    t = 0.0
    while not lp.done(p, t) and t < 60.0:
        v = lp.velocity(t, p, 4.0, braking_accel_mps2=1.2)
        p = p + 0.5 * v * (0.0 if 10.0 <= t < 20.0 else 1.0) * 2  # held 10 s on the way
        t += 1.0
    assert (c.waypoints_skipped == 0) == (shape == "cover") and lp.waypoint >= 1


@pytest.mark.parametrize("speed", [1.0, 5.0])
def test_speed_is_the_commanded_one_between_waypoints(speed):
    lp, _ = loop()
    v = lp.velocity(0.0, np.array([5.0, -5.0]), speed, braking_accel_mps2=1.2)
    assert np.hypot(*v) == pytest.approx(speed)


LONG = np.array([[0.0, 0.0], [50.0, 0.0], [100.0, 0.0], [100.0, 50.0], [100.0, 100.0]])


def test_straights_are_flown_up_to_the_straight_speed_and_braked_for_the_corner():
    lp = SearchLoop(LONG, 0.0, SearchParams(straights="mapping"), AgentCounters())
    kw = dict(braking_accel_mps2=1.2, straight_mps=6.0, response_time_s=1.0)
    # The approach to the first waypoint keeps the loop speed (no profile).
    np.testing.assert_allclose(lp.velocity(0.0, np.array([-20.0, 0.0]), 4.0, **kw), [4, 0])
    lp.velocity(1.0, np.array([-1.0, 0.0]), 4.0, **kw)  # reached: now to (50, 0)
    assert lp.waypoint == 1
    # Out of the first waypoint it speeds up from that waypoint's speed at the
    # braking rate, not at once (the turn onto the path).
    start = np.linalg.norm(lp.velocity(1.0, np.array([1.0, 0.0]), 4.0, **kw))
    later = np.linalg.norm(lp.velocity(30.0, np.array([20.0, 0.0]), 4.0, **kw))
    assert start == pytest.approx(4.0) and later == pytest.approx(6.0)
    lp.velocity(31.0, np.array([47.0, 0.0]), 4.0, **kw)  # through the straight point
    assert lp.waypoint == 2
    # Near the corner: braked (6 m of lead, 4 m of radius) to the loop speed.
    near = np.linalg.norm(lp.velocity(60.0, np.array([90.0, 0.0]), 4.0, **kw))
    mid = np.linalg.norm(lp.velocity(60.0, np.array([85.0, 0.0]), 4.0, **kw))
    assert near == pytest.approx(4.0)
    assert mid == pytest.approx(math.sqrt(16.0 + 2 * 1.2 * 5.0))  # 15 m off, less 10 m


def test_without_straights_the_loop_speed_all_round():
    lp = SearchLoop(LONG, 0.0, SearchParams(), AgentCounters())
    lp.velocity(1.0, np.array([-1.0, 0.0]), 4.0, braking_accel_mps2=1.2)
    v = lp.velocity(30.0, np.array([20.0, 0.0]), 4.0, braking_accel_mps2=1.2)
    np.testing.assert_allclose(v, [4.0, 0.0])  # the default: the paper's one speed
    with pytest.raises(ValueError, match="straights"):
        SearchParams(straights="fast")
