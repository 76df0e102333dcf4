"""A 3D log-odds evidence grid: the paper's belief ``b(o) = ln(P(o|M) / (1 - P(o|M)))``.

The paper ("Terrain Representation") keeps the local terrain as a 3D array of the
log-odds of occupancy, updated for each measurement (assumed independent) by
``b_new(o) = b_old(o) + ln(P(M_new|o) / (1 - P(M_new|o)))``, the last term being the
sensor model. This module is that grid, with
OctoMap's sensor model and rules (REFERENCE.md, octomap AbstractOccupancyOcTree.cpp,
OccupancyOcTreeBase.hxx):

* every voxel a beam passes through before its end voxel gets the miss update
  ``logit(p_miss)``; the end voxel gets the hit update ``logit(p_hit)`` if the beam
  returned, otherwise (a no-return beam passed at its maximum range) a miss too;
* every update is clamped to ``[logit(clamp_min), logit(clamp_max)]``, so the map can
  change its mind about a voxel after a bounded number of contrary scans;
* within one scan (one :meth:`EvidenceGrid.insert_rays` call) a voxel is updated at
  most once, and a hit wins over a miss: many beams of one scan graze the voxels near
  the scanner, and counting each as independent evidence would clear a thin obstacle
  that another beam of the same scan hit. This makes the update depend on the scan's
  set of rays, not their order.

Scans may also be queued (:meth:`EvidenceGrid.queue_rays`, what the agent's laser
insertion uses) and are then folded in, one scan at a time in the order they came, the
first time anything reads the grid (or when more than ``max_pending_beams`` wait):
the grid read is the same, bit for bit, as if each had been inserted at once. No rule
of a mission reads the evidence grid (detection reads the height map, the foliage rule
the echo counts), so a mission that nobody inspects does not pay the voxel walk per
scan, about a tenth of a one-aircraft tick (issue 13, docs/scaling.md).

The voxel traversal is Amanatides and Woo's (1987) 3D DDA, in numba
(:mod:`swarmsearch.mapping.evidence_kernels`). Rays are clipped to the grid volume: a
beam from outside enters it, a beam leaving it stops updating.

Voxel ``(k, row, col)``: ``row, col`` the grid's cell (DESIGN.md convention; the
kernels receive the grid's origin and resolution as scalars and call the grid's own
:func:`~swarmsearch.geometry.grid.cell_index`, on z too), ``k`` the layer, spanning
``z_bottom + k * dz .. z_bottom + (k + 1) * dz``.

Unknown voxels hold log-odds 0 (p = 0.5). They are neither ``occupied`` (log-odds
strictly above the threshold's) nor ``free`` (strictly below).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsearch.geometry.grid import GridSpec, cell_indices
from swarmsearch.mapping.evidence_kernels import _column_tops, _copy_checked, _insert_rays_kernel
from swarmsearch.paper import MAP_RESOLUTION_M
from swarmsearch.validate import fail, finite, positive, refuse

__all__ = ["MAX_PENDING_BEAMS", "EvidenceGrid", "EvidenceGridParams", "logit"]

MAX_PENDING_BEAMS = 1 << 20
"""Beams :meth:`EvidenceGrid.queue_rays` holds before it folds them in: about 25 MiB
of copies (an endpoint and a flag a beam), some 500 simulated s of one LD-MRS at the
agent's evidence stride of 4."""

_NOT_FINITE = "origins, endpoints: expected finite coordinates"


def logit(p: float) -> float:
    """Log-odds ``log(p / (1 - p))`` of a probability in (0, 1).

    >>> round(logit(0.7), 4), round(logit(0.4), 4)
    (0.8473, -0.4055)
    """
    return math.log(p / (1.0 - p))


