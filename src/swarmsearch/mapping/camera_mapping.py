"""From camera frames and the navigation estimate to map updates: the feature tracker.

The paper's vision-based mapping: "As new video frames become available, image
features are extracted and matched to the expected image location of database points.
The resulting residual is used to update the state vector and covariances of the
database points. Points that converge to within a specified uncertainty are used to
update the evidence grid terrain model" (Johnson et al. 2013). :class:`CameraMapper`
is that loop, on the aircraft: it sees only :class:`~swarmsearch.sensors.readings.CameraFrame`
records (pixels and descriptors) and its own navigation estimate, and keeps a batch of
inverse-depth EKFs (:mod:`swarmsearch.mapping.inverse_depth`). Per frame
(:meth:`CameraMapper.insert_frame`):

1. **Predict** every tracked feature's pixel and innovation covariance ``S`` from the
   camera pose (the navigation estimate and the rigid mount).
2. **Match** in the image: a feature predicted in front of the camera and inside the
   frame looks for the detections carrying its descriptor and takes the one with the
   smallest Mahalanobis distance ``d^2 = nu^T S^-1 nu``, if ``d^2 <= gate_chi2``
   (chi-square, 2 degrees of freedom: 9.21 is the 99% gate). A detection with its
   descriptor outside the gate is an **outlier, rejected** (counted in
   ``outliers_rejected``): a look-alike elsewhere in the image. A detection claimed by
   two features goes to the closer (the other misses this frame).
3. **Update** each matched feature's EKF with its pixel (one independent update each).
4. **Delete** features that fail repeatedly: ``max_consecutive_misses`` frames in view
   without a match, or a match ratio below ``min_match_ratio`` after ``min_attempts``
   frames in view (Davison's rule), or ``max_frames_out_of_view`` frames predicted
   outside the image (the aircraft has flown past them), or a non-finite state.
5. **Switch** a feature to the Euclidean form when its linearity index falls below
   ``linearity_threshold`` (0.1, Civera et al.).
6. **Converge** into the maps: a feature whose position uncertainty, the root of the
   trace of its 3 x 3 position covariance (its RMS 3D error), is at most
   ``converged_sigma_m`` is one measured surface point. It goes into the height map
   (:meth:`HeightMap.insert_points` with the covariance's z variance as the point's
   height variance, so the map weighs it against laser returns by its own accuracy)
   and into the evidence grid (:meth:`EvidenceGrid.insert_rays`, a ray from the
   camera centre to the point with a hit at its end: the line of sight to a feature
   seen now was clear, and the convergence bound keeps the point within about a
   voxel). The feature is then retired. The landmark keeps being detected, and its
   next detection starts a new feature whose estimate rests on later images only, so
   successive estimates of one landmark use disjoint measurements and the height map
   may fuse them as independent ones (inserting the same filter's estimate frame after
   frame would count its images again and again).
7. **Initialise** new features from the detections left unmatched whose descriptor no
   tracked feature carries and no other detection of the frame shares, up to
   ``max_new_per_frame`` and ``max_tracked`` in all. A feature starts from two
   sightings: the same descriptor in the previous frame within ``max_init_motion_px``
   gives the anchor (that frame's camera centre) and the ray (that frame's pixel),
   and this frame's pixel, if it falls inside the gate, is its first EKF update.
   A detection whose descriptor is wrong or new rarely repeats at the same place in
   the next frame, so this keeps most outliers from starting features, which the
   gate could not reject later (a feature born of an outlier is self-consistent).
   The prior on the inverse depth is ``rho0 = 1 / depth_prior_m`` and ``sigma_rho =
   (1 / min_depth_m - rho0) / 2``: the 95% region ``rho0 +- 2 sigma_rho`` spans
   depths from ``min_depth_m`` to infinity (and beyond, as Civera et al. require).

What the camera *observes*: the height map marks a cell observed once its confidence
reaches ``HeightMapParams.observed_confidence`` (by default a height standard
deviation of at most ``confidence_sigma_m`` = 1.016 m). With the default convergence
bound of 1 m every converged point meets it, so the camera observes exactly the cells
into which a converged feature has fallen: cells without texture, or seen only from
too far or with too little parallax for their features to converge, stay unobserved
however long they are in view. That is what a feature-based camera can know: it
cannot tell blank ground it has seen from ground it has not.

This module holds :class:`CameraMapper`, the loop itself. Its parameters
(:class:`CameraMappingParams`) and its log of converged points
(:class:`ConvergedPoints`) are in :mod:`swarmsearch.mapping.camera_records`, the
numba kernels of steps 2 and 4-7 in :mod:`swarmsearch.mapping.tracker_kernels`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

# The tracker's records live in camera_records; re-exported here, their old home.
from swarmsearch.mapping.camera_records import CameraMappingParams, ConvergedPoints
from swarmsearch.mapping.evidence_grid import EvidenceGrid
from swarmsearch.mapping.height_map import HeightMap

# The batch kernels of the EKF: the tracker runs them on its own arrays in place,
# without the public wrappers' checks (it builds the arrays).
from swarmsearch.mapping.inverse_depth_kernels import _predict_kernel, _update_kernel
from swarmsearch.mapping.tracker_kernels import (
    _match_kernel,
    _pair_with_previous,
    _post_update,
    _start_kernel,
)
from swarmsearch.sensors.readings import CameraFrame
from swarmsearch.vehicles.state import State

__all__ = ["CameraMapper", "CameraMappingParams", "ConvergedPoints"]


class CameraMapper:
    """One aircraft's camera mapping: tracked features, their EKFs, and map updates.

    Parameters
    ----------
    height_map : HeightMap or None
        The 2.5D map converged points go into (None: not updated).
    evidence_grid : EvidenceGrid or None
        The 3D evidence grid converged points go into (None: not updated).
    params : CameraMappingParams, optional

    Attributes
    ----------
    frames, features_initialised, features_converged, features_deleted,
    outliers_rejected, updates, switched_to_euclidean : int
        Running counts: frames inserted, features started, converged (and put into the
        maps), deleted without converging, gate rejections, EKF updates, switches to
        the Euclidean form.

    Examples
    --------
    An agent owns one and feeds it every frame, like the laser's ``insert_scan``::

        mapper = CameraMapper(agent.height_map, agent.evidence_grid)
        changed = mapper.insert_frame(frame, estimate)   # height-map cells changed
    """

    def __init__(
        self,
        height_map: HeightMap | None,
        evidence_grid: EvidenceGrid | None = None,
        params: CameraMappingParams | None = None,
    ) -> None:
        self.height_map = height_map
        self.evidence_grid = evidence_grid
        self.params = CameraMappingParams() if params is None else params
        c = self.params.max_tracked
        self._x = np.zeros((c, 6))
        self._P = np.zeros((c, 6, 6))
        self._euclid = np.zeros(c, np.bool_)
        self._alive = np.zeros(c, np.bool_)
        self._desc = np.zeros(c, np.int64)
        self._id = np.full(c, -1, np.int64)
        self._anchor = np.zeros((c, 3))
        self._attempts = np.zeros(c, np.int64)
        self._matches = np.zeros(c, np.int64)
        self._misses = np.zeros(c, np.int64)
        self._out = np.zeros(c, np.int64)
        self._source = np.zeros((c, 2), np.int64)
        self._log: list[tuple] = []
        self._prev: tuple | None = None  # the previous frame, for starting features
        self.frames = 0
        self.features_initialised = 0
        self.features_converged = 0
        self.features_deleted = 0
        self.outliers_rejected = 0
        self.updates = 0
        self.switched_to_euclidean = 0

    # -- queries -------------------------------------------------------------------
    @property
    def n_tracked(self) -> int:
        """Features tracked now."""
        return int(self._alive.sum())

    def inverse_depths(
        self,
    ) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
        """Id, inverse depth from the anchor (1/m) and its standard deviation, per feature.

        For Euclidean features the equivalent ``1 / |p - anchor|`` and its first-order
        standard deviation, so a feature's history is continuous across the switch.
        """
        rows = np.flatnonzero(self._alive)
        rho = self._x[rows, 5].copy()
        sig = np.sqrt(np.maximum(self._P[rows, 5, 5], 0.0))
        eu = self._euclid[rows]
        if eu.any():
            r = rows[eu]
            v = self._x[r, :3] - self._anchor[r]
            d = np.linalg.norm(v, axis=1)
            u = v / d[:, None]
            var_d = np.einsum("ki,kij,kj->k", u, self._P[r, :3, :3], u)
            rho[eu] = 1.0 / d
            sig[eu] = np.sqrt(np.maximum(var_d, 0.0)) / d**2
        return self._id[rows].copy(), rho, sig

    def converged_points(self) -> ConvergedPoints:
        """Every point put into the maps so far (copies)."""
        if not self._log:
            return ConvergedPoints(
                np.zeros(0, np.int64),
                np.zeros(0),
                np.zeros((0, 3)),
                np.zeros((0, 3, 3)),
                np.zeros((0, 2), np.int64),
                np.zeros(0, np.int64),
            )
        cols = list(zip(*self._log, strict=True))
        return ConvergedPoints(
            np.concatenate(cols[0]),
            np.concatenate(cols[1]),
            np.concatenate(cols[2]),
            np.concatenate(cols[3]),
            np.concatenate(cols[4]),
            np.concatenate(cols[5]),
        )

    def stats(self) -> dict[str, int]:
        """The running counts, by name."""
        return {
            "frames": self.frames,
            "features_initialised": self.features_initialised,
            "features_converged": self.features_converged,
            "features_deleted": self.features_deleted,
            "outliers_rejected": self.outliers_rejected,
            "ekf_updates": self.updates,
            "switched_to_euclidean": self.switched_to_euclidean,
            "tracked": self.n_tracked,
        }

    # -- the update -------------------------------------------------------------------
    def insert_frame(self, frame: CameraFrame, estimate: State) -> NDArray[np.int64]:
        """Track one frame's detections and put the converged points into the maps.

        Parameters
        ----------
        frame : CameraFrame
            Pixels and descriptors, with the camera's intrinsics and mount.
        estimate : State
            The navigation estimate at the frame's time.

        Returns
        -------
        ndarray of int64, shape (K,)
            Sorted unique flat indices of the height-map cells that changed (empty
            without a height map): what the agent shares next.
        """
        p = self.params
        pix = np.ascontiguousarray(frame.pixels, dtype=np.float64).reshape(-1, 2)
        desc = np.ascontiguousarray(frame.descriptors, dtype=np.int64).reshape(-1)
        if desc.shape[0] != pix.shape[0]:
            raise ValueError(
                f"CameraFrame: expected one descriptor per pixel, got {desc.shape[0]} "
                f"and {pix.shape[0]}"
            )
        if not (math.isfinite(frame.pixel_sigma) and frame.pixel_sigma > 0):
            raise ValueError(f"CameraFrame.pixel_sigma: expected > 0, got {frame.pixel_sigma}")
        R_wb = estimate.R_world_body
        R_wc = np.ascontiguousarray(R_wb @ np.asarray(frame.R_body_camera, dtype=np.float64))
        R_cw = np.ascontiguousarray(R_wc.T)
        r = estimate.position + R_wb @ np.asarray(frame.origin_body, dtype=np.float64)
        intr = (float(frame.fx), float(frame.fy), float(frame.cx), float(frame.cy))
        s2 = float(frame.pixel_sigma) ** 2
        seq = self.frames
        self.frames += 1

        alive = self._alive
        uv, S, depth = _predict_kernel(self._x, self._P, self._euclid, alive, R_cw, r, *intr, s2)
        d_order = np.argsort(desc, kind="stable")
        in_view, match, rejected, taken = _match_kernel(
            self._desc,
            alive,
            uv,
            S,
            depth,
            float(frame.width_px),
            float(frame.height_px),
            desc[d_order],
            d_order,
            pix,
            float(p.gate_chi2),
        )
        rows = np.flatnonzero(match >= 0)
        if rows.size:
            _update_kernel(
                self._x, self._P, self._euclid, rows, pix[match[rows]], R_cw, r, *intr, s2
            )
        self.updates += int(rows.size)
        self.outliers_rejected += int(rejected.sum())

        n_del, n_sw, c, pts, cov = _post_update(
            self._x,
            self._P,
            self._euclid,
            alive,
            in_view,
            match,
            self._attempts,
            self._matches,
            self._misses,
            self._out,
            r,
            p.max_consecutive_misses,
            float(p.min_match_ratio),
            p.min_attempts,
            p.max_frames_out_of_view,
            float(p.linearity_threshold),
            float(p.converged_sigma_m) ** 2,
        )
        self.features_deleted += n_del
        self.switched_to_euclidean += n_sw
        changed = np.empty(0, dtype=np.int64)
        if c.size:
            changed = self._insert(frame.t, r, pts, cov)
            self._log.append(
                (
                    self._id[c],
                    np.full(c.size, float(frame.t)),
                    pts,
                    cov,
                    self._source[c],
                    self._matches[c],
                )
            )
            self.features_converged += int(c.size)

        # New features.
        self._initialise(pix, desc, taken, R_wc, r, intr, float(frame.pixel_sigma), seq)
        return changed

    def _insert(self, t: float, origin: NDArray, pts: NDArray, cov: NDArray) -> NDArray[np.int64]:
        if self.evidence_grid is not None:
            self.evidence_grid.insert_rays(origin, pts, np.ones(len(pts), dtype=bool))
        if self.height_map is None:
            return np.empty(0, dtype=np.int64)
        return self.height_map.insert_points(pts, np.maximum(cov[:, 2, 2], 0.0), float(t))

    def _initialise(
        self,
        pix: NDArray,
        desc: NDArray,
        taken: NDArray,
        R_wc: NDArray,
        r: NDArray,
        intr: tuple[float, float, float, float],
        sigma_px: float,
        seq: int,
    ) -> None:
        # `taken`: detections whose descriptor a tracked feature carries (matched,
        # rejected or not in view) or that share it with another detection of the frame
        # (ambiguous): neither may start a feature. A feature starts from two sightings
        # (module docstring, step 7): its descriptor in the previous frame, near the
        # same pixel, gives the anchor and the ray; this frame's pixel, inside the
        # gate, is its first update.
        p = self.params
        prev = self._prev
        d_order = np.argsort(desc, kind="stable")
        self._prev = (seq, R_wc, r, desc[d_order], d_order, pix)
        free = np.flatnonzero(~self._alive)
        if prev is None or free.size == 0 or pix.shape[0] == 0:
            return
        cand = np.flatnonzero(~taken)
        before = _pair_with_previous(
            desc[cand], pix[cand], prev[3], prev[4], prev[5], float(p.max_init_motion_px)
        )
        ok = before >= 0
        cand, before = cand[ok], before[ok]
        n_new = min(p.max_new_per_frame, free.size)
        cand, before = cand[:n_new], before[:n_new]
        if cand.size == 0:
            return
        ok, x, P = _start_kernel(
            pix[cand],
            prev[5][before],
            prev[1],
            prev[2],
            np.ascontiguousarray(R_wc.T),
            r,
            *intr,
            sigma_px**2,
            p.rho0,
            p.sigma_rho**2,
            p.anchor_sigma_m**2,
            float(p.gate_chi2),
        )
        k = np.flatnonzero(ok)
        if k.size == 0:
            return
        x, P, cand, before = x[k], P[k], cand[k], before[k]
        self.updates += int(k.size)
        slots = free[: k.size]
        self._x[slots] = x
        self._P[slots] = P
        self._euclid[slots] = False
        self._alive[slots] = True
        self._desc[slots] = desc[cand]
        self._id[slots] = self.features_initialised + np.arange(k.size)
        self._anchor[slots] = prev[2]
        self._attempts[slots] = 1
        self._matches[slots] = 1
        self._misses[slots] = 0
        self._out[slots] = 0
        self._source[slots, 0] = prev[0]
        self._source[slots, 1] = before
        self.features_initialised += int(k.size)
