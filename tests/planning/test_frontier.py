"""frontier: nearest-frontier exploration (Yamauchi 1997; ROS explore_lite)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from swarmsearch import paper
from swarmsearch.errors import ParameterError
from swarmsearch.planning.frontier import (
    FrontierParams,
    FrontierPlanner,
    frontier_cells,
    frontier_clusters,
    score_frontiers,
)

from .conftest import AREA, VIEW_M


def test_frontier_cells_are_unobserved_cells_next_to_observed_ones():
    assert not frontier_cells(np.zeros((4, 5), bool)).any()
    assert not frontier_cells(np.ones((4, 5), bool)).any()
    observed = np.zeros((5, 5), bool)
    observed[2, 2] = True
    f = frontier_cells(observed)
    assert f.sum() == 4 and not f[2, 2] and not f[1, 1]  # 4-adjacency, not diagonal
    with pytest.raises(ValueError, match="observed"):
        frontier_cells(np.zeros((3, 3), int))


def test_frontier_clusters_join_diagonal_neighbours_and_goal_on_the_frontier():
    f = np.zeros((8, 8), bool)
    f[1, 1] = f[2, 2] = f[3, 3] = True  # a diagonal: one 8-connected cluster
    f[0, 6:8] = f[1, 7] = True  # an L in the corner
    rows, cols, sizes, labels = frontier_clusters(f)
    assert sizes.tolist() == [3, 3]
    assert (rows.tolist(), cols.tolist()) == ([0, 2], [7, 2])
    assert labels.max() == 2 and np.array_equal(labels > 0, f)
    ring = np.zeros((7, 7), bool)
    ring[1, 1:6] = ring[5, 1:6] = ring[1:6, 1] = ring[1:6, 5] = True
    r, c, s, _ = frontier_clusters(ring)
    assert s.tolist() == [16] and ring[r[0], c[0]]  # centroid (3, 3) is off the ring
    empty = frontier_clusters(np.zeros((3, 3), bool))
    assert [a.size for a in empty[:3]] == [0, 0, 0]


def test_score_frontiers_trades_a_cell_of_frontier_for_a_metre_of_flight():
    s = score_frontiers(
        [[60.0, 0.0], [0.0, 60.0], [-100.0, 0.0]],
        [10, 20, 20],
        [0.0, 0.0],
        view_range_m=40.0,
        potential_scale=1.0,
        gain_scale=1.0,
    )
    np.testing.assert_allclose(s, [10 - 20, 20 - 20, 20 - 60])
    with pytest.raises(ValueError, match="sizes"):
        score_frontiers(
            [[0.0, 0.0]], [1, 2], [0, 0], view_range_m=1, potential_scale=1, gain_scale=1
        )


def two_blocks(size_a: int, size_b: int) -> tuple[np.ndarray, slice, slice, slice]:
    """Observed everywhere but two square blocks A (west) and B (east), same rows."""
    observed = np.ones(AREA.shape, bool)
    rows = slice(20, 20 + max(size_a, size_b))
    a_cols, b_cols = slice(5, 5 + size_a), slice(40 - size_b, 40)
    observed[20 : 20 + size_a, a_cols] = False
    observed[20 : 20 + size_b, b_cols] = False
    return observed, a_cols, b_cols, rows


def in_cols(xy, cols: slice) -> bool:
    c = int(AREA.world_to_cell(np.asarray(xy))[1])
    return cols.start <= c < cols.stop


def test_frontier_picks_the_nearer_of_two_equal_frontiers():
    observed, a_cols, b_cols, _ = two_blocks(6, 6)
    west, east = (-20.0, 70.0), (170.0, 70.0)
    assert in_cols(FrontierPlanner(AREA).plan(0, observed, west, 0.0).aimpoint_xy, a_cols)
    assert in_cols(FrontierPlanner(AREA).plan(0, observed, east, 0.0).aimpoint_xy, b_cols)


def test_frontier_picks_the_larger_of_two_equally_near_frontiers():
    observed, a_cols, b_cols, _ = two_blocks(5, 9)
    plan = FrontierPlanner(AREA).plan(0.0, observed, (0.0, 0.0), 0.0)
    (ga, gb), (sa, sb) = plan.nodes_xy, plan.node_values_m
    assert in_cols(ga, a_cols) and in_cols(gb, b_cols) and sb > sa
    # Stand where both goals are equally far (on their perpendicular bisector).
    mid, d = 0.5 * (ga + gb), gb - ga
    position = mid + 80.0 * np.array([-d[1], d[0]]) / np.hypot(*d)
    plan = FrontierPlanner(AREA).plan(0.0, observed, position, 0.0)
    assert plan.scores[1] - plan.scores[0] == pytest.approx((sb - sa) / AREA.resolution)
    np.testing.assert_array_equal(plan.aimpoint_xy, gb)


def test_frontier_skips_a_goal_another_aircraft_announced_and_shares_when_all_are():
    observed, a_cols, b_cols, _ = two_blocks(6, 6)
    west = (-20.0, 70.0)
    free = FrontierPlanner(AREA).plan(0.0, observed, west, 0.0)
    claimed = FrontierPlanner(AREA).plan(0.0, observed, west, 0.0, avoid_xy=[free.aimpoint_xy])
    assert claimed.reason == "mapping" and in_cols(claimed.aimpoint_xy, b_cols)
    assert claimed.scores[0] == -np.inf
    both = [free.aimpoint_xy, claimed.aimpoint_xy]
    shared = FrontierPlanner(AREA).plan(0.0, observed, west, 0.0, avoid_xy=both)
    assert shared.reason.startswith("sharing") and in_cols(shared.aimpoint_xy, a_cols)


def test_frontier_enters_the_area_where_the_aircraft_is_nearest():
    border = np.zeros(AREA.shape, bool)
    border[[0, -1], :] = border[:, [0, -1]] = True
    xy = AREA.cell_to_world(*np.nonzero(border))
    for start in [(-60.0, -60.0), (220.0, 80.0), (70.0, 240.0)]:  # all > view range away
        plan = FrontierPlanner(AREA).plan(0.0, np.zeros(AREA.shape, bool), start, 0.0)
        assert len(plan.nodes_xy) == len(xy)
        nearest = xy[np.argmin(np.hypot(*(xy - start).T))]
        np.testing.assert_array_equal(plan.aimpoint_xy, nearest)


def test_frontier_ignores_slivers_the_end_rule_ignores():
    observed = np.ones(AREA.shape, bool)
    observed[10, 5:40] = False  # a one-cell-wide sliver: depth 1
    observed[30:40, 10:20] = False  # a real region
    plan = FrontierPlanner(AREA).plan(0.0, observed, (0.0, 0.0), 0.0)
    rows = AREA.world_to_cell(plan.nodes_xy)[0]
    assert len(plan.nodes_xy) == 1 and 30 <= rows[0] < 40
    observed[30:40, 10:20] = True
    assert FrontierPlanner(AREA).plan(0.0, observed, (0.0, 0.0), 0.0).done


def test_frontier_blacklisting_is_bounded_and_keeps_the_rest_of_the_frontier_open():
    # One L-shaped unobserved region: a static map, an aircraft that stays put.
    observed = np.ones(AREA.shape, bool)
    observed[5:45, 5:12] = False
    observed[38:45, 5:40] = False
    params = FrontierParams(view_range_m=VIEW_M, give_up_s=5.0, set_aside_s=20.0, max_attempts=2)
    planner = FrontierPlanner(AREA, params)
    plans, t = [], 0.0
    while True:
        plans.append(planner.plan(t, observed, (-40.0, 80.0), 0.0))
        if plans[-1].done:
            break
        t += 1.0
        assert t < 2000, "blacklisting never ended"
    first = plans[0].aimpoint_xy
    after = next(p for p in plans if p.set_aside_xy.shape[0] == 1)
    # The frontier the first goal belonged to keeps other goals, outside the set-aside disc.
    assert after.reason == "mapping"
    assert np.hypot(*(after.aimpoint_xy - first)) > params.set_aside_radius_m
    assert plans[-1].reason.startswith("abandoned")
    assert all(p.abandoned and p.attempts == 2 for p in planner.places)
    # Waiting happens, and it is waiting for a place that is set aside.
    assert any(p.reason.startswith("waiting") for p in plans)
    anchors = np.array([p.anchor_xy for p in planner.places])
    gaps = np.hypot(*(anchors[:, None, :] - anchors[None, :, :]).transpose(2, 0, 1))
    assert np.all(gaps[np.triu_indices(len(anchors), 1)] > params.set_aside_radius_m)


def test_frontier_with_all_set_aside_takes_one_back_at_once():
    # The same static L: standing by for each set-aside (early_return off) against a
    # place back at once. Both abandon every place after max_attempts; the early one
    # waits one plan per set-aside (the unviewable check's turn) instead of 20 s.
    observed = np.ones(AREA.shape, bool)
    observed[5:45, 5:12] = False
    observed[38:45, 5:40] = False
    runs = {}
    for early in (False, True):
        params = FrontierParams(
            view_range_m=VIEW_M, give_up_s=5.0, set_aside_s=20.0, max_attempts=2,
            early_return=early,
        )  # fmt: skip
        planner = FrontierPlanner(AREA, params)
        t, waiting = 0.0, 0
        while not (plan := planner.plan(t, observed, (-40.0, 80.0), 0.0)).done:
            waiting += plan.reason.startswith("waiting")
            t += 1.0
            assert t < 2000
        assert all(p.abandoned and p.attempts == 2 for p in planner.places)
        runs[early] = (t, waiting, len(planner.places))
    (t_wait, w_wait, _), (t_early, w_early, n_early) = runs[False], runs[True]
    assert t_early < t_wait and w_early < w_wait
    assert w_early <= 2 * n_early  # at most one waiting plan per set-aside


def test_frontier_progress_restarts_the_clock():
    # A frontier being mapped (from elsewhere) one column per second is never given up.
    observed = np.ones(AREA.shape, bool)
    observed[5:45, 5:45] = False
    planner = FrontierPlanner(AREA, FrontierParams(view_range_m=VIEW_M, give_up_s=3.0))
    for step in range(30):
        observed[5:45, 5 + step] = True
        planner.plan(float(step), observed, (-100.0, 75.0), 0.0)
    assert all(p.attempts == 0 for p in planner.places)


@pytest.mark.parametrize(
    ("field_", "value"),
    [
        ("view_range_m", -1.0),
        ("potential_scale", math.nan),
        ("gain_scale", -1.0),
        ("give_up_s", 0.0),
        ("set_aside_s", -1.0),
        ("set_aside_radius_m", 0.0),
        ("max_attempts", 0),
        ("avoid_radius_m", -1.0),
        ("min_node_value_m", -1.5),
        ("coverage_goal", 1.5),
        ("replan_interval_s", 0.0),
        ("gain_scale", True),
    ],
)
def test_frontier_params_reject_impossible_values(field_, value):
    with pytest.raises(ParameterError, match=f"^FrontierParams.{field_}: expected"):
        FrontierParams(**{field_: value})


def test_frontier_defaults_follow_explore_lite_where_it_has_numbers():
    p = FrontierParams()
    assert p.give_up_s == 30.0  # explore_lite's progress_timeout
    assert p.avoid_radius_m == paper.SEPARATION_M
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.gain_scale = 2.0  # type: ignore[misc]
