"""A batch of independent inverse-depth EKFs: the paper's feature-point filter.

The paper's vision-based mapping keeps "a database of 3D point locations and
associated covariances" updated by an extended Kalman filter, each point
parameterised "with an anchor point in space (the location of the vehicle when the
point was initialized) and the azimuth, elevation and inverse depth to the feature
location" (Johnson et al. 2013, after Civera, Davison and Montiel, IEEE T-RO 24(5),
2008). Here the camera's pose comes from the aircraft's navigation estimate, not from
the filter, so the features are mutually independent given the pose and each one is
its own small EKF. They are run together: every function takes the whole batch as
arrays and the work per feature is a numba loop (no Python object per feature).

State of a feature (one row of ``x``, shape (6,), with its 6 x 6 covariance):

* inverse depth (``euclidean = False``): ``(x0, y0, z0, theta, phi, rho)``. The
  anchor ``(x0, y0, z0)`` is the camera centre when the feature was first seen, world
  ENU metres; ``theta`` the azimuth of the ray, radians counterclockwise from east
  (x) about z; ``phi`` its elevation, radians above the horizontal (negative: the ray
  descends); ``rho`` the inverse of the distance along the ray, 1/m. The ray's
  direction and the point are::

      m(theta, phi) = (cos phi cos theta, cos phi sin theta, sin phi)     (world ENU)
      p = (x0, y0, z0) + m / rho

  Civera et al. write ``m = (cos phi sin theta, -sin phi, cos phi cos theta)``
  because their world frame is a camera frame (z forward, y down); ours is ENU z up,
  so azimuth and elevation are the usual geographic ones. The azimuth is undefined
  for a vertical ray (``phi = +-90 deg``); the camera's mount keeps its view clear of
  the nadir (:class:`~swarmsearch.sensors.camera.CameraParams`).
* Euclidean (``euclidean = True``): ``(x, y, z, 0, 0, 0)``, the point itself in world
  ENU metres, with the covariance in the top-left 3 x 3 block and zeros elsewhere.

Measurement of a feature in an image taken from camera centre ``r`` (world) with
rotation ``R_cw`` (world -> optical frame: x right, y down, z forward)::

    h_c = R_cw (rho ((x0, y0, z0) - r) + m(theta, phi))     inverse depth
    h_c = R_cw (p - r)                                       Euclidean
    (u, v) = (cx + fx h_x / h_z, cy + fy h_y / h_z)

``h_c`` of the inverse-depth form is the optical-frame point scaled by ``rho``, which
the projection ignores; it stays finite for a point at infinity (``rho = 0``). The
pixel noise is white, ``sigma_px`` per coordinate. The Jacobians below are analytic
(the tests check them against finite differences, as Civera's MATLAB code does).

Initialisation from a pixel (Civera et al., Sec. III-C): the ray through the pixel
``h_w = R_wc ((u - cx) / fx, (v - cy) / fy, 1)`` gives
``theta = atan2(h_wy, h_wx)``, ``phi = atan2(h_wz, hypot(h_wx, h_wy))``; the
anchor is the camera centre; the inverse depth starts at a prior ``rho0`` with a
standard deviation ``sigma_rho`` whose 95% region ``rho0 +- 2 sigma_rho`` includes
0, i.e. reaches infinity. The angles' covariance is the pixel noise through the
Jacobian of ``(theta, phi)`` with respect to ``(u, v)``.

Linearity index (Civera et al., Sec. IV): ``L = 4 sigma_d |cos alpha| / d`` with
``sigma_d = sigma_rho / rho^2``, ``d`` the distance from the current camera to the
point and ``alpha`` the angle between the ray ``m`` and the current line of sight;
below 0.1 the Euclidean form is as linear as the inverse-depth one, and the feature
switches to it (:func:`switch_to_euclidean`: the point and its first-order
covariance are unchanged, only their coordinates are).

The features are static, so the EKF has no prediction step: an update per image.
The covariance update is Joseph's form ``(I - K H) P (I - K H)^T + K R K^T``, which
stays symmetric and positive semi-definite in floating point.

This module holds the public functions on arrays, which check their input; the numba
kernels they call (per-feature rows and batch loops) are in
:mod:`swarmsearch.mapping.inverse_depth_kernels`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsearch.mapping.inverse_depth_kernels import (
    _init_kernel,
    _linearity_kernel,
    _measure_py,
    _predict_kernel,
    _switch_kernel,
    _to_xyz_kernel,
    _update_kernel,
)

__all__ = [
    "direction",
    "ekf_update",
    "init_features",
    "linearity_index",
    "measurement_jacobian",
    "predict_measurements",
    "switch_to_euclidean",
    "to_euclidean",
]


def direction(theta: ArrayLike, phi: ArrayLike) -> NDArray[np.float64]:
    """Unit ray ``m(theta, phi)`` in world ENU, shape ``(..., 3)``.

    >>> direction(0.0, 0.0).tolist(), direction(np.pi / 2, 0.0).round(12).tolist()
    ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    """
    t = np.asarray(theta, dtype=np.float64)
    p = np.asarray(phi, dtype=np.float64)
    cp = np.cos(p)
    return np.stack([cp * np.cos(t), cp * np.sin(t), np.sin(p)], axis=-1)


# ---------------------------------------------------------------------------------------
# Public functions on arrays
# ---------------------------------------------------------------------------------------
def _batch(x: ArrayLike, P: ArrayLike, euclidean: ArrayLike):
    xa = np.asarray(x, dtype=np.float64)
    Pa = np.asarray(P, dtype=np.float64)
    ea = np.asarray(euclidean, dtype=np.bool_)
    n = xa.shape[0] if xa.ndim == 2 else -1
    if xa.ndim != 2 or xa.shape[1] != 6:
        raise ValueError(f"x: expected shape (N, 6), got {xa.shape}")
    if Pa.shape != (n, 6, 6):
        raise ValueError(f"P: expected shape ({n}, 6, 6), got {Pa.shape}")
    if ea.shape != (n,):
        raise ValueError(f"euclidean: expected shape ({n},), got {ea.shape}")
    return xa, Pa, ea


def _pose(R_world_camera: ArrayLike, r_world_camera: ArrayLike):
    R = np.asarray(R_world_camera, dtype=np.float64)
    r = np.ascontiguousarray(r_world_camera, dtype=np.float64)
    if R.shape != (3, 3) or r.shape != (3,):
        raise ValueError(
            f"camera pose: expected R_world_camera (3, 3) and r_world_camera (3,), "
            f"got {R.shape} and {r.shape}"
        )
    return R, r


def init_features(
    pixels: ArrayLike,
    R_world_camera: ArrayLike,
    r_world_camera: ArrayLike,
    intrinsics: tuple[float, float, float, float],
    *,
    sigma_px: float,
    rho0: float,
    sigma_rho: float,
    anchor_sigma_m: float = 0.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Inverse-depth features initialised from pixels (see the module docstring).

    Parameters
    ----------
    pixels : array_like of shape (K, 2)
        Measured ``(u, v)``, pixels.
    R_world_camera, r_world_camera : array_like of shape (3, 3) and (3,)
        Camera pose: optical -> world rotation and camera centre (world ENU, m).
    intrinsics : tuple (fx, fy, cx, cy)
        Pinhole intrinsics, pixels.
    sigma_px : float, keyword-only
        1-sigma pixel noise, pixels (> 0).
    rho0, sigma_rho : float, keyword-only
        Inverse-depth prior and its standard deviation, 1/m (``sigma_rho > 0``).
    anchor_sigma_m : float, keyword-only
        1-sigma uncertainty of the anchor (the navigation estimate's position), m.

    Returns
    -------
    x : ndarray of shape (K, 6)
        ``(x0, y0, z0, theta, phi, rho)`` per feature.
    P : ndarray of shape (K, 6, 6)
        Their covariances.

    Examples
    --------
    The principal point of a camera looking east from 10 m up:

    >>> R = np.array([[0.0, 0, 1], [-1, 0, 0], [0, -1, 0]])
    >>> x, P = init_features([[680.0, 512.0]], R, [0.0, 0.0, 10.0], (1000, 1000, 680, 512),
    ...                      sigma_px=1.0, rho0=0.025, sigma_rho=0.0375)
    >>> x.round(4).tolist()
    [[0.0, 0.0, 10.0, 0.0, 0.0, 0.025]]
    >>> np.sqrt(np.diag(P[0]))[3:].round(4).tolist()   # 1 px at f = 1000 px: 1 mrad
    [0.001, 0.001, 0.0375]
    """
    uv = np.ascontiguousarray(pixels, dtype=np.float64).reshape(-1, 2)
    R, r = _pose(R_world_camera, r_world_camera)
    fx, fy, cx, cy = (float(v) for v in intrinsics)
    if not (sigma_px > 0 and sigma_rho > 0 and anchor_sigma_m >= 0 and math.isfinite(rho0)):
        raise ValueError(
            "init_features: expected sigma_px > 0, sigma_rho > 0, anchor_sigma_m >= 0 "
            f"and a finite rho0, got {sigma_px}, {sigma_rho}, {anchor_sigma_m}, {rho0}"
        )
    return _init_kernel(
        uv,
        np.ascontiguousarray(R),
        r,
        fx,
        fy,
        cx,
        cy,
        float(sigma_px) ** 2,
        float(rho0),
        float(sigma_rho) ** 2,
        float(anchor_sigma_m) ** 2,
    )


