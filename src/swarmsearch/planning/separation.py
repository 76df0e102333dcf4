"""The paper's collision rule between aircraft, on their broadcast states.

Other aircraft are kept apart by the paper's collision rule, :func:`separation_velocity`
(cancel the commanded velocity toward a close aircraft; brake first while still
closing; slide to the right out of a deadlock). Its inputs come from the others'
broadcast states: :func:`dead_reckon` moves each report on to now, and
:func:`stopping_clearance` widens the commanded separation by each pair's stopping
distance, so an acceleration-limited aircraft stops before the separation. Reports
that are seconds old, and neighbours that fell silent:
:mod:`swarmsearch.planning.stale_reports`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "BRAKE_CLOSING_MPS",
    "DEAD_RECKONING_HORIZON_S",
    "dead_reckon",
    "separation_velocity",
    "state_reports",
    "stopping_clearance",
]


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
    p, w, rt = state_reports("dead_reckon", positions_xy, velocities_xy, report_t)
    return p + w * np.clip(t - rt, 0.0, horizon_s)[:, None]


def state_reports(
    caller: str, positions_xy: ArrayLike, velocities_xy: ArrayLike, report_t: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Other aircraft's broadcast states as arrays: positions (M, 2) m, velocities
    (M, 2) m/s, report times (M,) s; a ``ValueError`` naming ``caller`` when their
    counts differ."""
    p = np.asarray(positions_xy, dtype=float).reshape(-1, 2)
    w = np.asarray(velocities_xy, dtype=float).reshape(-1, 2)
    rt = np.asarray(report_t, dtype=float).reshape(-1)
    if not (len(p) == len(w) == len(rt)):
        raise ValueError(
            f"{caller}: expected as many positions, velocities and times, got "
            f"{len(p)}, {len(w)}, {len(rt)}"
        )
    return p, w, rt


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
