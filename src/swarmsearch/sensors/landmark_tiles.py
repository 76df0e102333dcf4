"""The landmark tiles and the view: which landmarks a camera frame can image, and where.

Step 1 of the simulated feature detector (:mod:`swarmsearch.sensors.features`): the
landmarks are sorted into square tiles of side :data:`_TILE_M` (the
:class:`~swarmsearch.sensors.features.FeatureDetector` builds the tile index once);
per frame :func:`_view_box` bounds the part of the ground the view pyramid can reach
within range and :func:`_project_tiles` projects the landmarks of the tiles that box
meets (as :func:`swarmsearch.sensors.camera.project_points`), keeping those in the
image, in front of the camera and in range. The later steps' kernels (misses,
bucketing, pixel noise, descriptors) are in :mod:`swarmsearch.sensors.detection_kernels`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from swarmsearch.geometry.grid import cell_index
from swarmsearch.sensors.camera import _pose_scalars, _project_range

# Side of the square tiles the landmarks are sorted into, metres: a frame projects only
# the tiles its view can reach. Measured on McKenna (31 k landmarks, 150 m range):
# 8-32 m are within 10% of each other.
_TILE_M = 16.0


@njit(cache=True)
def _clip_to_slab(a, b, zlo, zhi, box):
    # Grow box (xmin, xmax, ymin, ymax) by the part of segment a-b with zlo <= z <= zhi.
    s0, s1 = 0.0, 1.0
    dz = b[2] - a[2]
    if dz == 0.0:
        if a[2] < zlo or a[2] > zhi:
            return
    else:
        sa = (zlo - a[2]) / dz
        sb = (zhi - a[2]) / dz
        if sa > sb:
            sa, sb = sb, sa
        s0 = max(s0, sa)
        s1 = min(s1, sb)
        if s0 > s1:
            return
    for s in (s0, s1):
        x = a[0] + s * (b[0] - a[0])
        y = a[1] + s * (b[1] - a[1])
        box[0] = min(box[0], x)
        box[1] = max(box[1], x)
        box[2] = min(box[2], y)
        box[3] = max(box[3], y)


@njit(cache=True)
def _view_box(R_wc, r, fx, fy, cx, cy, width, height, depth, zlo, zhi):
    # x-y bounding box of the view pyramid (apex r, base the image at optical depth
    # `depth`) cut by the slab zlo <= z <= zhi holding every landmark. Every point
    # imaged within range lies in it (its optical depth is at most its distance), and
    # the polytope's vertices lie on the pyramid's 8 edges or are its apex.
    box = np.array([np.inf, -np.inf, np.inf, -np.inf])
    corners = np.empty((4, 3))
    us = (0.0, width, width, 0.0)
    vs = (0.0, 0.0, height, height)
    for k in range(4):
        hx = (us[k] - cx) / fx * depth
        hy = (vs[k] - cy) / fy * depth
        for a in range(3):
            corners[k, a] = r[a] + R_wc[a, 0] * hx + R_wc[a, 1] * hy + R_wc[a, 2] * depth
    if zlo <= r[2] <= zhi:
        box[0] = box[1] = r[0]
        box[2] = box[3] = r[1]
    for k in range(4):
        _clip_to_slab(r, corners[k], zlo, zhi, box)
        _clip_to_slab(corners[k], corners[(k + 1) % 4], zlo, zhi, box)
    return box


@njit(cache=True)
def _project_tiles(
    pts, tile_start, x0, y0, side, n_tx, n_ty, box, R_cw, r, fx, fy, cx, cy, width, height,
    min_depth, max_range,
):  # fmt: skip
    # camera.project_points over the landmarks of the tiles that meet `box` and come
    # within max_range of the camera; pts are sorted by tile (row-major).
    if not (box[0] <= box[1] and box[2] <= box[3]):  # the view misses every landmark
        return np.empty(0, np.int64), np.empty((0, 2)), np.empty(0)
    tx0 = max(cell_index(box[0], x0, side), 0)
    tx1 = min(cell_index(box[1], x0, side), n_tx - 1)
    ty0 = max(cell_index(box[2], y0, side), 0)
    ty1 = min(cell_index(box[3], y0, side), n_ty - 1)
    cap = 0
    for ty in range(ty0, ty1 + 1):
        cap += tile_start[ty * n_tx + tx1 + 1] - tile_start[ty * n_tx + tx0] if tx1 >= tx0 else 0
    idx = np.empty(cap, np.int64)
    uv = np.empty((cap, 2))
    dist = np.empty(cap)
    k = 0
    r2max = max_range * max_range
    pose = _pose_scalars(R_cw, r)
    r0, r1 = pose[0], pose[1]
    for ty in range(ty0, ty1 + 1):
        gy = max(y0 + ty * side - r1, 0.0, r1 - (y0 + (ty + 1) * side))
        for tx in range(tx0, tx1 + 1):
            gx = max(x0 + tx * side - r0, 0.0, r0 - (x0 + (tx + 1) * side))
            if gx * gx + gy * gy > r2max:  # the whole tile is out of range
                continue
            t = ty * n_tx + tx
            k = _project_range(
                pts, tile_start[t], tile_start[t + 1],
                pose, fx, fy, cx, cy, width, height, min_depth, r2max, idx, uv, dist, k,
            )  # fmt: skip
    return idx[:k], uv[:k], dist[:k]
