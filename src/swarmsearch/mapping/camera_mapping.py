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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from swarmsearch.mapping.evidence_grid import EvidenceGrid
from swarmsearch.mapping.height_map import HeightMap

# The batch kernels and per-row helpers of the EKF module: the tracker runs them on
# its own arrays in place, without the public wrappers' checks (it builds the arrays).
from swarmsearch.mapping.inverse_depth import (
    _init_kernel,
    _linearity_row,
    _predict_kernel,
    _switch_row,
    _update_kernel,
    _xyz_cov_row,
)
from swarmsearch.sensors.readings import CameraFrame
from swarmsearch.validate import nonnegative, positive, refuse, share, whole
from swarmsearch.vehicles.state import State

__all__ = ["CameraMapper", "CameraMappingParams", "ConvergedPoints"]


@dataclass(frozen=True)
class CameraMappingParams:
    """The feature tracker's parameters (see the module docstring).

    Attributes
    ----------
    depth_prior_m : float
        Depth of the inverse-depth prior, metres: ``rho0 = 1 / depth_prior_m``. Default
        40 m, the slant range of the default camera's optical axis to flat ground at the
        paper's 75 ft mapping altitude (39 m); aerial depths run from about 15 to 150 m.
    min_depth_m : float
        Nearest depth inside the prior's 95% region, metres; it must be at most half
        of ``depth_prior_m`` so that the region reaches infinity. Default 10 m: the
        nearest roof below an aircraft at 22.86 m over a 13 m building.
    gate_chi2 : float
        Mahalanobis gate on the squared innovation, 2 degrees of freedom (9.21: 99%).
    max_tracked : int
        Features tracked at once.
    max_new_per_frame : int
        Features initialised per frame at most.
    max_consecutive_misses : int
        Frames in view without a match before a feature is deleted.
    min_match_ratio, min_attempts : float, int
        A feature matched in fewer than ``min_match_ratio`` of its frames in view,
        after at least ``min_attempts`` of them, is deleted.
    max_frames_out_of_view : int
        Consecutive frames predicted outside the image before a feature is dropped.
    max_init_motion_px : float
        A feature starts from two sightings in consecutive frames at most this many
        pixels apart. Default 60 px: twice the image motion of the nearest ground at
        the paper's 20 ft/s (about 20 px per frame at 14 m) or of a 30 deg/s turn
        (31 px per frame at 20 frames/s).
    linearity_threshold : float
        Linearity index below which a feature switches to the Euclidean form (0.1).
    converged_sigma_m : float
        A feature is converged when the root of the trace of its position covariance
        is at most this, metres. Default 1 m: under the height map's observed bound
        (1.016 m), so every converged point marks its cell observed, and a third of a
        10 ft map cell.
    anchor_sigma_m : float
        1-sigma error of the navigation position used as the anchor, metres. Default 0:
        the simulator's navigation estimate is the true state (DGPS-grade).
    """

    depth_prior_m: float = 40.0
    min_depth_m: float = 10.0
    gate_chi2: float = 9.21
    max_tracked: int = 300
    max_new_per_frame: int = 60
    max_consecutive_misses: int = 5
    min_match_ratio: float = 0.5
    min_attempts: int = 10
    max_frames_out_of_view: int = 5
    max_init_motion_px: float = 60.0
    linearity_threshold: float = 0.1
    converged_sigma_m: float = 1.0
    anchor_sigma_m: float = 0.0

    def __post_init__(self) -> None:
        positive(
            self,
            "depth_prior_m",
            "min_depth_m",
            "gate_chi2",
            "converged_sigma_m",
            "max_init_motion_px",
        )
        if self.min_depth_m > 0.5 * self.depth_prior_m:
            refuse(
                self,
                "min_depth_m",
                f"expected at most half of depth_prior_m ({self.depth_prior_m}) so that the "
                f"prior's 95% region reaches infinity, got {self.min_depth_m}",
            )
        for name in (
            "max_tracked",
            "max_new_per_frame",
            "max_consecutive_misses",
            "min_attempts",
            "max_frames_out_of_view",
        ):
            whole(self, name, minimum=1)
        share(self, "min_match_ratio")
        nonnegative(self, "linearity_threshold", "anchor_sigma_m")

    @property
    def rho0(self) -> float:
        """Inverse-depth prior, 1/m.

        >>> CameraMappingParams().rho0
        0.025
        """
        return 1.0 / self.depth_prior_m

    @property
    def sigma_rho(self) -> float:
        """Inverse-depth prior standard deviation, 1/m.

        >>> round(CameraMappingParams().sigma_rho, 6)
        0.0375
        """
        return 0.5 * (1.0 / self.min_depth_m - self.rho0)


