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

Four shortcuts keep the traversal short; none changes a result:

1. A ray cannot hit anything while it is above the tallest surface, so it starts
   where it first descends to that height and stops where it climbs above it
   (REFERENCE.md; from 22.86 m over a town whose tallest roof is 13.5 m this skips
   about 45% of a beam's cells).
2. A two-level DDA: the raster is cut into square tiles (16 x 16 cells by default)
   whose maximum heights form a coarse raster; the coarse DDA steps over the tiles
   the ray passes above and visits cells only inside the others. A tile whose
   minimum equals its maximum is flat, and the hit in it is found in closed form:
   over open ground a beam crosses a handful of tiles and no cells at all. (With
   ``tile_cells=1`` every tile is one cell and flat: the plain DDA.)
3. Outside the raster the surface is flat, so that part is intersected analytically.
4. The ground shortcut (issue 13): :func:`surface_bounds` also maps, for each cell at
   the DSM's lowest height ``g`` (the ground), the Chebyshev distance to the nearest
   cell of another height. A descending ray from inside the raster whose crossing
   of height ``g``, ``ts = (oz - g) / -dz``, lands in a cell whose clearance exceeds
   the stretch it descends over (``(ts - t0) / res + 3`` cells, ``t0`` where it
   drops below the tallest roof) passes only over ground cells before ``ts``, so the
   traversal would find exactly that crossing: ``ts`` is returned, the same quotient
   the traversal computes there, bit for bit. Guards keep it exact under rounding:
   the crossing must lie 1e-6 m (10^7 times the traversal's rounding) from every cell
   edge, from ``t0`` and from the maximum range, and the ray must descend (dz <
   -1e-3). On the McKenna DSM it answers about 45% of the LD-MRS beams.

Speed (issue 13, ``benchmarks/bench_raycast.py --against-open3d``): the kernel is one
function body, :func:`_cast_range`, with the clip, the tile and the cell traversal
written out in it. numba reference-counts an array each time it is handed to another
jitted function, inlined or not (atomic operations per ray that cost as much as the
traversal over open ground); without those calls the same arithmetic runs about 15%
faster, and the ground shortcut pays off (without that, the check cost what it
saved). The origin's column height is looked up once per run of rays that share it
(a scan), an origin inside the raster skips two of the slab clip's four divisions
(the positive quotient is the one the general clip takes), and the ray checks (unit
directions, finite origins) run in the kernel instead of as numpy passes, which cost
more per 1,360-ray scan than tracing it. Every range is the same bit for bit as
before (``tests/sensors/test_raycast.py`` keeps the former three-function kernel as
its oracle, and ``tests/regression`` the missions). On the 2-core machine this made
the kernel about 2x faster (CPU time, A/B in one process) and 1.7x Open3D's Embree
caster on an exact box mesh of the same town (benchmarks/README.md). Tried and
dropped, no faster: branch-free DDA steps, multiplications for the power-of-two
divisions.

This module takes the truth as plain arrays (dsm + GridSpec + outside height), never
a world object, so sensors stay independent of :mod:`swarmsearch.world`. The numba
kernels receive the GridSpec's origin and resolution as scalars and repeat its index
convention (cell ``c`` spans ``[x0 + c res, x0 + (c + 1) res)``), because a jitted
loop cannot call the Python method per cell. The bounds themselves (the top, the
tiles, the clearance map) are computed in :mod:`swarmsearch.sensors.dsm_bounds`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange
from numpy.typing import ArrayLike, NDArray

from swarmsearch.geometry.grid import GridSpec, clamped_cell_index
from swarmsearch.sensors.dsm_bounds import SurfaceBounds, as_dsm, surface_bounds

__all__ = ["cast_rays"]


# How far from unit length a direction may be before we refuse it: ranges are
# parameters along the direction, so they are metres only for unit vectors.
_UNIT_TOL = 1e-6

# The ground shortcut's guards: rays descending at least this steeply (|dz|, a unit
# vector's z) ...
_STEEP = 1e-3
# ... whose ground crossing lies this far (metres, along each axis) from every cell
# edge, the raster's edge, the start of the search and the maximum range. Rounding in
# the traversal moves its boundaries by ~1e-13 m; this margin is 10^7 times that.
_MARGIN_M = 1e-6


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


@njit(cache=True, fastmath=False, error_model="numpy")
def _cast_range(
    dsm, tiles, tiles_lo, b, x0, y0, res, origins, dirs, t_max, outside_h, top, out, start, stop,
    clear, ground,
):  # fmt: skip  # pragma: no cover - jitted
    """Rays ``start <= i < stop`` into ``out[i]``: the whole cast in one function.

    Written out in one body, without calls that take arrays (see the module
    docstring). The arithmetic is, operation for operation, that of the three-function
    form it replaced (ray clip, tile traversal, cell traversal), so every range is the
    same bit for bit; ``tests/sensors/test_raycast.py`` holds that form as its oracle.
    ``clear`` and ``ground`` are :attr:`SurfaceBounds.clearance` and ``.ground`` (an
    empty ``clear``: no ground shortcut).
    """
    n_rows, n_cols = dsm.shape
    n_trows, n_tcols = tiles.shape
    x1 = x0 + n_cols * res
    y1 = y0 + n_rows * res
    side = res * b
    inv_res = 1.0 / res  # for the shortcut's checks only, never for a range
    m_cells = _MARGIN_M * inv_res
    shortcut = clear.shape[0] == n_rows and clear.shape[1] == n_cols
    o_step = 0 if origins.shape[0] == 1 else 1  # one shared origin, or one per ray
    # The height under the origin, kept while consecutive rays share it (a scan).
    px = np.nan
    py = np.nan
    h_here = outside_h
    for i in range(start, stop):
        k = i * o_step
        ox = origins[k, 0]
        oy = origins[k, 1]
        oz = origins[k, 2]
        dx = dirs[i, 0]
        dy = dirs[i, 1]
        dz = dirs[i, 2]
        if ox != px or oy != py:
            h_here = outside_h
            if x0 <= ox < x1 and y0 <= oy < y1:
                c = clamped_cell_index(ox, x0, res, 0, n_cols)
                r = clamped_cell_index(oy, y0, res, 0, n_rows)
                h_here = dsm[r, c]
            px = ox
            py = oy
        out[i] = np.nan
        # An origin at or under the surface of its own column sees nothing: range 0.
        if oz <= h_here:
            out[i] = 0.0
            continue

        # Only the stretch of the ray at or below the tallest surface can hit anything.
        t0 = 0.0
        t1 = t_max
        if oz > top:
            if dz >= 0.0:
                continue
            t0 = (oz - top) / -dz
        elif dz > 0.0:
            t1 = min(t1, (top - oz) / dz)
        if t0 > t1:
            continue

        if x0 < ox < x1 and y0 < oy < y1:
            if shortcut and dz < -_STEEP:
                # The ground shortcut (module docstring): the ray's crossing of the
                # ground level, when the ground around it is clear far enough and the
                # crossing keeps its margins from every boundary the traversal uses.
                ts = (oz - ground) / -dz  # the traversal's own quotient for that height
                if t0 + _MARGIN_M < ts < t1 - _MARGIN_M:
                    fx = (ox + ts * dx - x0) * inv_res
                    fy = (oy + ts * dy - y0) * inv_res
                    if 0.0 < fx < n_cols and 0.0 < fy < n_rows:
                        cx = int(fx)
                        cy = int(fy)
                        ex = fx - cx
                        ey = fy - cy
                        if m_cells < ex < 1.0 - m_cells and m_cells < ey < 1.0 - m_cells:
                            if clear[cy, cx] > (ts - t0) * inv_res + 3.0:
                                out[i] = ts
                                continue
            # The origin strictly inside the raster (the simulator's case): the ray is
            # over it from t = 0 (<= t0) to its exit, the positive one of each axis'
            # two slab parameters, the same quotient the general clip takes as its max.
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
                out[i] = _flat_hit(oz, dz, t0, t1, outside_h)
                continue
            if t_in > t0:  # before the raster: outside ground
                t = _flat_hit(oz, dz, t0, min(t_in, t1), outside_h)
                if t == t:
                    out[i] = t
                    continue
            ta = max(t_in, t0)

        tb = min(t_out, t1)
        if ta <= tb:  # over the raster: the tile traversal, t = its first hit
            t = np.nan
            c = clamped_cell_index(ox + ta * dx, x0, side, 0, n_tcols)
            r = clamped_cell_index(oy + ta * dy, y0, side, 0, n_trows)
            # Parameters of the next x and y tile boundaries, and their spacing.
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
                if z_enter <= h or z_exit <= h:  # the ray dips below the tile's top
                    if tiles_lo[r, c] == h:  # a flat tile: the first hit in closed form
                        if z_enter <= h:
                            t = t_enter
                        else:
                            t = max(t_enter, (oz - h) / -dz)
                        break
                    # Look inside: the cells of this tile, for t in [t_enter, t_exit].
                    r_lo = r * b
                    r_hi = min(r * b + b, n_rows)
                    c_lo = c * b
                    c_hi = min(c * b + b, n_cols)
                    # Clamped because the entry point lies on the tile's edge up to
                    # rounding.
                    cc = clamped_cell_index(ox + t_enter * dx, x0, res, c_lo, c_hi)
                    cr = clamped_cell_index(oy + t_enter * dy, y0, res, r_lo, r_hi)
                    if dx > 0.0:
                        cmx = (x0 + (cc + 1) * res - ox) / dx
                        cdx = res / dx
                    elif dx < 0.0:
                        cmx = (x0 + cc * res - ox) / dx
                        cdx = -res / dx
                    else:
                        cmx = np.inf
                        cdx = np.inf
                    if dy > 0.0:
                        cmy = (y0 + (cr + 1) * res - oy) / dy
                        cdy = res / dy
                    elif dy < 0.0:
                        cmy = (y0 + cr * res - oy) / dy
                        cdy = -res / dy
                    else:
                        cmy = np.inf
                        cdy = np.inf
                    ct_enter = t_enter
                    cz_enter = oz + t_enter * dz
                    while True:
                        ct_exit = cmx if cmx < cmy else cmy
                        c_last = ct_exit >= t_exit
                        if c_last:
                            ct_exit = t_exit
                        hc = dsm[cr, cc]
                        if cz_enter <= hc:  # the ray meets the column's wall where it enters
                            t = ct_enter
                            break
                        cz_exit = oz + ct_exit * dz
                        if cz_exit <= hc:  # it descends through the top inside the cell
                            t = max(ct_enter, (oz - hc) / -dz)
                            break
                        if c_last:
                            break
                        step_x = cmx < cmy
                        cc = cc + sx if step_x else cc
                        cr = cr if step_x else cr + sy
                        cmx = cmx + cdx if step_x else cmx
                        cmy = cmy if step_x else cmy + cdy
                        if cc < c_lo or cc >= c_hi or cr < r_lo or cr >= r_hi:
                            break
                        ct_enter = ct_exit
                        cz_enter = cz_exit
                    if t == t:  # not nan
                        break
                if last:
                    break
                step_x = tmx < tmy
                c = c + sx if step_x else c
                r = r if step_x else r + sy
                tmx = tmx + tdx if step_x else tmx
                tmy = tmy if step_x else tmy + tdy
                if c < 0 or c >= n_tcols or r < 0 or r >= n_trows:
                    break
                t_enter = t_exit
                z_enter = z_exit
            if t == t:
                out[i] = t
                continue

        if t_out < t1:  # after the raster: outside ground
            out[i] = _flat_hit(oz, dz, max(t_out, t0), t1, outside_h)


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
    dsm, tiles, tiles_lo, b, x0, y0, res, origins, dirs, t_max, outside_h, top, out, clear, ground
):  # pragma: no cover
    bad = _bad_ray(origins, dirs)
    if bad == 0:
        _cast_range(
            dsm, tiles, tiles_lo, b, x0, y0, res, origins, dirs, t_max, outside_h, top, out,
            0, dirs.shape[0], clear, ground,
        )  # fmt: skip
    return bad


_CHUNK = 256  # rays per task of the parallel kernel


@njit(cache=True, fastmath=False, error_model="numpy", parallel=True)
def _cast_parallel(
    dsm, tiles, tiles_lo, b, x0, y0, res, origins, dirs, t_max, outside_h, top, out, clear, ground
):  # pragma: no cover
    bad = _bad_ray(origins, dirs)
    if bad != 0:
        return bad
    n = dirs.shape[0]
    for j in prange((n + _CHUNK - 1) // _CHUNK):
        _cast_range(
            dsm, tiles, tiles_lo, b, x0, y0, res, origins, dirs, t_max, outside_h, top, out,
            j * _CHUNK, min(n, (j + 1) * _CHUNK), clear, ground,
        )  # fmt: skip
    return 0


_NO_CLEARANCE = np.zeros((0, 0), dtype=np.uint8)  # no shortcut: its shape never matches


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
    a = as_dsm(dsm)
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
        bounds = surface_bounds(a, clearance=False)  # the map would cost more than it saves
    clear = _NO_CLEARANCE if bounds.clearance is None else bounds.clearance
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
        clear,
        bounds.ground,
    )
    if bad < 0:
        raise ValueError("origins must be finite")
    if bad > 0:
        raise ValueError("directions must be unit vectors (|d| = 1 within 1e-6)")
    return out
