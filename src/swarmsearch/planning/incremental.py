"""Incremental distance transform and Voronoi nodes for a planner's successive masks.

Between two plans the observed mask changes only locally (the sensor's swath adds a
band of cells) and, in normal flight, only gains cells. When cells only become
observed, the taxicab distance only decreases, and only where the new edges are
nearer than the old ones: a breadth-first wavefront from the newly observed cells,
visiting only the cells whose distance drops, gives exactly the full transform. The
Voronoi nodes (one per plateau of local maxima, :func:`~swarmsearch.planning.voronoi.
voronoi_nodes`) can only change on plateaus that touch a changed cell's
8-neighbourhood, so only those are re-flooded. When the mask loses a cell (a merge
can replace a map), or on the first call, everything is recomputed.

:class:`IncrementalEnd` holds that state for one planner (one aircraft); its results
are bit-identical to :func:`~swarmsearch.planning.voronoi.unobserved_distance` and
:func:`~swarmsearch.planning.voronoi.voronoi_nodes` on the same mask (tested on
random sequences in ``tests/planning/test_incremental.py``).
"""

from __future__ import annotations

import sys

import numba
import numpy as np
from numpy.typing import NDArray

from swarmsearch.planning.voronoi import _plateaus, _taxicab_two_pass

__all__ = ["IncrementalEnd"]


def _refs(pool: list, i: int) -> int:
    return sys.getrefcount(pool[i])


# References to an array held only by a pool list, as _refs counts them (calibrated
# here rather than assumed: the count is an interpreter detail).
_POOL_ONLY = _refs([np.empty(0)], 0)
_POOL_SIZE = 3  # output buffers kept for reuse
_LOG_DEPTH = 4  # updates whose changed cells are kept


@numba.njit(cache=True, nogil=True)
def _diff(prev, mask, prev_w, mask_w, added):  # pragma: no cover
    # Newly observed cells (flat indices) into ``added``; -1 if any cell was lost.
    # Compares eight cells at a time through uint64 views: the mask changes little.
    # Segment w < nw is word w's eight cells, skipped when the words are equal;
    # segment nw is the cells past the last whole word.
    n_add = 0
    nw = prev_w.shape[0]
    for w in range(nw + 1):
        if w < nw:
            if prev_w[w] == mask_w[w]:
                continue
            lo = w * 8
            hi = lo + 8
        else:
            lo = nw * 8
            hi = prev.shape[0]
        for i in range(lo, hi):
            if prev[i] != mask[i]:
                if prev[i]:
                    return -1
                prev[i] = True
                added[n_add] = i
                n_add += 1
    return n_add


@numba.njit(cache=True, nogil=True)
def _lower(d, cols, queue, n_src):  # pragma: no cover
    # Breadth-first decrease from the sources queue[:n_src] (distance 0): with unit
    # steps and every source at level 0, a cell is first reached at its final
    # distance, so each changed cell enters the queue once. Returns the number of
    # changed cells, queue[:n] (the sources first).
    n = d.shape[0]
    for k in range(n_src):
        d[queue[k]] = 0
    head = 0
    tail = n_src
    while head < tail:
        i = queue[head]
        head += 1
        v = d[i] + 1
        c = i % cols
        if i >= cols and d[i - cols] > v:
            d[i - cols] = v
            queue[tail] = i - cols
            tail += 1
        if i + cols < n and d[i + cols] > v:
            d[i + cols] = v
            queue[tail] = i + cols
            tail += 1
        if c > 0 and d[i - 1] > v:
            d[i - 1] = v
            queue[tail] = i - 1
            tail += 1
        if c < cols - 1 and d[i + 1] > v:
            d[i + 1] = v
            queue[tail] = i + 1
            tail += 1
    return tail


@numba.njit(cache=True, nogil=True, inline="always")
def _neighbour(pr, pc, k, rows, cols):  # pragma: no cover
    # Flat index of the k-th cell (k in 0..8, row-major over the 3 x 3 block, k = 4
    # the cell itself) of the 8-neighbourhood of cell (pr, pc), or -1 outside the
    # grid. Scalars only and inlined: the kernels' 9-step loops unroll as before.
    rr = pr + k // 3 - 1
    cc = pc + k % 3 - 1
    if rr < 0 or rr >= rows or cc < 0 or cc >= cols:
        return -1
    return rr * cols + cc


