"""Decoding: MAVLink 2 frames back to swarmsearch messages, a stream parser.

:class:`Decoder` is a stream parser: :meth:`Decoder.feed` takes any bytes (a serial
stream, split anywhere), :meth:`Decoder.feed_frames` takes datagrams (what
:meth:`swarmsearch.comms.network.SimulatedNetwork.deliver` returns). A candidate frame
that fails (bad checksum, unknown id, another component, another protocol version,
impossible contents, truncated) is a :class:`~swarmsearch.comms.wire.DecodeError`; the
decoder counts it by reason in :attr:`Decoder.errors`, drops it and resynchronises at
the next byte, so valid frames after garbage are still found. It never raises unless
built with ``strict=True``. :func:`decode` is the strict one-shot form.

Signed frames (MAVLink 2 signing, :mod:`swarmsearch.comms.signing`) decode like unsigned
ones: the decoder skips their 13-byte signature block and does not check it. On a team
that signs, the :class:`~swarmsearch.comms.signing.Verifier` checks every frame before
it reaches the decoder; without one (the default) both kinds decode.

The wire format is :mod:`swarmsearch.comms.wire` (header, ids, sizes, refusal reasons)
and :mod:`swarmsearch.comms.terrain_cells` (the quantised cell records); the way there
is :mod:`swarmsearch.comms.encoding`.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from swarmsearch.comms.dialect import mavlink
from swarmsearch.comms.framing import PlainFields, plain_fields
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
from swarmsearch.comms.terrain_cells import (
    _CELL,
    _VAR_OF_CODE,
    HEIGHT_STEP_M,
    TERRAIN_CELLS_PER_FRAME,
    _decoded_times,
)
from swarmsearch.comms.wire import (
    _BUILDINGS_ID,
    _MAV_CLASS,
    _NO_BUILDING,
    _STX,
    _TERRAIN_ID,
    BUILDINGS_PER_FRAME,
    COMPONENT_ID,
    FRAME_OVERHEAD_BYTES,
    PROTOCOL_VERSION,
    DecodeError,
)

__all__ = ["Decoder", "decode"]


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


class _Cells:
    """A terrain fragment's cells: its packed records, and their arrays once made.

    Shared through the parse cache by every receiver of the frame: the first one to
    reassemble an update makes the arrays (:func:`_terrain_cells`, all fragments at
    once) and leaves each fragment its share, so the next reassembles by
    concatenation. The arrays are never written (an update copies them).
    """

    __slots__ = ("arrays", "count", "records", "ref", "time_ms")

    def __init__(self, records: bytes, ref: int, count: int, time_ms: int) -> None:
        self.records = records
        self.ref = ref
        self.count = count
        self.time_ms = time_ms
        self.arrays: tuple[NDArray, ...] | None = None


@dataclass
class _Pending:
    first: _Fragment
    got: dict[int, object]


_PARSER = mavlink.MAVLink(None)

# Decoding is a pure function of a frame's bytes, and on a broadcast medium every
# receiver gets the same frame: a team of N decodes each one N - 1 times (the
# simulator's single process held 32 aircraft to a third of real time on this alone).
# So the parse (pymavlink's checks, then the conversion to our message) is memoised by
# the bytes, across decoders. Only what is shared is cached: the messages are frozen
# and a fragment holds bytes and numbers (reassembly makes new arrays); everything a
# receiver decides (own frames, senders, grid, duplicates, reassembly, the counters)
# stays per decoder. Refused frames are not cached. Bounded
# and first-in-first-out, so memory stays flat and the order of eviction is fixed.
_PARSED: dict[bytes, Message | _Fragment] = {}
_PARSED_MAX = 4096


def _parse(frame: bytes) -> Message | _Fragment:
    """``_convert(_checked(frame))``, memoised by the frame's bytes.

    Raises :class:`_Unchecked` (wrapping the DecodeError) when pymavlink's checks refuse
    the frame, and ``_convert``'s DecodeError as it is; neither is cached.
    """
    hit = _PARSED.get(frame)
    if hit is not None:
        return hit
    # A plain frame (a good CRC, flags and length; nearly every frame of a mission)
    # is read directly; anything else goes through pymavlink, which says why not.
    m = plain_fields(frame)
    if m is None:
        try:
            m = _checked(bytearray(frame))  # pymavlink pads a truncated payload in place
        except DecodeError as err:
            raise _Unchecked(err) from None
    item = _convert(m)
    if len(_PARSED) >= _PARSED_MAX:
        del _PARSED[next(iter(_PARSED))]
    _PARSED[frame] = item
    return item


class _Unchecked(Exception):
    """A candidate frame refused by pymavlink's checks (resynchronise at the next byte)."""

    def __init__(self, err: DecodeError) -> None:
        super().__init__(err)
        self.err = err


def _checked(frame: bytearray) -> mavlink.MAVLink_message:
    """A candidate frame through pymavlink's checks (flags, id, length, CRC_EXTRA)."""
    flags = frame[2]
    # A signed frame (the only flag we know) is decoded with its signature block
    # ignored: the agent's Verifier (swarmsearch.comms.signing) checked it before.
    # pymavlink's parser without a secret key checks the CRC over the signed header.
    if flags & ~mavlink.MAVLINK_IFLAG_SIGNED:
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


def _convert(m: mavlink.MAVLink_message | PlainFields) -> Message | _Fragment:
    """A checked MAVLink message (or a plain frame's fields) to a message or fragment."""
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


# Reference heights (int16, m) whose fragment cannot hold a height of 32000 m or more
# in magnitude: the lowest is ref itself, the highest ref + 0.02 m * 65535 < 32000.
_SAFE_REF = (-31999, 30688)


