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
from numpy.typing import NDArray

from swarmsearch.mapping.evidence_grid import EvidenceGrid
from swarmsearch.mapping.height_map import HeightMap
from swarmsearch.sensors.readings import LaserScan
from swarmsearch.vehicles.state import State

__all__ = ["LaserHeightModel", "ScanPoints", "insert_scan", "scan_to_world"]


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
        for name in ("angular_sigma_rad", "surface_sigma_m"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ValueError(f"LaserHeightModel.{name}: expected a number >= 0, got {v!r}")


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
    """

    t: float
    origin: NDArray[np.float64]
    endpoints: NDArray[np.float64]
    hit: NDArray[np.bool_]
    variance: NDArray[np.float64]

    @property
    def points(self) -> NDArray[np.float64]:
        """The returns only, shape (K, 3)."""
        return self.endpoints[self.hit]

    @property
    def point_variance(self) -> NDArray[np.float64]:
        """Height variance of the returns only, shape (K,)."""
        return self.variance[self.hit]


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
    m = LaserHeightModel() if model is None else model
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
    hit = np.isfinite(ranges)
    if np.any(ranges[hit] < 0):
        raise ValueError("LaserScan.ranges: expected ranges >= 0 (nan for no return)")
    R = estimate.R_world_body
    origin = estimate.position + R @ np.asarray(scan.origin_body, dtype=np.float64)
    norm = np.linalg.norm(d_body, axis=1, keepdims=True)
    if not np.all(norm > 0) or not np.all(np.isfinite(norm)):
        raise ValueError("LaserScan.directions_body: expected finite non-zero directions")
    # Directions are documented as unit vectors; normalising costs little and keeps the
    # variance model honest if a caller's are not.
    u = (d_body / norm) @ R.T
    r = np.where(hit, ranges, scan.max_range)
    endpoints = origin + u * r[:, None]
    uz2 = u[:, 2] * u[:, 2]
    var = (
        scan.range_sigma**2 * uz2
        + (r * m.angular_sigma_rad) ** 2 * (1.0 - uz2)
        + m.surface_sigma_m**2
    )
    var = np.where(hit, var, np.inf)
    return ScanPoints(float(scan.t), origin, endpoints, hit, var)


def insert_scan(
    height_map: HeightMap | None,
    evidence_grid: EvidenceGrid | None,
    scan: LaserScan,
    estimate: State,
    *,
    model: LaserHeightModel | None = None,
) -> NDArray[np.int64]:
    """Insert one laser scan into the height map and the evidence grid (either may be None).

    The returns go to ``height_map.insert_points`` at the scan time; every beam (returns
    as hits, no-returns as misses up to the maximum range) to
    ``evidence_grid.insert_rays`` as one scan.

    Returns
    -------
    ndarray of int64, shape (K,)
        Sorted unique flat indices of the height-map cells that changed (empty without
        a height map): what the agent shares next.
    """
    sp = scan_to_world(scan, estimate, model=model)
    if evidence_grid is not None:
        evidence_grid.insert_rays(sp.origin, sp.endpoints, sp.hit)
    if height_map is None:
        return np.empty(0, dtype=np.int64)
    return height_map.insert_points(sp.points, sp.point_variance, sp.t)