def measurement_jacobian(
    x: ArrayLike,
    euclidean: ArrayLike,
    R_world_camera: ArrayLike,
    r_world_camera: ArrayLike,
    intrinsics: tuple[float, float, float, float],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Predicted pixels and their analytic Jacobians with respect to the state.

    Parameters
    ----------
    x : array_like of shape (N, 6)
        Feature states (inverse-depth or Euclidean rows).
    euclidean : array_like of shape (N,), bool
        Which rows are Euclidean.
    R_world_camera, r_world_camera : array_like of shape (3, 3) and (3,)
        Camera pose.
    intrinsics : tuple (fx, fy, cx, cy)

    Returns
    -------
    uv : ndarray of shape (N, 2)
        Predicted ``(u, v)``, pixels.
    H : ndarray of shape (N, 2, 6)
        ``d(u, v) / dx``; the last three columns are 0 for Euclidean rows.
    depth : ndarray of shape (N,)
        Optical depth of the prediction (> 0: in front of the camera); for
        inverse-depth rows scaled by ``rho``.
    """
    xa = np.ascontiguousarray(x, dtype=np.float64)
    ea = np.ascontiguousarray(euclidean, dtype=np.bool_)
    R, r = _pose(R_world_camera, r_world_camera)
    R_cw = np.ascontiguousarray(R.T)
    fx, fy, cx, cy = (float(v) for v in intrinsics)
    n = xa.shape[0]
    uv = np.empty((n, 2))
    H = np.empty((n, 2, 6))
    depth = np.empty(n)
    for i in range(n):
        depth[i] = _measure_py(xa[i], bool(ea[i]), R_cw, r, fx, fy, cx, cy, uv[i], H[i])
    return uv, H, depth


def predict_measurements(
    x: ArrayLike,
    P: ArrayLike,
    euclidean: ArrayLike,
    R_world_camera: ArrayLike,
    r_world_camera: ArrayLike,
    intrinsics: tuple[float, float, float, float],
    *,
    sigma_px: float,
    active: ArrayLike | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Predicted pixel, innovation covariance and depth of every feature.

    Parameters
    ----------
    x, P, euclidean : arrays of shape (N, 6), (N, 6, 6), (N,)
        The batch.
    R_world_camera, r_world_camera : array_like of shape (3, 3) and (3,)
        Camera pose.
    intrinsics : tuple (fx, fy, cx, cy)
    sigma_px : float, keyword-only
        1-sigma pixel noise, pixels.
    active : array_like of shape (N,), bool, optional
        Rows to predict (others get nan); all by default.

    Returns
    -------
    uv : ndarray of shape (N, 2)
        Predicted ``(u, v)``, pixels (nan for inactive rows).
    S : ndarray of shape (N, 2, 2)
        Innovation covariance ``H P H^T + sigma_px^2 I``, pixels^2.
    depth : ndarray of shape (N,)
        Optical depth of the prediction: > 0 in front of the camera (a prediction
        with depth <= 0 is not in the image, whatever its ``uv``).
    """
    xa, Pa, ea = _batch(x, P, euclidean)
    R, r = _pose(R_world_camera, r_world_camera)
    act = np.ones(len(xa), np.bool_) if active is None else np.asarray(active, np.bool_)
    fx, fy, cx, cy = (float(v) for v in intrinsics)
    return _predict_kernel(
        xa, Pa, ea, act, np.ascontiguousarray(R.T), r, fx, fy, cx, cy, float(sigma_px) ** 2
    )


def ekf_update(
    x: NDArray[np.float64],
    P: NDArray[np.float64],
    euclidean: NDArray[np.bool_],
    rows: ArrayLike,
    pixels: ArrayLike,
    R_world_camera: ArrayLike,
    r_world_camera: ArrayLike,
    intrinsics: tuple[float, float, float, float],
    *,
    sigma_px: float,
) -> NDArray[np.float64]:
    """EKF update of features ``rows`` with their measured pixels, in place.

    Parameters
    ----------
    x, P, euclidean : ndarray of shape (N, 6), (N, 6, 6), (N,)
        The batch, float64 / bool, C-contiguous; ``x`` and ``P`` are updated in place.
    rows : array_like of int, shape (K,)
        Which features were measured (distinct).
    pixels : array_like of shape (K, 2)
        Their measured ``(u, v)``, pixels.
    R_world_camera, r_world_camera : array_like of shape (3, 3) and (3,)
        Camera pose of the image.
    intrinsics : tuple (fx, fy, cx, cy)
    sigma_px : float, keyword-only
        1-sigma pixel noise, pixels.

    Returns
    -------
    ndarray of shape (K,)
        Squared Mahalanobis distance of each innovation before its update.
    """
    for name, a, dt in (("x", x, np.float64), ("P", P, np.float64), ("euclidean", euclidean, bool)):
        if not (isinstance(a, np.ndarray) and a.dtype == dt and a.flags.c_contiguous):
            raise ValueError(f"{name}: expected a C-contiguous {np.dtype(dt).name} array")
    _batch(x, P, euclidean)
    rr = np.ascontiguousarray(rows, dtype=np.int64).reshape(-1)
    z = np.ascontiguousarray(pixels, dtype=np.float64).reshape(-1, 2)
    if z.shape[0] != rr.shape[0]:
        raise ValueError(f"pixels: expected one per row ({rr.shape[0]}), got {z.shape[0]}")
    R, r = _pose(R_world_camera, r_world_camera)
    fx, fy, cx, cy = (float(v) for v in intrinsics)
    return _update_kernel(
        x, P, euclidean, rr, z, np.ascontiguousarray(R.T), r, fx, fy, cx, cy, float(sigma_px) ** 2
    )


def to_euclidean(
    x: ArrayLike, P: ArrayLike, euclidean: ArrayLike, *, active: ArrayLike | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """World points and their 3 x 3 covariances (first order) of every feature.

    Rows with ``rho <= 0`` (at or beyond infinity) and inactive rows get nan.

    Returns
    -------
    points : ndarray of shape (N, 3)
        World ENU, metres.
    cov : ndarray of shape (N, 3, 3)
        ``J P J^T``, m^2, with ``J = dp/dx``.

    Examples
    --------
    A feature 40 m east of its anchor, its direction known to 1 mrad and its inverse
    depth to 1e-4 /m (0.16 m in depth at 40 m):

    >>> x = np.array([[0.0, 0.0, 10.0, 0.0, 0.0, 1 / 40]])
    >>> P = np.diag([0, 0, 0, 1e-6, 1e-6, 1e-8])[None]
    >>> p, C = to_euclidean(x, P, [False])
    >>> p.round(6).tolist(), np.sqrt(np.diag(C[0])).round(3).tolist()
    ([[40.0, 0.0, 10.0]], [0.16, 0.04, 0.04])
    """
    xa, Pa, ea = _batch(x, P, euclidean)
    act = np.ones(len(xa), np.bool_) if active is None else np.asarray(active, np.bool_)
    return _to_xyz_kernel(np.ascontiguousarray(xa), np.ascontiguousarray(Pa), ea, act)


def linearity_index(
    x: ArrayLike,
    P: ArrayLike,
    euclidean: ArrayLike,
    r_world_camera: ArrayLike,
    *,
    active: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Civera's linearity index ``L = 4 sigma_d |cos alpha| / d`` of each feature.

    ``inf`` for Euclidean, inactive and ``rho <= 0`` rows.

    Examples
    --------
    >>> x = np.array([[0.0, 0.0, 10.0, 0.0, 0.0, 1 / 40]])
    >>> P = np.diag([0, 0, 0, 1e-6, 1e-6, 1e-8])[None]
    >>> round(float(linearity_index(x, P, [False], [0.0, 0.0, 10.0])[0]), 4)  # 4 * 0.16 / 40
    0.016
    """
    xa, Pa, ea = _batch(x, P, euclidean)
    r = np.ascontiguousarray(r_world_camera, dtype=np.float64).reshape(3)
    act = np.ones(len(xa), np.bool_) if active is None else np.asarray(active, np.bool_)
    return _linearity_kernel(np.ascontiguousarray(xa), np.ascontiguousarray(Pa), ea, act, r)


def switch_to_euclidean(
    x: NDArray[np.float64], P: NDArray[np.float64], euclidean: NDArray[np.bool_], rows: ArrayLike
) -> None:
    """Convert inverse-depth features ``rows`` to the Euclidean form, in place.

    The point ``a + m / rho`` and its covariance ``J P J^T`` replace the six
    parameters; Euclidean rows and rows with ``rho <= 0`` are left as they are.
    """
    for name, a, dt in (("x", x, np.float64), ("P", P, np.float64), ("euclidean", euclidean, bool)):
        if not (isinstance(a, np.ndarray) and a.dtype == dt and a.flags.c_contiguous):
            raise ValueError(f"{name}: expected a C-contiguous {np.dtype(dt).name} array")
    _batch(x, P, euclidean)
    _switch_kernel(x, P, euclidean, np.ascontiguousarray(rows, dtype=np.int64).reshape(-1))
