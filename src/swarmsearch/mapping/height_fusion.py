"""The 2.5D height map's fusion rule: points into cells, and cells merged from elsewhere.

The layers and what they mean are described in :mod:`swarmsearch.mapping.height_map`
(the map), the parameters in :mod:`swarmsearch.mapping.height_layers`. This module
holds the rule, as numba kernels that update the layers in place and the public
functions on arrays that check their input and call them (:func:`fuse_points`,
:func:`fuse_cells`); :class:`~swarmsearch.mapping.height_map.HeightMap` runs the same
kernels on its own layers.

Fusion rule, per measurement ``(z, s2_z, t)`` into a cell ``(h, s2, tc)``, applied in
the order the measurements come (deterministic):

1. empty cell: take the measurement, ``(h, s2, tc) <- (z, max(s2_z, floor), t)``;
2. Mahalanobis distance ``d = |z - h| / sqrt(s2 + s2_z)``. Unlike ETH's
   ``elevation_mapping`` (``d = |z - h| / sqrt(s2)``) the measurement variance is
   included, so that ``d`` is the standardised innovation: with ETH's form a cell that
   has fused many points has ``s2`` near the floor and every fresh point becomes an
   outlier;
3. ``d <= mahalanobis_threshold`` (2.5, ETH): 1D Kalman update
   ``h <- (s2*z + s2_z*h) / (s2 + s2_z)``, ``s2 <- max(s2*s2_z / (s2 + s2_z), floor)``,
   ``tc <- max(tc, t)``;
4. ``d > threshold`` and ``z > h``: the higher surface wins, the cell is reset to the
   measurement (an obstacle is never averaged away);
5. ``d > threshold`` and ``z < h``: the height is kept. If the inflation
   ``lower_outlier_inflation_m2`` is above 0 and the measurement is newer than the
   cell (``t > tc``), the variance grows by the inflation and ``tc <- t``, so a moved
   object is forgotten after enough later scans; a lower point from the same scan as
   the cell's last change is ignored (ETH does the same: within one scan a lower
   point is the ground beside a roof, not evidence of change), which also caps the
   inflation at one step per cell per scan. With no inflation, the default for a
   static world (the paper's village), nothing changes: :class:`HeightMapParams`
   says why forgetting costs more than it gives there.

The variance floor ``min_variance_m2`` keeps a cell that has fused thousands of
points able to move. Rule 4 has a price under noise: a point 2.5 sigma high resets the
cell (and its variance), and the following inliers pull it back, so a cell's height
leans slightly towards the top of its noise; for a DSM that feeds obstacle avoidance
this is the safe side. Sources: REFERENCE.md (ETH elevation_mapping, ElevationMap.cpp:
Mahalanobis gate 2.5, Kalman update, ``multiHeightNoise``, ``minVariance``).

Merging cells received from elsewhere (:func:`fuse_cells`) uses the same rule with one
change: an inlier is not Kalman-fused but fused by 1D covariance intersection, whose
optimum in one dimension is simply the estimate with the smaller variance. A received
cell is already a fusion of many points that may share ours (aircraft relay what they
heard), and the Kalman update of correlated estimates double counts: two aircraft
exchanging the same cell would drive its variance to zero. Covariance intersection
(Julier and Uhlmann, 1997) is consistent for unknown correlation. The resulting merge is
idempotent: merging a map with itself, or the same cells twice, changes nothing. For
that, after a newer, lower incoming cell has inflated ours, it is tested once more and
the inlier rule applies if the two are now consistent.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from swarmsearch.geometry.grid import cell_of
from swarmsearch.mapping.height_layers import HeightMapParams

__all__ = ["fuse_cells", "fuse_points"]


# ---------------------------------------------------------------------------------------
# Numba kernels (in place)
# ---------------------------------------------------------------------------------------
@njit(cache=True, inline="always")
def _fuse_one(height, variance, time, r, c, zi, vi, ti, gate, inflation, floor):
    # One measurement into cell (r, c), in place; returns whether the cell changed.
    vz = max(vi, floor)
    h = height[r, c]
    s2 = variance[r, c]
    tc = time[r, c]
    if not (math.isfinite(h) and math.isfinite(s2)):
        nh, ns2, nt = zi, vz, ti
    else:
        d = abs(zi - h) / math.sqrt(s2 + vz)
        if d <= gate:
            den = s2 + vz
            nh = (s2 * zi + vz * h) / den
            ns2 = max(s2 * vz / den, floor)
            nt = tc if tc >= ti else ti
        elif zi > h:
            nh, ns2, nt = zi, vz, ti
        elif inflation > 0.0 and (ti > tc or not math.isfinite(tc)):
            nh, ns2, nt = h, s2 + inflation, ti
        else:
            # Without inflation a lower surface is no news: the cell, its time and
            # the terrain sent to others stay as they are.
            return False
    if nh != h or ns2 != s2 or not (nt == tc):
        height[r, c] = nh
        variance[r, c] = ns2
        time[r, c] = nt
        return True
    return False


@njit(cache=True, inline="always")
def _note_change(seen, changed, k, f):
    # Append flat cell f to changed[:k] once per call of a kernel (seen: all False on
    # entry, reset by _changed_cells); returns the new count.
    if not seen[f]:
        seen[f] = True
        changed[k] = f
        k += 1
    return k


@njit(cache=True, inline="always")
def _changed_cells(seen, changed, k):
    # The flat indices noted by _note_change, unique, in the order noted; leaves seen
    # all False again. The callers sort them with numpy (np.sort in a kernel compiles
    # numba's quicksort, about 2 s on a first run; the sorted values are the same).
    for j in range(k):
        seen[changed[j]] = False
    return changed[:k]


@njit(cache=True)
def _fuse_points_kernel(
    height, variance, time, seen, rows, cols, z, var, t, gate, inflation, floor
):
    # In place; returns the unique flat indices of the changed cells (unsorted). seen is a
    # flat (R*C,) scratch, all False on entry and on exit, so that the cost of a call
    # does not grow with the map.
    n_rows, n_cols = height.shape
    changed = np.empty(rows.size, np.int64)
    k = 0
    for i in range(rows.size):
        r = rows[i]
        c = cols[i]
        if r < 0 or r >= n_rows or c < 0 or c >= n_cols:
            continue
        if _fuse_one(height, variance, time, r, c, z[i], var[i], t[i], gate, inflation, floor):
            k = _note_change(seen, changed, k, r * n_cols + c)
    return _changed_cells(seen, changed, k)


@njit(cache=True)
def _insert_points_kernel(
    height, variance, time, seen, points, var, t, x0, y0, res, gate, inflation, floor
):
    # As _fuse_points_kernel for world points at one time t; the cell arithmetic is
    # the grid's own (cell_of, as GridSpec.world_to_cell) on the scalars passed in.
    # Bad input is reported, before anything changes, as [-1] (a point not finite) or
    # [-2] (a variance not finite or negative).
    n_rows, n_cols = height.shape
    n = points.shape[0]
    for i in range(n):
        if not (
            math.isfinite(points[i, 0])
            and math.isfinite(points[i, 1])
            and math.isfinite(points[i, 2])
        ):
            return np.full(1, -1, np.int64)
        if not (math.isfinite(var[i]) and var[i] >= 0):
            return np.full(1, -2, np.int64)
    changed = np.empty(n, np.int64)
    k = 0
    for i in range(n):
        r, c = cell_of(points[i, 0], points[i, 1], x0, y0, res)
        if r < 0 or r >= n_rows or c < 0 or c >= n_cols:
            continue
        if _fuse_one(height, variance, time, r, c, points[i, 2], var[i], t, gate, inflation, floor):
            k = _note_change(seen, changed, k, r * n_cols + c)
    return _changed_cells(seen, changed, k)


@njit(cache=True)
def _fuse_cells_kernel(height, variance, time, seen, flat, z, var, t, gate, inflation, floor):
    n_cols = height.shape[1]
    changed = np.empty(flat.size, np.int64)
    k = 0
    for i in range(flat.size):
        zi = z[i]
        vi = var[i]
        if not (math.isfinite(zi) and math.isfinite(vi)):
            continue  # the sender does not know this cell either
        vi = max(vi, floor)
        ti = t[i]
        r = flat[i] // n_cols
        c = flat[i] % n_cols
        h = height[r, c]
        s2 = variance[r, c]
        tc = time[r, c]
        if not (math.isfinite(h) and math.isfinite(s2)):
            nh, ns2, nt = zi, vi, ti
        elif zi == h and vi == s2 and (ti == tc or (math.isnan(ti) and math.isnan(tc))):
            continue
        else:
            d = abs(zi - h) / math.sqrt(s2 + vi)
            if d <= gate:
                # 1D covariance intersection: the smaller variance; a tie goes to the
                # newer estimate, then to our own.
                if vi < s2 or (vi == s2 and ti > tc):
                    nh, ns2, nt = zi, vi, ti
                else:
                    continue
            elif zi > h:
                nh, ns2, nt = zi, vi, ti
            elif inflation > 0.0 and (ti > tc or (math.isnan(tc) and not math.isnan(ti))):
                nh, ns2, nt = h, s2 + inflation, ti
                # Test again: if the inflation made the cells consistent, the inlier
                # rule decides; without this second look a repeated merge of the same
                # cell would change the map again.
                if abs(zi - h) / math.sqrt(ns2 + vi) <= gate and vi < ns2:
                    nh, ns2 = zi, vi
            else:
                continue
        if nh != h or ns2 != s2 or not (nt == tc):
            height[r, c] = nh
            variance[r, c] = ns2
            time[r, c] = nt
            k = _note_change(seen, changed, k, flat[i])
    return _changed_cells(seen, changed, k)


# ---------------------------------------------------------------------------------------
# Public functions on arrays
# ---------------------------------------------------------------------------------------
def _layers(height, variance, time, out):
    """Validated float64 C-contiguous (R, C) layers to work on (copies unless ``out``)."""
    h = np.asarray(height)
    if h.ndim != 2:
        raise ValueError(f"height: expected an array of shape (R, C), got shape {h.shape}")
    for name, a in (("variance", variance), ("time", time)):
        if np.shape(a) != h.shape:
            raise ValueError(f"{name}: expected shape {h.shape} like height, got {np.shape(a)}")
    if out is None:
        return (
            np.array(height, dtype=np.float64, order="C"),
            np.array(variance, dtype=np.float64, order="C"),
            np.array(time, dtype=np.float64, order="C"),
        )
    if len(out) != 3:
        raise ValueError("out: expected a tuple (height, variance, time) of arrays")
    for name, a in zip(("height", "variance", "time"), out, strict=True):
        if not (
            isinstance(a, np.ndarray)
            and a.dtype == np.float64
            and a.shape == h.shape
            and a.flags.c_contiguous
            and a.flags.writeable
        ):
            raise ValueError(
                f"out {name}: expected a writeable C-contiguous float64 array of shape {h.shape}"
            )
    oh, ov, ot = out
    if oh is not height:
        oh[...] = height
    if ov is not variance:
        ov[...] = variance
    if ot is not time:
        ot[...] = time
    return oh, ov, ot


def _per_item(values: ArrayLike, n: int, name: str) -> NDArray[np.float64]:
    a = np.asarray(values, dtype=np.float64)
    if a.ndim == 0:
        return np.full(n, float(a))
    if a.shape != (n,):
        raise ValueError(f"{name}: expected a scalar or shape ({n},), got shape {a.shape}")
    return np.ascontiguousarray(a)


def fuse_points(
    height: ArrayLike,
    variance: ArrayLike,
    time: ArrayLike,
    rows: ArrayLike,
    cols: ArrayLike,
    z: ArrayLike,
    var: ArrayLike,
    t: ArrayLike,
    *,
    params: HeightMapParams | None = None,
    out: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """Fuse height measurements into the map layers, one point at a time, in order.

    Parameters
    ----------
    height, variance, time : array_like of float, shape (R, C)
        The map layers: m (``nan`` unknown), m^2 (``inf`` unknown), s (``nan`` unknown).
    rows, cols : array_like of int, shape (N,)
        Cell of each measurement; cells outside ``(R, C)`` are ignored.
    z : array_like of float, shape (N,)
        Measured surface height, m (finite).
    var : array_like of float, shape (N,)
        Measurement variance, m^2 (finite, >= 0; raised to the variance floor).
    t : float or array_like of float, shape (N,)
        Measurement time(s), s.
    params : HeightMapParams, optional
        Fusion parameters (defaults if omitted).
    out : tuple of three ndarray, optional
        Writeable C-contiguous float64 (R, C) arrays to write the result into; they may
        be the input layers themselves, for an in-place update.

    Returns
    -------
    height, variance, time : ndarray of float64, shape (R, C)
        The updated layers (new arrays unless ``out`` is given).
    changed : ndarray of int64, shape (K,)
        Sorted unique flat indices ``row * C + col`` of the cells that changed.

    Notes
    -----
    The rule is in the module docstring. A later point sees the map as left by the
    earlier ones, so the result depends on the order of the points (deterministically).

    Examples
    --------
    >>> from swarmsearch.mapping.height_layers import empty_height_map
    >>> h, s2, t = empty_height_map((1, 2))
    >>> h, s2, t, changed = fuse_points(h, s2, t, [0, 0], [1, 1], [2.0, 2.2], [0.04, 0.04], 1.0)
    >>> round(float(h[0, 1]), 3), round(float(s2[0, 1]), 3), changed
    (2.1, 0.02, array([1]))
    """
    p = HeightMapParams() if params is None else params
    h, s2, tm = _layers(height, variance, time, out)
    r = np.asarray(rows)
    c = np.asarray(cols)
    if r.ndim != 1 or c.shape != r.shape:
        raise ValueError(
            f"rows, cols: expected two integer arrays of shape (N,), got {r.shape} and {c.shape}"
        )
    n = r.size
    if n and not (np.issubdtype(r.dtype, np.integer) and np.issubdtype(c.dtype, np.integer)):
        raise ValueError("rows, cols: expected integer cell indices")
    zz = _per_item(z, n, "z")
    vv = _per_item(var, n, "var")
    tt = _per_item(t, n, "t")
    if not np.all(np.isfinite(zz)):
        raise ValueError("z: expected finite heights")
    if not (np.all(np.isfinite(vv)) and np.all(vv >= 0)):
        raise ValueError("var: expected finite variances >= 0")
    if not np.all(np.isfinite(tt)):
        raise ValueError("t: expected finite times")
    changed = np.sort(
        _fuse_points_kernel(
            h,
            s2,
            tm,
            np.zeros(h.size, np.bool_),  # per-call scratch (the class keeps one)
            np.ascontiguousarray(r, dtype=np.int64),
            np.ascontiguousarray(c, dtype=np.int64),
            zz,
            vv,
            tt,
            *p.rule(),
        )
    )
    return h, s2, tm, changed


def fuse_cells(
    height: ArrayLike,
    variance: ArrayLike,
    time: ArrayLike,
    flat_idx: ArrayLike,
    cell_height: ArrayLike,
    cell_variance: ArrayLike,
    cell_time: ArrayLike,
    *,
    params: HeightMapParams | None = None,
    out: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """Merge map cells received from elsewhere into the map layers, in order.

    Each incoming cell counts as one measurement under the rule of the module
    docstring, except that an inlier is fused by covariance intersection (the smaller
    variance wins) rather than by the Kalman update, because a received cell may
    already contain our own information. The merge is idempotent.

    Parameters
    ----------
    height, variance, time : array_like of float, shape (R, C)
        The map layers (see :func:`fuse_points`).
    flat_idx : array_like of int, shape (K,)
        Flat index ``row * C + col`` of each incoming cell, each in ``[0, R*C)``.
    cell_height, cell_variance, cell_time : array_like of float, shape (K,)
        The incoming cells' layers; a cell with a non-finite height or variance is
        unknown to the sender and skipped.
    params : HeightMapParams, optional
    out : tuple of three ndarray, optional
        As in :func:`fuse_points`.

    Returns
    -------
    height, variance, time : ndarray of float64, shape (R, C)
    changed : ndarray of int64, shape (M,)
        Sorted unique flat indices of the cells that changed.

    Examples
    --------
    >>> from swarmsearch.mapping.height_layers import empty_height_map
    >>> h, s2, t = empty_height_map((1, 2))
    >>> h, s2, t, ch = fuse_cells(h, s2, t, [1], [5.0], [0.1], [3.0])
    >>> h, ch
    (array([[nan,  5.]]), array([1]))
    >>> fuse_cells(h, s2, t, [1], [5.0], [0.1], [3.0])[3]   # the same cell again: no change
    array([], dtype=int64)
    """
    p = HeightMapParams() if params is None else params
    h, s2, tm = _layers(height, variance, time, out)
    f = np.asarray(flat_idx)
    if f.ndim != 1:
        raise ValueError(f"flat_idx: expected an integer array of shape (K,), got shape {f.shape}")
    n = f.size
    if n and not np.issubdtype(f.dtype, np.integer):
        raise ValueError("flat_idx: expected integer flat cell indices")
    if n and (f.min() < 0 or f.max() >= h.size):
        raise ValueError(f"flat_idx: expected indices in [0, {h.size}), got {f.min()}..{f.max()}")
    zz = _per_item(cell_height, n, "cell_height")
    vv = _per_item(cell_variance, n, "cell_variance")
    tt = _per_item(cell_time, n, "cell_time")
    if np.any(vv < 0):
        raise ValueError("cell_variance: expected variances >= 0 (inf where unknown)")
    known = np.isfinite(zz) & np.isfinite(vv)
    if not np.all(np.isfinite(tt[known])):
        raise ValueError("cell_time: expected finite times for known cells")
    changed = np.sort(
        _fuse_cells_kernel(
            h,
            s2,
            tm,
            np.zeros(h.size, np.bool_),  # per-call scratch (the class keeps one)
            np.ascontiguousarray(f, dtype=np.int64),
            zz,
            vv,
            tt,
            *p.rule(),
        )
    )
    return h, s2, tm, changed
