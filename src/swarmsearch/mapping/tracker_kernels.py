"""The camera tracker's numba kernels: matching, pairing, starting and post-update.

Each runs one step of the per-frame loop that :mod:`swarmsearch.mapping.camera_mapping`
describes (step numbers there), on the arrays of a :class:`CameraMapper`, in place
where said: :func:`_match_kernel` (step 2, the gated match in the image),
:func:`_pair_with_previous` and :func:`_start_kernel` (step 7, a feature from two
sightings), :func:`_post_update` (steps 4-6: counts, deletion, the linearity switch,
convergence). They call the inverse-depth EKF's own kernels
(:mod:`swarmsearch.mapping.inverse_depth_kernels`) without the public wrappers' checks:
the tracker builds the arrays.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from swarmsearch.mapping.inverse_depth_kernels import (
    _init_kernel,
    _linearity_row,
    _predict_kernel,
    _switch_row,
    _update_kernel,
    _xyz_cov_row,
)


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
    # The kept rows and their pixels by plain loops (as np.flatnonzero(ok) and
    # pix[rows]): numba's library versions cost a first run about a second to compile.
    m = 0
    for i in range(n):
        m += ok[i]
    rows = np.empty(m, np.int64)
    z = np.empty((m, 2))
    m = 0
    for i in range(n):
        if ok[i]:
            rows[m] = i
            z[m, 0] = pix[i, 0]
            z[m, 1] = pix[i, 1]
            m += 1
    _update_kernel(x, P, euclid, rows, z, R_cw, r, fx, fy, cx, cy, s2)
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
                # Element loops, not ``pts[n_conv] = p``: numba's assignment from an
                # array brings its shape-mismatch message, seconds of compile.
                for a in range(3):
                    pts[n_conv, a] = p[a]
                    for b in range(3):
                        cov[n_conv, a, b] = C[a, b]
                n_conv += 1
                alive[i] = False
    return n_del, n_sw, conv[:n_conv], pts[:n_conv], cov[:n_conv]
