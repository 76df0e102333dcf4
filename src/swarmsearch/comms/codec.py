"""Binary codec: messages to MAVLink 2 frames and back, with quantised terrain.

Wire format
-----------
Every message is sent as one or more MAVLink 2 frames of the swarmsearch dialect
(``dialect/swarmsearch.xml``, message ids 43000-43006): a 10-byte header (``0xFD``,
payload length, flags, packet sequence, system id = ``sender + 1``, component id
:data:`COMPONENT_ID`, 24-bit message id), a payload of at most 255 bytes whose trailing
zero bytes MAVLink 2 drops, and a 2-byte CRC-16/MCRF4XX over header and payload seeded
with the message's CRC_EXTRA byte, so a frame of another dialect or another version of
a message fails the checksum. Frames are unsigned (signing can be switched on later:
the decoder then has to accept the 13-byte signature block). The header's packet
sequence byte is ``(seq + part) mod 256``, so that :func:`encode` is a pure function.
Every payload starts with :data:`PROTOCOL_VERSION`, the sender's message ``seq`` and
its time in milliseconds (uint32, the rounding error is at most 0.5 ms).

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

Buildings (``SWARMSEARCH_BUILDINGS``): fragments of up to :data:`BUILDINGS_PER_FRAME`
buildings, float32 fields (relative error <= 2**-24); state, result and aimpoint
positions are float32 as well. A multi-frame message is reassembled by the
:class:`Decoder`.

Decoding
--------
:class:`Decoder` is a stream parser: :meth:`Decoder.feed` takes any bytes (a serial
stream, split anywhere), :meth:`Decoder.feed_frames` takes datagrams (what
:meth:`swarmsearch.comms.network.SimulatedNetwork.deliver` returns). A candidate frame
that fails (bad checksum, unknown id, another component, another protocol version,
impossible contents, truncated) is a :class:`DecodeError`; the decoder counts it by
reason in :attr:`Decoder.errors`, drops it and resynchronises at the next byte, so
valid frames after garbage are still found. It never raises unless built with
``strict=True``.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Collection, Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from swarmsearch.comms.dialect import mavlink
from swarmsearch.comms.messages import (
    MODES,
    BuildingList,
    BuildingRecord,
    MappingAimpoint,
    Message,
    ModeReport,
    SearchClaim,
    SearchResult,
    StateReport,
    TerrainUpdate,
)
from swarmsearch.geometry.grid import GridSpec

__all__ = [
    "AGE_STEP_S",
    "BUILDINGS_PER_FRAME",
    "COMPONENT_ID",
    "DECODE_ERROR_REASONS",
    "FRAME_OVERHEAD_BYTES",
    "HEIGHT_STEP_M",
    "MAX_FRAME_BYTES",
    "MSG_ID",
    "PROTOCOL_VERSION",
    "SIGMA_MIN_M",
    "TERRAIN_CELLS_PER_FRAME",
    "DecodeError",
    "Decoder",
    "FrameInfo",
    "decode",
    "encode",
    "encode_terrain",
    "frame_info",
    "grid_id",
    "max_terrain_cells",
    "sigma_codes",
    "terrain_update_bytes",
]

PROTOCOL_VERSION = 1
"""swarmsearch protocol version in every payload; receivers drop any other."""

COMPONENT_ID = 25
"""MAVLink component id of every swarmsearch frame: MAV_COMP_ID_USER1, "a component on
a privately managed MAVLink network"."""

FRAME_OVERHEAD_BYTES = 12
"""MAVLink 2 header (10) and checksum (2) around each payload, unsigned."""

MAX_FRAME_BYTES = 10 + 255 + 2 + 13
"""Longest MAVLink 2 frame: header, 255-byte payload, checksum, signature block."""

TERRAIN_CELLS_PER_FRAME = 26
"""Cells in a full terrain fragment: 26 records of 9 bytes after a 14-byte preamble
fill 248 of the 255 payload bytes."""

BUILDINGS_PER_FRAME = 9
"""Buildings in a full building-list fragment (26 bytes each, 246-byte payload)."""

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
_MAX_PARTS = 255
_NO_BUILDING = 0xFFFF
_F32_MAX = float(np.finfo(np.float32).max)

