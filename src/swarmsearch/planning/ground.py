"""The bare ground under a 2.5D height map, estimated from the map alone.

Hide-location detection (:mod:`swarmsearch.planning.buildings`) thresholds the height
above the ground, not above a fixed level, so that raised and sloped ground works. The
ground comes from the aircraft's own map (:func:`estimate_ground`): a grey opening of
the known heights removes every blob too narrow to hold the window (buildings, trees),
and a harmonic interpolation of the remaining ground samples fills the cells under
them and the cells not yet seen. Arrays are those of
:class:`swarmsearch.mapping.height_map.HeightMap`: ``height`` (R, C), ``nan`` where
unknown, on a :class:`GridSpec`.

Nothing here reads the world or the simulator (import contract in pyproject.toml).
Behaviour on slopes, with numbers: ``docs/building-detection.md``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage, sparse
from scipy.sparse import linalg as sparse_linalg

from swarmsearch.geometry.grid import GridSpec

__all__ = ["DEFAULT_GROUND_TOLERANCE_M", "DEFAULT_GROUND_WINDOW_M", "estimate_ground"]

DEFAULT_GROUND_WINDOW_M = 45.0
"""Side of the square window of the ground estimate's grey opening, metres. A blob that
cannot hold a square this size is taken off the ground: every building whose narrower
side is under about 40 m (the map's top-surface rule widens a footprint by up to a
cell, 3 m, on each side). The assumed McKenna village's widest building is 15 m across.
Larger windows admit larger buildings but shave more off hilltops (see
:func:`estimate_ground`)."""

DEFAULT_GROUND_TOLERANCE_M = 0.5
"""A known cell at most this far above the opened surface is a ground sample, metres:
well above the laser's 10 cm noise and the opening's low bias (a few sigma), well below
the 10 ft (3.048 m, Table 1) threshold height; kerbs count as ground, bushes do not."""


def _check_map(height: ArrayLike, grid: GridSpec, name: str = "height") -> NDArray[np.float64]:
    h = np.asarray(height, dtype=float)
    if h.ndim != 2 or h.shape != grid.shape:
        raise ValueError(
            f"{name}: expected an array of the grid's shape {grid.shape}, got {h.shape}"
        )
    return h


def _odd_window(window_m: float, resolution: float) -> int:
    """Window side in cells: ``window_m`` rounded to cells, made odd (+1), at least 3."""
    k = max(3, round(window_m / resolution))
    return k if k % 2 else k + 1


def _laplace_fill(values: NDArray[np.float64], known: NDArray[np.bool_]) -> NDArray[np.float64]:
    """Harmonic interpolation of ``values`` into the cells where ``known`` is False.

    Solves the 5-point Laplace equation on the unknown cells with the known cells as
    Dirichlet data and zero-flux edges at the array border. It reproduces any plane
    exactly and never overshoots its data (maximum principle). Unknown regions that
    touch no known cell are ``nan``.
    """
    out = np.where(known, values, np.nan)
    todo = ~known
    if not todo.any() or not known.any():
        return out
    # Only regions that touch the data have a unique solution.
    labels, n = ndimage.label(todo)
    touches = np.zeros(n + 1, dtype=bool)
    touches[np.unique(labels[ndimage.binary_dilation(known) & todo])] = True
    touches[0] = False
    todo = touches[labels]
    idx = np.full(values.shape, -1, dtype=np.int64)
    idx[todo] = np.arange(int(todo.sum()))
    rows, cols = np.nonzero(todo)
    n_unknown = rows.size
    diag = np.zeros(n_unknown)
    rhs = np.zeros(n_unknown)
    mat_r: list[NDArray[np.int64]] = []
    mat_c: list[NDArray[np.int64]] = []
    R, C = values.shape
    for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        nr, nc = rows + dr, cols + dc
        inside = (nr >= 0) & (nr < R) & (nc >= 0) & (nc < C)
        diag += inside
        src = np.nonzero(inside)[0]
        nr, nc = nr[inside], nc[inside]
        data_cell = known[nr, nc]
        rhs[src[data_cell]] += values[nr[data_cell], nc[data_cell]]
        free = idx[nr, nc] >= 0
        mat_r.append(src[free])
        mat_c.append(idx[nr[free], nc[free]])
    i = np.concatenate([np.arange(n_unknown), *mat_r])
    j = np.concatenate([np.arange(n_unknown), *mat_c])
    v = np.concatenate([diag, -np.ones(sum(a.size for a in mat_r))])
    a = sparse.csc_matrix((v, (i, j)), shape=(n_unknown, n_unknown))
    out[rows, cols] = sparse_linalg.spsolve(a, rhs)
    return out


def estimate_ground(
    height: ArrayLike,
    observed: ArrayLike,
    grid: GridSpec,
    *,
    window_m: float = DEFAULT_GROUND_WINDOW_M,
    tolerance_m: float = DEFAULT_GROUND_TOLERANCE_M,
    min_known_fraction: float = 0.25,
) -> NDArray[np.float64]:
    """The bare-ground height under every map cell, estimated from the map alone.

    Two steps:

    1. A grey opening (windowed minimum, then windowed maximum) of the known heights
       with a flat square window of side ``window_m``: it removes every raised blob too
       narrow to hold the window (buildings, trees) and leaves a plane exactly as it is
       (every point of a plane is the lowest point of some window containing it), so a
       slope costs nothing. Windows may hang over the map's edge. Unknown cells take no
       part; a window counts only if at least ``min_known_fraction`` of its cells on
       the map are known, so a few roof cells seen alone are not taken for ground.
    2. The known cells within ``tolerance_m`` of the opened surface are the ground
       samples; every other cell (objects, and unknown cells) gets the harmonic
       interpolation of the samples around it (5-point Laplace equation), which is
       smooth, reproduces a plane exactly under a building, and never overshoots.

    The opening alone would lift the ground under a building on a slope (a window must
    reach past the building to find ground, uphill on one side); step 2 removes that
    bias, unless the lift exceeds the roof height less ``tolerance_m`` (a low roof on
    ground rising steeply in every direction across it). Other limits: a hilltop or
    ridge narrower than the window is shaved (by about ``curvature * window_m**2 / 8``)
    and could read as an object; a building wider than the window is taken for ground
    (raise ``window_m``); the opening's minimum biases noisy ground low by a couple of
    standard deviations (centimetres with a laser).

    Parameters
    ----------
    height : array_like of shape (R, C), float
        Top-surface height of each map cell, metres, ``nan`` where unknown.
    observed : array_like of shape (R, C), bool
        Cells whose height is trusted (e.g. ``HeightMap.observed``); a cell counts as
        known where it is True and its height is finite.
    grid : GridSpec
        The map's grid (its resolution turns ``window_m`` into cells).
    window_m : float
        Opening window side, metres (> 0); rounded to an odd number of cells, at
        least 3. Default :data:`DEFAULT_GROUND_WINDOW_M`.
    tolerance_m : float
        Ground-sample tolerance above the opened surface, metres (>= 0). Default
        :data:`DEFAULT_GROUND_TOLERANCE_M`.
    min_known_fraction : float
        Share of a window's cells (those on the map) that must be known, in (0, 1].

    Returns
    -------
    ndarray of shape (R, C), float64
        Ground height, metres; ``nan`` only in regions connected to no known ground
        (everywhere, if nothing is known).

    Examples
    --------
    A 4 m tall, 3 x 3 cell building on ground that rises 0.1 m per metre to the east:

    >>> g = GridSpec((0.0, 0.0), 3.0, (12, 12))
    >>> x, _ = g.cell_centers()
    >>> h = 0.1 * x
    >>> h[4:7, 4:7] += 4.0
    >>> ground = estimate_ground(h, np.ones(h.shape, bool), g)
    >>> bool(np.allclose(ground, 0.1 * x))
    True
    """
    h = _check_map(height, grid)
    obs = np.asarray(observed, dtype=bool)
    if obs.shape != h.shape:
        raise ValueError(f"observed: expected shape {h.shape}, got {obs.shape}")
    if not (window_m > 0 and math.isfinite(window_m)):
        raise ValueError(f"window_m: expected a positive number of metres, got {window_m}")
    if not (tolerance_m >= 0 and math.isfinite(tolerance_m)):
        raise ValueError(
            f"tolerance_m: expected a non-negative number of metres, got {tolerance_m}"
        )
    if not 0 < min_known_fraction <= 1:
        raise ValueError(
            f"min_known_fraction: expected a number in (0, 1], got {min_known_fraction}"
        )
    known = obs & np.isfinite(h)
    if not known.any():
        return np.full(h.shape, np.nan)
    k = _odd_window(window_m, grid.resolution)
    r = k // 2
    # Windows may hang over the map's edge (padding): a cell at the edge of a slope is
    # then still the lowest point of some window, so the opening keeps it. Beyond the
    # map is neither known nor counted against a window; unknown cells inside it are.
    low = ndimage.minimum_filter(
        np.pad(np.where(known, h, np.inf), r, constant_values=np.inf), size=k, mode="nearest"
    )
    n_known = np.rint(k * k * ndimage.uniform_filter(np.pad(known, r).astype(float), size=k))
    n_map = np.rint(k * k * ndimage.uniform_filter(np.pad(np.ones(h.shape), r), size=k))
    valid = (n_known >= np.maximum(1.0, min_known_fraction * n_map)) & np.isfinite(low)
    opened = ndimage.maximum_filter(np.where(valid, low, -np.inf), size=k, mode="nearest")
    opened = opened[r:-r, r:-r]
    finite = np.isfinite(opened)
    samples = known & finite & (h - np.where(finite, opened, 0.0) <= tolerance_m)
    if not samples.any():
        # No window holds enough known cells (a few cells seen on a large map): the
        # lowest known cells are the best guess at the ground.
        samples = known & (h == h[known].min())
    return _laplace_fill(h, samples)
