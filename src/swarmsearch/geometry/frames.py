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
