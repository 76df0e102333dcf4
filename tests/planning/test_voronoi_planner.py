"""voronoi_planner: the paper's mapping planner, its target keeping, give-up and end rules."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch import paper
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning import (
    AimpointParams,
    MappingPlan,
    MappingPlanner,
    unobserved_distance,
    viewing_pose,
    voronoi_nodes,
)
from swarmsearch.planning.voronoi_planner import _region_size

RES = 3.0
GRID = GridSpec((0.0, 0.0), RES, (30, 40))  # 90 m north x 120 m east


def two_regions() -> np.ndarray:
    """Observed everywhere but a big region A (south-west) and a small one B (north-east)."""
    observed = np.ones(GRID.shape, bool)
    observed[2:12, 2:14] = False  # A: 10 x 12 cells, value 5
    observed[20:26, 27:33] = False  # B: 6 x 6 cells, value 3
    return observed


def node_in(xy, rows: slice, cols: slice) -> bool:
    r, c = GRID.world_to_cell(np.asarray(xy))
    return rows.start <= r < rows.stop and cols.start <= c < cols.stop


A_ROWS, A_COLS = slice(2, 12), slice(2, 14)
B_ROWS, B_COLS = slice(20, 26), slice(27, 33)


def run_until_done(planner, observed, position, *, max_calls, dt=1.0, heading=0.0):
    plans = []
    for i in range(max_calls):
        plan = planner.plan(i * dt, observed, position, heading)
        plans.append(plan)
        if plan.done:
            return plans
    raise AssertionError(f"planner not done after {max_calls} calls")


# -- MappingPlanner: choices --------------------------------------------------------


def test_fully_observed_area_is_done_with_no_nodes():
    plan = MappingPlanner(GRID).plan(0.0, np.ones(GRID.shape, bool), (0.0, 0.0), 0.0)
    assert plan.done and plan.aimpoint_xy is None and plan.reason.startswith("complete")
    assert plan.nodes_xy.shape == (0, 2) and plan.coverage == 1.0


def test_all_unobserved_aims_at_the_centre_with_coverage_zero():
    plan = MappingPlanner(GRID).plan(0.0, np.zeros(GRID.shape, bool), (-50.0, 45.0), 0.0)
    assert not plan.done and plan.reason == "mapping" and plan.coverage == 0.0
    assert len(plan.nodes_xy) == 1
    np.testing.assert_allclose(plan.aimpoint_xy, [60.0, 45.0], atol=RES)
    assert plan.node_values_m[0] == pytest.approx(15 * RES)
    np.testing.assert_array_equal(plan.distance, unobserved_distance(np.zeros(GRID.shape, bool)))


@pytest.mark.parametrize(("depth_m", "done"), [(3.0, False), (6.0, True), (4.0, False)])
def test_one_cell_grid(depth_m, done):
    # One cell of 3 m: its region's depth is one cell; 4 m is the nearest whole cell
    # count to one cell, 6 m to two, which the lone cell does not reach.
    grid = GridSpec((10.0, 20.0), 3.0, (1, 1))
    planner = MappingPlanner(grid, AimpointParams(min_node_value_m=depth_m))
    plan = planner.plan(0.0, np.zeros((1, 1), bool), (0.0, 0.0), 0.0)
    assert plan.done is done
    if not done:
        np.testing.assert_allclose(plan.aimpoint_xy, [11.5, 21.5])


def test_aimpoint_is_the_first_best_scoring_node_and_arrays_are_read_only():
    plan = MappingPlanner(GRID).plan(0.0, two_regions(), (60.0, 45.0), 0.0)
    assert isinstance(plan, MappingPlan)
    assert len(plan.nodes_xy) == 2
    np.testing.assert_array_equal(plan.aimpoint_xy, plan.nodes_xy[np.argmax(plan.scores)])
    for arr in (plan.aimpoint_xy, plan.distance, plan.nodes_xy, plan.scores):
        with pytest.raises(ValueError):
            arr[0] = 0


def test_the_nearby_small_region_wins_over_the_far_big_one_when_distance_matters():
    observed = two_regions()
    near_b = (105.0, 70.0)
    greedy = MappingPlanner(GRID, AimpointParams(distance_weight=2.0, view_range_m=10.0))
    patient = MappingPlanner(GRID, AimpointParams(distance_weight=0.01, view_range_m=10.0))
    assert node_in(greedy.plan(0.0, observed, near_b, 0.0).aimpoint_xy, B_ROWS, B_COLS)
    assert node_in(patient.plan(0.0, observed, near_b, 0.0).aimpoint_xy, A_ROWS, A_COLS)


def test_avoid_xy_skips_a_node_announced_by_another_aircraft():
    observed = two_regions()
    free = MappingPlanner(GRID).plan(0.0, observed, (60.0, 45.0), 0.0)
    assert node_in(free.aimpoint_xy, A_ROWS, A_COLS)
    claimed = MappingPlanner(GRID).plan(
        0.0, observed, (60.0, 45.0), 0.0, avoid_xy=[free.aimpoint_xy + np.array([3.0, 0.0])]
    )
    assert claimed.reason == "mapping"
    assert node_in(claimed.aimpoint_xy, B_ROWS, B_COLS)
    a_index = int(np.flatnonzero((claimed.nodes_xy == free.aimpoint_xy).all(axis=1))[0])
    assert claimed.scores[a_index] == -np.inf


def test_when_every_node_is_claimed_the_aircraft_shares_instead_of_idling():
    observed = np.ones(GRID.shape, bool)
    observed[5:15, 5:20] = False
    planner = MappingPlanner(GRID)
    alone = planner.plan(0.0, observed, (0.0, 0.0), 0.0)
    shared = MappingPlanner(GRID).plan(0.0, observed, (0.0, 0.0), 0.0, avoid_xy=[alone.aimpoint_xy])
    assert shared.reason.startswith("sharing") and not shared.done
    np.testing.assert_array_equal(shared.aimpoint_xy, alone.aimpoint_xy)


def test_coverage_goal_ends_mapping_early_only_when_lowered():
    observed = np.zeros(GRID.shape, bool)
    observed[:, :24] = True  # 60 % observed
    assert not MappingPlanner(GRID).plan(0.0, observed, (0.0, 0.0), 0.0).done
    plan = MappingPlanner(GRID, AimpointParams(coverage_goal=0.5)).plan(
        0.0, observed, (0.0, 0.0), 0.0
    )
    assert plan.done and plan.reason.startswith("coverage") and plan.coverage == pytest.approx(0.6)


# -- MappingPlanner: give-up, set-aside, abandon --------------------------------------


def _phases(plans) -> list[tuple[int, str, str | None]]:
    """(first call, reason's first word, region A or B of the aimpoint) per phase."""
    seq = []
    for t, plan in enumerate(plans):
        word = plan.reason.split(":")[0]
        where = None
        if plan.aimpoint_xy is not None:
            where = "A" if node_in(plan.aimpoint_xy, A_ROWS, A_COLS) else "B"
        if not seq or seq[-1][1:] != (word, where):
            seq.append((t, word, where))
    return seq


def test_give_up_set_aside_abandon_cycle_on_a_map_that_never_changes():
    # The rule before early returns: stand by for the set-aside place that returns first.
    params = AimpointParams(give_up_s=10.0, set_aside_s=30.0, max_attempts=2, early_return=False)
    planner = MappingPlanner(GRID, params)
    plans = run_until_done(planner, two_regions(), (60.0, 45.0), max_calls=500)
    seq = _phases(plans)
    assert seq == [
        (0, "mapping", "A"),  # the bigger region first
        (10, "mapping", "B"),  # A set aside after give_up_s; B next
        (20, "waiting", "A"),  # both set aside: wait for A, which returns first (t=40)
        (40, "mapping", "A"),  # second attempt at A
        (50, "mapping", "B"),  # A abandoned (2 attempts); B back at t=50
        (60, "abandoned", None),  # B abandoned too: done
    ]
    assert plans[-1].done
    assert plans[-1].abandoned_xy.shape == (2, 2) and plans[-1].set_aside_xy.shape == (0, 2)
    assert all(p.abandoned and p.attempts == 2 for p in planner.places)
    assert plans[25].set_aside_xy.shape == (2, 2)
    # An abandoned area stays abandoned: the same map keeps giving done.
    assert planner.plan(1000.0, two_regions(), (60.0, 45.0), 0.0).done


def test_with_nothing_else_eligible_a_set_aside_place_returns_at_once():
    # The default: no standing by. With both set aside, A (set aside first) comes back
    # at once, its attempt counted; the cycle ends at t = 40 instead of t = 60.
    params = AimpointParams(give_up_s=10.0, set_aside_s=30.0, max_attempts=2)
    planner = MappingPlanner(GRID, params)
    plans = run_until_done(planner, two_regions(), (60.0, 45.0), max_calls=500)
    assert _phases(plans) == [
        (0, "mapping", "A"),
        (10, "mapping", "B"),  # A set aside
        (20, "mapping", "A"),  # B set aside too: A, set aside before, returns now
        (30, "mapping", "B"),  # A abandoned (2 attempts); B returns now
        (40, "abandoned", None),
    ]
    assert all(p.abandoned and p.attempts == 2 for p in planner.places)


def test_a_place_set_aside_by_this_plan_waits_one_plan_for_the_unviewable_check():
    # The only place, set aside just now, is not back in the same plan: the agent's
    # unviewable check (before the next plan) may abandon it instead of a retry.
    params = AimpointParams(give_up_s=10.0, set_aside_s=30.0, max_attempts=3)
    planner = MappingPlanner(GRID, params)
    observed = two_regions()
    observed[B_ROWS, B_COLS] = True  # only region A is left
    plans = [planner.plan(float(t), observed, (60.0, 45.0), 0.0) for t in range(12)]
    assert [p.reason.split(":")[0] for p in plans[9:12]] == ["mapping", "waiting", "mapping"]
    assert planner.current_attempts == 1  # back at once, as bare ground
    # Had the check found it unviewable at t = 10.5, it would be over instead.
    planner = MappingPlanner(GRID, params)
    for t in range(11):
        planner.plan(float(t), observed, (60.0, 45.0), 0.0)
    assert planner.abandon_set_aside(lambda xy: True) == 1
    assert planner.plan(11.0, observed, (60.0, 45.0), 0.0).reason.startswith("abandoned")


def test_a_set_aside_place_found_unviewable_is_abandoned_at_once():
    params = AimpointParams(give_up_s=10.0, set_aside_s=30.0, max_attempts=3)
    planner = MappingPlanner(GRID, params)
    observed = two_regions()
    for t in range(12):  # A, the bigger region, is given up after 10 s
        planner.plan(float(t), observed, (60.0, 45.0), 0.0)
    a = next(i for i, p in enumerate(planner.places) if p.set_aside_until_s is not None)
    assert planner.places[a].attempts == 1 and not planner.places[a].abandoned
    assert planner.current_attempts == 0  # now chasing B, a fresh place
    asked = []
    # The caller says B-side points are viewable and A-side ones are not.
    assert planner.abandon_set_aside(lambda xy: asked.append(xy) or True) == 1
    assert len(asked) == 1 and node_in(asked[0], A_ROWS, A_COLS)
    assert planner.places[a].abandoned and planner.places[a].set_aside_until_s is None
    # Nothing set aside any more: nothing to ask about.
    assert planner.abandon_set_aside(lambda xy: True) == 0
    plan = planner.plan(12.0, observed, (60.0, 45.0), 0.0)
    assert plan.abandoned_xy.shape == (1, 2) and plan.set_aside_xy.shape == (0, 2)


def test_a_viewable_set_aside_place_comes_back_and_counts_its_attempts():
    params = AimpointParams(give_up_s=10.0, set_aside_s=30.0, max_attempts=3, early_return=False)
    planner = MappingPlanner(GRID, params)
    observed = two_regions()
    for t in range(12):
        planner.plan(float(t), observed, (60.0, 45.0), 0.0)
    assert planner.abandon_set_aside(lambda xy: False) == 0
    for t in range(12, 41):  # B given up too, then A returns at t = 40
        planner.plan(float(t), observed, (60.0, 45.0), 0.0)
    assert planner.current_attempts == 1


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    fraction=st.floats(0.3, 0.9),
    attempts=st.integers(1, 3),
    give_up=st.floats(1.0, 4.0),
    set_aside=st.floats(0.0, 6.0),
)
def test_any_static_map_ends_in_bounded_calls(seed, fraction, attempts, give_up, set_aside):
    rng = np.random.default_rng(seed)
    grid = GridSpec((0.0, 0.0), RES, (16, 18))
    observed = rng.random(grid.shape) < fraction
    params = AimpointParams(
        give_up_s=give_up, set_aside_s=set_aside, max_attempts=attempts, min_node_value_m=RES
    )
    planner = MappingPlanner(grid, params)
    position = rng.uniform(-20.0, 70.0, 2)
    k = len(voronoi_nodes(unobserved_distance(observed))[0])
    bound = (k + 1) * attempts * (give_up + set_aside + 2) + 2
    plans = run_until_done(planner, observed, position, max_calls=int(bound))
    assert plans[-1].reason.split(":")[0] in {"complete", "abandoned"}
    assert len(planner.places) <= k


