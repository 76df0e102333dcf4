"""True footprints as the building score sees them: exact clipping and moment rectangles.

Intersection areas (:func:`intersection_area`): a detected rectangle is convex, so the
Sutherland-Hodgman algorithm clips any simple footprint (convex or not) against it
exactly; a concave footprint may leave zero-width bridges in the clipped ring, which
add no area. Holes are clipped the same way and subtracted. No rasterisation. This is
the one piece of polygon clipping the package still does by hand, on purpose: the IoUs
go into ``result.json`` and are pinned bit for bit by the regression missions, and
``shapely.intersection(...).area`` (GEOS) gives the same areas only to about 1e-12
relative (it differed in the last bits on 108 of the 115 overlapping pairs the nine
golden missions score, by up to 8.9e-12 m^2). shapely is the tests' oracle for it.

How a true footprint is described (:func:`truth_building_dicts`, and the heading
error of :func:`swarmsearch.sim.scoring.score_detections`): a rectangle by its own
centre, sides and heading, the longer side as the length; any other polygon by the
rectangle with its area moments (centroid, principal axes, sides ``sqrt(12 *
lambda)``), the same description the detector gives a blob, so the two are
comparable; its ``area_m2`` is the polygon's own.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsearch.world.polygons import signed_area
from swarmsearch.world.scenario import Building

__all__ = [
    "clip_to_convex",
    "intersection_area",
    "polygon_rectangle",
    "truth_building_dicts",
    "truth_rectangle",
]


def clip_to_convex(subject: ArrayLike, clip: ArrayLike) -> NDArray[np.float64]:
    """The part of a polygon inside a convex polygon (Sutherland-Hodgman).

    Parameters
    ----------
    subject : array_like of shape (K, 2)
        Any simple polygon, either orientation, metres.
    clip : array_like of shape (M, 2)
        A convex polygon, counterclockwise, metres.

    Returns
    -------
    ndarray of shape (P, 2), float64
        The clipped ring (P may be 0). For a concave subject it may hold zero-width
        bridges between pieces; its shoelace area is still exact.

    >>> sq = [[0, 0], [2, 0], [2, 2], [0, 2]]
    >>> abs(signed_area(clip_to_convex(sq, [[1, 1], [3, 1], [3, 3], [1, 3]])))
    1.0
    """
    out = np.asarray(subject, dtype=float)
    c = np.asarray(clip, dtype=float)
    for i in range(len(c)):
        if len(out) == 0:
            break
        a, b = c[i], c[(i + 1) % len(c)]
        e = b - a
        # Signed distance (times |e|) of each vertex to the left of edge a -> b.
        side = e[0] * (out[:, 1] - a[1]) - e[1] * (out[:, 0] - a[0])
        nxt = np.roll(out, -1, axis=0)
        side_n = np.roll(side, -1)
        pts: list[NDArray[np.float64]] = []
        for p, q, sp, sq in zip(out, nxt, side, side_n, strict=True):
            if sp >= 0:
                pts.append(p)
            if (sp >= 0) != (sq >= 0):
                pts.append(p + (q - p) * (sp / (sp - sq)))
        out = np.array(pts).reshape(-1, 2)
    return out


def intersection_area(outer: ArrayLike, holes: Sequence[ArrayLike], convex: ArrayLike) -> float:
    """Area of a polygon with holes inside a convex polygon, m^2.

    >>> intersection_area([[0, 0], [4, 0], [4, 4], [0, 4]], [[[1, 1], [1, 2], [2, 2], [2, 1]]],
    ...                   [[0, 0], [2, 0], [2, 4], [0, 4]])
    7.0
    """
    inside = abs(signed_area(clip_to_convex(outer, convex))) if len(outer) else 0.0
    for h in holes:
        clipped = clip_to_convex(h, convex)
        if len(clipped) >= 3:
            inside -= abs(signed_area(clipped))
    return max(float(inside), 0.0)


def _ring_moments(ring: NDArray[np.float64], o: NDArray[np.float64]) -> NDArray[np.float64]:
    """[area, int x, int y, int x^2, int y^2, int xy] of a ring about ``o``, counted
    positive whatever the ring's orientation (Green's theorem on the shoelace terms)."""
    p = ring - o
    q = np.roll(p, -1, axis=0)
    x0, y0, x1, y1 = p[:, 0], p[:, 1], q[:, 0], q[:, 1]
    cr = x0 * y1 - x1 * y0
    m = np.array(
        [
            cr.sum() / 2.0,
            ((x0 + x1) * cr).sum() / 6.0,
            ((y0 + y1) * cr).sum() / 6.0,
            ((x0 * x0 + x0 * x1 + x1 * x1) * cr).sum() / 12.0,
            ((y0 * y0 + y0 * y1 + y1 * y1) * cr).sum() / 12.0,
            ((x0 * y1 + 2 * x0 * y0 + 2 * x1 * y1 + x1 * y0) * cr).sum() / 24.0,
        ]
    )
    return m if m[0] >= 0 else -m


def polygon_rectangle(
    outer: ArrayLike, holes: Sequence[ArrayLike] = ()
) -> tuple[NDArray[np.float64], float, float, float]:
    """The rectangle with a polygon's area moments: what the detector fits to a blob.

    Centroid; inertia tensor about it (parallel-axis theorem on the moments about the
    first vertex); its principal axes; sides ``sqrt(12 * lambda)``.

    Parameters
    ----------
    outer : array_like of shape (K, 2)
        Outer ring, metres, either orientation.
    holes : sequence of array_like of shape (K_i, 2)
        Interior rings.

    Returns
    -------
    center : ndarray of shape (2,)
        Centroid, metres.
    length_m, width_m : float
        ``length_m >= width_m``; exact sides for a rectangle.
    heading_rad : float
        Length axis, radians CCW from east, in [0, pi); 0 when both moments are equal.

    >>> c, L, W, h = polygon_rectangle([[0, 0], [4, 0], [4, 2], [0, 2]])
    >>> c.tolist(), round(L, 9), round(W, 9), h
    ([2.0, 1.0], 4.0, 2.0, 0.0)
    """
    ring = np.asarray(outer, dtype=float)
    o = ring[0]
    m = _ring_moments(ring, o)
    for h in holes:
        m = m - _ring_moments(np.asarray(h, dtype=float), o)
    area = m[0]
    if not area > 0:
        raise ValueError("outer: expected a polygon of positive area (holes included)")
    cx, cy = m[1] / area, m[2] / area
    jxx = m[3] / area - cx * cx
    jyy = m[4] / area - cy * cy
    jxy = m[5] / area - cx * cy
    half, rad = 0.5 * (jxx + jyy), math.hypot(0.5 * (jxx - jyy), jxy)
    length = math.sqrt(12.0 * (half + rad))
    width = math.sqrt(12.0 * max(half - rad, 0.0))
    heading = math.fmod(0.5 * math.atan2(2.0 * jxy, jxx - jyy) + math.pi, math.pi)
    if heading >= math.pi or rad <= 1e-12 * max(half, 1e-300):
        heading = 0.0
    return np.array([cx, cy]) + o, length, width, heading


def truth_rectangle(b: Building) -> tuple[NDArray[np.float64], float, float, float]:
    """(centre, length, width, heading in [0, pi)) of a true footprint."""
    if b.source == "rectangle" and not b.holes:
        assert b.center is not None and b.size is not None and b.heading_rad is not None
        length, width = float(b.size[0]), float(b.size[1])
        heading = b.heading_rad
        if width > length:
            length, width, heading = width, length, heading + 0.5 * math.pi
        heading = math.fmod(math.fmod(heading, math.pi) + math.pi, math.pi)
        return (
            np.array(b.center, dtype=float),
            length,
            width,
            0.0 if heading >= math.pi else heading,
        )
    return polygon_rectangle(b.footprint, b.holes)


def truth_building_dicts(buildings: Sequence[Building]) -> list[dict[str, Any]]:
    """True buildings described like detections (the ``result.json`` ``truth`` list).

    Keys: ``id`` (index in the scenario), ``name``, ``source``, ``center_m`` [x, y],
    ``length_m``, ``width_m``, ``heading_deg`` ([0, 180), the length axis),
    ``height_m``, ``area_m2`` (the footprint's own). A rectangle gives its own centre
    and sides (the longer as the length); any other footprint its moment rectangle
    (:func:`polygon_rectangle`) around its centroid.

    >>> d = truth_building_dicts([Building.rectangle([5, 5], [4, 8], 0.0, height_m=3.0)])[0]
    >>> d["center_m"], d["length_m"], d["width_m"], d["heading_deg"], d["area_m2"]
    ([5.0, 5.0], 8.0, 4.0, 90.0, 32.0)
    """
    out = []
    for i, b in enumerate(buildings):
        c, length, width, heading = truth_rectangle(b)
        out.append(
            {
                "id": i,
                "name": b.name,
                "source": b.source,
                "center_m": [float(c[0]), float(c[1])],
                "length_m": float(length),
                "width_m": float(width),
                "heading_deg": math.degrees(heading),
                "height_m": float(b.height_m),
                "area_m2": float(b.area_m2),
            }
        )
    return out
