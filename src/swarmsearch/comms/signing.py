"""MAVLink 2 message signing of radio frames: a team key, a signer, a verifier.

The MAVLink 2 signing scheme (mavlink.io, "Message signing"): a signed frame has the
``MAVLINK_IFLAG_SIGNED`` incompat flag (``0x01``) set in its header, its CRC computed
over that header, and a 13-byte signature block after the CRC::

    link id (1 byte) | timestamp (6 bytes, little-endian) | tag (6 bytes)

The timestamp counts 10-microsecond units since 2015-01-01 00:00 UTC (:data:`EPOCH_2015`)
and must grow strictly within each *stream*, a (system id, component id, link id)
triple; the tag is the first 48 bits of SHA-256(secret key + header + payload + CRC +
link id + timestamp). Every aircraft of a team holds the same 32-byte
:class:`SigningKey`.

:class:`Signer` signs an aircraft's outgoing frames (:func:`sign_frame` one at a time)
with strictly increasing timestamps; :class:`Verifier` checks incoming frames before
the decoder sees them and refuses them as ``"unsigned"``, ``"bad_signature"`` or
``"replay"`` (:data:`REFUSAL_REASONS`). :class:`LinkSigning` is the pair one agent's
radio endpoint holds (:class:`swarmsearch.agent.link.AgentLink`).

Two deliberate departures from pymavlink's ``MAVLink.check_signature``:

* **The tag is checked first**, and a stream's timestamp advances only on a frame whose
  tag is good. pymavlink records the timestamp before it compares the tag, so one
  forged frame carrying a genuine sender's ids and a far-future timestamp makes every
  later genuine frame of that stream look like a replay: the sender is locked out.
* **One stream per radio queue class.** A radio that queues control frames before
  terrain, and puts a new state report in the place of the queued one
  (:class:`~swarmsearch.comms.network.SimulatedNetwork`), transmits an aircraft's frames
  in another order than they were signed; on one stream the strict replay rule would
  then refuse a frame that was merely overtaken. :func:`stream_link_id` gives each
  class (state, other control, terrain) its own link id, so that each stream stays in
  order on the air.

The key is never shown: ``repr`` and ``str`` of a :class:`SigningKey` (and of
everything holding one) say only that it is a key, and nothing here logs it.
"""

from __future__ import annotations

import hashlib
import hmac
import secrets
import struct
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

from swarmsearch.comms.dialect import mavlink
from swarmsearch.comms.wire import MSG_ID
from swarmsearch.errors import InputError
from swarmsearch.fileio import atomic_write_bytes

__all__ = [
    "EPOCH_2015",
    "EPOCH_OFFSET",
    "KEY_BYTES",
    "LINK_CONTROL",
    "LINK_STATE",
    "LINK_TERRAIN",
    "NEW_STREAM_WINDOW",
    "REFUSAL_REASONS",
    "SIGNATURE_BYTES",
    "SIGNED_FLAG",
    "LinkSigning",
    "Signer",
    "SigningKey",
    "Verdict",
    "Verifier",
    "frame_timestamp",
    "sign_frame",
    "stream_link_id",
    "strip_signature",
    "wall_timestamp",
]

KEY_BYTES = 32
"""Length of a team's secret key, bytes."""

SIGNATURE_BYTES = 13
"""The signature block after a signed frame's CRC: link id, timestamp, tag."""

SIGNED_FLAG = mavlink.MAVLINK_IFLAG_SIGNED
"""The incompat flag (``0x01``) of a signed frame."""

EPOCH_2015 = datetime(2015, 1, 1, tzinfo=UTC)
"""Timestamp zero of MAVLink signing: 2015-01-01 00:00 UTC."""

EPOCH_OFFSET = int((datetime(2020, 1, 1, tzinfo=UTC) - EPOCH_2015).total_seconds()) * 100_000
"""Signing timestamp of simulated time 0: 2020-01-01 00:00 UTC, in 10-microsecond units
after :data:`EPOCH_2015` (157,766,400 s). A fixed date keeps simulated runs
deterministic, and a plausible one keeps the timestamps what a reader expects."""

NEW_STREAM_WINDOW = 6_000_000
"""How far (10-microsecond units, 60 s) a new stream's first timestamp may lag the
newest one a verifier accepted (the MAVLink rule)."""

