"""The vehicle link in the autopilot convention: MAVLink common, local NED, float32.

An agent talks to its vehicle the way a companion computer talks to a PX4 or
ArduPilot autopilot (MAVLink common message set):

- autopilot -> agent: ``HEARTBEAT``, ``LOCAL_POSITION_NED`` (position and velocity)
  and ``ATTITUDE`` (roll, pitch, yaw and their rates), carrying the vehicle's
  *navigation estimate*, never the truth;
- agent -> autopilot: ``HEARTBEAT`` and ``SET_POSITION_TARGET_LOCAL_NED`` (horizontal
  velocity, altitude as ``z`` position, optionally a heading), in ``MAV_FRAME_LOCAL_NED``.

This module is the one place that maps our records (:class:`~swarmsearch.vehicles.state.State`
and :class:`~swarmsearch.vehicles.state.Command`, world ENU, body FLU) to those messages
and back; the frame conversions are :mod:`swarmsearch.geometry.frames`. Every field of
these messages is a float32, so what an agent gets is the estimate rounded to float32
after the conversion: :func:`roundtrip_estimate` and :func:`roundtrip_command` give
exactly that without packing bytes, and the in-process loop uses them so that a run
and a flight of separate processes see the same numbers (the lockstep equality).

Timestamps: ``time_boot_ms`` is the simulated time in whole milliseconds (uint32).
"""

from __future__ import annotations

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from swarmsearch.geometry.frames import (
    attitude_enu_to_ned,
    attitude_ned_to_enu,
    enu_to_ned,
    ned_to_enu,
    yaw_enu_to_ned,
    yaw_ned_to_enu,
)
from swarmsearch.vehicles.state import Command, State

__all__ = [
    "MAX_AIRCRAFT_ID",
    "SETPOINT_TYPE_MASK",
    "SETPOINT_TYPE_MASK_NO_YAW",
    "command_from_setpoint",
    "estimate_messages",
    "roundtrip_command",
    "roundtrip_estimate",
    "setpoint_message",
    "state_from_messages",
    "time_boot_ms",
]

MAX_AIRCRAFT_ID = 253
"""Largest aircraft id an autopilot link takes: system id ``id + 1`` must be 1-254
(0 is MAVLink's broadcast id, 255 the usual ground station's)."""

_T = mavlink
SETPOINT_TYPE_MASK = (
    _T.POSITION_TARGET_TYPEMASK_X_IGNORE
    | _T.POSITION_TARGET_TYPEMASK_Y_IGNORE
    | _T.POSITION_TARGET_TYPEMASK_VZ_IGNORE
    | _T.POSITION_TARGET_TYPEMASK_AX_IGNORE
    | _T.POSITION_TARGET_TYPEMASK_AY_IGNORE
    | _T.POSITION_TARGET_TYPEMASK_AZ_IGNORE
    | _T.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
)
"""``type_mask`` of a setpoint: use vx, vy (horizontal velocity), z (altitude) and yaw."""

SETPOINT_TYPE_MASK_NO_YAW = SETPOINT_TYPE_MASK | _T.POSITION_TARGET_TYPEMASK_YAW_IGNORE
"""``type_mask`` of a setpoint that keeps the current heading (``Command.yaw is None``)."""


def _f32(x: float) -> float:
    """``x`` rounded to the nearest float32, as MAVLink packs a ``float`` field."""
    return float(np.float32(x))


def time_boot_ms(t_s: float) -> int:
    """Simulated time ``t_s`` (s) as MAVLink's ``time_boot_ms`` (uint32, whole ms)."""
    return int(round(t_s * 1000.0)) % (1 << 32)


# -- the estimate: autopilot -> agent ------------------------------------------------------
def _estimate_fields(state: State) -> tuple[list[float], list[float]]:
    """The float32 fields of LOCAL_POSITION_NED (x..vz) and ATTITUDE (roll..yawspeed)."""
    p = enu_to_ned(state.position)
    v = enu_to_ned(state.velocity)
    roll, pitch, yaw = attitude_enu_to_ned(state.roll, state.pitch, state.yaw)
    lpn = [_f32(x) for x in (*p, *v)]
    # Body rates: roll and pitch rates are not in the state (the model's attitude is
    # quasi-static), the yaw rate flips with the axis.
    att = [_f32(x) for x in (roll, pitch, yaw, 0.0, 0.0, -state.yaw_rate)]
    return lpn, att


def _state_from_fields(lpn: list[float], att: list[float]) -> State:
    roll, pitch, yaw = attitude_ned_to_enu(att[0], att[1], att[2])
    return State(
        position=ned_to_enu(np.array(lpn[0:3], dtype=np.float64)),
        velocity=ned_to_enu(np.array(lpn[3:6], dtype=np.float64)),
        roll=roll,
        pitch=pitch,
        yaw=yaw,
        yaw_rate=-float(att[5]),
    )


def estimate_messages(
    state: State, t_s: float
) -> tuple[mavlink.MAVLink_local_position_ned_message, mavlink.MAVLink_attitude_message]:
    """LOCAL_POSITION_NED and ATTITUDE for the navigation estimate ``state`` at ``t_s``."""
    lpn, att = _estimate_fields(state)
    ms = time_boot_ms(t_s)
    return (
        mavlink.MAVLink_local_position_ned_message(ms, *lpn),
        mavlink.MAVLink_attitude_message(ms, *att),
    )


