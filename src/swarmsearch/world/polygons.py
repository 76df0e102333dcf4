"""Plane polygon helpers for building footprints: cleaning, validity, area, distance.

A *ring* is an ndarray of shape (K, 2), float64, metres, listing a closed polygon's
vertices once each (the closing vertex is not repeated). Outer rings of buildings are
stored counterclockwise and holes clockwise, as RFC 7946 asks of GeoJSON.

The geometry is shapely's (GEOS): validity, intersection, containment, distances,
centroids. Two measures stay our own shoelace on purpose: :func:`signed_area` and
:func:`polygon_area`, whose values go into ``result.json`` (a footprint's ``area_m2``,
the union of an IoU) and are pinned bit for bit by the regression missions; GEOS sums
the same terms in another order and differs in the last bits (up to 1.5e-12 m^2 on
the built-in footprints).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

MIN_AREA_M2 = 1e-6
"""Rings with less area than this (m^2) are degenerate (collinear or repeated vertices)."""

_THIN = 1e-9
"""A ring whose convex hull is thinner than this, relative to its size, has zero area."""


def as_polygon(outer: ArrayLike, holes: Sequence[ArrayLike] = ()) -> shapely.Polygon:
    """The shapely polygon of an outer ring and its holes (rings as stored, metres).

    >>> as_polygon([[0, 0], [4, 0], [4, 4], [0, 4]], [[[1, 1], [1, 2], [2, 2], [2, 1]]]).area
    15.0
    """
    return shapely.Polygon(
        np.asarray(outer, dtype=float), [np.asarray(h, dtype=float) for h in holes]
    )


def rectangle_corners(
    center: ArrayLike, size: ArrayLike, heading_rad: float
) -> NDArray[np.float64]:
    """The four corners of a rotated rectangle, counterclockwise.

    Parameters
    ----------
    center : array_like of shape (2,)
        Centre (x, y), metres.
    size : array_like of shape (2,)
        (length, width), metres: length along the heading, width across it.
    heading_rad : float
        Direction of the length axis, radians counterclockwise from east (+x).

    Returns
    -------
    ndarray of shape (4, 2), float64
        Corners, metres, counterclockwise starting at the rear right.

    >>> rectangle_corners([0.0, 0.0], [4.0, 2.0], 0.0)
    array([[-2., -1.],
           [ 2., -1.],
           [ 2.,  1.],
           [-2.,  1.]])
    """
    half_l, half_w = 0.5 * float(size[0]), 0.5 * float(size[1])
    local = np.array([[-half_l, -half_w], [half_l, -half_w], [half_l, half_w], [-half_l, half_w]])
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    rot = np.array([[c, -s], [s, c]])
    return local @ rot.T + np.asarray(center, dtype=float)


def signed_area(ring: ArrayLike) -> float:
    """Shoelace area of a ring, m^2: positive when counterclockwise.

    >>> signed_area([[0, 0], [2, 0], [2, 1], [0, 1]])
    2.0
    >>> signed_area([[0, 0], [0, 1], [2, 1], [2, 0]])
    -2.0
    """
    p = np.asarray(ring, dtype=float)
    if len(p) < 3:
        return 0.0
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def clean_ring(ring: ArrayLike) -> NDArray[np.float64]:
    """Drop a repeated closing vertex and consecutive duplicate vertices.

    GeoJSON closes its rings (first == last) and hand-written footprints sometimes
    do; the stored form lists each vertex once.

    >>> clean_ring([[0, 0], [1, 0], [1, 0], [1, 1], [0, 0]])
    array([[0., 0.],
           [1., 0.],
           [1., 1.]])
    """
    p = np.asarray(ring, dtype=float).reshape(-1, 2)
    if len(p) == 0:
        return p
    keep = np.ones(len(p), dtype=bool)
    keep[1:] = np.any(p[1:] != p[:-1], axis=1)
    p = p[keep]
    while len(p) > 1 and np.all(p[-1] == p[0]):
        p = p[:-1]
    return p


def _edges(p: NDArray[np.float64]) -> NDArray[np.object_]:
    """The ring's K edges as shapely LineStrings, edge i from vertex i to vertex i + 1."""
    return shapely.linestrings(np.stack([p, np.roll(p, -1, axis=0)], axis=1))


