"""Porous tree crowns for the laser: where a beam returns from a crown, if it does.

A tree crown is not a solid surface: a laser beam entering it meets leaves and twigs
at random depths, and part of its footprint goes on to whatever lies behind (the Sick
LD-MRS reports several echoes per beam for this reason, REFERENCE.md). The standard
model of that is Beer-Lambert attenuation of the beam in a turbid medium: the
probability that a beam travels ``s`` metres through foliage without an interception
is ``exp(-k s)``, with the extinction coefficient ``k = G * LAD`` (the projection
function ``G``, 0.5 for randomly oriented leaves, times the leaf area density in
m^2 / m^3; docs/vegetation.md gives the figures and sources).

:func:`cast_canopy` applies it beam by beam. It takes the ranges to the solid surface
(:func:`swarmsearch.sensors.raycast.cast_rays` on the surface without porous crowns)
and walks each beam's cells over the crowns' rectangle (Amanatides-Woo 2D DDA, as the
solid caster does) up to that range, adding up the optical depth ``k s`` of the beam's
path inside each cell's crown slab (between the solid surface and the crown top, the
cell's column). A beam with a draw ``u`` in [0, 1) is intercepted where its optical
depth reaches ``-log(1 - u)``, an exponential free path: exactly ``1 - exp(-k s)`` of
beams return from a crown ``s`` metres deep. The draws are handed in, one per beam, so
a scan is a pure function of the world, the pose and its random stream.

The solid caster is not touched (its speed and its ranges stay as they were); only a
world with porous crowns pays for this walk.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from swarmsearch.geometry.grid import GridSpec, clamped_cell_index, dda_axis

__all__ = ["CanopyBounds", "canopy_bounds", "cast_canopy"]


@dataclass(frozen=True, eq=False)
class CanopyBounds:
    """Where the porous crowns are: the box a beam must cross to meet one.

    Attributes
    ----------
    rows, cols : tuple of int
        Half-open row and column ranges of the cells with a crown (``(0, 0)``: none).
    z_lo, z_hi : float
        Lowest crown bottom and highest crown top, metres.
    """

    rows: tuple[int, int]
    cols: tuple[int, int]
    z_lo: float
    z_hi: float

    @property
    def empty(self) -> bool:
        return self.rows[0] >= self.rows[1]


def canopy_bounds(
    solid_dsm: ArrayLike, crown_top: ArrayLike, extinction: ArrayLike
) -> CanopyBounds:
    """The box of cells and heights that hold a porous crown.

    Parameters
    ----------
    solid_dsm, crown_top, extinction : array_like of shape (R, C)
        The crown slab's bottom and top, metres, and its extinction, per metre
        (:class:`swarmsearch.world.Canopy`).

    >>> b = canopy_bounds(np.zeros((3, 4)), [[0, 0, 0, 0], [0, 5, 6, 0], [0, 0, 0, 0]],
    ...                   [[0, 0, 0, 0], [0, 0.3, 0.3, 0], [0, 0, 0, 0]])
    >>> b.rows, b.cols, b.z_lo, b.z_hi
    ((1, 2), (1, 3), 0.0, 6.0)
    """
    bot = np.asarray(solid_dsm, dtype=float)
    top = np.asarray(crown_top, dtype=float)
    k = np.asarray(extinction, dtype=float)
    crown = (k > 0) & (top > bot)
    if not crown.any():
        return CanopyBounds((0, 0), (0, 0), 0.0, 0.0)
    rows = np.flatnonzero(crown.any(axis=1))
    cols = np.flatnonzero(crown.any(axis=0))
    return CanopyBounds(
        rows=(int(rows[0]), int(rows[-1]) + 1),
        cols=(int(cols[0]), int(cols[-1]) + 1),
        z_lo=float(bot[crown].min()),
        z_hi=float(top[crown].max()),
    )


@njit(cache=True, inline="always")
def _slab(o, d, lo, hi, ta, tb):  # pragma: no cover - jitted
    # One axis of the slab clip of the ray's interval [ta, tb] to lo <= x < hi: the
    # clipped interval and False when the ray runs parallel to the slab outside it.
    if d != 0.0:
        p = (lo - o) / d
        q = (hi - o) / d
        return max(ta, min(p, q)), min(tb, max(p, q)), True
    return ta, tb, lo <= o < hi


@njit(cache=True, fastmath=False, error_model="numpy")
def _canopy_kernel(
    bot, top, kk, r_lo, r_hi, c_lo, c_hi, z_lo, z_hi, x0, y0, res, origins, dirs,
    t_solid, t_max, u, first, crowned,
):  # fmt: skip  # pragma: no cover - jitted
    """Each ray's first echo: its crown interception or its solid range (module doc)."""
    bx0 = x0 + c_lo * res
    bx1 = x0 + c_hi * res
    by0 = y0 + r_lo * res
    by1 = y0 + r_hi * res
    o_step = 0 if origins.shape[0] == 1 else 1
    for i in range(dirs.shape[0]):
        k0 = i * o_step
        ox = origins[k0, 0]
        oy = origins[k0, 1]
        oz = origins[k0, 2]
        dx = dirs[i, 0]
        dy = dirs[i, 1]
        dz = dirs[i, 2]
        ts = t_solid[i]
        first[i] = ts
        crowned[i] = False
        t_end = ts if ts == ts else t_max
        # The stretch of the ray within the crowns' height band ...
        if dz < 0.0:
            ta = 0.0 if oz <= z_hi else (oz - z_hi) / -dz
            tb = (oz - z_lo) / -dz
        elif dz > 0.0:
            ta = 0.0 if oz >= z_lo else (z_lo - oz) / dz
            tb = (z_hi - oz) / dz
        else:
            if oz < z_lo or oz > z_hi:
                continue
            ta = 0.0
            tb = np.inf
        tb = min(tb, t_end)
        # ... and over their rectangle (slab clip).
        ta, tb, inside_x = _slab(ox, dx, bx0, bx1, ta, tb)
        if not inside_x:
            continue
        ta, tb, inside_y = _slab(oy, dy, by0, by1, ta, tb)
        if not inside_y:
            continue
        if not ta < tb:
            continue
        free_path = -math.log1p(-u[i])  # optical depth at which this beam is stopped
        c = clamped_cell_index(ox + ta * dx, x0, res, c_lo, c_hi)
        r = clamped_cell_index(oy + ta * dy, y0, res, r_lo, r_hi)
        sx, tmx, tdx = dda_axis(ox, dx, x0, c, res)
        sy, tmy, tdy = dda_axis(oy, dy, y0, r, res)
        tau = 0.0
        t_in = ta
        while True:
            t_out = min(tmx, tmy, tb)
            k = kk[r, c]
            if k > 0.0:
                zb = bot[r, c]
                zt = top[r, c]
                if dz != 0.0:
                    p = (zb - oz) / dz
                    q = (zt - oz) / dz
                    lo = max(t_in, min(p, q))
                    hi = min(t_out, max(p, q))
                elif zb <= oz <= zt:
                    lo = t_in
                    hi = t_out
                else:
                    lo = 0.0
                    hi = -1.0
                if hi > lo:
                    d_tau = k * (hi - lo)
                    if tau + d_tau >= free_path:
                        first[i] = lo + (free_path - tau) / k
                        crowned[i] = True
                        break
                    tau += d_tau
            if t_out >= tb:
                break
            if tmx < tmy:
                c += sx
                tmx += tdx
            else:
                r += sy
                tmy += tdy
            if c < c_lo or c >= c_hi or r < r_lo or r >= r_hi:
                break
            t_in = t_out


