"""The simulated feature detector's selection kernels: misses, bucketing, noise, descriptors.

Steps 2 to 5 of :meth:`swarmsearch.sensors.features.FeatureDetector.detect` (the
steps are numbered in :mod:`swarmsearch.sensors.features`), as numba kernels on the
candidates that the projection (:mod:`swarmsearch.sensors.landmark_tiles`, step 1)
found: :func:`_top_per_bucket` drops the missed ones and keeps the strongest few of
each image bucket, :func:`_describe` adds the pixel noise and gives each detection
its descriptor, outliers included. Every random number is drawn by the caller and
passed in, so the kernels are deterministic.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _top_per_bucket(uv, u01, p_miss, strength, width, height, bx, by, depth):
    # Drop the missed candidates (u01 < p_miss); put each other one in its image bucket
    # and keep the `depth` strongest of each bucket, strongest first. Returns the bucket
    # of every candidate (-1 if missed), the kept candidates as (bucket, slot) -> row
    # (-1 where a bucket has fewer), and how many candidates each bucket has. One pass
    # with a short insertion list per bucket: nearly all candidates cost one comparison.
    n_buckets = bx * by
    n = uv.shape[0]
    bucket = np.full(n, -1, np.int64)
    top = np.full((n_buckets, depth), -1, np.int64)
    top_s = np.full((n_buckets, depth), -np.inf)
    count = np.zeros(n_buckets, np.int64)
    for i in range(n):
        if u01[i] < p_miss:
            continue
        cu = min(int(uv[i, 0] * (bx / width)), bx - 1)
        cv = min(int(uv[i, 1] * (by / height)), by - 1)
        b = cv * bx + cu
        bucket[i] = b
        count[b] += 1
        si = strength[i]
        if si <= top_s[b, depth - 1]:
            continue
        j = depth - 1
        while j > 0 and top_s[b, j - 1] < si:
            top_s[b, j] = top_s[b, j - 1]
            top[b, j] = top[b, j - 1]
            j -= 1
        top_s[b, j] = si
        top[b, j] = i
    return bucket, top, count


@njit(cache=True)
def _describe(true_uv, codes, normal, u01, fresh, sigma, width, height, p_out, p_wrong):
    # Steps 4-5 of the module docstring for the selected detections: pixel noise (and
    # dropping the detections it pushes off the image), then descriptors with outliers.
    # Returns the kept rows, their noisy pixels, descriptors and outlier flags. The
    # random inputs are drawn for every selected detection whatever the shares.
    m0 = true_uv.shape[0]
    keep = np.empty(m0, np.int64)
    m = 0
    for i in range(m0):
        u = true_uv[i, 0] + sigma * normal[i, 0]
        v = true_uv[i, 1] + sigma * normal[i, 1]
        if 0.0 <= u < width and 0.0 <= v < height:
            keep[m] = i
            m += 1
    keep = keep[:m]
    noisy = np.empty((m, 2))
    desc = np.empty(m, np.int64)
    outlier = np.zeros(m, np.bool_)
    for k in range(m):
        i = keep[k]
        noisy[k, 0] = true_uv[i, 0] + sigma * normal[i, 0]
        noisy[k, 1] = true_uv[i, 1] + sigma * normal[i, 1]
        desc[k] = codes[i]
        if u01[0, i] < p_out:
            outlier[k] = True
            if m > 1 and u01[1, i] < p_wrong:
                # Another detection of this frame, uniformly: an offset 1..m-1 away.
                j = (k + 1 + int(u01[2, i] * (m - 1))) % m
                desc[k] = codes[keep[j]]
            else:
                desc[k] = fresh[i]
    return keep, noisy, desc, outlier
