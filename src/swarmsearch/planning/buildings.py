"""Hide-location detection: buildings found in the aircraft's own 2.5D height map.

The paper ("Hide Location Detection") thresholds the terrain map at the threshold
height (10 ft, Table 1), labels the connected blobs of the binary image with a
single-pass routine, drops single-pixel blobs, and fits a rectangle to each blob from
its moment of inertia. This module does the same on the arrays of
:class:`swarmsearch.mapping.height_map.HeightMap` (``height`` (R, C), ``nan`` where
unknown, on a :class:`GridSpec` at 10 ft), with additions the paper does not need on
its flat test site:

* the threshold applies to the height above the ground that the map itself estimates
  (:func:`~swarmsearch.planning.ground.estimate_ground`, in its own module
  :mod:`swarmsearch.planning.ground`), so raised and sloped ground works;
* optional filters for trees, which the paper's method calls buildings when they
  rise above the threshold: a minimum footprint (``min_area_m2``) and a minimum share
  of flat roof (``min_flat_fraction``); both off by default;
* an optional correction (``wall_offset_cells``) for the top-surface map's habit of
  widening a blob by half a cell beyond each wall; off by default (the paper's fit);
* two methods (``method``): ``"rectangle"``, the paper's (every blob is a building),
  the default, and ``"split"``, which first splits blobs between roofs of different
  heights and at narrow necks (:func:`swarmsearch.planning.blob_split.split_blobs`);
* an outline per building with either method: the blob's cells as a polygon, holes
  kept, moved in by the wall offset and simplified
  (:func:`swarmsearch.planning.outlines.blob_outline`);
* the ``-foliage`` methods: blobs the laser saw through (tree crowns) dropped first
  (:mod:`swarmsearch.planning.foliage`).

Pipeline (:func:`detect_buildings`)::

    height (R, C) --- estimate_ground --> ground (R, C)
    height - ground > threshold_m     --> binary image            (threshold_mask)
    scipy.ndimage.label               --> blobs
    [method "split": split_blobs      --> blobs cut at roof steps and necks]
    fewer than min_cells cells dropped
    moments of each blob              --> centre, principal axes, length, width
                                          (fit_rectangles), median height
    cells of each blob                --> outline and holes   (blob_outline)

Why 8-connectivity by default (``connectivity=2``): the map's cells are 3 m, so a
building's wall at an angle becomes a staircase of cells, and a narrow rotated wing
can touch the rest of its blob only at a corner. With 4-connectivity it would split
into separate "buildings". The price: two buildings whose blobs meet only at a cell
corner are one blob. Either labelling gives the same blobs as the paper's single-pass
routine with the same neighbourhood (connected components are unique).

Nothing here reads the world or the simulator (import contract in pyproject.toml); the
truth-side scoring is :mod:`swarmsearch.sim.scoring`. Behaviour on L-shapes, touching
buildings, trees and slopes, with numbers: ``docs/building-detection.md``.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.paper import THRESHOLD_HEIGHT_M
from swarmsearch.planning.blob_split import (
    DEFAULT_MIN_PART_CELLS,
    DEFAULT_NECK_CELLS,
    DEFAULT_STEP_M,
    split_blobs,
)

# DetectedBuilding is what detect_buildings returns: re-exported here, where the agent
# imports it from.
from swarmsearch.planning.detected_building import ROOF_TOLERANCE_M, DetectedBuilding
from swarmsearch.planning.foliage import (
    FOLIAGE_ECHO_FRACTION,
    MIN_FOLIAGE_ECHOES,
    blob_echo_shares,
    without_foliage,
)

# The ground estimate lives in planning.ground; its names are re-exported here (issue
# #10 split this module) so that ``from swarmsearch.planning.buildings import
# estimate_ground`` keeps working. _check_map is the two modules' shared array check.
from swarmsearch.planning.ground import (
    DEFAULT_GROUND_TOLERANCE_M,
    DEFAULT_GROUND_WINDOW_M,
    _check_map,
    estimate_ground,
)
from swarmsearch.planning.outlines import (
    DEFAULT_OUTLINE,
    DEFAULT_SIMPLIFY_CELLS,
    blob_outline,
)

__all__ = [
    "DEFAULT_GROUND_TOLERANCE_M",
    "DEFAULT_GROUND_WINDOW_M",
    "DETECTION_METHODS",
    "DetectedBuilding",
    "adopt_outlines",
    "detect_buildings",
    "estimate_ground",
    "fit_rectangles",
    "threshold_mask",
]


DETECTION_METHODS = ("rectangle", "split", "rectangle-foliage", "split-foliage")
"""The detection methods: ``"rectangle"``, the paper's (every blob one building, its
moment rectangle), and ``"split"`` (blobs split at roof steps and necks first); each
with ``-foliage``: blobs the laser saw through (tree crowns) dropped first
(``echoes``, docs/vegetation.md)."""

FOLIAGE_SUFFIX = "-foliage"
"""A method name ending so drops blobs that look like vegetation to the laser."""


_STRUCTURES = {1: ndimage.generate_binary_structure(2, 1), 2: np.ones((3, 3), dtype=bool)}


def threshold_mask(
    height: ArrayLike,
    ground: ArrayLike,
    *,
    threshold_m: float = THRESHOLD_HEIGHT_M,
    observed: ArrayLike | None = None,
) -> NDArray[np.bool_]:
    """The paper's binary image: cells more than ``threshold_m`` above the ground.

    Parameters
    ----------
    height : array_like of shape (R, C), float
        Top-surface heights, metres, ``nan`` where unknown (never above).
    ground : float or array_like of shape (R, C)
        Ground height, metres (``nan`` cells are never above).
    threshold_m : float
        Threshold height above the ground, metres (> 0); the paper's 10 ft (Table 1).
    observed : array_like of shape (R, C), bool, optional
        If given, cells outside it are never above.

    Returns
    -------
    ndarray of shape (R, C), bool

    >>> threshold_mask([[0.0, 5.0, np.nan]], 1.0, threshold_m=3.0).tolist()
    [[False, True, False]]
    """
    h = np.asarray(height, dtype=float)
    if h.ndim != 2:
        raise ValueError(f"height: expected a 2D array, got shape {h.shape}")
    g = np.asarray(ground, dtype=float)
    if g.ndim != 0 and g.shape != h.shape:
        raise ValueError(f"ground: expected a number or an array of shape {h.shape}, got {g.shape}")
    if not (threshold_m > 0 and math.isfinite(threshold_m)):
        raise ValueError(f"threshold_m: expected a positive number of metres, got {threshold_m}")
    ok = np.isfinite(h) & np.isfinite(g)
    mask = np.zeros(h.shape, dtype=bool)
    mask[ok] = (h - g)[ok] > threshold_m
    if observed is not None:
        obs = np.asarray(observed, dtype=bool)
        if obs.shape != h.shape:
            raise ValueError(f"observed: expected shape {h.shape}, got {obs.shape}")
        mask &= obs
    return mask


def fit_rectangles(
    labels: ArrayLike, grid: GridSpec, n: int | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Rectangles with the same area moments as each labelled blob of cells.

    For blob ``i`` (cells where ``labels == i + 1``) of ``N`` cells with centres
    ``p_k``: centre of mass ``m = mean(p_k)``; inertia tensor (per unit mass) about
    ``m`` by the parallel-axis theorem, ``J = mean(p_k p_k^T) - m m^T``, plus each cell's
    own ``a^2 / 12`` about its centre on both axes (cell side ``a``: the cells are
    squares, not points). Its eigenvalues ``l1 >= l2`` and eigenvectors are the
    principal moments and axes. A uniform rectangle of side ``L`` has variance
    ``L^2 / 12`` along it, so ``L = sqrt(12 * l1)``, ``W = sqrt(12 * l2)``: with the
    cells' own term this is ``sqrt(12 * l + 1)`` cells for the centres' variance
    ``l`` (cells^2), the half-cell correction, exact for a blob that is a whole
    ``n x m`` block of cells (REFERENCE.md, "Moments of a blob").

    Parameters
    ----------
    labels : array_like of shape (R, C), int
        0 for background, 1..n for blobs (e.g. from :func:`scipy.ndimage.label`).
    grid : GridSpec
        The map's grid: cell centres and side.
    n : int, optional
        Number of blobs (default ``labels.max()``).

    Returns
    -------
    center : ndarray of shape (n, 2), float64
        Centres of mass, metres.
    length, width : ndarray of shape (n,), float64
        Rectangle sides, metres, ``length >= width``.
    heading : ndarray of shape (n,), float64
        Length axis, radians counterclockwise from east, in [0, pi); 0 for a blob whose
        two principal moments are equal.

    >>> lab = np.zeros((5, 8), int)
    >>> lab[1:3, 1:7] = 1                     # a 6 x 2 block of 3 m cells
    >>> c, L, W, h = fit_rectangles(lab, GridSpec((0.0, 0.0), 3.0, (5, 8)))
    >>> c.tolist(), np.round(L, 9).tolist(), np.round(W, 9).tolist(), h.tolist()
    ([[12.0, 6.0]], [18.0], [6.0], [0.0])
    """
    lab = np.asarray(labels)
    if lab.shape != grid.shape:
        raise ValueError(f"labels: expected the grid's shape {grid.shape}, got {lab.shape}")
    n = int(lab.max(initial=0)) if n is None else int(n)
    if n == 0:
        e = np.empty(0)
        return np.empty((0, 2)), e, e.copy(), e.copy()
    rows, cols = np.nonzero(lab)
    which = lab[rows, cols].astype(np.int64) - 1
    count = np.bincount(which, minlength=n).astype(float)
    if np.any(count == 0):
        raise ValueError("labels: expected every label 1..n to have at least one cell")

    def mean(w: NDArray) -> NDArray[np.float64]:
        return np.bincount(which, weights=w, minlength=n) / count

    # Cell-index units (x = col, y = row: a right-handed frame like east-north).
    x, y = cols.astype(float), rows.astype(float)
    mx, my = mean(x), mean(y)
    # Central moments from deviations about the blob's mean, not raw sums minus the
    # mean squared: the same parallel-axis theorem, without cancellation far from 0.
    dx, dy = x - mx[which], y - my[which]
    jxx, jyy, jxy = mean(dx * dx), mean(dy * dy), mean(dx * dy)
    half_trace = 0.5 * (jxx + jyy)
    radius = np.hypot(0.5 * (jxx - jyy), jxy)
    l1 = half_trace + radius + 1.0 / 12.0
    l2 = np.maximum(half_trace - radius, 0.0) + 1.0 / 12.0
    heading = np.mod(0.5 * np.arctan2(2.0 * jxy, jxx - jyy), math.pi)
    heading[heading >= math.pi] = 0.0
    a = grid.resolution
    center = grid.cell_to_world(my, mx)
    return center, a * np.sqrt(12.0 * l1), a * np.sqrt(12.0 * l2), heading


