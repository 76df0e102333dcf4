"""Where to stand to see an aimpoint: the nearest stand-off with a clear line of sight.

A nose-mounted scanner views the ground ``view_range_m`` ahead, and in a village the
ground next to a wall is hidden from every direction but a few. Standing off on the
straight line from the aircraft (:func:`swarmsearch.planning.aimpoint.viewing_pose`)
often puts a building between the sensor and the aimpoint, and the aircraft would
hover there, blind. :func:`choose_viewpoint` instead tries stand-off points all round
the aimpoint and keeps the nearest one whose line of sight over the *own-ship map*
is clear. Unknown map cells count as bare ground (nothing known blocks them), so the
choice uses only what the aircraft has seen.

The stand-off distance depends on the target's height. The fan, pitched down, meets a
surface at height ``z`` at ``view_range_m * (sensor_z - z) / (sensor_z - ground)``
ahead (similar triangles): a 13.5 m roof is seen from about 16 m, not from the 45 m
that suits the ground. An aimpoint on a cell never hit has no height of its own;
:func:`target_height` takes the lower median of the known cells round the hole it lies
in, so a hole in a roof (the fan passes over roofs it views from a ground stand-off)
is viewed as roof, and a shadow at a wall's foot, with as much ground as roof round
it, as ground.
Without this, a hole in a tall roof was approached from the ground stand-off, from
where no beam can reach it, until the planner gave up (3 x (45 + 120) s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from swarmsearch.geometry.grid import GridSpec, cell_of, dda_axis

SKIP_END_CELLS = 1.5
"""Cells before a line of sight's target that are not checked: the target's own cell
and its neighbour may be the obstacle edge it is meant to see past."""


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
    r, c = cell_of(x0, y0, ox, oy, res)
    # The walk parameter s is the fraction of the segment (dx, dy): an axis it does not
    # move along never ends a cell (its boundary at s = inf).
    step_c, t_max_x, t_delta_x = dda_axis(x0, dx, ox, c, res)
    step_r, t_max_y, t_delta_y = dda_axis(y0, dy, oy, r, res)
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
        Length before the target not checked; default :data:`SKIP_END_CELLS` cells.

    >>> g = GridSpec((0.0, 0.0), 1.0, (1, 20))
    >>> wall = np.zeros((1, 20)); wall[0, 10] = 10.0
    >>> line_of_sight_clear(g, wall, [0.5, 0.5, 20.0], [19.5, 0.5, 0.0])
    False
    >>> line_of_sight_clear(g, wall, [0.5, 0.5, 20.0], [8.5, 0.5, 0.0])
    True
    """
    s = np.asarray(source_xyz, dtype=float)
    t = np.asarray(target_xyz, dtype=float)
    skip = SKIP_END_CELLS * grid.resolution if skip_end_m is None else float(skip_end_m)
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


@njit(cache=True)
def _visible_counts(
    surface: NDArray[np.float64],
    ox: float,
    oy: float,
    res: float,
    sources_xy: NDArray[np.float64],
    source_z: float,
    targets_xy: NDArray[np.float64],
    target_z: float,
    skip_end_m: float,
) -> NDArray[np.int64]:
    # For each source (K, 2), how many targets (M, 2) it sees over the surface.
    out = np.zeros(sources_xy.shape[0], np.int64)
    for k in range(sources_xy.shape[0]):
        for m in range(targets_xy.shape[0]):
            if not _line_blocked(
                surface,
                ox,
                oy,
                res,
                sources_xy[k, 0],
                sources_xy[k, 1],
                source_z,
                targets_xy[m, 0],
                targets_xy[m, 1],
                target_z,
                skip_end_m,
            ):
                out[k] += 1
    return out