def test_progress_on_a_shrinking_blob_keeps_the_target_and_never_gives_up():
    params = AimpointParams(give_up_s=3.0, min_node_value_m=GRID.resolution)
    planner = MappingPlanner(GRID, params)
    observed = np.ones(GRID.shape, bool)
    observed[5:25, 4:36] = False
    first = planner.plan(0.0, observed, (0.0, 0.0), 0.0)
    xs = [first.aimpoint_xy[0]]
    for step in range(1, 30):
        observed[5:25, 3 + step] = True  # one more column mapped each second, from the west
        plan = planner.plan(float(step), observed, (0.0, 0.0), 0.0)
        if step < 4:
            assert planner.current_place == 0  # the blob's centre moved; same target
        xs.append(plan.aimpoint_xy[0])
    assert all(p.attempts == 0 for p in planner.places)
    assert np.all(np.diff(xs) >= 0) and xs[-1] > xs[0] + 30.0  # followed the blob east
    assert len(planner.places) >= 2  # the centre moved beyond one place radius


def test_a_distant_aircraft_closing_in_is_not_given_up_but_a_stuck_one_is():
    grid = GridSpec((0.0, 0.0), RES, (20, 20))
    observed = np.ones(grid.shape, bool)
    observed[5:15, 5:15] = False
    # (early_return off, so that the set-aside stays to be seen after the hover.)
    params = AimpointParams(give_up_s=10.0, view_range_m=20.0, early_return=False)
    planner = MappingPlanner(grid, params)
    target = None
    x = -300.0
    t = 0.0
    while x < 30.0 - 20.0:  # fly east at 2 m/s until the target is at view range
        plan = planner.plan(t, observed, (x, 30.0), 0.0)
        target = plan.aimpoint_xy if target is None else target
        np.testing.assert_array_equal(plan.aimpoint_xy, target)
        t += 1.0
        x += 2.0
    assert t > 100.0 and planner.places[0].attempts == 0
    for _ in range(12):  # now hover: nothing new is seen
        planner.plan(t, observed, (x, 30.0), 0.0)
        t += 1.0
    assert planner.places[0].attempts == 1 and planner.places[0].set_aside_until_s is not None