def detect_buildings(
    height: ArrayLike,
    grid: GridSpec,
    *,
    ground: ArrayLike | None = None,
    observed: ArrayLike | None = None,
    threshold_m: float = THRESHOLD_HEIGHT_M,
    min_cells: int = 2,
    connectivity: int = 2,
    min_area_m2: float = 0.0,
    min_flat_fraction: float = 0.0,
    wall_offset_cells: float = 0.0,
    ground_window_m: float = DEFAULT_GROUND_WINDOW_M,
    method: str = "rectangle",
    step_m: float = DEFAULT_STEP_M,
    neck_cells: int = DEFAULT_NECK_CELLS,
    min_part_cells: int = DEFAULT_MIN_PART_CELLS,
    simplify_cells: float = DEFAULT_SIMPLIFY_CELLS,
    outline: str = DEFAULT_OUTLINE,
    echoes: tuple[ArrayLike, ArrayLike] | None = None,
    max_echo_fraction: float = FOLIAGE_ECHO_FRACTION,
    outline_memo: dict | None = None,
) -> list[DetectedBuilding]:
    """Find the buildings in a 2.5D height map (the paper's hide-location detection).

    Threshold the height above the ground at ``threshold_m``, label the connected blobs
    (:func:`scipy.ndimage.label`), drop blobs of fewer than ``min_cells`` cells (and
    under ``min_area_m2``), and fit each remaining blob's moment rectangle
    (:func:`fit_rectangles`).

    Parameters
    ----------
    height : array_like of shape (R, C), float
        Top-surface height of each cell, metres (world z), ``nan`` where unknown.
    grid : GridSpec
        The map's grid, shape (R, C).
    ground : None, float or array_like of shape (R, C)
        Ground height, metres. None (default): :func:`estimate_ground` of the map
        itself (known cells: ``observed`` if given, else the finite heights), so raised
        and sloped ground works. A number: flat ground at that height.
    observed : array_like of shape (R, C), bool, optional
        Cells to trust (e.g. ``HeightMap.observed``); others are never part of a blob.
    threshold_m : float
        Threshold height above the ground, metres; the paper's 10 ft (Table 1). A cell
        is in the binary image when it is strictly higher.
    min_cells : int
        Smallest blob kept, cells (>= 1); the paper drops single-pixel blobs (2).
    connectivity : {1, 2}
        1: 4-neighbour, 2: 8-neighbour (default; see the module docstring).
    min_area_m2 : float
        Smallest blob footprint kept, m^2 (>= 0). The default 0 keeps the paper's
        behaviour: anything above the threshold is a building, a tree too. 40 m^2 (four
        10 ft cells are 37 m^2) drops a small tree's blob and keeps a 5 m x 4 m hut's
        (docs/building-detection.md).
    min_flat_fraction : float
        Smallest :attr:`DetectedBuilding.flat_fraction` kept, in [0, 1]. The default 0
        keeps every blob (the paper). 0.5 drops a tall tree's dome-shaped blob and keeps
        flat roofs and two-level buildings where one level is at least half the blob;
        it suits this simulator's flat-roofed prisms, not steep pitched roofs.
    wall_offset_cells : float
        How far, in cells, a blob reaches beyond a wall on average; the fitted length
        and width are shrunk by twice that along each axis (>= 0). The default 0 is the
        paper's fit. A top-surface map (``HeightMap``: a cell holding any roof reads as
        roof) puts a wall's blob edge half a cell out on average (a wall at a random
        offset inside its cell), so 0.5 undoes the bias: the rectangle's sides shrink by
        ``a * (|cos h| + |sin h|)`` (cell side ``a``, heading ``h``: the width of one
        cell across the axis), never below half a cell.
    ground_window_m : float
        ``window_m`` of :func:`estimate_ground` when ``ground`` is None.
    method : {"rectangle", "split", "rectangle-foliage", "split-foliage"}
        ``"rectangle"`` (default): the paper's, every blob is one building.
        ``"split"``: blobs are first split between roofs more than ``step_m`` apart in
        height and at necks (:func:`~swarmsearch.planning.blob_split.split_blobs`).
        ``-foliage``: then blobs the laser saw through are dropped (``echoes``).
    step_m, neck_cells, min_part_cells : float, int, int
        The split method's roof step (metres), neck erosion depth (cells) and smallest
        part (cells); unused by ``"rectangle"``.
    simplify_cells : float
        The outlines' simplification tolerance, cells (``wall_offset_cells`` moves
        their walls in too; :func:`~swarmsearch.planning.outlines.blob_outline`).
    outline : {"regular", "cells"}
        How the outlines are drawn (``method`` of
        :func:`~swarmsearch.planning.outlines.blob_outline`): ``"regular"`` (default)
        fits their edges to each blob's wall orientation, ``"cells"`` is the simplified
        cells' polygon (the first version). Only the outline fields change.
    echoes : (first, multi) of array_like of shape (R, C), int, optional
        For the ``-foliage`` methods: per cell, the first echoes placed in it and those
        with a second echo behind (:class:`~swarmsearch.mapping.echo_counts.EchoCounts`).
        A blob with at least :data:`MIN_FOLIAGE_ECHOES` first echoes of which more than
        ``max_echo_fraction`` had a second is vegetation and dropped; from the others
        the cells that are so by themselves are cut off (a crown touching a roof),
        and the blobs left are checked again. None: nothing is dropped (a scanner that
        reports one echo cannot tell).
    max_echo_fraction : float
        The share above which a blob is vegetation, in [0, 1]
        (:data:`FOLIAGE_ECHO_FRACTION`).
    outline_memo : dict, optional
        Outlines already drawn, by blob (its cells and where they lie) and outline
        settings; filled as outlines are drawn. Several methods run on one map (the
        agent's comparison) mostly find the same blobs, and an outline costs some
        milliseconds (:func:`~swarmsearch.planning.outlines.regularize`), so they share
        one. None: every outline is drawn.

    Returns
    -------
    list of DetectedBuilding
        In label order (row-major from the south-west corner), ids 0, 1, ...; empty
        when nothing rises above the threshold.

    Examples
    --------
    A 4 x 2 cell roof 6 m up on flat ground at 100 m, and a single-pixel post:

    >>> g = GridSpec((0.0, 0.0), 3.048, (6, 8))
    >>> h = np.full(g.shape, 100.0)
    >>> h[1:3, 2:6] = 106.0
    >>> h[5, 0] = 110.0
    >>> [b] = detect_buildings(h, g)
    >>> np.round(b.center_xy, 3).tolist(), round(b.length_m, 3), round(b.width_m, 3)
    ([12.192, 6.096], 12.192, 6.096)
    >>> b.heading_rad, b.height_m, b.cell_count, round(b.area_m2, 2)
    (0.0, 6.0, 8, 74.32)
    """
    h = _check_map(height, grid)
    if isinstance(min_cells, bool) or not isinstance(min_cells, int | np.integer) or min_cells < 1:
        raise ValueError(f"min_cells: expected an integer >= 1, got {min_cells!r}")
    if connectivity not in _STRUCTURES:
        raise ValueError(
            f"connectivity: expected 1 (4-neighbour) or 2 (8-neighbour), got {connectivity!r}"
        )
    if not (wall_offset_cells >= 0 and math.isfinite(wall_offset_cells)):
        raise ValueError(
            f"wall_offset_cells: expected a non-negative number of cells, got {wall_offset_cells}"
        )
    if not 0 <= min_flat_fraction <= 1:
        raise ValueError(f"min_flat_fraction: expected a number in [0, 1], got {min_flat_fraction}")
    if not (min_area_m2 >= 0 and math.isfinite(min_area_m2)):
        raise ValueError(f"min_area_m2: expected a non-negative number of m^2, got {min_area_m2}")
    if method not in DETECTION_METHODS:
        raise ValueError(f"method: expected one of {', '.join(DETECTION_METHODS)}, got {method!r}")
    if not 0 <= max_echo_fraction <= 1:
        raise ValueError(f"max_echo_fraction: expected a number in [0, 1], got {max_echo_fraction}")
    foliage = method.endswith(FOLIAGE_SUFFIX) and echoes is not None
    if echoes is not None:
        if len(echoes) != 2 or any(np.shape(e) != h.shape for e in echoes):
            raise ValueError(f"echoes: expected two arrays of shape {h.shape}")
    method = method.removesuffix(FOLIAGE_SUFFIX)
    obs = None if observed is None else np.asarray(observed, dtype=bool)
    if ground is None:
        known = np.isfinite(h) if obs is None else obs
        g = estimate_ground(h, known, grid, window_m=ground_window_m)
    else:
        g = np.asarray(ground, dtype=float)
    mask = threshold_mask(h, g, threshold_m=threshold_m, observed=obs)
    labels, n = ndimage.label(mask, structure=_STRUCTURES[connectivity])
    if n == 0:
        return []
    if foliage:
        structure = _STRUCTURES[connectivity]
        mask = without_foliage(mask, labels, n, echoes, max_echo_fraction, structure)
        labels, n = ndimage.label(mask, structure=_STRUCTURES[connectivity])
        if n == 0:
            return []
    above = h - np.broadcast_to(g, h.shape)
    if method == "split":
        labels, n = split_blobs(
            labels,
            above,
            connectivity=connectivity,
            step_m=step_m,
            neck_cells=neck_cells,
            min_part_cells=min_part_cells,
            unknown=~np.isfinite(h) if obs is None else ~obs,
        )
    index = np.arange(1, n + 1)
    count = np.bincount(labels.ravel(), minlength=n + 1)[1:]
    in_blob = labels > 0
    blob_of = labels[in_blob] - 1
    med = np.atleast_1d(ndimage.median(above, labels, index))
    on_roof = np.abs(above[in_blob] - med[blob_of]) <= ROOF_TOLERANCE_M
    flat = np.bincount(blob_of, weights=on_roof, minlength=n) / count
    keep = (
        (count >= min_cells) & (count * grid.cell_area >= min_area_m2) & (flat >= min_flat_fraction)
    )
    share = np.full(n, np.nan)
    if echoes is not None:
        n_first, share = blob_echo_shares(labels, n, echoes)
        if foliage:
            keep &= ~((n_first >= MIN_FOLIAGE_ECHOES) & (share > max_echo_fraction))
    if not keep.any():
        return []
    # Renumber the kept blobs 1..m in label order.
    m = int(keep.sum())
    new = np.zeros(n + 1, dtype=np.int64)
    new[1:][keep] = np.arange(1, m + 1)
    labels = new[labels]
    center, length, width, heading = fit_rectangles(labels, grid, m)
    cells, med, flat, share = count[keep], med[keep], flat[keep], share[keep]
    fill = cells * grid.cell_area / (length * width)
    if wall_offset_cells > 0:
        a = grid.resolution
        shrink = 2.0 * wall_offset_cells * a * (np.abs(np.cos(heading)) + np.abs(np.sin(heading)))
        length = np.maximum(length - shrink, 0.5 * a)
        width = np.maximum(width - shrink, 0.5 * a)
    top = np.atleast_1d(ndimage.maximum(above, labels, np.arange(1, m + 1)))
    outlines = [
        _outline(
            labels[sl] == i + 1,
            _sub_grid(grid, sl),
            wall_offset_cells=wall_offset_cells,
            simplify_cells=simplify_cells,
            method=outline,
            memo=outline_memo,
        )
        for i, sl in enumerate(ndimage.find_objects(labels, max_label=m))
    ]
    return [
        DetectedBuilding(
            id=i,
            center_xy=center[i],
            length_m=float(length[i]),
            width_m=float(width[i]),
            heading_rad=float(heading[i]),
            height_m=float(med[i]),
            area_m2=float(cells[i] * grid.cell_area),
            cell_count=int(cells[i]),
            max_height_m=float(top[i]),
            fill_ratio=float(fill[i]),
            flat_fraction=float(flat[i]),
            outline=outlines[i][0],
            holes=outlines[i][1],
            echo_share=float(share[i]),
        )
        for i in range(m)
    ]


