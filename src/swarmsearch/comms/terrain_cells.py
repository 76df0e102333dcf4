"""Terrain cells on the wire: the quantised 9-byte cell record and a terrain update's size.

Terrain (``SWARMSEARCH_TERRAIN``): fragments of up to :data:`TERRAIN_CELLS_PER_FRAME`
cells, each a packed 9-byte record, so every fragment can be merged on its own:

==============  ==========  ===========================================================
field           type        meaning and round-trip error
==============  ==========  ===========================================================
flat index      uint32      ``row * cols + col``, exact
height code     uint16      ``h = height_ref + 0.02 m * code`` with ``height_ref``
                            (int16, metres) per fragment: error <= 1 cm; a fragment
                            spans 1310.7 m, the encoder regroups cells that do not fit
age code        uint16      ``time = t_msg - 0.1 s * code``, rounded so the decoded
                            time is never later than the true one and at most 0.1 s
                            earlier; ages over 6553.5 s saturate (decoded too late)
sigma code      uint8       ``sigma = 0.01 m * 10**(code / 64)``, code 0..254, rounded
                            up: the decoded variance is never smaller than the true one
                            and at most 7.5 % larger (sigma 3.7 %); variances under
                            1e-4 m^2 (the map's floor) read as 1e-4; 255 (sigma over
                            93 m, or unknown) decodes as ``inf``, which the receiver
                            skips
==============  ==========  ===========================================================

Rounding towards less confidence and older times keeps the receiving merge
(:func:`swarmsearch.mapping.height_map.fuse_cells`, covariance intersection) safe: a
cell relayed back to the aircraft that measured it never beats the original, so
sharing cannot make two maps ping-pong a cell.

This module holds the quantisation (:func:`sigma_codes` and the age and height codes),
the grouping of cells into fragments, the byte budget of a terrain update
(:func:`terrain_update_bytes`, :func:`max_terrain_cells`) and the map grid's checksum
(:func:`grid_id`). The frames themselves are built by
:func:`swarmsearch.comms.encoding.encode_terrain` and read back by
:class:`swarmsearch.comms.decoder.Decoder`; the rest of the wire format is
:mod:`swarmsearch.comms.wire`.
"""

from __future__ import annotations

import math
import struct

import numpy as np
from numpy.typing import NDArray

from swarmsearch.comms.dialect import mavlink
from swarmsearch.comms.wire import _MAX_PARTS, FRAME_OVERHEAD_BYTES
from swarmsearch.geometry.grid import GridSpec

__all__ = [
    "AGE_STEP_S",
    "HEIGHT_STEP_M",
    "SIGMA_MIN_M",
    "TERRAIN_CELLS_PER_FRAME",
    "grid_id",
    "max_terrain_cells",
    "sigma_codes",
    "terrain_update_bytes",
]

TERRAIN_CELLS_PER_FRAME = 26
"""Cells in a full terrain fragment: 26 records of 9 bytes after a 14-byte preamble
fill 248 of the 255 payload bytes."""

HEIGHT_STEP_M = 0.02
"""Height quantum, metres: the round-trip error is at most half of it."""

AGE_STEP_S = 0.1
"""Age quantum, seconds."""

SIGMA_MIN_M = 0.01
"""Smallest standard deviation the sigma code says (the height map's variance floor
is 1e-4 m^2, the same)."""

_SIGMA_CODES_PER_DECADE = 64
_SIGMA_UNKNOWN = 255
# Decoded variance of each sigma code; searchsorted on this very table picks the code,
# so "decoded >= true" holds exactly in floating point.
_VAR_OF_CODE = np.append(
    (SIGMA_MIN_M * 10.0 ** (np.arange(255) / _SIGMA_CODES_PER_DECADE)) ** 2, np.inf
)
_VAR_OF_CODE.setflags(write=False)
_MAX_AGE_CODE = 2**16 - 1
_HEIGHT_SPAN_CODES = 2**16 - 1