@numba.njit(cache=True, nogil=True)
def _is_cand(d, rows, cols, r, c, min_value):  # pragma: no cover
    # As voronoi_nodes: value >= min_value and >= all 8 neighbours (outside = 0).
    v = d[r * cols + c]
    if v < min_value:
        return False
    for k in range(9):
        j = _neighbour(r, c, k, rows, cols)
        if j >= 0 and d[j] > v:
            return False
    return True


@numba.njit(cache=True, nogil=True)
def _grow(a, need):  # pragma: no cover
    if need <= a.shape[0]:
        return a
    b = np.empty(max(need, 2 * a.shape[0]), dtype=a.dtype)
    # An element loop, not ``b[: a.shape[0]] = a``: numba's slice assignment from an
    # array brings its shape-mismatch message (string formatting), seconds of compile.
    for i in range(a.shape[0]):
        b[i] = a[i]
    return b


@numba.njit(cache=True, nogil=True)
def _flood(d, cand, lab, cols, rows, seed, label, alive, stack, cells):  # pragma: no cover
    # Label the 8-connected plateau of candidates holding ``seed`` with ``label``
    # (killing any old plateau it absorbs) and return its node: the cell nearest
    # the centroid, ties to the lower row, then column, exactly as voronoi_nodes
    # (sums of indices are exact in float64, so the centroid is the same double).
    lab[seed] = label
    stack[0] = seed
    top = 0
    k = 0
    sr = 0.0
    sc = 0.0
    while top >= 0:
        i = stack[top]
        top -= 1
        cells[k] = i
        k += 1
        pr = i // cols
        pc = i - pr * cols
        sr += pr
        sc += pc
        for n in range(9):
            j = _neighbour(pr, pc, n, rows, cols)
            if j >= 0 and cand[j] and lab[j] != label:
                old = lab[j]
                if old > 0:
                    alive[old] = False
                lab[j] = label
                top += 1
                stack[top] = j
    mr = sr / k
    mc = sc / k
    best = np.inf
    br = -1
    bc = -1
    for q in range(k):
        i = cells[q]
        r = i // cols
        c = i - r * cols
        d2 = (r - mr) ** 2 + (c - mc) ** 2
        if d2 < best or (d2 == best and (r < br or (r == br and c < bc))):
            best = d2
            br = r
            bc = c
    return br, bc, d[br * cols + bc]


@numba.njit(cache=True, nogil=True)
def _runs_to_tables(d, cols, pr, pc, pl, n_labels, cand, lab):  # pragma: no cover
    # _plateaus lists each plateau's cells as one run (label 1, 2, ...): mark them
    # and pick each node as _flood does.
    nr = np.empty(n_labels + 1, dtype=np.int64)
    nc = np.empty(n_labels + 1, dtype=np.int64)
    nv = np.empty(n_labels + 1, dtype=np.int64)
    alive = np.ones(n_labels + 1, dtype=np.bool_)
    alive[0] = False
    m = pr.shape[0]
    start = 0
    while start < m:
        end = start
        sr = 0.0
        sc = 0.0
        while end < m and pl[end] == pl[start]:
            i = pr[end] * cols + pc[end]
            cand[i] = True
            lab[i] = pl[end]
            sr += pr[end]
            sc += pc[end]
            end += 1
        k = end - start
        mr = sr / k
        mc = sc / k
        best = np.inf
        br = -1
        bc = -1
        for q in range(start, end):
            r = pr[q]
            c = pc[q]
            d2 = (r - mr) ** 2 + (c - mc) ** 2
            if d2 < best or (d2 == best and (r < br or (r == br and c < bc))):
                best = d2
                br = r
                bc = c
        label = pl[start]
        nr[label] = br
        nc[label] = bc
        nv[label] = d[br * cols + bc]
        start = end
    return nr, nc, nv, alive, n_labels


def _label_all(d, rows, cols, min_value, cand, lab):
    # Every plateau from scratch (voronoi_nodes' own compiled sweep); node tables
    # indexed by label (1..n).
    pr, pc, pl, n_labels = _plateaus(d.reshape(rows, cols), min_value)
    cand[:] = False
    lab[:] = 0
    return _runs_to_tables(d, cols, pr, pc, pl, n_labels, cand, lab)


