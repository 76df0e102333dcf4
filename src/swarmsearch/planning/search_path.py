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

Outline loops (issue 14, ``SearchParams.loop = "outline"``): :func:`outline_waypoints`
flies the building's outline grown by the stand-off instead, so an L is circled
round its own walls and not round the rectangle that holds its yard, with inner
passes over whatever part of the outline stays beyond the surrender radius;
:func:`loop_waypoints` chooses between the two.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.geometry.polygon import orient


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


def _closed_loop(vertices: NDArray[np.float64], start_xy: ArrayLike, spacing_m: float):
    """A closed loop through ``vertices`` (K, 2), m, starting at the one nearest
    ``start_xy`` and back to it, each edge cut into steps of at most ``spacing_m``;
    shape (M, 2)."""
    start = np.asarray(start_xy, dtype=float)
    first = int(np.argmin(np.hypot(*(vertices - start).T)))
    ring = np.roll(vertices, -first, axis=0)
    ring = np.vstack([ring, ring[:1]])
    points = [ring[0]]
    for a, b in itertools.pairwise(ring):
        n = max(1, math.ceil(math.dist(a, b) / spacing_m))
        for k in range(1, n + 1):
            points.append(a + (b - a) * (k / n))
    return np.array(points)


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
    path = _closed_loop(corners, start_xy, spacing_m)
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


LOOP_SHAPES = ("rectangle", "outline")
"""What a perimeter loop follows: the fitted rectangle (the paper's) or the outline."""


def outline_waypoints(
    outline: ArrayLike,
    holes: tuple[ArrayLike, ...] = (),
    *,
    start_xy: ArrayLike,
    standoff_m: float = 5.0,
    spacing_m: float = 10.0,
    coverage_radius_m: float | None = None,
    heading_rad: float = 0.0,
) -> NDArray[np.float64]:
    """Waypoints of one counterclockwise loop round a building's outline at a stand-off.

    The outline (holes ignored: a courtyard is not flown round) is grown by the
    stand-off (a shapely buffer with mitred corners, so an L's inner corner is cut,
    not rounded into many points) and simplified to a tenth of the stand-off; the loop
    starts at its vertex nearest the aircraft and closes there. Where points of the
    outline stay further than ``coverage_radius_m`` from the loop, inner passes follow:
    back and forth along ``heading_rad``, ``2 * coverage_radius_m`` apart across the
    uncovered part, each pass from the first to the last point where its line meets the
    outline.

    Parameters
    ----------
    outline : array_like of shape (K, 2)
        Outer ring, metres (either orientation).
    holes : tuple of array_like of shape (K_i, 2)
        Interior rings (only the inner passes' coverage test reads them).
    start_xy : array_like of shape (2,)
        Aircraft position, metres.
    standoff_m, spacing_m : float
        As :func:`perimeter_waypoints`.
    coverage_radius_m : float, optional
        If given, inner passes make every point of the outline within this of the path.
    heading_rad : float
        Direction of the inner passes, radians CCW from east (the building's length
        axis).

    Returns
    -------
    ndarray of shape (K, 2)
        Waypoints, metres; the loop's first point equals its last.

    >>> sq = [[0, 0], [20, 0], [20, 10], [0, 10]]
    >>> w = outline_waypoints(sq, start_xy=[30, 30], standoff_m=5, spacing_m=100)
    >>> w[0].tolist(), w[-1].tolist(), len(w)
    ([25.0, 15.0], [25.0, 15.0], 5)
    """
    if not (standoff_m >= 0 and spacing_m > 0):
        raise ValueError(
            "outline_waypoints: expected a positive spacing and a non-negative stand-off, "
            f"got {spacing_m}, {standoff_m}"
        )
    poly = shapely.Polygon(outline, [np.asarray(h) for h in holes])
    if not poly.is_valid:
        poly = poly.buffer(0)
    if poly.is_empty or poly.area <= 0:
        raise ValueError("outline_waypoints: expected an outline of positive area")
    shell = shapely.Polygon(poly.exterior) if poly.geom_type == "Polygon" else poly.convex_hull
    grown = shell.buffer(standoff_m, join_style="mitre", mitre_limit=2.0) if standoff_m else shell
    grown = grown.simplify(0.1 * max(standoff_m, 1.0))
    grown = orient(grown, 1.0)
    path = _closed_loop(np.asarray(grown.exterior.coords, dtype=float)[:-1], start_xy, spacing_m)
    if coverage_radius_m is None:
        return path
    loop_line = shapely.LineString(path)
    uncovered = poly.difference(loop_line.buffer(coverage_radius_m))
    if uncovered.is_empty or uncovered.area < 1e-6 * poly.area:
        return path
    passes = _outline_passes(poly, uncovered, heading_rad, coverage_radius_m)
    if not len(passes):
        return path
    if math.dist(path[-1], passes[-1]) < math.dist(path[-1], passes[0]):
        passes = passes[::-1]
    return np.vstack([path, passes])