@dataclass(frozen=True, eq=False)
class ConvergedPoints:
    """The points a tracker has put into the maps, in the order it did.

    Attributes
    ----------
    feature_id : ndarray of shape (K,), int64
        The tracker's id of the feature (ids count up from 0 as features start).
    t : ndarray of shape (K,), float64
        Time of the frame in which it converged, s.
    position : ndarray of shape (K, 3), float64
        Estimated world ENU point, metres.
    covariance : ndarray of shape (K, 3, 3), float64
        Its covariance, m^2.
    source : ndarray of shape (K, 2), int64
        (frame number, detection index) the feature was initialised from: frames are
        numbered from 0 in the order :meth:`CameraMapper.insert_frame` received them.
    matches : ndarray of shape (K,), int64
        Updates the feature received.
    """

    feature_id: NDArray[np.int64]
    t: NDArray[np.float64]
    position: NDArray[np.float64]
    covariance: NDArray[np.float64]
    source: NDArray[np.int64]
    matches: NDArray[np.int64]

    def __len__(self) -> int:
        return int(self.feature_id.shape[0])


@njit(cache=True)
def _match_kernel(
    desc, alive, uv, S, depth, width, height, det_desc_sorted, det_order, det_uv, gate
):
    # Which features are in view (alive, predicted in front of the camera and inside
    # the image). For each feature in view, the detection with its descriptor nearest in
    # Mahalanobis distance, if inside the gate (-1 otherwise); whether a detection with
    # its descriptor lay outside the gate (rejected); and each match's d^2. A detection
    # claimed twice goes to the smaller d^2. Also, per detection, whether a live
    # feature carries its descriptor or another detection of the frame shares it
    # (either way it may not start a feature).
    n = desc.shape[0]
    m = det_desc_sorted.shape[0]
    in_view = np.zeros(n, np.bool_)
    for i in range(n):
        in_view[i] = (
            alive[i] and depth[i] > 0.0 and 0.0 <= uv[i, 0] < width and 0.0 <= uv[i, 1] < height
        )
    match = np.full(n, -1, np.int64)
    rejected = np.zeros(n, np.bool_)
    d2 = np.full(n, np.inf)
    taken = np.zeros(det_uv.shape[0], np.bool_)
    for j in range(1, m):
        if det_desc_sorted[j] == det_desc_sorted[j - 1]:
            taken[det_order[j]] = True
            taken[det_order[j - 1]] = True
    for i in range(n):
        if not alive[i]:
            continue
        j = np.searchsorted(det_desc_sorted, desc[i])
        if j >= m or det_desc_sorted[j] != desc[i]:
            continue
        if not in_view[i]:
            while j < m and det_desc_sorted[j] == desc[i]:
                taken[det_order[j]] = True
                j += 1
            continue
        s00, s01, s11 = S[i, 0, 0], S[i, 0, 1], S[i, 1, 1]
        det = s00 * s11 - s01 * s01
        best = -1
        bd = np.inf
        while j < m and det_desc_sorted[j] == desc[i]:
            k = det_order[j]
            taken[k] = True
            n0 = det_uv[k, 0] - uv[i, 0]
            n1 = det_uv[k, 1] - uv[i, 1]
            q = (s11 * n0 * n0 - 2.0 * s01 * n0 * n1 + s00 * n1 * n1) / det
            if q < bd:
                bd = q
                best = k
            j += 1
        if bd <= gate:
            match[i] = best
            d2[i] = bd
        else:
            rejected[i] = True
    owner = np.full(det_uv.shape[0], -1, np.int64)
    for i in range(n):
        k = match[i]
        if k < 0:
            continue
        o = owner[k]
        if o < 0:
            owner[k] = i
        elif d2[i] < d2[o]:
            match[o] = -1
            owner[k] = i
        else:
            match[i] = -1
    return in_view, match, rejected, taken