@dataclass(frozen=True)
class EvidenceGridParams:
    """Resolution, extent and sensor model of the evidence grid.

    Attributes
    ----------
    xy_resolution_m : float
        Horizontal voxel side, m; the paper's 10 ft map resolution (Table 1). The
        grid handed to :class:`EvidenceGrid` must have this resolution.
    z_resolution_m : float
        Vertical voxel side, m; 5 ft, half the horizontal side, so a one-storey
        difference (about 3 m) spans two layers.
    z_range_m : tuple of float
        Vertical extent (bottom, top), m, relative to the grid's reference height
        ``z_min``: 3 m below the take-off field (ditches, a lower street) to 45 m above
        it, twice the 75 ft mapping altitude (Table 1) with room for a church tower.
    p_hit, p_miss : float
        Occupancy probability a returning beam's end voxel / a traversed voxel is
        updated with: 0.7 and 0.4 (OctoMap defaults).
    clamp_min, clamp_max : float
        Probability bounds of every voxel: 0.1192 and 0.971 (OctoMap; log-odds -2.0,
        +3.5).
    occupancy_threshold : float
        A voxel is occupied above it, free below: 0.5 (OctoMap).
    """

    xy_resolution_m: float = MAP_RESOLUTION_M
    z_resolution_m: float = 0.5 * MAP_RESOLUTION_M
    z_range_m: tuple[float, float] = (-3.0, 45.0)
    p_hit: float = 0.7
    p_miss: float = 0.4
    clamp_min: float = 0.1192
    clamp_max: float = 0.971
    occupancy_threshold: float = 0.5

    def __post_init__(self) -> None:
        positive(self, "xy_resolution_m", "z_resolution_m")
        zr = self.z_range_m
        if not (
            isinstance(zr, Iterable)
            and len(zr := tuple(zr)) == 2
            and all(isinstance(z, numbers.Real) and math.isfinite(z) for z in zr)
            and zr[0] < zr[1]
        ):
            fail(self, "z_range_m", "finite (bottom, top) with bottom < top", self.z_range_m)
        object.__setattr__(self, "z_range_m", (float(zr[0]), float(zr[1])))
        finite(self, "p_miss", "p_hit", "clamp_min", "occupancy_threshold", "clamp_max")
        if not (0 < self.p_miss < 0.5 < self.p_hit < 1):
            refuse(
                self,
                "p_miss, p_hit",
                f"expected 0 < p_miss < 0.5 < p_hit < 1, got p_miss={self.p_miss}, "
                f"p_hit={self.p_hit}",
            )
        if not (0 < self.clamp_min < self.occupancy_threshold < self.clamp_max < 1):
            refuse(
                self,
                "clamp_min, occupancy_threshold, clamp_max",
                "expected 0 < clamp_min < occupancy_threshold < clamp_max < 1, got "
                f"{self.clamp_min}, {self.occupancy_threshold}, {self.clamp_max}",
            )

    @property
    def nz(self) -> int:
        """Number of voxel layers covering ``z_range_m``."""
        span = self.z_range_m[1] - self.z_range_m[0]
        return max(1, math.ceil(span / self.z_resolution_m - 1e-9))

    @property
    def l_hit(self) -> float:
        return logit(self.p_hit)

    @property
    def l_miss(self) -> float:
        return logit(self.p_miss)

    @property
    def l_min(self) -> float:
        return logit(self.clamp_min)

    @property
    def l_max(self) -> float:
        return logit(self.clamp_max)

    @property
    def l_occupied(self) -> float:
        return logit(self.occupancy_threshold)


