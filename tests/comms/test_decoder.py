"""Decoder: reassembly, loss and duplicates, foreign and bad frames, fuzzed input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from swarmsearch.comms.decoder import Decoder, decode
from swarmsearch.comms.dialect import mavlink
from swarmsearch.comms.encoding import encode
from swarmsearch.comms.messages import (
    BuildingList,
    BuildingRecord,
    Message,
    ModeReport,
    SearchClaim,
    StateReport,
    TerrainUpdate,
)
from swarmsearch.comms.terrain_cells import _CELL, TERRAIN_CELLS_PER_FRAME, grid_id
from swarmsearch.comms.wire import COMPONENT_ID, DecodeError
from swarmsearch.geometry.grid import GridSpec

from .codec_cases import FUZZ, any_messages, assert_terrain_within_bounds


# ---------------------------------------------------------------------------------------
# Reassembly, loss, duplicates
# ---------------------------------------------------------------------------------------
def _terrain(n: int, seq: int = 5, sender: int = 2, grid: int = 0) -> TerrainUpdate:
    return TerrainUpdate(
        sender,
        seq,
        50.0,
        np.arange(n) * 3,
        np.linspace(0.0, 30.0, n),
        np.full(n, 0.09),
        np.full(n, 49.0),
        grid_id=grid,
    )


def test_stream_split_anywhere_gives_the_same_messages():
    msgs = [
        _terrain(70),
        StateReport(1, 6, 50.0, (1, 2, 3), (0, 0, 0), 0.0),
        BuildingList(1, 7, 51.0, tuple(BuildingRecord(i, (i, i), 2, 1, 0, 9) for i in range(12))),
        ModeReport(2, 8, 52.0, "CORRAL"),
    ]
    stream = b"".join(f for m in msgs for f in encode(m))
    rng = np.random.default_rng(4)
    cuts = np.sort(rng.choice(len(stream), 25, replace=False))
    d = Decoder()
    out = []
    for a, b in zip([0, *cuts], [*cuts, len(stream)], strict=True):
        out += d.feed(stream[a:b])
    assert [type(m) for m in out] == [type(m) for m in msgs]
    assert d.error_count == 0 and d.skipped_bytes == 0
    assert_terrain_within_bounds(out[0], msgs[0])
    assert out[2].buildings[11].building_id == 11


def test_lost_fragment_gives_a_partial_update_at_the_next_update_or_flush():
    first, second = _terrain(60, seq=1), _terrain(30, seq=2)
    f1, f2 = encode(first), encode(second)
    d = Decoder()
    assert d.feed_frames([f1[0], f1[2]]) == []  # fragment 1 lost in the air
    got = d.feed_frames(f2)
    assert [m.seq for m in got] == [1, 2]
    assert got[0].n_cells == 60 - TERRAIN_CELLS_PER_FRAME
    assert got[1].n_cells == 30
    assert d.partial_updates == 1
    d.feed_frames(f1[:1])  # a late fragment of an old update: merged later, not lost
    (late,) = d.flush()
    assert late.n_cells == TERRAIN_CELLS_PER_FRAME and d.flush() == []


def test_building_list_only_whole_and_a_repeat_fills_the_gap():
    msg = BuildingList(0, 9, 3.0, tuple(BuildingRecord(i, (0, 0), 1, 1, 0, 1) for i in range(20)))
    frames = encode(msg)
    d = Decoder()
    assert d.feed_frames([frames[0], frames[2]]) == []
    assert d.flush() == []  # building lists are not flushed
    (got,) = d.feed_frames(frames)  # the sender repeats the message
    assert len(got.buildings) == 20
    assert d.feed_frames(frames) == []  # and a third copy is a duplicate
    assert d.duplicates == 2 + 3


def test_an_unfinished_list_is_given_up_when_a_newer_one_begins():
    old = BuildingList(0, 1, 3.0, tuple(BuildingRecord(i, (0, 0), 1, 1, 0, 1) for i in range(10)))
    new = BuildingList(0, 2, 4.0, (BuildingRecord(5, (1, 1), 1, 1, 0, 1),))
    d = Decoder()
    d.feed_frames(encode(old)[:1])
    (got,) = d.feed_frames(encode(new))
    assert got.seq == 2 and d.incomplete_lists == 1


def test_strict_decode_raises_on_a_missing_fragment():
    with pytest.raises(DecodeError, match="incomplete"):
        decode(encode(_terrain(40))[:1])


# ---------------------------------------------------------------------------------------
# Foreign, corrupted and malformed frames
# ---------------------------------------------------------------------------------------
def _recrc(frame: bytes, crc_extra: int) -> bytes:
    body = bytearray(frame[:-2])
    crc = mavlink.x25crc(body[1:])
    crc.accumulate(bytes([crc_extra]))
    return bytes(body) + crc.crc.to_bytes(2, "little")


def _claim_from(system: int, component: int, version: int = 1) -> bytes:
    mav = mavlink.MAVLink(None, srcSystem=system, srcComponent=component)
    return mavlink.MAVLink_swarmsearch_claim_message(version, 1, 1000, 3).pack(mav)


def _heartbeat() -> bytes:
    from pymavlink.dialects.v20 import common

    mav = common.MAVLink(None, srcSystem=1, srcComponent=1)
    return mav.heartbeat_encode(2, 3, 0, 0, 4).pack(mav)


def _modified(edit) -> bytes:
    frame = bytearray(encode(SearchClaim(0, 1, 1.0, 3))[0])
    edit(frame)
    return bytes(frame)


@pytest.mark.parametrize(
    "frame, reason",
    [
        (_heartbeat(), "unknown_id"),  # another dialect's message
        (_recrc(encode(SearchClaim(0, 1, 1.0, 3))[0], 99), "crc"),  # same id, other CRC_EXTRA
        (_claim_from(1, 1), "foreign_component"),  # an autopilot, not our component
        (_claim_from(0, COMPONENT_ID), "foreign_system"),
        (_claim_from(1, COMPONENT_ID, version=2), "version"),
        (_modified(lambda f: f.__setitem__(2, 2)), "incompat_flags"),  # a flag we lack
        (_modified(lambda f: f.__setitem__(2, 3)) + bytes(13), "incompat_flags"),  # signed+?
        # the signed flag set after the fact: the CRC covers the header, so it fails
        (_modified(lambda f: f.__setitem__(2, 1)) + bytes(13), "crc"),
        (_modified(lambda f: f.__setitem__(12, f[12] ^ 0x10)), "crc"),  # a flipped bit
        (encode(SearchClaim(0, 1, 1.0, 3))[0][:-1], "truncated"),
        (b"hello", "garbage"),
    ],
)
def test_foreign_or_corrupted_frames_are_refused_and_counted(frame, reason):
    d = Decoder()
    assert d.feed_frames([frame]) == []
    assert d.errors.get(reason, 0) >= 1, d.errors
    assert d.error_count >= 1
    with pytest.raises(DecodeError, match=reason):
        decode(frame)


def test_signed_frames_decode_like_unsigned_ones_in_datagrams_and_streams():
    from swarmsearch.comms.signing import Signer, SigningKey

    messages = [ModeReport(1, 0, 4.0, "SEARCH"), _terrain(40), SearchClaim(1, 3, 4.0, 7)]
    frames = [f for m in messages for f in encode(m)]
    signed = Signer(SigningKey.generate()).sign_frames(frames, 4.0)
    assert all(len(s) == len(f) + 13 for s, f in zip(signed, frames, strict=True))
    want = Decoder().feed_frames(frames)
    d = Decoder()
    got = d.feed_frames(signed)
    assert d.errors == {} and len(got) == len(want) == 3
    assert [type(m) for m in got] == [type(m) for m in want]
    assert np.array_equal(got[1].flat_idx, want[1].flat_idx)
    stream = b"".join(signed)
    d = Decoder()
    got = d.feed(stream[:100]) + d.feed(stream[100:])  # split inside a signature
    assert d.errors == {} and len(got) == 3
    # the CRC is still checked on a signed frame
    bad = bytearray(signed[0])
    bad[11] ^= 0x01
    d = Decoder()
    assert d.feed_frames([bytes(bad)]) == [] and d.errors == {"crc": 1}


def test_a_valid_frame_with_impossible_contents_is_malformed():
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=COMPONENT_ID)
    bad_mode = mavlink.MAVLink_swarmsearch_mode_message(1, 0, 0, 17).pack(mav)
    nan_state = mavlink.MAVLink_swarmsearch_state_message(1, 0, 0, math.nan, 0, 0, 0, 0, 0, 0).pack(
        mav
    )
    bad_parts = mavlink.MAVLink_swarmsearch_terrain_message(
        1, 0, 0, 3, 2, 0, 0, 0, bytes(234)
    ).pack(mav)
    too_many = mavlink.MAVLink_swarmsearch_terrain_message(
        1, 0, 0, 0, 1, 27, 0, 0, bytes(234)
    ).pack(mav)
    d = Decoder()
    follow = encode(SearchClaim(0, 1, 1.0, 3))[0]
    got = d.feed(bad_mode + nan_state + bad_parts + too_many + follow)
    assert d.errors == {"malformed": 4}
    assert [type(m) for m in got] == [SearchClaim]  # scanning went on after them


@pytest.mark.parametrize(
    "ref, code, ok",
    [
        (30688, 65535, True),  # 31998.7 m: the highest reference never looked at
        (30689, 65535, True),  # 31999.7 m
        (30690, 65535, False),  # 32000.7 m
        (30690, 0, True),
        (32767, 0, False),
        (-31999, 0, True),
        (-32000, 0, False),  # |h| = 32000 m
        (-32000, 1, True),
        (-32768, 65535, True),  # -31457.3 m
    ],
)
def test_terrain_heights_at_the_ends_of_the_reference_range(ref, code, ok):
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=COMPONENT_ID)
    cell = np.zeros(1, dtype=_CELL)
    cell["idx"], cell["h"], cell["age"], cell["sigma"] = 7, code, 0, 10
    cells = cell.tobytes().ljust(234, b"\0")
    frame = mavlink.MAVLink_swarmsearch_terrain_message(1, 0, 1000, 0, 1, 1, 0, ref, cells).pack(
        mav
    )
    d = Decoder()
    got = d.feed_frames([frame])
    if ok:
        assert d.errors == {} and got[0].height[0] == ref + 0.02 * code
    else:
        assert d.errors == {"malformed": 1} and got == []


def test_own_foreign_sender_and_grid_filters():
    own = encode(ModeReport(3, 0, 1.0, "MAP"))
    other = encode(ModeReport(4, 0, 1.0, "MAP"))
    d = Decoder(own_id=3, senders={3, 5})
    assert d.feed_frames(own + other) == []
    assert d.errors == {"own": 1, "foreign_system": 1} and d.error_count == 1
    g = grid_id(GridSpec((0.0, 0.0), 3.048, (10, 10)))
    d = Decoder(grid_id=g)
    assert d.feed_frames(encode(_terrain(5, grid=g + 1))) == []
    assert d.errors == {"grid": 1}
    assert len(d.feed_frames(encode(_terrain(5, grid=g)) + encode(_terrain(5, seq=9)))) == 2


# ---------------------------------------------------------------------------------------
# Fuzz: any bytes in, messages or counted errors out, never another exception
# ---------------------------------------------------------------------------------------
def _accounted(d: Decoder, fed: int, out) -> None:
    assert all(isinstance(m, Message) for m in out)
    assert d.skipped_bytes <= fed


@given(st.binary(max_size=700))
@FUZZ
def test_random_bytes_never_raise(data):
    for mode in ("stream", "datagram"):
        d = Decoder()
        out = d.feed(data) if mode == "stream" else d.feed_frames([data])
        _accounted(d, len(data), out)
        out += d.flush()
        if data and mode == "datagram":
            assert out or d.error_count >= 1


@given(st.binary(max_size=300).map(lambda b: b.replace(b"\xfd", b"\xfd\x10")))
@FUZZ
def test_random_bytes_with_many_frame_starts_never_raise(data):
    d = Decoder()
    _accounted(d, len(data), d.feed_frames([data]))


@given(any_messages, st.data())
@FUZZ
def test_bit_flips_are_always_caught(msg, data):
    frames = encode(msg)
    k = data.draw(st.integers(0, len(frames) - 1))
    frame = bytearray(frames[k])
    bit = data.draw(st.integers(0, 8 * len(frame) - 1))
    frame[bit // 8] ^= 1 << (bit % 8)
    d = Decoder()
    out = d.feed_frames([bytes(frame)]) + d.flush()
    # CRC-16 catches every single-bit error; a flipped start byte is garbage.
    assert out == [] and d.error_count >= 1


@given(any_messages, st.data())
@FUZZ
def test_truncations_never_raise_and_a_following_frame_survives(msg, data):
    frame = encode(msg)[0]
    cut = data.draw(st.integers(0, len(frame) - 1))
    follow = encode(SearchClaim(7, 1, 1.0, 2))[0]
    d = Decoder()
    out = d.feed_frames([frame[:cut] + follow])
    assert [type(m) for m in out] == [SearchClaim]
    if cut:
        assert d.error_count >= 1


@given(st.binary(max_size=200), any_messages)
@FUZZ
def test_a_valid_frame_after_garbage_is_found(garbage, msg):
    frames = encode(msg)
    d = Decoder()
    out = d.feed_frames([garbage + frames[0], *frames[1:]]) + d.flush()
    assert len(out) == 1 and type(out[0]) is type(msg)


def test_a_frame_parsed_once_is_judged_by_each_receiver_on_its_own():
    # The parse is memoised across decoders (a broadcast reaches N - 1 of them); what
    # each receiver decides about the frame must not travel with the cache.
    from swarmsearch.comms import decoder as dec

    frames = encode(ModeReport(1, 0, 4.0, "SEARCH"))
    first, own, foreign = Decoder(), Decoder(own_id=1), Decoder(senders=[2])
    assert first.feed_frames(frames) == [ModeReport(1, 0, 4.0, "SEARCH")]
    assert bytes(frames[0]) in dec._PARSED
    assert own.feed_frames(frames) == [] and own.errors == {"own": 1}
    assert foreign.feed_frames(frames) == [] and foreign.errors == {"foreign_system": 1}
    # A corrupted copy is refused and not cached; the good one still decodes.
    bad = bytearray(frames[0])
    bad[-1] ^= 0xFF
    assert first.feed_frames([bytes(bad)]) == [] and first.errors == {"crc": 1}
    assert bytes(bad) not in dec._PARSED


def _columns(u: TerrainUpdate) -> list:
    return [u.flat_idx, u.height, u.variance, u.time]


def test_every_receiver_of_cached_fragments_gets_the_same_cells():
    # The first receiver to reassemble makes the fragments' arrays; the others (a
    # partial update among them) reassemble from those: the same cells, bit for bit.
    from swarmsearch.comms import decoder as dec

    u = TerrainUpdate(
        2,
        9,
        30.0,
        np.arange(70) * 5,
        np.r_[np.linspace(-31000.0, 31000.0, 35), np.linspace(3.0, 9.0, 35)],
        np.geomspace(1e-4, 5.0, 70),
        np.linspace(20.0, 30.0, 70),
    )
    frames = encode(u)
    assert len(frames) > 3  # regrouped by height: the fragments' references differ
    dec._PARSED.clear()
    fresh = Decoder().feed_frames(frames)[0]
    gap = frames[:1] + frames[2:]  # one fragment lost: a partial update at flush
    dec._PARSED.clear()
    d = Decoder()
    d.feed_frames(gap)
    fresh_gap = d.flush()[0]
    dec._PARSED.clear()
    first = Decoder().feed_frames(frames)[0]  # makes every fragment's arrays
    again = Decoder().feed_frames(frames)[0]
    d = Decoder()
    d.feed_frames(gap)
    partial = d.flush()[0]
    for got, want in [(first, fresh), (again, fresh), (partial, fresh_gap)]:
        for a, b in zip(_columns(got), _columns(want), strict=True):
            assert a.dtype == b.dtype and a.tobytes() == b.tobytes()
    assert partial.n_cells < u.n_cells


def test_the_parse_cache_stays_bounded():
    from swarmsearch.comms import decoder as dec

    d = Decoder()
    for k in range(dec._PARSED_MAX + 50):
        d.feed_frames(encode(StateReport(1, k % 65536, float(k), (k, 0, 0), (0, 0, 0), 0.0)))
    assert len(dec._PARSED) <= dec._PARSED_MAX
    assert d.messages == dec._PARSED_MAX + 50