@njit(cache=True)
def _pair_with_previous(desc, pix, prev_desc_sorted, prev_order, prev_pix, max_motion):
    # For each detection, the previous frame's detection with the same descriptor
    # within max_motion pixels, or -1 (none, too far, or the code there twice).
    n = desc.shape[0]
    m = prev_desc_sorted.shape[0]
    out = np.full(n, -1, np.int64)
    lim2 = max_motion * max_motion
    for i in range(n):
        j = np.searchsorted(prev_desc_sorted, desc[i])
        if j >= m or prev_desc_sorted[j] != desc[i]:
            continue
        if j + 1 < m and prev_desc_sorted[j + 1] == desc[i]:
            continue
        k = prev_order[j]
        du = pix[i, 0] - prev_pix[k, 0]
        dv = pix[i, 1] - prev_pix[k, 1]
        if du * du + dv * dv <= lim2:
            out[i] = k
    return out


@njit(cache=True)
def _start_kernel(
    pix, pix_before, R_wc_before, r_before, R_cw, r, fx, fy, cx, cy, s2, rho0, s2_rho, s2_anchor,
    gate,
):  # fmt: skip
    # New features from pairs of sightings: initialised from the earlier pixel and pose,
    # then, if the later pixel is inside the gate, updated with it. Returns which were
    # kept and the states and covariances of all.
    x, P = _init_kernel(
        pix_before, R_wc_before, r_before, fx, fy, cx, cy, s2, rho0, s2_rho, s2_anchor
    )
    n = x.shape[0]
    euclid = np.zeros(n, np.bool_)
    uv, S, depth = _predict_kernel(x, P, euclid, np.ones(n, np.bool_), R_cw, r, fx, fy, cx, cy, s2)
    ok = np.zeros(n, np.bool_)
    for i in range(n):
        s00, s01, s11 = S[i, 0, 0], S[i, 0, 1], S[i, 1, 1]
        det = s00 * s11 - s01 * s01
        n0 = pix[i, 0] - uv[i, 0]
        n1 = pix[i, 1] - uv[i, 1]
        d2 = (s11 * n0 * n0 - 2.0 * s01 * n0 * n1 + s00 * n1 * n1) / det
        ok[i] = depth[i] > 0.0 and d2 <= gate
    rows = np.flatnonzero(ok)
    _update_kernel(x, P, euclid, rows, pix[rows], R_cw, r, fx, fy, cx, cy, s2)
    return ok, x, P


@njit(cache=True)
def _post_update(
    x, P, euclid, alive, in_view, match, attempts, matches, misses, out, r,
    max_miss, min_ratio, min_attempts, max_out, lin_threshold, bound2,
):  # fmt: skip
    # Per feature, after the EKF updates (in place): counts, deletion, the linearity
    # switch and the convergence test. Returns the number deleted and switched, and the
    # converged rows with their points and covariances (they are retired).
    n = x.shape[0]
    J = np.empty((3, 6))
    JP = np.empty((3, 6))
    p = np.empty(3)
    C = np.empty((3, 3))
    conv = np.empty(n, np.int64)
    pts = np.empty((n, 3))
    cov = np.empty((n, 3, 3))
    n_conv = 0
    n_del = 0
    n_sw = 0
    for i in range(n):
        if not alive[i]:
            continue
        hit = match[i] >= 0
        if in_view[i]:
            attempts[i] += 1
            out[i] = 0
            misses[i] = 0 if hit else misses[i] + 1
        else:
            out[i] += 1
        if hit:
            matches[i] += 1
        finite = True
        for a in range(6):
            finite &= math.isfinite(x[i, a])
        if (
            misses[i] >= max_miss
            or (attempts[i] >= min_attempts and matches[i] < min_ratio * attempts[i])
            or out[i] >= max_out
            or not finite
        ):
            alive[i] = False
            n_del += 1
            continue
        if not hit:
            continue
        if not euclid[i] and _linearity_row(x[i], P[i], r) < lin_threshold:
            _switch_row(x[i], P[i], J, JP, p, C)
            euclid[i] = True
            n_sw += 1
        if _xyz_cov_row(x[i], P[i], euclid[i], J, JP, p, C):
            if C[0, 0] + C[1, 1] + C[2, 2] <= bound2:
                conv[n_conv] = i
                pts[n_conv] = p
                cov[n_conv] = C
                n_conv += 1
                alive[i] = False
    return n_del, n_sw, conv[:n_conv], pts[:n_conv], cov[:n_conv]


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