class EvidenceGrid:
    """One aircraft's 3D log-odds evidence grid over a horizontal grid.

    Parameters
    ----------
    grid : GridSpec
        Horizontal cells (rows along y, cols along x); resolution must equal
        ``params.xy_resolution_m``.
    params : EvidenceGridParams, optional
    z_min : float
        Reference height, world z in m, that ``params.z_range_m`` is relative to (the
        take-off field's elevation): the voxels span ``z_min + z_range_m[0]`` to
        ``z_min + z_range_m[0] + nz * z_resolution_m`` (see ``z_bottom``, ``z_top``).

    Attributes
    ----------
    logodds : ndarray of float32, shape (nz, R, C)
        Log-odds of occupancy of each voxel; 0 where unknown, with every queued scan
        folded in. Change it only through :meth:`insert_rays` and :meth:`queue_rays`.
    pending_beams : int
        Beams queued by :meth:`queue_rays` and not yet folded in.

    Examples
    --------
    >>> eg = EvidenceGrid(GridSpec((0.0, 0.0), 3.048, (4, 10)), z_min=0.0)
    >>> eg.insert_rays([[1.0, 1.0, 5.0]], [[25.0, 1.0, 5.0]], [True])
    9
    >>> eg.occupied_top()[0, 8], bool(eg.is_free([10.0, 1.0, 5.0]))
    (np.float64(6.144), True)
    """

    def __init__(
        self,
        grid: GridSpec,
        params: EvidenceGridParams | None = None,
        z_min: float = 0.0,
        *,
        max_pending_beams: int = MAX_PENDING_BEAMS,
    ) -> None:
        self.params = EvidenceGridParams() if params is None else params
        if not math.isclose(grid.resolution, self.params.xy_resolution_m, rel_tol=1e-9):
            raise ValueError(
                f"EvidenceGrid grid: expected resolution {self.params.xy_resolution_m} m "
                f"(EvidenceGridParams.xy_resolution_m), got {grid.resolution}"
            )
        if not math.isfinite(z_min):
            raise ValueError(f"EvidenceGrid z_min: expected a finite height, got {z_min}")
        if isinstance(max_pending_beams, bool) or not (
            isinstance(max_pending_beams, numbers.Integral) and max_pending_beams >= 0
        ):
            raise ValueError(
                f"EvidenceGrid max_pending_beams: expected a whole number >= 0, got "
                f"{max_pending_beams!r}"
            )
        self.grid = grid
        self.z_ref = float(z_min)
        self.nz = self.params.nz
        self.z_resolution = float(self.params.z_resolution_m)
        self.z_bottom = self.z_ref + self.params.z_range_m[0]
        self.z_top = self.z_bottom + self.nz * self.z_resolution
        shape = (self.nz, *grid.shape)
        self._logodds = np.zeros(shape, dtype=np.float32)
        self._mark = np.zeros(shape, dtype=np.uint8)  # per-scan scratch, zero between calls
        p = self.params
        self._l_hit, self._l_miss, self._l_min, self._l_max = p.l_hit, p.l_miss, p.l_min, p.l_max
        self.max_pending_beams = int(max_pending_beams)
        # Queued scans, oldest first: (origins (1, 3) or (N, 3), endpoints (N, 3), hit
        # (N,)), private copies already checked as insert_rays checks them.
        self._pending: list[tuple[NDArray, NDArray, NDArray]] = []
        self.pending_beams = 0

    @property
    def logodds(self) -> NDArray[np.float32]:
        """Log-odds of every voxel, shape (nz, R, C), every queued scan folded in."""
        if self._pending:
            self.flush()
        return self._logodds

    @classmethod
    def covering(
        cls,
        xy_min: ArrayLike,
        xy_max: ArrayLike,
        params: EvidenceGridParams | None = None,
        z_min: float = 0.0,
    ) -> EvidenceGrid:
        """An empty grid whose cells cover the box at ``params.xy_resolution_m``."""
        p = EvidenceGridParams() if params is None else params
        return cls(GridSpec.covering(xy_min, xy_max, p.xy_resolution_m), p, z_min)

    @property
    def shape(self) -> tuple[int, int, int]:
        """(nz, R, C)."""
        return self._logodds.shape

    def layer_bottoms(self) -> NDArray[np.float64]:
        """World z of the bottom of each layer, m, shape (nz,)."""
        return self.z_bottom + np.arange(self.nz) * self.z_resolution

    # -- update ---------------------------------------------------------------------
    def insert_rays(self, origins: ArrayLike, endpoints: ArrayLike, hit: ArrayLike) -> int:
        """Insert one scan of beams.

        Parameters
        ----------
        origins : array_like of float, shape (N, 3) or (3,)
            Beam origins (the sensor), world ENU m; one (3,) origin serves all beams.
        endpoints : array_like of float, shape (N, 3)
            Where each beam ended: its return, or the point at maximum range for a
            beam that returned nothing.
        hit : array_like of bool, shape (N,)
            Whether each beam returned (its end voxel gets the hit update).

        Returns
        -------
        int
            Number of voxels updated.
        """
        if self._pending:
            self.flush()  # the scans queued before this one go first
        o, e, h = self._checked(origins, endpoints, hit, copy=False)
        if e.shape[0] == 0:
            return 0
        return self._insert(o, e, h)

    def queue_rays(self, origins: ArrayLike, endpoints: ArrayLike, hit: ArrayLike) -> None:
        """Queue one scan of beams, checked now and folded in when the grid is next read.

        Takes what :meth:`insert_rays` takes and refuses the same input with the same
        error, at once; the scan is copied. Queued scans are inserted one by one, in
        order, the first time :attr:`logodds` (or anything reading it) is used, by
        :meth:`insert_rays` or :meth:`flush`, or as soon as more than
        ``max_pending_beams`` beams wait.
        """
        o, e, h = self._checked(origins, endpoints, hit, copy=True)
        if e.shape[0] == 0:
            return
        self._pending.append((o, e, h))
        self.pending_beams += e.shape[0]
        if self.pending_beams > self.max_pending_beams:
            self.flush()

    def flush(self) -> int:
        """Fold every queued scan in, oldest first; returns the voxels updated in all."""
        pending, self._pending, self.pending_beams = self._pending, [], 0
        return sum(self._insert(o, e, h) for o, e, h in pending)

    def _checked(
        self, origins: ArrayLike, endpoints: ArrayLike, hit: ArrayLike, *, copy: bool
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
        """The beams as the kernel takes them (C-contiguous, copies if ``copy``);
        ValueError naming what is wrong."""
        as_array = np.asarray if copy else np.ascontiguousarray  # copy: the kernel copies
        e = as_array(endpoints, dtype=np.float64)
        if e.ndim != 2 or e.shape[1] != 3:
            raise ValueError(f"endpoints: expected shape (N, 3), got {e.shape}")
        n = e.shape[0]
        o = as_array(origins, dtype=np.float64)
        if o.shape == (3,):
            o = o.reshape(1, 3)  # the kernel reads row 0 for every beam
        elif o.shape != (n, 3):
            raise ValueError(f"origins: expected shape ({n}, 3) or (3,), got {o.shape}")
        h = as_array(hit)
        if h.shape != (n,) or h.dtype != np.bool_:
            raise ValueError(f"hit: expected a bool array of shape ({n},), got {h.dtype} {h.shape}")
        if copy and n:
            # One kernel for the copies (a strided view, as insert_scan hands every k-th
            # beam, costs numpy more to copy than the rest of the queueing) and the
            # insertion kernel's own finiteness test, made now so the caller hears of it.
            o, e, h, finite = _copy_checked(o, e, h)
            if not finite:
                raise ValueError(_NOT_FINITE)
        return o, e, h

    def _insert(self, o: NDArray[np.float64], e: NDArray[np.float64], h: NDArray[np.bool_]) -> int:
        updated = _insert_rays_kernel(
            self._logodds.reshape(-1),  # views: the arrays are C-contiguous
            self._mark.reshape(-1),
            self._logodds.shape,
            o,
            e,
            h,
            self.grid.origin[0],
            self.grid.origin[1],
            self.z_bottom,
            self.grid.resolution,
            self.z_resolution,
            self._l_hit,
            self._l_miss,
            self._l_min,
            self._l_max,
        )
        if updated < 0:
            raise ValueError(_NOT_FINITE)
        return int(updated)

    # -- queries --------------------------------------------------------------------
    def probability(self) -> NDArray[np.float64]:
        """Occupancy probability of every voxel, shape (nz, R, C), float64."""
        return 1.0 / (1.0 + np.exp(-self.logodds.astype(np.float64)))

    def occupied(self) -> NDArray[np.bool_]:
        """Voxels whose probability exceeds the occupancy threshold, shape (nz, R, C)."""
        return self.logodds > self.params.l_occupied

    def free(self) -> NDArray[np.bool_]:
        """Voxels observed below the occupancy threshold, shape (nz, R, C)."""
        return self.logodds < self.params.l_occupied

    def known(self) -> NDArray[np.bool_]:
        """Voxels some beam has updated (log-odds not exactly 0), shape (nz, R, C)."""
        return self.logodds != 0

    def occupied_top(self) -> NDArray[np.float64]:
        """World z of the top of the highest occupied voxel per column, m, shape (R, C).

        ``nan`` where a column has no occupied voxel.
        """
        return _column_tops(self.occupied(), self.z_bottom, self.z_resolution)

    def max_occupied_height_near(self, xy: ArrayLike, radius_m: float) -> float:
        """Highest occupied top within a horizontal radius of a point, world z m.

        A column counts if any part of its cell lies within ``radius_m`` of ``xy``
        (conservative, for clearance checks). ``-inf`` if there is none, so that
        ``max(altitude, result + clearance)`` needs no special case.
        """
        c = np.asarray(xy, dtype=float)
        if c.shape != (2,) or not np.all(np.isfinite(c)):
            raise ValueError(f"xy: expected a finite point of shape (2,), got {np.asarray(xy)!r}")
        if not (math.isfinite(radius_m) and radius_m >= 0):
            raise ValueError(f"radius_m: expected a number >= 0, got {radius_m}")
        g = self.grid
        (r0, r1), (c0, c1) = g.world_to_cell(np.stack([c - radius_m, c + radius_m]))
        r0, c0 = max(int(r0), 0), max(int(c0), 0)
        r1, c1 = min(int(r1), g.rows - 1), min(int(c1), g.cols - 1)
        if r0 > r1 or c0 > c1:
            return -math.inf
        window = self.logodds[:, r0 : r1 + 1, c0 : c1 + 1]
        top = _column_tops(
            np.ascontiguousarray(window > self.params.l_occupied),
            self.z_bottom,
            self.z_resolution,
        )
        rr, cc = np.mgrid[r0 : r1 + 1, c0 : c1 + 1]
        centres = g.cell_to_world(rr, cc)
        half = 0.5 * g.resolution
        gap = np.maximum(np.abs(centres - c) - half, 0.0)
        near = (gap[..., 0] ** 2 + gap[..., 1] ** 2 <= radius_m * radius_m) & np.isfinite(top)
        return float(top[near].max()) if near.any() else -math.inf

    def voxel_index(
        self, points: ArrayLike
    ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]:
        """(layer, row, col) of each world point (..., 3) and whether it is inside."""
        p = np.asarray(points, dtype=float)
        if p.shape[-1:] != (3,):
            raise ValueError(f"points: expected shape (..., 3), got {p.shape}")
        rows, cols = self.grid.world_to_cell(p[..., :2])
        k = cell_indices(p[..., 2], self.z_bottom, self.z_resolution)  # nan: outside
        inside = self.grid.contains_cell(rows, cols) & (k >= 0) & (k < self.nz)
        k = np.where(inside, k, 0)
        return k, np.where(inside, rows, 0), np.where(inside, cols, 0), inside

    def probability_at(self, points: ArrayLike) -> NDArray[np.float64]:
        """Occupancy probability at world points (..., 3); ``nan`` outside the grid."""
        k, r, c, inside = self.voxel_index(points)
        lo = self.logodds[k, r, c].astype(np.float64)
        return np.where(inside, 1.0 / (1.0 + np.exp(-lo)), np.nan)

    def is_free(self, points: ArrayLike) -> NDArray[np.bool_] | bool:
        """Whether world points (..., 3) lie in voxels observed free (False outside)."""
        k, r, c, inside = self.voxel_index(points)
        free = inside & (self.logodds[k, r, c] < self.params.l_occupied)
        return bool(free) if free.ndim == 0 else free

    def is_occupied(self, points: ArrayLike) -> NDArray[np.bool_] | bool:
        """Whether world points (..., 3) lie in occupied voxels (False outside)."""
        k, r, c, inside = self.voxel_index(points)
        occ = inside & (self.logodds[k, r, c] > self.params.l_occupied)
        return bool(occ) if occ.ndim == 0 else occ

    def copy(self) -> EvidenceGrid:
        """An independent copy."""
        other = EvidenceGrid(
            self.grid, self.params, self.z_ref, max_pending_beams=self.max_pending_beams
        )
        other._logodds[...] = self.logodds
        return other
