"""The numba kernels of :class:`~swarmsearch.mapping.evidence_grid.EvidenceGrid`.

The 3D DDA insertion of one scan (Amanatides and Woo 1987) with OctoMap's once-per-scan,
hit-wins rule, the copy-and-check of a queued scan, and the column tops of an occupancy
mask. The rules themselves are documented in :mod:`swarmsearch.mapping.evidence_grid`;
these work on flat views and scalars (the grid's origin, resolutions and shape) and
call the grid's own cell arithmetic (:func:`~swarmsearch.geometry.grid.cell_index`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from swarmsearch.geometry.grid import cell_index, clamped_cell_index, dda_axis


@njit(cache=True, inline="always")
def _axis_setup(d, o, lo, res, i, last):
    # Per axis: (voxel index step, parameter of the first plane crossing, parameter
    # between crossings, plane crossings left until the last voxel): the grid's cell
    # walk axis and the count the walk stops after.
    step, t_next, t_delta = dda_axis(o, d, lo, i, res)
    return step, t_next, t_delta, max((last - i) * step, 0)


@njit(cache=True)
def _copy_checked(origins, endpoints, hit):
    # C-contiguous copies of a scan's beams (views of any layout), and the first pass of
    # _insert_rays_kernel: whether every |endpoint - origin| is finite (so a finite pair
    # whose difference overflows is refused too).
    o = origins.copy()
    e = np.empty(endpoints.shape, np.float64)
    h = np.empty(hit.shape, np.bool_)
    one_origin = origins.shape[0] == 1
    finite = True
    for i in range(endpoints.shape[0]):
        j = 0 if one_origin else i
        h[i] = hit[i]
        for a in range(3):
            e[i, a] = endpoints[i, a]
            if not math.isfinite(abs(endpoints[i, a] - origins[j, a])):
                finite = False
    return o, e, h, finite


@njit(cache=True)
def _insert_rays_kernel(
    lo3, mk, shape, origins, endpoints, hit, x0, y0, z0, rxy, rz, l_hit, l_miss, l_min, l_max
):
    # lo3, mk: flat views of the (nz, R, C) log-odds and scratch marks. mk is all 0 on
    # entry and on exit: 1 = missed in this scan, 2 = hit in this scan (a hit wins).
    # The voxel arithmetic is the grid's cell_index on the scalars passed in. Returns
    # the number of voxels updated.
    nz, n_rows, n_cols = shape
    hi = (x0 + n_cols * rxy, y0 + n_rows * rxy, z0 + nz * rz)
    lo = (x0, y0, z0)
    stride_y = n_cols
    stride_z = n_rows * n_cols
    n = endpoints.shape[0]
    one_origin = origins.shape[0] == 1
    # A segment of length L crosses at most L / res + 1 planes per axis. This first
    # pass also rejects non-finite input before anything is changed (returns -1).
    cap = 0
    for i in range(n):
        j = 0 if one_origin else i
        ax = abs(endpoints[i, 0] - origins[j, 0])
        ay = abs(endpoints[i, 1] - origins[j, 1])
        az = abs(endpoints[i, 2] - origins[j, 2])
        if not (math.isfinite(ax) and math.isfinite(ay) and math.isfinite(az)):
            return -1
        cap += int(ax / rxy) + int(ay / rxy) + int(az / rz) + 4
    touched = np.empty(cap, np.int64)
    nt = 0
    for i in range(n):
        j = 0 if one_origin else i
        o = (origins[j, 0], origins[j, 1], origins[j, 2])
        e = (endpoints[i, 0], endpoints[i, 1], endpoints[i, 2])
        d = (e[0] - o[0], e[1] - o[1], e[2] - o[2])
        # Clip the segment o + s d, s in [0, 1], to the box (slab method).
        s0 = 0.0
        s1 = 1.0
        inside = True
        for a in range(3):
            if d[a] == 0.0:
                if o[a] < lo[a] or o[a] > hi[a]:
                    inside = False
            else:
                sa = (lo[a] - o[a]) / d[a]
                sb = (hi[a] - o[a]) / d[a]
                if sa > sb:
                    sa, sb = sb, sa
                s0 = max(s0, sa)
                s1 = min(s1, sb)
        if not inside or s0 > s1:
            continue
        # First voxel: the (clipped) entry point. Last voxel: the end voxel if the
        # endpoint is inside, else where the beam leaves the box. Clamping puts points
        # on the far faces of the box into the boundary voxels.
        ix = clamped_cell_index(o[0] + s0 * d[0], x0, rxy, 0, n_cols)
        iy = clamped_cell_index(o[1] + s0 * d[1], y0, rxy, 0, n_rows)
        iz = clamped_cell_index(o[2] + s0 * d[2], z0, rz, 0, nz)
        ex = cell_index(e[0], x0, rxy)
        ey = cell_index(e[1], y0, rxy)
        ez = cell_index(e[2], z0, rz)
        end_in = 0 <= ex < n_cols and 0 <= ey < n_rows and 0 <= ez < nz
        if not end_in:
            ex = clamped_cell_index(o[0] + s1 * d[0], x0, rxy, 0, n_cols)
            ey = clamped_cell_index(o[1] + s1 * d[1], y0, rxy, 0, n_rows)
            ez = clamped_cell_index(o[2] + s1 * d[2], z0, rz, 0, nz)
        # Amanatides-Woo, counting the plane crossings left per axis: an axis with none
        # left is retired (next crossing at inf), so the walk ends exactly in the last
        # voxel with no per-step end or bounds test.
        sx, smx, sdx, nx = _axis_setup(d[0], o[0], x0, rxy, ix, ex)
        sy, smy, sdy, ny = _axis_setup(d[1], o[1], y0, rxy, iy, ey)
        sz, smz, sdz, nzs = _axis_setup(d[2], o[2], z0, rz, iz, ez)
        if nx == 0:
            smx = np.inf
        if ny == 0:
            smy = np.inf
        if nzs == 0:
            smz = np.inf
        f = iz * stride_z + iy * stride_y + ix
        for _ in range(nx + ny + nzs):
            if mk[f] == 0:
                mk[f] = 1
                touched[nt] = f
                nt += 1
            if smx <= smy and smx <= smz:
                f += sx
                smx += sdx
                nx -= 1
                if nx == 0:
                    smx = np.inf
            elif smy <= smz:
                f += sy * stride_y
                smy += sdy
                ny -= 1
                if ny == 0:
                    smy = np.inf
            else:
                f += sz * stride_z
                smz += sdz
                nzs -= 1
                if nzs == 0:
                    smz = np.inf
        # f is now the last voxel.
        if end_in and hit[i]:
            if mk[f] == 0:
                touched[nt] = f
                nt += 1
            mk[f] = 2
        elif mk[f] == 0:
            mk[f] = 1
            touched[nt] = f
            nt += 1
    for j in range(nt):
        f = touched[j]
        v = lo3[f] + (l_hit if mk[f] == 2 else l_miss)
        lo3[f] = min(max(v, l_min), l_max)
        mk[f] = 0
    return nt


@njit(cache=True)
def _column_tops(occ, z0, rz):
    nz, n_rows, n_cols = occ.shape
    top = np.full((n_rows, n_cols), np.nan)
    for r in range(n_rows):
        for c in range(n_cols):
            for k in range(nz - 1, -1, -1):
                if occ[k, r, c]:
                    top[r, c] = z0 + (k + 1) * rz
                    break
    return top
