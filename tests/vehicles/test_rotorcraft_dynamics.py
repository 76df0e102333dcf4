"""rotorcraft.step: limits, convergence, heading logic, attitude and determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch import paper
from swarmsearch.geometry.frames import rotation_world_body, wrap_angle
from swarmsearch.vehicles import Command, RotorcraftParams, State, hover_state, step

DT = 0.02  # the simulator's 50 Hz
ALT = paper.MAPPING_ALTITUDE_M
EPS = 1e-9
TILT_AT_LIMIT = math.atan(paper.MAX_ACCEL_MPS2 / paper.GRAVITY_MPS2)  # 8.8 deg


def fly(state: State, command: Command, params: RotorcraftParams, seconds: float, dt: float = DT):
    """All states after ``state`` (exclusive) under a constant command."""
    out = []
    for _ in range(round(seconds / dt)):
        state = step(state, command, params, dt)
        out.append(state)
    return out


def horizontal_accel(a: State, b: State, dt: float) -> np.ndarray:
    return (b.velocity[:2] - a.velocity[:2]) / dt


def test_tilt_at_the_limit_is_8_8_degrees() -> None:
    assert math.degrees(TILT_AT_LIMIT) == pytest.approx(8.83, abs=0.01)


# --------------------------------------------------------------------------- horizontal


def test_from_rest_speed_ramps_at_max_accel_then_reaches_command() -> None:
    p = RotorcraftParams()  # 6.096 m/s, 1.524 m/s^2, tau 1 s
    s0 = hover_state((0.0, 0.0, ALT))
    c = Command(velocity_xy=(100.0, 0.0), altitude=ALT, yaw=0.0)  # far beyond max speed
    states = fly(s0, c, p, 20.0)
    speeds = np.array([s.ground_speed for s in states])
    t = DT * np.arange(1, len(states) + 1)
    # The lag wants (6.096 - v) / 1 s > 1.524 until v = 4.572 m/s, i.e. for 3 s.
    ramp = t <= 3.0 - DT
    np.testing.assert_allclose(speeds[ramp], paper.MAX_ACCEL_MPS2 * t[ramp], rtol=1e-9)
    assert speeds.max() <= p.max_speed_mps + EPS
    assert speeds[-1] == pytest.approx(p.max_speed_mps, abs=1e-3)
    # The velocity is along the command, never sideways or vertical.
    np.testing.assert_allclose([s.velocity[1:] for s in states], 0.0, atol=1e-12)
    # Position is the constant-acceleration integral: x = a t^2 / 2 during the ramp.
    x = np.array([s.position[0] for s in states])
    np.testing.assert_allclose(x[ramp], 0.5 * paper.MAX_ACCEL_MPS2 * t[ramp] ** 2, rtol=1e-9)


@pytest.mark.parametrize("dt", [0.01, 0.02, 0.05, 0.1])
@pytest.mark.parametrize("v_cmd", [(3.0, 0.0), (-2.0, 4.0), (0.0, -1.0), (0.5, 0.5)])
def test_reaches_commanded_velocity(dt: float, v_cmd: tuple[float, float]) -> None:
    p = RotorcraftParams()
    s = hover_state((10.0, -5.0, ALT), yaw=0.3)
    s = fly(s, Command(velocity_xy=v_cmd, altitude=ALT), p, 15.0, dt)[-1]
    np.testing.assert_allclose(s.velocity[:2], v_cmd, atol=1e-3)


def test_stop_from_cruise_brakes_at_max_accel_without_reversing() -> None:
    p = RotorcraftParams()
    s = State(position=(0.0, 0.0, ALT), velocity=(p.max_speed_mps, 0.0, 0.0))
    states = fly(s, Command(velocity_xy=(0.0, 0.0), altitude=ALT, yaw=0.0), p, 15.0)
    vx = np.array([st_.velocity[0] for st_ in states])
    assert vx[0] == pytest.approx(p.max_speed_mps - paper.MAX_ACCEL_MPS2 * DT)
    assert np.all(np.diff(vx) <= 0) and vx.min() >= 0.0
    assert vx[-1] == pytest.approx(0.0, abs=1e-4)


def test_hover_is_a_fixed_point() -> None:
    p = RotorcraftParams()
    s0 = hover_state((3.0, 4.0, ALT), yaw=1.2)
    s = fly(s0, Command(velocity_xy=(0.0, 0.0), altitude=ALT), p, 2.0)[-1]
    np.testing.assert_array_equal(s.position, s0.position)
    np.testing.assert_array_equal(s.velocity, 0.0)
    assert (s.roll, s.pitch, s.yaw, s.yaw_rate) == (0.0, 0.0, 1.2, 0.0)


# ----------------------------------------------------------------- property: all limits


command_st = st.tuples(
    st.floats(-30.0, 30.0),  # vx, m/s (up to 5x the speed limit)
    st.floats(-30.0, 30.0),  # vy
    st.floats(-20.0, 80.0),  # altitude, m
    st.one_of(st.none(), st.floats(-10.0, 10.0)),  # yaw, rad, unwrapped on purpose
    st.integers(1, 40),  # steps held
)


@settings(max_examples=150, deadline=None)
@given(
    commands=st.lists(command_st, min_size=1, max_size=8),
    dt=st.floats(0.01, 0.1),
    speed=st.floats(0.5, 12.0),
    yaw0=st.floats(-math.pi, math.pi),
)
def test_limits_hold_for_any_command_sequence(commands, dt, speed, yaw0) -> None:
    p = RotorcraftParams(max_speed_mps=speed)
    s = hover_state((0.0, 0.0, ALT), yaw=yaw0)
    for vx, vy, alt, yaw, n in commands:
        c = Command(velocity_xy=(vx, vy), altitude=alt, yaw=yaw)
        for _ in range(n):
            new = step(s, c, p, dt)
            assert new.ground_speed <= p.max_speed_mps + EPS
            assert np.linalg.norm(horizontal_accel(s, new, dt)) <= p.max_accel_mps2 + EPS
            assert -p.descent_rate_max_mps - EPS <= new.velocity[2] <= p.climb_rate_max_mps + EPS
            assert abs(new.velocity[2] - s.velocity[2]) / dt <= p.max_vertical_accel_mps2 + EPS
            assert abs(new.yaw_rate) <= p.yaw_rate_max_rad_s + EPS
            assert wrap_angle(new.yaw - s.yaw) == pytest.approx(new.yaw_rate * dt, abs=1e-9)
            assert -math.pi <= new.yaw < math.pi
            assert abs(new.roll) <= p.max_tilt_rad and abs(new.pitch) <= p.max_tilt_rad
            # Constant acceleration over the step: displacement is the mean velocity * dt.
            np.testing.assert_allclose(
                new.position - s.position, 0.5 * (s.velocity + new.velocity) * dt, atol=1e-9
            )
            s = new


# ------------------------------------------------------------------------------ altitude


@pytest.mark.parametrize("z0", [0.0, 10.0, 22.86, 40.0, 80.0])
def test_altitude_hold_converges(z0: float) -> None:
    p = RotorcraftParams()
    states = fly(hover_state((0.0, 0.0, z0)), Command((0.0, 0.0), altitude=ALT), p, 60.0)
    z = np.array([s.position[2] for s in states])
    assert z[-1] == pytest.approx(ALT, abs=1e-3)
    assert abs(states[-1].velocity[2]) < 1e-3
    # Monotone approach, never past the target.
    if z0 < ALT:
        assert np.all(np.diff(z) >= -1e-12) and z.max() <= ALT + 1e-9
    elif z0 > ALT:
        assert np.all(np.diff(z) <= 1e-12) and z.min() >= ALT - 1e-9


def time_to_reach(z0: float, z1: float, p: RotorcraftParams) -> float:
    states = fly(hover_state((0.0, 0.0, z0)), Command((0.0, 0.0), altitude=z1), p, 120.0)
    z = np.array([s.position[2] for s in states])
    return DT * (1 + int(np.argmax(np.abs(z - z1) < 0.1)))


def test_climbs_faster_than_it_descends() -> None:
    p = RotorcraftParams()
    up, down = time_to_reach(0.0, 40.0, p), time_to_reach(40.0, 0.0, p)
    assert up < down
    # Far from the target each runs at its own rate limit (plus a few seconds of
    # acceleration and final approach).
    assert 40.0 / p.climb_rate_max_mps < up < 40.0 / p.climb_rate_max_mps + 5.0
    assert 40.0 / p.descent_rate_max_mps < down < 40.0 / p.descent_rate_max_mps + 5.0
    climb = fly(hover_state((0.0, 0.0, 0.0)), Command((0.0, 0.0), altitude=40.0), p, 5.0)
    assert climb[-1].velocity[2] == p.climb_rate_max_mps
    sink = fly(hover_state((0.0, 0.0, 40.0)), Command((0.0, 0.0), altitude=0.0), p, 5.0)
    assert sink[-1].velocity[2] == -p.descent_rate_max_mps


@settings(max_examples=60, deadline=None)
@given(
    z0=st.floats(0.0, 60.0),
    z1=st.floats(0.0, 60.0),
    gain=st.floats(0.1, 50.0),
    climb=st.floats(0.5, 8.0),
    descent=st.floats(0.5, 8.0),
    az=st.floats(0.5, 10.0),
    dt=st.floats(0.01, 0.1),
)
def test_altitude_never_overshoots(z0, z1, gain, climb, descent, az, dt) -> None:
    """The braking curve keeps a step toward a new altitude from overshooting at any gain."""
    p = RotorcraftParams(
        altitude_gain_per_s=gain,
        climb_rate_max_mps=climb,
        descent_rate_max_mps=descent,
        max_vertical_accel_mps2=az,
    )
    s = hover_state((0.0, 0.0, z0))
    c = Command((0.0, 0.0), altitude=z1)
    sign = math.copysign(1.0, z1 - z0)
    tol = 1e-9  # round-off only: the braking curve is solved for the discrete step
    for _ in range(round(60.0 / dt)):
        s = step(s, c, p, dt)
        assert sign * (s.position[2] - z1) <= tol


# ------------------------------------------------------------------------------- heading


def test_yaw_rate_limited_at_hover_and_commanded_yaw_followed() -> None:
    p = RotorcraftParams()
    c = Command((0.0, 0.0), altitude=ALT, yaw=2.0)
    states = fly(hover_state((0.0, 0.0, ALT), yaw=0.0), c, p, 10.0)
    yaw = np.array([s.yaw for s in states])
    rates = np.array([s.yaw_rate for s in states])
    turn_time = 2.0 / p.yaw_rate_max_rad_s
    turning = DT * np.arange(1, len(states) + 1) < turn_time - DT
    np.testing.assert_allclose(rates[turning], p.yaw_rate_max_rad_s)
    assert yaw[-1] == pytest.approx(2.0, abs=1e-12)
    assert rates[-1] == 0.0


@pytest.mark.parametrize(
    ("yaw0", "yaw_cmd", "direction"),
    [
        (3.0, -3.0, +1),  # the short way crosses +pi, turning left
        (-3.0, 3.0, -1),  # ... and back, turning right
        (0.1, -0.1, -1),
        (-2.0, 2.0 + 4 * math.pi, -1),  # command given unwrapped: still the short way
    ],
)
def test_yaw_wraps_the_short_way(yaw0: float, yaw_cmd: float, direction: int) -> None:
    p = RotorcraftParams()
    c = Command((0.0, 0.0), altitude=ALT, yaw=yaw_cmd)
    states = fly(hover_state((0.0, 0.0, ALT), yaw=yaw0), c, p, 5.0)
    moving = [s.yaw_rate for s in states if s.yaw_rate != 0.0]
    assert moving and all(math.copysign(1, r) == direction for r in moving)
    assert abs(wrap_angle(states[-1].yaw - yaw_cmd)) < 1e-12
    short = abs(wrap_angle(yaw_cmd - yaw0))
    assert len(moving) * DT * p.yaw_rate_max_rad_s == pytest.approx(
        short, abs=p.yaw_rate_max_rad_s * DT
    )


def test_yaw_none_keeps_heading_at_hover() -> None:
    p = RotorcraftParams()
    states = fly(hover_state((0.0, 0.0, ALT), yaw=-1.0), Command((0.5, 0.0), ALT), p, 5.0)
    assert all(s.yaw == -1.0 and s.yaw_rate == 0.0 for s in states)


@pytest.mark.parametrize("course", [math.pi / 2, -2.5, math.pi * 0.99, 0.0])
def test_forward_flight_heading_follows_course_not_command(course: float) -> None:
    p = RotorcraftParams()
    v = p.max_speed_mps
    c = Command((v * math.cos(course), v * math.sin(course)), altitude=ALT, yaw=course + 2.0)
    s = fly(hover_state((0.0, 0.0, ALT), yaw=course + 2.0), c, p, 20.0)[-1]
    assert abs(wrap_angle(s.yaw - course)) < 1e-6
    assert s.yaw_rate == pytest.approx(0.0, abs=1e-6)


def test_heading_blends_between_hover_and_forward_flight() -> None:
    p = RotorcraftParams(forward_flight_speed_mps=4.0)
    # At 3 m/s the blend weight is (3 - 2) / 2 = 0.5: heading halfway from yaw to course.
    c = Command((0.0, 3.0), altitude=ALT, yaw=0.0)  # course north, yaw east
    s = fly(hover_state((0.0, 0.0, ALT)), c, p, 30.0)[-1]
    assert s.yaw == pytest.approx(0.25 * math.pi, abs=1e-4)
    slow = fly(hover_state((0.0, 0.0, ALT)), Command((0.0, 1.9), ALT, yaw=0.0), p, 30.0)[-1]
    assert slow.yaw == pytest.approx(0.0, abs=1e-12)


# ------------------------------------------------------------------------------ attitude


def test_pitch_nose_down_at_8_8_deg_accelerating_forward() -> None:
    p = RotorcraftParams().with_speed(30 * paper.FT_M)  # 5 s of saturated acceleration
    c = Command((30.0, 0.0), altitude=ALT, yaw=0.0)
    s = fly(hover_state((0.0, 0.0, ALT)), c, p, 4.0)[-1]  # 8 attitude time constants
    assert s.pitch == pytest.approx(TILT_AT_LIMIT, abs=math.radians(0.02))
    assert s.roll == pytest.approx(0.0, abs=1e-12)
    # Nose down: the body x axis points below the horizon.
    assert s.R_world_body[2, 0] < 0


def test_braking_pitches_nose_up() -> None:
    p = RotorcraftParams()
    s = State(position=(0.0, 0.0, ALT), velocity=(p.max_speed_mps, 0.0, 0.0))
    s = fly(s, Command((0.0, 0.0), altitude=ALT, yaw=0.0), p, 2.0)[-1]
    assert s.pitch == pytest.approx(-TILT_AT_LIMIT, abs=math.radians(0.2))
    assert s.R_world_body[2, 0] > 0  # nose up


@pytest.mark.parametrize(("turn", "roll_sign"), [("left", -1), ("right", +1)])
def test_roll_toward_a_turn(turn: str, roll_sign: int) -> None:
    p = RotorcraftParams()
    v = p.max_speed_mps
    s = State(position=(0.0, 0.0, ALT), velocity=(v, 0.0, 0.0))  # flying east
    new_vy = v if turn == "left" else -v  # left of east is north
    s = fly(s, Command((v, new_vy), altitude=ALT), p, 1.0)[-1]
    assert math.copysign(1, s.roll) == roll_sign
    assert abs(s.roll) > math.radians(2)
    # The lift vector leans into the turn.
    assert math.copysign(1, (s.R_world_body @ [0, 0, 1])[1]) == math.copysign(1, new_vy)


@pytest.mark.parametrize("yaw", [0.0, 0.7, -2.0, math.pi - 0.1])
@pytest.mark.parametrize("direction", [0.0, 0.5 * math.pi, -0.9, math.pi, 2.5])
def test_body_z_tilts_toward_applied_acceleration(yaw: float, direction: float) -> None:
    # Heading held (forward-flight speed out of reach) and speed limit out of reach, so
    # the acceleration stays saturated and constant while the attitude lag settles.
    p = RotorcraftParams(
        max_speed_mps=50.0, forward_flight_speed_mps=200.0, airframe_max_speed_mps=50.0
    )
    c = Command((50 * math.cos(direction), 50 * math.sin(direction)), altitude=ALT, yaw=yaw)
    states = fly(hover_state((0.0, 0.0, ALT), yaw=yaw), c, p, 5.0)
    a = horizontal_accel(states[-2], states[-1], DT)
    z_body = rotation_world_body(states[-1].roll, states[-1].pitch, states[-1].yaw) @ [0, 0, 1]
    thrust = np.array([a[0], a[1], paper.GRAVITY_MPS2])
    np.testing.assert_allclose(z_body, thrust / np.linalg.norm(thrust), atol=1e-4)
    np.testing.assert_allclose(
        states[-1].R_world_body,
        rotation_world_body(states[-1].roll, states[-1].pitch, states[-1].yaw),
    )
    assert math.acos(z_body[2]) == pytest.approx(TILT_AT_LIMIT, abs=1e-4)


def test_attitude_lag_is_first_order() -> None:
    p = RotorcraftParams().with_speed(30 * paper.FT_M)
    c = Command((30.0, 0.0), altitude=ALT, yaw=0.0)
    states = fly(hover_state((0.0, 0.0, ALT)), c, p, 1.0)
    t = DT * np.arange(1, len(states) + 1)
    expected = TILT_AT_LIMIT * (1 - np.exp(-t / p.attitude_time_constant_s))
    np.testing.assert_allclose([s.pitch for s in states], expected, rtol=1e-9)


# ------------------------------------------------------------------ determinism, errors


def test_deterministic_bit_for_bit() -> None:
    p = RotorcraftParams()
    commands = [
        Command((5.0, -3.0), 30.0, 1.0),
        Command((-6.0, 0.2), 10.0, None),
        Command((0.0, 0.0), 22.0, -2.9),
    ]

    def run() -> list[State]:
        s = hover_state((1.0, 2.0, 5.0), yaw=0.4)
        out = []
        for c in commands:
            for _ in range(150):
                s = step(s, c, p, 0.03)
                out.append(s)
        return out

    a, b = run(), run()
    for x, y in zip(a, b, strict=True):
        assert x.position.tobytes() == y.position.tobytes()
        assert x.velocity.tobytes() == y.velocity.tobytes()
        assert (x.roll, x.pitch, x.yaw, x.yaw_rate) == (y.roll, y.pitch, y.yaw, y.yaw_rate)


def test_step_does_not_mutate_inputs() -> None:
    s = State(position=(1.0, 2.0, 3.0), velocity=(0.5, 0.0, 0.0), yaw=0.2)
    c = Command((4.0, 4.0), 10.0, 1.0)
    step(s, c, RotorcraftParams(), DT)
    np.testing.assert_array_equal(s.position, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(s.velocity, [0.5, 0.0, 0.0])
    np.testing.assert_array_equal(c.velocity_xy, [4.0, 4.0])


@pytest.mark.parametrize("dt", [0.0, -0.02, math.nan, math.inf])
def test_bad_dt_raises(dt: float) -> None:
    with pytest.raises(ValueError, match=r"dt must be a finite positive"):
        step(hover_state((0.0, 0.0, 0.0)), Command((0.0, 0.0), 0.0), RotorcraftParams(), dt)
