"""How fast a search path may be flown at each waypoint: slow at corners, fast between.

The paper's loop is flown at one speed all round (``SearchParams.loop_speed_mps``,
4 m/s): at the airframe's 5 ft/s^2 an aircraft turns on a radius v^2 / a, so a house's
90-degree corners 10 m apart need about 4 m/s to stay near the loop. A city block's
sides are 100 m long, and flying all of them at the corner speed wastes most of the
time. :func:`waypoint_speeds` gives each waypoint of a path the speed it may be passed
at, from the turn there and from what must be braked for later:

- a turn by theta at speed v changes the velocity by 2 v sin(theta / 2); the loop
  speed at a right angle changes it by sqrt(2) v_loop, and that change is held for
  every other turn: v_turn = v_loop sin(45 deg) / sin(theta / 2), never below the loop
  speed (a 180-degree reversal of the inner passes is flown at the loop speed as
  before, not slower) and never above the straight speed;
- a backward pass caps each waypoint so the next ones can be met at the guidance's
  braking deceleration: V_k = min(v_turn_k, sqrt(V_{k+1}^2 + 2 a s_k)), s_k the leg
  from waypoint k to k + 1; the first waypoint (where the flight onto the path turns,
  by an angle the path does not know) and the last (the approach rule then brakes
  into it, as before) at the loop speed.

Between waypoints the aircraft flies at ``sqrt(V_k^2 + 2 a d)`` (d: its distance to
the waypoint less the radius at which the waypoint counts as reached, and less the
distance flown in the vehicle's response time, since its velocity lags the command),
capped by the straight speed (:func:`speed_toward`). That is the standard trapezoidal profile of a
path follower (a forward pass for acceleration is not needed: the vehicle's own
acceleration limit does it).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["speed_toward", "waypoint_speeds"]

_SIN_45 = math.sin(math.radians(45.0))


def waypoint_speeds(
    path: ArrayLike, *, loop_mps: float, straight_mps: float, braking_accel_mps2: float
) -> NDArray[np.float64]:
    """The speed each waypoint of ``path`` may be passed at, m/s, shape (K,).

    Parameters
    ----------
    path : array_like of shape (K, 2)
        Waypoints, metres (consecutive duplicates allowed: a closed loop's start and
        end, or inner passes that begin where the loop ends).
    loop_mps : float
        The speed a right-angle corner is turned at (the paper's loop speed), m/s.
    straight_mps : float
        The speed between corners (the mapping speed), m/s; at least ``loop_mps``.
    braking_accel_mps2 : float
        Deceleration the profile brakes at, m/s^2 (> 0).

    Examples
    --------
    The start, a right-angle corner and the end at the loop speed, a straight point
    before the corner at the straight speed:

    >>> waypoint_speeds([[0, 0], [50, 0], [100, 0], [100, 100]], loop_mps=4.0,
    ...                 straight_mps=6.0, braking_accel_mps2=1.2).round(2).tolist()
    [4.0, 6.0, 4.0, 4.0]
    """
    p = np.asarray(path, dtype=float).reshape(-1, 2)
    if not (0 < loop_mps <= straight_mps and braking_accel_mps2 > 0):
        raise ValueError(
            "waypoint_speeds: expected 0 < loop_mps <= straight_mps and a positive "
            f"braking deceleration, got {loop_mps}, {straight_mps}, {braking_accel_mps2}"
        )
    k = len(p)
    turn = np.full(k, straight_mps)
    legs = np.hypot(*np.diff(p, axis=0).T) if k > 1 else np.zeros(0)
    # The turn at each inner waypoint, between the last leg into it and the next leg
    # out of it that have a length (a zero-length leg has no direction).
    for i in range(1, k - 1):
        back = next((j for j in range(i - 1, -1, -1) if legs[j] > 1e-9), None)
        ahead = next((j for j in range(i, k - 1) if legs[j] > 1e-9), None)
        if back is None or ahead is None:
            continue
        u = (p[back + 1] - p[back]) / legs[back]
        w = (p[ahead + 1] - p[ahead]) / legs[ahead]
        half = 0.5 * math.acos(max(-1.0, min(1.0, float(u @ w))))
        if half > 1e-6:
            turn[i] = min(straight_mps, max(loop_mps, loop_mps * _SIN_45 / math.sin(half)))
    if k:
        # The first waypoint is where the approach turns onto the path (by an angle
        # the path does not know): a corner. The last is braked into by the approach
        # rule (guidance's approach_velocity), as before; up to it, the loop speed.
        turn[0] = turn[-1] = loop_mps
    v = turn.copy()
    for i in range(k - 2, -1, -1):
        v[i] = min(turn[i], math.sqrt(v[i + 1] ** 2 + 2.0 * braking_accel_mps2 * legs[i]))
    return v


def speed_toward(
    waypoint_mps: float,
    distance_m: float,
    *,
    radius_m: float,
    straight_mps: float,
    braking_accel_mps2: float,
    lead_m: float = 0.0,
) -> float:
    """The speed to fly at ``distance_m`` from a waypoint that may be passed at
    ``waypoint_mps``, m/s: ``sqrt(v^2 + 2 a (d - radius - lead))``, capped by
    ``straight_mps``. The waypoint counts as reached at ``radius_m``; ``lead_m`` is
    how far the aircraft flies before its velocity follows a new command (its response
    time at the straight speed): braking that much sooner is what makes the lagging
    vehicle, and not only its command, arrive at the waypoint's speed.

    >>> speed_toward(4.0, 4.0, radius_m=4.0, straight_mps=6.0, braking_accel_mps2=1.2)
    4.0
    >>> speed_toward(4.0, 50.0, radius_m=4.0, straight_mps=6.0, braking_accel_mps2=1.2)
    6.0
    """
    d = max(0.0, distance_m - radius_m - lead_m)
    return min(straight_mps, math.sqrt(waypoint_mps * waypoint_mps + 2.0 * braking_accel_mps2 * d))
