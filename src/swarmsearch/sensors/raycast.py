"""Ray casting against a 2.5D height raster (a digital surface model).

The truth the simulator holds is a DSM: one surface height per grid cell, so every
cell is a vertical column from far below up to its height, and outside the raster
the world is flat at a given height. A laser beam is a straight ray; its range is the
distance to the first point where it is at or below the surface of the column it is
over. :func:`cast_rays` finds that point exactly (no stepping along the ray) with an
Amanatides-Woo 2D DDA ("A fast voxel traversal algorithm for ray tracing",
Eurographics 1987) over the cells the ray's x-y shadow crosses: inside each cell the
ray's height is monotone, so comparing the cell's height with the ray's height where
it enters and leaves the cell decides the hit and gives its exact parameter (the
entry point for a wall, the crossing of the roof height for a roof or the ground).

Three shortcuts keep the traversal short; none changes a result:

1. A ray cannot hit anything while it is above the tallest surface, so it starts
   where it first descends to that height and stops where it climbs above it
   (REFERENCE.md; from 22.86 m over a town whose tallest roof is 13.5 m this skips
   about 45% of a beam's cells).
2. A two-level DDA: the raster is cut into square tiles (16 x 16 cells by default)
   whose maximum heights form a coarse raster; the coarse DDA steps over the tiles
   the ray passes above and visits cells only inside the others. A tile whose
   minimum equals its maximum is flat, and the hit in it is found in closed form:
   over open ground a beam crosses a handful of tiles and no cells at all.
3. Outside the raster the surface is flat, so that part is intersected analytically.

The bounds come from :func:`surface_bounds`, one pass over the DSM: compute it once
for a static scene and pass it to every :func:`cast_rays` call.

This module takes the truth as plain arrays (dsm + GridSpec + outside height), never
a world object, so sensors stay independent of :mod:`swarmsearch.world`. The numba
kernels receive the GridSpec's origin and resolution as scalars and repeat its index
convention (cell ``c`` spans ``[x0 + c res, x0 + (c + 1) res)``), because a jitted
loop cannot call the Python method per cell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange
from numpy.typing import ArrayLike, NDArray

from swarmsearch.geometry.grid import GridSpec, clamped_cell_index

__all__ = ["SurfaceBounds", "cast_rays", "surface_bounds"]

# How far from unit length a direction may be before we refuse it: ranges are
# parameters along the direction, so they are metres only for unit vectors.
_UNIT_TOL = 1e-6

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
    """

    shape: tuple[int, int]
    top: float
    tile_cells: int
    tile_max: NDArray[np.float64]
    tile_min: NDArray[np.float64]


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


