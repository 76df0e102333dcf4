"""The paper's Voronoi mapping graph: 1-norm distance into unobserved space and its nodes.

"The algorithm expands the edges of the observed areas into the unobserved areas
until the edges converge on one another. This convergence effectively forms a
Voronoi graph. The nodes of this graph represent central points of the unobserved
areas. Each node has an associated value which measures the distance of these
centers from the nearest edge in a 1-norm sense" (Johnson et al. 2013, Mapping
Strategy, Figs. 2-4).

Growing every front one cell per step in the 4-neighbourhood is exactly the taxicab
(1-norm) distance transform, so the whole construction is three array functions:

- :func:`unobserved_distance`: the grown fronts, in cells (Fig. 3's surface);
- :func:`ridge_mask`: the cells where fronts meet (the Voronoi-like graph);
- :func:`voronoi_nodes`: the graph's nodes, the local maxima of the distance, one per
  plateau, each valued by its distance (Fig. 4's candidate aimpoints).

Everything outside the array counts as an edge: the search area's boundary is a
front too, so an unobserved cell on the border is at distance 1.

All functions work in cells; converting to metres is the caller's business through
:class:`swarmsearch.geometry.GridSpec`.
"""

from __future__ import annotations

from typing import Literal

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

__all__ = ["ridge_mask", "unobserved_distance", "voronoi_nodes"]

DistanceMethod = Literal["numba", "numpy", "scipy"]


def _as_mask(observed: ArrayLike) -> NDArray[np.bool_]:
    mask = np.asarray(observed)
    if mask.ndim != 2:
        raise ValueError(f"observed must be a 2D array, got shape {mask.shape}")
    if mask.dtype != np.bool_:
        raise ValueError(f"observed must have dtype bool, got {mask.dtype}")
    return mask


def _as_distance(distance: ArrayLike) -> NDArray[np.int64]:
    d = np.asarray(distance)
    if d.ndim != 2:
        raise ValueError(f"distance must be a 2D array, got shape {d.shape}")
    if not np.issubdtype(d.dtype, np.integer):
        raise ValueError(f"distance must have an integer dtype, got {d.dtype}")
    return d


@numba.njit(cache=True, nogil=True)
def _taxicab_two_pass(observed: NDArray[np.bool_]) -> NDArray[np.int32]:  # pragma: no cover
    # Rosenfeld-Pfaltz two-pass chamfer with the 4-neighbour mask, exact for the
    # city-block metric. Starting each unobserved cell at its distance to the outside
    # of the array (instead of padding) makes the boundary a front without a copy.
    rows, cols = observed.shape
    d = np.empty((rows, cols), dtype=np.int32)
    for r in range(rows):
        dr = min(r + 1, rows - r)
        for c in range(cols):
            if observed[r, c]:
                d[r, c] = 0
            else:
                v = min(dr, c + 1, cols - c)
                if r > 0 and d[r - 1, c] + 1 < v:
                    v = d[r - 1, c] + 1
                if c > 0 and d[r, c - 1] + 1 < v:
                    v = d[r, c - 1] + 1
                d[r, c] = v
    for r in range(rows - 1, -1, -1):
        for c in range(cols - 1, -1, -1):
            v = d[r, c]
            if r < rows - 1 and d[r + 1, c] + 1 < v:
                v = d[r + 1, c] + 1
            if c < cols - 1 and d[r, c + 1] + 1 < v:
                v = d[r, c + 1] + 1
            d[r, c] = v
    return d


def _taxicab_scipy(observed: NDArray[np.bool_]) -> NDArray[np.int32]:
    # cdt measures the distance of nonzero cells to the nearest zero; a one-cell
    # False frame puts the outside of the area at distance 1 from the border cells.
    padded = np.pad(~observed, 1, mode="constant", constant_values=False)
    d = ndimage.distance_transform_cdt(padded, metric="taxicab")
    return np.ascontiguousarray(d[1:-1, 1:-1], dtype=np.int32)


def _taxicab_1d(f: NDArray[np.int64], axis: int) -> NDArray[np.int64]:
    # g[i] = min_j f[j] + |i - j| along one axis, as two running minima:
    # min_{j<=i} (f[j] - j) + i  and  min_{j>=i} (f[j] + j) - i.
    n = f.shape[axis]
    shape = [1, 1]
    shape[axis] = n
    i = np.arange(n, dtype=np.int64).reshape(shape)
    fwd = np.minimum.accumulate(f - i, axis=axis) + i
    rev = np.flip(np.minimum.accumulate(np.flip(f + i, axis=axis), axis=axis), axis=axis) - i
    return np.minimum(fwd, rev)