def _parse_terrain(m, sender: int, seq: int, time_ms: int) -> _Fragment:
    """A terrain fragment, checked; its cells stay packed records until reassembly
    (:func:`_terrain_cells` converts all fragments of an update at once)."""
    _check_parts(m, TERRAIN_CELLS_PER_FRAME)
    count = m.count
    records = bytes(m.cells)[: count * _CELL.itemsize]
    ref = m.height_ref
    # A fragment spans ref .. ref + 1310.7 m: only a reference near the int16 ends
    # can reach 32000 m, and only then are the heights looked at.
    if not _SAFE_REF[0] <= ref <= _SAFE_REF[1]:
        height = ref + HEIGHT_STEP_M * np.frombuffer(records, dtype=_CELL)["h"]
        if height.size and np.abs(height).max() >= 32000.0:  # (finite: codes and ref)
            raise DecodeError("malformed", "height beyond 32000 m")
    cells = _Cells(records, ref, count, time_ms)
    return _Fragment(_TERRAIN_ID, sender, seq, time_ms / 1000.0, m.part, m.parts, m.grid_id, cells)


def _terrain_cells(parts: list[_Cells]) -> tuple[NDArray, ...]:
    """``(flat_idx, height, variance, time)`` of terrain fragments, in their order.

    Each value as the fragment's own: ``height = ref + 0.02 m * code`` with the
    fragment's reference, ``time = time_ms / 1000 - 0.1 s * code``. Made once per
    fragment (see :class:`_Cells`).
    """
    if all(p.arrays is not None for p in parts):
        if len(parts) == 1:
            return parts[0].arrays
        return tuple(np.concatenate([p.arrays[c] for p in parts]) for c in range(4))
    rec = np.frombuffer(b"".join(p.records for p in parts), dtype=_CELL)
    if len(parts) == 1:
        ref = parts[0].ref
    else:  # each cell its fragment's reference (exact in float64, as the int is)
        refs = np.array([p.ref for p in parts], dtype=np.float64)
        ref = np.repeat(refs, [p.count for p in parts])
    height = ref + HEIGHT_STEP_M * rec["h"]  # float64 (the codes convert exactly)
    time_ms = parts[0].time_ms  # the same in every fragment of a message (its t)
    cols = (
        rec["idx"].astype(np.int64),
        height,
        _VAR_OF_CODE[rec["sigma"]],
        _decoded_times(time_ms, rec["age"]),
    )
    start = 0
    for p in parts:
        end = start + p.count
        p.arrays = tuple(a[start:end] for a in cols)
        start = end
    return cols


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
        :func:`~swarmsearch.comms.terrain_cells.grid_id` of the receiver's map grid;
        terrain for another grid is refused (``"grid"``). Updates that say 0
        (unspecified) are accepted.
    strict : bool
        Raise the first :class:`~swarmsearch.comms.wire.DecodeError` instead of
        counting it (for tests and :func:`decode`).

    Attributes
    ----------
    errors : dict of str to int
        Refused candidate frames by reason
        (:data:`~swarmsearch.comms.wire.DECODE_ERROR_REASONS`); a run of bytes that
        belongs to no frame counts once as ``"garbage"``.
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
    >>> from swarmsearch.comms.encoding import encode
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
        if not self.errors:  # asked after every delivery; mostly nothing was refused
            return 0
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
            self._after_reject = False
            if type(frame) is bytes and self._whole_frame(frame, out):
                continue
            self._buf += frame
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

    def _whole_frame(self, frame: bytes, out: list[Message]) -> bool:
        """A datagram that is exactly one checked frame, handled as :meth:`_scan` would.

        The datagram network delivers nothing else, so this skips the copies into and
        out of the stream buffer. Returns False, having changed nothing, for any other
        datagram (short, several frames, refused by the checks): :meth:`_scan` then
        takes it, resynchronising byte by byte.
        """
        n = len(frame)
        if n < 3 or frame[0] != _STX:
            return False
        if n != FRAME_OVERHEAD_BYTES + frame[1] + (13 if frame[2] & 1 else 0):
            return False
        try:
            item = _parse(frame)
        except _Unchecked:
            return False
        except DecodeError as err:  # the checksum held but the contents did not
            self.skipped_bytes += n
            self._reject(err)
            return True
        try:
            self._accept(item, out)
        except DecodeError as err:
            self.skipped_bytes += n
            self._reject(err)
            return True
        self.frames += 1
        return True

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
            frame = bytes(buf[j : j + size])
            try:
                item = _parse(frame)
            except _Unchecked as bad:
                self._reject(bad.err)
                # Resynchronise at the next byte, not after the claimed length: a
                # corrupted length byte must not swallow the frames that follow.
                self._after_reject = True
                self.skipped_bytes += 1
                i = j + 1
                continue
            except DecodeError as err:  # the checksum held but the contents did not
                i = j + size
                self._after_reject = False
                self.skipped_bytes += size
                self._reject(err)
                continue
            # The checksum holds, so the frame's bounds are real: whatever is decided
            # about its contents, scanning goes on after it.
            i = j + size
            self._after_reject = False
            try:
                self._accept(item, out)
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
            cols = _terrain_cells(parts)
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
        A byte string of whole frames, or a list of frames (what
        :func:`~swarmsearch.comms.encoding.encode` gives).

    Raises
    ------
    DecodeError
        On the first bad frame, or if a multi-frame message is incomplete.

    >>> from swarmsearch.comms.encoding import encode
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
