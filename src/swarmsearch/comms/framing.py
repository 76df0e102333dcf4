"""MAVLink 2 framing done directly: a payload into a frame, a plain frame's fields out.

pymavlink's own path (a message object, its ``pack``, ``MAVLink.decode``) builds a
header object per frame and packs and unpacks a terrain fragment's 234 cell bytes one
integer at a time; a simulated mission frames and parses tens of thousands of
messages. The two functions here give the very same bytes and the very same field
values, and leave every frame that is not plain to pymavlink:

* :func:`pack_frame`: the frame ``MAVLink_message.pack`` makes of a payload (unsigned:
  signing, :mod:`swarmsearch.comms.signing`, comes after encoding);
* :func:`plain_fields`: the fields of a frame that passes every check of
  ``MAVLink.decode`` (a dialect id, flags 0 or signed, its length, its CRC), or
  ``None`` for any other, which the caller hands to pymavlink to get its exact error.

Only the dialect's fixed-size messages and the terrain fragment are parsed here; the
building list (arrays of floats, sent a few times a mission) always goes through
pymavlink. ``tests/comms/test_framing.py`` checks both against pymavlink.
"""

from __future__ import annotations

import struct
from collections import namedtuple
from operator import itemgetter

from swarmsearch.comms.dialect import mavlink
from swarmsearch.comms.wire import _MAV_CLASS, _TERRAIN_ID, COMPONENT_ID

__all__ = ["PlainFields", "pack_frame", "plain_fields"]

_HEADER = struct.Struct("<BBBBBBBHB")
_STX = mavlink.PROTOCOL_MARKER_V2
_SIGNED = mavlink.MAVLINK_IFLAG_SIGNED
_SIGNATURE_BYTES = mavlink.MAVLINK_SIGNATURE_BLOCK_LEN

if mavlink.mcrf4xx is not None:  # fastcrc, as the generated module uses it
    _mcrf4xx = mavlink.mcrf4xx

    def _crc(data: bytes) -> int:
        return _mcrf4xx(data, 0xFFFF)

else:  # pragma: no cover - fastcrc is a dependency of pymavlink's fast path

    def _crc(data: bytes) -> int:
        return mavlink.x25crc(data).crc


def pack_frame(msg_id: int, crc_extra: int, payload: bytes, packet_seq: int, system: int) -> bytes:
    """One unsigned MAVLink 2 frame, byte for byte what pymavlink's ``pack`` gives.

    Parameters
    ----------
    msg_id : int
        Message id (24 bits).
    crc_extra : int
        The message's CRC_EXTRA byte.
    payload : bytes
        The packed payload (the message class's ``unpacker`` format); its trailing
        zero bytes are dropped, down to one byte, as MAVLink 2 does.
    packet_seq : int
        Header sequence byte (taken mod 256).
    system : int
        Source system id, 1..255 (the component is :data:`~swarmsearch.comms.wire.COMPONENT_ID`).

    Returns
    -------
    bytes
        Header (10), payload, CRC-16/MCRF4XX (2).
    """
    body = payload.rstrip(b"\0") or payload[:1]
    head = _HEADER.pack(
        _STX,
        len(body),
        0,
        0,
        packet_seq & 0xFF,
        system,
        COMPONENT_ID,
        msg_id & 0xFFFF,
        msg_id >> 16,
    )
    frame = head + body
    crc = _crc(frame[1:] + bytes((crc_extra,)))
    return frame + bytes((crc & 0xFF, crc >> 8))


class PlainFields:
    """The fields of a checked frame, read as a pymavlink message would hold them.

    It answers what :func:`swarmsearch.comms.decoder._convert` asks of a message: the
    fields by name (``time_ms``, ``x``, ``cells``...; the terrain ``cells`` as bytes
    rather than a list of ints) and ``get_msgId``, ``get_srcSystem``,
    ``get_srcComponent``. Each message type has its own subclass, a named tuple of
    its fields and the header's ``mav_system`` and ``mav_component``.
    """

    __slots__ = ()
    msg_id = 0
    mav_system: int
    mav_component: int

    def get_msgId(self) -> int:
        return self.msg_id

    def get_srcSystem(self) -> int:
        return self.mav_system

    def get_srcComponent(self) -> int:
        return self.mav_component


def _fields_type(cls: type[mavlink.MAVLink_message]) -> type[PlainFields]:
    fields = namedtuple(cls.msgname, (*cls.fieldnames, "mav_system", "mav_component"))
    return type(
        f"{cls.__name__}_fields", (PlainFields, fields), {"__slots__": (), "msg_id": cls.id}
    )


class _Layout:
    """How to read one message type's payload (its fields in pymavlink's order)."""

    __slots__ = ("crc_extra", "fields", "get", "size", "unpack")

    def __init__(self, cls: type[mavlink.MAVLink_message]) -> None:
        self.crc_extra = bytes((cls.crc_extra,))
        names = cls.fieldnames
        self.fields = _fields_type(cls)
        if cls.id == _TERRAIN_ID:
            # The preamble fields, then the cell records as one bytes object.
            fixed = struct.Struct("<" + cls.native_format[1:-1].decode())
            wire = cls.ordered_fieldnames[:-1]
            self.unpack = fixed.unpack_from
            self.size = cls.unpacker.size
            self.get = itemgetter(*(wire.index(n) for n in names[:-1]))
        else:
            self.unpack = cls.unpacker.unpack_from
            self.size = cls.unpacker.size
            self.get = itemgetter(*(cls.ordered_fieldnames.index(n) for n in names))


# Fixed-size messages (no arrays) and the terrain fragment; not the building list.
_LAYOUTS = {
    msg_id: _Layout(cls)
    for msg_id, cls in _MAV_CLASS.items()
    if msg_id == _TERRAIN_ID or sum(cls.lengths) == len(cls.lengths)
}
_TERRAIN_PREAMBLE = struct.calcsize("<" + _MAV_CLASS[_TERRAIN_ID].native_format[1:-1].decode())


def plain_fields(frame: bytes) -> PlainFields | None:
    """The fields of one whole frame if pymavlink's decode would accept it, else None.

    Accepted here: flags 0 or signed (the signature block is not checked, as the
    decoder's parser has no key), a message id parsed here, a length that matches
    the header, a good CRC. Everything else (and every building list) is ``None``:
    the caller decodes it with pymavlink, which accepts it or says why not.

    Parameters
    ----------
    frame : bytes
        One candidate frame, starting with the 0xFD marker.
    """
    n = len(frame)
    if n < 12 or frame[0] != _STX:
        return None
    flags = frame[2]
    if flags == 0:
        end = n - 2
    elif flags == _SIGNED:
        end = n - 2 - _SIGNATURE_BYTES
    else:
        return None
    if frame[1] != end - 10:
        return None
    msg_id = frame[7] | (frame[8] << 8) | (frame[9] << 16)
    lay = _LAYOUTS.get(msg_id)
    if lay is None:
        return None
    if _crc(frame[1:end] + lay.crc_extra) != frame[end] | (frame[end + 1] << 8):
        return None
    # pymavlink zero-pads a payload cut short by MAVLink 2 truncation to its full size
    # and ignores bytes beyond it.
    payload = frame[10:end]
    if len(payload) < lay.size:
        payload = payload.ljust(lay.size, b"\0")
    values = lay.get(lay.unpack(payload))
    if msg_id == _TERRAIN_ID:
        return lay.fields(*values, payload[_TERRAIN_PREAMBLE : lay.size], frame[5], frame[6])
    return lay.fields(*values, frame[5], frame[6])