# Wire record of one terrain cell, packed and little-endian (9 bytes).
_CELL = np.dtype([("idx", "<u4"), ("h", "<u2"), ("age", "<u2"), ("sigma", "u1")])
_CELLS_FIELD_BYTES = TERRAIN_CELLS_PER_FRAME * _CELL.itemsize  # 234
_TERRAIN_PREAMBLE_BYTES = 14  # payload bytes before the cell records


# ---------------------------------------------------------------------------------------
# Quantisation
# ---------------------------------------------------------------------------------------
def sigma_codes(variance: NDArray[np.float64]) -> NDArray[np.uint8]:
    """Sigma codes of variances (m^2), rounded up; 255 for ``inf`` or sigma > 93 m.

    >>> sigma_codes(np.array([0.0, 1e-4, 1.0, np.inf]))
    array([  0,   0, 128, 255], dtype=uint8)
    """
    return np.searchsorted(_VAR_OF_CODE[:-1], variance, side="left").astype(np.uint8)


def _ages(time_ms: int, t_obs: NDArray[np.float64]) -> NDArray[np.uint16]:
    t_msg = time_ms / 1000.0
    code = np.ceil((t_msg - t_obs) / AGE_STEP_S)
    # np.clip's bounds by two ufuncs (np.clip's wrapper costs more than the work);
    # the codes are finite, and a zero's sign does not survive the cast below
    code = np.minimum(np.maximum(code, 0.0), float(_MAX_AGE_CODE))
    # Floating point may leave the decoded time a hair after the true one; one more
    # step restores "never later".
    late = (_decoded_times(time_ms, code) > t_obs) & (code < _MAX_AGE_CODE)
    code[late] += 1
    return code.astype(np.uint16)


def _decoded_times(time_ms: int, code: NDArray) -> NDArray[np.float64]:
    # (integer codes convert to float64 exactly inside the product)
    return time_ms / 1000.0 - AGE_STEP_S * np.asarray(code)


# ---------------------------------------------------------------------------------------
# Fragments
# ---------------------------------------------------------------------------------------
def _terrain_groups(height: NDArray[np.float64]) -> list[NDArray[np.int64]]:
    """Index groups of at most 26 cells whose heights fit one fragment's 1310.7 m span."""
    n = height.size
    k = TERRAIN_CELLS_PER_FRAME
    groups = [np.arange(s, min(s + k, n)) for s in range(0, n, k)]
    if all(_fits_span(height[g]) for g in groups):
        return groups
    # Rare (terrain over 1.3 km of relief within one fragment): regroup by height.
    order = np.argsort(height, kind="stable")
    groups = []
    start = 0
    for i in range(1, n + 1):
        if (
            i == n
            or i - start == k
            or not _fits_span(height[order[[start, i]]])  # sorted: the ends bound it
        ):
            groups.append(order[start:i])
            start = i
    return groups


def _fragments(
    height: NDArray[np.float64],
) -> tuple[NDArray[np.int64] | None, list[tuple[int, int]], list[int]]:
    """The fragments of a terrain update: cell order, bounds and reference heights.

    The groups of :func:`_terrain_groups` as slices of one order of the cells, so that
    the encoder packs every record at once.

    Returns
    -------
    order : ndarray of int64, shape (K,), or None
        The cells in fragment order; ``None``: the message's own order (the common
        case, consecutive runs of 26).
    bounds : list of (int, int)
        ``[start, end)`` of each fragment in that order; one empty fragment for K = 0.
    refs : list of int
        Each fragment's reference height, metres: the floor of its lowest height.
    """
    n = height.size
    k = TERRAIN_CELLS_PER_FRAME
    if n == 0:
        return None, [(0, 0)], [0]
    if n <= k:  # one fragment (most updates): _fits_span itself, no per-run arrays
        if _fits_span(height):
            return None, [(0, n)], [math.floor(float(height.min()))]
        return _regrouped(height)
    starts = np.arange(0, n, k)
    low = np.floor(np.minimum.reduceat(height, starts))
    high = np.maximum.reduceat(height, starts)
    # _fits_span of every run of 26 at once (the same floor and half-even rounding)
    if np.all(np.round((high - low) / HEIGHT_STEP_M) <= _HEIGHT_SPAN_CODES):
        bounds = [(s, min(s + k, n)) for s in range(0, n, k)]
        return None, bounds, low.astype(np.int64).tolist()
    return _regrouped(height)