# Wire record of one terrain cell, packed and little-endian (9 bytes).
_CELL = np.dtype([("idx", "<u4"), ("h", "<u2"), ("age", "<u2"), ("sigma", "u1")])
_CELLS_FIELD_BYTES = TERRAIN_CELLS_PER_FRAME * _CELL.itemsize  # 234
_TERRAIN_PREAMBLE_BYTES = 14  # payload bytes before the cell records

MSG_ID: dict[type, int] = {
    StateReport: mavlink.MAVLINK_MSG_ID_SWARMSEARCH_STATE,
    ModeReport: mavlink.MAVLINK_MSG_ID_SWARMSEARCH_MODE,
    TerrainUpdate: mavlink.MAVLINK_MSG_ID_SWARMSEARCH_TERRAIN,
    BuildingList: mavlink.MAVLINK_MSG_ID_SWARMSEARCH_BUILDINGS,
    SearchClaim: mavlink.MAVLINK_MSG_ID_SWARMSEARCH_CLAIM,
    SearchResult: mavlink.MAVLINK_MSG_ID_SWARMSEARCH_RESULT,
    MappingAimpoint: mavlink.MAVLINK_MSG_ID_SWARMSEARCH_AIMPOINT,
}
"""MAVLink message id of each message type."""

_TERRAIN_ID = mavlink.MAVLINK_MSG_ID_SWARMSEARCH_TERRAIN
_BUILDINGS_ID = mavlink.MAVLINK_MSG_ID_SWARMSEARCH_BUILDINGS
_STX = mavlink.PROTOCOL_MARKER_V2

DECODE_ERROR_REASONS = (
    "garbage",  # bytes that are not part of any frame
    "truncated",  # a frame cut short (datagram mode)
    "incompat_flags",  # signed or with flags this receiver does not understand
    "unknown_id",  # a message id outside the dialect
    "crc",  # checksum mismatch: corrupted, or another dialect's message
    "foreign_system",  # system id 0 (not a sender) or a sender not accepted
    "foreign_component",  # not from COMPONENT_ID
    "own",  # our own frame coming back (counted, not an error of the link)
    "version",  # another protocol version
    "grid",  # terrain for another map grid
    "malformed",  # a valid frame whose contents are impossible
    "incomplete",  # strict decode(): a multi-frame message missing fragments
)
"""Why a candidate frame was refused; :attr:`Decoder.errors` counts by these keys."""


class DecodeError(ValueError):
    """A frame that cannot be accepted; ``reason`` is one of :data:`DECODE_ERROR_REASONS`."""

    def __init__(self, reason: str, detail: str) -> None:
        super().__init__(f"{reason}: {detail}")
        self.reason = reason


# ---------------------------------------------------------------------------------------
# Field offsets inside each payload, for peeking without a full decode
# ---------------------------------------------------------------------------------------
def _offsets(cls: type) -> dict[str, int]:
    out = {}
    pos = 0
    for i, name in enumerate(cls.ordered_fieldnames):
        out[name] = pos
        pos += struct.calcsize("<" + chr(cls.native_format[1 + i])) * cls.lengths[i]
    return out


_MAV_CLASS = {msg_id: mavlink.mavlink_map[msg_id] for msg_id in MSG_ID.values()}
_OFFSETS = {msg_id: _offsets(cls) for msg_id, cls in _MAV_CLASS.items()}


@dataclass(frozen=True)
class FrameInfo:
    """What the header and preamble of a frame say, read without checking the CRC."""

    msg_id: int
    sender: int
    seq: int
    part: int
    parts: int
    size: int


