"""The perimeter loop an aircraft flies in SEARCH: which waypoint is next, and skips.

A loop is flown at full speed between waypoints and braked into the last one. A
waypoint not reached within ``SearchParams.waypoint_timeout_s`` (on a cover path:
beyond the straight flight to it) is skipped (another aircraft holding over it, say),
so every loop ends in bounded time. On a cover path a skipped waypoint is flown again
once, after the rest: its few waypoints are each needed (a house's cover may be one or
two points), and the teammate in the way has usually moved on by then.

A loop is never over at the instant it began: a cover path of one point that the
aircraft is already at would otherwise be searched between two simulation steps, in
SEARCH for no time, where no fugitive's surrender test (an aircraft in SEARCH within
his radius) could see it.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from swarmsearch.agent.counters import AgentCounters
from swarmsearch.agent.search import SearchParams
from swarmsearch.planning.guidance import approach_velocity
from swarmsearch.planning.loop_speed import speed_toward, waypoint_speeds

__all__ = ["SearchLoop"]


class SearchLoop:
    """One perimeter loop being flown.

    Parameters
    ----------
    path : ndarray of shape (K, 2)
        The loop's waypoints, metres (:func:`swarmsearch.planning.search_path.perimeter_waypoints`).
    t : float
        When the loop starts, s (the first waypoint's clock starts then; the loop is
        not over before a later ``t``).
    params : SearchParams
    counters : AgentCounters
        Where skipped waypoints are counted.

    Attributes
    ----------
    path : ndarray of shape (K', 2)
        The waypoints, metres: the given path, and on a cover path each waypoint
        skipped once appended again (K <= K' <= 2 K).
    waypoint : int
        Index of the waypoint being flown to; ``len(path)`` once the last was skipped.
    since : float
        When that waypoint became the target, s.
    allowed_s : float or None
        How long it may take before it is skipped, s: ``waypoint_timeout_s``, on a
        cover path beyond the straight flight to it from where the aircraft was when
        it became the target (None until the first command).

    >>> loop = SearchLoop(np.array([[0.0, 0.0], [10.0, 0.0]]), 0.0, SearchParams(), AgentCounters())
    >>> loop.velocity(1.0, np.array([0.0, 0.5]), 3.0, braking_accel_mps2=1.2).round(3).tolist()
    [2.996, -0.15]
    >>> loop.done(np.array([9.0, 0.0]), 1.0)
    True
    """

    def __init__(
        self, path: NDArray[np.float64], t: float, params: SearchParams, counters: AgentCounters
    ) -> None:
        self.path = path
        self.params = params
        self.counters = counters
        self.waypoint = 0
        self.since = t
        self.start_t = t
        self.allowed_s: float | None = None
        self._profile: tuple[tuple[float, float, float], NDArray[np.float64]] | None = None
        self._given = len(path)  # waypoints from here on are second tries (cover)

    def velocity(
        self,
        t: float,
        p: NDArray[np.float64],
        speed: float,
        *,
        braking_accel_mps2: float,
        straight_mps: float | None = None,
        response_time_s: float = 0.0,
    ) -> NDArray[np.float64]:
        """Velocity command (2,) m/s along the loop from position ``p`` (2,) m at ``t``.

        ``speed`` is the loop speed, m/s. With ``straight_mps`` above it
        (``SearchParams.straights = "mapping"``), the legs between corners are flown
        up to ``straight_mps`` and braked to each corner's speed
        (:mod:`swarmsearch.planning.loop_speed`); the path's first waypoint is not
        part of it (the approach keeps its own speed). ``response_time_s``: the
        vehicle's velocity response time, s; the braking for a corner starts that much
        sooner."""
        path = self.path
        radius = self.params.waypoint_radius_m
        if self.waypoint >= len(path):  # the last waypoint was skipped: the loop is over
            return np.zeros(2)
        while self.waypoint < len(path) - 1 and math.dist(p, path[self.waypoint]) <= radius:
            self.waypoint += 1
            self.since, self.allowed_s = t, None
        if self.allowed_s is None:
            self.allowed_s = self._allowance(p, speed)
        if t - self.since > self.allowed_s:
            # Blocked (an aircraft holding over it, say): skip it. Skipping the last one
            # ends the loop, so every loop ends in bounded time.
            if self.params.loop == "cover" and self.waypoint < self._given:
                # Try it once more after the rest (2026-12-25: a house's two-point cover
                # skipped whole behind a teammate searching next door, and reported
                # searched 33 m from where he hid).
                self.path = path = np.vstack([path, path[self.waypoint]])
                self._profile = None
            self.waypoint += 1
            self.since = t
            self.counters.waypoints_skipped += 1
            if self.waypoint >= len(path):
                return np.zeros(2)
            self.allowed_s = self._allowance(p, speed)
        target = path[self.waypoint]
        if straight_mps is not None and straight_mps > speed and self.waypoint > 0:
            speeds = self._speeds(speed, straight_mps, braking_accel_mps2)
            braked = speed_toward(
                float(speeds[self.waypoint]),
                math.dist(p, target),
                radius_m=radius,
                straight_mps=straight_mps,
                braking_accel_mps2=braking_accel_mps2,
                lead_m=response_time_s * straight_mps,
            )
            # Out of a corner, speed up at the same rate from the speed it was turned
            # at: a turn asks the full straight speed in the new direction only once
            # the old one's velocity has been turned.
            ramped = float(speeds[self.waypoint - 1]) + braking_accel_mps2 * (t - self.since)
            speed = max(speed, min(braked, ramped))
        if self.waypoint < len(path) - 1:
            d = target - p
            n = math.hypot(d[0], d[1])
            return d * (speed / n) if n > 1e-9 else np.zeros(2)
        return approach_velocity(
            p, target, speed, braking_accel_mps2=braking_accel_mps2, arrive_radius_m=radius
        )

    def _speeds(self, loop_mps: float, straight_mps: float, accel: float) -> NDArray[np.float64]:
        """Each waypoint's speed (K,) m/s (computed once for the loop's speeds)."""
        key = (loop_mps, straight_mps, accel)
        if self._profile is None or self._profile[0] != key:
            speeds = waypoint_speeds(
                self.path, loop_mps=loop_mps, straight_mps=straight_mps, braking_accel_mps2=accel
            )
            self._profile = (key, speeds)
        return self._profile[1]

    def _allowance(self, p: NDArray[np.float64], speed: float) -> float:
        """How long the current waypoint may take from ``p``, s.

        On a cover path (``loop = "cover"``) the timeout runs beyond the straight flight
        to it at ``speed``: its few waypoints are each needed, and a first one 100 m
        off takes 25 s at 4 m/s before it can be reached at all, so a detour round a
        teammate would skip it unseen. A perimeter loop keeps the paper's plain
        timeout (its corners overlap in what they reach; unchanged bit for bit)."""
        if self.params.loop != "cover":
            return self.params.waypoint_timeout_s
        d = math.dist(p, self.path[self.waypoint])
        return self.params.waypoint_timeout_s + (d / speed if speed > 0 else 0.0)

    def done(self, p: NDArray[np.float64], t: float) -> bool:
        """Whether the loop is over at ``t`` s: at the last waypoint from ``p`` (2,) m, or
        past it, and later than it began.

        Not at the instant it began, even at its only waypoint: a mode's plan may enter
        SEARCH and see the loop done in the same update, so the aircraft would have
        been in SEARCH for no simulated time and the place reported searched unseen by
        the fugitive (2026-12-25: eight aircraft at 30 ft/s, seed 3, a house
        early-searched this way while he hid in it). So it is flown at least until the
        next plan update (``plan_rate_hz``: 1 s)."""
        if t <= self.start_t:
            return False
        path = self.path
        if self.waypoint >= len(path):  # the last waypoint was skipped
            return True
        return self.waypoint == len(path) - 1 and (
            math.dist(p, path[-1]) <= self.params.waypoint_radius_m
        )
