"""aimpoint: the paper planner's parameters, node scoring and the viewing pose."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from swarmsearch import paper
from swarmsearch.errors import ParameterError
from swarmsearch.planning import AimpointParams, score_nodes, viewing_pose

NO_TURN = AimpointParams(heading_weight_m_per_rad=0.0)


def test_defaults_follow_the_paper_where_it_has_numbers():
    p = AimpointParams()
    assert p.replan_interval_s == 1.0 / paper.PLAN_RATE_HZ
    assert p.avoid_radius_m == paper.SEPARATION_M
    assert p.set_aside_radius_m == pytest.approx(4 * paper.MAP_RESOLUTION_M)
    assert 0 < p.view_range_m < paper.SENSOR_RANGE_M
    assert p.coverage_goal == 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.give_up_s = 1.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("view_range_m", -1.0),
        ("view_range_m", math.nan),
        ("distance_weight", -0.1),
        ("heading_weight_m_per_rad", math.inf),
        ("min_node_value_m", 0),
        ("min_node_value_m", -1.5),
        ("min_node_value_m", True),
        ("give_up_s", 0.0),
        ("set_aside_s", -1.0),
        ("set_aside_radius_m", 0.0),
        ("max_attempts", 0),
        ("avoid_radius_m", -2.0),
        ("coverage_goal", 0.0),
        ("coverage_goal", 1.01),
        ("replan_interval_s", 0.0),
        ("give_up_s", "45"),
    ],
)
def test_params_reject_impossible_values_naming_the_field(field, value):
    with pytest.raises(ParameterError, match=f"^AimpointParams.{field}: expected"):
        AimpointParams(**{field: value})


# -- score_nodes ------------------------------------------------------------------


def test_score_prefers_the_nearer_of_two_equal_nodes():
    nodes = [[100.0, 0.0], [200.0, 0.0]]
    s = score_nodes(nodes, [9.0, 9.0], [0.0, 0.0], 0.0, params=NO_TURN)
    assert s[0] > s[1]
    assert s[0] - s[1] == pytest.approx(NO_TURN.distance_weight * 100.0)


def test_score_prefers_the_bigger_node_at_equal_distance():
    nodes = [[0.0, 100.0], [100.0, 0.0]]
    s = score_nodes(nodes, [6.0, 12.0], [0.0, 0.0], math.pi / 4, params=AimpointParams())
    assert s[1] > s[0] and s[1] - s[0] == pytest.approx(6.0)


def test_score_is_value_minus_weighted_travel_to_the_viewing_distance():
    p = AimpointParams(view_range_m=45.0, distance_weight=0.5, heading_weight_m_per_rad=0.0)
    s = score_nodes([[45.0, 0.0], [0.0, 0.0], [0.0, 145.0]], [10.0] * 3, [0.0, 0.0], 0.0, params=p)
    # at the viewing distance: free; straight below: back off 45 m; 145 m away: 100 m.
    np.testing.assert_allclose(s, [10.0, 10.0 - 22.5, 10.0 - 50.0])


def test_a_big_far_node_can_beat_a_small_near_one_and_the_weight_sets_the_balance():
    nodes, values = [[50.0, 0.0], [150.0, 0.0]], [3.0, 30.0]
    greedy = AimpointParams(distance_weight=1.0, heading_weight_m_per_rad=0.0)
    patient = AimpointParams(distance_weight=0.1, heading_weight_m_per_rad=0.0)
    assert np.argmax(score_nodes(nodes, values, [0, 0], 0.0, params=greedy)) == 0
    assert np.argmax(score_nodes(nodes, values, [0, 0], 0.0, params=patient)) == 1


def test_heading_term_prefers_the_node_ahead():
    p = AimpointParams(heading_weight_m_per_rad=2.0)
    s = score_nodes([[-60.0, 0.0], [60.0, 0.0]], [5.0, 5.0], [0.0, 0.0], 0.0, params=p)
    assert s[0] == pytest.approx(s[1] - 2.0 * math.pi)


def test_score_of_no_nodes_is_empty_and_mismatched_values_are_rejected():
    assert score_nodes(np.zeros((0, 2)), [], [0, 0], 0.0, params=NO_TURN).shape == (0,)
    with pytest.raises(ValueError, match="values_m"):
        score_nodes([[0.0, 0.0]], [1.0, 2.0], [0, 0], 0.0, params=NO_TURN)
    with pytest.raises(ValueError, match="position_xy"):
        score_nodes([[0.0, 0.0]], [1.0], [0, math.nan], 0.0, params=NO_TURN)


# -- viewing_pose -----------------------------------------------------------------


@pytest.mark.parametrize("bearing", [0.0, 1.0, -2.5, math.pi / 2])
def test_viewing_pose_stands_view_range_short_and_faces_the_aimpoint(bearing):
    aim = np.array([10.0, -5.0])
    pos = aim - 120.0 * np.array([math.cos(bearing), math.sin(bearing)])
    xy, yaw = viewing_pose(aim, pos, 0.3, view_range_m=45.0)
    assert np.hypot(*(xy - aim)) == pytest.approx(45.0)
    assert np.hypot(*(xy - pos)) == pytest.approx(75.0)
    assert yaw == pytest.approx(bearing)


def test_viewing_pose_over_the_aimpoint_backs_off_along_the_heading():
    xy, yaw = viewing_pose([5.0, 5.0], [5.0, 5.0], math.pi / 2, view_range_m=45.0)
    np.testing.assert_allclose(xy, [5.0, -40.0])
    assert yaw == math.pi / 2
