"""Regular 2D grids over the local ENU plane: the one owner of index <-> world arithmetic.

Convention (DESIGN.md): ``array[row, col]`` with row = y index and col = x index,
row 0 at the south edge, cell centres at ``origin + (index + 0.5) * resolution``.
Nothing else in the package converts between metres and cell indices by hand.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray


@dataclass(frozen=True)
class GridSpec:
    """A regular grid of square cells on the x-y plane.

    Attributes
    ----------
    origin : tuple of float
        World (x, y) of the south-west corner of cell (0, 0), metres.
    resolution : float
        Cell side, metres (> 0).
    shape : tuple of int
        (rows, cols): rows along y (north), cols along x (east).
    """

    origin: tuple[float, float]
    resolution: float
    shape: tuple[int, int]

    def __post_init__(self) -> None:
        if not (self.resolution > 0 and math.isfinite(self.resolution)):
            raise ValueError(f"grid resolution must be a positive number, got {self.resolution}")
        if len(self.shape) != 2 or min(self.shape) < 1:
            raise ValueError(f"grid shape must be two positive ints, got {self.shape}")
        object.__setattr__(self, "origin", (float(self.origin[0]), float(self.origin[1])))
        object.__setattr__(self, "shape", (int(self.shape[0]), int(self.shape[1])))
        object.__setattr__(self, "resolution", float(self.resolution))

    @classmethod
    def covering(cls, xy_min: ArrayLike, xy_max: ArrayLike, resolution: float) -> GridSpec:
        """The smallest grid with origin ``xy_min`` whose cells cover ``[xy_min, xy_max]``.

        >>> GridSpec.covering((0.0, 0.0), (10.0, 4.0), 3.0).shape
        (2, 4)
        """
        lo = np.asarray(xy_min, dtype=float)
        hi = np.asarray(xy_max, dtype=float)
        if np.any(hi <= lo):
            raise ValueError(f"grid extent is empty: min {lo.tolist()}, max {hi.tolist()}")
        # A small tolerance so that an extent that is an exact multiple of the
        # resolution does not gain a sliver column from rounding.
        cols = max(1, math.ceil((hi[0] - lo[0]) / resolution - 1e-9))
        rows = max(1, math.ceil((hi[1] - lo[1]) / resolution - 1e-9))
        return cls((float(lo[0]), float(lo[1])), resolution, (rows, cols))

    @property
    def rows(self) -> int:
        return self.shape[0]

    @property
    def cols(self) -> int:
        return self.shape[1]

    @property
    def xy_min(self) -> NDArray[np.float64]:
        """World (x, y) of the grid's south-west corner, metres, shape (2,)."""
        return np.array(self.origin)

    @property
    def xy_max(self) -> NDArray[np.float64]:
        """World (x, y) of the grid's north-east corner, metres, shape (2,)."""
        return np.array(
            [
                self.origin[0] + self.cols * self.resolution,
                self.origin[1] + self.rows * self.resolution,
            ]
        )

    @property
    def cell_area(self) -> float:
        """Area of one cell, m^2."""
        return self.resolution * self.resolution

    def world_to_cell(self, xy: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """(row, col) of the cell that holds each world point (may be outside the grid).

        Parameters
        ----------
        xy : array_like of shape (..., 2)
            World coordinates, metres.

        Returns
        -------
        rows, cols : ndarray of int64, shape (...)

        >>> g = GridSpec((0.0, 0.0), 2.0, (3, 3))
        >>> g.world_to_cell([[1.0, 5.9], [4.0, 0.0]])
        (array([2, 0]), array([0, 2]))
        """
        p = np.asarray(xy, dtype=float)
        cols = np.floor((p[..., 0] - self.origin[0]) / self.resolution).astype(np.int64)
        rows = np.floor((p[..., 1] - self.origin[1]) / self.resolution).astype(np.int64)
        return rows, cols

    def cell_to_world(self, rows: ArrayLike, cols: ArrayLike) -> NDArray[np.float64]:
        """World (x, y) of the centres of cells, metres, shape (..., 2).

        >>> GridSpec((0.0, 0.0), 2.0, (3, 3)).cell_to_world(2, 0)
        array([1., 5.])
        """
        r = np.asarray(rows, dtype=float)
        c = np.asarray(cols, dtype=float)
        x = self.origin[0] + (c + 0.5) * self.resolution
        y = self.origin[1] + (r + 0.5) * self.resolution
        return np.stack([x, y], axis=-1)

    def contains_cell(self, rows: ArrayLike, cols: ArrayLike) -> NDArray[np.bool_]:
        """Whether each (row, col) lies inside the grid."""
        r = np.asarray(rows)
        c = np.asarray(cols)
        return (r >= 0) & (r < self.rows) & (c >= 0) & (c < self.cols)

    def contains_point(self, xy: ArrayLike) -> NDArray[np.bool_]:
        """Whether each world point (..., 2) lies inside the grid's extent."""
        return self.contains_cell(*self.world_to_cell(xy))

    def cell_centers(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Meshgrids X, Y of every cell centre, each of shape (rows, cols), metres."""
        xs = self.origin[0] + (np.arange(self.cols) + 0.5) * self.resolution
        ys = self.origin[1] + (np.arange(self.rows) + 0.5) * self.resolution
        return np.meshgrid(xs, ys)

    def mask_of_box(self, xy_min: ArrayLike, xy_max: ArrayLike) -> NDArray[np.bool_]:
        """Cells whose centres lie inside the axis-aligned box, shape (rows, cols)."""
        x, y = self.cell_centers()
        lo = np.asarray(xy_min, dtype=float)
        hi = np.asarray(xy_max, dtype=float)
        return (x >= lo[0]) & (x <= hi[0]) & (y >= lo[1]) & (y <= hi[1])

    def aligned_with(self, other: GridSpec) -> bool:
        """Whether both grids share resolution and cell boundaries (offsets are whole cells)."""
        if not math.isclose(self.resolution, other.resolution, rel_tol=1e-12):
            return False
        d = (np.asarray(self.origin) - np.asarray(other.origin)) / self.resolution
        return bool(np.all(np.abs(d - np.round(d)) < 1e-9))


def world_to_cell(grid: GridSpec, xy: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Function form of :meth:`GridSpec.world_to_cell`."""
    return grid.world_to_cell(xy)


def cell_to_world(grid: GridSpec, rows: ArrayLike, cols: ArrayLike) -> NDArray[np.float64]:
    """Function form of :meth:`GridSpec.cell_to_world`."""
    return grid.cell_to_world(rows, cols)
