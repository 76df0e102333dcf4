"""Buildings as they are: blobs split between roofs and at necks, and their outlines.

The paper's detection (:mod:`swarmsearch.planning.buildings`) calls every connected
blob of the threshold image one building and describes it by its moment rectangle.
Real towns have neighbours a few metres apart (their blobs touch through the 3 m
cells that hold both walls) and buildings of several heights wall to wall. This
module adds the ``"split"`` method and the outline of every blob:

* :func:`split_blobs`: within each blob, (1) **roof steps**: cells are grown into
  regions over neighbours whose heights differ by at most ``step_m`` (region growing
  on roof height: a flat or gently sloped roof is one region, a wall between roofs
  of different heights a boundary); a region that is not a roof (under half its cells
  within 0.5 m of its median: the wall returns at mid-height round a tall building,
  a tree crown's dome; or a band one or two cells thick, mostly on the blob's rim:
  wall returns)
  rejoins its neighbour; and (2) **necks**: each region is eroded by
  ``neck_cells`` cells (the cells whose Euclidean distance to the blob's outside is
  at most that go); when two or more cores are left, every cell goes back to the
  core nearest it along the region (a geodesic growth), so a bridge up to
  ``2 * neck_cells`` cells wide is cut and the wide parts stay. An L-shaped or
  courtyard building (arms and wings wider than the neck) erodes to one connected
  core and stays one. Parts smaller than ``min_part_cells`` go back to the
  neighbouring part they share the longest border with (a chimney, a ragged edge).
* :func:`blob_outline`: the union of a blob's cells as a polygon (holes kept), moved
  in by the wall offset (the top-surface map widens a blob by half a cell beyond each
  wall on average; a mitred negative buffer) and simplified (Douglas-Peucker, holes and
  topology kept); by default (``"regular"``, :func:`regularize`) its edges are then
  fitted to the blob's wall direction and its perpendicular, each placed by least
  squares on the staircase of cells it stands for, so a slanted wall becomes one
  straight edge at the wall's angle.

What it cannot do: two buildings of the same height whose gap is narrower than a map
cell are one wall-to-wall blob on a top-surface map (the cell holding the gap holds
a roof edge too), with no neck and no step: nothing in the height map tells them
apart. A building of two roof levels is two buildings to the split method.

Nothing here reads the world or the simulator; ``docs/buildings.md`` has the numbers.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from numpy.typing import NDArray
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from swarmsearch.geometry.grid import GridSpec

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

DEFAULT_STEP_M = 1.0
"""Largest height difference between neighbouring cells of one roof, metres: ten laser
noise sigmas (10 cm) and well under a storey (about 3 m)."""

ROOF_TOLERANCE_M = 0.5
"""A part's cell within this of the part's median height is on its roof, metres (as
:data:`swarmsearch.planning.buildings.ROOF_TOLERANCE_M`)."""

MIN_ROOF_FLAT = 0.5
"""A part of a roof-step split must have at least this share of its cells on its roof
(within :data:`ROOF_TOLERANCE_M` of its median); a rougher part (the mid-height wall
returns round a tower, a tree's dome) rejoins a neighbour."""

DEFAULT_NECK_CELLS = 1
"""Erosion depth of the neck test, cells: bridges up to two cells (6 m) wide are cut."""

DEFAULT_MIN_PART_CELLS = 4
"""Smallest part a blob is split into, cells; smaller parts rejoin a neighbour. Four
10 ft cells are 37 m^2: an 8 m wide terrace house between two taller ones keeps only
its one middle column of cells (the top-surface rule gives both edge columns to the
taller roofs), four cells deep."""

DEFAULT_SIMPLIFY_CELLS = 0.5
"""Douglas-Peucker tolerance of an outline, cells: half a cell straightens a staircase."""

# Neighbour offsets (drow, dcol), each pair once: 4- and 8-connectivity.
_OFFSETS = {1: ((0, 1), (1, 0)), 2: ((0, 1), (1, 0), (1, 1), (1, -1))}


def _pairs(mask: NDArray[np.bool_], connectivity: int):
    """Neighbouring cell pairs inside ``mask``: (flat index a, flat index b) arrays."""
    rows, cols = mask.shape
    idx = np.arange(mask.size).reshape(mask.shape)
    out_a, out_b = [], []
    for dr, dc in _OFFSETS[connectivity]:
        r0, r1 = 0, rows - dr
        c0, c1 = max(0, -dc), cols - max(0, dc)
        a = (slice(r0, r1), slice(c0, c1))
        b = (slice(r0 + dr, r1 + dr), slice(c0 + dc, c1 + dc))
        both = mask[a] & mask[b]
        out_a.append(idx[a][both])
        out_b.append(idx[b][both])
    return np.concatenate(out_a), np.concatenate(out_b)


def _components(n_nodes: int, a: NDArray, b: NDArray) -> NDArray[np.int64]:
    g = coo_matrix((np.ones(len(a)), (a, b)), shape=(n_nodes, n_nodes))
    return connected_components(g, directed=False)[1]


def _merge_small(
    part: NDArray[np.int64], mask: NDArray[np.bool_], connectivity: int, min_cells: int
) -> NDArray[np.int64]:
    """Parts (labels >= 1 in ``part``, 0 outside ``mask``) under ``min_cells`` join the
    neighbouring part with the longest shared border, smallest first, until none is
    left (or one part is all there is)."""
    part = part.copy()
    a, b = _pairs(mask, connectivity)
    flat = part.ravel()
    while True:
        ids, counts = np.unique(flat[flat > 0], return_counts=True)
        if len(ids) <= 1:
            return part
        small = ids[counts < min_cells]
        if len(small) == 0:
            return part
        # The smallest (ties: the lowest id) goes first: deterministic.
        k = int(small[np.argmin(counts[np.isin(ids, small)])])
        if not _join_neighbour(flat, a, b, k):
            return part  # not touching anything (cannot happen inside one blob)


def _join_neighbour(
    flat: NDArray[np.int64], a: NDArray[np.int64], b: NDArray[np.int64], k: int
) -> bool:
    """Relabel part ``k`` (in ``flat``, in place) as the part it shares the longest border
    with, over the neighbouring cell pairs ``(a, b)``; ties: the lowest id. False (and
    nothing changed) when ``k`` touches no other part."""
    pa, pb = flat[a], flat[b]
    other = np.concatenate([pb[(pa == k) & (pb != k)], pa[(pb == k) & (pa != k)]])
    if len(other) == 0:
        return False
    nb, nc = np.unique(other, return_counts=True)
    flat[flat == k] = int(nb[np.argmax(nc)])
    return True


def _merge_rough(
    part: NDArray[np.int64],
    mask: NDArray[np.bool_],
    h: NDArray[np.float64],
    connectivity: int,
    tol_m: float,
    min_flat: float,
) -> NDArray[np.int64]:
    """Parts that are not a roof join the neighbouring part with the longest shared
    border, smallest first, until every part is a roof or one part is left. Not a roof:
    under ``min_flat`` of its cells within ``tol_m`` of its median height (wall returns
    at mid-height round a tall building, a tree's dome), or thin (no cell with all four
    neighbours in the part) with at least half its cells on the blob's rim (a band of
    wall returns along the outside; a lower roof between two higher ones, like a
    narrow terrace house, has most of its cells off the rim)."""
    part = part.copy()
    a, b = _pairs(mask, connectivity)
    flat = part.ravel()
    hv = h.ravel()
    cross = ndimage.generate_binary_structure(2, 1)
    rim = (mask & ~ndimage.binary_erosion(mask, structure=cross, border_value=0)).ravel()
    while True:
        ids, counts = np.unique(flat[flat > 0], return_counts=True)
        if len(ids) <= 1:
            return part
        rough = []
        for k, n in zip(ids, counts, strict=True):
            own = flat == k
            hk = hv[own]
            mine = own.reshape(mask.shape)
            thin = not ndimage.binary_erosion(mine, structure=cross, border_value=0).any()
            band = thin and rim[own].mean() >= 0.5
            if band or np.mean(np.abs(hk - np.median(hk)) <= tol_m) < min_flat:
                rough.append((n, k))
        if not rough:
            return part
        k = min(rough)[1]
        if not _join_neighbour(flat, a, b, k):
            return part


def _merge_alike(
    part: NDArray[np.int64],
    mask: NDArray[np.bool_],
    h: NDArray[np.float64],
    connectivity: int,
    step_m: float,
) -> NDArray[np.int64]:
    """Touching parts whose median heights are within ``step_m`` are one roof: merged,
    the closest pair first (two parts of one roof that met only through a rough cell,
    once that cell has joined one of them)."""
    part = part.copy()
    a, b = _pairs(mask, connectivity)
    flat = part.ravel()
    hv = h.ravel()
    while True:
        pa, pb = flat[a], flat[b]
        cross = pa != pb
        if not cross.any():
            return part
        pairs = np.unique(np.sort(np.stack([pa[cross], pb[cross]], axis=1), axis=1), axis=0)
        med = {int(k): float(np.median(hv[flat == k])) for k in np.unique(pairs)}
        gaps = [(abs(med[int(i)] - med[int(j)]), int(i), int(j)) for i, j in pairs]
        d, i, j = min(gaps)
        if d > step_m:
            return part
        flat[flat == j] = i


def _grow(seeds: NDArray[np.int64], mask: NDArray[np.bool_], connectivity: int):
    """Every cell of ``mask`` to the seed label nearest it along ``mask`` (breadth-first,
    in rounds; a cell reached by two labels in one round takes the lower)."""
    lab = np.where(mask, seeds, 0)
    structure = ndimage.generate_binary_structure(2, connectivity)
    big = int(lab.max(initial=0)) + 1  # "no label yet" (a small sentinel: no overflow)
    while True:
        todo = mask & (lab == 0)
        if not todo.any():
            return lab
        # The lowest neighbouring label: a grey erosion of labels with 0 read as "big".
        cand = ndimage.grey_erosion(np.where(lab > 0, lab, big), footprint=structure,
                                    mode="constant", cval=big)  # fmt: skip
        take = todo & (cand < big)
        if not take.any():
            return lab  # cells cut off from every seed (cannot happen in a region)
        lab[take] = cand[take]


def _split_one(
    region: NDArray[np.bool_], unknown: NDArray[np.bool_], connectivity: int, neck_cells: int
):
    """Labels 1..k of one connected region cut at its necks (k = 1 if it has none).

    Unknown cells next to the region count as roof for the test: a neck of cells the
    map has not seen yet is no evidence of a gap between buildings."""
    structure = ndimage.generate_binary_structure(2, connectivity)
    ext = region | (unknown & ndimage.binary_dilation(region, structure=structure))
    padded = np.pad(ext, 1)
    dist = ndimage.distance_transform_edt(padded)[1:-1, 1:-1]
    core = ext & (dist > neck_cells)
    seeds, k = ndimage.label(core, structure=structure)
    if k < 2:
        return region.astype(np.int64), 1
    grown = _grow(seeds.astype(np.int64), ext, connectivity)
    grown = np.where(region, grown, 0)
    ids = np.unique(grown[grown > 0])
    if len(ids) < 2:
        return region.astype(np.int64), 1
    remap = np.zeros(int(grown.max()) + 1, dtype=np.int64)
    remap[ids] = np.arange(1, len(ids) + 1)
    return remap[grown], len(ids)


def split_blobs(
    labels: NDArray[np.integer],
    above: NDArray[np.floating],
    *,
    connectivity: int = 2,
    step_m: float = DEFAULT_STEP_M,
    neck_cells: int = DEFAULT_NECK_CELLS,
    min_part_cells: int = DEFAULT_MIN_PART_CELLS,
    unknown: NDArray[np.bool_] | None = None,
) -> tuple[NDArray[np.int64], int]:
    """Split labelled blobs between roofs of different heights and at narrow necks.

    Parameters
    ----------
    labels : ndarray of shape (R, C), int
        0 for background, 1..n for blobs (:func:`scipy.ndimage.label`).
    above : ndarray of shape (R, C), float
        Height above the ground, metres (finite on every blob cell).
    connectivity : {1, 2}
        The blobs' neighbourhood (as they were labelled).
    step_m : float
        Neighbouring cells whose heights differ by more than this are on different
        roofs, metres (> 0; ``inf`` turns the roof test off).
    neck_cells : int
        Erosion depth of the neck test, cells (>= 0; 0 turns it off).
    min_part_cells : int
        Parts smaller than this rejoin a neighbouring part, cells (>= 1).
    unknown : ndarray of shape (R, C), bool, optional
        Cells the map has not observed: they count as roof in the neck test, so a
        building half seen is not cut where the unseen part narrows it.

    Returns
    -------
    labels : ndarray of shape (R, C), int64
        0 for background, 1..m for the parts, numbered in the order of their first
        cell in a row-major scan from the south-west corner (as ``ndimage.label``).
    m : int

    >>> lab = np.zeros((4, 9), int); lab[:, :] = 1
    >>> above = np.full((4, 9), 5.0); above[:, 5:] = 8.0   # two roofs wall to wall
    >>> new, m = split_blobs(lab, above)
    >>> m, new[0].tolist()
    (2, [1, 1, 1, 1, 1, 2, 2, 2, 2])
    """
    lab = np.asarray(labels)
    h = np.asarray(above, dtype=float)
    if not step_m > 0:
        raise ValueError(f"step_m: expected a positive number of metres, got {step_m}")
    if int(neck_cells) != neck_cells or neck_cells < 0:
        raise ValueError(f"neck_cells: expected a whole number >= 0, got {neck_cells!r}")
    if int(min_part_cells) != min_part_cells or min_part_cells < 1:
        raise ValueError(f"min_part_cells: expected a whole number >= 1, got {min_part_cells!r}")
    unk = np.zeros(lab.shape, bool) if unknown is None else np.asarray(unknown, dtype=bool)
    if unk.shape != lab.shape:
        raise ValueError(f"unknown: expected shape {lab.shape}, got {unk.shape}")
    out = np.zeros(lab.shape, dtype=np.int64)
    next_id = 1
    for k, sl in enumerate(ndimage.find_objects(lab), start=1):
        if sl is None:
            continue
        # One cell of margin so that the neck test's distances see the outside.
        sl = tuple(slice(max(s.start - 1, 0), s.stop + 1) for s in sl)
        blob = lab[sl] == k
        hb = np.where(blob, h[sl], np.nan)
        # (1) roof regions: neighbours within step_m of each other.
        a, b = _pairs(blob, connectivity)
        same = np.abs(hb.ravel()[a] - hb.ravel()[b]) <= step_m
        comp = _components(blob.size, a[same], b[same])
        part = np.where(blob, comp.reshape(blob.shape) + 1, 0)
        part = _merge_small(part, blob, connectivity, min_part_cells)
        part = _merge_rough(part, blob, hb, connectivity, ROOF_TOLERANCE_M, MIN_ROOF_FLAT)
        part = _merge_alike(part, blob, hb, connectivity, step_m)
        # (2) necks, region by region.
        pieces = np.zeros(blob.shape, dtype=np.int64)
        n_pieces = 0
        for r in np.unique(part[part > 0]):
            sub, m = (
                _split_one(part == r, unk[sl] & ~blob, connectivity, int(neck_cells))
                if neck_cells
                else ((part == r).astype(np.int64), 1)
            )
            pieces[sub > 0] = sub[sub > 0] + n_pieces
            n_pieces += m
        pieces = _merge_small(pieces, blob, connectivity, min_part_cells)
        view = out[sl]
        # Unique ids across blobs (renumbered in scan order below).
        ids = np.unique(pieces[blob])
        remap = np.zeros(int(pieces.max()) + 1, dtype=np.int64)
        remap[ids] = np.arange(next_id, next_id + len(ids))
        view[blob] = remap[pieces[blob]]
        next_id += len(ids)
    # Renumber in row-major order of first cells (deterministic, like ndimage.label).
    flat = out.ravel()
    nz = flat[flat > 0]
    _, first = np.unique(nz, return_index=True)
    order = np.unique(nz)[np.argsort(first)]
    remap = np.zeros(int(out.max(initial=0)) + 1, dtype=np.int64)
    remap[order] = np.arange(1, len(order) + 1)
    return remap[out], len(order)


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
