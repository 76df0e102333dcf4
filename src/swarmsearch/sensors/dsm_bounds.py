"""Height bounds of a DSM that let rays skip empty space: tiles and ground clearance.

:func:`surface_bounds` is computed once per static DSM and handed to every
:func:`~swarmsearch.sensors.raycast.cast_rays` call: the DSM's top (a ray above it
cannot hit anything), the per-tile maximum and minimum heights of the two-level DDA
(a tile whose minimum equals its maximum is flat: the hit in it is found in closed
form), and the ground clearance map of the ground shortcut. How the kernel uses each,
and why none changes a range: the docstring of :mod:`swarmsearch.sensors.raycast`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

__all__ = ["DEFAULT_TILE_CELLS", "SurfaceBounds", "as_dsm", "surface_bounds"]


# Tile side of the coarse level, cells. Measured on the 0.5 m McKenna DSM with the
# LD-MRS fan from 22.86 m (benchmarks/bench_raycast.py): 8, 12 and 16 are within 5%
# of each other (16 best), 4 and 32 about 15% slower. Flat ground favours large
# tiles (more of them are flat); sloped terrain, where few tiles are flat, smaller.
DEFAULT_TILE_CELLS = 16


@dataclass(frozen=True, eq=False)
class SurfaceBounds:
    """Height bounds of a DSM that let rays skip empty space.

    Build it with :func:`surface_bounds`; it belongs to one DSM (same shape, same
    contents). A stale one (the DSM changed since) makes rays miss new, taller cells.

    Attributes
    ----------
    shape : tuple of int
        (R, C) of the DSM it was computed from.
    top : float
        The DSM's maximum height, metres.
    tile_cells : int
        Side of a coarse tile, cells (1: no coarse level).
    tile_max, tile_min : ndarray of shape (ceil(R / tile_cells), ceil(C / tile_cells))
        Maximum and minimum height in each tile, metres, float64, read-only (edge
        tiles may be partial). Where they are equal the tile is flat and a ray's hit
        in it is found in closed form, without visiting its cells.
    ground : float
        The DSM's lowest height, metres: the level of :attr:`clearance`.
    clearance : ndarray of shape (R, C), uint8, read-only, or None
        For each cell at height :attr:`ground`, the Chebyshev distance in cells to the
        nearest cell of any other height (0 for those cells; capped at 255). A ray
        whose crossing of the ground level lands in a cell with enough clearance for
        the stretch it descends over has that crossing as its range, in closed form
        (see the module docstring). None: no such shortcut.
    """

    shape: tuple[int, int]
    top: float
    tile_cells: int
    tile_max: NDArray[np.float64]
    tile_min: NDArray[np.float64]
    ground: float = math.nan
    clearance: NDArray[np.uint8] | None = None


@njit(cache=True, fastmath=False, error_model="numpy")
def _tile_extrema(dsm, b):  # pragma: no cover - jitted
    """Per-tile max and min of ``dsm`` over b x b tiles, and whether all are finite."""
    n_rows, n_cols = dsm.shape
    shape = ((n_rows + b - 1) // b, (n_cols + b - 1) // b)
    hi = np.full(shape, -np.inf)
    lo = np.full(shape, np.inf)
    finite = True
    for r in range(n_rows):
        rt = r // b
        for ct in range(shape[1]):
            m = hi[rt, ct]
            n = lo[rt, ct]
            for c in range(ct * b, min(ct * b + b, n_cols)):
                v = dsm[r, c]
                finite &= math.isfinite(v)
                m = max(m, v)
                n = min(n, v)
            hi[rt, ct] = m
            lo[rt, ct] = n
    return hi, lo, finite


@njit(cache=True, fastmath=False, error_model="numpy")
def _clearance(dsm, g):  # pragma: no cover - jitted
    """Chebyshev distance (cells, capped at 255) from each cell to one not at height g.

    The two-pass chamfer transform with unit weights on all 8 neighbours, which is
    exact for the chessboard metric. Beyond the raster counts as far.
    """
    n_rows, n_cols = dsm.shape
    d = np.empty((n_rows, n_cols), dtype=np.int32)
    big = 255
    for r in range(n_rows):
        for c in range(n_cols):
            if dsm[r, c] != g:
                d[r, c] = 0
                continue
            v = big
            if r > 0:
                v = min(v, d[r - 1, c] + 1)
                if c > 0:
                    v = min(v, d[r - 1, c - 1] + 1)
                if c + 1 < n_cols:
                    v = min(v, d[r - 1, c + 1] + 1)
            if c > 0:
                v = min(v, d[r, c - 1] + 1)
            d[r, c] = v
    for r in range(n_rows - 1, -1, -1):
        for c in range(n_cols - 1, -1, -1):
            v = d[r, c]
            if v == 0:
                continue
            if r + 1 < n_rows:
                v = min(v, d[r + 1, c] + 1)
                if c > 0:
                    v = min(v, d[r + 1, c - 1] + 1)
                if c + 1 < n_cols:
                    v = min(v, d[r + 1, c + 1] + 1)
            if c + 1 < n_cols:
                v = min(v, d[r, c + 1] + 1)
            d[r, c] = v
    return d.astype(np.uint8)


def surface_bounds(
    dsm: ArrayLike, *, tile_cells: int = DEFAULT_TILE_CELLS, clearance: bool = True
) -> SurfaceBounds:
    """Precompute the height bounds :func:`cast_rays` uses to skip empty space.

    Parameters
    ----------
    dsm : array_like of shape (R, C), float
        Surface heights, metres; must be finite.
    tile_cells : int, keyword-only
        Side of a coarse tile, cells (>= 1; 1 switches the coarse level off).
    clearance : bool, keyword-only
        Also compute the ground clearance map (:attr:`SurfaceBounds.clearance`; about
        1 ms on the McKenna DSM), which gives most rays over open ground their range
        in closed form. The ranges are the same with or without it, bit for bit.

    Returns
    -------
    SurfaceBounds

    Examples
    --------
    >>> b = surface_bounds(np.array([[0.0, 4.0, 1.0], [13.0, 2.0, 0.0]]), tile_cells=2)
    >>> b.top, b.tile_max.tolist()
    (13.0, [[13.0, 1.0]])
    """
    a = as_dsm(dsm)
    if isinstance(tile_cells, bool) or not isinstance(tile_cells, int | np.integer):
        raise ValueError(f"tile_cells must be a positive int, got {tile_cells!r}")
    if tile_cells < 1:
        raise ValueError(f"tile_cells must be a positive int, got {tile_cells}")
    hi, lo, finite = _tile_extrema(a, int(tile_cells))
    if not finite:
        raise ValueError("dsm must hold finite heights (found nan or inf)")
    hi.setflags(write=False)
    lo.setflags(write=False)
    ground = float(lo.min())
    clear = None
    if clearance:
        clear = _clearance(a, ground)
        clear.setflags(write=False)
    return SurfaceBounds(
        shape=(int(a.shape[0]), int(a.shape[1])),
        top=float(hi.max()),
        tile_cells=int(tile_cells),
        tile_max=hi,
        tile_min=lo,
        ground=ground,
        clearance=clear,
    )


def as_dsm(dsm: ArrayLike) -> NDArray[np.float64]:
    a = np.ascontiguousarray(dsm, dtype=np.float64)
    if a.ndim != 2 or a.size == 0:
        raise ValueError(f"dsm must be a non-empty 2D array (R, C), got shape {a.shape}")
    return a
