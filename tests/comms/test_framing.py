"""Direct framing: the same bytes as pymavlink's pack, the same fields as its decode."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch.comms import decoder as dec
from swarmsearch.comms.dialect import mavlink
from swarmsearch.comms.encoding import encode
from swarmsearch.comms.framing import pack_frame, plain_fields
from swarmsearch.comms.messages import (
    MODES,
    MappingAimpoint,
    ModeReport,
    SearchClaim,
    SearchResult,
    StateReport,
    TerrainUpdate,
)
from swarmsearch.comms.signing import LinkSigning, SigningKey
from swarmsearch.comms.terrain_cells import _CELL, _CELLS_FIELD_BYTES, _terrain_groups
from swarmsearch.comms.wire import _NO_BUILDING, COMPONENT_ID, PROTOCOL_VERSION

from .codec_cases import FUZZ, any_messages, simple_messages, terrain_updates


def _pymavlink_frames(msg) -> list[bytes]:
    """The frames as pymavlink's own message objects pack them (the former encoder)."""
    mav = mavlink.MAVLink(None, srcSystem=msg.sender + 1, srcComponent=COMPONENT_ID)
    v, seq, ms = PROTOCOL_VERSION, msg.seq, int(round(msg.t * 1000.0))

    def packed(m, part=0):
        mav.seq = (seq + part) & 0xFF
        return m.pack(mav)

    if isinstance(msg, StateReport):
        vals = (*msg.position, *msg.velocity, msg.heading)
        return [packed(mavlink.MAVLink_swarmsearch_state_message(v, seq, ms, *vals))]
    if isinstance(msg, ModeReport):
        code = MODES.index(msg.mode)
        return [packed(mavlink.MAVLink_swarmsearch_mode_message(v, seq, ms, code))]
    if isinstance(msg, SearchClaim):
        bid = _NO_BUILDING if msg.building_id is None else msg.building_id
        return [packed(mavlink.MAVLink_swarmsearch_claim_message(v, seq, ms, bid))]
    if isinstance(msg, SearchResult):
        xyz = msg.fugitive_xyz if msg.found else (math.nan,) * 3
        m = mavlink.MAVLink_swarmsearch_result_message(
            v, seq, ms, msg.building_id, int(msg.found), *xyz
        )
        return [packed(m)]
    if isinstance(msg, MappingAimpoint):
        return [packed(mavlink.MAVLink_swarmsearch_aimpoint_message(v, seq, ms, *msg.xy))]
    assert isinstance(msg, TerrainUpdate)
    from swarmsearch.comms.encoding import _ages, sigma_codes

    groups = _terrain_groups(msg.height) if msg.n_cells else [np.arange(0)]
    ages, sig = _ages(ms, msg.time), sigma_codes(msg.variance)
    out = []
    for part, g in enumerate(groups):
        rec = np.empty(g.size, _CELL)
        ref = math.floor(float(msg.height[g].min())) if g.size else 0
        if g.size:
            rec["h"] = np.rint((msg.height[g] - ref) / 0.02)
        rec["idx"], rec["age"], rec["sigma"] = msg.flat_idx[g], ages[g], sig[g]
        cells = rec.tobytes().ljust(_CELLS_FIELD_BYTES, b"\0")
        m = mavlink.MAVLink_swarmsearch_terrain_message(
            v, seq, ms, part, len(groups), g.size, msg.grid_id, ref, cells
        )
        out.append(packed(m, part))
    return out


@given(st.one_of(simple_messages, terrain_updates(max_cells=80)))
@settings(max_examples=300, deadline=None, derandomize=True)
def test_encode_gives_pymavlinks_bytes(msg):
    assert encode(msg) == _pymavlink_frames(msg)


@given(terrain_updates(max_cells=120, heights=st.floats(-31000.0, 31000.0)))
@FUZZ
def test_terrain_regrouped_by_height_gives_pymavlinks_bytes(msg):
    # Over 1.3 km of relief within 26 cells: fragments regrouped by height.
    assert encode(msg) == _pymavlink_frames(msg)


def test_pack_frame_keeps_one_byte_of_an_all_zero_payload():
    m = mavlink.MAVLink_swarmsearch_claim_message(0, 0, 0, 0)
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=COMPONENT_ID)
    frame = pack_frame(m.id, m.crc_extra, m.unpacker.pack(0, 0, 0, 0), 0, 1)
    assert frame == m.pack(mav)
    assert frame[1] == 1


def _fields_of(m) -> dict:
    return {name: getattr(m, name) for name in m.get_fieldnames()}


def _assert_same_fields(frame: bytes) -> None:
    fast = plain_fields(frame)
    slow = dec._PARSER.decode(bytearray(frame))
    assert fast is not None
    assert (fast.get_msgId(), fast.get_srcSystem(), fast.get_srcComponent()) == (
        slow.get_msgId(),
        slow.get_srcSystem(),
        slow.get_srcComponent(),
    )
    want = _fields_of(slow)
    if "cells" in want:
        want["cells"] = bytes(want["cells"])
    got = {name: getattr(fast, name) for name in want}
    # NaN positions (a "not found" result) compare by their bits
    assert repr(got) == repr(want)


@given(st.one_of(simple_messages, terrain_updates(max_cells=60)))
@FUZZ
def test_plain_fields_are_pymavlinks_fields(msg):
    for frame in encode(msg):
        _assert_same_fields(frame)


def test_signed_frames_are_read_past_their_signature():
    signing = LinkSigning.for_team(SigningKey(bytes(range(32))))
    for msg in (
        StateReport(1, 2, 3.0, (1.0, 2.0, 3.0), (0.0, 0.0, 0.0), 0.5),
        TerrainUpdate(1, 2, 3.0, [5, 9], [1.0, 2.0], [0.01, 0.04], [2.5, 2.9]),
    ):
        for frame in signing.signer.sign_frames(encode(msg), 3.0):
            assert frame[2] == 1
            _assert_same_fields(frame)


@given(any_messages, st.data())
@FUZZ
def test_anything_not_plain_is_left_to_pymavlink(msg, data):
    # A corrupted frame is never read here: None, so pymavlink's decode says why.
    frame = bytearray(encode(msg)[0])
    k = data.draw(st.integers(0, len(frame) - 1))
    frame[k] ^= 1 << data.draw(st.integers(0, 7))
    # (the marker, the length, the flags or the CRC catches every single-bit flip)
    assert plain_fields(bytes(frame)) is None


def test_building_lists_and_other_flags_are_not_plain():
    from swarmsearch.comms.messages import BuildingList, BuildingRecord

    b = BuildingList(0, 1, 2.0, (BuildingRecord(1, (0.0, 0.0), 1.0, 1.0, 0.0, 3.0),))
    assert plain_fields(encode(b)[0]) is None
    frame = bytearray(encode(SearchClaim(0, 1, 1.0, 3))[0])
    frame[2] = 2
    assert plain_fields(bytes(frame)) is None
    assert plain_fields(b"\xfd\x00") is None
