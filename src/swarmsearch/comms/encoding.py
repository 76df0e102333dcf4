"""Encoding: swarmsearch messages to MAVLink 2 frames.

:func:`encode` turns any record of :mod:`swarmsearch.comms.messages` into its frames
(several for a long terrain update or building list), :func:`encode_terrain` the
frames of a terrain update with the cells each carries. Encoding is a pure function
of the message: the header's packet sequence byte is ``(seq + part) mod 256``.

The wire format is :mod:`swarmsearch.comms.wire` (header, ids, sizes) and
:mod:`swarmsearch.comms.terrain_cells` (the quantised cell records); the way back is
:mod:`swarmsearch.comms.decoder`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from swarmsearch.comms.dialect import mavlink
from swarmsearch.comms.messages import (
    MODES,
    BuildingList,
    MappingAimpoint,
    Message,
    ModeReport,
    SearchClaim,
    SearchResult,
    StateReport,
    TerrainUpdate,
)
from swarmsearch.comms.terrain_cells import (
    _CELL,
    _CELLS_FIELD_BYTES,
    HEIGHT_STEP_M,
    TERRAIN_CELLS_PER_FRAME,
    _ages,
    _terrain_groups,
    sigma_codes,
)
from swarmsearch.comms.wire import (
    _MAX_PARTS,
    _NO_BUILDING,
    BUILDINGS_PER_FRAME,
    COMPONENT_ID,
    PROTOCOL_VERSION,
)

__all__ = ["encode", "encode_terrain"]

_F32_MAX = float(np.finfo(np.float32).max)


def _time_ms(t: float) -> int:
    return int(round(t * 1000.0))


def _f32(value: float, what: str) -> float:
    if abs(value) > _F32_MAX:
        raise ValueError(f"{what}: {value} does not fit a float32")
    return value


# ---------------------------------------------------------------------------------------
# Encoding
# ---------------------------------------------------------------------------------------
_MAVS: dict[int, mavlink.MAVLink] = {}


def _mav(sender: int, packet_seq: int) -> mavlink.MAVLink:
    mav = _MAVS.get(sender)
    if mav is None:
        mav = _MAVS[sender] = mavlink.MAVLink(None, srcSystem=sender + 1, srcComponent=COMPONENT_ID)
    # The packet sequence is set, not incremented, so the frames depend on the message
    # alone (pymavlink's _pack reads mav.seq and leaves it).
    mav.seq = packet_seq & 0xFF
    return mav


def _pack(msg: Message, part: int, mav_msg: mavlink.MAVLink_message) -> bytes:
    return mav_msg.pack(_mav(msg.sender, msg.seq + part))


def encode_terrain(msg: TerrainUpdate) -> list[tuple[bytes, NDArray[np.int64]]]:
    """The frames of a terrain update, each with the flat cell indices it carries.

    The same frames as :func:`encode`; a sender keeps the indices so that it can mark a
    refused frame's cells changed again without reading its own bytes back.

    >>> u = TerrainUpdate(0, 1, 2.0, np.arange(30), np.zeros(30), np.full(30, 0.01),
    ...                   np.full(30, 2.0))
    >>> [(len(f), idx.size) for f, idx in encode_terrain(u)]
    [(260, 26), (62, 4)]
    """
    n = msg.n_cells
    groups = _terrain_groups(msg.height) if n else [np.arange(0)]
    if len(groups) > _MAX_PARTS:
        raise ValueError(
            f"TerrainUpdate: {n} cells need {len(groups)} frames, more than {_MAX_PARTS}; "
            f"send at most {_MAX_PARTS * TERRAIN_CELLS_PER_FRAME} cells per update"
        )
    time_ms = _time_ms(msg.t)
    ages = _ages(time_ms, msg.time)
    sig = sigma_codes(msg.variance)
    frames = []
    for part, g in enumerate(groups):
        rec = np.empty(g.size, _CELL)
        if g.size:
            h = msg.height[g]
            ref = math.floor(float(h.min()))
            rec["h"] = np.rint((h - ref) / HEIGHT_STEP_M)
        else:
            ref = 0
        rec["idx"] = msg.flat_idx[g]
        rec["age"] = ages[g]
        rec["sigma"] = sig[g]
        cells = rec.tobytes().ljust(_CELLS_FIELD_BYTES, b"\0")
        m = mavlink.MAVLink_swarmsearch_terrain_message(
            PROTOCOL_VERSION,
            msg.seq,
            time_ms,
            part,
            len(groups),
            g.size,
            msg.grid_id,
            ref,
            cells,
        )
        frames.append((_pack(msg, part, m), msg.flat_idx[g]))
    return frames


def _encode_buildings(msg: BuildingList) -> list[bytes]:
    b = msg.buildings
    k = BUILDINGS_PER_FRAME
    parts = max(1, math.ceil(len(b) / k))
    if parts > _MAX_PARTS:
        raise ValueError(f"BuildingList: at most {_MAX_PARTS * k} buildings, got {len(b)}")
    time_ms = _time_ms(msg.t)
    frames = []
    for part in range(parts):
        chunk = b[part * k : (part + 1) * k]
        pad = k - len(chunk)

        def col(get, chunk=chunk, pad=pad, what=""):
            return [_f32(get(r), what) for r in chunk] + [0.0] * pad

        m = mavlink.MAVLink_swarmsearch_buildings_message(
            PROTOCOL_VERSION,
            msg.seq,
            time_ms,
            part,
            parts,
            len(chunk),
            len(b),
            [r.building_id for r in chunk] + [0] * pad,
            col(lambda r: r.center_xy[0], what="BuildingRecord.center_xy"),
            col(lambda r: r.center_xy[1], what="BuildingRecord.center_xy"),
            col(lambda r: r.length_m, what="BuildingRecord.length_m"),
            col(lambda r: r.width_m, what="BuildingRecord.width_m"),
            col(lambda r: r.heading_rad, what="BuildingRecord.heading_rad"),
            col(lambda r: r.height_m, what="BuildingRecord.height_m"),
        )
        frames.append(_pack(msg, part, m))
    return frames


def encode(message: Message) -> list[bytes]:
    """The MAVLink 2 frames of one message, in order (several for long ones).

    Parameters
    ----------
    message : Message
        Any record of :mod:`swarmsearch.comms.messages`.

    Returns
    -------
    list of bytes
        One frame per fragment, each at most 267 bytes (unsigned).

    Raises
    ------
    ValueError
        If the message does not fit the wire format: more than 255 fragments, or a
        float beyond float32.

    Examples
    --------
    >>> frames = encode(StateReport(0, 1, 2.5, (1.0, 2.0, 22.9), (3.0, 0.0, 0.0), 0.5))
    >>> len(frames), len(frames[0]), frames[0][0] == 0xFD
    (1, 47, True)
    >>> from swarmsearch.comms.decoder import decode
    >>> decode(frames)[0].position
    (1.0, 2.0, 22.899999618530273)
    """
    time_ms = _time_ms(getattr(message, "t", 0.0))
    v = PROTOCOL_VERSION
    if isinstance(message, TerrainUpdate):
        return [frame for frame, _ in encode_terrain(message)]
    if isinstance(message, BuildingList):
        return _encode_buildings(message)
    if isinstance(message, StateReport):
        vals = [*message.position, *message.velocity, message.heading]
        for x in vals:
            _f32(x, "StateReport")
        m = mavlink.MAVLink_swarmsearch_state_message(v, message.seq, time_ms, *vals)
    elif isinstance(message, ModeReport):
        m = mavlink.MAVLink_swarmsearch_mode_message(
            v, message.seq, time_ms, MODES.index(message.mode)
        )
    elif isinstance(message, SearchClaim):
        bid = _NO_BUILDING if message.building_id is None else message.building_id
        m = mavlink.MAVLink_swarmsearch_claim_message(v, message.seq, time_ms, bid)
    elif isinstance(message, SearchResult):
        xyz = message.fugitive_xyz if message.found else (math.nan,) * 3
        for x in xyz:
            _f32(x, "SearchResult.fugitive_xyz")
        m = mavlink.MAVLink_swarmsearch_result_message(
            v, message.seq, time_ms, message.building_id, int(message.found), *xyz
        )
    elif isinstance(message, MappingAimpoint):
        for x in message.xy:
            _f32(x, "MappingAimpoint.xy")
        m = mavlink.MAVLink_swarmsearch_aimpoint_message(v, message.seq, time_ms, *message.xy)
    else:
        raise ValueError(f"encode: expected a swarmsearch message, got {type(message).__name__}")
    return [_pack(message, 0, m)]