def _outline(
    blob: NDArray[np.bool_],
    grid: GridSpec,
    *,
    wall_offset_cells: float,
    simplify_cells: float,
    method: str,
    memo: dict | None,
) -> tuple[NDArray[np.float64], tuple[NDArray[np.float64], ...]]:
    """:func:`~swarmsearch.planning.outlines.blob_outline` of one blob (its cells in its
    bounding block ``grid``), looked up in ``memo`` first (a :class:`DetectedBuilding`
    keeps a read-only copy, so the memo's arrays are never changed)."""
    settings = dict(
        wall_offset_cells=wall_offset_cells, simplify_cells=simplify_cells, method=method
    )
    if memo is None:
        return blob_outline(blob, grid, **settings)
    key = (
        blob.shape,
        np.packbits(blob).tobytes(),
        tuple(grid.origin),
        grid.resolution,
        wall_offset_cells,
        simplify_cells,
        method,
    )
    if key not in memo:
        memo[key] = blob_outline(blob, grid, **settings)
    return memo[key]


def _sub_grid(grid: GridSpec, sl: tuple[slice, slice]) -> GridSpec:
    """The block ``sl`` of ``grid`` as a grid of its own (same cells, same metres)."""
    rows, cols = sl
    x0, y0 = grid.xy_min
    a = grid.resolution
    return GridSpec(
        (x0 + cols.start * a, y0 + rows.start * a),
        a,
        (rows.stop - rows.start, cols.stop - cols.start),
    )