REFUSAL_REASONS = ("unsigned", "bad_signature", "replay")
"""Why a :class:`Verifier` refuses a frame:

* ``"unsigned"``: not a signed MAVLink 2 frame (no signed flag, not a frame at all);
* ``"bad_signature"``: the tag does not match (a forgery, another key, a corrupted
  frame) or the signature block is not where the header says;
* ``"replay"``: a good tag, but the timestamp is not newer than the last accepted one
  of its stream, or a new stream starts more than 60 s in the past."""

LINK_CONTROL, LINK_STATE, LINK_TERRAIN = 0, 1, 2
"""Link ids of an aircraft's three streams (see :func:`stream_link_id`)."""

_STX = mavlink.PROTOCOL_MARKER_V2
_HEADER = 10
_MIN_SIGNED = _HEADER + 2 + SIGNATURE_BYTES
_STATE_ID = mavlink.MAVLINK_MSG_ID_SWARMSEARCH_STATE
_TERRAIN_ID = mavlink.MAVLINK_MSG_ID_SWARMSEARCH_TERRAIN
_OUR_IDS = frozenset(MSG_ID.values())
_CLOCKS = ("sim", "wall")


def wall_timestamp() -> int:
    """Now, as a signing timestamp (10-microsecond units since :data:`EPOCH_2015`)."""
    return (time.time_ns() - int(EPOCH_2015.timestamp()) * 1_000_000_000) // 10_000


# ---------------------------------------------------------------------------------------
# The key
# ---------------------------------------------------------------------------------------
class SigningKey:
    """A team's 32-byte secret. Its ``repr`` and ``str`` never show the bytes.

    Parameters
    ----------
    secret : bytes
        Exactly :data:`KEY_BYTES` bytes.

    Examples
    --------
    >>> key = SigningKey(bytes(range(32)))
    >>> key
    SigningKey(<32-byte secret>)
    >>> key == SigningKey(bytes(range(32))), len(key.secret)
    (True, 32)
    """

    __slots__ = ("_secret",)

    def __init__(self, secret: bytes) -> None:
        if not isinstance(secret, bytes | bytearray) or len(secret) != KEY_BYTES:
            # The message names the length only, never the bytes.
            n = len(secret) if isinstance(secret, bytes | bytearray) else type(secret).__name__
            raise ValueError(f"SigningKey: expected {KEY_BYTES} bytes, got {n}")
        self._secret = bytes(secret)

    @classmethod
    def generate(cls) -> SigningKey:
        """A fresh random key (the operating system's CSPRNG, :mod:`secrets`)."""
        return cls(secrets.token_bytes(KEY_BYTES))

    @classmethod
    def load(cls, path: str | Path) -> SigningKey:
        """The key in a file: exactly 32 raw bytes, or 64 hex digits and an optional newline.

        Raises
        ------
        InputError
            The file cannot be read or holds anything else (one line naming the file
            and what was expected; never the file's contents).
        """
        p = Path(path)
        try:
            data = p.read_bytes()
        except OSError as exc:
            raise InputError(str(p), "", f"cannot read the key file ({exc.strerror})") from None
        if len(data) == KEY_BYTES:
            return cls(data)
        text = data[:-1] if data.endswith(b"\n") else data
        text = text[:-1] if text.endswith(b"\r") else text
        if len(text) == 2 * KEY_BYTES:
            try:
                return cls(bytes.fromhex(text.decode("ascii")))
            except (UnicodeDecodeError, ValueError):
                pass
        raise InputError(
            str(p),
            "",
            f"expected a signing key: exactly {KEY_BYTES} raw bytes, or {2 * KEY_BYTES} "
            f"hex digits and an optional newline; got {len(data)} bytes that are neither",
        )

    def write(self, path: str | Path) -> Path:
        """Write the key as 64 hex digits and a newline, atomically, mode 0600.

        The temporary file is created 0600 (:func:`tempfile.mkstemp`) and renamed over
        ``path``, so the key is never readable by others, not even briefly, and a
        reader never sees half a key. Returns the path.
        """
        # mkstemp's mode is 0600 already; said again, whatever the umask
        return atomic_write_bytes(path, self._secret.hex().encode("ascii") + b"\n", mode=0o600)

    @property
    def secret(self) -> bytes:
        """The 32 secret bytes (for a MAVLink library's signing state; never print them)."""
        return self._secret

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SigningKey):
            return NotImplemented
        return hmac.compare_digest(self._secret, other._secret)

    __hash__ = None  # type: ignore[assignment]  # a key is no dict key (nor in a log)

    def __repr__(self) -> str:
        return f"SigningKey(<{KEY_BYTES}-byte secret>)"

    __str__ = __repr__


