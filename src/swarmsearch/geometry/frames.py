"""Rotations between frames: world ENU (x east, y north, z up) and body FLU (REP 103).

Attitude is (roll, pitch, yaw), applied as R_world_body = Rz(yaw) @ Ry(pitch) @ Rx(roll).
In FLU a positive pitch turns the nose *down* (x towards -z) and a positive roll lowers
the right side. Yaw (heading) is counterclockwise from east.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray


def wrap_angle(angle_rad: float | NDArray[np.float64]) -> float | NDArray[np.float64]:
    """Wrap an angle to [-pi, pi).

    >>> round(wrap_angle(3 * math.pi / 2), 6)
    -1.570796
    """
    w = (angle_rad + math.pi) % (2 * math.pi) - math.pi
    # A tiny negative (angle + pi) makes the modulo round up to exactly 2 pi, giving pi:
    # fold that value back so the result really lies in [-pi, pi).
    if isinstance(w, np.ndarray):
        return np.where(w >= math.pi, w - 2 * math.pi, w)
    return w - 2 * math.pi if w >= math.pi else w


def rot_x(angle_rad: float) -> NDArray[np.float64]:
    """Rotation about x by ``angle_rad``, shape (3, 3)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle_rad: float) -> NDArray[np.float64]:
    """Rotation about y by ``angle_rad``, shape (3, 3)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle_rad: float) -> NDArray[np.float64]:
    """Rotation about z by ``angle_rad``, shape (3, 3)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_world_body(roll_rad: float, pitch_rad: float, yaw_rad: float) -> NDArray[np.float64]:
    """R_world_body for an attitude (roll, pitch, yaw), shape (3, 3).

    Maps body-frame vectors into the world frame: ``v_world = R @ v_body``.

    >>> R = rotation_world_body(0.0, math.radians(10), 0.0)
    >>> bool((R @ np.array([1.0, 0.0, 0.0]))[2] < 0)   # positive pitch: nose down
    True
    """
    return rot_z(yaw_rad) @ rot_y(pitch_rad) @ rot_x(roll_rad)


# ---------------------------------------------------------------------------------------
# ENU <-> NED: the one place the autopilot convention's frame is converted (MAVLink's
# LOCAL_NED is x north, y east, z down; heading clockwise from north). Both directions
# are their own inverse: swapping x and y and negating z, and yaw -> pi/2 - yaw.
# ---------------------------------------------------------------------------------------
def enu_to_ned(v_enu: NDArray[np.float64]) -> NDArray[np.float64]:
    """A vector (or stack of vectors, shape (..., 3)) from world ENU to local NED.

    >>> enu_to_ned(np.array([1.0, 2.0, 3.0])).tolist()
    [2.0, 1.0, -3.0]
    """
    v = np.asarray(v_enu, dtype=np.float64)
    return np.stack([v[..., 1], v[..., 0], -v[..., 2]], axis=-1)


def ned_to_enu(v_ned: NDArray[np.float64]) -> NDArray[np.float64]:
    """A vector (or stack, shape (..., 3)) from local NED to world ENU (the inverse).

    >>> ned_to_enu(enu_to_ned(np.array([1.0, 2.0, 3.0]))).tolist()
    [1.0, 2.0, 3.0]
    """
    return enu_to_ned(v_ned)


def yaw_enu_to_ned(yaw_enu_rad: float) -> float:
    """Heading counterclockwise from east -> clockwise from north, wrapped to [-pi, pi).

    >>> round(yaw_enu_to_ned(0.0), 6), round(yaw_enu_to_ned(math.pi / 2), 6)
    (1.570796, 0.0)
    """
    return float(wrap_angle(math.pi / 2 - yaw_enu_rad))


def yaw_ned_to_enu(yaw_ned_rad: float) -> float:
    """Heading clockwise from north -> counterclockwise from east (the inverse)."""
    return float(wrap_angle(math.pi / 2 - yaw_ned_rad))


def attitude_enu_to_ned(roll_rad: float, pitch_rad: float, yaw_rad: float) -> tuple:
    """Attitude (roll, pitch, yaw) of body FLU in ENU -> of body FRD in NED, rad.

    Roll keeps its sign (both lower the right side for a positive roll), pitch flips
    (ours is positive nose down, the aerospace convention positive nose up) and the
    heading goes to clockwise from north. Body rates convert the same way (the yaw
    rate just flips sign). Its own inverse is :func:`attitude_ned_to_enu`.

    >>> [round(a, 6) for a in attitude_enu_to_ned(0.1, 0.2, 0.0)]
    [0.1, -0.2, 1.570796]
    """
    return float(roll_rad), -float(pitch_rad), yaw_enu_to_ned(yaw_rad)


def attitude_ned_to_enu(roll_rad: float, pitch_rad: float, yaw_rad: float) -> tuple:
    """Attitude of body FRD in NED -> of body FLU in ENU, rad (see :func:`attitude_enu_to_ned`)."""
    return float(roll_rad), -float(pitch_rad), yaw_ned_to_enu(yaw_rad)
