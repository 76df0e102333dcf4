"""lawnmower: the boustrophedon sweep of the own strip, then help elsewhere."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarmsearch.errors import ParameterError
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning import viewing_pose
from swarmsearch.planning.lawnmower import LawnmowerParams, LawnmowerPlanner
from swarmsearch.planning.strategies import make_mapping_planner
from swarmsearch.planning.strips import strip_cells, strip_lanes

from .conftest import AREA, PARAMS, SHADOW, SWATH_M, VIEW_M, fly, open_mission, planner_for


def lane_phase(plans):
    return [(t, p) for t, p in plans if p.reason.startswith("mapping: lane")]


def test_two_lawnmowers_sweep_their_own_strips_first():
    m = open_mission("lawnmower", n=2)
    for i, plans in enumerate(m.plans):
        rows, _ = strip_cells(AREA, n_strips=2, index=i)
        sweeping = lane_phase(plans)
        assert len(sweeping) > 0.6 * len(plans)  # mostly lanes, then help
        for _, plan in sweeping:
            assert rows.start <= AREA.world_to_cell(plan.aimpoint_xy)[0] < rows.stop
        assert m.planners[i].lane_status.count("swept") >= 2
    final = [p[-1][1] for p in m.plans]
    assert all(p.done for p in final) and final[0].coverage >= 0.95


def test_the_lawnmower_sweeps_lane_by_lane_turning_at_the_ends():
    m = open_mission("lawnmower")
    planner = m.planners[0]
    assert planner.lane_order == (0, 1, 2, 3, 4)  # from the west: it starts south-west
    by_lane: dict[int, list[np.ndarray]] = {}
    for _, plan in lane_phase(m.plans[0]):
        k = int(plan.reason.split("lane ")[1].split(" ")[0])
        by_lane.setdefault(k, []).append(plan.aimpoint_xy)
    assert sorted(by_lane) == [1, 2, 3, 4, 5]
    directions = []
    for k, aims in sorted(by_lane.items()):
        aims = np.array(aims)
        lane = planner.lanes[k - 1]
        assert lane.along == "y"
        xs = AREA.world_to_cell(aims)[1]
        assert np.all((lane.band[0] <= xs) & (xs < lane.band[1]))  # on its own lane
        directions.append(np.sign(aims[-1, 1] - aims[0, 1]))
    assert directions == [1, -1, 1, -1, 1]  # boustrophedon: north, south, north, ...
    assert planner.phase == "help"  # the mop-up after the strip


def test_the_lawnmower_skips_lanes_already_observed_and_helps_when_its_strip_is_done():
    observed = np.zeros(AREA.shape, bool)
    lanes = strip_lanes(AREA, strip_cells(AREA, n_strips=1, index=0), lane_spacing_m=SWATH_M)
    observed[lanes[0].cells] = True  # mapped by someone else
    planner = planner_for("lawnmower")
    plan = planner.plan(0.0, observed, (-30.0, -30.0), 0.0)
    assert planner.lane_status[:2] == ("skipped", "active")
    assert lanes[1].band[0] <= AREA.world_to_cell(plan.aimpoint_xy)[1] < lanes[1].band[1]
    # Aircraft 1 of 2 whose strip (the northern half) is all observed: it helps south.
    observed = np.zeros(AREA.shape, bool)
    observed[27:, :] = True
    observed[:27, 24] = True  # a wall: two unobserved regions in the south
    planner = planner_for("lawnmower", index=1, n=2)
    plan = planner.plan(0.0, observed, (70.0, 120.0), 0.0)
    assert planner.phase == "help" and set(planner.lane_status) == {"skipped"}
    assert plan.reason.startswith("mapping: strip swept")
    assert AREA.world_to_cell(plan.aimpoint_xy)[0] < 27
    # In the help phase, aimpoints other aircraft announced are avoided.
    other = planner_for("lawnmower", index=1, n=2)
    other.plan(0.0, observed, (70.0, 120.0), 0.0)
    dodged = other.plan(1.0, observed, (70.0, 120.0), 0.0, avoid_xy=[plan.aimpoint_xy])
    assert np.hypot(*(dodged.aimpoint_xy - plan.aimpoint_xy)) > PARAMS.avoid_radius_m


def test_a_stuck_lawnmower_leaves_its_lanes_and_ends_in_bounded_time():
    observed = np.zeros(AREA.shape, bool)  # a static map: nothing is ever seen
    planner = planner_for("lawnmower", give_up_s=5.0, set_aside_s=5.0, max_attempts=2)
    plans = []
    for t in range(3000):
        plans.append(planner.plan(float(t), observed, (70.0, -200.0), math.pi))
        if plans[-1].done:
            break
    assert plans[-1].done and plans[-1].reason.startswith("abandoned")
    assert set(planner.lane_status) == {"left"}
    left_at = next(t for t, p in enumerate(plans) if p.reason.startswith("mapping: strip swept"))
    assert left_at <= 5 * (5 + 1) + 1  # five lanes, each left after give_up_s
    assert plans[left_at - 1].set_aside_xy.shape == (4, 2)


def test_a_blind_spot_does_not_stop_the_sweep():
    m = fly("lawnmower", shadow=SHADOW, max_s=1200)
    assert "left" not in m.planners[0].lane_status  # every lane swept past the blind spot
    assert m.plans[0][-1][1].reason.startswith("abandoned")


def test_the_front_moves_on_where_the_sensor_sees_all_it_can():
    # Lane 0's western column is never observed, so every cross-section of the lane
    # keeps an unobserved cell; a block in lane 4 keeps mapping going. An aircraft
    # that always stands exactly at the viewing pose of its aimpoint must still get
    # through lane 0 (the front passes what the sensor has looked at) long before
    # give_up_s would leave it.
    observed = np.ones(AREA.shape, bool)
    observed[:, 0] = False
    observed[20:30, 40:47] = False
    planner = planner_for("lawnmower", give_up_s=10.0)
    position, heading = np.array([60.0, -10.0]), 0.0  # beside the lane's south end
    for t in range(60):
        plan = planner.plan(float(t), observed, position, heading)
        if planner.lane_status[0] != "active":
            break
        position, heading = viewing_pose(plan.aimpoint_xy, position, heading, view_range_m=VIEW_M)
    assert planner.lane_status[0] == "swept" and t < 40


def test_an_aircraft_without_a_strip_helps_from_the_start():
    grid = GridSpec((0.0, 0.0), 3.0, (5, 4))  # five rows for six strips: the last is empty
    planner = make_mapping_planner(
        "lawnmower", grid, aircraft_index=5, n_aircraft=6, swath_m=SWATH_M
    )
    assert planner.lanes == ()
    planner.plan(0.0, np.zeros(grid.shape, bool), (0.0, 0.0), 0.0)
    assert planner.phase == "help"


@pytest.mark.parametrize(
    ("field_", "value"),
    [
        ("lane_spacing_m", 0.0),
        ("view_range_m", -1.0),
        ("lookahead_m", math.inf),
        ("give_up_s", 0.0),
        ("help_distance_weight", -1.0),
        ("max_attempts", 0),
        ("coverage_goal", 0.0),
        ("min_node_value_m", 0),
    ],
)
def test_lawnmower_params_reject_impossible_values(field_, value):
    kwargs = {"lane_spacing_m": 30.0, field_: value}
    with pytest.raises(ParameterError, match=f"^LawnmowerParams.{field_}: expected"):
        LawnmowerParams(**kwargs)


def test_lawnmower_planner_checks_its_arguments():
    params = LawnmowerParams(lane_spacing_m=30.0)
    with pytest.raises(ValueError, match="aircraft_index"):
        LawnmowerPlanner(AREA, params, aircraft_index=-1, n_aircraft=2)
    with pytest.raises(ValueError, match="params"):
        LawnmowerPlanner(AREA, PARAMS, aircraft_index=0, n_aircraft=1)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        LawnmowerParams()  # type: ignore[call-arg]  # the spacing is the caller's swath