def _taxicab_numpy(observed: NDArray[np.bool_]) -> NDArray[np.int32]:
    # The taxicab metric is separable: a 1D transform down the columns, then along
    # the rows, of the framed array is exact. "Infinity" is any value above the
    # largest possible distance, kept small so nothing overflows.
    rows, cols = observed.shape
    big = rows + cols + 2
    f = np.full((rows + 2, cols + 2), 0, dtype=np.int64)
    f[1:-1, 1:-1] = np.where(observed, 0, big)
    f = _taxicab_1d(_taxicab_1d(f, axis=0), axis=1)
    return np.ascontiguousarray(f[1:-1, 1:-1], dtype=np.int32)


_METHODS = {"numba": _taxicab_two_pass, "numpy": _taxicab_numpy, "scipy": _taxicab_scipy}


def unobserved_distance(
    observed: ArrayLike, *, method: DistanceMethod = "numba"
) -> NDArray[np.int32]:
    """Taxicab distance, in cells, from each unobserved cell to the nearest edge.

    An *edge* is an observed cell or the outside of the array (the search area's
    boundary), so fronts grow from both, one cell per step in the 4-neighbourhood,
    as in the paper's Fig. 3.

    Parameters
    ----------
    observed : ndarray of shape (R, C), dtype bool
        True where the cell has been observed.
    method : {"numba", "numpy", "scipy"}, keyword-only
        Kernel: a numba two-pass chamfer (the default, fastest: see
        ``benchmarks/bench_plan.py``), a vectorised separable numpy transform, or
        :func:`scipy.ndimage.distance_transform_cdt` on a padded copy. All three
        give identical results.

    Returns
    -------
    distance : ndarray of shape (R, C), dtype int32
        0 on observed cells; >= 1 on unobserved cells (1 on an unobserved cell that
        touches an observed cell or the array border).

    Examples
    --------
    >>> observed = np.zeros((3, 5), dtype=bool)
    >>> unobserved_distance(observed)
    array([[1, 1, 1, 1, 1],
           [1, 2, 2, 2, 1],
           [1, 1, 1, 1, 1]], dtype=int32)
    """
    mask = _as_mask(observed)
    try:
        kernel = _METHODS[method]
    except KeyError:
        raise ValueError(f"method must be one of {sorted(_METHODS)}, got {method!r}") from None
    if mask.size == 0:
        return np.zeros(mask.shape, dtype=np.int32)
    return kernel(np.ascontiguousarray(mask))


@numba.njit(cache=True, nogil=True)
def _plateaus(d, min_value):  # pragma: no cover
    # Candidates (value >= min_value and >= all 8 neighbours, outside = 0) grouped
    # into 8-connected plateaus by a depth-first flood, in one compiled sweep: the
    # scipy equivalent (maximum_filter + label) is ~10x slower on 1000 x 1000.
    rows, cols = d.shape
    cand = np.zeros((rows, cols), dtype=np.bool_)
    n = 0
    for r in range(rows):
        for c in range(cols):
            v = d[r, c]
            if v < min_value:
                continue
            ok = True
            for dr in range(-1, 2):
                rr = r + dr
                if rr < 0 or rr >= rows:
                    continue
                for dc in range(-1, 2):
                    cc = c + dc
                    if 0 <= cc < cols and d[rr, cc] > v:
                        ok = False
            if ok:
                cand[r, c] = True
                n += 1
    out_r = np.empty(n, dtype=np.int64)
    out_c = np.empty(n, dtype=np.int64)
    out_l = np.empty(n, dtype=np.int64)
    stack = np.empty(n, dtype=np.int64)
    k = 0
    label = 0
    for r in range(rows):
        for c in range(cols):
            if not cand[r, c]:
                continue
            label += 1
            cand[r, c] = False
            top = 0
            stack[0] = r * cols + c
            while top >= 0:
                idx = stack[top]
                top -= 1
                pr = idx // cols
                pc = idx - pr * cols
                out_r[k] = pr
                out_c[k] = pc
                out_l[k] = label
                k += 1
                for dr in range(-1, 2):
                    rr = pr + dr
                    if rr < 0 or rr >= rows:
                        continue
                    for dc in range(-1, 2):
                        cc = pc + dc
                        if 0 <= cc < cols and cand[rr, cc]:
                            cand[rr, cc] = False
                            top += 1
                            stack[top] = rr * cols + cc
    return out_r, out_c, out_l, label