def adopt_outlines(
    received: list[DetectedBuilding], own: list[DetectedBuilding], *, min_share: float = 0.5
) -> list[DetectedBuilding]:
    """Received buildings (rectangles only) with the outlines of the own detections.

    A building list over the radio carries rectangles; an aircraft that flies outline
    loops takes each received building's outline from its own detection (same method,
    on its own map, which the shared terrain makes much the same): the own building
    whose outline overlaps the received rectangle most, if that overlap is at least
    ``min_share`` of the smaller of the two. The rest keep no outline (their rectangle
    loop is flown). Ids, rectangles and heights stay the received ones.

    >>> b = DetectedBuilding(0, [5.0, 5.0], 10.0, 10.0, 0.0, 6.0, 100.0, 11, 6.0)
    >>> mine = DetectedBuilding(3, [5.0, 5.0], 10.0, 10.0, 0.0, 6.0, 100.0, 11, 6.0,
    ...                         outline=[[0, 0], [10, 0], [10, 10], [0, 10]])
    >>> adopt_outlines([b], [mine])[0].outline.tolist()
    [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]
    """
    shapes = [(d, shapely.Polygon(d.outline, d.holes)) for d in own if d.outline is not None]
    out = []
    for r in received:
        rect = shapely.Polygon(r.corners())
        best, best_area = None, 0.0
        for d, poly in shapes:
            area = rect.intersection(poly).area if rect.intersects(poly) else 0.0
            if area > best_area:
                best, best_area = (d, poly), area
        if best is not None and best_area >= min_share * min(rect.area, best[1].area):
            d = best[0]
            r = DetectedBuilding(**{**r.__dict__, "outline": d.outline, "holes": d.holes})
        out.append(r)
    return out