def cast_canopy(
    solid_dsm: ArrayLike,
    crown_top: ArrayLike,
    extinction: ArrayLike,
    grid: GridSpec,
    origins: ArrayLike,
    directions: ArrayLike,
    solid_ranges: ArrayLike,
    uniforms: ArrayLike,
    max_range: float,
    *,
    bounds: CanopyBounds | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """First echoes of beams through porous crowns (see the module docstring).

    Parameters
    ----------
    solid_dsm, crown_top, extinction : array_like of shape (R, C), float64
        The crown slab over each cell: from the solid surface to the crown top,
        metres, with its extinction coefficient, per metre (0: no crown).
    grid : GridSpec
        The rasters' grid.
    origins : array_like of shape (N, 3) or (3,)
        World ENU ray origins, metres.
    directions : array_like of shape (N, 3)
        World unit directions (as checked by ``cast_rays``).
    solid_ranges : array_like of shape (N,)
        Range of each ray to the solid surface, metres (nan: none within range).
    uniforms : array_like of shape (N,)
        One draw in [0, 1) per ray: its free path through foliage.
    max_range : float
        The sensor's range, metres: a crown echo beyond it is not reported.
    bounds : CanopyBounds or None, keyword-only
        ``canopy_bounds(...)`` of these rasters, computed once for a static world.

    Returns
    -------
    first : ndarray of shape (N,), float64
        Range of each ray's first echo, metres: the crown interception, or the solid
        range where the ray went through (nan: nothing).
    crowned : ndarray of shape (N,), bool
        Which rays returned from a crown (their solid range is the last echo).

    Examples
    --------
    A 10 m deep crown slab (k = 0.3 / m) and a ray straight down through it onto the
    ground: the draw 0.5 stops it after ``ln 2 / 0.3 = 2.31`` m of foliage.

    >>> g = GridSpec((0.0, 0.0), 1.0, (3, 3))
    >>> top = np.full(g.shape, 10.0); k = np.full(g.shape, 0.3)
    >>> f, c = cast_canopy(np.zeros(g.shape), top, k, g, [1.5, 1.5, 20.0],
    ...                    [[0.0, 0.0, -1.0]], [20.0], [0.5], 60.0)
    >>> round(float(f[0]), 3), bool(c[0])
    (12.31, True)
    """
    bot = np.ascontiguousarray(solid_dsm, dtype=np.float64)
    top = np.ascontiguousarray(crown_top, dtype=np.float64)
    kk = np.ascontiguousarray(extinction, dtype=np.float64)
    for name, a in (("solid_dsm", bot), ("crown_top", top), ("extinction", kk)):
        if a.shape != tuple(grid.shape):
            raise ValueError(f"{name} shape {a.shape} does not match grid shape {grid.shape}")
    o = np.ascontiguousarray(origins, dtype=np.float64)
    if o.ndim == 1:
        o = o.reshape(1, -1)
    d = np.ascontiguousarray(directions, dtype=np.float64)
    n = d.shape[0]
    if d.ndim != 2 or d.shape[1] != 3:
        raise ValueError(f"directions must have shape (N, 3), got {d.shape}")
    if o.ndim != 2 or o.shape[1] != 3 or o.shape[0] not in (1, n):
        raise ValueError(f"origins must have shape (3,) or ({n}, 3), got {np.shape(origins)}")
    ts = np.ascontiguousarray(solid_ranges, dtype=np.float64)
    u = np.ascontiguousarray(uniforms, dtype=np.float64)
    if ts.shape != (n,) or u.shape != (n,):
        raise ValueError(f"solid_ranges and uniforms must have shape ({n},)")
    if n and not (np.all(u >= 0.0) and np.all(u < 1.0)):
        raise ValueError("uniforms must lie in [0, 1)")
    if not (math.isfinite(max_range) and max_range > 0):
        raise ValueError(f"max_range must be a positive finite number of metres, got {max_range}")
    b = canopy_bounds(bot, top, kk) if bounds is None else bounds
    first = ts.copy()
    crowned = np.zeros(n, dtype=np.bool_)
    if n == 0 or b.empty:
        return first, crowned
    _canopy_kernel(
        bot, top, kk, b.rows[0], b.rows[1], b.cols[0], b.cols[1], b.z_lo, b.z_hi,
        grid.origin[0], grid.origin[1], grid.resolution, o, d, ts, float(max_range), u,
        first, crowned,
    )  # fmt: skip
    return first, crowned
