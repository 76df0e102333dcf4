"""Buildings as they are: the outline of every blob.

The paper's detection (:mod:`swarmsearch.planning.buildings`) describes every blob of
the threshold image by its moment rectangle; this module draws its outline too (the
blobs of the ``"split"`` method, parted between roofs and at necks, are
:mod:`swarmsearch.planning.blob_split`'s, whose names this module re-exports):

* :func:`blob_outline`: the union of a blob's cells as a polygon (holes kept), moved
  in by the wall offset (the top-surface map widens a blob by half a cell beyond each
  wall on average; a mitred negative buffer) and simplified (Douglas-Peucker, holes and
  topology kept); by default (``"regular"``, :func:`regularize`) its edges are then
  fitted to the blob's wall direction and its perpendicular, each placed by least
  squares on the staircase of cells it stands for, so a slanted wall becomes one
  straight edge at the wall's angle.

Nothing here reads the world or the simulator; ``docs/buildings.md`` has the numbers.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from swarmsearch.geometry.grid import GridSpec

# The split method lived here once: its names stay importable from this module.
from swarmsearch.planning.blob_split import (
    DEFAULT_MIN_PART_CELLS,
    DEFAULT_NECK_CELLS,
    DEFAULT_STEP_M,
    split_blobs,
)

__all__ = [
    "DEFAULT_MIN_PART_CELLS",
    "DEFAULT_NECK_CELLS",
    "DEFAULT_OUTLINE",
    "DEFAULT_SIMPLIFY_CELLS",
    "DEFAULT_SNAP_DEG",
    "DEFAULT_STEP_M",
    "OUTLINE_METHODS",
    "blob_outline",
    "blob_polygon",
    "regularize",
    "split_blobs",
    "wall_orientation",
]


def blob_polygon(mask: NDArray[np.bool_], grid: GridSpec) -> shapely.Geometry:
    """The union of a blob's cells as a polygon (or several), world metres.

    Built from each row's runs of cells, then :func:`shapely.union_all`: exact, holes
    included.
    """
    m = np.asarray(mask, dtype=bool)
    a = grid.resolution
    x0, y0 = grid.xy_min
    boxes = []
    for r in np.flatnonzero(m.any(axis=1)):
        row = np.concatenate([[False], m[r], [False]]).astype(np.int8)
        d = np.diff(row)
        starts, stops = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
        for c0, c1 in zip(starts, stops, strict=True):
            boxes.append(shapely.box(x0 + c0 * a, y0 + r * a, x0 + c1 * a, y0 + (r + 1) * a))
    return shapely.union_all(boxes)


def _largest(geom: shapely.Geometry) -> Polygon | None:
    polys = [g for g in getattr(geom, "geoms", [geom]) if isinstance(g, Polygon) and not g.is_empty]
    return max(polys, key=lambda p: p.area) if polys else None


DEFAULT_SIMPLIFY_CELLS = 0.5
"""Douglas-Peucker tolerance of an outline, cells: half a cell straightens a staircase."""

OUTLINE_METHODS = ("cells", "regular")
"""How :func:`blob_outline` draws an outline: the cells' polygon moved in and simplified
(``"cells"``), or that with its edges fitted to the blob's wall orientation
(``"regular"``, :func:`regularize`)."""

DEFAULT_OUTLINE = "regular"
"""The outline of every detection (docs/buildings.md, "Outlines": the better on every
live-mapped town measured, by 0.00-0.05 of outline IoU)."""

DEFAULT_SNAP_DEG = 20.0
"""An outline edge within this of the blob's wall orientation (or its perpendicular)
is fitted to it, degrees: a staircase of 3 m cells simplified at a cell leaves edges
some 10-15 degrees off a slanted wall; a 45 degree corner cut stays as it is."""


REGULAR_SIMPLIFY_CELLS = 1.0
"""Douglas-Peucker tolerance before the fit of a ``"regular"`` outline, cells: a
staircase of 3 m cells along a slanted wall strays up to about a cell from the wall,
so half a cell leaves its steps; the fit then places each edge on the staircase."""

CHORD_CELLS = (1.5, 2.0)
"""Half-lengths of the chords whose directions vote for a blob's wall direction, cells
(:func:`chord_orientation`)."""

FAR_CELLS = 2.0
"""Two fitted edges meeting further than this from the simplified corner they replace
are joined by a jog instead, cells."""


def wall_orientation(ring: NDArray[np.float64]) -> float:
    """The dominant wall direction of a closed ring modulo 90 degrees, radians.

    The length-weighted circular mean of four times each edge's direction: walls at
    right angles vote for one angle, and a square has one as well as a long rectangle
    (the moment angle of a square is undefined).

    Parameters
    ----------
    ring : ndarray of shape (K, 2)
        A closed ring's vertices, each once, metres.

    Returns
    -------
    float
        Radians in [0, pi / 2); 0 when the edges cancel (nothing to prefer).

    >>> wall_orientation(np.array([[0, 0], [4, 0], [4, 1], [0, 1]], float))
    0.0
    """
    d = np.diff(np.vstack([ring, ring[:1]]), axis=0)
    w = np.hypot(d[:, 0], d[:, 1])
    phi = np.arctan2(d[:, 1], d[:, 0])
    c, s = float(np.sum(w * np.cos(4 * phi))), float(np.sum(w * np.sin(4 * phi)))
    if math.hypot(c, s) <= 1e-9 * max(float(w.sum()), 1e-300):
        return 0.0
    t = float(math.atan2(s, c) / 4.0) % (math.pi / 2)
    return 0.0 if t >= math.pi / 2 - 1e-12 else t


_SMOOTH_OFFSETS = np.arange(-9, 10)
_SMOOTH_KERNEL = np.exp(-0.5 * (_SMOOTH_OFFSETS / 3.0) ** 2)
"""The 3-degree Gaussian over +-9 one-degree bins of :func:`chord_orientation`'s votes."""
_SMOOTH_INDEX = (np.arange(90)[:, None] + _SMOOTH_OFFSETS[None, :]) % 90
"""Per bin (90 rows), the 19 bins its smoothing reads, wrapped round the 90 degrees."""


