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
from numba import njit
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
    closing_margin_mps: float | None = None,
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
    closing_margin_mps : float or None, keyword-only
        None (the default): ``v`` is the larger of the closing speed and the own
        ground speed, as if the aircraft might turn straight at the other. A number:
        ``v`` is the closing speed plus this margin, m/s (``SeparationParams.clearance
        = "closing"``: the closing speed the pair can add during the response lag,
        both accelerating toward each other). The rule itself removes every commanded
        component toward a close aircraft, so the closing speed can only grow by
        acceleration, which the margin bounds; an aircraft flying past or away from
        another then keeps its speed until it is much nearer.

    Returns
    -------
    ndarray of shape (M,)
        ``separation + v * response_time + v**2 / (2 * braking)`` with ``v`` the larger
        of the closing speed toward each aircraft and the own ground speed (or the
        closing speed plus ``closing_margin_mps``), metres.

    >>> stopping_clearance([0, 0], [2.0, 0.0], [[30.0, 0.0], [0.0, 30.0]], [[-2.0, 0.0], [0, 0]],
    ...                    separation_m=20.0, response_time_s=1.0, braking_accel_mps2=1.0)
    array([32., 24.])

    Closing at 4 m/s, and abeam (closing 0): with a 1 m/s margin.

    >>> stopping_clearance([0, 0], [2.0, 0.0], [[30.0, 0.0], [0.0, 30.0]], [[-2.0, 0.0], [0, 0]],
    ...                    separation_m=20.0, response_time_s=1.0, braking_accel_mps2=1.0,
    ...                    closing_margin_mps=1.0)
    array([37.5, 21.5])
    """
    p = np.asarray(own_xy, dtype=float).reshape(2)
    w = np.asarray(own_velocity_xy, dtype=float).reshape(2)
    others = np.ascontiguousarray(others_xy, dtype=float).reshape(-1, 2)
    w_others = np.ascontiguousarray(others_velocity_xy, dtype=float).reshape(-1, 2)
    if len(w_others) != len(others):
        raise ValueError(
            f"stopping_clearance: expected as many velocities as positions, got "
            f"{len(w_others)} and {len(others)}"
        )
    margin = -1.0  # the kernel's flag for "the own speed bounds v from below"
    if closing_margin_mps is not None:
        margin = float(closing_margin_mps)
        if not (math.isfinite(margin) and margin >= 0.0):
            raise ValueError(
                f"stopping_clearance: closing_margin_mps must be >= 0, got {closing_margin_mps}"
            )
    return _clearance_kernel(
        float(p[0]), float(p[1]), float(w[0]), float(w[1]), others, w_others,
        float(separation_m), float(response_time_s), float(braking_accel_mps2), margin,
    )  # fmt: skip


@njit(cache=True)
def _clearance_kernel(px, py, wx, wy, others, w_others, separation_m, response_s, braking,
                      margin):  # fmt: skip
    # :func:`stopping_clearance` per other aircraft, in numpy's order of operations;
    # margin < 0: the own speed bounds v from below (the default), else closing + margin.
    out = np.empty(others.shape[0])
    own_speed = math.hypot(wx, wy)
    for i in range(others.shape[0]):
        dx, dy = others[i, 0] - px, others[i, 1] - py
        n = max(math.hypot(dx, dy), 1e-9)
        closing = max((wx - w_others[i, 0]) * (dx / n) + (wy - w_others[i, 1]) * (dy / n), 0.0)
        v = max(closing, own_speed) if margin < 0.0 else closing + margin
        out[i] = separation_m + v * response_s + v * v / (2.0 * braking)
    return out


def _per_other(x: float | ArrayLike, m: int) -> NDArray[np.float64]:
    """A number or one per other aircraft as a C-contiguous float64 array of shape (m,)."""
    a = np.asarray(x, dtype=float)
    if a.ndim == 0:
        return np.full(m, float(a))
    return np.ascontiguousarray(a).reshape(m)


BRAKE_CLOSING_MPS = 0.2
"""An aircraft's own speed toward a close aircraft above which :func:`separation_velocity`
brakes before anything else, m/s."""


@njit(cache=True)
def _dot2(e: NDArray[np.float64], k: int, x: float, y: float) -> float:
    return e[k, 0] * x + e[k, 1] * y


@njit(cache=True)
def _cancel_toward(edges: NDArray[np.float64], vx: float, vy: float) -> tuple[float, float]:
    # Remove v's components along the unit vectors (K, 2) that point toward close
    # aircraft; each projection can reintroduce another, so a few passes, then zero.
    n = edges.shape[0]
    for _ in range(4):
        k, best = -1, 1e-12
        for j in range(n):  # the first largest component above the tolerance
            toward = _dot2(edges, j, vx, vy)
            if toward > best:
                k, best = j, toward
        if k == -1:
            return vx, vy
        vx, vy = vx - best * edges[k, 0], vy - best * edges[k, 1]
    for j in range(n):
        if _dot2(edges, j, vx, vy) > 1e-12:
            return 0.0, 0.0
    return vx, vy


@njit(cache=True)
def _separation_kernel(px, py, vx, vy, others, clearance, radius, use_radius, wx, wy, use_w,
                       sidestep):  # fmt: skip
    # :func:`separation_velocity` on arrays: others (M, 2), clearance (M,), radius (M,).
    m = others.shape[0]
    dx, dy, dist = np.empty(m), np.empty(m), np.empty(m)
    close = np.empty(m, np.bool_)
    k = 0
    for i in range(m):
        dx[i], dy[i] = others[i, 0] - px, others[i, 1] - py
        dist[i] = math.hypot(dx[i], dy[i])
        close[i] = dist[i] < clearance[i] and dist[i] > 1e-9
        k += close[i]
    if k == 0:
        return vx, vy
    # The close aircraft: their unit vectors and each disc's half-angle; the edges are
    # the units, then (with any half-angle > 0) the units turned by +alpha and by -alpha
    # (the centre and both tangents of each disc as seen from the own position; with
    # alpha = 0 the plain directions, the paper's rule).
    units, alpha, near = np.empty((k, 2)), np.zeros(k), np.empty(k)
    j, turned = 0, False
    for i in range(m):
        if close[i]:
            units[j, 0], units[j, 1] = dx[i] / dist[i], dy[i] / dist[i]
            near[j] = dist[i]
            if use_radius:
                alpha[j] = math.asin(min(radius[i] / dist[i], 1.0))
                turned |= alpha[j] > 0.0
            j += 1
    edges = units
    if turned:
        edges = np.empty((3 * k, 2))
        for j in range(k):
            c, s = math.cos(alpha[j]), math.sin(alpha[j])
            ux, uy = units[j, 0], units[j, 1]
            edges[j, 0], edges[j, 1] = ux, uy
            edges[k + j, 0], edges[k + j, 1] = ux * c + -uy * s, uy * c + ux * s
            edges[2 * k + j, 0], edges[2 * k + j, 1] = ux * c - -uy * s, uy * c - ux * s
    if use_w:
        for j in range(edges.shape[0]):
            if _dot2(edges, j, wx, wy) > BRAKE_CLOSING_MPS:
                # Still flying toward a close aircraft: command the present velocity
                # less its components toward the close ones. The velocity error then
                # lies along the lines between them, so all of the acceleration brakes
                # the approach; the cancelled command alone (a new goal's sideways
                # velocity, say) would spend most of it sideways while the pair kept
                # closing.
                return _cancel_toward(edges, wx, wy)
    rx, ry = _cancel_toward(edges, vx, vy)
    # Deadlock breaker: two aircraft whose goals lie through each other would both stop
    # for good (the livelock RACER's users report). When the rule has taken nearly all
    # of the command, slide to the right of the nearest aircraft, perpendicular to the
    # line between them, at half the commanded speed: both apply the same rule, so they
    # pass each other on the right. The slide has no component toward any close aircraft.
    speed = math.hypot(vx, vy)
    if sidestep and speed > 1e-9 and math.hypot(rx, ry) < 0.25 * speed:
        j = 0  # the nearest close aircraft (the first of equals, as np.argmin)
        for i in range(1, k):
            if near[i] < near[j]:
                j = i
        ux, uy, a = units[j, 0], units[j, 1], alpha[j]
        # Right of the line, turned away from the disc by its half-angle.
        h, c, s = 0.5 * speed, math.cos(a), math.sin(a)
        sx, sy = h * (uy * c - ux * s), h * (-ux * c - uy * s)
        for i in range(edges.shape[0]):
            if _dot2(edges, i, sx, sy) > 1e-9:
                return rx, ry
        return sx, sy
    return rx, ry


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
    p = np.asarray(own_xy, dtype=float).reshape(2)
    v = np.asarray(velocity_xy, dtype=float).reshape(2)
    others = np.ascontiguousarray(others_xy, dtype=float).reshape(-1, 2)
    m = len(others)
    if m == 0:
        return v.copy()
    clearance = _per_other(separation_m, m)
    use_radius = region_radius_m is not None
    radius = _per_other(region_radius_m, m) if use_radius else clearance
    use_w = own_velocity_xy is not None
    w = np.asarray(own_velocity_xy, dtype=float).reshape(2) if use_w else v
    out = _separation_kernel(
        float(p[0]), float(p[1]), float(v[0]), float(v[1]), others, clearance, radius,
        use_radius, float(w[0]), float(w[1]), use_w, bool(sidestep),
    )  # fmt: skip
    return np.array(out, dtype=float)
