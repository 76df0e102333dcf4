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
import shapely.ops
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


LOOP_SHAPES = ("rectangle", "outline", "cover")
"""What a search path follows: the fitted rectangle's perimeter (the paper's), the
outline's, or the shortest cover of the building within the surrender radius."""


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


COVER_SAMPLE_M = 0.5
"""Spacing of the points a cover path is checked on, m (the shape's boundary, and a grid
inside it). Every point of the shape lies within ``COVER_SAMPLE_M / sqrt(2)`` of a
sample, so :func:`cover_waypoints` plans for the radius less that much and the cover
holds for the whole shape, not only for the samples."""

_COVER_BAND = 1.8
"""A cover pass serves a band at most this many radii wide across it: a point at the
band's edge is then 0.9 radius from the pass and still reached from a stretch of
``2 sqrt(1 - 0.81) = 0.87`` radius along it, so passes stay short."""


def _planned_radius(radius_m: float) -> float:
    """The radius a cover plans for, m: ``radius_m`` less the samples' reach
    (:data:`COVER_SAMPLE_M`)."""
    return float(radius_m) - COVER_SAMPLE_M / math.sqrt(2.0)


def cover_band_m(radius_m: float) -> float:
    """The widest band across its direction that one pass of :func:`cover_waypoints`
    serves, metres, for a cover within ``radius_m``: a shape ``W`` wide across the
    passes gets ``ceil(W / cover_band_m(radius_m))`` of them.

    >>> round(cover_band_m(7.95), 3)
    13.674
    """
    return _COVER_BAND * _planned_radius(radius_m)


def building_shape(building) -> shapely.Polygon:
    """The area a search must cover for ``building``: its rectangle, with its outline's
    outer ring added where one is known (a moment rectangle need not hold all of an L),
    as one shapely polygon, metres. ``building`` is a
    :class:`~swarmsearch.planning.buildings.DetectedBuilding`."""
    shape = shapely.Polygon(building.corners())
    if building.outline is not None and len(building.outline) >= 3:
        ring = shapely.Polygon(building.outline)
        if not ring.is_valid:
            ring = ring.buffer(0)
        shape = shape.union(ring)
    if shape.geom_type != "Polygon":  # pieces that do not touch: cover their hull
        shape = shape.convex_hull
    return shape


def cover_waypoints(
    shape: shapely.Polygon,
    *,
    start_xy: ArrayLike,
    radius_m: float,
    heading_rad: float = 0.0,
) -> NDArray[np.float64]:
    """The waypoints of a short path that comes within ``radius_m`` of every point of
    ``shape`` (``SearchParams.loop = "cover"``), starting near ``start_xy``.

    A search only has to bring an aircraft within the surrender radius of wherever he
    may be (the paper's assumption; :mod:`swarmsearch.sim.fugitive`), so the perimeter
    loop is more than a small building needs. Two cases:

    1. **One point.** The farthest point of a polygon from any place is a vertex of its
       convex hull, so the places within ``radius_m`` of all of the shape are the
       intersection of the discs of that radius round the hull's vertices (each disc a
       32-gon inside the circle: the test errs on the safe side). When it is not
       empty, the path is its point nearest ``start_xy``: the aircraft flies no
       further than it must.
    2. **Passes.** Otherwise passes along ``heading_rad`` (the length axis): the
       shape's extent across it is cut into the fewest equal bands at most
       ``1.8 * radius_m`` wide, and each band's centre line carries the shortest
       segment that reaches the band's samples. A sample at ``a`` along the line and
       ``d`` across it is reached from the stretch ``[a - h, a + h]``,
       ``h = sqrt(r^2 - d^2)``; a segment ``[s0, s1]`` meets every such stretch when
       ``s0 <= min(a + h)`` and ``s1 >= max(a - h)``, so the shortest is
       ``[min(a + h), max(a - h)]`` (one point when that is empty). The passes are
       flown back and forth, from the band and the end nearest ``start_xy``.

    The radius is reduced by the sampling's reach (:data:`COVER_SAMPLE_M`); the caller
    takes off what flying the path may add (the waypoint radius, the map's error).

    Parameters
    ----------
    shape : shapely.Polygon
        The area to cover, metres (:func:`building_shape`).
    start_xy : array_like of shape (2,)
        Aircraft position, metres.
    radius_m : float
        Every point of ``shape`` must come within this of the path, metres (> 0.5).
    heading_rad : float
        Direction of the passes, radians CCW from east.

    Returns
    -------
    ndarray of shape (K, 2)
        Waypoints, metres, K >= 1 (no closing point: the path is open).

    >>> sq = shapely.box(0, 0, 10, 10)
    >>> cover_waypoints(sq, start_xy=[30, 5], radius_m=12).round(2).tolist()
    [[10.86, 5.0]]
    >>> cover_waypoints(shapely.box(0, 0, 40, 6), start_xy=[-20, 3], radius_m=10).round(1).tolist()
    [[9.2, 3.0], [30.8, 3.0]]
    """
    r = _planned_radius(radius_m)
    if not r > 0:
        raise ValueError(
            f"cover_waypoints: expected a radius over {COVER_SAMPLE_M}, got {radius_m}"
        )
    if shape.is_empty or shape.area <= 0:
        raise ValueError("cover_waypoints: expected a shape of positive area")
    start = np.asarray(start_xy, dtype=float)
    hull = np.asarray(shape.convex_hull.exterior.coords, dtype=float)[:-1]
    discs = [shapely.Point(v).buffer(float(radius_m) * 0.999, quad_segs=8) for v in hull]
    spot = shapely.intersection_all(discs)
    if not spot.is_empty and spot.area > 0:
        near = shapely.ops.nearest_points(spot, shapely.Point(start))[0]
        return np.array([[near.x, near.y]])
    u = np.array([math.cos(heading_rad), math.sin(heading_rad)])
    v = np.array([-u[1], u[0]])
    pts = _shape_samples(shape)
    a, d = pts @ u, pts @ v
    lo, hi = float(d.min()), float(d.max())
    n = max(1, math.ceil((hi - lo) / (_COVER_BAND * r)))
    width = (hi - lo) / n
    passes = []
    for k in range(n):
        off = lo + (k + 0.5) * width
        band = np.abs(d - off) <= 0.5 * width + 1e-9
        reach = np.sqrt(np.maximum(r * r - (d[band] - off) ** 2, 0.0))
        s0, s1 = float((a[band] + reach).min()), float((a[band] - reach).max())
        if s0 > s1:  # one point reaches the whole band: its middle
            s0 = s1 = 0.5 * (s0 + s1)
        passes.append((off, s0, s1))
    # The band nearest the start first, then across; each pass from its nearer end.
    if abs(start @ v - passes[-1][0]) < abs(start @ v - passes[0][0]):
        passes.reverse()
    out: list[NDArray[np.float64]] = []
    here = start
    for off, s0, s1 in passes:
        p, q = off * v + s0 * u, off * v + s1 * u
        if math.dist(here, q) < math.dist(here, p):
            p, q = q, p
        out.extend([p] if math.dist(p, q) < 1e-6 else [p, q])
        here = out[-1]
    return np.array(out)