def chord_orientation(ring: NDArray[np.float64], half_m: float) -> float:
    """The dominant wall direction of a staircase ring modulo 90 degrees, radians.

    The ring is sampled every ``half_m / 8`` along its length; at each sample the chord
    from ``half_m`` behind to ``half_m`` ahead votes for its direction (modulo 90
    degrees), so a staircase of cells along a slanted wall votes for the wall, not for
    the grid's axes. The answer is the mode of the votes (a histogram of 1 degree bins
    smoothed over 3 degrees), refined by the circular mean of the votes within 10
    degrees of it. Chords lock onto the lattice's own directions (atan(1/2), atan(1/3),
    45 degrees) on short walls: one of several candidates (:func:`regularize`).

    Parameters
    ----------
    ring : ndarray of shape (K, 2)
        A closed ring's vertices, each once, metres.
    half_m : float
        Half a chord, metres (> 0).

    Returns
    -------
    float
        Radians in [0, pi / 2).
    """
    closed = np.vstack([ring, ring[:1]])
    seg = np.hypot(*np.diff(closed, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    total = float(s[-1])
    if total <= 0:
        return 0.0
    step = half_m / 8.0
    t = np.arange(0.0, total, step)

    def at(u):
        u = np.mod(u, total)
        return np.column_stack([np.interp(u, s, closed[:, 0]), np.interp(u, s, closed[:, 1])])

    d = at(t + half_m) - at(t - half_m)
    phi4 = 4.0 * np.arctan2(d[:, 1], d[:, 0])
    deg = np.degrees(np.mod(phi4, 2 * math.pi)) / 4.0  # [0, 90)
    hist = np.bincount(np.floor(deg).astype(int) % 90, minlength=90).astype(float)
    # The circular smoothing of every bin at once: each row's 19 products are summed
    # as np.sum sums one bin's (the same pairwise order), so the mode is the same.
    smooth = (_SMOOTH_KERNEL[None, :] * hist[_SMOOTH_INDEX]).sum(axis=1)
    mode = (int(np.argmax(smooth)) + 0.5) * 4.0 * math.pi / 180.0  # as 4 * phi
    near = np.abs(np.angle(np.exp(1j * (phi4 - mode)))) <= math.radians(40.0)
    t = float(np.angle(np.exp(1j * phi4[near]).sum()) / 4.0) % (math.pi / 2)
    return 0.0 if t >= math.pi / 2 - 1e-12 else t


def _ring_index(fine: NDArray[np.float64], coarse: NDArray[np.float64]) -> NDArray[np.int64] | None:
    """Index in ``fine`` of every vertex of ``coarse`` (a subset of it, same order)."""
    where = {tuple(p): i for i, p in enumerate(fine.tolist())}
    idx = [where.get(tuple(p)) for p in coarse.tolist()]
    if any(i is None for i in idx):
        return None
    return np.asarray(idx, dtype=np.int64)


def _regular_ring(
    coarse: NDArray[np.float64],
    fine: NDArray[np.float64],
    theta: float,
    tol_rad: float,
    far_m: float,
) -> NDArray[np.float64] | None:
    """One simplified ring (``coarse``, a vertex subset of ``fine``, both in one
    orientation) with its edges near ``theta`` or its perpendicular fitted to it.

    Each such edge gets that direction (consecutive edges of one direction become one)
    and is placed by least squares on the part of ``fine`` it stands for (the mean
    normal offset, weighted by length); other edges stay. Vertices are the
    intersections of consecutive edges; where two meet at under 20 degrees or the
    intersection lies over ``far_m`` from the simplified vertex, a jog perpendicular to
    the fitted edge joins them instead. None when the rings do not correspond."""
    k = len(coarse)
    idx = _ring_index(fine, coarse)
    if idx is None or k < 3:
        return None
    m = len(fine)
    quarter = math.pi / 2
    # Per simplified edge: its class (0..3: theta + c * 90 degrees, -1: not snapped).
    cls = np.full(k, -1)
    for i in range(k):
        d = coarse[(i + 1) % k] - coarse[i]
        q = (math.atan2(d[1], d[0]) - theta) / quarter
        r = round(q)
        if abs(q - r) * quarter <= tol_rad:
            cls[i] = r % 4
    if np.all(cls == -1):
        return None
    # Runs of consecutive edges of one class, starting after a class change.
    start = next(i for i in range(k) if cls[i] != cls[i - 1]) if len(set(cls)) > 1 else 0
    runs: list[list[int]] = []
    for j in range(k):
        i = (start + j) % k
        if runs and cls[i] != -1 and cls[i] == cls[runs[-1][-1]]:
            runs[-1].append(i)
        else:
            runs.append([i])
    if len(runs) > 1 and cls[runs[0][0]] != -1 and cls[runs[0][0]] == cls[runs[-1][-1]]:
        runs[0] = runs.pop() + runs[0]
    if len(runs) < 3:
        return None
    # Each run as a line: (point on it, unit direction).
    lines = []
    for run in runs:
        a, b = coarse[run[0]], coarse[(run[-1] + 1) % k]
        c = cls[run[0]]
        if c == -1:
            u = (b - a) / max(float(np.hypot(*(b - a))), 1e-12)
            lines.append((a, u))
            continue
        ang = theta + c * quarter
        u = np.array([math.cos(ang), math.sin(ang)])
        n = np.array([-u[1], u[0]])
        i0, i1 = int(idx[run[0]]), int(idx[(run[-1] + 1) % k])
        steps = (i1 - i0) % m or m
        path = fine[(i0 + np.arange(steps + 1)) % m]
        seg = np.diff(path, axis=0)
        w = np.hypot(seg[:, 0], seg[:, 1])
        mid = 0.5 * (path[:-1] + path[1:])
        off = float(np.sum(w * (mid @ n)) / w.sum()) if w.sum() > 0 else float(a @ n)
        lines.append((a + (off - float(a @ n)) * n, u))
    out = []
    for j, run in enumerate(runs):
        (p1, u1), (p2, u2) = lines[j], lines[(j + 1) % len(runs)]
        corner = coarse[(run[-1] + 1) % k]
        cross = u1[0] * u2[1] - u1[1] * u2[0]
        if cls[run[0]] == -1 and cls[runs[(j + 1) % len(runs)][0]] == -1:
            out.append(corner)
            continue
        if abs(cross) >= math.sin(math.radians(20.0)):
            t = ((p2 - p1)[0] * u2[1] - (p2 - p1)[1] * u2[0]) / cross
            x = p1 + t * u1
            if float(np.hypot(*(x - corner))) <= far_m:
                out.append(x)
                continue
        # A jog: the corner's projections onto the two lines.
        out.append(p1 + float((corner - p1) @ u1) * u1)
        out.append(p2 + float((corner - p2) @ u2) * u2)
    return np.asarray(out, dtype=float)


def polygon_moment_angle(ring: NDArray[np.float64]) -> float:
    """The principal axis of a ring's area (second moments about its centroid), radians
    in [0, pi)."""
    x, y = ring[:, 0] - ring[:, 0].mean(), ring[:, 1] - ring[:, 1].mean()
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    c = x * yn - xn * y
    area = c.sum() / 2
    if area == 0:
        return 0.0
    cx = ((x + xn) * c).sum() / (6 * area)
    cy = ((y + yn) * c).sum() / (6 * area)
    ixx = (c * (y**2 + y * yn + yn**2)).sum() / 12 - area * cy**2
    iyy = (c * (x**2 + x * xn + xn**2)).sum() / 12 - area * cx**2
    ixy = (c * (x * yn + 2 * x * y + 2 * xn * yn + xn * y)).sum() / 24 - area * cx * cy
    return float(0.5 * math.atan2(2 * ixy, iyy - ixx)) % math.pi


def _orientations(fine: Polygon, outer: NDArray[np.float64], a_m: float) -> list[float]:
    """Candidate wall directions of a blob (modulo 90 degrees, radians): each estimator
    fails somewhere (the moment angle of a square or an L, the simplified edges of a
    staircase, the lattice directions the chords lock onto), so all are tried."""
    ring = np.asarray(fine.exterior.coords, dtype=float)[:-1]
    out = [wall_orientation(outer), polygon_moment_angle(ring) % (math.pi / 2), 0.0]
    box = np.asarray(fine.minimum_rotated_rectangle.exterior.coords, dtype=float)[:-1]
    if len(box) >= 3:
        out.append(wall_orientation(box))
    out += [chord_orientation(ring, h * a_m) for h in CHORD_CELLS]
    return out


def _fit_all(simple, fine, theta, tol, far_m):
    outer = np.asarray(simple.exterior.coords, dtype=float)[:-1]
    rings = [np.asarray(r.coords, dtype=float)[:-1] for r in fine.interiors]
    new_outer = _regular_ring(outer, np.asarray(fine.exterior.coords, dtype=float)[:-1],
                              theta, tol, far_m)  # fmt: skip
    if new_outer is None:
        return None
    holes = []
    for h in simple.interiors:
        hc = np.asarray(h.coords, dtype=float)[:-1]
        # The hole of ``fine`` this hole simplifies: the one holding all its vertices.
        match = next((r for r in rings if _ring_index(r, hc) is not None), None)
        reg = None if match is None else _regular_ring(hc, match, theta, tol, far_m)
        holes.append(hc if reg is None else reg)
    return Polygon(new_outer, holes)


def regularize(
    fine: Polygon,
    *,
    cell_m: float,
    simplify_cells: float = REGULAR_SIMPLIFY_CELLS,
    tol_deg: float = DEFAULT_SNAP_DEG,
) -> Polygon | None:
    """A blob's polygon (moved in) simplified, its edges fitted to its wall direction.

    ``fine`` is simplified (Douglas-Peucker at ``simplify_cells * cell_m``, at most half
    its mean width ``2 area / perimeter``, topology kept: a subset of its vertices);
    for each candidate wall direction (:func:`_orientations`) every ring, holes too, is
    fitted (:func:`_regular_ring`: edges within ``tol_deg`` of the direction or its
    perpendicular take it, placed by least squares on the part of ``fine`` they stand
    for), and the fit closest to ``fine`` (the least area of their symmetric
    difference) wins.

    Parameters
    ----------
    fine : Polygon
        The blob's cells as a polygon, moved in by the wall offset, metres.
    cell_m : float
        The map's cell side, metres.
    simplify_cells : float
        Douglas-Peucker tolerance before the fit, cells.
    tol_deg : float
        Edges within this of the wall direction or its perpendicular are fitted,
        degrees.

    Returns
    -------
    Polygon or None
        Counterclockwise. None when no fit is a valid polygon with an area within
        0.8-1.25 times ``fine``'s (nothing rectilinear to fit to): the caller keeps its
        own outline.
    """
    fine = orient(fine, 1.0)
    # Never more than half the mean width (2 area / perimeter): a blob two cells
    # wide would lose its corners to a tolerance of a cell.
    tol_m = min(simplify_cells * cell_m, fine.area / max(fine.length, 1e-12))
    simple = _largest(fine.simplify(tol_m, preserve_topology=True))
    if simple is None:
        return None
    simple = orient(simple, 1.0)
    outer = np.asarray(simple.exterior.coords, dtype=float)[:-1]
    tol, far_m = math.radians(tol_deg), FAR_CELLS * cell_m
    best, best_cost = None, math.inf
    # Equal candidates fit equal polygons, and only a strictly better cost replaces the
    # best: each direction is tried once (axis-aligned blobs give 0.0 several times).
    for theta in dict.fromkeys(_orientations(fine, outer, cell_m)):
        poly = _fit_all(simple, fine, theta, tol, far_m)
        if poly is None or not poly.is_valid or not 0.8 <= poly.area / fine.area <= 1.25:
            continue
        cost = poly.symmetric_difference(fine).area
        if cost < best_cost:
            best, best_cost = poly, cost
    return None if best is None else orient(best, 1.0)


def blob_outline(
    mask: NDArray[np.bool_],
    grid: GridSpec,
    *,
    wall_offset_cells: float = 0.0,
    simplify_cells: float = DEFAULT_SIMPLIFY_CELLS,
    method: str = DEFAULT_OUTLINE,
    snap_deg: float = DEFAULT_SNAP_DEG,
) -> tuple[NDArray[np.float64], tuple[NDArray[np.float64], ...]]:
    """A blob's outline: its cells' polygon moved in by the wall offset, simplified,
    and (``"regular"``) fitted to the blob's wall orientation.

    Parameters
    ----------
    mask : ndarray of shape (R, C), bool
        The blob's cells.
    grid : GridSpec
        The map's grid.
    wall_offset_cells : float
        How far the walls move in, cells (>= 0): a mitred negative buffer of
        ``wall_offset_cells * resolution`` (0.5 undoes the top-surface map's widening;
        0 is the cells' own boundary).
    simplify_cells : float
        Douglas-Peucker tolerance, cells (>= 0), topology kept.
    method : {"regular", "cells"}
        ``"cells"``: the simplified polygon as it is (a staircase along a slanted wall
        becomes one or a few edges a few degrees off it). ``"regular"`` (default):
        then every edge within ``snap_deg`` of the blob's dominant wall direction or
        its perpendicular (:func:`wall_orientation`) takes that direction, placed by
        least squares on the cells' boundary it stands for, and consecutive edges are
        intersected (:func:`regularize`); other edges stay, and a blob with nothing
        to fit keeps the ``"cells"`` outline.
    snap_deg : float
        The ``"regular"`` snapping tolerance, degrees, in [0, 45).

    Returns
    -------
    outer : ndarray of shape (K, 2)
        The outer ring, counterclockwise, each vertex once, metres. When the offset
        leaves several pieces, the largest; when it leaves nothing (a blob under about
        two cells across), the cells' own polygon.
    holes : tuple of ndarray of shape (K_i, 2)
        The interior rings (courtyards), clockwise.

    >>> g = GridSpec((0.0, 0.0), 3.0, (4, 5))
    >>> m = np.zeros(g.shape, bool); m[1:3, 1:4] = True
    >>> outer, holes = blob_outline(m, g, wall_offset_cells=0.5)
    >>> sorted(map(tuple, np.round(outer, 6).tolist())), holes
    ([(4.5, 4.5), (4.5, 7.5), (10.5, 4.5), (10.5, 7.5)], ())
    """
    if not (wall_offset_cells >= 0 and math.isfinite(wall_offset_cells)):
        raise ValueError(f"wall_offset_cells: expected a number >= 0, got {wall_offset_cells}")
    if not (simplify_cells >= 0 and math.isfinite(simplify_cells)):
        raise ValueError(f"simplify_cells: expected a number >= 0, got {simplify_cells}")
    if method not in OUTLINE_METHODS:
        raise ValueError(f"method: expected one of {', '.join(OUTLINE_METHODS)}, got {method!r}")
    if not 0 <= snap_deg < 45:
        raise ValueError(f"snap_deg: expected a number of degrees in [0, 45), got {snap_deg}")
    a = grid.resolution
    cells = _largest(blob_polygon(mask, grid))
    if cells is None:
        raise ValueError("mask: expected at least one cell")
    poly = cells
    if wall_offset_cells > 0:
        moved = _largest(cells.buffer(-wall_offset_cells * a, join_style="mitre"))
        if moved is not None and moved.area > 0.05 * cells.area:
            poly = moved
    fine = poly
    if simplify_cells > 0:
        simple = _largest(poly.simplify(simplify_cells * a, preserve_topology=True))
        if simple is not None:
            poly = simple
    if method == "regular":
        reg = regularize(fine, cell_m=a, tol_deg=snap_deg)
        if reg is not None:
            poly = reg
    poly = orient(poly, 1.0)
    outer = np.asarray(poly.exterior.coords, dtype=float)[:-1]
    holes = tuple(np.asarray(r.coords, dtype=float)[:-1] for r in poly.interiors)
    return outer, holes
