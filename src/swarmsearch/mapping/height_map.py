"""The paper's 2.5D terrain map: per-cell height, variance and time of observation.

The paper ("Terrain Representation") flattens its 3D evidence grid into "three
two-dimensional arrays: one with terrain height, one with a measure of the confidence
in that terrain height, and a third keeping track of the time of observation", the
form it shares over the network. Here those arrays are, over a :class:`GridSpec` at
the 10 ft map resolution (Table 1):

* ``height`` (m, world z; ``nan`` where unknown): the TOP surface in the cell, a
  digital surface model, because the map feeds obstacle avoidance and building
  detection: a roof and the street beside it in one cell read as the roof;
* ``variance`` (m^2; ``inf`` where unknown): the map's confidence measure;
* ``time`` (s; ``nan`` where unknown): time of the last observation that changed the
  cell.

Derived: ``confidence = s_ref^2 / (s_ref^2 + variance)`` in [0, 1] (0 where unknown,
1 only for a perfectly known height, strictly decreasing in the variance) with
``s_ref = HeightMapParams.confidence_sigma_m``, and ``observed``: the cells whose
confidence has reached ``HeightMapParams.observed_confidence`` at least once. It is
sticky on purpose: the mapping strategy asks "has this ground been seen?", and a
roof-edge cell whose later lower returns inflate its variance (rule 5) has been seen;
letting it fall back to unobserved would send the aircraft back for ground it cannot
improve.

The fusion of measurements into the layers and the merge of cells received from
elsewhere are in :mod:`swarmsearch.mapping.height_fusion`, the parameters
(:class:`HeightMapParams`) and the layers' pure helpers in
:mod:`swarmsearch.mapping.height_layers`; this module holds the stateful map,
:class:`HeightMap`, and re-exports those names from their old home here.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsearch.geometry.grid import GridSpec

# The fusion kernel for world points: the map runs it on its own layers in place.
from swarmsearch.mapping.height_fusion import _insert_points_kernel, fuse_cells, fuse_points
from swarmsearch.mapping.height_layers import (
    HeightMapParams,
    confidence_of_variance,
    empty_height_map,
)

__all__ = [
    "HeightMap",
    "HeightMapParams",
    "confidence_of_variance",
    "empty_height_map",
    "fuse_cells",
    "fuse_points",
]


# ---------------------------------------------------------------------------------------
# The stateful map
# ---------------------------------------------------------------------------------------
def _read_only(a: NDArray) -> NDArray:
    v = a.view()
    v.flags.writeable = False
    return v


class HeightMap:
    """One aircraft's 2.5D terrain map over a grid (see the module docstring).

    Parameters
    ----------
    grid : GridSpec
        The map's cells; its resolution must equal ``params.resolution_m``.
    params : HeightMapParams, optional

    Examples
    --------
    >>> hm = HeightMap.covering((0.0, 0.0), (30.0, 30.0))
    >>> hm.insert_points([[1.0, 1.0, 4.0], [100.0, 0.0, 1.0]], [0.01, 0.01], t=0.5)
    array([0])
    >>> float(hm.height[0, 0]), bool(hm.observed[0, 0]), bool(hm.observed[0, 1])
    (4.0, True, False)
    """

    def __init__(self, grid: GridSpec, params: HeightMapParams | None = None) -> None:
        self.params = HeightMapParams() if params is None else params
        if not math.isclose(grid.resolution, self.params.resolution_m, rel_tol=1e-9):
            raise ValueError(
                f"HeightMap grid: expected resolution {self.params.resolution_m} m "
                f"(HeightMapParams.resolution_m), got {grid.resolution}"
            )
        self.grid = grid
        self._h, self._s2, self._t = empty_height_map(grid.shape)
        self._seen = np.zeros(grid.rows * grid.cols, np.bool_)  # kernel scratch, all False
        self._observed = np.zeros(grid.shape, np.bool_)

    @classmethod
    def covering(
        cls, xy_min: ArrayLike, xy_max: ArrayLike, params: HeightMapParams | None = None
    ) -> HeightMap:
        """An empty map whose grid covers the box at ``params.resolution_m``."""
        p = HeightMapParams() if params is None else params
        return cls(GridSpec.covering(xy_min, xy_max, p.resolution_m), p)

    # -- layers (read-only views; change the map through its methods) ---------------
    @property
    def height(self) -> NDArray[np.float64]:
        """Top-surface height, m, shape (R, C); ``nan`` where unknown."""
        return _read_only(self._h)

    @property
    def variance(self) -> NDArray[np.float64]:
        """Height variance, m^2, shape (R, C); ``inf`` where unknown."""
        return _read_only(self._s2)

    @property
    def time(self) -> NDArray[np.float64]:
        """Time of the last observation that changed each cell, s, shape (R, C)."""
        return _read_only(self._t)

    @property
    def confidence(self) -> NDArray[np.float64]:
        """Confidence in [0, 1], shape (R, C); see :func:`confidence_of_variance`."""
        return confidence_of_variance(self._s2, self.params.confidence_sigma_m)

    @property
    def observed(self) -> NDArray[np.bool_]:
        """Cells whose confidence has ever reached ``params.observed_confidence``, (R, C)."""
        return _read_only(self._observed)

    def _mark_observed(self, changed: NDArray[np.int64]) -> None:
        if changed.size:
            conf = confidence_of_variance(self._s2.ravel()[changed], self.params.confidence_sigma_m)
            flat = self._observed.ravel()
            flat[changed] |= conf >= self.params.observed_confidence

    def cells(
        self, flat_idx: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(height, variance, time) of cells by flat index, each shape (K,), copies."""
        f = np.asarray(flat_idx, dtype=np.int64)
        return self._h.ravel()[f], self._s2.ravel()[f], self._t.ravel()[f]

    # -- updates --------------------------------------------------------------------
    def insert_points(self, points: ArrayLike, variances: ArrayLike, t: float) -> NDArray[np.int64]:
        """Fuse surface points measured at time ``t`` into the map.

        Parameters
        ----------
        points : array_like of float, shape (N, 3)
            World ENU points on a surface, m; those outside the grid are ignored.
        variances : array_like of float, shape (N,)
            Variance of each point's height, m^2.
        t : float
            Measurement time, s.

        Returns
        -------
        ndarray of int64, shape (K,)
            Sorted unique flat indices of the cells that changed.
        """
        pts = np.ascontiguousarray(points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"points: expected shape (N, 3), got {pts.shape}")
        var = np.ascontiguousarray(variances, dtype=np.float64)
        if var.shape != (pts.shape[0],):
            raise ValueError(f"variances: expected shape ({pts.shape[0]},), got {var.shape}")
        if not math.isfinite(t):
            raise ValueError(f"t: expected a finite time, got {t}")
        p = self.params
        changed = np.sort(  # the kernel's cells unsorted (see height_fusion._changed_cells)
            _insert_points_kernel(
                self._h,
                self._s2,
                self._t,
                self._seen,
                pts,
                var,
                float(t),
                self.grid.origin[0],
                self.grid.origin[1],
                self.grid.resolution,
                *p.rule(),
            )
        )
        if changed.size and changed[0] < 0:
            # The kernel checks before it changes anything.
            if changed[0] == -1:
                raise ValueError("points: expected finite coordinates")
            raise ValueError("variances: expected finite variances >= 0")
        self._mark_observed(changed)
        return changed

    def merge_cells(
        self, flat_idx: ArrayLike, height: ArrayLike, variance: ArrayLike, time: ArrayLike
    ) -> NDArray[np.int64]:
        """Merge cells received from elsewhere (see :func:`fuse_cells`); returns changed cells."""
        _, _, _, changed = fuse_cells(
            self._h,
            self._s2,
            self._t,
            flat_idx,
            height,
            variance,
            time,
            params=self.params,
            out=(self._h, self._s2, self._t),
        )
        self._mark_observed(changed)
        return changed

    def copy(self) -> HeightMap:
        """An independent copy."""
        other = HeightMap(self.grid, self.params)
        other._h[...] = self._h
        other._s2[...] = self._s2
        other._t[...] = self._t
        other._observed[...] = self._observed
        return other