def surface_bounds(dsm: ArrayLike, *, tile_cells: int = DEFAULT_TILE_CELLS) -> SurfaceBounds:
    """Precompute the height bounds :func:`cast_rays` uses to skip empty space.

    Parameters
    ----------
    dsm : array_like of shape (R, C), float
        Surface heights, metres; must be finite.
    tile_cells : int, keyword-only
        Side of a coarse tile, cells (>= 1; 1 switches the coarse level off).

    Returns
    -------
    SurfaceBounds

    Examples
    --------
    >>> b = surface_bounds(np.array([[0.0, 4.0, 1.0], [13.0, 2.0, 0.0]]), tile_cells=2)
    >>> b.top, b.tile_max.tolist()
    (13.0, [[13.0, 1.0]])
    """
    a = _as_dsm(dsm)
    if isinstance(tile_cells, bool) or not isinstance(tile_cells, int | np.integer):
        raise ValueError(f"tile_cells must be a positive int, got {tile_cells!r}")
    if tile_cells < 1:
        raise ValueError(f"tile_cells must be a positive int, got {tile_cells}")
    hi, lo, finite = _tile_extrema(a, int(tile_cells))
    if not finite:
        raise ValueError("dsm must hold finite heights (found nan or inf)")
    hi.setflags(write=False)
    lo.setflags(write=False)
    return SurfaceBounds(
        shape=(int(a.shape[0]), int(a.shape[1])),
        top=float(hi.max()),
        tile_cells=int(tile_cells),
        tile_max=hi,
        tile_min=lo,
    )


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _flat_hit(oz: float, dz: float, ta: float, tb: float, height: float) -> float:
    """First t in [ta, tb] where the ray is at or below a flat surface; nan if none."""
    if oz + ta * dz <= height:
        return ta
    if dz < 0.0:
        th = (oz - height) / -dz
        if th <= tb:
            return th
    return np.nan


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _dda(
    hts: NDArray[np.float64],
    x0: float,
    y0: float,
    cell: float,
    ox: float,
    oy: float,
    oz: float,
    dx: float,
    dy: float,
    dz: float,
    ta: float,
    tb: float,
    r_lo: int,
    r_hi: int,
    c_lo: int,
    c_hi: int,
) -> float:
    """First t in [ta, tb] where the ray meets a column of ``hts``; nan if none.

    Traverses only the block of cells rows [r_lo, r_hi) x cols [c_lo, c_hi) of the
    raster ``hts`` whose cells have side ``cell`` from origin (x0, y0); the caller
    guarantees the ray is over that block for t in [ta, tb].
    """
    # Clamped because the entry point lies on the block's edge up to rounding.
    c = clamped_cell_index(ox + ta * dx, x0, cell, c_lo, c_hi)
    r = clamped_cell_index(oy + ta * dy, y0, cell, r_lo, r_hi)
    # Parameters of the next x and y cell boundaries, and their spacing.
    if dx > 0.0:
        sx = 1
        tmx = (x0 + (c + 1) * cell - ox) / dx
        tdx = cell / dx
    elif dx < 0.0:
        sx = -1
        tmx = (x0 + c * cell - ox) / dx
        tdx = -cell / dx
    else:
        sx = 0
        tmx = np.inf
        tdx = np.inf
    if dy > 0.0:
        sy = 1
        tmy = (y0 + (r + 1) * cell - oy) / dy
        tdy = cell / dy
    elif dy < 0.0:
        sy = -1
        tmy = (y0 + r * cell - oy) / dy
        tdy = -cell / dy
    else:
        sy = 0
        tmy = np.inf
        tdy = np.inf

    t_enter = ta
    z_enter = oz + ta * dz
    while True:
        t_exit = tmx if tmx < tmy else tmy
        last = t_exit >= tb
        if last:
            t_exit = tb
        h = hts[r, c]
        if z_enter <= h:  # the ray meets the column's wall where it enters
            return t_enter
        z_exit = oz + t_exit * dz
        if z_exit <= h:  # it descends through the top inside the cell (so dz < 0)
            return max(t_enter, (oz - h) / -dz)
        if last:
            return np.nan
        step_x = tmx < tmy
        c = c + sx if step_x else c
        r = r if step_x else r + sy
        tmx = tmx + tdx if step_x else tmx
        tmy = tmy if step_x else tmy + tdy
        if c < c_lo or c >= c_hi or r < r_lo or r >= r_hi:
            return np.nan
        t_enter = t_exit
        z_enter = z_exit


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _dda_tiled(
    dsm: NDArray[np.float64],
    tiles: NDArray[np.float64],
    tiles_lo: NDArray[np.float64],
    b: int,
    x0: float,
    y0: float,
    res: float,
    ox: float,
    oy: float,
    oz: float,
    dx: float,
    dy: float,
    dz: float,
    ta: float,
    tb: float,
) -> float:
    """Two-level DDA: over the tiles, and into the cells of the tiles the ray dips into."""
    n_rows, n_cols = dsm.shape
    n_trows, n_tcols = tiles.shape
    side = res * b
    c = clamped_cell_index(ox + ta * dx, x0, side, 0, n_tcols)
    r = clamped_cell_index(oy + ta * dy, y0, side, 0, n_trows)
    if dx > 0.0:
        sx = 1
        tmx = (x0 + (c + 1) * side - ox) / dx
        tdx = side / dx
    elif dx < 0.0:
        sx = -1
        tmx = (x0 + c * side - ox) / dx
        tdx = -side / dx
    else:
        sx = 0
        tmx = np.inf
        tdx = np.inf
    if dy > 0.0:
        sy = 1
        tmy = (y0 + (r + 1) * side - oy) / dy
        tdy = side / dy
    elif dy < 0.0:
        sy = -1
        tmy = (y0 + r * side - oy) / dy
        tdy = -side / dy
    else:
        sy = 0
        tmy = np.inf
        tdy = np.inf

    t_enter = ta
    z_enter = oz + ta * dz
    while True:
        t_exit = tmx if tmx < tmy else tmy
        last = t_exit >= tb
        if last:
            t_exit = tb
        h = tiles[r, c]
        z_exit = oz + t_exit * dz
        if z_enter <= h or z_exit <= h:  # the ray dips below the tile's top: look inside
            if tiles_lo[r, c] == h:  # a flat tile: the first hit in closed form
                if z_enter <= h:
                    return t_enter
                return max(t_enter, (oz - h) / -dz)
            t = _dda(
                dsm, x0, y0, res, ox, oy, oz, dx, dy, dz, t_enter, t_exit,
                r * b, min(r * b + b, n_rows), c * b, min(c * b + b, n_cols),
            )  # fmt: skip
            if t == t:  # not nan
                return t
        if last:
            return np.nan
        step_x = tmx < tmy
        c = c + sx if step_x else c
        r = r if step_x else r + sy
        tmx = tmx + tdx if step_x else tmx
        tmy = tmy if step_x else tmy + tdy
        if c < 0 or c >= n_tcols or r < 0 or r >= n_trows:
            return np.nan
        t_enter = t_exit
        z_enter = z_exit


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _cast_one(
    dsm: NDArray[np.float64],
    tiles: NDArray[np.float64],
    tiles_lo: NDArray[np.float64],
    b: int,
    x0: float,
    y0: float,
    res: float,
    ox: float,
    oy: float,
    oz: float,
    dx: float,
    dy: float,
    dz: float,
    t_max: float,
    outside_h: float,
    top: float,
    h_here: float,
) -> float:
    """Range along one unit ray to the surface; nan when nothing is hit by ``t_max``.

    ``h_here`` is the surface height under the origin (:func:`_height_under`), which
    the caller computes once for rays that share an origin.
    """
    n_rows, n_cols = dsm.shape
    x1 = x0 + n_cols * res
    y1 = y0 + n_rows * res

    # An origin at or under the surface of its own column sees nothing: range 0.
    if oz <= h_here:
        return 0.0

    # Only the stretch of the ray at or below the tallest surface can hit anything.
    t0 = 0.0
    t1 = t_max
    if oz > top:
        if dz >= 0.0:
            return np.nan
        t0 = (oz - top) / -dz
    elif dz > 0.0:
        t1 = min(t1, (top - oz) / dz)
    if t0 > t1:
        return np.nan

    if x0 < ox < x1 and y0 < oy < y1:
        # The origin strictly inside the raster (the simulator's case): the ray is over
        # it from t = 0 (<= t0) to its exit, the positive one of each axis' two slab
        # parameters, the same quotient the general clip below takes as its max.
        t_out = np.inf
        if dx > 0.0:
            t_out = (x1 - ox) / dx
        elif dx < 0.0:
            t_out = (x0 - ox) / dx
        if dy > 0.0:
            t_out = min(t_out, (y1 - oy) / dy)
        elif dy < 0.0:
            t_out = min(t_out, (y0 - oy) / dy)
        ta = t0
    else:
        # Slab clip of the ray's x-y shadow against the raster's rectangle: the ray
        # is over the raster for t in [t_in, t_out] (empty when t_in >= t_out).
        t_in = -np.inf
        t_out = np.inf
        if dx != 0.0:
            ta = (x0 - ox) / dx
            tb = (x1 - ox) / dx
            t_in = max(t_in, min(ta, tb))
            t_out = min(t_out, max(ta, tb))
        elif not (x0 <= ox < x1):
            t_in = np.inf
        if dy != 0.0:
            ta = (y0 - oy) / dy
            tb = (y1 - oy) / dy
            t_in = max(t_in, min(ta, tb))
            t_out = min(t_out, max(ta, tb))
        elif not (y0 <= oy < y1):
            t_in = np.inf

        if t_in >= t_out:  # never over the raster: flat outside ground only
            return _flat_hit(oz, dz, t0, t1, outside_h)

        if t_in > t0:  # before the raster: outside ground
            t = _flat_hit(oz, dz, t0, min(t_in, t1), outside_h)
            if t == t:
                return t
        ta = max(t_in, t0)

    tb = min(t_out, t1)
    if ta <= tb:  # over the raster
        if b > 1:
            t = _dda_tiled(dsm, tiles, tiles_lo, b, x0, y0, res, ox, oy, oz, dx, dy, dz, ta, tb)
        else:
            t = _dda(dsm, x0, y0, res, ox, oy, oz, dx, dy, dz, ta, tb, 0, n_rows, 0, n_cols)
        if t == t:
            return t

    if t_out < t1:  # after the raster: outside ground
        return _flat_hit(oz, dz, max(t_out, t0), t1, outside_h)
    return np.nan


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _height_under(dsm, x0, y0, res, outside_h, ox, oy):  # pragma: no cover - jitted
    """Surface height of the column holding (ox, oy); ``outside_h`` off the raster."""
    n_rows, n_cols = dsm.shape
    if x0 <= ox < x0 + n_cols * res and y0 <= oy < y0 + n_rows * res:
        c = clamped_cell_index(ox, x0, res, 0, n_cols)
        r = clamped_cell_index(oy, y0, res, 0, n_rows)
        return dsm[r, c]
    return outside_h


