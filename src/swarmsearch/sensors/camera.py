"""A pinhole camera rigidly mounted on the airframe, looking forward and down.

The paper's second sensing method is a monocular camera (a Prosilica GC1380H on the
GTMax/RMAX, Johnson et al. 2013, "Vision-based Mapping" and Fig. 8) whose feature
points feed an inverse-depth EKF. This module is the camera's geometry: intrinsics,
the rigid mount, the frame rate and the detection noise (:class:`CameraParams`), and
the projection of world points into its image (:class:`Camera`). Which points it sees
is :mod:`swarmsearch.sensors.features`.

Frames
------
* world: local ENU (x east, y north, z up);
* body: FLU (x forward, y left, z up), ``State.R_world_body``; the mount is rigid, so
  the camera turns with the full attitude (positive pitch = nose down), like the laser;
* camera optical frame (the ROS ``_optical`` / OpenCV convention): x right, y down,
  z forward along the optical axis;
* pixels ``(u, v)``: continuous, u to the right along a row, v down along a column;
  the image spans ``[0, W) x [0, H)`` and the principal point is its centre.

Projection of an optical-frame point ``(X, Y, Z)`` with ``Z > 0`` (an ideal pinhole:
the simulated lens has no distortion, as if a real image had been undistorted first)::

    u = cx + fx X / Z,   v = cy + fy Y / Z

Mount: ``R_body_camera = Ry(mount_pitch) @ R_BODY_OPTICAL``, where ``R_BODY_OPTICAL``
points the optical axis along the nose (optical x = body -y, optical y = body -z,
optical z = body x) and the pitch (FLU sense: positive turns the axis down, as the
laser's ``mount_pitch_deg``) tilts it towards the ground.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from swarmsearch.errors import ParameterError
from swarmsearch.geometry.frames import rot_y
from swarmsearch.sensors.readings import CameraFrame
from swarmsearch.vehicles.state import State

__all__ = [
    "R_BODY_OPTICAL",
    "Camera",
    "CameraParams",
    "camera_pose",
    "project_points",
]

R_BODY_OPTICAL = np.array(
    [
        [0.0, 0.0, 1.0],
        [-1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0],
    ]
)
"""Rotation optical -> body FLU of a camera looking along the nose (columns: the
optical x, y, z axes in the body frame: right = -y, down = -z, forward = +x)."""
R_BODY_OPTICAL.setflags(write=False)

# The inverse-depth features' azimuth is undefined for vertical rays (their elevation
# is +-90 deg); a view that stays clear of the nadir keeps the filter away from it.
_MAX_AXIS_DEPRESSION_DEG = 70.0


def _finite(*values: float) -> bool:
    return all(isinstance(v, int | float) and math.isfinite(v) for v in values)


@dataclass(frozen=True)
class CameraParams:
    """Intrinsics, mount, rate and detection noise of the monocular camera.

    Defaults are near the paper's Prosilica GC1380H ("Vision-based Mapping", Fig. 8):
    a 1360 x 1024 pixel sensor at about 20 frames/s; the lens is ours (the paper does
    not name it): 60 deg of horizontal field of view.

    Attributes
    ----------
    width_px, height_px : int
        Image size, pixels (GC1380H: 1360 x 1024).
    hfov_deg : float
        Horizontal field of view, degrees, in (0, 150); square pixels, so the focal
        length is ``fx = fy = (width_px / 2) / tan(hfov / 2)`` (1177.8 px by default)
        and the vertical field of view follows (47.0 deg).
    frame_rate_hz : float
        Frames per second (GC1380H: 20 at full resolution).
    pixel_sigma_px : float
        1-sigma Gaussian noise of a detection's position, per pixel coordinate, pixels
        (1 px, as Civera et al. assume for a corner detector).
    mount_offset_m : tuple of 3 float
        Camera centre in the body FLU frame, metres: under the nose (ours).
    mount_pitch_deg : float
        Downward tilt of the optical axis on its rigid mount, degrees (FLU sense:
        positive = down), in [0, 70]. Default 35 deg: in level flight at the paper's
        22.86 m mapping altitude the image's centre column meets flat ground from
        14 m (bottom edge, 58.5 deg down) to 110 m ahead (top edge, 11.5 deg down),
        the optical axis at 32 m (39 m slant range), so the camera sees the ground
        beneath the next few seconds of flight and the obstacles ahead of it. Capped
        at 70 deg so that the view stays clear of the nadir, where the inverse-depth
        azimuth is undefined.
    """

    width_px: int = 1360
    height_px: int = 1024
    hfov_deg: float = 60.0
    frame_rate_hz: float = 20.0
    pixel_sigma_px: float = 1.0
    mount_offset_m: tuple[float, float, float] = (1.2, 0.0, -0.4)
    mount_pitch_deg: float = 35.0

    def __post_init__(self) -> None:
        for name in ("width_px", "height_px"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 2:
                raise ParameterError(
                    f"CameraParams.{name}: expected a whole number >= 2, got {v!r}"
                )
            object.__setattr__(self, name, int(v))
        if not (_finite(self.hfov_deg) and 0.0 < self.hfov_deg < 150.0):
            raise ParameterError(
                f"CameraParams.hfov_deg: expected a number in (0, 150), got {self.hfov_deg!r}"
            )
        if not (_finite(self.frame_rate_hz) and self.frame_rate_hz > 0):
            raise ParameterError(
                "CameraParams.frame_rate_hz: expected a positive number, "
                f"got {self.frame_rate_hz!r}"
            )
        if not (_finite(self.pixel_sigma_px) and self.pixel_sigma_px > 0):
            raise ParameterError(
                "CameraParams.pixel_sigma_px: expected a positive number, "
                f"got {self.pixel_sigma_px!r}"
            )
        offset = tuple(float(v) for v in self.mount_offset_m)
        if len(offset) != 3 or not _finite(*offset):
            raise ParameterError(
                f"CameraParams.mount_offset_m: expected 3 finite numbers, got {self.mount_offset_m}"
            )
        object.__setattr__(self, "mount_offset_m", offset)
        p = self.mount_pitch_deg
        if not (_finite(p) and 0.0 <= p <= _MAX_AXIS_DEPRESSION_DEG):
            raise ParameterError(
                f"CameraParams.mount_pitch_deg: expected a number in [0, "
                f"{_MAX_AXIS_DEPRESSION_DEG:g}], got {p!r}"
            )

    @property
    def fx(self) -> float:
        """Focal length, pixels.

        >>> round(CameraParams().fx, 1)
        1177.8
        """
        return 0.5 * self.width_px / math.tan(math.radians(0.5 * self.hfov_deg))

    @property
    def fy(self) -> float:
        """Focal length along v, pixels (square pixels: equal to ``fx``)."""
        return self.fx

    @property
    def cx(self) -> float:
        return 0.5 * self.width_px

    @property
    def cy(self) -> float:
        return 0.5 * self.height_px

    @property
    def vfov_deg(self) -> float:
        """Vertical field of view, degrees.

        >>> round(CameraParams().vfov_deg, 1)
        47.0
        """
        return 2.0 * math.degrees(math.atan(0.5 * self.height_px / self.fy))

    @property
    def frame_period_s(self) -> float:
        return 1.0 / self.frame_rate_hz

    @property
    def K(self) -> NDArray[np.float64]:
        """Intrinsic matrix, shape (3, 3)."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