def frame_info(frame: bytes) -> FrameInfo | None:
    """Peek at one swarmsearch frame (``None`` if it does not look like one).

    Cheap and unchecked (no CRC): for the network's queue policy and counters and for
    the sender's own bookkeeping, never for trusting contents.

    >>> f = encode(SearchClaim(2, 300, 1.0, 5))[0]
    >>> frame_info(f)
    FrameInfo(msg_id=43004, sender=2, seq=300, part=0, parts=1, size=21)
    """
    if len(frame) < FRAME_OVERHEAD_BYTES or frame[0] != _STX:
        return None
    msg_id = frame[7] | (frame[8] << 8) | (frame[9] << 16)
    offs = _OFFSETS.get(msg_id)
    if offs is None or frame[5] == 0:
        return None
    payload = bytes(frame[10 : 10 + frame[1]]).ljust(255, b"\0")
    seq = payload[offs["msg_seq"]] | (payload[offs["msg_seq"] + 1] << 8)
    if "parts" in offs:
        part, parts = payload[offs["part"]], payload[offs["parts"]]
    else:
        part, parts = 0, 1
    return FrameInfo(msg_id, frame[5] - 1, seq, part, parts, len(frame))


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
    code = np.clip(code, 0, _MAX_AGE_CODE)
    # Floating point may leave the decoded time a hair after the true one; one more
    # step restores "never later".
    late = (_decoded_times(time_ms, code) > t_obs) & (code < _MAX_AGE_CODE)
    code[late] += 1
    return code.astype(np.uint16)


def _decoded_times(time_ms: int, code: NDArray) -> NDArray[np.float64]:
    return time_ms / 1000.0 - AGE_STEP_S * code.astype(np.float64)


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


def _fits_span(h: NDArray[np.float64]) -> bool:
    ref = math.floor(float(h.min()))
    return round((float(h.max()) - ref) / HEIGHT_STEP_M) <= _HEIGHT_SPAN_CODES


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


# ---------------------------------------------------------------------------------------
# Decoding
# ---------------------------------------------------------------------------------------
@dataclass
class _Fragment:
    msg_id: int
    sender: int
    seq: int
    t: float
    part: int
    parts: int
    key_extra: int  # grid id (terrain) or total (buildings): equal in all fragments
    data: object


@dataclass
class _Pending:
    first: _Fragment
    got: dict[int, object]


_PARSER = mavlink.MAVLink(None)


def _checked(frame: bytearray) -> mavlink.MAVLink_message:
    """A candidate frame through pymavlink's checks (flags, id, length, CRC_EXTRA)."""
    flags = frame[2]
    if flags:
        raise DecodeError("incompat_flags", f"incompat_flags 0x{flags:02x} not supported")
    msg_id = frame[7] | (frame[8] << 8) | (frame[9] << 16)
    if msg_id not in _MAV_CLASS:
        raise DecodeError("unknown_id", f"message id {msg_id} is not in the dialect")
    try:
        return _PARSER.decode(frame)
    except mavlink.MAVError as e:
        reason = "crc" if "CRC" in e.message else "malformed"
        raise DecodeError(reason, e.message) from None
    except Exception as e:  # pymavlink's unpacking of a checked frame: never expected
        raise DecodeError("malformed", f"{type(e).__name__}: {e}") from None


def _convert(m: mavlink.MAVLink_message) -> Message | _Fragment:
    """A checked MAVLink message to a swarmsearch message or fragment."""
    if m.get_srcComponent() != COMPONENT_ID:
        raise DecodeError("foreign_component", f"component {m.get_srcComponent()}")
    if m.get_srcSystem() == 0:
        raise DecodeError("foreign_system", "system id 0")
    if m.protocol_version != PROTOCOL_VERSION:
        raise DecodeError("version", f"protocol version {m.protocol_version}")
    msg_id = m.get_msgId()
    sender = m.get_srcSystem() - 1
    seq = m.msg_seq
    time_ms = m.time_ms
    t = time_ms / 1000.0
    try:
        if msg_id == _TERRAIN_ID:
            return _parse_terrain(m, sender, seq, time_ms)
        if msg_id == _BUILDINGS_ID:
            return _parse_buildings(m, sender, seq, t)
        if msg_id == mavlink.MAVLINK_MSG_ID_SWARMSEARCH_STATE:
            return StateReport(sender, seq, t, (m.x, m.y, m.z), (m.vx, m.vy, m.vz), m.heading)
        if msg_id == mavlink.MAVLINK_MSG_ID_SWARMSEARCH_MODE:
            if m.mode >= len(MODES):
                raise DecodeError("malformed", f"mode code {m.mode}")
            return ModeReport(sender, seq, t, MODES[m.mode])
        if msg_id == mavlink.MAVLINK_MSG_ID_SWARMSEARCH_CLAIM:
            bid = None if m.building_id == _NO_BUILDING else m.building_id
            return SearchClaim(sender, seq, t, bid)
        if msg_id == mavlink.MAVLINK_MSG_ID_SWARMSEARCH_RESULT:
            if m.found not in (0, 1):
                raise DecodeError("malformed", f"found = {m.found}")
            xyz = (m.x, m.y, m.z) if m.found else None
            return SearchResult(sender, seq, t, m.building_id, bool(m.found), xyz)
        return MappingAimpoint(sender, seq, t, (m.x, m.y))
    except DecodeError:
        raise
    except ValueError as e:  # a record's own validation (NaN position, ...)
        raise DecodeError("malformed", str(e)) from None


