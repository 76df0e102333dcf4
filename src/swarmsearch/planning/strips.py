"""Strips and lanes: the geometry of a boustrophedon sweep split between aircraft.

The obvious way to map a rectangle with ``N`` aircraft: cut it into ``N`` strips,
give each aircraft one, and sweep each strip in parallel lanes one swath apart
(Choset's boustrophedon decomposition reduces to this on an obstacle-free
rectangle). This module cuts the search area's grid that way; the sweep itself is
:class:`~swarmsearch.planning.lawnmower.LawnmowerPlanner`.

- :func:`strip_cells`: the strip of aircraft ``i``. Strips are cut across the
  area's *longer* side (each strip spans the whole shorter side), so ``N`` strips
  stay as compact as possible: the paper's 146 m x 162 m area splits for two
  aircraft into two 146 m x 81 m strips.
- :func:`strip_lanes`: the strip's lanes, parallel to the strip's longer side (fewer
  turns), each a band of cells (:class:`Lane`). There are just enough lanes that
  every cell centre lies within half a spacing of a lane's centre line, with the
  bands as equal as whole cells allow, so the real spacing is at most
  ``lane_spacing_m``. The caller passes the sensor's effective swath as the spacing
  (the across-track width it sees in one pass: for the laser,
  :meth:`~swarmsearch.sensors.laser.LaserScanner.ground_footprint`).

Nothing here reads the world or the simulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning.base import as_number, team_position

__all__ = ["Lane", "strip_cells", "strip_lanes"]


@dataclass(frozen=True)
class Lane:
    """One lane of a strip: a band of whole cells, swept along one grid axis.

    Attributes
    ----------
    along : {"x", "y"}
        The direction the lane runs: "x" (east-west; its band is a range of rows)
        or "y" (north-south; a range of columns).
    band : tuple of int
        Cross-track cell index range ``[lo, hi)``: rows for "x", columns for "y".
    span : tuple of int
        Along-track cell index range ``[lo, hi)``: columns for "x", rows for "y".
    """

    along: str
    band: tuple[int, int]
    span: tuple[int, int]

    @property
    def cells(self) -> tuple[slice, slice]:
        """(row slice, column slice) of the lane's cells in the area grid."""
        band, span = slice(*self.band), slice(*self.span)
        return (band, span) if self.along == "x" else (span, band)

    def endpoints_xy(self, grid: GridSpec) -> NDArray[np.float64]:
        """Its centre line's ends, at the first and last along-track cell centres, (2, 2) m."""
        mid = 0.5 * (self.band[0] + self.band[1] - 1)  # fractional index of the band's centre
        ends = np.array([self.span[0], self.span[1] - 1], dtype=float)
        if self.along == "x":
            return grid.cell_to_world(np.full(2, mid), ends)
        return grid.cell_to_world(ends, np.full(2, mid))

    def width_m(self, grid: GridSpec) -> float:
        """Width of its band, m."""
        return (self.band[1] - self.band[0]) * grid.resolution


def _split(lo: int, hi: int, parts: int) -> list[tuple[int, int]]:
    # Contiguous near-equal index ranges, the larger ones first (numpy.array_split).
    return [
        (int(a[0]), int(a[-1]) + 1) if a.size else (lo, lo)
        for a in np.array_split(np.arange(lo, hi), parts)
    ]


def strip_cells(area_grid: GridSpec, *, n_strips: int, index: int) -> tuple[slice, slice]:
    """The cells of strip ``index`` of ``n_strips``, cut across the area's longer side.

    The longer side (rows when the area is at least as tall as it is wide) is cut
    into ``n_strips`` contiguous runs of whole cells, as equal as whole cells allow
    (the first strips get the extra cells); each strip spans the whole shorter
    side. Strip 0 is the southern (or western) one. With more strips than cells
    along the longer side, the last strips are empty.

    Parameters
    ----------
    area_grid : GridSpec
        The search area's grid.
    n_strips, index : int, keyword-only
        Number of strips (>= 1) and which one, ``0 <= index < n_strips``.

    Returns
    -------
    rows, cols : slice
        The strip's block of the area grid.

    Examples
    --------
    >>> grid = GridSpec((0.0, 0.0), 3.048, (53, 48))   # the paper's area (Table 1)
    >>> strip_cells(grid, n_strips=2, index=1)
    (slice(27, 53, None), slice(0, 48, None))
    """
    index, n_strips = team_position(index, n_strips, names=("index", "n_strips"))
    rows, cols = area_grid.shape
    if rows >= cols:
        lo, hi = _split(0, rows, n_strips)[index]
        return slice(lo, hi), slice(0, cols)
    lo, hi = _split(0, cols, n_strips)[index]
    return slice(0, rows), slice(lo, hi)


def strip_lanes(
    area_grid: GridSpec, strip: tuple[slice, slice], *, lane_spacing_m: float
) -> tuple[Lane, ...]:
    """The lanes of a strip, parallel to its longer side, at most ``lane_spacing_m`` apart.

    The number of lanes is the smallest that puts every cell centre within half a
    spacing of a lane's centre line, ``ceil((width - resolution) / spacing)`` (at
    least 1), and the strip's cross-track cells are shared between them as equally
    as whole cells allow. Lanes run along x when the strip is at least as wide as
    it is tall.

    Parameters
    ----------
    area_grid : GridSpec
        The search area's grid.
    strip : tuple of slice
        (rows, cols) of the strip, as from :func:`strip_cells`.
    lane_spacing_m : float, keyword-only
        Largest spacing between lane centre lines, m (> 0): the sensor's swath.

    Returns
    -------
    tuple of Lane
        In cross-track order (south to north, or west to east); empty for an
        empty strip.

    Examples
    --------
    The paper's area for one aircraft and a 30 m swath: five lanes running north,
    9 or 10 columns (27-30 m) wide.

    >>> grid = GridSpec((0.0, 0.0), 3.048, (53, 48))
    >>> lanes = strip_lanes(grid, strip_cells(grid, n_strips=1, index=0), lane_spacing_m=30.0)
    >>> [(lane.along, lane.band) for lane in lanes]
    [('y', (0, 10)), ('y', (10, 20)), ('y', (20, 30)), ('y', (30, 39)), ('y', (39, 48))]
    """
    spacing = as_number("lane_spacing_m", lane_spacing_m, strict=True)
    rows, cols = strip
    r0, r1, _ = rows.indices(area_grid.rows)
    c0, c1, _ = cols.indices(area_grid.cols)
    if r1 <= r0 or c1 <= c0:
        return ()
    if c1 - c0 >= r1 - r0:
        along, cross, span = "x", (r0, r1), (c0, c1)
    else:
        along, cross, span = "y", (c0, c1), (r0, r1)
    n_cross = cross[1] - cross[0]
    width = n_cross * area_grid.resolution
    n_lanes = max(1, math.ceil((width - area_grid.resolution) / spacing - 1e-9))
    n_lanes = min(n_lanes, n_cross)
    return tuple(Lane(along, band, span) for band in _split(*cross, n_lanes))