@numba.njit(cache=True, nogil=True)
def _relabel(
    d,
    rows,
    cols,
    min_value,
    cand,
    lab,
    changed,
    n_changed,
    mark,
    near,
    seeds,
    stack,
    cells,
    nr,
    nc,
    nv,
    alive,
    label,
):  # pragma: no cover
    # Re-flood the plateaus that a changed cell's 8-neighbourhood touches.
    n_near = 0
    for k in range(n_changed):
        i = changed[k]
        pr = i // cols
        pc = i - pr * cols
        for n in range(9):
            j = _neighbour(pr, pc, n, rows, cols)
            if j >= 0 and not mark[j]:
                mark[j] = True
                near[n_near] = j
                n_near += 1
    n_seed = 0
    # Old plateaus touching the neighbourhood die; their cells are re-examined.
    for k in range(n_near):
        j = near[k]
        old = lab[j]
        if old > 0:
            alive[old] = False
            lab[j] = 0
            top = 0
            stack[0] = j
            while top >= 0:
                i = stack[top]
                top -= 1
                pr = i // cols
                pc = i - pr * cols
                for n in range(9):
                    q = _neighbour(pr, pc, n, rows, cols)
                    if q >= 0 and lab[q] == old:
                        lab[q] = 0
                        # Cells near a change are re-examined below.
                        if not mark[q]:
                            seeds[n_seed] = q
                            n_seed += 1
                        top += 1
                        stack[top] = q
    for k in range(n_near):
        j = near[k]
        mark[j] = False
        r = j // cols
        cand[j] = _is_cand(d, rows, cols, r, j - r * cols, min_value)
        if cand[j]:
            seeds[n_seed] = j
            n_seed += 1
    for k in range(n_seed):
        j = seeds[k]
        if cand[j] and lab[j] == 0:
            label += 1
            if label >= nr.shape[0]:
                nr = _grow(nr, label + 1)
                nc = _grow(nc, label + 1)
                nv = _grow(nv, label + 1)
                alive = _grow(alive, label + 1)
            alive[label] = True
            r, c, v = _flood(d, cand, lab, cols, rows, j, label, alive, stack, cells)
            nr[label] = r
            nc[label] = c
            nv[label] = v
    return nr, nc, nv, alive, label


