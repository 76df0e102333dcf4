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

from swarmsearch.paper import MAP_RESOLUTION_M, MAX_ACCEL_MPS2
from swarmsearch.validate import nonnegative, one_of, positive

VIEWPOINT_RULES = ("nearest", "coverage")
"""Where MAP stands to view an aimpoint: ``nearest`` (the nearest stand-off with a
clear line of sight to it) or ``coverage`` (the nearest of those that see nearly the
most of the unobserved pocket round it;
:func:`~swarmsearch.planning.viewpoint.choose_viewpoint`)."""

MAPPING_GUIDANCE = ("stop", "pass")
"""How MAP flies to a stand-off: ``stop`` (the paper's: arrive and hold until the
planner chooses another aimpoint) or ``pass`` (fly through it at speed; see
:class:`PassThrough`)."""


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
    mapping : str
        MAP's approach to a stand-off, one of :data:`MAPPING_GUIDANCE`. Default
        ``"stop"``, the paper's.
    viewpoint : str
        Where MAP stands, one of :data:`VIEWPOINT_RULES`. Default ``"nearest"``.
    pocket_radius_m : float
        With ``viewpoint = "coverage"``: radius of the pocket round the aimpoint
        whose unobserved cells a stand-off is scored by, m. Default 4 map cells.
    pass_s : float
        With ``mapping = "pass"``: how long the aircraft keeps its speed beyond the
        stand-off before it turns back to hold there, s. Default 1.5 s: a plan update
        (at most 1 Hz) falls in it, so an aimpoint the pass has seen is replaced
        before the aircraft slows.
    give_way_m : float
        An aircraft with nothing to fly (waiting in SELECT_NEXT or FIND_BLDGS, or in
        LOITER) moves out of the way of each teammate that is mapping or searching
        within this distance of it, m (:func:`give_way_velocity`): straight away from
        it, or off its track when ahead of it. 0 (default): it holds still (orbits in
        LOITER), the paper's.
        Two separations (45.72 m) let a busy aircraft pass between two that wait.
    give_way_speed_mps : float
        The speed it moves away at when a busy teammate is right beside it, m/s.
    """

    braking_accel_mps2: float = 0.8 * MAX_ACCEL_MPS2
    arrive_radius_m: float = 2.0
    response_time_s: float = 1.0
    loiter_radius_m: float = 40.0
    loiter_speed_mps: float = 4.0
    mapping: str = "stop"
    pass_s: float = 1.5
    viewpoint: str = "nearest"
    pocket_radius_m: float = 4 * MAP_RESOLUTION_M
    give_way_m: float = 0.0
    give_way_speed_mps: float = 2.0

    def __post_init__(self) -> None:
        positive(
            self,
            "braking_accel_mps2",
            "arrive_radius_m",
            "response_time_s",
            "loiter_radius_m",
            "loiter_speed_mps",
            "pass_s",
            "pocket_radius_m",
            "give_way_speed_mps",
        )
        nonnegative(self, "give_way_m")
        one_of(self, "mapping", MAPPING_GUIDANCE)
        one_of(self, "viewpoint", VIEWPOINT_RULES)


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


def give_way_velocity(
    position_xy: ArrayLike,
    busy_xy: ArrayLike,
    radius_m: float,
    speed_mps: float,
    busy_velocity: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Velocity (2,) m/s of a waiting aircraft out of the way of busy ones.

    Each busy aircraft at ``busy_xy`` (K, 2) m within ``radius_m`` pushes it, the more
    the closer (weight ``1 - d / radius_m``); the sum, capped at 1, is scaled by
    ``speed_mps``. Zero with nobody within the radius (the paper's hold). Why: the
    separation rule is symmetric, so two aircraft holding still less than two
    separations apart close the gap between them to a third that has to pass (a
    four-aircraft run on mckenna: one searching aircraft held 167 s between two that
    waited for it to finish).

    Without ``busy_velocity`` each push points straight away from the busy aircraft.
    With it ((K, 2) m/s, their last reported velocities), a waiting aircraft *ahead* of
    a moving one (in the half-plane its velocity points into) steps off its track
    instead: the push is the part of the away direction across that velocity (to the
    right of the track when dead ahead). Straight away, it moves along the very path the
    busy one wants and, held a separation ahead of it, herds it at its own crawl (8
    aircraft, 30 ft/s, seed 1: a searching aircraft followed a waiting one at 0.8 m/s
    for 60 s, until both tries of its search waypoint timed out unreached).

    >>> give_way_velocity([0, 0], [[10, 0]], 40.0, 2.0).round(3).tolist()
    [-1.5, 0.0]
    >>> give_way_velocity([0, 0], [[50, 0]], 40.0, 2.0).tolist()
    [0.0, 0.0]
    >>> give_way_velocity([0, 0], [[-10, 0]], 40.0, 2.0, [[1, 0]]).round(3).tolist()
    [0.0, -1.5]
    """
    p = np.asarray(position_xy, dtype=float)
    q = np.asarray(busy_xy, dtype=float).reshape(-1, 2)
    u = None if busy_velocity is None else np.asarray(busy_velocity, dtype=float).reshape(-1, 2)
    push = np.zeros(2)
    for k, d in enumerate(p - q):
        n = math.hypot(d[0], d[1])
        if not 1e-9 < n < radius_m:
            continue
        away = d / n
        if u is not None:
            un = math.hypot(u[k, 0], u[k, 1])
            if un > _MOVING_MPS and away @ u[k] > 0.0:  # ahead of it: off its track
                along = u[k] / un
                across = away - (away @ along) * along
                m = math.hypot(across[0], across[1])
                away = across / m if m > 1e-6 else np.array([along[1], -along[0]])
        push += away * (1.0 - n / radius_m)
    norm = math.hypot(push[0], push[1])
    return push * (speed_mps * min(1.0, norm) / norm) if norm > 1e-12 else np.zeros(2)