@njit(cache=True, fastmath=False, error_model="numpy", inline="always")
def _bad_ray(origins, dirs):  # pragma: no cover - jitted
    """0 when all rays are valid; else 1 + (index of a non-unit direction) or -1 - (index
    of a non-finite origin). Done in the kernel: numpy's checks cost more per scan than
    casting it."""
    for k in range(origins.shape[0]):
        if not (
            math.isfinite(origins[k, 0])
            and math.isfinite(origins[k, 1])
            and math.isfinite(origins[k, 2])
        ):
            return -1 - k
    for i in range(dirs.shape[0]):
        n2 = dirs[i, 0] * dirs[i, 0] + dirs[i, 1] * dirs[i, 1] + dirs[i, 2] * dirs[i, 2]
        if not abs(n2 - 1.0) <= 2 * _UNIT_TOL:  # also catches nan
            return 1 + i
    return 0


@njit(cache=True, fastmath=False, error_model="numpy")
def _cast_serial(
    dsm, tiles, tiles_lo, b, x0, y0, res, origins, dirs, t_max, outside_h, top, out
):  # pragma: no cover
    bad = _bad_ray(origins, dirs)
    if bad != 0:
        return bad
    # The height under the origin, kept while consecutive rays share it (a scan).
    px = np.nan
    py = np.nan
    h_here = outside_h
    o_step = 0 if origins.shape[0] == 1 else 1  # one shared origin, or one per ray
    for i in range(dirs.shape[0]):
        k = i * o_step
        ox = origins[k, 0]
        oy = origins[k, 1]
        if ox != px or oy != py:
            h_here = _height_under(dsm, x0, y0, res, outside_h, ox, oy)
            px = ox
            py = oy
        out[i] = _cast_one(
            dsm, tiles, tiles_lo, b, x0, y0, res,
            ox, oy, origins[k, 2],
            dirs[i, 0], dirs[i, 1], dirs[i, 2],
            t_max, outside_h, top, h_here,
        )  # fmt: skip
    return 0


