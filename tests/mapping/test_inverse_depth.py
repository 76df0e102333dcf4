"""The inverse-depth EKF batch: Jacobians, initialisation, convergence, the switch."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch.mapping.inverse_depth import (
    direction,
    ekf_update,
    init_features,
    linearity_index,
    measurement_jacobian,
    predict_measurements,
    switch_to_euclidean,
    to_euclidean,
)
from swarmsearch.sensors.camera import Camera
from swarmsearch.vehicles.state import State

CAM = Camera()
INTR = (CAM.params.fx, CAM.params.fy, CAM.params.cx, CAM.params.cy)


def _pose(x=0.0, y=0.0, z=22.86, yaw=0.0, pitch=0.0, roll=0.0):
    return CAM.pose(State(position=[x, y, z], yaw=yaw, pitch=pitch, roll=roll))


def _features(rng, n, rho=(0.005, 0.08)):
    R, r = _pose(yaw=0.4, pitch=0.05, roll=-0.04)
    uv = rng.uniform([100, 100], [1260, 924], size=(n, 2))
    x, P = init_features(uv, R, r, INTR, sigma_px=1.0, rho0=0.025, sigma_rho=0.0375)
    x[:, 5] = rng.uniform(*rho, size=n)
    return x, P


def _numeric(f, x, eps):
    cols = []
    for j in range(x.size):
        d = np.zeros_like(x)
        d[j] = eps[j]
        cols.append((f(x + d) - f(x - d)) / (2 * eps[j]))
    return np.stack(cols, axis=-1)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), dx=st.floats(-8, 8), dyaw=st.floats(-0.2, 0.2))
def test_measurement_jacobians_match_finite_differences(seed, dx, dyaw):
    rng = np.random.default_rng(seed)
    x, _ = _features(rng, 4)
    pts, _ = to_euclidean(x, np.zeros((4, 6, 6)), np.zeros(4, bool))
    xe = np.zeros((4, 6))
    xe[:, :3] = pts
    R, r = _pose(x=dx, y=1.0, yaw=0.4 + dyaw, pitch=0.02)
    for state, euclid in ((x, False), (xe, True)):
        e = np.full(4, euclid)
        _, H, depth = measurement_jacobian(state, e, R, r, INTR)
        assert np.all(depth > 0)
        for i in range(4):

            def f(s, i=i, e=e):
                return measurement_jacobian(s[None], e[i : i + 1], R, r, INTR)[0][0]

            eps = np.array([1e-4] * 3 + [1e-7, 1e-7, 1e-8])
            Hn = _numeric(f, state[i], eps)
            if euclid:
                Hn[:, 3:] = 0.0
            assert np.allclose(H[i], Hn, rtol=1e-5, atol=1e-4 * np.abs(H[i]).max())


def test_initial_covariance_is_the_pixel_noise_through_the_init_jacobian():
    R, r = _pose(yaw=1.1, pitch=0.1, roll=0.05)
    uv = np.array([[200.0, 800.0], [1000.0, 300.0], [680.0, 512.0]])

    def angles(q):
        x, _ = init_features(q[None], R, r, INTR, sigma_px=1.0, rho0=0.03, sigma_rho=0.03)
        return x[0, 3:5]

    x, P = init_features(
        uv, R, r, INTR, sigma_px=2.0, rho0=0.03, sigma_rho=0.04, anchor_sigma_m=0.1
    )
    for i in range(3):
        J = _numeric(angles, uv[i], np.array([1e-3, 1e-3]))
        assert np.allclose(P[i, 3:5, 3:5], 4.0 * J @ J.T, rtol=1e-5, atol=1e-14)
    assert np.allclose(P[:, 5, 5], 0.04**2)
    assert np.allclose(P[:, :3, :3], 0.01 * np.eye(3))
    assert np.allclose(x[:, :3], r)


@pytest.mark.parametrize("rho", [0.0, 1e-4, 0.02, 0.5])
def test_a_feature_projects_back_to_the_pixel_it_started_from(rho):
    rng = np.random.default_rng(4)
    R, r = _pose(yaw=-2.0, pitch=0.1, roll=0.1)
    uv = rng.uniform([0, 0], [1360, 1024], size=(50, 2))
    x, P = init_features(uv, R, r, INTR, sigma_px=1.0, rho0=rho, sigma_rho=0.0375)
    back, _, depth = predict_measurements(x, P, np.zeros(50, bool), R, r, INTR, sigma_px=1.0)
    assert np.allclose(back, uv, atol=1e-6)
    assert np.all(depth > 0)
    # The direction is the pixel's ray.
    rays = CAM.pixel_rays(uv, State(position=[0, 0, 22.86], yaw=-2.0, pitch=0.1, roll=0.1))
    assert np.allclose(direction(x[:, 3], x[:, 4]), rays, atol=1e-12)


def test_euclidean_jacobian_of_the_conversion_matches_finite_differences():
    rng = np.random.default_rng(9)
    x, P = _features(rng, 3)
    p, C = to_euclidean(x, P, np.zeros(3, bool))
    eps = np.array([1e-4] * 3 + [1e-7, 1e-7, 1e-8])
    for i in range(3):

        def point(s, i=i):
            return to_euclidean(s[None], P[i : i + 1], [False])[0][0]

        J = _numeric(point, x[i], eps)
        assert np.allclose(C[i], J @ P[i] @ J.T, rtol=1e-5, atol=1e-12)
    assert np.allclose(p, x[:, :3] + direction(x[:, 3], x[:, 4]) / x[:, 5:6])


def test_a_static_point_seen_from_a_translating_camera_converges_in_depth():
    rng = np.random.default_rng(1)
    target = np.array([60.0, 12.0, 0.0])
    sigma = 1.0
    x = P = None
    eu = np.zeros(1, bool)
    sig_rho, err = [], []
    for k in range(80):
        R, r = _pose(x=0.3 * k, y=0.1 * k, yaw=0.2)
        h = R.T @ (target - r)
        z = np.array([[INTR[2] + INTR[0] * h[0] / h[2], INTR[3] + INTR[1] * h[1] / h[2]]])
        z = z + sigma * rng.standard_normal((1, 2))
        if x is None:
            x, P = init_features(z, R, r, INTR, sigma_px=sigma, rho0=0.025, sigma_rho=0.0375)
            anchor = r.copy()
        else:
            ekf_update(x, P, eu, [0], z, R, r, INTR, sigma_px=sigma)
        sig_rho.append(math.sqrt(P[0, 5, 5]))
        err.append(abs(x[0, 5] - 1 / np.linalg.norm(target - anchor)))
    sig_rho = np.array(sig_rho)
    assert np.all(np.diff(sig_rho) <= 1e-15)  # never grows: the point is static
    assert sig_rho[-1] < 0.02 * sig_rho[0]
    assert err[-1] < 3 * sig_rho[-1]
    p, C = to_euclidean(x, P, eu)
    assert np.linalg.norm(p[0] - target) < 1.0
    assert np.sqrt(np.trace(C[0])) < 1.0


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_the_linearity_switch_leaves_the_estimate_unchanged(seed):
    rng = np.random.default_rng(seed)
    x, P = _features(rng, 5)
    # A well-determined inverse depth (as after many updates).
    P[:, 5, 5] = (0.02 * x[:, 5]) ** 2
    e = np.zeros(5, bool)
    R, r = _pose(x=5.0, yaw=0.45)
    uv0, S0, _ = predict_measurements(x, P, e, R, r, INTR, sigma_px=1.0)
    p0, C0 = to_euclidean(x, P, e)
    L = linearity_index(x, P, e, r)
    assert np.all(np.isfinite(L) & (L > 0))
    x2, P2, e2 = x.copy(), P.copy(), e.copy()
    switch_to_euclidean(x2, P2, e2, np.arange(5))
    assert e2.all()
    uv1, S1, _ = predict_measurements(x2, P2, e2, R, r, INTR, sigma_px=1.0)
    p1, C1 = to_euclidean(x2, P2, e2)
    assert np.allclose(p1, p0) and np.allclose(C1, C0)
    assert np.allclose(uv1, uv0, atol=1e-9)
    assert np.allclose(S1, S0, rtol=1e-6)
    assert np.all(np.isinf(linearity_index(x2, P2, e2, r)))


def test_the_linearity_index_follows_civera():
    x = np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 0.02]])  # 50 m east
    P = np.zeros((1, 6, 6))
    P[0, 5, 5] = 1e-6  # sigma_d = 1e-3 / 4e-4 = 2.5 m
    # Seen from 20 m north of the anchor: d = sqrt(50^2 + 20^2), cos(alpha) = 50 / d.
    L = linearity_index(x, P, [False], [0.0, 20.0, 0.0])
    d = math.hypot(50.0, 20.0)
    assert L[0] == pytest.approx(4 * 2.5 * (50 / d) / d)
    assert np.isinf(linearity_index(x * [1, 1, 1, 1, 1, -1], P, [False], [0.0, 20.0, 0.0])[0])


def test_an_update_never_increases_the_covariance():
    rng = np.random.default_rng(3)
    x, P = _features(rng, 20)
    e = np.zeros(20, bool)
    e[::3] = True
    switch_to_euclidean(x, P, e, np.flatnonzero(e))
    before = np.trace(P, axis1=1, axis2=2).copy()
    R, r = _pose(x=3.0, yaw=0.42)
    uv, _, _ = predict_measurements(x, P, e, R, r, INTR, sigma_px=1.0)
    d2 = ekf_update(
        x, P, e, np.arange(20), uv + rng.normal(0, 1, (20, 2)), R, r, INTR, sigma_px=1.0
    )
    after = np.trace(P, axis1=1, axis2=2)
    assert np.all(after <= before + 1e-12) and np.all(d2 >= 0)
    assert np.allclose(P, np.transpose(P, (0, 2, 1)))
    assert np.all(np.linalg.eigvalsh(P) > -1e-9)


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="x"):
        predict_measurements(np.zeros((2, 5)), np.zeros((2, 6, 6)), [0, 0], np.eye(3), np.zeros(3),
                             INTR, sigma_px=1.0)  # fmt: skip
    with pytest.raises(ValueError, match="sigma"):
        init_features(
            [[1.0, 2.0]], np.eye(3), np.zeros(3), INTR, sigma_px=0.0, rho0=0.1, sigma_rho=0.1
        )
    with pytest.raises(ValueError, match="pose"):
        init_features(
            [[1.0, 2.0]], np.eye(2), np.zeros(3), INTR, sigma_px=1.0, rho0=0.1, sigma_rho=0.1
        )
    x = np.zeros((1, 6))
    with pytest.raises(ValueError, match="C-contiguous"):
        ekf_update(x, np.zeros((1, 6, 6), np.float32), np.zeros(1, bool), [0], [[0.0, 0.0]],
                   np.eye(3), np.zeros(3), INTR, sigma_px=1.0)  # fmt: skip