def test_a_map_that_loses_observed_cells_does_not_crash_and_nodes_reappear():
    planner = MappingPlanner(GRID)
    observed = np.ones(GRID.shape, bool)
    assert planner.plan(0.0, observed, (0.0, 0.0), 0.0).done
    observed[10:20, 10:20] = False
    plan = planner.plan(1.0, observed, (0.0, 0.0), 0.0)
    assert not plan.done and node_in(plan.aimpoint_xy, slice(10, 20), slice(10, 20))
    observed[:] = True
    assert planner.plan(2.0, observed, (0.0, 0.0), 0.0).done
    observed[:] = False
    assert planner.plan(3.0, observed, (0.0, 0.0), 0.0).reason == "mapping"


def test_same_inputs_give_identical_plans():
    def run():
        rng = np.random.default_rng(7)
        planner = MappingPlanner(GRID, AimpointParams(give_up_s=5.0, set_aside_s=5.0))
        observed = np.zeros(GRID.shape, bool)
        out = []
        for t in range(40):
            observed |= rng.random(GRID.shape) < 0.03
            pos = rng.uniform(0.0, 90.0, 2)
            out.append(planner.plan(float(t), observed, pos, rng.uniform(-3, 3)))
        return out

    for a, b in zip(run(), run(), strict=True):
        assert (a.reason, a.done, a.coverage) == (b.reason, b.done, b.coverage)
        for name in ("aimpoint_xy", "nodes_xy", "scores", "distance", "set_aside_xy"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_due_follows_the_plan_rate():
    planner = MappingPlanner(GRID)
    assert planner.due(0.0)
    planner.plan(0.0, np.zeros(GRID.shape, bool), (0.0, 0.0), 0.0)
    assert not planner.due(0.5) and planner.due(1.0)


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        ((0.0, np.zeros((3, 3), bool), (0.0, 0.0), 0.0), {}, "observed"),
        ((0.0, np.zeros(GRID.shape, int), (0.0, 0.0), 0.0), {}, "observed"),
        ((0.0, np.zeros(GRID.shape, bool), (0.0,), 0.0), {}, "position_xy"),
        ((0.0, np.zeros(GRID.shape, bool), (0.0, 0.0), math.nan), {}, "heading_rad"),
        ((math.inf, np.zeros(GRID.shape, bool), (0.0, 0.0), 0.0), {}, "t must"),
        ((0.0, np.zeros(GRID.shape, bool), (0.0, 0.0), 0.0), {"avoid_xy": [1.0, 2.0]}, "avoid"),
    ],
)
def test_plan_rejects_bad_input(args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        MappingPlanner(GRID).plan(*args, **kwargs)


def test_time_must_not_run_backwards_and_area_grid_must_be_a_gridspec():
    planner = MappingPlanner(GRID)
    planner.plan(5.0, np.zeros(GRID.shape, bool), (0.0, 0.0), 0.0)
    with pytest.raises(ValueError, match="decrease"):
        planner.plan(4.0, np.zeros(GRID.shape, bool), (0.0, 0.0), 0.0)
    with pytest.raises(ValueError, match="GridSpec"):
        MappingPlanner((30, 40))  # type: ignore[arg-type]


@settings(max_examples=80, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    shape=st.tuples(st.integers(1, 20), st.integers(1, 20)),
    fraction=st.floats(0.0, 1.0),
)
def test_region_flood_counts_the_same_cells_as_scipy_label(seed, shape, fraction):
    from scipy import ndimage

    rng = np.random.default_rng(seed)
    observed = rng.random(shape) < fraction
    labels, _ = ndimage.label(~observed)  # default structure: 4-connectivity
    sizes = np.bincount(labels.ravel())
    r, c = int(rng.integers(shape[0])), int(rng.integers(shape[1]))
    expected = 0 if observed[r, c] else int(sizes[labels[r, c]])
    assert _region_size(observed, r, c) == expected


def fly_toy_mission(shadow: np.ndarray | None, max_s: int = 1500):
    """Closed loop at 1 Hz with 10 Hz kinematics and a toy sensor: a 15 m disc seen
    45 m ahead of the nose. Cells in ``shadow`` can never be observed."""
    grid = GridSpec.covering((0.0, 0.0), paper.SEARCH_AREA_M, paper.MAP_RESOLUTION_M)
    x, y = grid.cell_centers()
    observed = np.zeros(grid.shape, bool)
    planner = MappingPlanner(grid)
    pos, yaw = np.array([-30.0, -30.0]), 0.0
    speed, turn = paper.DEFAULT_SPEED_MPS, 0.05  # m/s; rad per 0.1 s step
    for t in range(max_s):
        plan = planner.plan(float(t), observed, pos, yaw)
        if plan.done:
            return plan, planner, t
        goal, face = viewing_pose(plan.aimpoint_xy, pos, yaw, view_range_m=45.0)
        for _ in range(10):
            delta = goal - pos
            dist = float(np.hypot(*delta))
            if dist > 1e-9:
                pos = pos + delta / dist * min(dist, speed * 0.1)
            want = math.atan2(delta[1], delta[0]) if dist > 5.0 else face
            yaw += float(np.clip((want - yaw + math.pi) % (2 * math.pi) - math.pi, -turn, turn))
            seen = pos + 45.0 * np.array([math.cos(yaw), math.sin(yaw)])
            view = (x - seen[0]) ** 2 + (y - seen[1]) ** 2 <= 15.0**2
            observed |= view if shadow is None else view & ~shadow
    raise AssertionError(f"mission not done after {max_s} s: {plan.reason}")


def test_closed_loop_with_a_toy_sensor_maps_the_paper_area_completely():
    plan, planner, t = fly_toy_mission(None)
    assert plan.reason.startswith("complete")
    assert plan.coverage > 0.95 and t < 400
    assert all(p.attempts == 0 for p in planner.places)


def test_closed_loop_abandons_a_region_the_sensor_can_never_see_and_still_ends():
    grid = GridSpec.covering((0.0, 0.0), paper.SEARCH_AREA_M, paper.MAP_RESOLUTION_M)
    shadow = grid.mask_of_box((60.0, 70.0), (80.0, 90.0))  # a 7 x 7 cell blind spot
    plan, planner, t = fly_toy_mission(shadow)
    assert plan.done and plan.reason.startswith("abandoned")
    assert len(plan.abandoned_xy) >= 1
    assert np.all(
        grid.mask_of_box((55.0, 65.0), (85.0, 95.0))[grid.world_to_cell(plan.abandoned_xy)]
    )
    assert plan.coverage > 0.9
    prm = planner.params
    assert [p.attempts for p in planner.places if p.abandoned] == [prm.max_attempts]
    # Three give-ups and two set-asides, plus the flying: bounded, not endless.
    assert t < prm.max_attempts * prm.give_up_s + 2 * prm.set_aside_s + 200
