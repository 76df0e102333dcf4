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
import struct
from operator import itemgetter

import numpy as np
from numpy.typing import NDArray

from swarmsearch.comms import messages
from swarmsearch.comms.dialect import mavlink
from swarmsearch.comms.framing import pack_frame
from swarmsearch.comms.terrain_cells import (
    _CELL,
    _CELLS_FIELD_BYTES,
    HEIGHT_STEP_M,
    TERRAIN_CELLS_PER_FRAME,
    _ages,
    _fragments,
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


def _pack(msg: messages.Message, part: int, mav_msg: mavlink.MAVLink_message) -> bytes:
    """pymavlink's framing (the building list; the rest goes through :func:`_frame`)."""
    return mav_msg.pack(_mav(msg.sender, msg.seq + part))


class _Wire:
    """One message type's payload format: fields in pymavlink's argument order in,
    packed in wire order (the generated ``pack`` without its message object)."""

    __slots__ = ("crc_extra", "msg_id", "order", "struct")

    def __init__(self, cls: type[mavlink.MAVLink_message]) -> None:
        self.msg_id = cls.id
        self.crc_extra = cls.crc_extra
        self.struct = cls.unpacker
        self.order = itemgetter(*(cls.fieldnames.index(n) for n in cls.ordered_fieldnames))


_STATE = _Wire(mavlink.MAVLink_swarmsearch_state_message)
_MODE = _Wire(mavlink.MAVLink_swarmsearch_mode_message)
_CLAIM = _Wire(mavlink.MAVLink_swarmsearch_claim_message)
_RESULT = _Wire(mavlink.MAVLink_swarmsearch_result_message)
_AIMPOINT = _Wire(mavlink.MAVLink_swarmsearch_aimpoint_message)
_TERRAIN = mavlink.MAVLink_swarmsearch_terrain_message
# The terrain payload: its preamble fields (wire order), then the 234 cell bytes.
_TERRAIN_PREAMBLE = struct.Struct("<" + _TERRAIN.native_format[1:-1].decode())


def _frame(wire: _Wire, msg: messages.Message, *fields) -> bytes:
    """The single frame of a fixed-size message, ``fields`` in pymavlink's order."""
    payload = wire.struct.pack(*wire.order(fields))
    return pack_frame(wire.msg_id, wire.crc_extra, payload, msg.seq, msg.sender + 1)


def encode_terrain(msg: messages.TerrainUpdate) -> list[tuple[bytes, NDArray[np.int64]]]:
    """The frames of a terrain update, each with the flat cell indices it carries.

    The same frames as :func:`encode`; a sender keeps the indices so that it can mark a
    refused frame's cells changed again without reading its own bytes back.

    >>> from swarmsearch.comms.messages import TerrainUpdate
    >>> u = TerrainUpdate(0, 1, 2.0, np.arange(30), np.zeros(30), np.full(30, 0.01),
    ...                   np.full(30, 2.0))
    >>> [(len(f), idx.size) for f, idx in encode_terrain(u)]
    [(260, 26), (62, 4)]
    """
    n = msg.n_cells
    order, bounds, refs = _fragments(msg.height)
    parts = len(bounds)
    if parts > _MAX_PARTS:
        raise ValueError(
            f"TerrainUpdate: {n} cells need {parts} frames, more than {_MAX_PARTS}; "
            f"send at most {_MAX_PARTS * TERRAIN_CELLS_PER_FRAME} cells per update"
        )
    time_ms = _time_ms(msg.t)
    idx, h, var, tm = msg.flat_idx, msg.height, msg.variance, msg.time
    if order is not None:
        idx, h, var, tm = idx[order], h[order], var[order], tm[order]
    # Every record at once (each is a function of its own cell and its fragment's
    # reference height), then the fragments as slices of the packed bytes.
    rec = np.empty(n, _CELL)
    if n:
        sizes = [e - s for s, e in bounds]
        rec["h"] = np.rint((h - np.repeat(np.array(refs, dtype=np.float64), sizes)) / HEIGHT_STEP_M)
    rec["idx"] = idx
    rec["age"] = _ages(time_ms, tm)
    rec["sigma"] = sigma_codes(var)
    raw = rec.tobytes()
    size = _CELL.itemsize
    frames = []
    for part, ((s, e), ref) in enumerate(zip(bounds, refs, strict=True)):
        cells = raw[s * size : e * size].ljust(_CELLS_FIELD_BYTES, b"\0")
        # time_ms, msg_seq, grid_id, height_ref, protocol_version, part, parts, count
        payload = _TERRAIN_PREAMBLE.pack(
            time_ms, msg.seq, msg.grid_id, ref, PROTOCOL_VERSION, part, parts, e - s
        )
        frame = pack_frame(
            _TERRAIN.id, _TERRAIN.crc_extra, payload + cells, msg.seq + part, msg.sender + 1
        )
        frames.append((frame, idx[s:e]))
    return frames


def _encode_buildings(msg: messages.BuildingList) -> list[bytes]:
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


def encode(message: messages.Message) -> list[bytes]:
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
    >>> from swarmsearch.comms.messages import StateReport
    >>> frames = encode(StateReport(0, 1, 2.5, (1.0, 2.0, 22.9), (3.0, 0.0, 0.0), 0.5))
    >>> len(frames), len(frames[0]), frames[0][0] == 0xFD
    (1, 47, True)
    >>> from swarmsearch.comms.decoder import decode
    >>> decode(frames)[0].position
    (1.0, 2.0, 22.899999618530273)
    """
    time_ms = _time_ms(getattr(message, "t", 0.0))
    v = PROTOCOL_VERSION
    if isinstance(message, messages.TerrainUpdate):
        return [frame for frame, _ in encode_terrain(message)]
    if isinstance(message, messages.BuildingList):
        return _encode_buildings(message)
    if isinstance(message, messages.StateReport):
        vals = [*message.position, *message.velocity, message.heading]
        for x in vals:
            _f32(x, "StateReport")
        return [_frame(_STATE, message, v, message.seq, time_ms, *vals)]
    if isinstance(message, messages.ModeReport):
        mode = messages.MODES.index(message.mode)
        return [_frame(_MODE, message, v, message.seq, time_ms, mode)]
    if isinstance(message, messages.SearchClaim):
        bid = _NO_BUILDING if message.building_id is None else message.building_id
        return [_frame(_CLAIM, message, v, message.seq, time_ms, bid)]
    if isinstance(message, messages.SearchResult):
        xyz = message.fugitive_xyz if message.found else (math.nan,) * 3
        for x in xyz:
            _f32(x, "SearchResult.fugitive_xyz")
        found = int(message.found)
        return [_frame(_RESULT, message, v, message.seq, time_ms, message.building_id, found, *xyz)]
    if isinstance(message, messages.MappingAimpoint):
        for x in message.xy:
            _f32(x, "MappingAimpoint.xy")
        return [_frame(_AIMPOINT, message, v, message.seq, time_ms, *message.xy)]
    raise ValueError(f"encode: expected a swarmsearch message, got {type(message).__name__}")
