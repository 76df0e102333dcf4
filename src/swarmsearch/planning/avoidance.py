"""Terrain and obstacle avoidance from the own-ship map.

The paper relies on its earlier nap-of-the-earth work (Ref. 14): obstacles are
avoided "by commanding a high-performance climb to maintain a specified clearance
from terrain or obstacles laterally and vertically". Here that is
:func:`required_altitude`: the highest mapped surface within a lateral clearance of
the path the aircraft will fly in the next few seconds, plus a vertical clearance.
The guidance commands ``max(mapping altitude, required altitude)``, and the vehicle
climbs at its (faster) climb-rate limit. The map is the aircraft's own 2.5D height
map: unknown cells (``nan``) are not obstacles, which is what a sensor-based system
can know.

The rules between aircraft are in their own modules: the paper's collision rule in
:mod:`swarmsearch.planning.separation`, its reach over a bad link (regions for old
reports, altitude layers for silent neighbours) in
:mod:`swarmsearch.planning.stale_reports`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from swarmsearch.geometry.grid import GridSpec

# The agent takes all its avoidance rules from this module (issue #10 split it): the
# separation names it uses are re-exported here.
from swarmsearch.planning.separation import separation_velocity, stopping_clearance
from swarmsearch.planning.stale_reports import (
    SeparationParams,
    layer_altitude,
    layer_index,
    may_be_close,
    report_region,
    vertically_separated,
)
from swarmsearch.validate import nonnegative

__all__ = [
    "SeparationParams",
    "TerrainAvoidanceParams",
    "layer_altitude",
    "layer_index",
    "may_be_close",
    "report_region",
    "required_altitude",
    "separation_velocity",
    "stopping_clearance",
    "vertically_separated",
]


@dataclass(frozen=True)
class TerrainAvoidanceParams:
    """Clearances for the terrain/obstacle climb rule.

    Attributes
    ----------
    vertical_clearance_m : float
        Height to keep above any mapped surface near the path, metres. An assumption
        (the paper does not give it): 10 m keeps the 22.86 m mapping altitude over
        every two-storey roof and climbs only over the tallest buildings.
    lateral_clearance_m : float
        Horizontal distance from the path within which a surface counts, metres.
    lookahead_s : float
        How far ahead along the current velocity the path is checked, seconds.
    """

    vertical_clearance_m: float = 10.0
    lateral_clearance_m: float = 10.0
    lookahead_s: float = 6.0

    def __post_init__(self) -> None:
        nonnegative(self, "vertical_clearance_m", "lateral_clearance_m", "lookahead_s")


def required_altitude(
    grid: GridSpec,
    surface: NDArray[np.float64],
    position_xy: ArrayLike,
    velocity_xy: ArrayLike,
    *,
    params: TerrainAvoidanceParams,
) -> float:
    """Lowest altitude that clears every mapped surface near the coming path.

    Parameters
    ----------
    grid : GridSpec
        Grid of ``surface``.
    surface : ndarray of shape (R, C), float64
        Mapped surface height, metres; ``nan`` where unknown (ignored).
    position_xy, velocity_xy : array_like of shape (2,)
        Own-ship position (m) and horizontal velocity (m/s).
    params : TerrainAvoidanceParams

    Returns
    -------
    float
        Highest surface within ``lateral_clearance_m`` of the segment from the position
        to ``position + velocity * lookahead_s``, plus ``vertical_clearance_m``; ``-inf``
        when no mapped cell is near.

    >>> g = GridSpec((0.0, 0.0), 1.0, (10, 10))
    >>> s = np.full((10, 10), np.nan); s[5, 8] = 12.0
    >>> p = TerrainAvoidanceParams(vertical_clearance_m=5, lateral_clearance_m=1, lookahead_s=4)
    >>> required_altitude(g, s, [1.5, 5.5], [2.0, 0.0], params=p)
    17.0
    >>> required_altitude(g, s, [1.5, 5.5], [0.0, 2.0], params=p)
    -inf
    """
    # Scalars, not 2-vectors: called at the sensor rate, where numpy's per-call cost
    # was most of it (the same operations on the same floats).
    x0, y0 = np.asarray(position_xy, dtype=float).reshape(2).tolist()
    vx, vy = np.asarray(velocity_xy, dtype=float).reshape(2).tolist()
    x1, y1 = x0 + vx * params.lookahead_s, y0 + vy * params.lookahead_s
    # A cell counts when any part of it may lie within the lateral clearance of the
    # segment p0-p1 (hence the half-diagonal added to the clearance).
    reach = params.lateral_clearance_m + 0.5 * grid.resolution * math.sqrt(2.0)
    r0, c0 = grid.cell_at(min(x0, x1) - reach, min(y0, y1) - reach)
    r1, c1 = grid.cell_at(max(x0, x1) + reach, max(y0, y1) + reach)
    top = _max_near_segment(
        surface,
        max(r0, 0),
        min(r1, grid.rows - 1),
        max(c0, 0),
        min(c1, grid.cols - 1),
        grid.origin[0],
        grid.origin[1],
        grid.resolution,
        x0,
        y0,
        x1,
        y1,
        reach,
    )
    return top + params.vertical_clearance_m if math.isfinite(top) else -math.inf


@njit(cache=True)
def _max_near_segment(surface, r0, r1, c0, c1, ox, oy, res, x0, y0, x1, y1, reach):
    # Highest known surface among cells (r0..r1, c0..c1) whose centre lies within
    # `reach` of the segment; -inf if none. Cell centres follow GridSpec.cell_to_world.
    sx, sy = x1 - x0, y1 - y0
    seg2 = sx * sx + sy * sy
    best = -np.inf
    for r in range(r0, r1 + 1):
        cy = oy + (r + 0.5) * res
        for c in range(c0, c1 + 1):
            h = surface[r, c]
            if not (h > best):  # also skips nan (unknown)
                continue
            cx = ox + (c + 0.5) * res
            u = 0.0
            if seg2 > 0.0:
                u = min(max(((cx - x0) * sx + (cy - y0) * sy) / seg2, 0.0), 1.0)
            dx, dy = cx - (x0 + u * sx), cy - (y0 + u * sy)
            if dx * dx + dy * dy <= reach * reach:
                best = h
    return best
