"""From a laser scan and the navigation estimate to map updates, on the aircraft.

:func:`scan_to_world` places each beam in the world with the aircraft's own estimate
(:class:`~swarmsearch.vehicles.state.State`, what its DGPS/INS reports), never with the
truth: ``origin = p + R_world_body @ origin_body``, a return at
``origin + R_world_body @ (range * d_body)``, a beam without return at the maximum
range. :func:`insert_scan` feeds the returns to the height map and every beam to the
evidence grid.

Height variance of a return (the measurement model handed to the height map)::

    var_z = (range_sigma * |u_z|)^2                    # range noise along the beam
          + (range * angular_sigma)^2 * (1 - u_z^2)    # pointing error across it
          + surface_sigma^2                            # the cell is one height

with ``u`` the unit beam direction in the world. The first term is the scanner's
range noise projected on z. The second is the beam's angular uncertainty (its
divergence and the attitude estimate's error) times the range: tilting a beam by a
small angle moves its end by ``range * angle`` perpendicular to the beam, and the
vertical share of that perpendicular is ``sqrt(1 - u_z^2)``; for the near-horizontal
beams of a nose-mounted scanner this term dominates at long range. The third accounts
for the beam's footprint landing anywhere in a map cell whose surface is not flat: the
2.5D map stores one height per 10 ft cell, so returns from one cell spread by the
surface's own relief even with a perfect sensor. It keeps one cell's returns within
the fusion gate of each other; steps larger than that (a roof edge) are handled by the
height map's top-surface rule, not by the variance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from swarmsearch.mapping.evidence_grid import EvidenceGrid
from swarmsearch.mapping.height_map import HeightMap
from swarmsearch.sensors.readings import LaserScan
from swarmsearch.validate import nonnegative
from swarmsearch.vehicles.state import State

__all__ = [
    "LaserHeightModel",
    "ScanPoints",
    "insert_scan",
    "insert_scan_points",
    "scan_to_world",
    "shift_scan",
    "surface_points",
]


@dataclass(frozen=True)
class LaserHeightModel:
    """Height-error model of a laser return (see the module docstring).

    Attributes
    ----------
    angular_sigma_rad : float
        1-sigma pointing error of a beam, rad. Default 0.25 deg: the LD-MRS layer is
        0.8 deg tall (REFERENCE.md), a uniform spread of 0.8 / sqrt(12) = 0.23 deg,
        plus a few hundredths of a degree of attitude estimate error.
    surface_sigma_m : float
        1-sigma height relief of the surface within one map cell, m. Default 0.1 m:
        gentle ground (a 10 % slope over a 3 m cell spreads heights by 0.3 / sqrt(12)).
    """

    angular_sigma_rad: float = math.radians(0.25)
    surface_sigma_m: float = 0.1

    def __post_init__(self) -> None:
        nonnegative(self, "angular_sigma_rad", "surface_sigma_m")


_DEFAULT_MODEL = LaserHeightModel()
"""The model a scan is placed with when none is given (built once: it is immutable, and
a validated dataclass per scan cost a tenth of :func:`scan_to_world`)."""


@dataclass(frozen=True)
class ScanPoints:
    """A laser scan placed in the world with the navigation estimate.

    Attributes
    ----------
    t : float
        Scan time, s.
    origin : ndarray of shape (3,)
        Sensor position, world ENU m.
    endpoints : ndarray of shape (N, 3)
        Each beam's return, or its point at maximum range if it returned nothing.
    hit : ndarray of shape (N,), bool
        Which beams returned.
    variance : ndarray of shape (N,)
        Height variance of each return, m^2; ``inf`` for beams without return.
    points : ndarray of shape (K, 3)
        The returns only, ``endpoints[hit]`` (what the height map takes).
    point_variance : ndarray of shape (K,)
        ``variance[hit]``.
    """

    t: float
    origin: NDArray[np.float64]
    endpoints: NDArray[np.float64]
    hit: NDArray[np.bool_]
    variance: NDArray[np.float64]
    points: NDArray[np.float64]
    point_variance: NDArray[np.float64]


@njit(cache=True)
def _scan_kernel(R, position, origin_body, dirs, ranges, max_range, s_r, s_a, s_s):
    # The module docstring's geometry and variance model, one pass over the beams.
    # err: 0 ok, 1 a direction is zero or not finite, 2 a range is negative.
    n = ranges.size
    origin = np.empty(3)
    for a in range(3):
        origin[a] = position[a] + (
            R[a, 0] * origin_body[0] + R[a, 1] * origin_body[1] + R[a, 2] * origin_body[2]
        )
    endpoints = np.empty((n, 3))
    hit = np.empty(n, np.bool_)
    var = np.empty(n)
    k = 0
    for i in range(n):
        dx, dy, dz = dirs[i, 0], dirs[i, 1], dirs[i, 2]
        norm = math.sqrt(dx * dx + dy * dy + dz * dz)
        if not (norm > 0 and math.isfinite(norm)):
            return origin, endpoints, hit, var, endpoints[:0], var[:0], 1
        # Directions are documented as unit vectors; normalising costs little and
        # keeps the variance model honest if a caller's are not.
        dx, dy, dz = dx / norm, dy / norm, dz / norm
        uz = R[2, 0] * dx + R[2, 1] * dy + R[2, 2] * dz
        r = ranges[i]
        h = math.isfinite(r)
        if h and r < 0:
            return origin, endpoints, hit, var, endpoints[:0], var[:0], 2
        if not h:
            r = max_range
        for a in range(3):
            u = R[a, 0] * dx + R[a, 1] * dy + R[a, 2] * dz
            endpoints[i, a] = origin[a] + r * u
        hit[i] = h
        if h:
            uz2 = min(uz * uz, 1.0)
            var[i] = (s_r * s_r) * uz2 + (r * s_a) ** 2 * (1.0 - uz2) + s_s * s_s
            k += 1
        else:
            var[i] = np.inf
    points = np.empty((k, 3))
    pvar = np.empty(k)
    j = 0
    for i in range(n):
        if hit[i]:
            points[j, 0] = endpoints[i, 0]
            points[j, 1] = endpoints[i, 1]
            points[j, 2] = endpoints[i, 2]
            pvar[j] = var[i]
            j += 1
    return origin, endpoints, hit, var, points, pvar, 0


def scan_to_world(
    scan: LaserScan, estimate: State, *, model: LaserHeightModel | None = None
) -> ScanPoints:
    """Place a laser scan in the world frame with the aircraft's navigation estimate.

    Parameters
    ----------
    scan : LaserScan
        Ranges (``nan`` = no return) along body-frame beam directions.
    estimate : State
        The navigation estimate at the scan time (position, attitude).
    model : LaserHeightModel, optional
        Height-error model of a return.

    Returns
    -------
    ScanPoints

    Examples
    --------
    A level aircraft at 20 m looking straight down sees the ground at z = 0:

    >>> scan = LaserScan(0.0, np.array([20.0, np.nan]), np.array([[0, 0, -1.0], [1.0, 0, 0]]),
    ...                  np.zeros(3), 60.0, 0.1)
    >>> sp = scan_to_world(scan, State(position=[5.0, 0.0, 20.0]))
    >>> sp.endpoints
    array([[ 5.,  0.,  0.],
           [65.,  0., 20.]])
    >>> sp.hit, np.round(sp.variance, 4)
    (array([ True, False]), array([0.02,  inf]))
    """
    m = _DEFAULT_MODEL if model is None else model
    ranges = np.asarray(scan.ranges, dtype=np.float64)
    d_body = np.asarray(scan.directions_body, dtype=np.float64)
    if ranges.ndim != 1 or d_body.shape != (ranges.size, 3):
        raise ValueError(
            f"LaserScan: expected ranges (N,) and directions_body (N, 3), got {ranges.shape} "
            f"and {d_body.shape}"
        )
    if not (math.isfinite(scan.max_range) and scan.max_range > 0):
        raise ValueError(f"LaserScan.max_range: expected a positive number, got {scan.max_range}")
    if not (math.isfinite(scan.range_sigma) and scan.range_sigma >= 0):
        raise ValueError(f"LaserScan.range_sigma: expected a number >= 0, got {scan.range_sigma}")
    origin, endpoints, hit, var, points, pvar, err = _scan_kernel(
        np.ascontiguousarray(estimate.R_world_body),
        np.ascontiguousarray(estimate.position, dtype=np.float64),
        np.ascontiguousarray(scan.origin_body, dtype=np.float64).reshape(3),
        np.ascontiguousarray(d_body),
        np.ascontiguousarray(ranges),
        float(scan.max_range),
        float(scan.range_sigma),
        float(m.angular_sigma_rad),
        float(m.surface_sigma_m),
    )
    if err == 1:
        raise ValueError("LaserScan.directions_body: expected finite non-zero directions")
    if err == 2:
        raise ValueError("LaserScan.ranges: expected ranges >= 0 (nan for no return)")
    return ScanPoints(float(scan.t), origin, endpoints, hit, var, points, pvar)


def insert_scan(
    height_map: HeightMap | None,
    evidence_grid: EvidenceGrid | None,
    scan: LaserScan,
    estimate: State,
    *,
    model: LaserHeightModel | None = None,
    evidence_stride: int = 1,
) -> NDArray[np.int64]:
    """Insert one laser scan into the height map and the evidence grid (either may be None).

    The returns go to ``height_map.insert_points`` at the scan time; every
    ``evidence_stride``-th beam in scan order (returns as hits, no-returns as misses up
    to the maximum range) to ``evidence_grid.queue_rays`` as one scan (folded in when
    the grid is read). A stride above 1 thins beams that are far closer together than a
    voxel: the LD-MRS model orders its beams by layer, then azimuth, so a stride
    dividing the azimuth count thins every layer evenly (0.25 deg steps are 0.27 m
    apart at 61 m; a 3 m voxel holds ~11).

    Returns
    -------
    ndarray of int64, shape (K,)
        Sorted unique flat indices of the height-map cells that changed (empty without
        a height map): what the agent shares next.
    """
    if evidence_stride < 1:
        raise ValueError(f"evidence_stride: expected at least 1, got {evidence_stride}")
    sp = scan_to_world(scan, estimate, model=model)
    if evidence_grid is not None:
        k = evidence_stride
        evidence_grid.queue_rays(sp.origin, sp.endpoints[::k], sp.hit[::k])
    if height_map is None:
        return np.empty(0, dtype=np.int64)
    return height_map.insert_points(surface_points(sp, scan.range_sigma), sp.point_variance, sp.t)


def insert_scan_points(
    height_map: HeightMap | None,
    evidence_grid: EvidenceGrid | None,
    sp: ScanPoints,
    range_sigma_m: float,
    *,
    offset: NDArray[np.float64] | None = None,
    extra_variance: float = 0.0,
    evidence_stride: int = 1,
) -> NDArray[np.int64]:
    """As :func:`insert_scan` for a scan already placed, moved by ``offset`` first.

    Parameters
    ----------
    height_map, evidence_grid : HeightMap or None, EvidenceGrid or None
    sp : ScanPoints
        The placed scan.
    range_sigma_m : float
        The scanner's range sigma, m (see :func:`surface_points`).
    offset : ndarray of shape (3,), optional
        Added to the sensor origin and to every point, world ENU m (a registration).
    extra_variance : float
        Added to every return's height variance, m^2 (>= 0): the placement's own
        uncertainty.
    evidence_stride : int
        As in :func:`insert_scan`.

    Returns
    -------
    ndarray of int64, shape (K,)
        Sorted unique flat indices of the changed height-map cells.
    """
    if evidence_stride < 1:
        raise ValueError(f"evidence_stride: expected at least 1, got {evidence_stride}")
    if not (math.isfinite(extra_variance) and extra_variance >= 0):
        raise ValueError(f"extra_variance: expected a number >= 0, got {extra_variance}")
    if offset is not None:
        sp = shift_scan(sp, offset)
    if evidence_grid is not None:
        k = evidence_stride
        evidence_grid.queue_rays(sp.origin, sp.endpoints[::k], sp.hit[::k])
    if height_map is None:
        return np.empty(0, dtype=np.int64)
    var = sp.point_variance + extra_variance if extra_variance else sp.point_variance
    return height_map.insert_points(surface_points(sp, range_sigma_m), var, sp.t)


def shift_scan(sp: ScanPoints, offset: NDArray[np.float64]) -> ScanPoints:
    """The scan moved by ``offset`` (world ENU m, shape (3,)): origin, endpoints, returns.

    A zero offset gives ``sp`` itself.
    """
    d = np.asarray(offset, dtype=np.float64).reshape(3)
    if not np.any(d != 0.0):
        return sp
    return ScanPoints(
        sp.t, sp.origin + d, sp.endpoints + d, sp.hit, sp.variance, sp.points + d,
        sp.point_variance,
    )  # fmt: skip


def surface_points(sp: ScanPoints, range_sigma_m: float) -> NDArray[np.float64]:
    """Where the height map bins each return: two range sigmas further along its beam.

    A return lies on the first surface along the beam, within the range noise. Binned
    where it was measured, a hit on a wall face that noise put a few centimetres short
    of the wall lands in the open cell in front of it whenever the wall lies on a cell
    boundary, and the top-surface rule keeps that phantom roof. Moved two sigma further
    along the beam's ground track (its height unchanged) it lands on the wall's side;
    a roof or ground return moves by the same few centimetres, far below a 3 m cell.

    Returns
    -------
    ndarray of shape (K, 3)
        The returns of ``sp.points``, shifted horizontally.
    """
    points = np.array(sp.points, dtype=np.float64)
    if len(points):
        origin = np.ascontiguousarray(sp.origin, dtype=np.float64)
        _push_along_ground_track(points, origin, 2.0 * float(range_sigma_m))
    return points


@njit(cache=True)
def _push_along_ground_track(points, origin, shift):
    # points (K, 3) in place: each moved ``shift`` metres horizontally away from
    # ``origin`` (3,), the same operations in the same order as the numpy expression
    # it replaced (``u / max(n, 1e-9) * shift`` where n > 1e-9), so the sums are
    # bit for bit; one pass instead of nine temporaries a scan.
    for i in range(points.shape[0]):
        ux = points[i, 0] - origin[0]
        uy = points[i, 1] - origin[1]
        n = math.hypot(ux, uy)
        if n > 1e-9:
            points[i, 0] += (ux / n) * shift
            points[i, 1] += (uy / n) * shift