def _check_parts(m: mavlink.MAVLink_message, capacity: int) -> None:
    if not (1 <= m.parts and m.part < m.parts and m.count <= capacity):
        raise DecodeError(
            "malformed", f"fragment {m.part} of {m.parts} with {m.count} items (max {capacity})"
        )


def _parse_terrain(m, sender: int, seq: int, time_ms: int) -> _Fragment:
    _check_parts(m, TERRAIN_CELLS_PER_FRAME)
    rec = np.frombuffer(bytes(m.cells), dtype=_CELL, count=m.count)
    height = m.height_ref + HEIGHT_STEP_M * rec["h"].astype(np.float64)
    if np.any(np.abs(height) >= 32000.0):
        raise DecodeError("malformed", "height beyond 32000 m")
    cells = (
        rec["idx"].astype(np.int64),
        height,
        _VAR_OF_CODE[rec["sigma"]],
        _decoded_times(time_ms, rec["age"]),
    )
    return _Fragment(_TERRAIN_ID, sender, seq, time_ms / 1000.0, m.part, m.parts, m.grid_id, cells)


def _parse_buildings(m, sender: int, seq: int, t: float) -> _Fragment:
    _check_parts(m, BUILDINGS_PER_FRAME)
    k = BUILDINGS_PER_FRAME
    expected = min(k, max(0, m.total - m.part * k))
    if m.count != expected or m.parts != max(1, math.ceil(m.total / k)):
        raise DecodeError(
            "malformed",
            f"building fragment {m.part} of {m.parts}: {m.count} of {m.total} buildings",
        )
    recs = tuple(
        BuildingRecord(
            m.building_id[i], (m.x[i], m.y[i]), m.length[i], m.width[i], m.heading[i], m.height[i]
        )
        for i in range(m.count)
    )
    return _Fragment(_BUILDINGS_ID, sender, seq, t, m.part, m.parts, m.total, recs)