# ---------------------------------------------------------------------------------------
# One frame
# ---------------------------------------------------------------------------------------
def _crc_extra(msg_id: int) -> int:
    cls = mavlink.mavlink_map.get(msg_id)
    if cls is None:
        raise ValueError(f"message id {msg_id} is not in the swarmsearch dialect")
    return cls.crc_extra


def _crc(header_and_payload: bytes, msg_id: int) -> bytes:
    crc = mavlink.x25crc(header_and_payload[1:])
    crc.accumulate(bytes((_crc_extra(msg_id),)))
    return struct.pack("<H", crc.crc)


def _msg_id(frame: bytes) -> int:
    return frame[7] | (frame[8] << 8) | (frame[9] << 16)


def _tag(key: SigningKey, signed_part: bytes) -> bytes:
    return hashlib.sha256(key.secret + signed_part).digest()[:6]


def sign_frame(frame: bytes, key: SigningKey, *, link_id: int, timestamp: int) -> bytes:
    """The signed form of one unsigned MAVLink 2 frame.

    Parameters
    ----------
    frame : bytes
        One whole unsigned frame of the swarmsearch dialect (what
        :func:`~swarmsearch.comms.encoding.encode` makes).
    key : SigningKey
    link_id : int
        0-255.
    timestamp : int
        10-microsecond units since :data:`EPOCH_2015`, ``0 <= timestamp < 2**48``.

    Returns
    -------
    bytes
        The frame with the signed flag, its CRC recomputed over the new header, and the
        13-byte signature block: :data:`SIGNATURE_BYTES` longer.
    """
    if len(frame) < _HEADER + 2 or frame[0] != _STX:
        raise ValueError("sign_frame: expected a MAVLink 2 frame")
    if frame[2] & SIGNED_FLAG:
        raise ValueError("sign_frame: the frame is already signed")
    if len(frame) != _HEADER + frame[1] + 2:
        raise ValueError(
            f"sign_frame: {len(frame)} bytes, the header says {_HEADER + frame[1] + 2}"
        )
    if not 0 <= link_id <= 255:
        raise ValueError(f"sign_frame: link_id {link_id} is not in 0-255")
    if not 0 <= timestamp < 1 << 48:
        raise ValueError(f"sign_frame: timestamp {timestamp} does not fit 48 bits")
    head = bytearray(frame[:-2])
    head[2] |= SIGNED_FLAG
    signed = bytes(head) + _crc(head, _msg_id(frame)) + bytes((link_id,))
    signed += timestamp.to_bytes(6, "little")
    return signed + _tag(key, signed)


def strip_signature(frame: bytes) -> bytes:
    """The unsigned frame a signed one was made from (flag cleared, CRC recomputed).

    Exactly the bytes :func:`~swarmsearch.comms.encoding.encode` gave before
    :func:`sign_frame`; an unsigned frame is returned as it is. The sender uses it to
    find its bookkeeping of a frame the radio refused
    (:class:`~swarmsearch.agent.terrain_outbox.TerrainOutbox`).
    """
    frame = bytes(frame)
    if len(frame) < _MIN_SIGNED or frame[0] != _STX or not frame[2] & SIGNED_FLAG:
        return frame
    head = bytearray(frame[: _HEADER + frame[1]])
    head[2] &= ~SIGNED_FLAG & 0xFF
    return bytes(head) + _crc(head, _msg_id(frame))


def frame_timestamp(frame: bytes) -> tuple[int, int] | None:
    """``(link id, timestamp)`` of a signed frame's signature block, unchecked; else None."""
    if len(frame) < _MIN_SIGNED or not frame[2] & SIGNED_FLAG:
        return None
    block = frame[-SIGNATURE_BYTES:]
    return block[0], int.from_bytes(block[1:7], "little")


def stream_link_id(frame: bytes) -> int:
    """The link id an aircraft signs a frame with: one stream per radio queue class.

    :data:`LINK_STATE` for state reports (a newer one takes the queued one's place),
    :data:`LINK_TERRAIN` for terrain (queued behind control), :data:`LINK_CONTROL` for
    every other message; within each class the radio keeps the order, so each stream's
    timestamps reach the receiver increasing.
    """
    msg_id = _msg_id(frame) if len(frame) >= _HEADER else -1
    if msg_id == _STATE_ID:
        return LINK_STATE
    if msg_id == _TERRAIN_ID:
        return LINK_TERRAIN
    return LINK_CONTROL


