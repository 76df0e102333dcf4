"""The MAVLink 2 wire format of swarmsearch messages: ids, sizes, refusals, peeking.

Every message is sent as one or more MAVLink 2 frames of the swarmsearch dialect
(``dialect/swarmsearch.xml``, message ids 43000-43006): a 10-byte header (``0xFD``,
payload length, flags, packet sequence, system id = ``sender + 1``, component id
:data:`COMPONENT_ID`, 24-bit message id), a payload of at most 255 bytes whose trailing
zero bytes MAVLink 2 drops, and a 2-byte CRC-16/MCRF4XX over header and payload seeded
with the message's CRC_EXTRA byte, so a frame of another dialect or another version of
a message fails the checksum. Frames are encoded unsigned; a team that signs
(:mod:`swarmsearch.comms.signing`) sets the signed flag, recomputes the CRC and appends
the 13-byte signature block, which the decoder skips. The header's packet
sequence byte is ``(seq + part) mod 256``, so that
:func:`~swarmsearch.comms.encoding.encode` is a pure function. Every payload starts
with :data:`PROTOCOL_VERSION`, the sender's message ``seq`` and its time in
milliseconds (uint32, the rounding error is at most 0.5 ms).

Buildings (``SWARMSEARCH_BUILDINGS``): fragments of up to :data:`BUILDINGS_PER_FRAME`
buildings, float32 fields (relative error <= 2**-24); state, result and aimpoint
positions are float32 as well. A multi-frame message is reassembled by the
:class:`~swarmsearch.comms.decoder.Decoder`.

This module holds what both directions share: the constants of the format, the
message id of each message type (:data:`MSG_ID`), the reasons a frame is refused
(:data:`DECODE_ERROR_REASONS`, :class:`DecodeError`) and :func:`frame_info`, a cheap
unchecked look at a frame's header. Its siblings: :mod:`~swarmsearch.comms.terrain_cells`
(the quantised terrain cell records and the byte budget of a terrain update),
:mod:`~swarmsearch.comms.encoding` (messages to frames) and
:mod:`~swarmsearch.comms.decoder` (frames back to messages);
:mod:`~swarmsearch.comms.codec` re-exports all of them.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

from swarmsearch.comms.dialect import mavlink
from swarmsearch.comms.messages import (
    BuildingList,
    MappingAimpoint,
    ModeReport,
    SearchClaim,
    SearchResult,
    StateReport,
    TerrainUpdate,
)

__all__ = [
    "BUILDINGS_PER_FRAME",
    "COMPONENT_ID",
    "DECODE_ERROR_REASONS",
    "FRAME_OVERHEAD_BYTES",
    "MAX_FRAME_BYTES",
    "MSG_ID",
    "PROTOCOL_VERSION",
    "DecodeError",
    "FrameInfo",
    "frame_info",
    "frame_queue_kind",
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
BUILDINGS_PER_FRAME = 9
"""Buildings in a full building-list fragment (26 bytes each, 246-byte payload)."""

# Package-private limits of the format, shared by the encoder and the decoder.
_MAX_PARTS = 255
_NO_BUILDING = 0xFFFF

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
    "incompat_flags",  # flags this receiver does not understand (any but signed)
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


def _peek(frame: bytes) -> tuple[int, dict[str, int]] | None:
    """The message id and payload field offsets of a swarmsearch frame, or None for a
    frame that does not look like one (too short, not MAVLink 2, not our dialect, or
    from system 0)."""
    if len(frame) < FRAME_OVERHEAD_BYTES or frame[0] != _STX:
        return None
    msg_id = frame[7] | (frame[8] << 8) | (frame[9] << 16)
    offs = _OFFSETS.get(msg_id)
    if offs is None or frame[5] == 0:
        return None
    return msg_id, offs


def frame_queue_kind(frame: bytes) -> tuple[int | None, bool]:
    """``(msg_id, last)`` of a frame as :func:`frame_info` reads them (``None`` and True
    for a frame it does not know; ``last``: the message's last part), without building
    its record: the simulated channel asks it of every frame it queues.

    >>> from swarmsearch.comms.encoding import encode
    >>> frame_queue_kind(encode(SearchClaim(2, 300, 1.0, 5))[0])
    (43004, True)
    """
    peek = _peek(frame)
    if peek is None:
        return None, True
    msg_id, offs = peek
    if "parts" not in offs:
        return msg_id, True
    # frame_info zero-pads the payload the header announces (and the frame holds)
    end = min(len(frame), 10 + frame[1])
    k, m = 10 + offs["part"], 10 + offs["parts"]
    part = frame[k] if k < end else 0
    parts = frame[m] if m < end else 0
    return msg_id, part == parts - 1


def frame_info(frame: bytes) -> FrameInfo | None:
    """Peek at one swarmsearch frame (``None`` if it does not look like one).

    Cheap and unchecked (no CRC): for the network's queue policy and counters and for
    the sender's own bookkeeping, never for trusting contents.

    >>> from swarmsearch.comms.encoding import encode
    >>> f = encode(SearchClaim(2, 300, 1.0, 5))[0]
    >>> frame_info(f)
    FrameInfo(msg_id=43004, sender=2, seq=300, part=0, parts=1, size=21)
    """
    peek = _peek(frame)
    if peek is None:
        return None
    msg_id, offs = peek
    payload = bytes(frame[10 : 10 + frame[1]]).ljust(255, b"\0")
    seq = payload[offs["msg_seq"]] | (payload[offs["msg_seq"] + 1] << 8)
    if "parts" in offs:
        part, parts = payload[offs["part"]], payload[offs["parts"]]
    else:
        part, parts = 0, 1
    return FrameInfo(msg_id, frame[5] - 1, seq, part, parts, len(frame))
