"""Blobs split between roofs and at necks: the ``"split"`` detection method.

The paper's detection (:mod:`swarmsearch.planning.buildings`) calls every connected
blob of the threshold image one building and describes it by its moment rectangle.
Real towns have neighbours a few metres apart (their blobs touch through the 3 m
cells that hold both walls) and buildings of several heights wall to wall.
:func:`split_blobs` parts each blob before the fit
(:mod:`swarmsearch.planning.outlines` draws the parts' outlines):

* within each blob, (1) **roof steps**: cells are grown into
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

What it cannot do: two buildings of the same height whose gap is narrower than a map
cell are one wall-to-wall blob on a top-surface map (the cell holding the gap holds
a roof edge too), with no neck and no step: nothing in the height map tells them
apart. A building of two roof levels is two buildings to the split method.

Nothing here reads the world or the simulator; ``docs/buildings.md`` has the numbers.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

__all__ = [
    "DEFAULT_MIN_PART_CELLS",
    "DEFAULT_NECK_CELLS",
    "DEFAULT_STEP_M",
    "split_blobs",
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
