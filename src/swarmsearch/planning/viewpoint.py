"""Where to stand to see an aimpoint: the nearest stand-off with a clear line of sight.

A nose-mounted scanner views the ground ``view_range_m`` ahead, and in a village the
ground next to a wall is hidden from every direction but a few. Standing off on the
straight line from the aircraft (:func:`swarmsearch.planning.aimpoint.viewing_pose`)
often puts a building between the sensor and the aimpoint, and the aircraft would
hover there, blind. :func:`choose_viewpoint` instead tries stand-off points all round
the aimpoint and keeps the nearest one whose line of sight over the *own-ship map*
is clear. Unknown map cells count as bare ground (nothing known blocks them), so the
choice uses only what the aircraft has seen.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from swarmsearch.geometry.grid import GridSpec


@dataclass(frozen=True)
class Viewpoint:
    """A stand-off for viewing an aimpoint.

    Attributes
    ----------
    xy : ndarray of shape (2,)
        Where to stand, world metres.
    yaw_rad : float
        Heading that faces the aimpoint, radians.
    clear : bool
        Whether the line of sight over the own map is clear (False: no candidate was
        clear and this is the nearest stand-off anyway).
    """

    xy: NDArray[np.float64]
    yaw_rad: float
    clear: bool


@njit(cache=True)
def _line_blocked(
    surface: NDArray[np.float64],
    ox: float,
    oy: float,
    res: float,
    x0: float,
    y0: float,
    z0: float,
    x1: float,
    y1: float,
    z1: float,
    skip_end_m: float,
) -> bool:
    # Exact 2D cell walk (Amanatides-Woo) along the segment's ground track: the segment
    # is blocked where, inside a cell's footprint, it runs below that cell's surface.
    # The last `skip_end_m` before the target are not checked (the target's own cell
    # and its neighbour may be the obstacle edge it is meant to see past).
    dx, dy = x1 - x0, y1 - y0
    length = math.hypot(dx, dy)
    if length <= skip_end_m:
        return False
    s_end = 1.0 - skip_end_m / length  # walk parameter s in [0, s_end]
    rows, cols = surface.shape
    c = int(math.floor((x0 - ox) / res))
    r = int(math.floor((y0 - oy) / res))
    step_c = 1 if dx > 0 else -1
    step_r = 1 if dy > 0 else -1
    inf = 1e300
    if dx != 0.0:
        next_x = ox + (c + (1 if dx > 0 else 0)) * res
        t_max_x = (next_x - x0) / dx
        t_delta_x = res / abs(dx)
    else:
        t_max_x = inf
        t_delta_x = inf
    if dy != 0.0:
        next_y = oy + (r + (1 if dy > 0 else 0)) * res
        t_max_y = (next_y - y0) / dy
        t_delta_y = res / abs(dy)
    else:
        t_max_y = inf
        t_delta_y = inf
    s_in = 0.0
    while s_in < s_end:
        s_out = min(t_max_x, t_max_y, s_end)
        if 0 <= r < rows and 0 <= c < cols:
            h = surface[r, c]
            if h == h:  # known (nan = unknown = bare ground: never above the line)
                z_low = min(z0 + s_in * (z1 - z0), z0 + s_out * (z1 - z0))
                if h > z_low:
                    return True
        if t_max_x < t_max_y:
            c += step_c
            s_in = t_max_x
            t_max_x += t_delta_x
        else:
            r += step_r
            s_in = t_max_y
            t_max_y += t_delta_y
    return False


def line_of_sight_clear(
    grid: GridSpec,
    surface: NDArray[np.float64],
    source_xyz: ArrayLike,
    target_xyz: ArrayLike,
    *,
    ground_m: float = 0.0,
    skip_end_m: float | None = None,
) -> bool:
    """Whether the segment from ``source_xyz`` to ``target_xyz`` clears the mapped surface.

    Parameters
    ----------
    grid : GridSpec
        Grid of ``surface``.
    surface : ndarray of shape (R, C), float64
        Own-ship surface height, metres; ``nan`` unknown (treated as ground).
    source_xyz, target_xyz : array_like of shape (3,)
        World points, metres.
    ground_m : float
        Ground reference, metres (unknown cells are bare ground and never block).
    skip_end_m : float, optional
        Length before the target not checked; default 1.5 cells.

    >>> g = GridSpec((0.0, 0.0), 1.0, (1, 20))
    >>> wall = np.zeros((1, 20)); wall[0, 10] = 10.0
    >>> line_of_sight_clear(g, wall, [0.5, 0.5, 20.0], [19.5, 0.5, 0.0])
    False
    >>> line_of_sight_clear(g, wall, [0.5, 0.5, 20.0], [8.5, 0.5, 0.0])
    True
    """
    s = np.asarray(source_xyz, dtype=float)
    t = np.asarray(target_xyz, dtype=float)
    skip = 1.5 * grid.resolution if skip_end_m is None else float(skip_end_m)
    return not _line_blocked(
        np.ascontiguousarray(surface, dtype=np.float64),
        grid.origin[0],
        grid.origin[1],
        grid.resolution,
        s[0],
        s[1],
        s[2],
        t[0],
        t[1],
        t[2],
        skip,
    )


def choose_viewpoint(
    aim_xy: ArrayLike,
    position_xy: ArrayLike,
    heading_rad: float,
    *,
    grid: GridSpec,
    surface: NDArray[np.float64],
    sensor_z_m: float,
    ground_m: float,
    view_range_m: float,
    n_bearings: int = 24,
) -> Viewpoint:
    """The nearest stand-off ``view_range_m`` from the aimpoint with a clear line of sight.

    Candidates are the stand-off on the line from the aircraft (tried first, so an
    unobstructed view costs no detour) and ``n_bearings`` evenly spaced round the
    aimpoint; among the clear ones the nearest to the aircraft wins. The target point
    is the aimpoint at its mapped height (ground where unknown).

    Parameters
    ----------
    aim_xy, position_xy : array_like of shape (2,)
        Aimpoint and aircraft, world metres.
    heading_rad : float
        Aircraft heading (used only when it is right over the aimpoint), radians.
    grid, surface :
        The own-ship height map (``surface`` (R, C) metres, ``nan`` unknown).
    sensor_z_m : float
        Height of the sensor when viewing (the mapping altitude), metres.
    ground_m : float
        Ground reference height, metres.
    view_range_m : float
        Horizontal stand-off distance, metres.
    n_bearings : int
        Number of bearings tried round the aimpoint.

    Examples
    --------
    >>> g = GridSpec((0.0, 0.0), 2.0, (50, 50))
    >>> s = np.zeros((50, 50)); s[20:30, 36:40] = 15.0   # a tall block east of the aimpoint
    >>> vp = choose_viewpoint([60.0, 50.0], [100.0, 50.0], 0.0, grid=g, surface=s,
    ...                       sensor_z_m=22.0, ground_m=0.0, view_range_m=30.0)
    >>> bool(vp.clear), bool(vp.xy[0] < 100.0), round(float(np.hypot(*(vp.xy - [60, 50]))), 6)
    (True, True, 30.0)
    >>> bool(abs(vp.xy[1] - 50.0) > 1.0)   # not straight east: the block is in the way
    True
    """
    if n_bearings < 1:
        raise ValueError(f"n_bearings: expected at least 1, got {n_bearings}")
    aim = np.asarray(aim_xy, dtype=float)
    p = np.asarray(position_xy, dtype=float)
    d = p - aim
    dist = math.hypot(d[0], d[1])
    direct = math.atan2(d[1], d[0]) if dist > 1e-6 else heading_rad + math.pi
    bearings = [direct] + [direct + 2 * math.pi * k / n_bearings for k in range(1, n_bearings)]
    r, c = grid.world_to_cell(aim)
    target_z = ground_m
    if grid.contains_cell(r, c):
        h = surface[int(r), int(c)]
        if np.isfinite(h):
            target_z = float(h)
    best: tuple[float, NDArray[np.float64]] | None = None
    fallback = aim + view_range_m * np.array([math.cos(direct), math.sin(direct)])
    for b in bearings:
        xy = aim + view_range_m * np.array([math.cos(b), math.sin(b)])
        if not line_of_sight_clear(
            grid,
            surface,
            (xy[0], xy[1], sensor_z_m),
            (aim[0], aim[1], target_z),
            ground_m=ground_m,
        ):
            continue
        travel = math.hypot(xy[0] - p[0], xy[1] - p[1])
        if best is None or travel < best[0] - 1e-9:
            best = (travel, xy)
    chosen, clear = (fallback, False) if best is None else (best[1], True)
    yaw = math.atan2(aim[1] - chosen[1], aim[0] - chosen[0])
    return Viewpoint(chosen, yaw, clear)