_MOVING_MPS = 0.1
"""A busy aircraft reported slower than this, m/s, has no track to step off."""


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


class PassThrough:
    """MAP's ``pass`` guidance: fly through each stand-off at speed, come back if needed.

    A forward-looking pushbroom (the LD-MRS: four layers over 3.2 degrees, pitched
    down) sees the ground in a band a few metres deep at its view range. An aircraft
    that brakes to a hold at the stand-off (``stop``, the paper's) sees that same band
    while it waits for the planner, and it slows for each aimpoint. One that flies
    through the stand-off at speed sweeps the band over the aimpoint as it crosses the
    view range; the next plan update (at most a second later) replaces an aimpoint so
    seen, and the aircraft turns for the next one without having stopped.

    Three phases per goal:

    1. *approach*: full speed toward the stand-off, no braking;
    2. *through*: once it is crossed (within ``arrive_radius_m``; or, within
       :attr:`CATCH_M`, the stand-off falls behind the aircraft's velocity or the
       aircraft is inside the aimpoint's view range), the crossing's velocity is held
       for ``pass_s``;
    3. *back*: the paper's approach (:func:`approach_velocity`) to the stand-off,
       braking and holding there, for an aimpoint the pass did not see (a pocket the
       band crossed too fast, or saw only from the stand-off itself).

    A new goal (an aimpoint more than ``same_goal_m`` from the last) starts again at
    the approach. The state is the aircraft's own (one per MAP handler).

    Parameters
    ----------
    params : GuidanceParams
        ``braking_accel_mps2``, ``arrive_radius_m`` and ``pass_s`` are read.
    same_goal_m : float
        An aimpoint this close to the previous one is the same goal, m (the planner's
        place radius: an unobserved region's node moves as it shrinks).
    """

    CATCH_M = 10.0
    """The stand-off counts as crossed only within this distance, m (an aircraft
    flying away from a far stand-off has not passed it)."""

    def __init__(self, params: GuidanceParams, same_goal_m: float) -> None:
        self.params = params
        self.same_goal_m = float(same_goal_m)
        self.phase = "approach"
        self._aim: tuple[float, float] | None = None
        self._through_until = -math.inf
        self._through_v = np.zeros(2)

    def velocity(
        self,
        t: float,
        position_xy: NDArray[np.float64],
        velocity_xy: NDArray[np.float64],
        stand_off_xy: NDArray[np.float64],
        aim_xy: NDArray[np.float64],
        speed_mps: float,
    ) -> NDArray[np.float64]:
        """Velocity command (2,) m/s at time ``t`` (s), from the estimated position and
        velocity (2,) toward ``stand_off_xy`` (2,) for viewing ``aim_xy`` (2,), all m."""
        ax, ay = float(aim_xy[0]), float(aim_xy[1])
        if self._aim is None or math.hypot(ax - self._aim[0], ay - self._aim[1]) > self.same_goal_m:
            self.phase = "approach"
        self._aim = (ax, ay)
        prm = self.params
        d = np.asarray(stand_off_xy, dtype=float) - np.asarray(position_xy, dtype=float)
        dist = math.hypot(d[0], d[1])
        if self.phase == "approach":
            # Crossed: at the stand-off, past it along the track, or at the view range
            # (the stand-off is re-chosen as the nearest clear one at every plan, so
            # it can keep a few metres ahead of an aircraft flying toward it).
            near = dist < self.CATCH_M
            behind = near and float(d @ velocity_xy) <= 0.0
            reach = math.hypot(stand_off_xy[0] - ax, stand_off_xy[1] - ay)
            inside = near and math.hypot(position_xy[0] - ax, position_xy[1] - ay) <= reach
            if dist > prm.arrive_radius_m and not behind and not inside:
                return d * (speed_mps / dist)
            # Crossed: keep the way it was going (or, from a standstill, the way to
            # the stand-off) at full speed for a moment.
            v = np.asarray(velocity_xy, dtype=float)
            n = math.hypot(v[0], v[1])
            if n < 0.1 * speed_mps:
                v, n = d, dist
            self._through_v = v * (speed_mps / n) if n > 0.0 else np.zeros(2)
            self._through_until = t + prm.pass_s
            self.phase = "through"
        if self.phase == "through":
            if t < self._through_until:
                return self._through_v.copy()
            self.phase = "back"
        return approach_velocity(
            position_xy,
            stand_off_xy,
            speed_mps,
            braking_accel_mps2=prm.braking_accel_mps2,
            arrive_radius_m=prm.arrive_radius_m,
        )
