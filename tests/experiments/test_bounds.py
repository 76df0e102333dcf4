"""Lower bounds on mapping time: never above a real run, the right scaling, hand values."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch import paper
from swarmsearch.errors import ParameterError
from swarmsearch.experiments.bounds import (
    camera_swath_m,
    efficiency,
    laser_reach_m,
    laser_swath_m,
    lower_bound,
    reach_time_s,
    scale_free_time,
    sensor_reach_m,
    sensor_swath_m,
)
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.sensors.laser import LaserParams
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec
from swarmsearch.world import Scenario, build_world, load_scenario

SPEED = 6.096  # 20 ft/s


@pytest.fixture(scope="module")
def tiny_world():
    return build_world(load_scenario("tiny"))


@pytest.fixture(scope="module")
def box():
    """A 100 m x 50 m area with its default aircraft outside the south-west corner."""
    return Scenario(name="box", area_min=np.zeros(2), area_max=np.array([100.0, 50.0]))


@pytest.mark.parametrize("n", [1, 2])
def test_the_bound_is_never_above_a_completed_run(tiny_world, n):
    result = build_simulation(
        RunSpec(speed_mps=SPEED, seed=0, aircraft=n, max_time_s=600), world=tiny_world
    ).run()
    assert result.mapping_time_s is not None, "the tiny run must finish mapping"
    b = lower_bound(tiny_world, speed_mps=SPEED, n_aircraft=n, sensor="laser")
    assert 0 < b.bound_s <= result.mapping_time_s
    e = efficiency(b.bound_s, result.mapping_time_s)
    assert 0 < e <= 1


def test_sweep_bound_matches_a_hand_computation(box):
    b = lower_bound(box, speed_mps=2.0, n_aircraft=1, sensor="laser")
    w = laser_swath_m()
    assert b.area_m2 == pytest.approx(5000.0)
    assert b.unseen_area_m2 == pytest.approx(5000.0)  # maps start empty: all of it
    assert b.swath_m == pytest.approx(w)
    assert b.sweep_s == pytest.approx(5000.0 / (1 * w * 2.0))
    assert b.bound_s == max(b.sweep_s, b.reach_s)


def test_camera_swath_is_the_ground_width_at_the_optical_axis():
    # Default camera: 35 deg down, 60 deg across, 0.4 m below the body origin.
    h = paper.MAPPING_ALTITUDE_M - 0.4
    slant = h / math.sin(math.radians(35.0))
    assert camera_swath_m() == pytest.approx(2 * slant * math.tan(math.radians(30.0)))


def test_reach_bound_matches_a_hand_computation(tiny_world):
    # tiny: 60 m area on 10 ft cells -> 20 cells, the last [57.912, 60.96]; the aircraft
    # starts at (-20, -20); the NE cell's nearest point is (57.912, 57.912).
    b = lower_bound(tiny_world, speed_mps=SPEED, n_aircraft=1, sensor="laser")
    reach = 60.96 + math.hypot(1.5, 0.0, -0.3)
    d = math.hypot(77.912, 77.912)
    assert b.range_m == pytest.approx(reach)
    assert b.reach_s == pytest.approx((d - reach) / SPEED, rel=1e-4)


def test_reach_bound_is_zero_when_an_aircraft_starts_inside(tiny_world):
    b = lower_bound(
        tiny_world, speed_mps=SPEED, n_aircraft=1, sensor="laser", starts_xy=[[30.0, 30.0]]
    )
    assert b.reach_s == 0.0
    assert b.bound_s == b.sweep_s > 0


@pytest.mark.parametrize("factor", [2.0, 3.0, 5.0])
def test_both_bounds_scale_as_one_over_speed(box, factor):
    slow = lower_bound(box, speed_mps=1.0, n_aircraft=1, sensor="laser")
    fast = lower_bound(box, speed_mps=factor, n_aircraft=1, sensor="laser")
    assert fast.sweep_s == pytest.approx(slow.sweep_s / factor)
    assert fast.reach_s == pytest.approx(slow.reach_s / factor)
    assert slow.reach_s > 0


@pytest.mark.parametrize("n", [2, 3, 4])
def test_sweep_bound_scales_as_one_over_team_size(box, n):
    one = lower_bound(box, speed_mps=2.0, n_aircraft=1, sensor="laser")
    # Every aircraft at the same start: only the sweep term changes with N.
    team = lower_bound(
        box, speed_mps=2.0, n_aircraft=n, sensor="laser", starts_xy=[[-40.0, -40.0]] * n
    )
    assert team.sweep_s == pytest.approx(one.sweep_s / n)
    assert team.reach_s == pytest.approx(one.reach_s)


def test_default_starts_follow_the_scenario_team(tiny_world):
    # with_aircraft_count puts the second ship 22.86 m to the first one's left.
    two = lower_bound(tiny_world, speed_mps=SPEED, n_aircraft=2, sensor="laser")
    one = lower_bound(tiny_world, speed_mps=SPEED, n_aircraft=1, sensor="laser")
    assert two.sweep_s == pytest.approx(one.sweep_s / 2)
    assert two.reach_s <= one.reach_s


def test_sensor_none_reads_the_scenario_and_mixed_teams_add_their_swaths(box):
    assert lower_bound(box, speed_mps=2.0, n_aircraft=1).swath_m == pytest.approx(laser_swath_m())
    mixed = lower_bound(
        box, speed_mps=2.0, n_aircraft=2, sensor=["laser", "camera"], starts_xy=[[0, 0]] * 2
    )
    total = laser_swath_m() + camera_swath_m()
    assert mixed.swath_m == pytest.approx(total / 2)
    assert mixed.sweep_s == pytest.approx(5000.0 / (total * 2.0))
    assert mixed.range_m == pytest.approx(sensor_reach_m("camera"))


def test_laser_plus_camera_takes_the_larger_swath_and_reach():
    both = sensor_swath_m("laser+camera")
    assert both == max(laser_swath_m(), camera_swath_m())
    assert sensor_reach_m("laser+camera") == max(sensor_reach_m("laser"), sensor_reach_m("camera"))


def test_a_longer_range_laser_lowers_the_reach_bound(box):
    near = lower_bound(box, speed_mps=2.0, n_aircraft=1, sensor="laser")
    far = lower_bound(
        box, speed_mps=2.0, n_aircraft=1, sensor="laser",
        laser_params=LaserParams(max_range_m=90.0),
    )  # fmt: skip
    assert far.range_m == pytest.approx(laser_reach_m(LaserParams(max_range_m=90.0)))
    assert far.reach_s < near.reach_s


def test_partial_coverage_lowers_both_bounds(box):
    full = lower_bound(box, speed_mps=2.0, n_aircraft=1, sensor="laser")
    part = lower_bound(box, speed_mps=2.0, n_aircraft=1, sensor="laser", coverage=0.5)
    assert part.unseen_area_m2 == pytest.approx(2500.0)
    assert part.sweep_s == pytest.approx(full.sweep_s / 2)
    assert part.reach_s < full.reach_s


def test_reach_time_on_a_row_of_cells():
    g = GridSpec((0.0, 0.0), 10.0, (1, 3))
    assert reach_time_s(g, [[-5.0, 5.0]], reach_m=5.0, speed_mps=2.0) == pytest.approx(10.0)
    # one third of the cells: the nearest one, 5 m away, is already within reach
    assert reach_time_s(g, [[-5.0, 5.0]], reach_m=5.0, speed_mps=2.0, coverage=1 / 3) == 0.0
    # one aircraft at each end: the middle cell [10, 20] is 15 m from either
    two = reach_time_s(g, [[-5.0, 5.0], [35.0, 5.0]], reach_m=0.0, speed_mps=1.0)
    assert two == pytest.approx(15.0)


@settings(max_examples=40, deadline=None)
@given(
    starts=st.lists(st.tuples(st.floats(-100, 200), st.floats(-100, 200)), min_size=1, max_size=4),
    extra=st.tuples(st.floats(-100, 200), st.floats(-100, 200)),
    reach=st.floats(0, 80),
)
def test_another_aircraft_never_raises_the_reach_bound(starts, extra, reach):
    g = GridSpec((0.0, 0.0), 3.048, (20, 25))
    before = reach_time_s(g, starts, reach_m=reach, speed_mps=3.0)
    after = reach_time_s(g, [*starts, extra], reach_m=reach, speed_mps=3.0)
    assert 0.0 <= after <= before + 1e-12


def test_scale_free_time_is_the_time_in_sweep_bound_units(box):
    b = lower_bound(box, speed_mps=2.0, n_aircraft=1, sensor="laser")
    z = scale_free_time(
        3 * b.sweep_s, area_m2=b.area_m2, n_aircraft=1, swath_m=b.swath_m, speed_mps=2.0
    )
    assert z == pytest.approx(3.0)


def test_efficiency_of_a_run_without_a_time_is_none():
    assert efficiency(10.0, None) is None
    assert efficiency(10.0, float("nan")) is None
    assert efficiency(10.0, 40.0) == 0.25
    with pytest.raises(ValueError, match="actual_s"):
        efficiency(10.0, 0.0)


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({"speed_mps": 0.0}, "speed_mps"),
        ({"speed_mps": float("inf")}, "speed_mps"),
        ({"n_aircraft": 0}, "n_aircraft"),
        ({"n_aircraft": 1.5}, "n_aircraft"),
        ({"sensor": "radar"}, "sensor"),
        ({"sensor": []}, "sensor"),
        ({"starts_xy": [[0.0, 0.0], [1.0, 1.0]]}, "starts_xy"),
        ({"starts_xy": [0.0, 0.0]}, "starts_xy"),
        ({"coverage": 0.0}, "coverage"),
        ({"coverage": 1.5}, "coverage"),
        ({"resolution_m": -1.0}, "resolution_m"),
    ],
)
def test_impossible_inputs_are_refused(box, kwargs, fragment):
    args = {"speed_mps": 2.0, "n_aircraft": 1, "sensor": "laser"} | kwargs
    # A user's number is a ParameterError; a malformed array of starts a caller's bug.
    kind = ValueError if fragment == "starts_xy" else ParameterError
    with pytest.raises(kind, match=f"^{fragment}: expected"):
        lower_bound(box, **args)


def test_scale_free_time_refuses_a_zero_scale():
    with pytest.raises(ParameterError, match=r"^swath_m: expected a positive number, got 0\.0$"):
        scale_free_time(10.0, area_m2=1.0, n_aircraft=1, swath_m=0.0, speed_mps=1.0)
