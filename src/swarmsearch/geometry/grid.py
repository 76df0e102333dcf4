"""Regular 2D grids over the local ENU plane: the one owner of index <-> world arithmetic.

Convention (DESIGN.md): ``array[row, col]`` with row = y index and col = x index,
row 0 at the south edge, cell centres at ``origin + (index + 0.5) * resolution``.
Nothing else in the package converts between metres and cell indices by hand: the
numba kernels call :func:`cell_index` (and its clamped and pair forms) on the scalars
they are given, and :meth:`GridSpec.world_to_cell` runs the same compiled function over
arrays, so a kernel and the grid agree on every boundary, bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

_FAR = np.iinfo(np.int64).min
"""Cell index of a coordinate that is not finite or too far for an int64: outside every
grid (what numpy's cast of such a floor to int64 gave before the helper)."""

_INT_RANGE = 2.0**62
"""Quotients ``(x - origin) / resolution`` beyond this are :data:`_FAR`."""


# inline="always": the kernels call these in their innermost loops, and inlining at
# numba's level leaves no call for LLVM to keep (the ray caster's speed is unchanged).
@njit(cache=True, inline="always")
def cell_index(x: float, origin: float, resolution: float) -> int:
    """Index of the cell holding coordinate ``x`` along one axis: ``floor((x - origin) / res)``.

    The one formula for metres -> cell in the package, for use inside numba kernels
    (and, guarded against coordinates no int64 index holds, by :func:`_guarded_index`:
    :meth:`GridSpec.world_to_cell` on arrays, :meth:`GridSpec.cell_at` on one point).
    The result may lie outside the grid.

    Parameters
    ----------
    x : float
        Coordinate, metres.
    origin : float
        Coordinate of the grid's first cell edge along that axis, metres.
    resolution : float
        Cell side, metres (> 0).

    Returns
    -------
    int

    >>> cell_index(5.9, 0.0, 2.0), cell_index(-0.1, 0.0, 2.0)
    (2, -1)
    """
    return math.floor((x - origin) / resolution)


@njit(cache=True, inline="always")
def clamped_cell_index(x: float, origin: float, resolution: float, lo: int, hi: int) -> int:
    """:func:`cell_index` clamped to ``[lo, hi - 1]`` (a block of cells ``lo <= i < hi``).

    For points that lie on a block's edge up to rounding, or beyond it on purpose.

    >>> clamped_cell_index(5.9, 0.0, 2.0, 0, 2), clamped_cell_index(-3.0, 0.0, 2.0, 0, 2)
    (1, 0)
    """
    return min(max(cell_index(x, origin, resolution), lo), hi - 1)


@njit(cache=True, inline="always")
def cell_of(x: float, y: float, x0: float, y0: float, resolution: float) -> tuple[int, int]:
    """(row, col) of the cell holding world point (x, y) of a grid with origin (x0, y0).

    The pair form of :func:`cell_index` (row from y, col from x), for numba kernels.

    >>> cell_of(1.0, 5.9, 0.0, 0.0, 2.0)
    (2, 0)
    """
    return cell_index(y, y0, resolution), cell_index(x, x0, resolution)


@njit(cache=True, inline="always")
def dda_axis(o: float, d: float, lo: float, index: int, res: float) -> tuple[int, float, float]:
    """One axis of a cell walk (Amanatides and Woo) for numba kernels.

    For a ray from ``o`` with direction (or displacement) ``d`` along the axis, now in
    cell ``index`` of cells of side ``res`` starting at ``lo`` (metres): the step
    (+1, -1 or 0), the ray parameter of the next cell boundary and the parameter
    spacing of the boundaries (``inf`` for both when ``d`` is 0).

    >>> dda_axis(0.5, 2.0, 0.0, 0, 1.0), dda_axis(0.5, -1.0, 0.0, 0, 1.0)
    ((1, 0.25, 0.5), (-1, 0.5, 1.0))
    """
    if d > 0.0:
        return 1, (lo + (index + 1) * res - o) / d, res / d
    if d < 0.0:
        return -1, (lo + index * res - o) / d, -res / d
    return 0, np.inf, np.inf


def _guarded_index(x: float, origin: float, resolution: float) -> int:
    """:func:`cell_index` of one coordinate, :data:`_FAR` for nan, inf or one so far
    that no int64 holds it. Plain Python, so numba compiles it into its callers and
    :meth:`GridSpec.cell_at` calls it without a dispatch."""
    # The guard keeps a float that no int64 holds away from the cast (undefined in
    # LLVM); nan fails both comparisons.
    q = (x - origin) / resolution
    return math.floor(q) if -_INT_RANGE < q < _INT_RANGE else _FAR


_guarded_index_jit = njit(cache=True, inline="always")(_guarded_index)


@njit(cache=True)
def _cell_indices(x: NDArray[np.float64], origin: float, resolution: float) -> NDArray[np.int64]:
    """:func:`cell_index` of every element of a 1-D array (nan, inf, huge: :data:`_FAR`)."""
    out = np.empty(x.shape[0], np.int64)
    for i in range(x.shape[0]):
        out[i] = _guarded_index_jit(x[i], origin, resolution)
    return out


def cell_indices(x: ArrayLike, origin: float, resolution: float) -> NDArray[np.int64]:
    """:func:`cell_index` over an array of coordinates, any shape, metres -> int64.

    A coordinate that is not finite (or whose index no int64 holds) gives the most
    negative int64, outside every grid.

    >>> cell_indices([[5.9, -0.1]], 0.0, 2.0)
    array([[ 2, -1]])
    """
    a = np.asarray(x, dtype=np.float64)
    flat = np.ascontiguousarray(a).reshape(-1)
    if not flat.flags.writeable:
        # A read-only array is another type to numba, one more compilation of the
        # kernel on a first run: a copy is cheaper.
        flat = flat.copy()
    flat = _cell_indices(flat, float(origin), float(resolution))
    return flat.reshape(a.shape)[()]  # [()]: a 0-d input gives a numpy scalar, as numpy does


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
        cols = cell_indices(p[..., 0], self.origin[0], self.resolution)
        rows = cell_indices(p[..., 1], self.origin[1], self.resolution)
        return rows, cols

    def cell_at(self, x: float, y: float) -> tuple[int, int]:
        """(row, col) of the cell holding one world point (x, y), metres: the scalar twin
        of :meth:`world_to_cell` (the same formula and guard, as Python ints), for
        callers that look up one point at a time.

        >>> GridSpec((0.0, 0.0), 2.0, (3, 3)).cell_at(1.0, 5.9)
        (2, 0)
        """
        return _guarded_index(y, self.origin[1], self.resolution), _guarded_index(
            x, self.origin[0], self.resolution
        )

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
