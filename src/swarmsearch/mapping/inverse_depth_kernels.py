"""The numba kernels of the inverse-depth EKFs: per-feature rows and batch loops.

The model (state, measurement, Jacobians, initialisation, linearity index, Joseph
update) is described in :mod:`swarmsearch.mapping.inverse_depth`, whose public
functions check their arrays and call these kernels. The kernels take the whole batch
as float64 / bool arrays, C-contiguous, and trust them: the camera tracker
(:mod:`swarmsearch.mapping.camera_mapping`) runs them on its own arrays in place,
without the public wrappers' checks. The per-feature kernels are inlined into the
batch loops (and into the tracker's kernels, :mod:`swarmsearch.mapping.tracker_kernels`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


# ---------------------------------------------------------------------------------------
# Per-feature kernels (inlined into the batch loops)
# ---------------------------------------------------------------------------------------
@njit(cache=True, inline="always")
def _measure(x, euclid, R_cw, r, fx, fy, cx, cy, uv, H):
    # Pixel uv (2,) and Jacobian H (2, 6) of one feature; returns the optical depth
    # h_z (its sign says whether the point is in front of the camera).
    if euclid:
        w0 = x[0] - r[0]
        w1 = x[1] - r[1]
        w2 = x[2] - r[2]
    else:
        ct, st = math.cos(x[3]), math.sin(x[3])
        cp, sp = math.cos(x[4]), math.sin(x[4])
        rho = x[5]
        a0, a1, a2 = x[0] - r[0], x[1] - r[1], x[2] - r[2]
        w0 = rho * a0 + cp * ct
        w1 = rho * a1 + cp * st
        w2 = rho * a2 + sp
    hx = R_cw[0, 0] * w0 + R_cw[0, 1] * w1 + R_cw[0, 2] * w2
    hy = R_cw[1, 0] * w0 + R_cw[1, 1] * w1 + R_cw[1, 2] * w2
    hz = R_cw[2, 0] * w0 + R_cw[2, 1] * w1 + R_cw[2, 2] * w2
    iz = 1.0 / hz
    uv[0] = cx + fx * hx * iz
    uv[1] = cy + fy * hy * iz
    # d(u, v)/d(h_c): [[fx/hz, 0, -fx hx/hz^2], [0, fy/hz, -fy hy/hz^2]]
    p00 = fx * iz
    p02 = -fx * hx * iz * iz
    p11 = fy * iz
    p12 = -fy * hy * iz * iz
    # Rows of d(u, v)/dw = dpi/dh_c @ R_cw, w the world-frame vector rotated into h_c.
    g00 = p00 * R_cw[0, 0] + p02 * R_cw[2, 0]
    g01 = p00 * R_cw[0, 1] + p02 * R_cw[2, 1]
    g02 = p00 * R_cw[0, 2] + p02 * R_cw[2, 2]
    g10 = p11 * R_cw[1, 0] + p12 * R_cw[2, 0]
    g11 = p11 * R_cw[1, 1] + p12 * R_cw[2, 1]
    g12 = p11 * R_cw[1, 2] + p12 * R_cw[2, 2]
    if euclid:
        H[0, 0], H[0, 1], H[0, 2] = g00, g01, g02
        H[1, 0], H[1, 1], H[1, 2] = g10, g11, g12
        for j in range(3, 6):
            H[0, j] = 0.0
            H[1, j] = 0.0
    else:
        # dw/d(anchor) = rho I; dw/dtheta = dm/dtheta; dw/dphi = dm/dphi; dw/drho = a.
        dt0, dt1, dt2 = -cp * st, cp * ct, 0.0
        dp0, dp1, dp2 = -sp * ct, -sp * st, cp
        H[0, 0], H[0, 1], H[0, 2] = rho * g00, rho * g01, rho * g02
        H[1, 0], H[1, 1], H[1, 2] = rho * g10, rho * g11, rho * g12
        H[0, 3] = g00 * dt0 + g01 * dt1 + g02 * dt2
        H[1, 3] = g10 * dt0 + g11 * dt1 + g12 * dt2
        H[0, 4] = g00 * dp0 + g01 * dp1 + g02 * dp2
        H[1, 4] = g10 * dp0 + g11 * dp1 + g12 * dp2
        H[0, 5] = g00 * a0 + g01 * a1 + g02 * a2
        H[1, 5] = g10 * a0 + g11 * a1 + g12 * a2
    return hz


@njit(cache=True, inline="always")
def _xyz_jacobian(x, J):
    # Point p = a + m / rho of an inverse-depth row and J = dp/dx (3, 6).
    ct, st = math.cos(x[3]), math.sin(x[3])
    cp, sp = math.cos(x[4]), math.sin(x[4])
    rho = x[5]
    ir = 1.0 / rho
    m0, m1, m2 = cp * ct, cp * st, sp
    for a in range(3):
        for b in range(6):
            J[a, b] = 0.0
        J[a, a] = 1.0
    J[0, 3], J[1, 3], J[2, 3] = -cp * st * ir, cp * ct * ir, 0.0
    J[0, 4], J[1, 4], J[2, 4] = -sp * ct * ir, -sp * st * ir, cp * ir
    J[0, 5], J[1, 5], J[2, 5] = -m0 * ir * ir, -m1 * ir * ir, -m2 * ir * ir
    return x[0] + m0 * ir, x[1] + m1 * ir, x[2] + m2 * ir


@njit(cache=True, inline="always")
def _xyz_cov_row(x, P, euclid, J, JP, p, C):
    # Point p (3,) and covariance C (3, 3) of one feature; False if it has no finite
    # point (rho <= 0). J, JP: (3, 6) scratch.
    if euclid:
        for a in range(3):
            p[a] = x[a]
            for b in range(3):
                C[a, b] = P[a, b]
        return True
    if not x[5] > 0.0:
        return False
    p[0], p[1], p[2] = _xyz_jacobian(x, J)
    for a in range(3):
        for b in range(6):
            acc = 0.0
            for c in range(6):
                acc += J[a, c] * P[c, b]
            JP[a, b] = acc
    for a in range(3):
        for b in range(a, 3):
            acc = 0.0
            for c in range(6):
                acc += JP[a, c] * J[b, c]
            C[a, b] = acc
            C[b, a] = acc
    return True


@njit(cache=True, inline="always")
def _linearity_row(x, P, r):
    # Civera's linearity index of one inverse-depth feature seen from r; inf if rho <= 0.
    rho = x[5]
    if not rho > 0.0:
        return np.inf
    ct, st = math.cos(x[3]), math.sin(x[3])
    cp, sp = math.cos(x[4]), math.sin(x[4])
    m0, m1, m2 = cp * ct, cp * st, sp
    h0 = x[0] + m0 / rho - r[0]
    h1 = x[1] + m1 / rho - r[1]
    h2 = x[2] + m2 / rho - r[2]
    d = math.sqrt(h0 * h0 + h1 * h1 + h2 * h2)
    if not d > 0.0:
        return np.inf
    cos_a = (m0 * h0 + m1 * h1 + m2 * h2) / d
    sigma_d = math.sqrt(max(P[5, 5], 0.0)) / (rho * rho)
    return 4.0 * sigma_d * abs(cos_a) / d


@njit(cache=True, inline="always")
def _switch_row(x, P, J, JP, p, C):
    # Replace one inverse-depth row (rho > 0) by its Euclidean form, in place.
    _xyz_cov_row(x, P, False, J, JP, p, C)
    for a in range(6):
        x[a] = 0.0
        for b in range(6):
            P[a, b] = 0.0
    for a in range(3):
        x[a] = p[a]
        for b in range(3):
            P[a, b] = C[a, b]


# ---------------------------------------------------------------------------------------
# Batch kernels
# ---------------------------------------------------------------------------------------
@njit(cache=True)
def _predict_kernel(x, P, euclid, active, R_cw, r, fx, fy, cx, cy, s2):
    n = x.shape[0]
    uv = np.full((n, 2), np.nan)
    S = np.full((n, 2, 2), np.nan)
    depth = np.full(n, np.nan)
    H = np.empty((2, 6))
    q = np.empty(2)
    for i in range(n):
        if not active[i]:
            continue
        hz = _measure(x[i], euclid[i], R_cw, r, fx, fy, cx, cy, q, H)
        depth[i] = hz
        uv[i, 0] = q[0]
        uv[i, 1] = q[1]
        m = 3 if euclid[i] else 6
        for j in range(2):
            for k in range(j, 2):
                acc = 0.0
                for a in range(m):
                    ha = H[j, a]
                    if ha == 0.0:
                        continue
                    for b in range(m):
                        acc += ha * P[i, a, b] * H[k, b]
                S[i, j, k] = acc
        S[i, 0, 0] += s2
        S[i, 1, 1] += s2
        S[i, 1, 0] = S[i, 0, 1]
    return uv, S, depth


@njit(cache=True)
def _update_kernel(x, P, euclid, rows, z, R_cw, r, fx, fy, cx, cy, s2):
    # One EKF update of each feature rows[k] with pixel z[k]; in place. Returns the
    # squared Mahalanobis distance of each innovation (before the update).
    H = np.empty((2, 6))
    q = np.empty(2)
    PHt = np.empty((6, 2))
    K = np.empty((6, 2))
    A = np.empty((6, 6))
    T = np.empty((6, 6))
    d2 = np.empty(rows.shape[0])
    for k in range(rows.shape[0]):
        i = rows[k]
        m = 3 if euclid[i] else 6
        _measure(x[i], euclid[i], R_cw, r, fx, fy, cx, cy, q, H)
        for a in range(m):
            for j in range(2):
                acc = 0.0
                for b in range(m):
                    acc += P[i, a, b] * H[j, b]
                PHt[a, j] = acc
        s00 = s2
        s01 = 0.0
        s11 = s2
        for a in range(m):
            s00 += H[0, a] * PHt[a, 0]
            s01 += H[0, a] * PHt[a, 1]
            s11 += H[1, a] * PHt[a, 1]
        det = s00 * s11 - s01 * s01
        i00 = s11 / det
        i01 = -s01 / det
        i11 = s00 / det
        n0 = z[k, 0] - q[0]
        n1 = z[k, 1] - q[1]
        d2[k] = n0 * (i00 * n0 + i01 * n1) + n1 * (i01 * n0 + i11 * n1)
        for a in range(m):
            K[a, 0] = PHt[a, 0] * i00 + PHt[a, 1] * i01
            K[a, 1] = PHt[a, 0] * i01 + PHt[a, 1] * i11
            x[i, a] += K[a, 0] * n0 + K[a, 1] * n1
        # Joseph form: P <- A P A^T + s2 K K^T, A = I - K H.
        for a in range(m):
            for b in range(m):
                A[a, b] = (1.0 if a == b else 0.0) - K[a, 0] * H[0, b] - K[a, 1] * H[1, b]
        for a in range(m):
            for b in range(m):
                acc = 0.0
                for c in range(m):
                    acc += A[a, c] * P[i, c, b]
                T[a, b] = acc
        for a in range(m):
            for b in range(a, m):
                acc = s2 * (K[a, 0] * K[b, 0] + K[a, 1] * K[b, 1])
                for c in range(m):
                    acc += T[a, c] * A[b, c]
                P[i, a, b] = acc
                P[i, b, a] = acc
    return d2


@njit(cache=True)
def _init_kernel(pixels, R_wc, r, fx, fy, cx, cy, s2, rho0, s2_rho, s2_anchor):
    n = pixels.shape[0]
    x = np.zeros((n, 6))
    P = np.zeros((n, 6, 6))
    for i in range(n):
        ox = (pixels[i, 0] - cx) / fx
        oy = (pixels[i, 1] - cy) / fy
        hx = R_wc[0, 0] * ox + R_wc[0, 1] * oy + R_wc[0, 2]
        hy = R_wc[1, 0] * ox + R_wc[1, 1] * oy + R_wc[1, 2]
        hz = R_wc[2, 0] * ox + R_wc[2, 1] * oy + R_wc[2, 2]
        rxy2 = hx * hx + hy * hy
        rxy = math.sqrt(rxy2)
        n2 = rxy2 + hz * hz
        x[i, 0] = r[0]
        x[i, 1] = r[1]
        x[i, 2] = r[2]
        x[i, 3] = math.atan2(hy, hx)
        x[i, 4] = math.atan2(hz, rxy)
        x[i, 5] = rho0
        # d(theta, phi)/d h_w, then d h_w/d(u, v) = (R_wc[:, 0] / fx, R_wc[:, 1] / fy).
        t0, t1 = -hy / rxy2, hx / rxy2
        f0, f1, f2 = -hz * hx / (rxy * n2), -hz * hy / (rxy * n2), rxy / n2
        j00 = (t0 * R_wc[0, 0] + t1 * R_wc[1, 0]) / fx
        j01 = (t0 * R_wc[0, 1] + t1 * R_wc[1, 1]) / fy
        j10 = (f0 * R_wc[0, 0] + f1 * R_wc[1, 0] + f2 * R_wc[2, 0]) / fx
        j11 = (f0 * R_wc[0, 1] + f1 * R_wc[1, 1] + f2 * R_wc[2, 1]) / fy
        P[i, 3, 3] = s2 * (j00 * j00 + j01 * j01)
        P[i, 3, 4] = P[i, 4, 3] = s2 * (j00 * j10 + j01 * j11)
        P[i, 4, 4] = s2 * (j10 * j10 + j11 * j11)
        P[i, 5, 5] = s2_rho
        for a in range(3):
            P[i, a, a] = s2_anchor
    return x, P


@njit(cache=True)
def _to_xyz_kernel(x, P, euclid, active):
    n = x.shape[0]
    pts = np.full((n, 3), np.nan)
    C = np.full((n, 3, 3), np.nan)
    J = np.empty((3, 6))
    JP = np.empty((3, 6))
    for i in range(n):
        if active[i] and not _xyz_cov_row(x[i], P[i], euclid[i], J, JP, pts[i], C[i]):
            pts[i] = np.nan
            C[i] = np.nan
    return pts, C


@njit(cache=True)
def _linearity_kernel(x, P, euclid, active, r):
    n = x.shape[0]
    L = np.full(n, np.inf)
    for i in range(n):
        if active[i] and not euclid[i]:
            L[i] = _linearity_row(x[i], P[i], r)
    return L


@njit(cache=True)
def _switch_kernel(x, P, euclid, rows):
    J = np.empty((3, 6))
    JP = np.empty((3, 6))
    p = np.empty(3)
    C = np.empty((3, 3))
    for k in range(rows.shape[0]):
        i = rows[k]
        if euclid[i] or not x[i, 5] > 0.0:
            continue
        _switch_row(x[i], P[i], J, JP, p, C)
        euclid[i] = True


# A jitted wrapper of _measure, callable from Python (measurement_jacobian).
@njit(cache=True)
def _measure_py(x, euclid, R_cw, r, fx, fy, cx, cy, uv, H):  # pragma: no cover - jitted
    return _measure(x, euclid, R_cw, r, fx, fy, cx, cy, uv, H)
