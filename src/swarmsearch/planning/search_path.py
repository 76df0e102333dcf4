"""Perimeter search: the waypoints that fly an aircraft round a hiding place.

Paper, Search Sequencing: "'searching' a hide area, means simply flying around the
perimeter of the search area." The path is the detected rectangle grown by a
stand-off on every side, flown counterclockwise at the mapping altitude (the climb
rule keeps the vertical clearance over roofs), starting from the corner nearest the
aircraft and closing the loop there.

Stand-off. The fugitive surrenders when an aircraft comes within the surrender radius
of him (horizontally). A point inside a rectangle of width W is at most W/2 from its
nearest long side, so a loop at stand-off s passes within W/2 + s of every point of
the building: with the default s = 5 m, every point of a building up to 20 m wide is
within a 15 m radius. Wider buildings get inner passes along the length axis until
that bound holds (documented in :func:`perimeter_waypoints`).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray


def rectangle_corners(
    center_xy: ArrayLike, length_m: float, width_m: float, heading_rad: float
) -> NDArray[np.float64]:
    """Corners of a rectangle, counterclockwise from the (-L/2, -W/2) corner, shape (4, 2).

    >>> rectangle_corners([0, 0], 4, 2, 0.0).tolist()
    [[-2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [-2.0, 1.0]]
    """
    c = np.asarray(center_xy, dtype=float)
    u = np.array([math.cos(heading_rad), math.sin(heading_rad)])
    v = np.array([-u[1], u[0]])
    hl, hw = 0.5 * length_m, 0.5 * width_m
    return np.array(
        [c - hl * u - hw * v, c + hl * u - hw * v, c + hl * u + hw * v, c - hl * u + hw * v]
    )


def perimeter_waypoints(
    center_xy: ArrayLike,
    length_m: float,
    width_m: float,
    heading_rad: float,
    *,
    start_xy: ArrayLike,
    standoff_m: float = 5.0,
    spacing_m: float = 10.0,
    coverage_radius_m: float | None = None,
) -> NDArray[np.float64]:
    """Waypoints of one counterclockwise loop round a rectangle at a stand-off.

    Parameters
    ----------
    center_xy : array_like of shape (2,)
        Rectangle centre, metres.
    length_m, width_m : float
        Rectangle sides, metres (length along ``heading_rad``).
    heading_rad : float
        Direction of the length axis, radians counterclockwise from east.
    start_xy : array_like of shape (2,)
        Aircraft position; the loop starts at the grown rectangle's nearest corner.
    standoff_m : float
        Distance the loop keeps outside the rectangle, metres (>= 0).
    spacing_m : float
        Maximum distance between consecutive waypoints along the loop, metres.
    coverage_radius_m : float, optional
        If given and ``width_m / 2 + standoff_m`` exceeds it, inner passes along the
        length axis are appended (a back-and-forth over the roof) so that every point
        of the rectangle is within this distance of the path.

    Returns
    -------
    ndarray of shape (K, 2)
        Waypoints, metres; the first equals the last (a closed loop).

    Examples
    --------
    >>> w = perimeter_waypoints([0, 0], 20, 10, 0.0, start_xy=[30, 30], standoff_m=5,
    ...                         spacing_m=100)
    >>> w[0].tolist(), w[-1].tolist(), len(w)
    ([15.0, 10.0], [15.0, 10.0], 5)
    """
    if not (standoff_m >= 0 and spacing_m > 0 and length_m > 0 and width_m > 0):
        raise ValueError(
            "perimeter_waypoints: expected positive length, width and spacing and a "
            f"non-negative stand-off, got {length_m}, {width_m}, {spacing_m}, {standoff_m}"
        )
    corners = rectangle_corners(
        center_xy, length_m + 2 * standoff_m, width_m + 2 * standoff_m, heading_rad
    )
    start = np.asarray(start_xy, dtype=float)
    first = int(np.argmin(np.hypot(*(corners - start).T)))
    ring = np.roll(corners, -first, axis=0)
    ring = np.vstack([ring, ring[:1]])
    points = [ring[0]]
    for a, b in itertools.pairwise(ring):
        n = max(1, math.ceil(math.dist(a, b) / spacing_m))
        for k in range(1, n + 1):
            points.append(a + (b - a) * (k / n))
    path = np.array(points)
    if coverage_radius_m is not None and 0.5 * width_m + standoff_m > coverage_radius_m:
        path = np.vstack(
            [
                path,
                _inner_passes(
                    center_xy, length_m, width_m, heading_rad, path[-1], coverage_radius_m
                ),
            ]
        )
    return path


def _inner_passes(center_xy, length_m, width_m, heading_rad, from_xy, radius_m):
    # Parallel passes along the length axis, 2 * radius apart, covering the width.
    n = max(1, math.ceil(width_m / (2.0 * radius_m)))
    c = np.asarray(center_xy, dtype=float)
    u = np.array([math.cos(heading_rad), math.sin(heading_rad)])
    v = np.array([-u[1], u[0]])
    offsets = (np.arange(n) + 0.5) * (width_m / n) - 0.5 * width_m
    passes = []
    for k, off in enumerate(offsets):
        a, b = c + off * v - 0.5 * length_m * u, c + off * v + 0.5 * length_m * u
        passes.extend([a, b] if k % 2 == 0 else [b, a])
    passes = np.array(passes)
    if math.dist(from_xy, passes[-1]) < math.dist(from_xy, passes[0]):
        passes = passes[::-1]
    return passes