def state_from_messages(lpn: object, att: object) -> State:
    """The estimate an agent reads from a LOCAL_POSITION_NED and an ATTITUDE message."""
    return _state_from_fields(
        [lpn.x, lpn.y, lpn.z, lpn.vx, lpn.vy, lpn.vz],  # type: ignore[attr-defined]
        [
            att.roll,  # type: ignore[attr-defined]
            att.pitch,  # type: ignore[attr-defined]
            att.yaw,  # type: ignore[attr-defined]
            att.rollspeed,  # type: ignore[attr-defined]
            att.pitchspeed,  # type: ignore[attr-defined]
            att.yawspeed,  # type: ignore[attr-defined]
        ],
    )


def roundtrip_estimate(state: State) -> State:
    """What the agent reads when the autopilot sends ``state``: float32 after conversion.

    Equal, field for field, to ``state_from_messages(*estimate_messages(state, t))``
    after packing and parsing (a test checks it).
    """
    # The simulator calls this for every aircraft at 25 Hz, so it takes the short way
    # to the same bits: swapping axes and negating are exact and float32 rounding is
    # symmetric (-f32(-x) == f32(x)), so every field but the heading comes back as its
    # own float32 rounding; the heading goes through the NED convention and back. A
    # test checks it against the field-by-field path on random states.
    pv = np.concatenate((state.position, state.velocity)).astype(np.float32).astype(np.float64)
    yaw_ned = _f32(yaw_enu_to_ned(state.yaw))
    return State(
        position=pv[:3],
        velocity=pv[3:],
        roll=_f32(state.roll),
        pitch=_f32(state.pitch),
        yaw=yaw_ned_to_enu(yaw_ned),
        yaw_rate=_f32(state.yaw_rate),
    )


def _roundtrip_estimate_by_fields(state: State) -> State:
    """:func:`roundtrip_estimate` the long way: the message fields and back (for tests)."""
    lpn, att = _estimate_fields(state)
    return _state_from_fields(lpn, att)


# -- the setpoint: agent -> autopilot ------------------------------------------------------
def _setpoint_fields(command: Command) -> tuple[float, float, float, float | None]:
    """(vx_north, vy_east, z_down, yaw_ned or None), each rounded to float32."""
    v = command.velocity_xy
    yaw = None if command.yaw is None else _f32(yaw_enu_to_ned(command.yaw))
    return _f32(v[1]), _f32(v[0]), _f32(-command.altitude), yaw


def _command_from_fields(vn: float, ve: float, z: float, yaw: float | None) -> Command:
    return Command(
        velocity_xy=np.array([ve, vn], dtype=np.float64),
        altitude=-float(z),
        yaw=None if yaw is None else yaw_ned_to_enu(yaw),
    )


def setpoint_message(
    command: Command, t_s: float, *, target_system: int, target_component: int = 1
) -> mavlink.MAVLink_set_position_target_local_ned_message:
    """SET_POSITION_TARGET_LOCAL_NED for ``command`` at ``t_s`` (velocity, altitude, yaw)."""
    vn, ve, z, yaw = _setpoint_fields(command)
    return mavlink.MAVLink_set_position_target_local_ned_message(
        time_boot_ms(t_s),
        target_system,
        target_component,
        mavlink.MAV_FRAME_LOCAL_NED,
        SETPOINT_TYPE_MASK if yaw is not None else SETPOINT_TYPE_MASK_NO_YAW,
        0.0,
        0.0,
        z,
        vn,
        ve,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0 if yaw is None else yaw,
        0.0,
    )


def command_from_setpoint(msg: object) -> Command:
    """The command a SET_POSITION_TARGET_LOCAL_NED asks for (raises ValueError if unusable).

    Only the combination :func:`setpoint_message` sends is understood: frame
    ``MAV_FRAME_LOCAL_NED``, horizontal velocity and ``z`` used, vertical velocity and
    accelerations ignored.
    """
    frame = msg.coordinate_frame  # type: ignore[attr-defined]
    mask = msg.type_mask  # type: ignore[attr-defined]
    if frame != mavlink.MAV_FRAME_LOCAL_NED:
        raise ValueError(f"setpoint: expected MAV_FRAME_LOCAL_NED (1), got frame {frame}")
    if mask not in (SETPOINT_TYPE_MASK, SETPOINT_TYPE_MASK_NO_YAW):
        raise ValueError(f"setpoint: unsupported type_mask {mask:#06x}")
    yaw = None if mask == SETPOINT_TYPE_MASK_NO_YAW else float(msg.yaw)  # type: ignore[attr-defined]
    return _command_from_fields(
        float(msg.vx),  # type: ignore[attr-defined]
        float(msg.vy),  # type: ignore[attr-defined]
        float(msg.z),  # type: ignore[attr-defined]
        yaw,
    )


def roundtrip_command(command: Command) -> Command:
    """What the autopilot reads when the agent sends ``command`` (float32, converted)."""
    return _command_from_fields(*_setpoint_fields(command))