def camera_pose(
    R_world_body: ArrayLike,
    position: ArrayLike,
    R_body_camera: ArrayLike,
    origin_body: ArrayLike,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """World pose of a rigidly mounted camera from the body pose.

    Parameters
    ----------
    R_world_body : array_like of shape (3, 3)
        Body FLU -> world ENU rotation.
    position : array_like of shape (3,)
        Body origin, world ENU metres.
    R_body_camera : array_like of shape (3, 3)
        Optical frame -> body rotation (the mount).
    origin_body : array_like of shape (3,)
        Camera centre in the body frame, metres.

    Returns
    -------
    R_world_camera : ndarray of shape (3, 3)
        Optical frame -> world rotation.
    r_world_camera : ndarray of shape (3,)
        Camera centre, world ENU metres.

    Examples
    --------
    A level aircraft heading east with a camera looking along the nose: the optical
    axis (z) points east, the image's x axis (right) south.

    >>> R, r = camera_pose(np.eye(3), [0.0, 0.0, 10.0], R_BODY_OPTICAL, [1.0, 0.0, 0.0])
    >>> R[:, 2].tolist(), R[:, 0].tolist(), r.tolist()
    ([1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [1.0, 0.0, 10.0])
    """
    Rwb = np.asarray(R_world_body, dtype=np.float64)
    Rwc = Rwb @ np.asarray(R_body_camera, dtype=np.float64)
    r = np.asarray(position, dtype=np.float64) + Rwb @ np.asarray(origin_body, dtype=np.float64)
    return Rwc, r


@njit(cache=True, inline="always")
def _pose_scalars(R_cw, r):
    # The pose read into scalars once, so that the per-point test stays cheap.
    return (
        r[0], r[1], r[2],
        R_cw[0, 0], R_cw[0, 1], R_cw[0, 2],
        R_cw[1, 0], R_cw[1, 1], R_cw[1, 2],
        R_cw[2, 0], R_cw[2, 1], R_cw[2, 2],
    )  # fmt: skip


@njit(cache=True, inline="always")
def _image_point(
    px, py, pz, pose, fx, fy, cx, cy, width, height, min_depth, r2max
):  # pragma: no cover
    # Whether world point (px, py, pz) projects into the image from in front of the
    # camera within sqrt(r2max), and then its pixel (u, v) and distance. The frame test
    # is made before dividing by the depth (-cx Z <= fx X < (W - cx) Z): it keeps the
    # rejection of the many points outside the view cheap. Scalars only (pose is the
    # tuple of _pose_scalars), inlined: no array is passed per point.
    r0, r1, r2, a0, a1, a2, b0, b1, b2, c0, c1, c2 = pose
    dx = px - r0
    dy = py - r1
    dz = pz - r2
    d2 = dx * dx + dy * dy + dz * dz
    Z = c0 * dx + c1 * dy + c2 * dz
    fX = fx * (a0 * dx + a1 * dy + a2 * dz)
    fY = fy * (b0 * dx + b1 * dy + b2 * dz)
    ok = (
        (d2 <= r2max)
        & (Z > min_depth)  # in front of the camera (False for nan)
        & (fX >= -cx * Z)
        & (fX < (width - cx) * Z)
        & (fY >= -cy * Z)
        & (fY < (height - cy) * Z)
    )
    if ok:
        u = cx + fX / Z
        v = cy + fY / Z
        if 0.0 <= u < width and 0.0 <= v < height:  # rounding at the frame's edge
            return True, u, v, math.sqrt(d2)
    return False, 0.0, 0.0, 0.0


@njit(cache=True, inline="always")
def _project_range(
    points, lo, hi, pose, fx, fy, cx, cy, width, height, min_depth, r2max, idx, uv, dist, k
):  # pragma: no cover
    # _image_point over points[lo:hi], the hits appended to idx, uv, dist from row k;
    # returns the new k. Inlined into both projection kernels (no call per range).
    for i in range(lo, hi):
        hit, u, v, d = _image_point(
            points[i, 0], points[i, 1], points[i, 2],
            pose, fx, fy, cx, cy, width, height, min_depth, r2max,
        )  # fmt: skip
        if hit:
            idx[k] = i
            uv[k, 0] = u
            uv[k, 1] = v
            dist[k] = d
            k += 1
    return k


@njit(cache=True)
def _project_kernel(points, R_cw, r, fx, fy, cx, cy, width, height, min_depth, max_range):
    # Indices of the points that project into the image from in front of the camera
    # within max_range (Euclidean distance), their pixels and distances.
    n = points.shape[0]
    idx = np.empty(n, np.int64)
    uv = np.empty((n, 2))
    dist = np.empty(n)
    r2max = max_range * max_range
    pose = _pose_scalars(R_cw, r)
    k = _project_range(
        points, 0, n, pose, fx, fy, cx, cy, width, height, min_depth, r2max, idx, uv, dist, 0
    )
    return idx[:k], uv[:k], dist[:k]


def project_points(
    points: ArrayLike,
    R_world_camera: ArrayLike,
    r_world_camera: ArrayLike,
    params: CameraParams,
    *,
    min_depth_m: float = 0.1,
    max_range_m: float = math.inf,
) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
    """The world points a camera images: in front of it, inside the frame, within range.

    No occlusion test (that needs the scene: :mod:`swarmsearch.sensors.features`).

    Parameters
    ----------
    points : array_like of shape (N, 3), float64
        World ENU points, metres.
    R_world_camera, r_world_camera : array_like of shape (3, 3) and (3,)
        Camera pose (:func:`camera_pose`).
    params : CameraParams
        Intrinsics and image size.
    min_depth_m : float, keyword-only
        Nearest optical-axis depth ``Z`` imaged, metres (> 0): a point at or behind
        the camera plane is never in the image.
    max_range_m : float, keyword-only
        Farthest distance from the camera centre, metres.

    Returns
    -------
    index : ndarray of shape (K,), int64
        Rows of ``points`` in the image, increasing.
    pixels : ndarray of shape (K, 2), float64
        Their noise-free ``(u, v)``, pixels.
    distance : ndarray of shape (K,), float64
        Their distance from the camera centre, metres.

    Examples
    --------
    >>> R, r = camera_pose(np.eye(3), [0.0, 0.0, 0.0], R_BODY_OPTICAL, [0.0, 0.0, 0.0])
    >>> pts = [[10.0, 0.0, 0.0], [-10.0, 0.0, 0.0], [10.0, 1.0, -1.0]]
    >>> i, uv, d = project_points(pts, R, r, CameraParams())
    >>> i.tolist(), uv.round(1).tolist()   # the point behind the camera is not seen
    ([0, 2], [[680.0, 512.0], [562.2, 629.8]])
    """
    pts = np.ascontiguousarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"points: expected shape (N, 3), got {pts.shape}")
    if not (math.isfinite(min_depth_m) and min_depth_m > 0):
        raise ValueError(f"min_depth_m: expected a positive number, got {min_depth_m}")
    if not max_range_m > 0:
        raise ValueError(f"max_range_m: expected a positive number, got {max_range_m}")
    R_cw = np.ascontiguousarray(np.asarray(R_world_camera, dtype=np.float64).T)
    r = np.ascontiguousarray(r_world_camera, dtype=np.float64).reshape(3)
    return _project_kernel(
        pts,
        R_cw,
        r,
        params.fx,
        params.fy,
        params.cx,
        params.cy,
        float(params.width_px),
        float(params.height_px),
        float(min_depth_m),
        float(max_range_m),
    )


