"""The vehicle link's message mapping: frames, float32 rounding, and a real pack/parse."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from swarmsearch.geometry.frames import (
    attitude_enu_to_ned,
    attitude_ned_to_enu,
    enu_to_ned,
    ned_to_enu,
    yaw_enu_to_ned,
)
from swarmsearch.vehicles.autopilot_link import (
    SETPOINT_TYPE_MASK_NO_YAW,
    command_from_setpoint,
    estimate_messages,
    roundtrip_command,
    roundtrip_estimate,
    setpoint_message,
    state_from_messages,
    time_boot_ms,
)
from swarmsearch.vehicles.state import Command, State


def _wire(msg):
    """Pack ``msg`` as MAVLink 2 bytes and parse it back, as the other end would."""
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    data = msg.pack(mav)
    parsed = mavlink.MAVLink(None).parse_buffer(data)
    assert parsed is not None and len(parsed) == 1
    return parsed[0]


def test_enu_ned_axes():
    # East 1, north 2, up 3 is north 2, east 1, down -3.
    assert enu_to_ned(np.array([1.0, 2.0, 3.0])).tolist() == [2.0, 1.0, -3.0]
    stack = np.arange(12.0).reshape(4, 3)
    assert np.array_equal(ned_to_enu(enu_to_ned(stack)), stack)


@pytest.mark.parametrize(
    ("yaw_enu", "yaw_ned"),
    [(0.0, math.pi / 2), (math.pi / 2, 0.0), (math.pi, -math.pi / 2), (-math.pi / 2, -math.pi)],
)
def test_heading_east_is_ninety_degrees_clockwise_from_north(yaw_enu, yaw_ned):
    assert yaw_enu_to_ned(yaw_enu) == pytest.approx(yaw_ned)


def test_attitude_conversion_matches_the_rotation_matrices():
    # R_ned_frd = T R_enu_flu F, with T swapping x/y and negating z and F = diag(1,-1,-1).
    from swarmsearch.geometry.frames import rotation_world_body

    T = np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, -1]])
    F = np.diag([1.0, -1, -1])
    rng = np.random.default_rng(3)
    for roll, pitch, yaw in rng.uniform(-1.2, 1.2, size=(20, 3)):
        r, p, y = attitude_enu_to_ned(roll, pitch, yaw)
        # The aerospace ZYX Euler matrix of (r, p, y) in NED/FRD:
        cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
        R_ned = np.array(
            [
                [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                [-sp, cp * sr, cp * cr],
            ]
        )
        assert np.allclose(R_ned, T @ rotation_world_body(roll, pitch, yaw) @ F)
        back = attitude_ned_to_enu(r, p, y)
        assert np.allclose(back, (roll, pitch, yaw))


def test_estimate_over_the_wire_equals_the_roundtrip():
    state = State(
        position=np.array([123.456789, -98.7654321, 30.48]),
        velocity=np.array([6.1, -0.3, 0.25]),
        roll=0.01,
        pitch=-0.05,
        yaw=2.9,
        yaw_rate=0.12,
    )
    lpn, att = estimate_messages(state, 12.34)
    assert lpn.time_boot_ms == att.time_boot_ms == 12340
    got = state_from_messages(_wire(lpn), _wire(att))
    want = roundtrip_estimate(state)
    for name in ("roll", "pitch", "yaw", "yaw_rate"):
        assert getattr(got, name) == getattr(want, name)
    assert np.array_equal(got.position, want.position)
    assert np.array_equal(got.velocity, want.velocity)
    # float32: within a few parts in 10^8 of the estimate, not equal to it.
    assert np.allclose(got.position, state.position, rtol=1e-7, atol=0)
    assert not np.array_equal(got.position, state.position)
    assert got.yaw == pytest.approx(2.9, abs=1e-6)
    assert lpn.x == pytest.approx(-98.7654321, abs=1e-4)  # north is our y
    assert lpn.z == pytest.approx(-30.48, abs=1e-5)  # down


@pytest.mark.parametrize("yaw", [None, -0.7])
def test_setpoint_over_the_wire_equals_the_roundtrip(yaw):
    cmd = Command(velocity_xy=np.array([5.2, -1.1]), altitude=30.48, yaw=yaw)
    msg = setpoint_message(cmd, 1.0, target_system=3)
    assert msg.target_system == 3 and msg.coordinate_frame == mavlink.MAV_FRAME_LOCAL_NED
    assert (msg.type_mask == SETPOINT_TYPE_MASK_NO_YAW) == (yaw is None)
    got = command_from_setpoint(_wire(msg))
    want = roundtrip_command(cmd)
    assert np.array_equal(got.velocity_xy, want.velocity_xy)
    assert got.altitude == want.altitude
    assert got.yaw == want.yaw
    assert np.allclose(got.velocity_xy, cmd.velocity_xy, atol=1e-6)
    assert msg.vx == pytest.approx(-1.1, abs=1e-6)  # north velocity is our y


def test_a_setpoint_in_another_frame_is_refused():
    cmd = Command(velocity_xy=np.zeros(2), altitude=10.0)
    msg = setpoint_message(cmd, 0.0, target_system=1)
    msg.coordinate_frame = mavlink.MAV_FRAME_BODY_NED
    with pytest.raises(ValueError, match="MAV_FRAME_LOCAL_NED"):
        command_from_setpoint(msg)
    msg = setpoint_message(cmd, 0.0, target_system=1)
    msg.type_mask = 0
    with pytest.raises(ValueError, match="type_mask"):
        command_from_setpoint(msg)


def test_time_boot_ms_is_whole_milliseconds():
    assert time_boot_ms(0.04 * 25) == 1000
    assert time_boot_ms(0.0) == 0


def test_the_short_roundtrip_gives_the_bits_of_the_field_path():
    # roundtrip_estimate takes a short way for speed; it must equal the message fields
    # and back bit for bit (signed zeros included), or results would change.
    import struct

    from swarmsearch.vehicles.autopilot_link import _roundtrip_estimate_by_fields

    rng = np.random.default_rng(7)
    specials = [0.0, -0.0, 1e-40, -3.4e38, np.pi, -np.pi]
    for k in range(300):
        vals = rng.normal(0.0, 10.0 ** rng.uniform(-3, 4), size=10)
        if k < len(specials):
            vals[:] = specials[k]
        s = State(vals[0:3], vals[3:6], roll=vals[6], pitch=vals[7], yaw=vals[8], yaw_rate=vals[9])
        a, b = roundtrip_estimate(s), _roundtrip_estimate_by_fields(s)
        assert a.position.tobytes() == b.position.tobytes()
        assert a.velocity.tobytes() == b.velocity.tobytes()
        for name in ("roll", "pitch", "yaw", "yaw_rate"):
            assert struct.pack("d", getattr(a, name)) == struct.pack("d", getattr(b, name)), name