def target_height(
    surface: NDArray[np.float64], row: int, col: int, ground_m: float, *, window: int = 7
) -> float:
    """The height to aim at on map cell ``(row, col)``, metres.

    The cell's own mapped height if it has one. A cell never hit lies in a patch of
    unknown cells (8-connected); if that patch is a hole, closed within ``window``
    cells of the target on every side, the target takes the lower median of the known
    cells round the hole (ties go to the lower: a shadow strip between a wall and the
    street, with as much roof as ground round it, is taken for ground; a hole in a
    roof, for roof). An open patch, or a cell off the map, is ground (``ground_m``).

    >>> s = np.zeros((9, 9)); s[2:7, 2:7] = 13.5; s[3:6, 3:6] = np.nan
    >>> target_height(s, 4, 4, 0.0)           # a hole in a roof
    13.5
    >>> s[:, :4] = np.nan                      # the hole opens onto the unknown
    >>> target_height(s, 4, 4, 0.0)
    0.0
    """
    rows, cols = surface.shape
    if not (0 <= row < rows and 0 <= col < cols):
        return float(ground_m)
    h = surface[row, col]
    if np.isfinite(h):
        return float(h)
    r0, r1 = max(row - window, 0), min(row + window + 1, rows)
    c0, c1 = max(col - window, 0), min(col + window + 1, cols)
    block = surface[r0:r1, c0:c1]
    unknown = ~np.isfinite(block)
    labels, _ = ndimage.label(unknown, structure=np.ones((3, 3), dtype=bool))
    patch = labels == labels[row - r0, col - c0]
    # A patch that reaches the window's edge (or the map's) is not a hole.
    if patch[0].any() or patch[-1].any() or patch[:, 0].any() or patch[:, -1].any():
        return float(ground_m)
    rim = ndimage.binary_dilation(patch, structure=np.ones((3, 3), dtype=bool)) & ~unknown
    known = np.sort(block[rim])
    if known.size == 0:
        return float(ground_m)
    return float(known[(known.size - 1) // 2])


def standoff_distance(
    view_range_m: float, sensor_z_m: float, target_z_m: float, ground_m: float
) -> float:
    """How far from a target at ``target_z_m`` the fan meets it, horizontal metres.

    ``view_range_m`` is the distance at which the fan meets the ground (at
    ``ground_m``) from ``sensor_z_m``; by similar triangles a higher target is met
    proportionally nearer. Bounded to [0.2, 1] x ``view_range_m``: a target at or
    above the sensor's height cannot be viewed from a nose-down fan anyway, and a
    stand-off closer than a fifth of the range puts the target in the flare's blind
    spot.

    >>> standoff_distance(45.0, 22.86, 0.0, 0.0)
    45.0
    >>> round(standoff_distance(45.0, 22.86, 13.5, 0.0), 2)
    18.43
    """
    depth = sensor_z_m - ground_m
    if depth <= 0:
        return float(view_range_m)
    share = (sensor_z_m - target_z_m) / depth
    return float(view_range_m * min(max(share, 0.2), 1.0))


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
    target_z_m: float | None = None,
    observed: NDArray[np.bool_] | None = None,
    pocket_radius_m: float = 0.0,
    near_best: float = 0.8,
) -> Viewpoint:
    """The nearest stand-off from the aimpoint with a clear line of sight.

    Candidates are the stand-off on the line from the aircraft (tried first, so an
    unobstructed view costs no detour) and ``n_bearings`` evenly spaced round the
    aimpoint; among the clear ones the nearest to the aircraft wins. The target point
    is the aimpoint at :func:`target_height`, and the stand-off distance is
    :func:`standoff_distance` for that height (``view_range_m`` for the ground).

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
        Horizontal distance at which the sensor meets the ground, metres.
    n_bearings : int
        Number of bearings tried round the aimpoint.
    target_z_m : float, optional
        The height to aim at, metres; default :func:`target_height` (e.g. ``ground_m``
        to view a hole in a roof as a courtyard).
    observed : ndarray of shape (R, C), bool, optional
        The own map's observed cells. Given (with ``pocket_radius_m`` > 0), the
        stand-offs are scored by how many unobserved cells within
        ``pocket_radius_m`` of the aimpoint each one sees over the map (at the
        target's height), and the nearest of those that see at least ``near_best``
        of the best count wins: a pocket between two buildings is seen from along
        the gap, not from the nearest stand-off that clears only its centre. When no
        stand-off sees any of them, the rule above applies.
    pocket_radius_m : float
        Radius of the pocket round the aimpoint, metres.
    near_best : float
        Share of the best count that a stand-off must see to be taken, in (0, 1].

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
    if target_z_m is None:
        target_z = target_height(surface, int(r), int(c), ground_m)
    else:
        target_z = float(target_z_m)
    standoff = standoff_distance(view_range_m, sensor_z_m, target_z, ground_m)
    best: tuple[float, NDArray[np.float64]] | None = None
    fallback = aim + standoff * np.array([math.cos(direct), math.sin(direct)])
    if observed is not None and pocket_radius_m > 0.0:
        seen = _best_coverage(
            aim, p, bearings, standoff, grid, surface, sensor_z_m, target_z,
            observed, pocket_radius_m, near_best,
        )  # fmt: skip
        if seen is not None:
            return seen
    for b in bearings:
        xy = aim + standoff * np.array([math.cos(b), math.sin(b)])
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


def _best_coverage(
    aim: NDArray[np.float64],
    position: NDArray[np.float64],
    bearings: list[float],
    standoff: float,
    grid: GridSpec,
    surface: NDArray[np.float64],
    sensor_z_m: float,
    target_z: float,
    observed: NDArray[np.bool_],
    radius_m: float,
    near_best: float,
) -> Viewpoint | None:
    """The nearest stand-off that sees nearly the most of the pocket, or None if none
    sees any of it (see :func:`choose_viewpoint`)."""
    r, c = (int(v) for v in grid.world_to_cell(aim))
    k = int(math.ceil(radius_m / grid.resolution))
    r0, r1 = max(r - k, 0), min(r + k + 1, grid.rows)
    c0, c1 = max(c - k, 0), min(c + k + 1, grid.cols)
    # Only the pocket's window is read (the whole map's complement would be a map-sized
    # array per plan).
    rows, cols = np.nonzero(~observed[r0:r1, c0:c1])
    cells = grid.cell_to_world(rows + r0, cols + c0)
    cells = cells[np.hypot(cells[:, 0] - aim[0], cells[:, 1] - aim[1]) <= radius_m]
    if cells.shape[0] == 0:
        return None
    sources = aim + standoff * np.column_stack([np.cos(bearings), np.sin(bearings)])
    counts = _visible_counts(
        np.ascontiguousarray(surface, dtype=np.float64),
        grid.origin[0],
        grid.origin[1],
        grid.resolution,
        np.ascontiguousarray(sources),
        sensor_z_m,
        np.ascontiguousarray(cells, dtype=np.float64),
        target_z,
        SKIP_END_CELLS * grid.resolution,
    )
    top = int(counts.max())
    if top == 0:
        return None
    good = np.flatnonzero(counts >= near_best * top)
    travel = np.hypot(sources[good, 0] - position[0], sources[good, 1] - position[1])
    xy = sources[good[int(np.argmin(travel))]]
    return Viewpoint(xy, math.atan2(aim[1] - xy[1], aim[0] - xy[0]), True)
