"""Separation that survives a bad link: regions for old reports, layers for silence.

The collision rule (:mod:`swarmsearch.planning.separation`) trusts the last report.
Over a lossy, late link those reports are seconds old, and the aircraft may be
anywhere its limits allow since. :func:`report_region` turns each into a disc that
surely holds the other aircraft now (its speed and acceleration limits over the
report's age); the agent widens the clearance by the disc's radius and
:func:`~swarmsearch.planning.separation.separation_velocity` (given
``region_radius_m``) cancels the motion toward every point of the disc;
:func:`may_be_close` leaves out, cheaply and without changing a bit, the aircraft the
rule cannot act on. A neighbour silent for ``SeparationParams.stale_after_s`` (or never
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

from swarmsearch.paper import MAX_ACCEL_MPS2, SEPARATION_M
from swarmsearch.planning.separation import state_reports
from swarmsearch.validate import nonnegative, one_of, positive, refuse

__all__ = [
    "SeparationParams",
    "layer_altitude",
    "layer_index",
    "may_be_close",
    "report_region",
    "vertically_separated",
]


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
    clearance : {"speed", "closing"}
        The speed the stopping distance of the rule's clearance is taken at
        (:func:`~swarmsearch.planning.separation.stopping_clearance`). ``"speed"``
        (default, as flown before): the larger of the closing speed and the own ground
        speed, so at 30 ft/s the rule acts on any teammate within 66 m, whichever way
        either flies. ``"closing"``: the closing speed plus what the pair can add to it
        during the response lag, both accelerating toward each other at
        ``neighbour_accel_mps2`` (:meth:`closing_margin_mps`); an aircraft flying past
        or away from a teammate is left alone until it is nearer.
    """

    neighbour_speed_mps: float | None = None
    neighbour_accel_mps2: float = MAX_ACCEL_MPS2
    stale_after_s: float = 6.0
    rejoin_after_s: float = 3.0
    layer_spacing_m: float = SEPARATION_M
    layer_tolerance_m: float = 2.0
    layer_transit_s: float = 12.0
    presume_lost_s: float = 120.0
    clearance: str = "speed"

    def __post_init__(self) -> None:
        one_of(self, "clearance", CLEARANCE_SPEEDS)
        if self.neighbour_speed_mps is not None:
            positive(self, "neighbour_speed_mps")
        positive(self, "neighbour_accel_mps2", "stale_after_s", "rejoin_after_s",
                 "layer_spacing_m", "layer_tolerance_m", "presume_lost_s")  # fmt: skip
        nonnegative(self, "layer_transit_s")
        if self.rejoin_after_s > self.stale_after_s:
            refuse(self, "rejoin_after_s", f"expected at most stale_after_s = "
                   f"{self.stale_after_s:g} s, got {self.rejoin_after_s:g}")  # fmt: skip

    def closing_margin_mps(self, response_time_s: float) -> float | None:
        """The speed added to the closing speed in the clearance, m/s: with
        ``clearance = "closing"``, ``2 * neighbour_accel_mps2 * response_time_s`` (both
        aircraft accelerating toward each other through the lag, the own one assumed
        as agile as its neighbours); None with ``"speed"``."""
        if self.clearance == "speed":
            return None
        return 2.0 * self.neighbour_accel_mps2 * response_time_s


CLEARANCE_SPEEDS = ("speed", "closing")
"""Values of :attr:`SeparationParams.clearance`."""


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
    p, w, rt = state_reports("report_region", positions_xy, velocities_xy, report_t)
    if not (max_speed_mps > 0.0 and max_accel_mps2 > 0.0):
        raise ValueError(
            f"report_region: expected positive limits, got {max_speed_mps}, {max_accel_mps2}"
        )
    return _region_kernel(
        np.ascontiguousarray(p), np.ascontiguousarray(w), np.ascontiguousarray(rt), float(t),
        float(max_speed_mps), float(max_accel_mps2),
    )  # fmt: skip


@njit(cache=True)
def _region_kernel(p, w, rt, t, v, a):
    # :func:`report_region` per report, in numpy's order of operations.
    m = p.shape[0]
    centres, radii = np.empty((m, 2)), np.empty(m)
    horizon = v / a
    for i in range(m):
        age = max(t - rt[i], 0.0)
        tau = min(age, horizon)
        radii[i] = 0.5 * a * tau * tau + v * (age - tau)
        centres[i, 0] = p[i, 0] + w[i, 0] * tau
        centres[i, 1] = p[i, 1] + w[i, 1] * tau
    return centres, radii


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
    closing_margin_mps: float | None = None,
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
    closing_margin_mps : float or None
        As for :func:`stopping_clearance` (the speed added to the closing speed, m/s):
        the closing speed's bound grows by it.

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
        if closing_margin_mps is not None:
            v_stop += closing_margin_mps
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