def voronoi_nodes(
    distance: ArrayLike, *, min_value: int = 1
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """Nodes of the Voronoi-like graph: local maxima of the distance, one per plateau.

    A cell is a candidate when its value is >= each of its 8 neighbours (cells
    outside the array count as 0) and >= ``min_value``. Two 8-adjacent candidates
    necessarily have equal values, so the candidates split into connected
    plateaus (8-connectivity) of one value each, such as the flat crest of a
    rectangle's distance roof. Each plateau gives one node: its cell nearest the
    plateau's centroid (ties to the lower row, then column), so an annular plateau
    still yields a cell on the plateau.

    Parameters
    ----------
    distance : ndarray of shape (R, C), integer dtype
        Distance to the nearest edge, cells, as from :func:`unobserved_distance`.
    min_value : int, keyword-only
        Smallest node value kept, cells (>= 1; 0 would make observed cells nodes).

    Returns
    -------
    rows, cols, values : ndarray of shape (K,), dtype int64
        Node cells and their values (cells), sorted by descending value, then
        row, then column.

    Examples
    --------
    A 5 x 7 unobserved rectangle: one node at its centre, valued by half its short
    side (rounded up).

    >>> d = unobserved_distance(np.zeros((5, 7), dtype=bool))
    >>> voronoi_nodes(d)
    (array([2]), array([3]), array([3]))
    """
    d = _as_distance(distance)
    if isinstance(min_value, bool) or not isinstance(min_value, int | np.integer):
        raise ValueError(f"min_value must be an int >= 1, got {min_value!r}")
    if min_value < 1:
        raise ValueError(f"min_value must be an int >= 1, got {min_value}")
    empty = np.zeros(0, dtype=np.int64)
    if d.size == 0:
        return empty, empty.copy(), empty.copy()
    if d.dtype not in (np.int32, np.int64):
        d = d.astype(np.int64)  # two compiled variants are enough
    r, c, lab, n = _plateaus(np.ascontiguousarray(d), int(min_value))
    if n == 0:
        return empty, empty.copy(), empty.copy()
    count = np.bincount(lab, minlength=n + 1)[1:].astype(float)
    mean_r = np.bincount(lab, weights=r, minlength=n + 1)[1:] / count
    mean_c = np.bincount(lab, weights=c, minlength=n + 1)[1:] / count
    d2 = (r - mean_r[lab - 1]) ** 2 + (c - mean_c[lab - 1]) ** 2
    # Within each plateau: nearest to the centroid, then lowest row, then column.
    order = np.lexsort((c, r, d2, lab))
    first = order[np.r_[True, lab[order][1:] != lab[order][:-1]]]
    nr = r[first].astype(np.int64)
    nc = c[first].astype(np.int64)
    nv = d[nr, nc].astype(np.int64)
    out = np.lexsort((nc, nr, -nv))
    return nr[out], nc[out], nv[out]


def ridge_mask(distance: ArrayLike) -> NDArray[np.bool_]:
    """Cells where the grown fronts meet: the Voronoi-like graph of the paper's Fig. 3.

    A cell with a positive distance lies on the ridge when, along its row or its
    column, it is at least as far from an edge as both neighbours and strictly
    farther than one of them: the fronts from the two sides arrived there together
    (within a cell). Flat slopes parallel to an edge are not ridge; the crest of a
    corridor two cells wide is two cells thick. Outside the array counts as 0.

    Parameters
    ----------
    distance : ndarray of shape (R, C), integer dtype
        Distance to the nearest edge, cells, as from :func:`unobserved_distance`.

    Returns
    -------
    ridge : ndarray of shape (R, C), dtype bool

    Examples
    --------
    >>> d = unobserved_distance(np.zeros((3, 6), dtype=bool))
    >>> ridge_mask(d).astype(int)
    array([[1, 0, 0, 0, 0, 1],
           [0, 1, 1, 1, 1, 0],
           [1, 0, 0, 0, 0, 1]])
    """
    d = _as_distance(distance).astype(np.int64)
    p = np.pad(d, 1, mode="constant", constant_values=0)
    centre = p[1:-1, 1:-1]
    ridge = np.zeros(d.shape, dtype=bool)
    for a, b in ((p[:-2, 1:-1], p[2:, 1:-1]), (p[1:-1, :-2], p[1:-1, 2:])):
        ridge |= (centre >= a) & (centre >= b) & ((centre > a) | (centre > b))
    return ridge & (d > 0)