class Decoder:
    """Stream parser: bytes in, messages out; bad frames are counted and dropped.

    Parameters
    ----------
    own_id : int, optional
        The receiving aircraft's id: its own frames coming back (a broadcast medium
        may echo them) are dropped and counted as ``"own"``.
    senders : collection of int, optional
        Aircraft ids to accept; frames from any other system are ``"foreign_system"``.
        Default: any.
    grid_id : int, optional
        :func:`grid_id` of the receiver's map grid; terrain for another grid is
        refused (``"grid"``). Updates that say 0 (unspecified) are accepted.
    strict : bool
        Raise the first :class:`DecodeError` instead of counting it (for tests and
        :func:`decode`).

    Attributes
    ----------
    errors : dict of str to int
        Refused candidate frames by reason (:data:`DECODE_ERROR_REASONS`); a run of
        bytes that belongs to no frame counts once as ``"garbage"``.
    frames, messages : int
        Frames accepted, messages returned.
    partial_updates : int
        Terrain updates returned with fragments missing (lost in the air).
    incomplete_lists : int
        Building lists given up because a newer one from the same sender began.
    duplicates : int
        Fragments (or whole repeated multi-frame messages) already received.
    skipped_bytes : int
        Bytes that were not part of an accepted frame.

    Notes
    -----
    Reassembly: fragments of a multi-frame message are collected per sender and
    message type. A terrain update is returned when its last fragment arrives; if a
    fragment is lost, the fragments that did arrive are returned as a partial update
    when the next terrain update from that sender begins, or at :meth:`flush` (every
    fragment can be merged on its own, so nothing received is thrown away). A building
    list is returned only whole; a repeat of the same message (same ``seq``) fills the
    gaps, so a sender may simply send it again.

    Examples
    --------
    >>> d = Decoder()
    >>> frames = encode(ModeReport(1, 0, 4.0, "SEARCH"))
    >>> d.feed(b"noise" + frames[0][:7]), d.feed(frames[0][7:])
    ([], [ModeReport(sender=1, seq=0, t=4.0, mode='SEARCH')])
    >>> d.errors
    {'garbage': 1}
    """

    def __init__(
        self,
        *,
        own_id: int | None = None,
        senders: Collection[int] | None = None,
        grid_id: int | None = None,
        strict: bool = False,
    ) -> None:
        self.own_id = own_id
        self.senders = None if senders is None else frozenset(int(s) for s in senders)
        self.grid_id = grid_id
        self.strict = strict
        self.errors: dict[str, int] = {}
        self.frames = 0
        self.messages = 0
        self.partial_updates = 0
        self.incomplete_lists = 0
        self.duplicates = 0
        self.skipped_bytes = 0
        self._buf = bytearray()
        self._after_reject = False
        self._pending: dict[tuple[int, int], _Pending] = {}
        self._done: dict[tuple[int, int], int] = {}

    @property
    def error_count(self) -> int:
        """Total refused candidates, all reasons but ``"own"``."""
        return sum(n for r, n in self.errors.items() if r != "own")

    # -- input -----------------------------------------------------------------------
    def feed(self, data: bytes) -> list[Message]:
        """Bytes of a stream, split anywhere; returns the messages completed by them.

        An incomplete frame at the end is kept for the next call.
        """
        self._buf += data
        out: list[Message] = []
        self._scan(final=False, out=out)
        return out

    def feed_frames(self, frames: Iterable[bytes]) -> list[Message]:
        """Datagrams, each parsed on its own (the network delivers whole frames).

        A datagram's trailing bytes that do not make a whole frame are refused
        (``"truncated"``) instead of waiting for the next one.
        """
        out: list[Message] = []
        for frame in frames:
            if self._buf:  # a stream remainder does not continue into datagrams
                self.skipped_bytes += len(self._buf)
                self._buf = bytearray()
                self._reject(DecodeError("truncated", "stream bytes left before a datagram"))
            self._buf += frame
            self._after_reject = False
            self._scan(final=True, out=out)
        return out

    def flush(self) -> list[Message]:
        """Partial terrain updates still waiting for lost fragments, returned now.

        Pending building lists are kept (a repeat may still complete them).
        """
        out: list[Message] = []
        for key in [k for k in self._pending if k[1] == _TERRAIN_ID]:
            self._finish(key, out)
        return out

    # -- internals -------------------------------------------------------------------
    def _reject(self, err: DecodeError) -> None:
        if self.strict:
            raise err
        self.errors[err.reason] = self.errors.get(err.reason, 0) + 1

    def _skip(self, n: int) -> None:
        if n <= 0:
            return
        self.skipped_bytes += n
        if not self._after_reject:
            self._reject(DecodeError("garbage", f"{n} bytes outside any frame"))

    def _scan(self, *, final: bool, out: list[Message]) -> None:
        buf = self._buf
        i = 0
        n = len(buf)
        while i < n:
            j = buf.find(_STX, i)
            if j < 0:
                self._skip(n - i)
                i = n
                break
            self._skip(j - i)
            i = j
            size = None
            if n - j >= 3:
                size = FRAME_OVERHEAD_BYTES + buf[j + 1] + (13 if buf[j + 2] & 1 else 0)
            if size is None or n - j < size:
                if not final:
                    break  # wait for the rest
                self._reject(DecodeError("truncated", f"{n - j} bytes of a frame"))
                self._after_reject = True
                self.skipped_bytes += 1
                i = j + 1
                continue
            frame = buf[j : j + size]
            try:
                m = _checked(frame)
            except DecodeError as err:
                self._reject(err)
                # Resynchronise at the next byte, not after the claimed length: a
                # corrupted length byte must not swallow the frames that follow.
                self._after_reject = True
                self.skipped_bytes += 1
                i = j + 1
                continue
            # The checksum holds, so the frame's bounds are real: whatever is decided
            # about its contents, scanning goes on after it.
            i = j + size
            self._after_reject = False
            try:
                self._accept(_convert(m), out)
            except DecodeError as err:
                self.skipped_bytes += size
                self._reject(err)
                continue
            self.frames += 1
        self._buf = buf[i:]

    def _accept(self, item: Message | _Fragment, out: list[Message]) -> None:
        sender = item.sender
        if self.own_id is not None and sender == self.own_id:
            raise DecodeError("own", f"our own frame (sender {sender})")
        if self.senders is not None and sender not in self.senders:
            raise DecodeError("foreign_system", f"sender {sender} is not accepted")
        if not isinstance(item, _Fragment):
            self._emit(item, out)
            return
        if (
            item.msg_id == _TERRAIN_ID
            and self.grid_id is not None
            and item.key_extra not in (0, self.grid_id)
        ):
            raise DecodeError("grid", f"grid id {item.key_extra}, ours is {self.grid_id}")
        key = (sender, item.msg_id)
        pend = self._pending.get(key)
        if pend is not None and pend.first.seq != item.seq:
            self._finish(key, out)
            pend = None
        if pend is None:
            if self._done.get(key) == item.seq:
                self.duplicates += 1
                return
            pend = self._pending[key] = _Pending(item, {})
        else:
            f = pend.first
            if (item.parts, item.t, item.key_extra) != (f.parts, f.t, f.key_extra):
                raise DecodeError(
                    "malformed", f"fragment {item.part} disagrees with its message {item.seq}"
                )
        if item.part in pend.got:
            self.duplicates += 1
            return
        pend.got[item.part] = item.data
        if len(pend.got) == item.parts:
            self._finish(key, out)

    def _finish(self, key: tuple[int, int], out: list[Message]) -> None:
        pend = self._pending.pop(key)
        f = pend.first
        complete = len(pend.got) == f.parts
        if complete:
            self._done[key] = f.seq
        parts = [pend.got[p] for p in sorted(pend.got)]
        if f.msg_id == _TERRAIN_ID:
            if not complete:
                self.partial_updates += 1
            cols = [np.concatenate([p[c] for p in parts]) for c in range(4)]
            msg = TerrainUpdate(f.sender, f.seq, f.t, *cols, grid_id=f.key_extra)
        else:
            if not complete:
                self.incomplete_lists += 1
                return
            msg = BuildingList(f.sender, f.seq, f.t, tuple(b for p in parts for b in p))
        self._emit(msg, out)

    def _emit(self, msg: Message, out: list[Message]) -> None:
        self.messages += 1
        out.append(msg)

    def pending_fragments(self) -> int:
        """Fragments held for messages not yet complete."""
        return sum(len(p.got) for p in self._pending.values())


def decode(frames: bytes | Iterable[bytes]) -> list[Message]:
    """Decode complete frames, strictly: any refused frame or missing fragment raises.

    Parameters
    ----------
    frames : bytes or iterable of bytes
        A byte string of whole frames, or a list of frames (what :func:`encode` gives).

    Raises
    ------
    DecodeError
        On the first bad frame, or if a multi-frame message is incomplete.

    >>> decode(encode(SearchClaim(0, 1, 2.0, None)))
    [SearchClaim(sender=0, seq=1, t=2.0, building_id=None)]
    """
    d = Decoder(strict=True)
    if isinstance(frames, bytes | bytearray | memoryview):
        out = d.feed_frames([bytes(frames)])
    else:
        out = d.feed_frames(frames)
    if d.pending_fragments():
        raise DecodeError("incomplete", f"{d.pending_fragments()} fragments of unfinished messages")
    return out