def _regrouped(
    height: NDArray[np.float64],
) -> tuple[NDArray[np.int64], list[tuple[int, int]], list[int]]:
    """:func:`_fragments` of cells regrouped by height (over 1.3 km of relief)."""
    groups = _terrain_groups(height)
    ends = np.cumsum([g.size for g in groups]).tolist()
    bounds = list(zip([0, *ends[:-1]], ends, strict=True))
    refs = [math.floor(float(height[g].min())) for g in groups]
    return np.concatenate(groups), bounds, refs


def _fits_span(h: NDArray[np.float64]) -> bool:
    ref = math.floor(float(h.min()))
    return round((float(h.max()) - ref) / HEIGHT_STEP_M) <= _HEIGHT_SPAN_CODES


# ---------------------------------------------------------------------------------------
# Sizes
# ---------------------------------------------------------------------------------------
def terrain_update_bytes(n_cells: int) -> int:
    """Bytes on the wire of a terrain update of ``n_cells`` cells (an upper bound).

    Exact but for MAVLink 2 dropping trailing zero bytes of the last record, and for
    the rare regrouping of cells spanning more than 1310 m of height.

    >>> terrain_update_bytes(0), terrain_update_bytes(1), terrain_update_bytes(26)
    (26, 35, 260)
    """
    if n_cells < 0:
        raise ValueError(f"n_cells: expected an int >= 0, got {n_cells}")
    frames = max(1, math.ceil(n_cells / TERRAIN_CELLS_PER_FRAME))
    return frames * (FRAME_OVERHEAD_BYTES + _TERRAIN_PREAMBLE_BYTES) + n_cells * _CELL.itemsize


def max_terrain_cells(budget_bytes: int) -> int:
    """Most cells a terrain update may carry within ``budget_bytes`` (0 if none fit).

    >>> max_terrain_cells(259), max_terrain_cells(260), max_terrain_cells(10_000)
    (25, 26, 998)
    """
    if budget_bytes < 0:
        raise ValueError(f"budget_bytes: expected a number >= 0, got {budget_bytes}")
    full = FRAME_OVERHEAD_BYTES + _TERRAIN_PREAMBLE_BYTES + _CELLS_FIELD_BYTES  # 260
    frames = min(int(budget_bytes // full), _MAX_PARTS)
    n = frames * TERRAIN_CELLS_PER_FRAME
    rest = budget_bytes - frames * full
    if frames < _MAX_PARTS and rest >= full - _CELLS_FIELD_BYTES + _CELL.itemsize:
        n += int((rest - (full - _CELLS_FIELD_BYTES)) // _CELL.itemsize)
    return n


def grid_id(grid: GridSpec) -> int:
    """A 16-bit checksum of a map grid (origin, resolution, shape), never 0.

    Terrain updates carry it so that a receiver whose grid differs refuses the cells
    instead of writing them to the wrong places.

    >>> g = GridSpec((0.0, 0.0), 3.048, (50, 60))
    >>> grid_id(g) == grid_id(GridSpec((0.0, 0.0), 3.048, (50, 60))) != grid_id(
    ...     GridSpec((0.0, 0.0), 3.048, (60, 50)))
    True
    """
    raw = struct.pack("<dddqq", *grid.origin, grid.resolution, *grid.shape)
    return mavlink.x25crc(raw).crc or 1
