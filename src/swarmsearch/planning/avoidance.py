"""Terrain and obstacle avoidance from the own-ship map.

The paper relies on its earlier nap-of-the-earth work (Ref. 14): obstacles are
avoided "by commanding a high-performance climb to maintain a specified clearance
from terrain or obstacles laterally and vertically". Here that is
:func:`required_altitude`: the highest mapped surface within a lateral clearance of
the path the aircraft will fly in the next few seconds, plus a vertical clearance.
The guidance commands ``max(mapping altitude, required altitude)``, and the vehicle
climbs at its (faster) climb-rate limit. The map is the aircraft's own 2.5D height
map: unknown cells (``nan``) are not obstacles, which is what a sensor-based system
can know.

Other aircraft are kept apart by the paper's collision rule, :func:`separation_velocity`
(cancel the commanded velocity toward a close aircraft; brake first while still
closing; slide to the right out of a deadlock). Its inputs come from the others'
broadcast states: :func:`dead_reckon` moves each report on to now, and
:func:`stopping_clearance` widens the commanded separation by each pair's stopping
distance, so an acceleration-limited aircraft stops before the separation.

Over a lossy, late link those reports are seconds old. :func:`report_region` turns each
into a disc that surely holds the other aircraft now (its speed and acceleration
limits over the report's age); the agent widens the clearance by the disc's radius and
:func:`separation_velocity` (given ``region_radius_m``) cancels the motion toward every
point of the disc. A neighbour silent for ``SeparationParams.stale_after_s`` (or never
heard) is separated vertically instead: each aircraft flies its own altitude layer
(:func:`layer_altitude`, by id), holding its horizontal position while it climbs, and
leaves the silent one out of the horizontal rule once both must be layered
(:func:`vertically_separated`). Why layers and not holding alone: with the radio cut,
an aircraft that held until it heard the other would hold for ever and the mission
never end; layers let every aircraft go on with the mission. Why aircraft 0 keeps the
mapping altitude: the laser, pitched 30 deg down with a 61 m range, sees the ground only
from below about 30 m, so a higher layer maps nothing; with aircraft 0 at the mapping
altitude a team cut apart still maps, searches and ends its mission (the aircraft above
gives up its places and loiters). Limitations: the layer rule trusts the silent one to
fly the same rule (it is silent: nothing else is known), a one-way link (A deaf to B,
B hearing A) leaves B at the mapping altitude while A takes B for layered, and with
three or more aircraft a climb crosses the layers below; the two-aircraft study
(:mod:`swarmsearch.experiments.separation_study`) has neither.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.paper import MAX_ACCEL_MPS2, SEPARATION_M
from swarmsearch.validate import nonnegative, positive, refuse


@dataclass(frozen=True)
class TerrainAvoidanceParams:
    """Clearances for the terrain/obstacle climb rule.

    Attributes
    ----------
    vertical_clearance_m : float
        Height to keep above any mapped surface near the path, metres. An assumption
        (the paper does not give it): 10 m keeps the 22.86 m mapping altitude over
        every two-storey roof and climbs only over the tallest buildings.
    lateral_clearance_m : float
        Horizontal distance from the path within which a surface counts, metres.
    lookahead_s : float
        How far ahead along the current velocity the path is checked, seconds.
    """

    vertical_clearance_m: float = 10.0
    lateral_clearance_m: float = 10.0
    lookahead_s: float = 6.0

    def __post_init__(self) -> None:
        nonnegative(self, "vertical_clearance_m", "lateral_clearance_m", "lookahead_s")


def required_altitude(
    grid: GridSpec,
    surface: NDArray[np.float64],
    position_xy: ArrayLike,
    velocity_xy: ArrayLike,
    *,
    params: TerrainAvoidanceParams,
) -> float:
    """Lowest altitude that clears every mapped surface near the coming path.

    Parameters
    ----------
    grid : GridSpec
        Grid of ``surface``.
    surface : ndarray of shape (R, C), float64
        Mapped surface height, metres; ``nan`` where unknown (ignored).
    position_xy, velocity_xy : array_like of shape (2,)
        Own-ship position (m) and horizontal velocity (m/s).
    params : TerrainAvoidanceParams

    Returns
    -------
    float
        Highest surface within ``lateral_clearance_m`` of the segment from the position
        to ``position + velocity * lookahead_s``, plus ``vertical_clearance_m``; ``-inf``
        when no mapped cell is near.

    >>> g = GridSpec((0.0, 0.0), 1.0, (10, 10))
    >>> s = np.full((10, 10), np.nan); s[5, 8] = 12.0
    >>> p = TerrainAvoidanceParams(vertical_clearance_m=5, lateral_clearance_m=1, lookahead_s=4)
    >>> required_altitude(g, s, [1.5, 5.5], [2.0, 0.0], params=p)
    17.0
    >>> required_altitude(g, s, [1.5, 5.5], [0.0, 2.0], params=p)
    -inf
    """
    p0 = np.asarray(position_xy, dtype=float)
    p1 = p0 + np.asarray(velocity_xy, dtype=float) * params.lookahead_s
    # A cell counts when any part of it may lie within the lateral clearance of the
    # segment p0-p1 (hence the half-diagonal added to the clearance).
    reach = params.lateral_clearance_m + 0.5 * grid.resolution * math.sqrt(2.0)
    r0, c0 = grid.world_to_cell(np.minimum(p0, p1) - reach)
    r1, c1 = grid.world_to_cell(np.maximum(p0, p1) + reach)
    top = _max_near_segment(
        surface,
        max(int(r0), 0),
        min(int(r1), grid.rows - 1),
        max(int(c0), 0),
        min(int(c1), grid.cols - 1),
        grid.origin[0],
        grid.origin[1],
        grid.resolution,
        p0[0],
        p0[1],
        p1[0],
        p1[1],
        reach,
    )
    return top + params.vertical_clearance_m if math.isfinite(top) else -math.inf


@njit(cache=True)
def _max_near_segment(surface, r0, r1, c0, c1, ox, oy, res, x0, y0, x1, y1, reach):
    # Highest known surface among cells (r0..r1, c0..c1) whose centre lies within
    # `reach` of the segment; -inf if none. Cell centres follow GridSpec.cell_to_world.
    sx, sy = x1 - x0, y1 - y0
    seg2 = sx * sx + sy * sy
    best = -np.inf
    for r in range(r0, r1 + 1):
        cy = oy + (r + 0.5) * res
        for c in range(c0, c1 + 1):
            h = surface[r, c]
            if not (h > best):  # also skips nan (unknown)
                continue
            cx = ox + (c + 0.5) * res
            u = 0.0
            if seg2 > 0.0:
                u = min(max(((cx - x0) * sx + (cy - y0) * sy) / seg2, 0.0), 1.0)
            dx, dy = cx - (x0 + u * sx), cy - (y0 + u * sy)
            if dx * dx + dy * dy <= reach * reach:
                best = h
    return best


DEAD_RECKONING_HORIZON_S = 2.0
"""How far past its time a broadcast state is moved on by :func:`dead_reckon`, s: older
reports are used where they put the aircraft then."""


def dead_reckon(
    positions_xy: ArrayLike,
    velocities_xy: ArrayLike,
    report_t: ArrayLike,
    t: float,
    *,
    horizon_s: float = DEAD_RECKONING_HORIZON_S,
) -> NDArray[np.float64]:
    """Where other aircraft's last broadcast states put them now.

    Parameters
    ----------
    positions_xy, velocities_xy : array_like of shape (M, 2)
        Reported horizontal positions (m) and velocities (m/s).
    report_t : array_like of shape (M,)
        Time of each report, s.
    t : float
        Now, s.
    horizon_s : float, keyword-only
        Longest extrapolation, s; a report from the future is not moved back.

    Returns
    -------
    ndarray of shape (M, 2)
        ``position + velocity * clip(t - report_t, 0, horizon_s)``, metres.

    >>> dead_reckon([[0.0, 0.0], [10.0, 0.0]], [[1.0, 0.0], [0.0, 2.0]], [9.5, 5.0], 10.0)
    array([[ 0.5,  0. ],
           [10. ,  4. ]])
    """
    p = np.asarray(positions_xy, dtype=float).reshape(-1, 2)
    w = np.asarray(velocities_xy, dtype=float).reshape(-1, 2)
    rt = np.asarray(report_t, dtype=float).reshape(-1)
    if not (len(p) == len(w) == len(rt)):
        raise ValueError(
            f"dead_reckon: expected as many positions, velocities and times, got "
            f"{len(p)}, {len(w)}, {len(rt)}"
        )
    return p + w * np.clip(t - rt, 0.0, horizon_s)[:, None]


def stopping_clearance(
    own_xy: ArrayLike,
    own_velocity_xy: ArrayLike,
    others_xy: ArrayLike,
    others_velocity_xy: ArrayLike,
    *,
    separation_m: float,
    response_time_s: float,
    braking_accel_mps2: float,
) -> NDArray[np.float64]:
    """Per other aircraft, the distance within which the separation rule must act.

    The paper cancels the velocity toward another aircraft "when within a specified
    clearance distance". Acting only at the commanded separation, an aircraft that
    can brake at a limited rate would stop inside it; this clearance adds the pair's
    stopping distance (the vehicle's response lag, then braking) at the larger of the
    closing speed and the own ground speed.

    Parameters
    ----------
    own_xy, own_velocity_xy : array_like of shape (2,)
        Own position (m) and actual horizontal velocity (m/s).
    others_xy, others_velocity_xy : array_like of shape (M, 2)
        The others' positions (m, e.g. from :func:`dead_reckon`) and velocities (m/s).
    separation_m : float, keyword-only
        Commanded separation, m (Table 1: 75 ft).
    response_time_s : float, keyword-only
        Vehicle response lag before braking starts, s.
    braking_accel_mps2 : float, keyword-only
        Deceleration the guidance brakes at, m/s^2.

    Returns
    -------
    ndarray of shape (M,)
        ``separation + v * response_time + v**2 / (2 * braking)`` with ``v`` the larger
        of the closing speed toward each aircraft and the own ground speed, metres.

    >>> stopping_clearance([0, 0], [2.0, 0.0], [[30.0, 0.0], [0.0, 30.0]], [[-2.0, 0.0], [0, 0]],
    ...                    separation_m=20.0, response_time_s=1.0, braking_accel_mps2=1.0)
    array([32., 24.])
    """
    p = np.asarray(own_xy, dtype=float)
    w = np.asarray(own_velocity_xy, dtype=float)
    d = np.asarray(others_xy, dtype=float).reshape(-1, 2) - p
    u = d / np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-9)[:, None]
    w_others = np.asarray(others_velocity_xy, dtype=float).reshape(-1, 2)
    closing = np.maximum(((w - w_others) * u).sum(axis=1), 0.0)
    v_stop = np.maximum(closing, float(np.hypot(w[0], w[1])))
    return separation_m + v_stop * response_time_s + v_stop * v_stop / (2.0 * braking_accel_mps2)


BRAKE_CLOSING_MPS = 0.2
"""An aircraft's own speed toward a close aircraft above which :func:`separation_velocity`
brakes before anything else, m/s."""


def _cancel_toward(units: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
    # Remove v's components along the unit vectors (K, 2) that point toward close
    # aircraft; each projection can reintroduce another, so a few passes, then zero.
    for _ in range(4):
        toward = units @ v
        if np.all(toward <= 1e-12):
            return v
        k = int(np.argmax(toward))
        v = v - toward[k] * units[k]
    return v if np.all(units @ v <= 1e-12) else np.zeros(2)


def _tangent_units(units: NDArray[np.float64], alpha: NDArray[np.float64]) -> NDArray[np.float64]:
    # The unit vectors (K, 2) and the same turned by +-alpha (K,): the centre and edges
    # of each disc as seen from the own position (the centre is implied by the edges
    # below 90 deg; at 90 deg, inside the disc, it is what leaves only "straight away").
    # With alpha = 0 the plain directions (the paper's rule, unchanged).
    if not np.any(alpha > 0.0):
        return units
    c, s = np.cos(alpha)[:, None], np.sin(alpha)[:, None]
    perp = np.stack([-units[:, 1], units[:, 0]], axis=1)
    return np.concatenate([units, units * c + perp * s, units * c - perp * s])


def separation_velocity(
    own_xy: ArrayLike,
    velocity_xy: ArrayLike,
    others_xy: ArrayLike,
    *,
    separation_m: float | ArrayLike,
    sidestep: bool = True,
    own_velocity_xy: ArrayLike | None = None,
    region_radius_m: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """The paper's collision rule: cancel the commanded velocity toward close aircraft.

    "Collision with other aircraft is avoided by cancelling the own-ship's commanded
    velocity component toward an other-ship when within a specified clearance
    distance." For one close aircraft that is a projection. For several, the
    projections are repeated (each can reintroduce a component toward another); if a
    component toward some close aircraft still remains after a few passes, the
    horizontal command is zeroed, so the rule never *increases* the closing speed
    toward any close aircraft.

    Parameters
    ----------
    own_xy, velocity_xy : array_like of shape (2,)
        Own position (m) and commanded horizontal velocity (m/s).
    others_xy : array_like of shape (M, 2)
        Other aircraft's positions as last reported, m (hovering ones included).
    separation_m : float or array_like of shape (M,)
        Clearance within which the rule acts, m: the commanded separation (Table 1:
        75 ft), or one clearance per other aircraft (the agent adds each pair's
        stopping distance).
    sidestep : bool
        Break the deadlock of two aircraft blocking each other by sliding right (see
        the comment in the code); off, it is the paper's rule alone.
    own_velocity_xy : array_like of shape (2,), optional
        The aircraft's actual velocity, m/s. Given, an aircraft still flying toward a
        close one (faster than :data:`BRAKE_CLOSING_MPS`) first brakes: the command is
        its present velocity less the components toward close aircraft, so no
        acceleration goes sideways until the approach has stopped (the paper's rule
        alone, acting on the command, let a pair whose goals swung sideways keep closing
        for seconds). The slide below, too, waits until then.
    region_radius_m : array_like of shape (M,), optional
        Radius of the disc each other aircraft may be in (:func:`report_region`), m;
        ``others_xy`` are then the discs' centres. The rule cancels the components
        toward *every* point of a close disc, not only toward its centre: toward the
        two tangents from the own position (half-angle ``asin(R / d)``; inside the disc
        only straight away is left), and the slide turns away by the same angle. A
        velocity with no component toward any point of the disc has none toward the
        aircraft itself, wherever it is in it; with both aircraft under the rule their
        distance cannot shrink (the cancelled centre direction alone let a pair close
        at ``v sin(error)``, the error being the dead-reckoning's).

    Returns
    -------
    ndarray of shape (2,)
        The velocity command with no component toward any aircraft within the separation.

    >>> separation_velocity([0, 0], [3.0, 4.0], [[10.0, 0.0]], separation_m=22.86).tolist()
    [0.0, 4.0]
    >>> separation_velocity([0, 0], [3.0, 0.0], [[10.0, 0.0]], separation_m=22.86).tolist()
    [0.0, -1.5]
    >>> separation_velocity([0, 0], [3.0, 4.0], [[100.0, 0.0]], separation_m=22.86).tolist()
    [3.0, 4.0]

    Still flying toward it at 2 m/s (and 1 m/s north): brake first, keep the rest.

    >>> separation_velocity([0, 0], [0.0, 8.0], [[20.0, 0.0]], separation_m=22.86,
    ...                     own_velocity_xy=[2.0, 1.0]).tolist()
    [0.0, 1.0]
    """
    p = np.asarray(own_xy, dtype=float)
    v = np.array(velocity_xy, dtype=float)
    others = np.asarray(others_xy, dtype=float).reshape(-1, 2)
    if len(others) == 0:
        return v
    d = others - p
    dist = np.hypot(d[:, 0], d[:, 1])
    clearance = np.broadcast_to(np.asarray(separation_m, dtype=float), dist.shape)
    close = (dist < clearance) & (dist > 1e-9)
    if not close.any():
        return v
    units = d[close] / dist[close, None]
    alpha = np.zeros(len(units))
    if region_radius_m is not None:
        radius = np.broadcast_to(np.asarray(region_radius_m, dtype=float), dist.shape)[close]
        alpha = np.arcsin(np.minimum(radius / dist[close], 1.0))
    edges = _tangent_units(units, alpha)
    v_cmd = v.copy()
    if own_velocity_xy is not None:
        w = np.asarray(own_velocity_xy, dtype=float)
        if np.any(edges @ w > BRAKE_CLOSING_MPS):
            # Still flying toward a close aircraft: command the present velocity less
            # its components toward the close ones. The velocity error then lies along
            # the lines between them, so all of the acceleration brakes the approach;
            # the cancelled command alone (a new goal's sideways velocity, say) would
            # spend most of it sideways while the pair kept closing.
            return _cancel_toward(edges, w)
    v = _cancel_toward(edges, v)
    # Deadlock breaker: two aircraft whose goals lie through each other would both stop
    # for good (the livelock RACER's users report). When the rule has taken nearly all
    # of the command, slide to the right of the nearest aircraft, perpendicular to the
    # line between them, at half the commanded speed: both apply the same rule, so they pass
    # each other on the right. The slide has no component toward any close aircraft.
    speed = float(np.hypot(*v_cmd))
    if sidestep and speed > 1e-9 and float(np.hypot(*v)) < 0.25 * speed:
        k = int(np.argmin(dist[close]))
        u, a = units[k], alpha[k]
        # Right of the line, turned away from the disc by its half-angle.
        slide = 0.5 * speed * (np.array([u[1], -u[0]]) * math.cos(a) - u * math.sin(a))
        if np.all(edges @ slide <= 1e-9):
            v = slide
    return v


# -- separation that survives a bad link ----------------------------------------------
#
# The rule above trusts the last report. Over a lossy, late link that report is seconds
# old, and the aircraft may be anywhere its limits allow since. The functions below make
# that explicit: each other aircraft is a disc (report_region) that grows with the age of
# its report, the separation rule keeps clear of the disc (the agent adds its radius to
# the clearance), and a neighbour silent for longer than ``stale_after_s`` is separated
# vertically instead (layer_index / layer_altitude / vertically_separated).


@dataclass(frozen=True)
class SeparationParams:
    """How the separation rule treats old reports and silent neighbours.

    Attributes
    ----------
    neighbour_speed_mps : float or None
        Speed limit assumed for every other aircraft, m/s; None: the own commanded
        speed (the team flies one speed; ``RotorcraftParams.max_speed_mps`` is it).
    neighbour_accel_mps2 : float
        Acceleration limit assumed for every other aircraft, m/s^2 (Table 1: 5 ft/s^2).
    stale_after_s : float
        A neighbour whose last state report is older than this (or that was never
        heard) is *silent*: the own aircraft takes its altitude layer, s. The default,
        6 s, is where the region's radius (:func:`report_region`, 24 m at the paper's
        20 ft/s) passes the commanded separation: beyond it the direction to the
        region's centre no longer says where the other aircraft is.
    rejoin_after_s : float
        A silent neighbour counts as heard again only once its report is younger than
        this, s (< ``stale_after_s``: hysteresis, so one lucky frame through a bad link
        does not send the aircraft down and up again).
    layer_spacing_m : float
        Height between altitude layers, m: the vertical separation. Default the
        commanded separation (75 ft), so a layered pair is as far apart as a
        horizontally separated one whatever their horizontal positions.
    layer_tolerance_m : float
        Within this of its layer an aircraft counts as in it, m.
    layer_transit_s : float
        How long a silent neighbour may take to reach its layer (a climb of
        ``layer_spacing_m`` per id at the vehicle's 4 m/s plus settling), s: until
        then the own aircraft still keeps horizontally clear of it, or holds.
    presume_lost_s : float
        A teammate silent this long, with a higher id than the own, is presumed lost
        (its vehicle's lost-link failsafe has landed it) by an aircraft that would
        otherwise stay in a layer above the mapping altitude, s (:func:`layer_index`).
        The price: a minority cut off for longer than this may descend while the
        majority maps; the default, 120 s, is twice the fault runs' 60 s partition.
    """

    neighbour_speed_mps: float | None = None
    neighbour_accel_mps2: float = MAX_ACCEL_MPS2
    stale_after_s: float = 6.0
    rejoin_after_s: float = 3.0
    layer_spacing_m: float = SEPARATION_M
    layer_tolerance_m: float = 2.0
    layer_transit_s: float = 12.0
    presume_lost_s: float = 120.0

    def __post_init__(self) -> None:
        if self.neighbour_speed_mps is not None:
            positive(self, "neighbour_speed_mps")
        positive(self, "neighbour_accel_mps2", "stale_after_s", "rejoin_after_s",
                 "layer_spacing_m", "layer_tolerance_m", "presume_lost_s")  # fmt: skip
        nonnegative(self, "layer_transit_s")
        if self.rejoin_after_s > self.stale_after_s:
            refuse(self, "rejoin_after_s", f"expected at most stale_after_s = "
                   f"{self.stale_after_s:g} s, got {self.rejoin_after_s:g}")  # fmt: skip


def report_region(
    positions_xy: ArrayLike,
    velocities_xy: ArrayLike,
    report_t: ArrayLike,
    t: float,
    *,
    max_speed_mps: float,
    max_accel_mps2: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Discs that surely hold each other aircraft now, from its last report.

    An aircraft reported at ``p`` with velocity ``w`` at time ``t_r``, whose speed
    never exceeds ``v`` and whose acceleration never exceeds ``a``, is at ``t = t_r +
    age`` within ``R`` of ``p + w * tau`` for any ``0 <= tau <= age``, with::

        R(tau) = a tau^2 / 2 + v (age - tau)

    The first term bounds the drift from dead reckoning while the acceleration limit
    is the tighter one (``|w(s) - w| <= a s``), the second the distance flown after
    ``tau`` (``|w(s)| <= v``). ``R`` is smallest at ``tau = v / a`` (its derivative is
    ``a tau - v``), so the report is dead-reckoned for ``min(age, v / a)`` seconds: 4 s
    at the paper's 20 ft/s and 5 ft/s^2. The bound holds for *any* motion within the
    limits (the other aircraft need not follow the rule, nor fly straight), so it is
    conservative; it assumes the report itself is right (navigation error is not in it).

    Parameters
    ----------
    positions_xy, velocities_xy : array_like of shape (M, 2)
        Reported horizontal positions (m) and velocities (m/s).
    report_t : array_like of shape (M,)
        Time of each report, s (a report from the future counts as age 0).
    t : float
        Now, s.
    max_speed_mps, max_accel_mps2 : float, keyword-only
        The other aircraft's horizontal speed (m/s) and acceleration (m/s^2) limits.

    Returns
    -------
    centres : ndarray of shape (M, 2)
        ``p + w * min(age, v / a)``, metres.
    radii : ndarray of shape (M,)
        ``R``, metres: 0 for a fresh report, growing as ``a age^2 / 2`` and then
        ``v`` metres a second.

    >>> c, r = report_region([[0.0, 0.0]], [[2.0, 0.0]], [0.0], 2.0,
    ...                      max_speed_mps=4.0, max_accel_mps2=1.0)
    >>> c.tolist(), r.tolist()
    ([[4.0, 0.0]], [2.0])
    >>> report_region([[0.0, 0.0]], [[2.0, 0.0]], [0.0], 6.0,
    ...               max_speed_mps=4.0, max_accel_mps2=1.0)[1].tolist()
    [16.0]
    """
    p = np.asarray(positions_xy, dtype=float).reshape(-1, 2)
    w = np.asarray(velocities_xy, dtype=float).reshape(-1, 2)
    rt = np.asarray(report_t, dtype=float).reshape(-1)
    if not (len(p) == len(w) == len(rt)):
        raise ValueError(
            f"report_region: expected as many positions, velocities and times, got "
            f"{len(p)}, {len(w)}, {len(rt)}"
        )
    if not (max_speed_mps > 0.0 and max_accel_mps2 > 0.0):
        raise ValueError(
            f"report_region: expected positive limits, got {max_speed_mps}, {max_accel_mps2}"
        )
    age = np.maximum(t - rt, 0.0)
    tau = np.minimum(age, max_speed_mps / max_accel_mps2)
    radii = 0.5 * max_accel_mps2 * tau * tau + max_speed_mps * (age - tau)
    return p + w * tau[:, None], radii


def may_be_close(
    own_xy: tuple[float, float],
    own_speed_mps: float,
    others: list[tuple[float, float, float, float, float]],
    t: float,
    *,
    max_speed_mps: float,
    max_accel_mps2: float,
    separation_m: float,
    response_time_s: float,
    braking_accel_mps2: float,
    margin_m: float = 1.0,
) -> list[bool]:
    """Which other aircraft the separation rule could act on now: a cheap, safe filter.

    The rule (:func:`report_region`, :func:`stopping_clearance`,
    :func:`separation_velocity`) is elementwise over the other aircraft and acts only on
    those whose region centre is nearer than their clearance, so leaving out aircraft
    that are certainly farther changes nothing, bit for bit. This bounds each from below
    and above in plain floats, per aircraft, without numpy's per-call cost (the agent
    runs it at 25 Hz against every teammate): the centre is at least ``|p - p_i| -
    |w_i| tau`` away, and the clearance is at most the region's radius plus the
    separation plus the stopping distance at ``|w| + |w_i|`` (the closing speed's
    bound). ``margin_m`` absorbs the rounding of doing it in another order.

    Parameters
    ----------
    own_xy : tuple of 2 float
        Own horizontal position, m.
    own_speed_mps : float
        Own ground speed, m/s.
    others : list of (x, y, vx, vy, report_t) tuples
        Each other aircraft's last reported horizontal position (m), velocity (m/s)
        and report time (s).
    t : float
        Now, s.
    max_speed_mps, max_accel_mps2, separation_m, response_time_s, braking_accel_mps2
        As for :func:`report_region` and :func:`stopping_clearance`.
    margin_m : float
        Slack added to every bound, m.

    Returns
    -------
    list of bool
        True where the rule may act (keep that aircraft), False where it cannot.

    >>> may_be_close((0.0, 0.0), 0.0, [(20.0, 0.0, 0.0, 0.0, 0.0), (30.0, 0.0, 0.0, 0.0, 0.0)],
    ...              0.0, max_speed_mps=6.1, max_accel_mps2=1.5, separation_m=22.86,
    ...              response_time_s=1.0, braking_accel_mps2=1.5)
    [True, False]
    """
    x, y = own_xy
    t_full = max_speed_mps / max_accel_mps2
    out = []
    for ox, oy, vx, vy, rt in others:
        age = max(t - rt, 0.0)
        tau = min(age, t_full)
        radius = 0.5 * max_accel_mps2 * tau * tau + max_speed_mps * (age - tau)
        w_other = math.hypot(vx, vy)
        v_stop = own_speed_mps + w_other
        reach = (
            radius
            + separation_m
            + v_stop * response_time_s
            + v_stop * v_stop / (2.0 * braking_accel_mps2)
        )
        out.append(math.hypot(ox - x, oy - y) - w_other * tau < reach + margin_m)
    return out


def layer_index(
    own_id: int, team_size: int, silent_for_s: Mapping[int, float], *, params: SeparationParams
) -> int:
    """The own altitude layer while some teammates are silent (0: the mapping altitude).

    The rule is the lost-link procedure every aircraft of the team flies, so two that
    cannot talk still agree (``silent_for_s``: each silent teammate's report age, s):

    1. The *heard group* is the own aircraft and every teammate not silent. If it is a
       strict majority of the team, or exactly half and holding a lower id than every
       silent one, it keeps layer 0 and maps on. At most one group can (two groups
       that cannot hear each other see the same comparison from both sides), so a
       dead aircraft, silent to all, leaves the others mapping at the mapping altitude.
    2. Else the aircraft takes a layer of its own above it: layer ``own_id``, or
       ``team_size`` for aircraft 0 (distinct from every other's and from 0).
    3. A silent teammate with a higher id, silent for ``params.presume_lost_s``, is
       presumed lost and counts out of the team (so the last aircraft of a team that
       lost the others comes back down and finishes the mission).

    With symmetric links (A hears B iff B hears A) two mutually silent aircraft are
    never in the same layer while rule 3 has not fired.

    >>> p = SeparationParams()
    >>> layer_index(1, 3, {0: 30.0}, params=p)  # aircraft 0 died: 1 and 2 map on
    0
    >>> layer_index(0, 3, {1: 30.0, 2: 30.0}, params=p)  # cut off alone: climb
    3
    >>> layer_index(0, 3, {1: 130.0, 2: 125.0}, params=p)  # the others presumed lost
    0
    >>> layer_index(1, 2, {0: 500.0}, params=p), layer_index(0, 2, {1: 500.0}, params=p)
    (1, 0)
    """
    silent = {j: age for j, age in silent_for_s.items() if j != own_id}
    if not silent:
        return 0
    lost = {j for j, age in silent.items() if j > own_id and age >= params.presume_lost_s}
    active = set(silent) - lost
    if not active:
        return 0
    n = team_size - len(lost)
    heard_group = {own_id} | (set(range(team_size)) - set(silent))
    g = len(heard_group)
    if 2 * g > n or (2 * g == n and min(heard_group) < min(active)):
        return 0
    return own_id if own_id > 0 else team_size


def layer_altitude(layer: int, *, base_z: float, spacing_m: float) -> float:
    """The altitude of layer ``layer`` (:func:`layer_index`), world z (m).

    Layer ``k`` is ``base_z + k * spacing_m``: layer 0 is the mapping altitude, each
    other layer a band of its own above it, as crewed traffic under lost-link rules
    keeps its assigned level.

    >>> [layer_altitude(k, base_z=22.86, spacing_m=22.86) for k in (0, 2)]
    [22.86, 68.58]
    """
    return base_z + layer * spacing_m


def vertically_separated(
    own_layer_z: float, own_z: float, silent_for_s: float, *, params: SeparationParams
) -> bool:
    """Whether a silent neighbour may be left out of the horizontal rule.

    True once both aircraft are, by the layer rule, in different layers: the own
    aircraft within ``layer_tolerance_m`` of its layer, and the neighbour silent for
    ``stale_after_s + layer_transit_s`` (time to have noticed the silence and taken
    its own layer, which :func:`layer_index` makes differ from the own). The
    neighbour's altitude is not known (it is silent): this trusts that it flies the
    same rule, as lost-link procedures do.

    Parameters
    ----------
    own_layer_z : float
        The own layer's altitude, world z (m) (:func:`layer_altitude`).
    own_z : float
        Own altitude, world z (m).
    silent_for_s : float
        Age of the neighbour's last report (since mission start if never heard), s.
    params : SeparationParams, keyword-only

    >>> p = SeparationParams()
    >>> vertically_separated(45.72, 45.5, 30.0, params=p)
    True
    >>> vertically_separated(45.72, 30.0, 30.0, params=p)  # still climbing
    False
    >>> vertically_separated(22.86, 22.86, 8.0, params=p)  # it may be climbing
    False
    """
    in_layer = abs(own_z - own_layer_z) <= params.layer_tolerance_m
    return in_layer and silent_for_s >= params.stale_after_s + params.layer_transit_s
