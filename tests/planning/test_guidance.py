"""View-point guidance, braking profile, orbit, and the terrain climb rule."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch.errors import ParameterError
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning.avoidance import TerrainAvoidanceParams, required_altitude
from swarmsearch.planning.guidance import (
    GuidanceParams,
    approach_velocity,
    give_way_velocity,
    orbit_velocity,
)


@given(d=st.floats(0, 500), v=st.floats(0.5, 10))
def test_approach_velocity_never_exceeds_speed_or_braking_profile(d, v):
    cmd = approach_velocity([0, 0], [d, 0], v, braking_accel_mps2=1.2, arrive_radius_m=2.0)
    speed = float(np.hypot(*cmd))
    assert speed <= v + 1e-12
    assert speed <= math.sqrt(2 * 1.2 * max(d - 2.0, 0.0)) + 1e-9
    if d > 2.0:
        assert cmd[0] > 0 and cmd[1] == 0


def test_orbit_converges_to_radius():
    p = np.array([0.0, 5.0])
    for _ in range(4000):
        p = p + 0.1 * orbit_velocity(p, [0, 0], 40.0, 4.0)
    assert abs(math.hypot(*p) - 40.0) < 1.0


def test_guidance_params_validated():
    with pytest.raises(ParameterError, match=r"^GuidanceParams\.braking_accel_mps2: expected"):
        GuidanceParams(braking_accel_mps2=0.0)
    with pytest.raises(ParameterError, match=r"^GuidanceParams\.loiter_speed_mps: .*got -1"):
        GuidanceParams(loiter_speed_mps=-1)
    with pytest.raises(ParameterError, match=r"^TerrainAvoidanceParams\.lookahead_s: .*nan"):
        TerrainAvoidanceParams(lookahead_s=math.nan)


def test_required_altitude_sees_obstacle_ahead_only():
    g = GridSpec((0.0, 0.0), 3.0, (20, 20))
    surface = np.zeros((20, 20))
    surface[10, 15] = 14.0  # a church at x ~ 46.5, y ~ 31.5
    params = TerrainAvoidanceParams(vertical_clearance_m=10, lateral_clearance_m=6, lookahead_s=5)
    ahead = required_altitude(g, surface, [10.0, 31.5], [6.0, 0.0], params=params)
    assert ahead == pytest.approx(24.0)
    away = required_altitude(g, surface, [10.0, 31.5], [-6.0, 0.0], params=params)
    assert away == pytest.approx(10.0)  # only the flat ground near the path
    unknown = np.full((20, 20), np.nan)
    assert required_altitude(g, unknown, [10.0, 31.5], [6.0, 0.0], params=params) == -math.inf


def test_required_altitude_off_the_map():
    g = GridSpec((0.0, 0.0), 3.0, (5, 5))
    params = TerrainAvoidanceParams()
    assert (
        required_altitude(g, np.zeros((5, 5)), [500.0, 500.0], [1.0, 0.0], params=params)
        == -math.inf
    )


@settings(deadline=None)  # the first call compiles (or loads) the rule's numba kernel
@given(
    vx=st.floats(-10, 10),
    vy=st.floats(-10, 10),
    others=st.lists(st.tuples(st.floats(-40, 40), st.floats(-40, 40)), min_size=1, max_size=6),
)
def test_separation_rule_never_increases_the_closing_speed(vx, vy, others):
    from swarmsearch.planning.separation import separation_velocity

    v0 = np.array([vx, vy])
    o = np.array(others)
    v = separation_velocity([0.0, 0.0], v0, o, separation_m=22.86)
    dist = np.hypot(o[:, 0], o[:, 1])
    for p, d in zip(o, dist, strict=True):
        if 1e-9 < d < 22.86:
            u = p / d
            assert v @ u <= max(0.0, v0 @ u) + 1e-9  # never closes faster than commanded
            assert v @ u <= 1e-9  # and never closes at all
    assert np.hypot(*v) <= np.hypot(*v0) + 1e-9  # cancellation only removes speed
    far = dist >= 22.86
    if far.all():
        np.testing.assert_array_equal(v, v0)


@given(
    vx=st.floats(-10, 10),
    vy=st.floats(-10, 10),
    wx=st.floats(-10, 10),
    wy=st.floats(-10, 10),
    others=st.lists(st.tuples(st.floats(-40, 40), st.floats(-40, 40)), min_size=1, max_size=6),
)
def test_separation_rule_with_the_own_velocity_never_commands_an_approach(vx, vy, wx, wy, others):
    from swarmsearch.planning.separation import BRAKE_CLOSING_MPS, separation_velocity

    o = np.array(others)
    w = np.array([wx, wy])
    v = separation_velocity([0.0, 0.0], [vx, vy], o, separation_m=22.86, own_velocity_xy=w)
    dist = np.hypot(o[:, 0], o[:, 1])
    close = (dist > 1e-9) & (dist < 22.86)
    units = o[close] / dist[close, None]
    assert np.all(units @ v <= 1e-9)
    if close.sum() == 1 and units[0] @ w > BRAKE_CLOSING_MPS:
        # Braking: the sideways part of the present velocity is kept, nothing is added.
        u = units[0]
        np.testing.assert_allclose(v, w - (w @ u) * u, atol=1e-9)


def _closest_approach(rule: str) -> float:
    """Aircraft A flies at B (hovering 26 m east) at 3 m/s, already inside its clearance
    (separation plus the stopping distance at its speed, as the agent computes it),
    while its guidance asks for 9 m/s (30 ft/s) at right angles: the closest A comes to
    B under the paper's rule alone ("paper"), braking first ("brake"), or a plain stop
    command ("stop", the best an acceleration-limited vehicle can do)."""
    from swarmsearch.planning.guidance import GuidanceParams
    from swarmsearch.planning.separation import separation_velocity
    from swarmsearch.vehicles.rotorcraft import RotorcraftParams, step
    from swarmsearch.vehicles.state import Command, State

    g, vehicle, dt = GuidanceParams(), RotorcraftParams(), 0.04
    a = State(position=np.array([0.0, 0.0, 22.86]), velocity=np.array([3.0, 0.0, 0.0]))
    b = np.array([26.0, 0.0])
    closest = math.inf
    for _ in range(int(15 / dt)):
        speed = float(np.hypot(*a.velocity[:2]))
        clearance = 22.86 + speed * g.response_time_s + speed**2 / (2 * g.braking_accel_mps2)
        if rule == "stop":
            v = np.zeros(2)
        else:
            v = separation_velocity(
                a.position[:2],
                [0.0, 9.0],
                [b],
                separation_m=clearance,
                own_velocity_xy=a.velocity[:2] if rule == "brake" else None,
            )
        a = step(a, Command(v, 22.86, None), vehicle, dt)
        closest = min(closest, float(np.hypot(*(a.position[:2] - b))))
    return closest


def test_an_aircraft_still_closing_brakes_before_it_turns_away():
    # With the paper's rule alone the acceleration goes mostly into the new sideways
    # velocity and A keeps closing; braking first stops it as soon as a plain stop would.
    stop = _closest_approach("stop")
    assert _closest_approach("brake") == pytest.approx(stop, abs=0.05)
    assert _closest_approach("paper") < stop - 1.0


def test_give_way_pushes_away_from_busy_aircraft_within_the_radius():
    # Two busy aircraft on either side cancel across and add along.
    v = give_way_velocity([0.0, 0.0], [[-10.0, 5.0], [10.0, 5.0]], 40.0, 2.0)
    assert abs(v[0]) < 1e-12 and v[1] < 0
    # Right beside one: full speed; far: nothing; never faster than the speed.
    assert np.hypot(*give_way_velocity([0, 0], [[0.1, 0]], 40.0, 2.0)) == pytest.approx(2.0, 1e-2)
    assert not give_way_velocity([0, 0], [[0, 40.0]], 40.0, 2.0).any()
    many = give_way_velocity([0, 0], [[1, 0], [1, 1], [0, 1]], 40.0, 2.0)
    assert np.hypot(*many) == pytest.approx(2.0)


def test_give_way_steps_off_the_track_of_a_busy_aircraft_it_is_ahead_of():
    # Dead ahead of one flying east: to the right of its track, not further east
    # (where it would herd it along at its own pace).
    v = give_way_velocity([0.0, 0.0], [[-10.0, 0.0]], 40.0, 2.0, [[3.0, 0.0]])
    assert v[0] == pytest.approx(0.0, abs=1e-12) and v[1] == pytest.approx(-1.5)
    # Ahead and to its left: further left, across the track only.
    v = give_way_velocity([0.0, 0.0], [[-10.0, -5.0]], 40.0, 2.0, [[3.0, 0.0]])
    assert v[0] == pytest.approx(0.0, abs=1e-12) and v[1] > 0
    # Behind it, or beside one that hovers: straight away, as without velocities.
    for q, u in (([10.0, 0.0], [3.0, 0.0]), ([-10.0, 0.0], [0.05, 0.0])):
        np.testing.assert_allclose(
            give_way_velocity([0, 0], [q], 40.0, 2.0, [u]),
            give_way_velocity([0, 0], [q], 40.0, 2.0),
        )


def test_give_way_is_off_by_default_and_refuses_a_negative_radius():
    assert GuidanceParams().give_way_m == 0.0
    with pytest.raises(ParameterError, match="give_way_m"):
        GuidanceParams(give_way_m=-1.0)