class IncrementalEnd:
    """One planner's distance transform and Voronoi nodes, updated from mask to mask.

    Parameters
    ----------
    min_value : int
        Smallest node value kept, cells (as ``voronoi_nodes``'s ``min_value``, >= 1).

    Examples
    --------
    >>> from swarmsearch.planning.voronoi import unobserved_distance, voronoi_nodes
    >>> inc = IncrementalEnd(1)
    >>> mask = np.zeros((5, 7), dtype=bool)
    >>> d, rows, cols, values, count = inc.update(mask)
    >>> mask[2, 3] = True
    >>> d, rows, cols, values, count = inc.update(mask)
    >>> bool(np.array_equal(d, unobserved_distance(mask))), count
    (True, 1)
    >>> all(np.array_equal(a, b) for a, b in zip((rows, cols, values), voronoi_nodes(d)))
    True
    """

    def __init__(self, min_value: int) -> None:
        self.min_value = int(min_value)
        self._mask: NDArray[np.bool_] | None = None
        self.full_updates = 0  # how many updates recomputed everything (for tests)
        self._pool: list[NDArray[np.int32]] = []
        self._pool_version: list[int] = []  # the update each pooled buffer equals
        self._version = 0  # updates so far
        # Cells changed by each recent update (flat indices), None for "everything";
        # a reused buffer is brought up to date by copying just those.
        self._log: dict[int, NDArray[np.int64] | None] = {}

    def _logged(self, changed: NDArray[np.int64] | None) -> None:
        self._version += 1
        self._log[self._version] = changed
        self._log.pop(self._version - _LOG_DEPTH, None)

    def _output(self, shape: tuple[int, int]) -> NDArray[np.int32]:
        # The caller gets its own copy of the distance (plans keep it, read-only).
        # A fresh (R, C) array costs its page faults, several times the copy itself
        # on a large grid, so an earlier output that nobody references any more
        # (only the pool and getrefcount's argument hold it; a view would hold it
        # too, through its base) is reused.
        for i in range(len(self._pool)):
            if self._pool[i].shape == shape and _refs(self._pool, i) <= _POOL_ONLY:
                buf = self._pool[i]
                buf.setflags(write=True)
                since = range(self._pool_version[i] + 1, self._version + 1)
                if all(self._log.get(v) is not None for v in since):
                    flat = buf.reshape(-1)
                    for v in since:
                        idx = self._log[v]
                        flat[idx] = self._d[idx]
                else:
                    np.copyto(buf, self._d.reshape(shape))
                self._pool_version[i] = self._version
                return buf
        buf = self._d.reshape(shape).copy()
        if len(self._pool) < _POOL_SIZE:
            self._pool.append(buf)
            self._pool_version.append(self._version)
        return buf

    def _reset(self, mask: NDArray[np.bool_]) -> None:
        rows, cols = mask.shape
        n = mask.size
        if self._mask is None or self._mask.size != n:
            self._mask = mask.reshape(-1).copy()
            self._cand = np.empty(n, dtype=np.bool_)
            self._lab = np.empty(n, dtype=np.int32)
            self._mark = np.zeros(n, dtype=np.bool_)
            # Index buffers, each at most one entry per cell; pages are touched only
            # as far as an update reaches, so the large ones cost little.
            self._queue = np.empty(n, dtype=np.int64)
            self._near = np.empty(n, dtype=np.int64)
            self._seeds = np.empty(n, dtype=np.int64)
            self._stack = np.empty(n, dtype=np.int64)
            self._cells = np.empty(n, dtype=np.int64)
        else:  # the same grid: keep the buffers (fresh ones cost their page faults)
            np.copyto(self._mask, mask.reshape(-1))
        self._d = _taxicab_two_pass(mask).reshape(-1)
        self._count = int(np.count_nonzero(mask))
        self._nr, self._nc, self._nv, self._alive, self._label = _label_all(
            self._d, rows, cols, self.min_value, self._cand, self._lab
        )
        self.full_updates += 1
        self._logged(None)

    def update(
        self, mask: NDArray[np.bool_]
    ) -> tuple[NDArray[np.int32], NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], int]:
        """The distance, nodes and observed count of ``mask`` (R, C) bool.

        Returns
        -------
        distance : ndarray of shape (R, C), int32, read-only
            Equal to ``unobserved_distance(mask)``; never changed afterwards (its
            buffer is reused only once nothing references it).
        rows, cols, values : ndarray of shape (K,), int64
            Equal to ``voronoi_nodes(distance, min_value=min_value)``.
        count : int
            Observed cells.
        """
        mask = np.ascontiguousarray(mask)
        shape = mask.shape
        flat = mask.reshape(-1)
        rows, cols = shape
        if self._mask is None or self._shape != shape or mask.size == 0:
            self._shape = shape
            self._pool.clear()
            self._pool_version.clear()
            self._reset(mask)
        else:
            nw = flat.size // 8
            n_add = _diff(
                self._mask,
                flat,
                self._mask[: nw * 8].view(np.uint64),
                flat[: nw * 8].view(np.uint64),
                self._queue,
            )
            if n_add < 0:
                self._reset(mask)
            elif n_add == 0:
                self._logged(self._queue[:0].copy())
            else:
                self._count += n_add
                n_changed = _lower(self._d, cols, self._queue, n_add)
                self._nr, self._nc, self._nv, self._alive, self._label = _relabel(
                    self._d, rows, cols, self.min_value, self._cand, self._lab,
                    self._queue, n_changed, self._mark, self._near, self._seeds,
                    self._stack, self._cells, self._nr, self._nc, self._nv, self._alive,
                    self._label,
                )  # fmt: skip
                self._logged(self._queue[:n_changed].copy())
                # Dead labels accumulate: relabel from scratch when they dominate.
                if self._label > 4096 and self._label > 4 * np.count_nonzero(self._alive):
                    self._reset(mask)
        live = np.flatnonzero(self._alive[: self._label + 1])
        nr, nc, nv = self._nr[live], self._nc[live], self._nv[live]
        order = np.lexsort((nc, nr, -nv))
        out = self._output(shape)
        # Read-only: a reused buffer is patched only where the distance changed, so
        # it must still hold what was handed out.
        out.setflags(write=False)
        return out, nr[order], nc[order], nv[order], self._count
