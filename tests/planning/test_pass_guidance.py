"""MAP's pass guidance: through the stand-off at speed, then back if the view is wanted."""

import math

import numpy as np
import pytest

from swarmsearch.errors import ParameterError
from swarmsearch.planning.guidance import GuidanceParams, PassThrough, approach_velocity

PARAMS = GuidanceParams(mapping="pass", pass_s=1.5)
AIM = np.array([100.0, 0.0])
STAND = np.array([60.0, 0.0])  # 40 m short of the aimpoint


def fly(guide, p, v, t, stand=STAND, aim=AIM, speed=6.0):
    return guide.velocity(t, np.asarray(p, float), np.asarray(v, float), stand, aim, speed)


def test_approach_is_full_speed_to_the_stand_off_without_braking():
    g = PassThrough(PARAMS, same_goal_m=12.0)
    for x in (0.0, 40.0, 55.0):  # 55 m: the paper's approach would brake here
        v = fly(g, [x, 0.0], [6.0, 0.0], 0.0)
        np.testing.assert_allclose(v, [6.0, 0.0])
        assert g.phase == "approach"
    braking = approach_velocity(
        [55.0, 0.0], STAND, 6.0, braking_accel_mps2=PARAMS.braking_accel_mps2,
        arrive_radius_m=PARAMS.arrive_radius_m,
    )  # fmt: skip
    assert np.hypot(*braking) < 6.0


def test_the_crossing_is_held_for_pass_s_then_the_aircraft_comes_back_and_holds():
    g = PassThrough(PARAMS, same_goal_m=12.0)
    fly(g, [50.0, 0.0], [6.0, 0.0], 0.0)
    v = fly(g, [60.5, 0.3], [6.0, 0.2], 1.0)  # just past the stand-off
    assert g.phase == "through"
    assert math.hypot(*v) == pytest.approx(6.0)
    assert v[0] > 5.9  # on along the crossing, not back to the stand-off behind
    v = fly(g, [66.0, 0.5], [6.0, 0.2], 2.4)
    assert g.phase == "through" and v[0] > 5.9
    v = fly(g, [69.0, 0.5], [6.0, 0.2], 2.6)  # pass_s is over: back to the stand-off
    assert g.phase == "back" and v[0] < 0.0
    assert np.all(fly(g, [60.5, 0.0], [0.0, 0.0], 9.0) == 0.0)  # held there


def test_reaching_the_view_range_counts_as_crossed_when_the_stand_off_keeps_ahead():
    # The stand-off is re-chosen at each plan and may sit a few metres ahead; the
    # aircraft at the view range of the aimpoint has crossed it all the same.
    g = PassThrough(PARAMS, same_goal_m=12.0)
    stand = np.array([64.0, 8.0])  # 36.9 m from the aimpoint, 6.3 m ahead
    fly(g, [66.0, 2.0], [-2.0, 6.0], 0.0, stand=stand)  # 34.1 m from the aimpoint
    assert g.phase == "through"


def test_a_new_aimpoint_starts_a_new_approach_a_moved_one_does_not():
    g = PassThrough(PARAMS, same_goal_m=12.0)
    fly(g, [59.0, 0.0], [6.0, 0.0], 0.0)
    fly(g, [70.0, 0.0], [6.0, 0.0], 3.0)
    assert g.phase == "back"
    fly(g, [70.0, 0.0], [6.0, 0.0], 3.1, aim=np.array([100.0, 5.0]))  # the region's node moved
    assert g.phase == "back"
    v = fly(g, [70.0, 0.0], [6.0, 0.0], 3.2, stand=np.array([70.0, 60.0]), aim=[70.0, 100.0])
    assert g.phase == "approach"
    np.testing.assert_allclose(v, [0.0, 6.0])


def test_from_a_standstill_at_the_stand_off_the_pass_goes_on_toward_it():
    g = PassThrough(PARAMS, same_goal_m=12.0)
    v = fly(g, [59.0, 0.0], [0.0, 0.0], 0.0)
    assert g.phase == "through"
    np.testing.assert_allclose(v, [6.0, 0.0])


@pytest.mark.parametrize(
    ("field", "value"), [("mapping", "hover"), ("viewpoint", "best"), ("pass_s", 0.0)]
)
def test_bad_guidance_choices_are_refused_by_name(field, value):
    with pytest.raises(ParameterError, match=field):
        GuidanceParams(**{field: value})
