"""Simulated feature detection: which landmarks a camera finds in a frame, and how well.

Truth side (the simulator's): given the physical landmarks as an array (built by
:func:`swarmsearch.world.landmarks.generate_landmarks`), the truth DSM and the
aircraft's true state, :meth:`FeatureDetector.detect` produces what a corner detector
and descriptor on the aircraft would report, a :class:`~swarmsearch.sensors.readings.CameraFrame`
of pixels and descriptors, plus the truth behind it for evaluation (never for the
agent). Each frame:

1. project every landmark (:func:`~swarmsearch.sensors.camera.project_points`) and
   keep those inside the image, in front of the camera (optical depth above
   ``min_depth_m``: the camera never sees behind itself) and within ``max_range_m``;
2. drop each with probability ``miss_probability`` (the detector misses it);
3. rank the rest by a fixed per-landmark strength (the corner response) within an
   image grid of ``buckets`` cells and keep the strongest ``ceil(max_features /
   n_buckets)`` of each cell that are NOT occluded, so that the detections spread
   over the image (as ORB-SLAM's bucketing does) and a landmark that stays in view
   is found frame after frame (what lets the mapping track it). Occluded means: the
   line of sight from the camera centre to the landmark, cast through the truth DSM
   with :func:`~swarmsearch.sensors.raycast.cast_rays` (the laser's ray casting),
   hits the surface more than ``occlusion_tolerance_m`` before the landmark. The
   tolerance absorbs the raster's snapping of walls (half a 0.5 m cell) for points on
   roof edges and walls; only the strongest candidates of each cell are tested, and
   more as long as a cell is short, so the result is exactly "the strongest visible";
4. add Gaussian pixel noise (``CameraParams.pixel_sigma_px``), dropping the rare
   detection the noise pushes off the image;
5. give each detection its landmark's appearance code, except a share
   ``outlier_share`` of outliers: of those, a share ``wrong_descriptor_share`` carry
   the code of another landmark detected in the same frame (a confusable look-alike),
   the rest a new code never used before (an unrecognisable view);
6. shuffle the detections (their order carries no information).

Codes of landmarks are drawn at construction from ``[0, 2**62)``, all distinct; new
codes from ``[2**62, 2**63)``, so they never collide with a landmark's.

This module holds the detector's parameters (:class:`FeatureParams`), its output
(:class:`Detections`) and the detector (:class:`FeatureDetector`), which drives the
numba kernels of step 1 (the landmark tiles and the projection,
:mod:`swarmsearch.sensors.landmark_tiles`) and of steps 2-5 (misses, bucketing, noise
and descriptors, :mod:`swarmsearch.sensors.detection_kernels`).
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsearch.errors import ParameterError
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.sensors.camera import Camera, CameraParams
from swarmsearch.sensors.detection_kernels import _describe, _top_per_bucket
from swarmsearch.sensors.dsm_bounds import SurfaceBounds, surface_bounds
from swarmsearch.sensors.landmark_tiles import _TILE_M, _project_tiles, _view_box
from swarmsearch.sensors.raycast import cast_rays
from swarmsearch.sensors.readings import CameraFrame
from swarmsearch.vehicles.state import State

__all__ = ["Detections", "FeatureDetector", "FeatureParams"]

_CODE_SPLIT = 2**62  # landmark codes below, new (outlier) codes at or above


@dataclass(frozen=True)
class FeatureParams:
    """The simulated feature detector (see the module docstring).

    Attributes
    ----------
    max_range_m : float
        Farthest landmark detected, metres. Default 150 m: there a pixel of the
        default camera spans 13 cm, and a corner detector's patch (~10 px) about a
        metre and a half of the scene, so farther texture blurs into its surroundings.
    min_depth_m : float
        Nearest optical-axis depth detected, metres (> 0).
    miss_probability : float
        Chance that the detector misses a visible landmark in a frame, in [0, 1).
    max_features : int
        Cap on detections per frame (>= 1); shared evenly over the buckets.
    buckets : tuple of 2 int
        Image grid (columns across u, rows down v) over which the cap is spread.
    outlier_share : float
        Share of detections with a wrong or new descriptor, in [0, 1]. Default 0.1.
    wrong_descriptor_share : float
        Share of the outliers that carry another landmark's code (the rest: a new
        code), in [0, 1].
    occlusion_tolerance_m : float
        A line of sight that meets the surface less than this before the landmark
        still sees it, metres (>= 0).
    """

    max_range_m: float = 150.0
    min_depth_m: float = 1.0
    miss_probability: float = 0.1
    max_features: int = 240
    buckets: tuple[int, int] = (8, 6)
    outlier_share: float = 0.1
    wrong_descriptor_share: float = 0.5
    occlusion_tolerance_m: float = 1.0

    def __post_init__(self) -> None:
        for name in ("max_range_m", "min_depth_m"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ParameterError(f"FeatureParams.{name}: expected a positive number, got {v!r}")
        if not self.min_depth_m < self.max_range_m:
            raise ParameterError(
                f"FeatureParams.min_depth_m: expected a number below max_range_m "
                f"({self.max_range_m}), got {self.min_depth_m}"
            )
        m = self.miss_probability
        if not (isinstance(m, int | float) and 0 <= m < 1):
            raise ParameterError(
                f"FeatureParams.miss_probability: expected a number in [0, 1), got {m!r}"
            )
        for name in ("outlier_share", "wrong_descriptor_share"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and 0 <= v <= 1):
                raise ParameterError(
                    f"FeatureParams.{name}: expected a number in [0, 1], got {v!r}"
                )
        n = self.max_features
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
            raise ParameterError(
                f"FeatureParams.max_features: expected a whole number >= 1, got {n!r}"
            )
        b = tuple(self.buckets)
        if len(b) != 2 or not all(
            isinstance(k, int | np.integer) and not isinstance(k, bool) and k >= 1 for k in b
        ):
            raise ParameterError(
                f"FeatureParams.buckets: expected two whole numbers >= 1, got {b!r}"
            )
        object.__setattr__(self, "buckets", (int(b[0]), int(b[1])))
        tol = self.occlusion_tolerance_m
        if not (isinstance(tol, int | float) and math.isfinite(tol) and tol >= 0):
            raise ParameterError(
                f"FeatureParams.occlusion_tolerance_m: expected a number >= 0, got {tol!r}"
            )

    @property
    def per_bucket(self) -> int:
        """Detections kept per bucket.

        >>> FeatureParams().per_bucket
        5
        """
        return math.ceil(self.max_features / (self.buckets[0] * self.buckets[1]))


@dataclass(frozen=True, eq=False)
class Detections:
    """One frame's detections and the truth behind them.

    Only ``frame`` goes to the aircraft; the rest is for evaluation by the simulator.

    Attributes
    ----------
    frame : CameraFrame
        Pixels and descriptors, as the aircraft receives them.
    landmark : ndarray of shape (M,), int64
        Row of the landmark array each detection is of.
    outlier : ndarray of shape (M,), bool
        Which detections carry a wrong or new descriptor.
    true_pixels : ndarray of shape (M, 2), float64
        Noise-free pixel of each detection.
    visible : int
        Landmarks in the image, in range and in front before misses, bucketing and
        the occlusion test.
    """

    frame: CameraFrame
    landmark: NDArray[np.int64]
    outlier: NDArray[np.bool_]
    true_pixels: NDArray[np.float64]
    visible: int


class FeatureDetector:
    """The camera's feature detector, simulated over a fixed set of landmarks.

    Parameters
    ----------
    landmarks : array_like of shape (N, 3), float64
        World ENU positions of the physical feature points, metres (truth).
    camera : Camera, optional
        The mounted camera (default :class:`Camera` with :class:`CameraParams` defaults).
    params : FeatureParams, optional
    rng : numpy.random.Generator, keyword-only
        Draws each landmark's appearance code and strength, once.

    Examples
    --------
    Two landmarks ahead of and one behind an aircraft at 20 m heading east:

    >>> pts = [[40.0, 0.0, 0.0], [40.0, 5.0, 0.0], [-40.0, 0.0, 0.0]]
    >>> det = FeatureDetector(pts, params=FeatureParams(miss_probability=0.0,
    ...                       outlier_share=0.0), rng=np.random.default_rng(0))
    >>> grid = GridSpec((-100.0, -100.0), 1.0, (200, 200))
    >>> d = det.detect(np.zeros(grid.shape), grid, State(position=[0.0, 0.0, 20.0]), 0.0,
    ...                np.random.default_rng(1))
    >>> sorted(d.landmark.tolist()), d.frame.pixels.shape
    ([0, 1], (2, 2))
    """

    def __init__(
        self,
        landmarks: ArrayLike,
        camera: Camera | None = None,
        params: FeatureParams | None = None,
        *,
        rng: np.random.Generator,
    ) -> None:
        pts = np.ascontiguousarray(landmarks, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"landmarks: expected shape (N, 3), got {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise ValueError("landmarks: expected finite positions")
        pts.setflags(write=False)
        self.landmarks = pts
        self.camera = Camera() if camera is None else camera
        self.params = FeatureParams() if params is None else params
        n = len(pts)
        codes = rng.integers(0, _CODE_SPLIT, size=n, dtype=np.int64)
        while n and len(np.unique(codes)) < n:  # astronomically rare: redraw the repeats
            _, first = np.unique(codes, return_index=True)
            dup = np.ones(n, bool)
            dup[first] = False
            codes[dup] = rng.integers(0, _CODE_SPLIT, size=int(dup.sum()), dtype=np.int64)
        codes.setflags(write=False)
        self.codes = codes
        strength = rng.random(n)
        strength.setflags(write=False)
        self.strength = strength
        # Landmarks sorted into square tiles (row-major), so that a frame projects only
        # the tiles its view can reach; `_order` maps a sorted row to its input row.
        lo = pts[:, :2].min(axis=0) if n else np.zeros(2)
        hi = pts[:, :2].max(axis=0) if n else np.zeros(2)
        self._tile_origin = (float(lo[0]), float(lo[1]))
        self._n_tiles = (
            int((hi[0] - lo[0]) // _TILE_M) + 1,
            int((hi[1] - lo[1]) // _TILE_M) + 1,
        )
        tx = ((pts[:, 0] - lo[0]) // _TILE_M).astype(np.int64)
        ty = ((pts[:, 1] - lo[1]) // _TILE_M).astype(np.int64)
        tile = ty * self._n_tiles[0] + tx
        self._order = np.argsort(tile, kind="stable")
        self._pts = np.ascontiguousarray(pts[self._order])
        self._tile_start = np.searchsorted(
            tile[self._order], np.arange(self._n_tiles[0] * self._n_tiles[1] + 1)
        ).astype(np.int64)
        self._strength = np.ascontiguousarray(strength[self._order])
        self._z_range = (float(pts[:, 2].min()), float(pts[:, 2].max())) if n else (0.0, 0.0)
        self._bounds_cache: tuple[weakref.ref, SurfaceBounds] | None = None

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["_bounds_cache"] = None
        return state

    kind = "camera"

    @property
    def camera_params(self) -> CameraParams:
        return self.camera.params

    def read(self, *args: Any, **kwargs: Any) -> Detections:
        """The :class:`~swarmsearch.sensors.base.Sensor` reading: :meth:`detect`
        (the frame the agent gets, with the truth landmark of each detection)."""
        return self.detect(*args, **kwargs)

    def view_range_m(self, altitude_m: float) -> float:
        """The camera's stand-off (:meth:`Camera.view_range_m`), m."""
        return self.camera.view_range_m(altitude_m)

    def swath_m(self, altitude_m: float) -> float:
        """The camera's swath (:meth:`Camera.swath_m`), m."""
        return self.camera.swath_m(altitude_m)

    def detect(
        self,
        dsm: ArrayLike,
        grid: GridSpec,
        state: State,
        t: float,
        rng: np.random.Generator,
        *,
        outside_height: float = 0.0,
        bounds: SurfaceBounds | None = None,
    ) -> Detections:
        """Detect the landmarks the camera sees from the aircraft's true state.

        Parameters
        ----------
        dsm : array_like of shape (R, C), float64
            Truth surface heights on ``grid``, metres (for the occlusion test).
        grid : GridSpec
            The DSM's grid.
        state : State
            The aircraft's true state (the camera turns with its full attitude).
        t : float
            Frame time stamp, s.
        rng : numpy.random.Generator
            Source of misses, pixel noise, outliers and the shuffle.
        outside_height : float, keyword-only
            Surface height beyond the raster, metres.
        bounds : SurfaceBounds or None, keyword-only
            ``surface_bounds(dsm)`` for a static DSM; ``None``: cached for a read-only
            ``dsm`` (as :mod:`swarmsearch.world` hands out), else recomputed.

        Returns
        -------
        Detections
        """
        p = self.params
        cam = self.camera
        cp = cam.params
        R_wc, r_wc = cam.pose(state)
        # Candidates, as rows of the tile-sorted landmarks (input rows at the end).
        idx, uv, dist = self._project(R_wc, r_wc)
        visible = len(idx)
        # Misses, then the strongest few of each image bucket, strongest first.
        bx, by = p.buckets
        cap = p.per_bucket
        depth = cap + 2  # a little more than the cap, for the occluded ones
        bucket, top, count = _top_per_bucket(
            uv,
            rng.random(visible),
            float(p.miss_probability),
            self._strength[idx],
            float(cp.width_px),
            float(cp.height_px),
            bx,
            by,
            depth,
        )
        if bounds is None:
            bounds = self._cached_bounds(dsm)
        # Occlusion of the strongest few of each bucket.
        cand = top.ravel()
        cand = cand[cand >= 0]  # grouped by bucket, strongest first
        seen = ~self._occluded(
            dsm, grid, r_wc, self._pts[idx[cand]], dist[cand], outside_height, bounds
        )
        picked = cand[seen]
        b_picked = bucket[picked]
        # The first `cap` visible of each bucket.
        first = np.searchsorted(b_picked, b_picked, side="left")
        keep = np.arange(len(picked)) - first < cap
        chosen = [picked[keep]]
        found = np.bincount(b_picked[keep], minlength=bx * by)
        # Buckets left short that have candidates beyond the first few: test the rest
        # of them and take their strongest visible, so that the result is exactly the
        # strongest visible of each bucket.
        short = (found < cap) & (count > depth)
        if short.any():
            untested = bucket >= 0
            untested[cand] = False
            rest = np.flatnonzero(untested & short[np.maximum(bucket, 0)])
            vis = ~self._occluded(
                dsm, grid, r_wc, self._pts[idx[rest]], dist[rest], outside_height, bounds
            )
            rest = rest[vis]
            rest = rest[np.lexsort((-self._strength[idx[rest]], bucket[rest]))]
            b_rest = bucket[rest]
            first = np.searchsorted(b_rest, b_rest, side="left")
            chosen.append(rest[np.arange(len(rest)) - first < cap - found[b_rest]])
        sel = np.concatenate(chosen)
        idx, true_uv = self._order[idx[sel]], uv[sel]  # input rows from here on

        m0 = len(idx)
        keep, noisy, desc, outlier = _describe(
            true_uv,
            self.codes[idx],
            rng.standard_normal((m0, 2)),
            rng.random((3, m0)),
            rng.integers(_CODE_SPLIT, 2**63 - 1, size=m0, dtype=np.int64),
            float(cp.pixel_sigma_px),
            float(cp.width_px),
            float(cp.height_px),
            float(p.outlier_share),
            float(p.wrong_descriptor_share),
        )
        idx, true_uv = idx[keep], true_uv[keep]
        m = len(idx)
        perm = rng.permutation(m)
        frame = cam.frame(t, noisy[perm], desc[perm])
        return Detections(
            frame=frame,
            landmark=idx[perm],
            outlier=outlier[perm],
            true_pixels=true_uv[perm],
            visible=visible,
        )

    def _project(
        self, R_wc: NDArray[np.float64], r_wc: NDArray[np.float64]
    ) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
        """Tile-sorted rows, pixels and distances of the landmarks in the image."""
        p = self.params
        cp = self.camera.params
        w, h = float(cp.width_px), float(cp.height_px)
        box = _view_box(R_wc, r_wc, cp.fx, cp.fy, cp.cx, cp.cy, w, h, p.max_range_m, *self._z_range)
        return _project_tiles(
            self._pts,
            self._tile_start,
            self._tile_origin[0],
            self._tile_origin[1],
            _TILE_M,
            self._n_tiles[0],
            self._n_tiles[1],
            box,
            np.ascontiguousarray(R_wc.T),
            r_wc,
            cp.fx,
            cp.fy,
            cp.cx,
            cp.cy,
            w,
            h,
            p.min_depth_m,
            p.max_range_m,
        )

    def _occluded(
        self,
        dsm: ArrayLike,
        grid: GridSpec,
        origin: NDArray[np.float64],
        points: NDArray[np.float64],
        dist: NDArray[np.float64],
        outside_height: float,
        bounds: SurfaceBounds | None,
    ) -> NDArray[np.bool_]:
        if len(points) == 0:
            return np.zeros(0, dtype=bool)
        d = (points - origin) / dist[:, None]
        tol = self.params.occlusion_tolerance_m
        hit = cast_rays(
            dsm,
            grid,
            origin,
            d,
            float(dist.max()) + tol,
            outside_height=outside_height,
            bounds=bounds,
        )
        return hit < dist - tol  # nan (nothing hit on the way) compares False

    def _cached_bounds(self, dsm: ArrayLike) -> SurfaceBounds | None:
        if not isinstance(dsm, np.ndarray) or dsm.flags.writeable:
            return None
        if self._bounds_cache is not None and self._bounds_cache[0]() is dsm:
            return self._bounds_cache[1]
        b = surface_bounds(dsm)
        self._bounds_cache = (weakref.ref(dsm), b)
        return b
