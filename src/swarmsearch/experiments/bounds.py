"""Lower bounds on mapping time, efficiency, and a scale-independent mapping time.

Two bounds that no strategy can beat in this simulator (issue #5 part 5; REFERENCE.md,
"Bounds on mapping time"; the reasoning, and what the bounds ignore, is written out in
``docs/experiments.md``):

* **Sweep bound.** ``N`` aircraft with effective swath ``w`` flying at most ``v``
  bring at most ``N * w * v`` new square metres into view each second, so seeing the
  unseen area ``A`` takes ``T_sweep = A / (N * w * v)``. Every map starts empty, so
  ``A`` is the whole search area (times the share of it that must be seen).
* **Reach bound.** Every cell of the area must come within the sensor's reach ``R``
  of some aircraft, and an aircraft moves at most ``v`` from its start, so
  ``T_reach = max over cells c of min over aircraft i of (d(x_i, c) - R) / v``,
  clipped at 0, with ``d`` the distance from the start to the nearest point of the
  cell (on the 10 ft map grid, the grid the agents measure coverage on).

The bound is ``max(T_sweep, T_reach)``. :func:`efficiency` is ``bound / actual`` (1 is
unbeatable) and :func:`scale_free_time` is the mapping time in units of the sweep
bound's ``A / (N w v)``: a measure of a search task that does not depend on the size
of the area, the team or the speed (1 is a perfect sweep), which the paper's
conclusions name as future work.

The swath ``w`` comes from the sensor model in level flight at the paper's mapping
altitude: the laser's flat-ground footprint width
(:meth:`~swarmsearch.sensors.laser.LaserScanner.ground_footprint`), the camera's
ground width across the image at its optical axis, the larger of the two for
``"laser+camera"``. The reach ``R`` is the farthest any return could lie from the
aircraft in ANY attitude: the sensor's slant range (laser ``max_range_m``; camera the
feature detector's ``max_range_m``) plus the mount's offset from the body origin, so
the reach bound holds even when a flare pitches the fan up.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsearch import paper
from swarmsearch.errors import ParameterError
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.sensors.camera import Camera, CameraParams
from swarmsearch.sensors.features import FeatureParams
from swarmsearch.sensors.laser import LaserParams, LaserScanner
from swarmsearch.world import Scenario, World, with_aircraft_count

__all__ = [
    "SENSORS",
    "LowerBound",
    "camera_reach_m",
    "camera_swath_m",
    "efficiency",
    "laser_reach_m",
    "laser_swath_m",
    "lower_bound",
    "reach_time_s",
    "scale_free_time",
    "sensor_reach_m",
    "sensor_swath_m",
]

SENSORS = ("laser", "camera", "laser+camera")
"""Sensor kinds an aircraft may carry (as in scenario files and ``--sensors``)."""


@dataclass(frozen=True)
class LowerBound:
    """A lower bound on the time to map one scenario at one speed with one team.

    Attributes
    ----------
    sweep_s : float
        ``unseen_area_m2 / (N * swath_m * speed)``, seconds.
    reach_s : float
        Time for the team to bring the farthest needed map cell within ``range_m``,
        seconds (0 when every cell is already within reach of a start).
    bound_s : float
        ``max(sweep_s, reach_s)``, seconds.
    swath_m : float
        The team's mean effective swath, metres (``N * swath_m`` is the team's total).
    area_m2 : float
        The search area, m^2.
    unseen_area_m2 : float
        The area that must still be seen: ``coverage * area_m2`` (maps start empty), m^2.
    range_m : float
        The largest sensor reach ``R`` in the team, metres.
    coverage : float
        Share of the area (and of its map cells) that must be seen, in (0, 1].
    """

    sweep_s: float
    reach_s: float
    bound_s: float
    swath_m: float
    area_m2: float
    unseen_area_m2: float
    range_m: float
    coverage: float = 1.0


def _positive(value: float, name: str) -> float:
    """``value`` as a float, or a :class:`ParameterError` naming the argument ``name``.

    A number the user chose (speed, coverage, team size, sensor) is refused with a
    ParameterError; a malformed array (``starts_xy``'s shape) is the caller's bug and
    stays a plain ``ValueError``.
    """
    v = float(value)
    if not (v > 0 and math.isfinite(v)):
        raise ParameterError(f"{name}: expected a positive number, got {value!r}")
    return v


def laser_swath_m(
    params: LaserParams | None = None, *, altitude_m: float = paper.MAPPING_ALTITUDE_M
) -> float:
    """The laser's effective swath (:meth:`~swarmsearch.sensors.laser.LaserScanner.swath_m`), m.

    >>> round(laser_swath_m(), 1)
    81.0
    """
    return LaserScanner(params).swath_m(altitude_m)


def camera_swath_m(
    params: CameraParams | None = None, *, altitude_m: float = paper.MAPPING_ALTITUDE_M
) -> float:
    """The camera's effective swath (:meth:`~swarmsearch.sensors.camera.Camera.swath_m`), m.

    >>> round(camera_swath_m(), 1)
    45.2
    """
    return Camera(params).swath_m(altitude_m)


def laser_reach_m(params: LaserParams | None = None) -> float:
    """The farthest a laser return can lie from the aircraft, horizontally, in any attitude, m.

    The slant range limit plus the scanner's offset from the body origin: a horizontal
    distance never exceeds the 3D one, whatever the roll and pitch.

    >>> round(laser_reach_m(), 2)
    62.49
    """
    p = params or LaserParams()
    return float(p.max_range_m + np.linalg.norm(p.mount_offset_m))


def camera_reach_m(
    params: CameraParams | None = None, features: FeatureParams | None = None
) -> float:
    """The farthest a camera-mapped point can lie from the aircraft, horizontally, m.

    The feature detector's range limit (:class:`~swarmsearch.sensors.features.FeatureParams`
    ``max_range_m``, 150 m by default: beyond it texture blurs) plus the camera's
    offset from the body origin. In level flight the image's top edge meets flat
    ground nearer (110 m), but a nose-up flare lifts it, so the range limit is the
    one that holds in any attitude.

    >>> round(camera_reach_m(), 2)
    151.26
    """
    p = params or CameraParams()
    f = features or FeatureParams()
    return float(f.max_range_m + np.linalg.norm(p.mount_offset_m))


def sensor_swath_m(
    sensor: str,
    *,
    laser_params: LaserParams | None = None,
    camera_params: CameraParams | None = None,
    altitude_m: float = paper.MAPPING_ALTITUDE_M,
) -> float:
    """Effective swath of one sensor kind (``"laser"``, ``"camera"``, ``"laser+camera"``), m.

    ``"laser+camera"`` takes the larger: the two look at much the same ground ahead.

    >>> sensor_swath_m("laser+camera") == sensor_swath_m("laser")
    True
    """
    kind = _kind(sensor)
    swaths = []
    if "laser" in kind:
        swaths.append(laser_swath_m(laser_params, altitude_m=altitude_m))
    if "camera" in kind:
        swaths.append(camera_swath_m(camera_params, altitude_m=altitude_m))
    return max(swaths)


def sensor_reach_m(
    sensor: str,
    *,
    laser_params: LaserParams | None = None,
    camera_params: CameraParams | None = None,
    feature_params: FeatureParams | None = None,
) -> float:
    """Reach ``R`` of one sensor kind, m (the larger of the two for ``"laser+camera"``).

    >>> sensor_reach_m("laser+camera") == sensor_reach_m("camera")
    True
    """
    kind = _kind(sensor)
    reaches = []
    if "laser" in kind:
        reaches.append(laser_reach_m(laser_params))
    if "camera" in kind:
        reaches.append(camera_reach_m(camera_params, feature_params))
    return max(reaches)


def _kind(sensor: str) -> str:
    if sensor not in SENSORS:
        raise ParameterError(f"sensor: expected one of {', '.join(SENSORS)}, got {sensor!r}")
    return sensor


def reach_time_s(
    grid: GridSpec,
    starts_xy: ArrayLike,
    *,
    reach_m: ArrayLike,
    speed_mps: float,
    coverage: float = 1.0,
) -> float:
    """The reach bound: time until a share ``coverage`` of the cells can have been seen.

    A cell counts as seen when any return lands in it, so its distance from an
    aircraft's start is the distance to the cell's nearest point (not its centre). By
    time ``t`` aircraft ``i`` has seen only cells within ``reach_m[i] + speed * t``
    of its start. The bound is the smallest ``t`` at which at least
    ``ceil(coverage * cells)`` cells are within reach of some start.

    Parameters
    ----------
    grid : GridSpec
        The cells to be seen (the search area's map grid).
    starts_xy : array_like of shape (N, 2)
        Aircraft start positions, world (x, y), metres.
    reach_m : float or array_like of shape (N,)
        Each aircraft's sensor reach ``R``, metres (>= 0).
    speed_mps : float
        Speed limit, m/s (> 0).
    coverage : float
        Share of the cells that must be seen, in (0, 1].

    Returns
    -------
    float
        Seconds, >= 0.

    >>> g = GridSpec((0.0, 0.0), 10.0, (1, 3))       # cells [0,10], [10,20], [20,30]
    >>> reach_time_s(g, [[-5.0, 5.0]], reach_m=5.0, speed_mps=2.0)   # (25 - 5) / 2
    10.0
    >>> reach_time_s(g, [[15.0, 5.0]], reach_m=0.0, speed_mps=2.0)   # start inside
    2.5
    """
    speed = _positive(speed_mps, "speed_mps")
    cov = _coverage(coverage)
    starts = _starts(starts_xy)
    reach = np.broadcast_to(np.asarray(reach_m, dtype=float), (len(starts),))
    if np.any(~np.isfinite(reach)) or np.any(reach < 0):
        raise ValueError(f"reach_m: expected non-negative numbers, got {reach.tolist()}")
    x, y = grid.cell_centers()
    half = 0.5 * grid.resolution
    # Per aircraft, the horizontal distance still to cover before the cell's nearest
    # point is within its reach: (distance to the cell box - R), never below zero.
    dx = np.maximum(np.abs(x[..., None] - starts[:, 0]) - half, 0.0)
    dy = np.maximum(np.abs(y[..., None] - starts[:, 1]) - half, 0.0)
    gap = np.maximum(np.hypot(dx, dy) - reach, 0.0).min(axis=-1).ravel()
    k = math.ceil(cov * gap.size - 1e-9)
    # The k-th nearest cell decides: fewer cells cannot reach the share.
    return float(np.partition(gap, k - 1)[k - 1] / speed)


def _coverage(coverage: float) -> float:
    c = float(coverage)
    if not 0.0 < c <= 1.0:
        raise ParameterError(f"coverage: expected a share in (0, 1], got {coverage!r}")
    return c


def _starts(starts_xy: ArrayLike) -> NDArray[np.float64]:
    s = np.asarray(starts_xy, dtype=float)
    if s.ndim != 2 or s.shape[1] != 2 or len(s) == 0 or not np.all(np.isfinite(s)):
        raise ValueError(f"starts_xy: expected finite (x, y) rows, shape (N, 2), got {s.shape}")
    return s


def lower_bound(
    world: World | Scenario,
    *,
    speed_mps: float,
    n_aircraft: int,
    sensor: str | Sequence[str] | None = None,
    starts_xy: ArrayLike | None = None,
    laser_params: LaserParams | None = None,
    camera_params: CameraParams | None = None,
    feature_params: FeatureParams | None = None,
    coverage: float = 1.0,
    resolution_m: float = paper.MAP_RESOLUTION_M,
    altitude_m: float = paper.MAPPING_ALTITUDE_M,
) -> LowerBound:
    """A lower bound on the mapping time of any strategy: ``max(sweep, reach)``.

    Parameters
    ----------
    world : World or Scenario
        The scenario (only its search area and aircraft starts are used).
    speed_mps : float
        Commanded search speed, m/s: the aircraft never fly faster.
    n_aircraft : int
        Team size ``N`` (>= 1).
    sensor : str, sequence of str, or None
        ``"laser"``, ``"camera"`` or ``"laser+camera"`` for every aircraft, or one per
        aircraft (the last repeated, as ``--sensors`` does), or None for the sensors
        the scenario's aircraft carry (after :func:`~swarmsearch.world.with_aircraft_count`).
    starts_xy : array_like of shape (N, 2), optional
        Start positions, metres; default: the scenario's starts after
        :func:`~swarmsearch.world.with_aircraft_count`.
    laser_params, camera_params, feature_params : optional
        Sensor models (defaults: the simulator's).
    coverage : float
        Share of the area that must be seen, in (0, 1]; 1 (all of it) by default.
    resolution_m : float
        Map cell of the reach bound's grid, metres (the paper's 10 ft).
    altitude_m : float
        Height above ground of the swath's footprint, metres (the paper's 75 ft).

    Returns
    -------
    LowerBound

    Examples
    --------
    >>> from swarmsearch.world import load_scenario
    >>> b = lower_bound(load_scenario("tiny"), speed_mps=6.096, n_aircraft=1, sensor="laser")
    >>> round(b.sweep_s, 2), round(b.reach_s, 2), b.bound_s == max(b.sweep_s, b.reach_s)
    (7.29, 7.82, True)
    """
    scenario = world.scenario if isinstance(world, World) else world
    if isinstance(n_aircraft, bool) or not isinstance(n_aircraft, int | np.integer):
        raise ParameterError(f"n_aircraft: expected an integer >= 1, got {n_aircraft!r}")
    n = int(n_aircraft)
    if n < 1:
        raise ParameterError(f"n_aircraft: expected an integer >= 1, got {n_aircraft!r}")
    speed = _positive(speed_mps, "speed_mps")
    cov = _coverage(coverage)
    res = _positive(resolution_m, "resolution_m")
    team = with_aircraft_count(scenario, n)
    if sensor is None:
        kinds = [a.sensor for a in team.aircraft]
    elif isinstance(sensor, str):
        kinds = [sensor] * n
    else:
        listed = [str(s).strip() for s in sensor]
        if not listed:
            raise ParameterError("sensor: expected at least one sensor kind, got an empty list")
        kinds = [listed[min(i, len(listed) - 1)] for i in range(n)]
    if starts_xy is None:
        starts = np.array([a.position[:2] for a in team.aircraft])
    else:
        starts = _starts(starts_xy)
        if len(starts) != n:
            raise ValueError(f"starts_xy: expected {n} rows (one per aircraft), got {len(starts)}")
    kw = {"laser_params": laser_params, "camera_params": camera_params}
    swaths = np.array([sensor_swath_m(k, altitude_m=altitude_m, **kw) for k in kinds])
    reaches = np.array([sensor_reach_m(k, feature_params=feature_params, **kw) for k in kinds])
    if not np.all(swaths > 0):
        raise ParameterError(
            f"sensor: no beam reaches the ground at {altitude_m} m, so the swath is 0"
        )
    area = float(np.prod(scenario.area_size))
    unseen = cov * area
    sweep = unseen / (float(swaths.sum()) * speed)
    grid = GridSpec.covering(scenario.area_min, scenario.area_max, res)
    reach = reach_time_s(grid, starts, reach_m=reaches, speed_mps=speed, coverage=cov)
    return LowerBound(
        sweep_s=sweep,
        reach_s=reach,
        bound_s=max(sweep, reach),
        swath_m=float(swaths.mean()),
        area_m2=area,
        unseen_area_m2=unseen,
        range_m=float(reaches.max()),
        coverage=cov,
    )


def efficiency(bound_s: float, actual_s: float | None) -> float | None:
    """How close a run came to the bound: ``bound / actual`` (1 = unbeatable), or None.

    None when the run has no time (it never finished mapping) or the time is not a
    number.

    >>> efficiency(30.0, 120.0), efficiency(30.0, None)
    (0.25, None)
    """
    if actual_s is None or not math.isfinite(float(actual_s)):
        return None
    actual = float(actual_s)
    if actual <= 0:
        raise ValueError(f"actual_s: expected a positive time, got {actual_s!r}")
    return float(bound_s) / actual


def scale_free_time(
    mapping_time_s: float, *, area_m2: float, n_aircraft: int, swath_m: float, speed_mps: float
) -> float:
    """Mapping time in units of a perfect sweep, ``T / (A / (N w v))``: 1 = a perfect sweep.

    Dividing out the area, the team size, the swath and the speed leaves what is
    left of a search task once its scale is gone: the overlap, the turns, the
    detours. Tasks of any size and team are compared on it.

    >>> scale_free_time(200.0, area_m2=10000.0, n_aircraft=2, swath_m=50.0, speed_mps=5.0)
    10.0
    """
    base = _positive(area_m2, "area_m2") / (
        _positive(n_aircraft, "n_aircraft")
        * _positive(swath_m, "swath_m")
        * _positive(speed_mps, "speed_mps")
    )
    return float(mapping_time_s) / base