def _outline_passes(poly, uncovered, heading_rad, radius_m):
    # Lines along the heading, 2 * radius apart across the uncovered part's extent,
    # each clipped to the outline's span on it.
    u = np.array([math.cos(heading_rad), math.sin(heading_rad)])
    v = np.array([-u[1], u[0]])
    pts = np.asarray(poly.exterior.coords)
    free = np.vstack(
        [np.asarray(g.exterior.coords) for g in getattr(uncovered, "geoms", [uncovered])]
    )
    along = pts @ u
    lo, hi = float((free @ v).min()), float((free @ v).max())
    n = max(1, math.ceil((hi - lo) / (2.0 * radius_m)))
    offsets = lo + (np.arange(n) + 0.5) * ((hi - lo) / n)
    reach = float(along.max() - along.min()) + 1.0
    out = []
    for k, off in enumerate(offsets):
        a = u * (along.min() - 1.0) + v * off
        line = shapely.LineString([a, a + u * (reach + 1.0)])
        seg = line.intersection(poly)
        if seg.is_empty:
            continue
        c = np.vstack([np.asarray(g.coords) for g in getattr(seg, "geoms", [seg])])
        s = c @ u
        p, q = c[int(np.argmin(s))], c[int(np.argmax(s))]
        out.extend([p, q] if k % 2 == 0 else [q, p])
    return np.array(out).reshape(-1, 2)


def loop_waypoints(
    building,
    *,
    shape: str,
    start_xy: ArrayLike,
    standoff_m: float = 5.0,
    spacing_m: float = 10.0,
    coverage_radius_m: float | None = None,
) -> NDArray[np.float64]:
    """The search loop round a detected building: its outline's or its rectangle's.

    ``shape`` is ``"rectangle"`` (:func:`perimeter_waypoints`, the paper's) or
    ``"outline"`` (:func:`outline_waypoints`; a building without an outline, one
    received over the radio, gets the rectangle's). ``building`` is a
    :class:`~swarmsearch.planning.buildings.DetectedBuilding`.
    """
    if shape not in LOOP_SHAPES:
        raise ValueError(f"shape: expected one of {', '.join(LOOP_SHAPES)}, got {shape!r}")
    if shape == "outline" and building.outline is not None:
        return outline_waypoints(
            building.outline,
            building.holes,
            start_xy=start_xy,
            standoff_m=standoff_m,
            spacing_m=spacing_m,
            coverage_radius_m=coverage_radius_m,
            heading_rad=building.heading_rad,
        )
    return perimeter_waypoints(
        building.center_xy,
        building.length_m,
        building.width_m,
        building.heading_rad,
        start_xy=start_xy,
        standoff_m=standoff_m,
        spacing_m=spacing_m,
        coverage_radius_m=coverage_radius_m,
    )
