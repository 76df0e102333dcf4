"""The camera tracker's records: its parameters and the points it has put into the maps.

:class:`CameraMappingParams` holds the parameters of the feature tracker whose loop
:mod:`swarmsearch.mapping.camera_mapping` describes (:class:`CameraMapper`), and
:class:`ConvergedPoints` the log of converged points it returns; the tracker's numba
kernels are in :mod:`swarmsearch.mapping.tracker_kernels`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from swarmsearch.validate import nonnegative, positive, refuse, share, whole

__all__ = ["CameraMappingParams", "ConvergedPoints"]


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