# ---------------------------------------------------------------------------------------
# Sending
# ---------------------------------------------------------------------------------------
def _check_clock(clock: str) -> str:
    if clock not in _CLOCKS:
        raise ValueError(f"clock: expected one of {', '.join(_CLOCKS)}, got {clock!r}")
    return clock


class Signer:
    """Signs one aircraft's outgoing frames with strictly increasing timestamps.

    Parameters
    ----------
    key : SigningKey
        The team key.
    clock : {"sim", "wall"}
        ``"sim"`` (deterministic): a frame sent at simulated time ``t_s`` is stamped
        ``EPOCH_OFFSET + round(t_s * 1e5)``; ``"wall"`` (real-time flight): the wall
        clock (:func:`wall_timestamp`), ``t_s`` ignored. Either way a stamp not above
        the previous one (frames of one tick, a clock step back) becomes previous + 1.
    link_base : int
        Added to :func:`stream_link_id` (0-253): a second radio of the same aircraft
        would use other link ids.

    Attributes
    ----------
    last_timestamp : int
        The newest stamp used (-1 before the first frame); one counter for all the
        aircraft's streams, so each of them increases too.
    frames_signed : int
    """

    def __init__(self, key: SigningKey, *, clock: str = "sim", link_base: int = 0) -> None:
        if not isinstance(key, SigningKey):
            raise ValueError(f"key: expected a SigningKey, got {type(key).__name__}")
        if not 0 <= link_base <= 253:
            raise ValueError(f"link_base: expected 0-253, got {link_base}")
        self.key = key
        self.clock = _check_clock(clock)
        self.link_base = int(link_base)
        self.last_timestamp = -1
        self.frames_signed = 0

    def next_timestamp(self, t_s: float) -> int:
        """The stamp of the next frame sent at simulated time ``t_s`` (s)."""
        base = wall_timestamp() if self.clock == "wall" else EPOCH_OFFSET + round(t_s * 1e5)
        ts = max(base, self.last_timestamp + 1)
        self.last_timestamp = ts
        return ts

    def sign(self, frame: bytes, t_s: float) -> bytes:
        """One frame signed, sent at ``t_s`` (s)."""
        self.frames_signed += 1
        link = self.link_base + stream_link_id(frame)
        return sign_frame(frame, self.key, link_id=link, timestamp=self.next_timestamp(t_s))

    def sign_frames(self, frames: Iterable[bytes], t_s: float) -> list[bytes]:
        """Frames signed in order, sent at ``t_s`` (s)."""
        return [self.sign(f, t_s) for f in frames]

    def __repr__(self) -> str:
        return f"Signer(clock={self.clock!r}, last_timestamp={self.last_timestamp})"


# ---------------------------------------------------------------------------------------
# Receiving
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Verdict:
    """What a :class:`Verifier` made of one frame.

    Attributes
    ----------
    frame : bytes or None
        The frame, when accepted.
    reason : str or None
        One of :data:`REFUSAL_REASONS` when refused.
    stream : tuple of (int, int, int) or None
        ``(system id, component id, link id)`` of a frame with a signature block.
    timestamp : int or None
    """

    frame: bytes | None
    reason: str | None
    stream: tuple[int, int, int] | None = None
    timestamp: int | None = None

    @property
    def accepted(self) -> bool:
        return self.reason is None


