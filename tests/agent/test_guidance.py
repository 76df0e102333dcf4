"""View-point guidance, braking profile, orbit, and the terrain climb rule."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning.avoidance import TerrainAvoidanceParams, required_altitude
from swarmsearch.planning.guidance import (
    GuidanceParams,
    approach_velocity,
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
    with pytest.raises(ValueError, match="braking_accel_mps2"):
        GuidanceParams(braking_accel_mps2=0.0)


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


@given(
    vx=st.floats(-10, 10),
    vy=st.floats(-10, 10),
    others=st.lists(st.tuples(st.floats(-40, 40), st.floats(-40, 40)), min_size=1, max_size=6),
)
def test_separation_rule_never_increases_the_closing_speed(vx, vy, others):
    from swarmsearch.planning.avoidance import separation_velocity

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