def ring_problem(ring: ArrayLike) -> str | None:
    """Why a cleaned ring is not a simple polygon, or None when it is.

    Simple means: at least 3 distinct vertices, non-zero area, and a valid polygon in
    the OGC sense (:func:`shapely.is_valid`: no edge touching or crossing another but
    its neighbours at their shared vertex). The reason names what is wrong where the
    user can find it: all vertices on one line, a zero-width spike (an edge folding
    straight back on its neighbour) at a vertex, or the first two edges that meet.

    >>> ring_problem([[0, 0], [1, 0], [1, 1], [0, 1]]) is None
    True
    >>> ring_problem([[0, 0], [1, 1], [1, 0], [0, 1]])
    'edges 0 and 2 cross near (0.5, 0.5)'
    """
    p = np.asarray(ring, dtype=float).reshape(-1, 2)
    k = len(p)
    distinct = len(np.unique(p, axis=0)) if k else 0
    if distinct < 3:
        return f"{distinct} distinct {'vertex' if distinct == 1 else 'vertices'} (need at least 3)"
    if not np.all(np.isfinite(p)):
        return "a vertex that is not a finite number"
    # Collinear first: a bow-tie also has zero area but is a crossing.
    hull = shapely.convex_hull(shapely.multipoints(p))
    if hull.area <= _THIN * hull.length**2:
        return "zero area (all vertices on one line)"
    poly = shapely.Polygon(p)
    if shapely.is_valid(poly):
        area = poly.area
        return f"an area of {area:.3g} m^2 (degenerate)" if area < MIN_AREA_M2 else None
    edges = _edges(p)
    # Neighbouring edges share a vertex by construction; they are only wrong when
    # the second runs back along the first (their common part is a segment).
    spike = shapely.length(shapely.intersection(edges, np.roll(edges, -1))) > 0
    if np.any(spike):
        return f"a zero-width spike at vertex {(int(np.argmax(spike)) + 1) % k}"
    i, j = np.triu_indices(k, 2)
    apart = ~((i == 0) & (j == k - 1))  # the first and last edges are neighbours too
    i, j = i[apart], j[apart]
    hit = shapely.intersects(edges[i], edges[j])
    if np.any(hit):
        a, b = int(i[np.argmax(hit)]), int(j[np.argmax(hit)])
        x, y = shapely.get_coordinates(shapely.intersection(edges[a], edges[b]))[0]
        return f"edges {a} and {b} cross near ({x:.6g}, {y:.6g})"
    return f"an invalid polygon ({shapely.is_valid_reason(poly)})"  # pragma: no cover


def rings_intersect(a: ArrayLike, b: ArrayLike) -> bool:
    """Whether any edge of ring ``a`` touches or crosses any edge of ring ``b``.

    >>> rings_intersect([[0, 0], [2, 0], [2, 2], [0, 2]], [[1, 1], [3, 1], [3, 3], [1, 3]])
    True
    >>> rings_intersect([[0, 0], [4, 0], [4, 4], [0, 4]], [[1, 1], [2, 1], [2, 2], [1, 2]])
    False
    """
    return bool(shapely.intersects(shapely.linearrings(a), shapely.linearrings(b)))


def ring_distance(a: ArrayLike, b: ArrayLike) -> float:
    """Smallest distance between two polygons' areas, metres (0 when they meet or nest).

    >>> ring_distance([[0, 0], [1, 0], [1, 1], [0, 1]], [[4, 0], [5, 0], [5, 1], [4, 1]])
    3.0
    """
    return float(shapely.distance(as_polygon(a), as_polygon(b)))


def polygon_area(outer: ArrayLike, holes: Sequence[ArrayLike] = ()) -> float:
    """Area of a polygon with holes, m^2 (holes subtract whatever their orientation).

    The shoelace of :func:`signed_area`, not shapely's: see the module docstring.

    >>> polygon_area([[0, 0], [4, 0], [4, 4], [0, 4]], ([[1, 1], [1, 2], [2, 2], [2, 1]],))
    15.0
    """
    return abs(signed_area(outer)) - sum(abs(signed_area(h)) for h in holes)


def polygon_centroid(outer: ArrayLike, holes: Sequence[ArrayLike] = ()) -> NDArray[np.float64]:
    """Area centroid of a polygon with holes, metres, shape (2,).

    GEOS's centroid: within 3e-14 m of the former hand-written moments on the built-in
    footprints, not always bit-equal. No scored value uses it (the simulator's only
    use is a hiding spot for a building too small to hold a raster cell centre).

    >>> polygon_centroid([[0, 0], [4, 0], [4, 2], [0, 2]])
    array([2., 1.])
    """
    return shapely.get_coordinates(shapely.centroid(as_polygon(outer, holes)))[0]