def _shape_samples(shape: shapely.Polygon) -> NDArray[np.float64]:
    """Points of ``shape`` at most :data:`COVER_SAMPLE_M` apart: its rings' points and a
    grid inside it, shape (M, 2), metres."""
    rings = [shape.exterior, *shape.interiors]
    edge = np.vstack([np.asarray(shapely.segmentize(g, COVER_SAMPLE_M).coords) for g in rings])
    x0, y0, x1, y1 = shape.bounds
    gx, gy = np.meshgrid(
        np.arange(x0, x1 + COVER_SAMPLE_M, COVER_SAMPLE_M),
        np.arange(y0, y1 + COVER_SAMPLE_M, COVER_SAMPLE_M),
    )
    gx, gy = gx.ravel(), gy.ravel()
    inside = shapely.contains_xy(shape, gx, gy)
    return np.vstack([edge, np.column_stack([gx[inside], gy[inside]])])


def path_length_m(path: ArrayLike) -> float:
    """Length of the polyline ``path`` (K, 2), metres (0 for one point).

    >>> path_length_m([[0, 0], [3, 4], [3, 0]])
    9.0
    """
    p = np.asarray(path, dtype=float)
    return float(np.hypot(*np.diff(p, axis=0).T).sum()) if len(p) > 1 else 0.0


def loop_waypoints(
    building,
    *,
    shape: str,
    start_xy: ArrayLike,
    standoff_m: float = 5.0,
    spacing_m: float = 10.0,
    coverage_radius_m: float | None = None,
    cover_radius_m: float | None = None,
) -> NDArray[np.float64]:
    """The search path for a detected building: its outline's or its rectangle's loop,
    or a cover.

    ``shape`` is ``"rectangle"`` (:func:`perimeter_waypoints`, the paper's),
    ``"outline"`` (:func:`outline_waypoints`; a building without an outline, one
    received over the radio, gets the rectangle's) or ``"cover"``
    (:func:`cover_waypoints` of :func:`building_shape`, within ``cover_radius_m``,
    which it needs). ``building`` is a
    :class:`~swarmsearch.planning.buildings.DetectedBuilding`.
    """
    if shape not in LOOP_SHAPES:
        raise ValueError(f"shape: expected one of {', '.join(LOOP_SHAPES)}, got {shape!r}")
    if shape == "cover":
        if cover_radius_m is None:
            raise ValueError("loop_waypoints: a cover needs cover_radius_m")
        return cover_waypoints(
            building_shape(building),
            start_xy=start_xy,
            radius_m=cover_radius_m,
            heading_rad=building.heading_rad,
        )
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
