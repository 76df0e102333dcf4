"""Guidance: turn a goal (an aimpoint to view, an orbit) into a velocity command.

The paper's aircraft "flies toward this point until the mapping algorithm selects
another aimpoint", and "will travel outside the search area if it positions the
sensor in a way to view the desired aim point". With a forward-looking, nose-mounted
scanner that sees the ground ``view_range_m`` ahead, viewing a point means standing
off at that distance and facing it (:func:`swarmsearch.planning.aimpoint.viewing_pose`);
an aircraft already closer than the view range is sent *outward*, then turns back to
face the aimpoint: the "circling outward" pattern of Fig. 14. This module turns such
a goal into a velocity command.

All functions are pure, on floats and small arrays, and cheap: they run at the
dynamics rate for every aircraft.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsearch.paper import MAX_ACCEL_MPS2
from swarmsearch.validate import positive


@dataclass(frozen=True)
class GuidanceParams:
    """Parameters of the goal-to-velocity guidance.

    Attributes
    ----------
    braking_accel_mps2 : float
        Deceleration assumed when slowing for a goal, m/s^2; below the vehicle's limit
        (Table 1: 1.524 m/s^2) so the aircraft arrives without overshoot.
    arrive_radius_m : float
        Within this distance of a goal the aircraft holds position, metres.
    response_time_s : float
        How long the vehicle takes to respond to a new velocity command, seconds (its
        first-order velocity time constant; used for stopping distances).
    loiter_radius_m : float
        Radius of the LOITER orbit, metres.
    loiter_speed_mps : float
        Upper bound on the LOITER orbit speed, m/s.
    """

    braking_accel_mps2: float = 0.8 * MAX_ACCEL_MPS2
    arrive_radius_m: float = 2.0
    response_time_s: float = 1.0
    loiter_radius_m: float = 40.0
    loiter_speed_mps: float = 4.0

    def __post_init__(self) -> None:
        positive(
            self,
            "braking_accel_mps2",
            "arrive_radius_m",
            "response_time_s",
            "loiter_radius_m",
            "loiter_speed_mps",
        )


def approach_velocity(
    position_xy: ArrayLike,
    goal_xy: ArrayLike,
    speed_mps: float,
    *,
    braking_accel_mps2: float,
    arrive_radius_m: float,
) -> NDArray[np.float64]:
    """Velocity command toward a goal: full speed, then a braking profile v = sqrt(2 a d).

    Returns shape (2,), m/s; zero inside ``arrive_radius_m``.

    >>> approach_velocity([0, 0], [100, 0], 5.0, braking_accel_mps2=1.0, arrive_radius_m=1.0)
    array([5., 0.])
    """
    p = np.asarray(position_xy, dtype=float)
    g = np.asarray(goal_xy, dtype=float)
    d = g - p
    dist = math.hypot(d[0], d[1])
    if dist <= arrive_radius_m:
        return np.zeros(2)
    v = min(speed_mps, math.sqrt(2.0 * braking_accel_mps2 * (dist - arrive_radius_m)))
    return d * (v / dist)


def orbit_velocity(
    position_xy: ArrayLike,
    center_xy: ArrayLike,
    radius_m: float,
    speed_mps: float,
    *,
    gain_per_s: float = 0.2,
) -> NDArray[np.float64]:
    """Velocity command for a counterclockwise circular orbit (the LOITER pattern).

    The tangential component flies the circle; a radial component proportional to the
    radius error pulls the aircraft onto it. Returns shape (2,), norm <= ``speed_mps``.

    >>> v = orbit_velocity([10.0, 0.0], [0.0, 0.0], 10.0, 3.0)
    >>> [round(float(x), 6) + 0.0 for x in v]   # + 0.0 folds -0.0 into 0.0
    [0.0, 3.0]
    """
    p = np.asarray(position_xy, dtype=float)
    c = np.asarray(center_xy, dtype=float)
    r = p - c
    dist = math.hypot(r[0], r[1])
    if dist < 1e-6:
        return np.array([speed_mps, 0.0])
    radial = r / dist
    tangent = np.array([-radial[1], radial[0]])
    v = tangent * speed_mps - radial * (gain_per_s * (dist - radius_m))
    n = math.hypot(v[0], v[1])
    return v * (speed_mps / n) if n > speed_mps else v