@njit(cache=True, fastmath=False, error_model="numpy", parallel=True)
def _cast_parallel(
    dsm, tiles, tiles_lo, b, x0, y0, res, origins, dirs, t_max, outside_h, top, out
):  # pragma: no cover
    bad = _bad_ray(origins, dirs)
    if bad != 0:
        return bad
    o_step = 0 if origins.shape[0] == 1 else 1
    for i in prange(dirs.shape[0]):
        k = i * o_step
        ox = origins[k, 0]
        oy = origins[k, 1]
        out[i] = _cast_one(
            dsm, tiles, tiles_lo, b, x0, y0, res,
            ox, oy, origins[k, 2],
            dirs[i, 0], dirs[i, 1], dirs[i, 2],
            t_max, outside_h, top, _height_under(dsm, x0, y0, res, outside_h, ox, oy),
        )  # fmt: skip
    return 0


def _as_dsm(dsm: ArrayLike) -> NDArray[np.float64]:
    a = np.ascontiguousarray(dsm, dtype=np.float64)
    if a.ndim != 2 or a.size == 0:
        raise ValueError(f"dsm must be a non-empty 2D array (R, C), got shape {a.shape}")
    return a


def cast_rays(
    dsm: ArrayLike,
    grid: GridSpec,
    origins: ArrayLike,
    directions: ArrayLike,
    max_range: float,
    *,
    outside_height: float = 0.0,
    bounds: SurfaceBounds | None = None,
    parallel: bool = False,
) -> NDArray[np.float64]:
    """Range along each ray to the first point at or below a height raster.

    Each cell of ``dsm`` is a solid column over its x-y footprint (``grid``) up to
    its height; outside the raster the surface is flat at ``outside_height``. A ray
    hits a cell where its height inside the cell's footprint reaches the cell's
    height: a ray meeting a wall returns the range where it enters the cell's column,
    a ray descending onto a roof or the ground returns the range where it crosses
    that height. A ray running exactly along a cell boundary, or through a corner,
    is taken to be over one of the cells that meet there.

    Parameters
    ----------
    dsm : array_like of shape (R, C), float64
        Surface heights (world z), metres, ``array[row, col]`` on ``grid``; finite.
    grid : GridSpec
        The raster's grid; ``grid.shape`` must equal ``dsm.shape``.
    origins : array_like of shape (N, 3) or (3,), float64
        World ENU ray origins, metres; one row per ray, or one shared origin.
    directions : array_like of shape (N, 3), float64
        World ENU unit direction vectors.
    max_range : float
        Longest range reported, metres (> 0); rays hitting nothing by then get nan.
    outside_height : float, keyword-only
        Surface height beyond the raster, metres.
    bounds : SurfaceBounds or None, keyword-only
        ``surface_bounds(dsm)``, computed once by the caller for a static DSM. ``None``
        computes it here: one pass over ``dsm`` per call, which on the 0.5 m McKenna
        raster takes longer (0.4 ms) than casting a 1,360-ray scan (0.2 ms).
    parallel : bool, keyword-only
        Spread the rays over threads (numba ``prange``). Off by default: the
        simulator runs several processes, each on its own core.

    Returns
    -------
    ranges : ndarray of shape (N,), float64
        Distance from the origin to the first hit, metres, in ``[0, max_range]``;
        0 for an origin at or under the surface, nan where nothing was hit.

    Examples
    --------
    Flat ground at 0 with a 10 m tall block east of x = 15; two rays from 12 m up,
    one 30 degrees below the horizon towards the block, one straight down:

    >>> grid = GridSpec((0.0, 0.0), 1.0, (20, 20))
    >>> dsm = np.zeros(grid.shape)
    >>> dsm[:, 15:] = 10.0
    >>> d = np.array([[np.cos(np.pi / 6), 0.0, -0.5], [0.0, 0.0, -1.0]])
    >>> cast_rays(dsm, grid, [2.0, 5.5, 12.0], d, 60.0).round(3)  # wall at x = 15
    array([15.011, 12.   ])
    >>> cast_rays(dsm, grid, [2.0, 5.5, 12.0], -d, 60.0)  # up: nothing
    array([nan, nan])
    """
    a = _as_dsm(dsm)
    if tuple(a.shape) != tuple(grid.shape):
        raise ValueError(f"dsm shape {a.shape} does not match grid shape {grid.shape}")
    o = np.ascontiguousarray(origins, dtype=np.float64)
    if o.ndim == 1:
        o = o.reshape(1, -1)
    d = np.ascontiguousarray(directions, dtype=np.float64)
    if d.ndim != 2 or d.shape[1] != 3:
        raise ValueError(f"directions must have shape (N, 3), got {d.shape}")
    n = d.shape[0]
    if o.ndim != 2 or o.shape[1] != 3 or o.shape[0] not in (1, n):
        raise ValueError(f"origins must have shape (3,) or ({n}, 3), got {np.shape(origins)}")
    if not (math.isfinite(max_range) and max_range > 0):
        raise ValueError(f"max_range must be a positive finite number of metres, got {max_range}")
    if not math.isfinite(outside_height):
        raise ValueError(f"outside_height must be finite, got {outside_height}")
    if bounds is not None and tuple(bounds.shape) != tuple(a.shape):
        raise ValueError(f"bounds were computed for a {bounds.shape} dsm, got {a.shape}")
    out = np.empty(n, dtype=np.float64)
    if n == 0:
        return out
    if bounds is None:
        bounds = surface_bounds(a)
    kernel = _cast_parallel if parallel else _cast_serial
    bad = kernel(
        a,
        bounds.tile_max,
        bounds.tile_min,
        bounds.tile_cells,
        grid.origin[0],
        grid.origin[1],
        grid.resolution,
        o,
        d,
        float(max_range),
        float(outside_height),
        max(bounds.top, float(outside_height)),
        out,
    )
    if bad < 0:
        raise ValueError("origins must be finite")
    if bad > 0:
        raise ValueError("directions must be unit vectors (|d| = 1 within 1e-6)")
    return out