class Camera:
    """The mounted camera: its geometry for a given aircraft state.

    Parameters
    ----------
    params : CameraParams, optional

    Attributes
    ----------
    R_body_camera : ndarray of shape (3, 3), read-only
        Optical frame -> body FLU.
    origin_body : ndarray of shape (3,), read-only
        Camera centre in the body frame, metres.

    Examples
    --------
    >>> cam = Camera()
    >>> near, axis, far = cam.ground_distances(22.86)   # the paper's 75 ft
    >>> round(near, 1), round(axis, 1), round(far, 1)
    (13.8, 32.1, 110.3)
    """

    def __init__(self, params: CameraParams | None = None) -> None:
        self.params = CameraParams() if params is None else params
        p = self.params
        R = rot_y(math.radians(p.mount_pitch_deg)) @ R_BODY_OPTICAL
        R.setflags(write=False)
        self.R_body_camera = R
        o = np.array(p.mount_offset_m, dtype=np.float64)
        o.setflags(write=False)
        self.origin_body = o

    def __repr__(self) -> str:
        return f"Camera({self.params!r})"

    def pose(self, state: State) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(R_world_camera (3, 3), camera centre (3,)) for an aircraft state."""
        return camera_pose(state.R_world_body, state.position, self.R_body_camera, self.origin_body)

    def project(
        self, points: ArrayLike, state: State, **kwargs: float
    ) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
        """:func:`project_points` from the camera on an aircraft in ``state``."""
        R, r = self.pose(state)
        return project_points(points, R, r, self.params, **kwargs)

    def pixel_rays(self, pixels: ArrayLike, state: State) -> NDArray[np.float64]:
        """World unit directions of the rays through pixels, shape (N, 3).

        >>> cam = Camera(CameraParams(mount_pitch_deg=0.0))
        >>> cam.pixel_rays([[680.0, 512.0]], State(position=[0.0, 0.0, 10.0])).round(6)
        array([[1., 0., 0.]])
        """
        uv = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
        p = self.params
        h = np.stack(
            [(uv[:, 0] - p.cx) / p.fx, (uv[:, 1] - p.cy) / p.fy, np.ones(len(uv))], axis=-1
        )
        R, _ = self.pose(state)
        d = h @ R.T
        return d / np.linalg.norm(d, axis=1, keepdims=True)

    def frame(self, t: float, pixels: ArrayLike, descriptors: ArrayLike) -> CameraFrame:
        """A :class:`CameraFrame` of detections stamped with this camera's model."""
        p = self.params
        uv = np.ascontiguousarray(pixels, dtype=np.float64).reshape(-1, 2)
        desc = np.ascontiguousarray(descriptors, dtype=np.int64).reshape(-1)
        if desc.shape[0] != uv.shape[0]:
            raise ValueError(
                f"descriptors: expected one per pixel ({uv.shape[0]}), got {desc.shape[0]}"
            )
        return CameraFrame(
            t=float(t),
            pixels=uv,
            descriptors=desc,
            fx=p.fx,
            fy=p.fy,
            cx=p.cx,
            cy=p.cy,
            width_px=p.width_px,
            height_px=p.height_px,
            R_body_camera=self.R_body_camera,
            origin_body=self.origin_body,
            pixel_sigma=p.pixel_sigma_px,
        )

    def view_range_m(self, altitude_m: float) -> float:
        """Horizontal distance ahead at which the optical axis meets flat ground, m.

        The stand-off from which the camera views a ground aimpoint in level flight at
        ``altitude_m`` (the centre of :meth:`ground_distances`).

        >>> round(Camera().view_range_m(22.86), 1)
        32.1
        """
        return float(self.ground_distances(altitude_m)[1])

    def swath_m(self, altitude_m: float) -> float:
        """The ground width across the image at its optical axis, in level flight, m.

        The optical axis meets flat ground :meth:`view_range_m` ahead, at the slant
        distance ``d = hypot(axis, h)`` with ``h`` the camera's height. The
        across-track ground line through that point is perpendicular to the axis, so
        a pinhole's horizontal field of view spans ``2 d tan(hfov / 2)`` of it:
        narrower rows are nearer, wider ones farther, so the axis row is the
        footprint's middle width. (Before release 0.2 the simulation used the
        horizontal distance instead of ``d`` for the lawnmower's lanes, 15 % narrower
        than the sweep bound's swath at the paper's altitude.)

        >>> round(Camera().swath_m(22.86), 1)
        45.2
        """
        axis = self.view_range_m(altitude_m)
        h = altitude_m + float(self.origin_body[2])
        slant = math.hypot(axis, h)
        return 2.0 * slant * math.tan(math.radians(0.5 * self.params.hfov_deg))

    def ground_distances(self, altitude_m: float) -> tuple[float, float, float]:
        """Where the image's centre column meets flat ground in level flight.

        Parameters
        ----------
        altitude_m : float
            Height of the body origin above the ground, metres.

        Returns
        -------
        near_m, axis_m, far_m : float
            Horizontal distance ahead of the camera, metres, of the ground seen at the
            bottom edge, the centre and the top edge of the image (``inf`` where that
            ray does not descend).
        """
        h = altitude_m + self.origin_body[2]
        if not (math.isfinite(altitude_m) and h > 0):
            raise ValueError(f"altitude_m {altitude_m} puts the camera at or below the ground")
        pitch = self.params.mount_pitch_deg
        half = 0.5 * self.params.vfov_deg

        def ahead(depression_deg: float) -> float:
            if depression_deg <= 0:
                return math.inf
            return float(h / math.tan(math.radians(depression_deg)))

        return ahead(pitch + half), ahead(pitch), ahead(pitch - half)
