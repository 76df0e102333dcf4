"""Plane polygon helpers for building footprints: cleaning, validity, area, distance.

A *ring* is an ndarray of shape (K, 2), float64, metres, listing a closed polygon's
vertices once each (the closing vertex is not repeated). Outer rings of buildings are
stored counterclockwise and holes clockwise, as RFC 7946 asks of GeoJSON.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.path import Path
from numpy.typing import ArrayLike, NDArray

MIN_AREA_M2 = 1e-6
"""Rings with less area than this (m^2) are degenerate (collinear or repeated vertices)."""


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


def _orient(a: NDArray, b: NDArray, c: NDArray) -> NDArray:
    """Twice the signed area of triangles (a, b, c); broadcasts over leading axes."""
    return (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (
        c[..., 0] - a[..., 0]
    )


def _on_segment(p: NDArray, q: NDArray, r: NDArray) -> NDArray:
    """Whether r lies in the bounding box of segment p-q (used once r is collinear)."""
    return (
        (np.minimum(p[..., 0], q[..., 0]) <= r[..., 0])
        & (r[..., 0] <= np.maximum(p[..., 0], q[..., 0]))
        & (np.minimum(p[..., 1], q[..., 1]) <= r[..., 1])
        & (r[..., 1] <= np.maximum(p[..., 1], q[..., 1]))
    )


def segments_intersect(a: NDArray, b: NDArray, c: NDArray, d: NDArray) -> NDArray[np.bool_]:
    """Whether closed segments a-b and c-d share a point (touching counts).

    All arguments are arrays of shape (..., 2) that broadcast together.

    >>> bool(segments_intersect(np.array([0., 0.]), np.array([2., 2.]),
    ...                         np.array([0., 2.]), np.array([2., 0.])))
    True
    """
    d1 = _orient(c, d, a)
    d2 = _orient(c, d, b)
    d3 = _orient(a, b, c)
    d4 = _orient(a, b, d)
    proper = (d1 * d2 < 0) & (d3 * d4 < 0)
    touch = (
        ((d1 == 0) & _on_segment(c, d, a))
        | ((d2 == 0) & _on_segment(c, d, b))
        | ((d3 == 0) & _on_segment(a, b, c))
        | ((d4 == 0) & _on_segment(a, b, d))
    )
    return proper | touch


def ring_problem(ring: ArrayLike) -> str | None:
    """Why a cleaned ring is not a simple polygon, or None when it is.

    Simple means: at least 3 distinct vertices, non-zero area, no edge touching or
    crossing a non-adjacent edge, and no edge folding straight back on its neighbour.

    >>> ring_problem([[0, 0], [1, 0], [1, 1], [0, 1]]) is None
    True
    >>> ring_problem([[0, 0], [1, 1], [1, 0], [0, 1]])
    'edges 0 and 2 cross near (0.5, 0.5)'
    """
    p = np.asarray(ring, dtype=float)
    k = len(p)
    distinct = len(np.unique(p, axis=0)) if k else 0
    if distinct < 3:
        return f"{distinct} distinct {'vertex' if distinct == 1 else 'vertices'} (need at least 3)"
    # Collinear first: a bow-tie also has zero signed area but is a crossing.
    sv = np.linalg.svd(p - p.mean(axis=0), compute_uv=False)
    if sv[1] <= 1e-9 * sv[0]:
        return "zero area (all vertices on one line)"
    q = np.roll(p, -1, axis=0)
    e = q - p
    # Neighbouring edges share a vertex by construction; they are only wrong when
    # the second runs straight back along the first (a zero-width spike).
    e_next = np.roll(e, -1, axis=0)
    cross = e[:, 0] * e_next[:, 1] - e[:, 1] * e_next[:, 0]
    dot = np.einsum("ij,ij->i", e, e_next)
    scale = np.linalg.norm(e, axis=1) * np.linalg.norm(e_next, axis=1)
    spike = (np.abs(cross) <= 1e-12 * scale) & (dot < 0)
    if np.any(spike):
        v = (int(np.argmax(spike)) + 1) % k
        return f"a zero-width spike at vertex {v}"
    for i in range(k - 2):
        j = np.arange(i + 2, k if i > 0 else k - 1)
        if len(j) == 0:
            continue
        hit = segments_intersect(p[i], q[i], p[j], q[j])
        if np.any(hit):
            jj = int(j[np.argmax(hit)])
            x, y = _crossing_point(p[i], q[i], p[jj], q[jj])
            return f"edges {i} and {jj} cross near ({x:.6g}, {y:.6g})"
    if abs(signed_area(p)) < MIN_AREA_M2:
        return f"an area of {abs(signed_area(p)):.3g} m^2 (degenerate)"
    return None


def _crossing_point(a: NDArray, b: NDArray, c: NDArray, d: NDArray) -> tuple[float, float]:
    """A point shared by two intersecting segments (for messages only)."""
    r, s = b - a, d - c
    den = r[0] * s[1] - r[1] * s[0]
    if den == 0:  # collinear overlap: report the end that lies on the other segment
        for pt in (c, d, a, b):
            if _on_segment(a, b, pt) and _on_segment(c, d, pt):
                return float(pt[0]), float(pt[1])
        return float(c[0]), float(c[1])
    t = ((c[0] - a[0]) * s[1] - (c[1] - a[1]) * s[0]) / den
    pt = a + t * r
    return float(pt[0]), float(pt[1])


def rings_intersect(a: ArrayLike, b: ArrayLike) -> bool:
    """Whether any edge of ring ``a`` touches or crosses any edge of ring ``b``.

    >>> rings_intersect([[0, 0], [2, 0], [2, 2], [0, 2]], [[1, 1], [3, 1], [3, 3], [1, 3]])
    True
    """
    pa = np.asarray(a, dtype=float)
    pb = np.asarray(b, dtype=float)
    qa = np.roll(pa, -1, axis=0)
    qb = np.roll(pb, -1, axis=0)
    hit = segments_intersect(pa[:, None, :], qa[:, None, :], pb[None, :, :], qb[None, :, :])
    return bool(np.any(hit))


def _point_segment_distance(pts: NDArray, a: NDArray, b: NDArray) -> NDArray:
    """Distances from points (N, 2) to segments a-b (M, 2): shape (N, M)."""
    ab = b - a
    ap = pts[:, None, :] - a[None, :, :]
    denom = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    t = np.clip(np.einsum("nmj,mj->nm", ap, ab) / denom, 0.0, 1.0)
    closest = a[None, :, :] + t[..., None] * ab[None, :, :]
    return np.linalg.norm(pts[:, None, :] - closest, axis=-1)


def ring_distance(a: ArrayLike, b: ArrayLike) -> float:
    """Smallest distance between two polygons' areas, metres (0 when they meet or nest).

    >>> ring_distance([[0, 0], [1, 0], [1, 1], [0, 1]], [[4, 0], [5, 0], [5, 1], [4, 1]])
    3.0
    """
    pa = np.asarray(a, dtype=float)
    pb = np.asarray(b, dtype=float)
    if rings_intersect(pa, pb):
        return 0.0
    if Path(pa).contains_point(pb[0]) or Path(pb).contains_point(pa[0]):
        return 0.0
    qa = np.roll(pa, -1, axis=0)
    qb = np.roll(pb, -1, axis=0)
    d_ab = _point_segment_distance(pa, pb, qb).min()
    d_ba = _point_segment_distance(pb, pa, qa).min()
    return float(min(d_ab, d_ba))


def polygon_area(outer: ArrayLike, holes: tuple[ArrayLike, ...] = ()) -> float:
    """Area of a polygon with holes, m^2 (holes subtract whatever their orientation).

    >>> polygon_area([[0, 0], [4, 0], [4, 4], [0, 4]], ([[1, 1], [1, 2], [2, 2], [2, 1]],))
    15.0
    """
    return abs(signed_area(outer)) - sum(abs(signed_area(h)) for h in holes)


def polygon_centroid(outer: ArrayLike, holes: tuple[ArrayLike, ...] = ()) -> NDArray[np.float64]:
    """Area centroid of a polygon with holes, metres, shape (2,).

    >>> polygon_centroid([[0, 0], [4, 0], [4, 2], [0, 2]])
    array([2., 1.])
    """

    def moments(ring: ArrayLike) -> tuple[float, NDArray[np.float64]]:
        p = np.asarray(ring, dtype=float)
        # Shift to the first vertex: the shoelace sums lose precision far from 0.
        o = p[0]
        p = p - o
        q = np.roll(p, -1, axis=0)
        cr = p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]
        area = 0.5 * float(cr.sum())
        if area == 0.0:
            return 0.0, o
        c = np.array([((p[:, 0] + q[:, 0]) * cr).sum(), ((p[:, 1] + q[:, 1]) * cr).sum()])
        return abs(area), c / (6.0 * area) + o

    a0, c0 = moments(outer)
    total = a0 * c0
    area = a0
    for h in holes:
        ah, ch = moments(h)
        total = total - ah * ch
        area -= ah
    return total / area if area > 0 else c0