@dataclass
class Verifier:
    """Checks incoming frames before the decoder: tag first, then the replay window.

    Parameters
    ----------
    key : SigningKey
        The team key.
    clock : {"sim", "wall"}
        With ``"wall"`` a new stream is also compared with the wall clock (a frame more
        than 60 s older than now is a replay even before anything was accepted);
        ``"sim"`` compares with accepted frames only.

    Attributes
    ----------
    streams : dict of (int, int, int) to int
        The last accepted timestamp of each ``(system id, component id, link id)``.
    newest : int
        The newest timestamp accepted on any stream (-1: none yet).
    accepted : int
        Frames accepted.
    refused : dict of str to int
        Frames refused, by :data:`REFUSAL_REASONS` (every key present).

    Notes
    -----
    A frame is accepted when (1) it is one whole MAVLink 2 frame with the signed flag,
    (2) its tag is SHA-256(key + frame up to the tag)[:6], and (3) its timestamp is
    above its stream's last accepted one or, on a stream not seen before, at most
    :data:`NEW_STREAM_WINDOW` below :attr:`newest`. Only then does the stream's
    timestamp advance: a refused frame changes nothing (see the module docstring for
    the lock-out this prevents). The CRC is the decoder's to check.
    """

    key: SigningKey
    clock: str = "sim"
    streams: dict[tuple[int, int, int], int] = field(default_factory=dict, repr=False)
    newest: int = -1
    accepted: int = 0
    refused: dict[str, int] = field(default_factory=lambda: dict.fromkeys(REFUSAL_REASONS, 0))

    def __post_init__(self) -> None:
        if not isinstance(self.key, SigningKey):
            raise ValueError(f"key: expected a SigningKey, got {type(self.key).__name__}")
        _check_clock(self.clock)

    def _refuse(self, reason: str, stream=None, timestamp=None) -> Verdict:
        self.refused[reason] += 1
        return Verdict(None, reason, stream, timestamp)

    def verify(self, frame: bytes) -> Verdict:
        """Accept or refuse one frame (one datagram holding exactly one frame)."""
        frame = bytes(frame)
        if len(frame) < _MIN_SIGNED or frame[0] != _STX or not frame[2] & SIGNED_FLAG:
            return self._refuse("unsigned")
        block = frame[-SIGNATURE_BYTES:]
        stream = (frame[5], frame[6], block[0])
        timestamp = int.from_bytes(block[1:7], "little")
        if len(frame) != _HEADER + frame[1] + 2 + SIGNATURE_BYTES:
            return self._refuse("bad_signature", stream, timestamp)
        # Tag first: nothing a forger sends may move a stream's window.
        if not hmac.compare_digest(_tag(self.key, frame[:-6]), block[7:]):
            return self._refuse("bad_signature", stream, timestamp)
        last = self.streams.get(stream)
        if last is not None:
            if timestamp <= last:
                return self._refuse("replay", stream, timestamp)
        else:
            reference = self.newest
            if self.clock == "wall":
                reference = max(reference, wall_timestamp())
            if timestamp + NEW_STREAM_WINDOW < reference:
                return self._refuse("replay", stream, timestamp)
        self.streams[stream] = timestamp
        self.newest = max(self.newest, timestamp)
        self.accepted += 1
        return Verdict(frame, None, stream, timestamp)

    def filter(self, datagrams: Iterable[bytes]) -> list[bytes]:
        """The accepted frames of ``datagrams``, in order; refusals are counted.

        Each datagram holds one frame or several whole frames back to back (each
        found by its header's length); bytes that make no whole frame are refused as
        ``"unsigned"``.
        """
        out: list[bytes] = []
        for data in datagrams:
            for frame in _split(bytes(data)):
                v = self.verify(frame)
                if v.frame is not None:
                    out.append(v.frame)
        return out

    @property
    def refused_count(self) -> int:
        """Frames refused, all reasons."""
        return sum(self.refused.values())


def _split(data: bytes) -> list[bytes]:
    """A datagram's frames by their header lengths; a remainder that is no whole frame
    is returned as one piece (the verifier refuses it)."""
    out = []
    i = 0
    while i < len(data):
        if len(data) - i >= 3 and data[i] == _STX:
            size = _HEADER + data[i + 1] + 2 + (SIGNATURE_BYTES if data[i + 2] & 1 else 0)
            if len(data) - i >= size:
                out.append(data[i : i + size])
                i += size
                continue
        out.append(data[i:])
        break
    return out


@dataclass
class LinkSigning:
    """One aircraft's signing: its :class:`Signer` and :class:`Verifier` under one key.

    Build with :meth:`for_team`; hand to :class:`swarmsearch.agent.link.AgentLink`
    (``signing=``) or :class:`swarmsearch.agent.Agent` (``signing=``).
    """

    key: SigningKey
    signer: Signer
    verifier: Verifier

    @classmethod
    def for_team(cls, key: SigningKey, *, clock: str = "sim") -> LinkSigning:
        """A fresh signer and verifier of ``key``, both on ``clock`` ("sim" or "wall")."""
        return cls(key, Signer(key, clock=clock), Verifier(key, clock=clock))

    def __repr__(self) -> str:
        return f"LinkSigning(key={self.key!r}, clock={self.signer.clock!r})"
