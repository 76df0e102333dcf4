"""MAVLink 2 signing: the key file, signer and verifier, the lock-out attack, pymavlink."""

from __future__ import annotations

import os
import stat

import numpy as np
import pytest

from swarmsearch import fileio
from swarmsearch.comms import signing as sg
from swarmsearch.comms.decoder import Decoder
from swarmsearch.comms.dialect import mavlink
from swarmsearch.comms.encoding import encode
from swarmsearch.comms.messages import (
    BuildingList,
    BuildingRecord,
    ModeReport,
    SearchClaim,
    StateReport,
    TerrainUpdate,
)
from swarmsearch.comms.signing import (
    EPOCH_OFFSET,
    NEW_STREAM_WINDOW,
    SIGNATURE_BYTES,
    LinkSigning,
    Signer,
    SigningKey,
    Verifier,
    sign_frame,
    strip_signature,
)
from swarmsearch.comms.wire import COMPONENT_ID
from swarmsearch.errors import InputError

KEY = SigningKey(bytes(range(1, 33)))
OTHER = SigningKey(bytes(32))
YEAR = 365 * 86400 * 100_000  # signing-timestamp units


def _frames(sender: int = 1) -> list[bytes]:
    terrain = TerrainUpdate(
        sender, 4, 2.0, np.arange(40) * 2, np.linspace(0, 9, 40), np.full(40, 0.01),
        np.full(40, 1.5),
    )  # fmt: skip
    return [
        *encode(StateReport(sender, 1, 2.0, (1.0, 2.0, 22.9), (3.0, 0.0, 0.0), 0.5)),
        *encode(ModeReport(sender, 2, 2.0, "MAP")),
        *encode(SearchClaim(sender, 3, 2.0, 7)),
        *encode(terrain),
    ]


# ---------------------------------------------------------------------------------------
# The key
# ---------------------------------------------------------------------------------------
def test_a_key_is_never_shown_by_repr_str_or_its_holders():
    key = SigningKey.generate()
    hexed = key.secret.hex()
    signing = LinkSigning.for_team(key)
    for text in (repr(key), str(key), f"{key}", repr(signing), repr(signing.signer),
                 repr(signing.verifier)):  # fmt: skip
        assert hexed not in text and hexed.upper() not in text
        assert repr(key.secret) not in text
    assert repr(key) == "SigningKey(<32-byte secret>)"
    with pytest.raises(TypeError):
        hash(key)  # no dict key, no set member


def test_generated_keys_are_32_random_bytes():
    a, b = SigningKey.generate(), SigningKey.generate()
    assert len(a.secret) == 32 and a != b
    with pytest.raises(ValueError, match="expected 32 bytes, got 31") as err:
        SigningKey(b"x" * 31)
    assert "xxx" not in str(err.value)


def test_a_key_file_is_written_0600_atomically_and_loads_back(tmp_path):
    key = SigningKey.generate()
    path = key.write(tmp_path / "sub" / "team.key")
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert path.read_bytes() == key.secret.hex().encode() + b"\n"
    assert SigningKey.load(path) == key
    assert sorted(p.name for p in path.parent.iterdir()) == ["team.key"]  # no temp left
    # replacing an existing key keeps 0600 even under a permissive umask
    old = os.umask(0)
    try:
        SigningKey.generate().write(path)
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o600


def test_written_key_is_never_world_readable_even_while_written(tmp_path, monkeypatch):
    modes = []
    real_fdopen = os.fdopen

    def spy(fd, *args, **kwargs):
        modes.append(stat.S_IMODE(os.fstat(fd).st_mode))
        return real_fdopen(fd, *args, **kwargs)

    monkeypatch.setattr(fileio.os, "fdopen", spy)  # the key is written by fileio
    old = os.umask(0)
    try:
        KEY.write(tmp_path / "team.key")
    finally:
        os.umask(old)
    assert modes == [0o600]  # the temp file had the final mode before a byte was written


@pytest.mark.parametrize(
    "content",
    [
        bytes(range(32)),
        bytes(range(32)).hex().encode(),
        bytes(range(32)).hex().encode() + b"\n",
        bytes(range(32)).hex().upper().encode() + b"\r\n",
    ],
)
def test_a_key_file_holds_raw_bytes_or_hex(tmp_path, content):
    p = tmp_path / "k"
    p.write_bytes(content)
    assert SigningKey.load(p) == SigningKey(bytes(range(32)))


@pytest.mark.parametrize(
    "content",
    [
        b"",
        bytes(31),
        bytes(33),
        b"ab" * 31 + b"\n",
        b"zz" * 32,
        b"ab" * 32 + b"\n\n",
        "é".encode() * 32,
    ],
)
def test_a_bad_key_file_is_one_input_error_naming_it(tmp_path, content):
    p = tmp_path / "bad.key"
    p.write_bytes(content)
    with pytest.raises(InputError) as err:
        SigningKey.load(p)
    text = str(err.value)
    assert str(p) in text and "32 raw bytes" in text and "64 hex digits" in text
    assert "\n" not in text


def test_a_missing_key_file_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match=r"nokey.*cannot read the key file"):
        SigningKey.load(tmp_path / "nokey")


# ---------------------------------------------------------------------------------------
# One frame
# ---------------------------------------------------------------------------------------
def test_sign_frame_sets_the_flag_recomputes_the_crc_and_appends_the_block():
    frame = encode(ModeReport(1, 2, 2.0, "MAP"))[0]
    signed = sign_frame(frame, KEY, link_id=7, timestamp=0x0102030405)
    assert len(signed) == len(frame) + SIGNATURE_BYTES
    assert signed[2] == 0x01 and signed[3 : 10 + frame[1]] == frame[3 : 10 + frame[1]]
    assert signed[10 + frame[1] : 12 + frame[1]] != frame[-2:]  # the CRC covers the flag
    assert signed[-13] == 7 and signed[-12:-6] == (0x0102030405).to_bytes(6, "little")
    assert sg.frame_timestamp(signed) == (7, 0x0102030405)
    assert strip_signature(signed) == frame and strip_signature(frame) == frame
    with pytest.raises(ValueError, match="already signed"):
        sign_frame(signed, KEY, link_id=0, timestamp=1)
    with pytest.raises(ValueError, match="48 bits"):
        sign_frame(frame, KEY, link_id=0, timestamp=1 << 48)


def test_round_trip_through_verifier_and_decoder_gives_the_same_messages():
    frames = _frames()
    signer = Signer(KEY)
    signed = signer.sign_frames(frames, 2.0)
    v = Verifier(KEY)
    accepted = v.filter(signed)
    assert accepted == signed and v.accepted == len(signed) and v.refused_count == 0
    assert [type(m) for m in Decoder().feed_frames(accepted)] == [
        type(m) for m in Decoder().feed_frames(frames)
    ]
    assert [strip_signature(f) for f in signed] == frames


def test_frames_of_one_datagram_are_checked_one_by_one():
    signed = Signer(KEY).sign_frames(_frames()[:3], 1.0)
    v = Verifier(KEY)
    assert v.filter([b"".join(signed) + b"\xfd\x05"]) == signed
    assert v.refused == {"unsigned": 1, "bad_signature": 0, "replay": 0}  # the stub


def test_sim_clock_stamps_are_simulated_time_and_strictly_increase():
    s = Signer(KEY)
    signed = s.sign_frames(_frames(), 2.5)
    stamps = [sg.frame_timestamp(f)[1] for f in signed]
    assert stamps[0] == EPOCH_OFFSET + 250_000
    assert stamps == list(range(stamps[0], stamps[0] + len(stamps)))  # bumped within a tick
    assert sg.frame_timestamp(s.sign(_frames()[1], 2.54))[1] == EPOCH_OFFSET + 254_000
    # the same inputs give the same bytes (a deterministic run stays deterministic)
    assert Signer(KEY).sign_frames(_frames(), 2.5) == signed


def test_wall_clock_stamps_follow_the_wall_clock():
    s = Signer(KEY, clock="wall")
    before = sg.wall_timestamp()
    a, b = (sg.frame_timestamp(s.sign(_frames()[1], 0.0))[1] for _ in range(2))
    assert before <= a < b <= sg.wall_timestamp() + 1
    assert a > EPOCH_OFFSET + 4 * YEAR  # after 2024: a real date
    with pytest.raises(ValueError, match="clock"):
        Signer(KEY, clock="gps")


def test_each_radio_queue_class_is_its_own_stream():
    signed = Signer(KEY).sign_frames(_frames(), 1.0)
    links = [sg.frame_timestamp(f)[0] for f in signed]
    assert links[:3] == [sg.LINK_STATE, sg.LINK_CONTROL, sg.LINK_CONTROL]
    assert set(links[3:]) == {sg.LINK_TERRAIN}


# ---------------------------------------------------------------------------------------
# Refusals
# ---------------------------------------------------------------------------------------
def test_unsigned_and_garbage_frames_are_refused_as_unsigned():
    v = Verifier(KEY)
    assert v.verify(_frames()[1]).reason == "unsigned"
    assert v.verify(b"hello").reason == "unsigned"
    assert v.filter([_frames()[0], b""]) == []
    assert v.refused["unsigned"] == 3 and v.accepted == 0


@pytest.mark.parametrize("where", [12, 20, -13, -10, -1, 5])  # payload, link, stamp, tag, sysid
def test_a_tampered_byte_anywhere_is_a_bad_signature(where):
    signed = bytearray(Signer(KEY).sign(_frames()[2], 1.0))
    signed[where] ^= 0x20
    v = Verifier(KEY)
    verdict = v.verify(bytes(signed))
    assert verdict.reason == "bad_signature" and not verdict.accepted
    assert v.streams == {} and v.newest == -1  # a refused frame moves nothing


def test_a_frame_signed_with_another_key_or_cut_short_is_a_bad_signature():
    v = Verifier(KEY)
    assert v.verify(Signer(OTHER).sign(_frames()[1], 1.0)).reason == "bad_signature"
    good = Signer(KEY).sign(_frames()[1], 1.0)
    cut = good[:12] + good[13:]  # the header's length no longer matches
    assert v.verify(cut).reason == "bad_signature"
    assert v.refused["bad_signature"] == 2


def test_a_replayed_or_older_frame_of_a_stream_is_a_replay():
    s = Signer(KEY)
    first, second = s.sign_frames(_frames()[1:3], 1.0)  # one stream (control)
    v = Verifier(KEY)
    assert v.verify(first).accepted and v.verify(second).accepted
    assert v.verify(second).reason == "replay"
    assert v.verify(first).reason == "replay"
    assert v.refused == {"unsigned": 0, "bad_signature": 0, "replay": 2}
    # another sender's stream with the same stamps is its own stream
    other = Signer(KEY).sign_frames(_frames(sender=2)[1:3], 1.0)
    assert [v.verify(f).accepted for f in other] == [True, True]


def test_a_new_stream_may_lag_the_newest_by_at_most_60_s():
    v = Verifier(KEY)
    assert v.verify(Signer(KEY).sign(_frames(sender=1)[1], 100.0)).accepted
    late = Signer(KEY).sign(_frames(sender=2)[1], 100.0 - 60.0)  # exactly 60 s behind
    older = Signer(KEY).sign(_frames(sender=3)[1], 100.0 - 60.01)
    assert v.verify(late).accepted
    assert v.verify(older).reason == "replay"
    assert NEW_STREAM_WINDOW == 60 * 100_000


def test_a_wall_clock_verifier_refuses_a_stream_recorded_long_ago():
    v = Verifier(KEY, clock="wall")
    stale = sign_frame(_frames()[1], KEY, link_id=0, timestamp=sg.wall_timestamp() - 2 * 6_000_000)
    assert v.verify(stale).reason == "replay"
    assert v.verify(Signer(KEY, clock="wall").sign(_frames()[1], 0.0)).accepted


# ---------------------------------------------------------------------------------------
# The lock-out attack (issue 11): a forged far-future stamp must not silence a sender
# ---------------------------------------------------------------------------------------
def _forged_future(genuine: bytes) -> bytes:
    """The genuine frame's header and ids, a stamp ten years ahead, a made-up tag."""
    link, ts = sg.frame_timestamp(genuine)
    forged = sign_frame(strip_signature(genuine), OTHER, link_id=link, timestamp=ts + 10 * YEAR)
    return forged


def test_a_forged_far_future_frame_does_not_lock_the_genuine_sender_out():
    sender = Signer(KEY)
    v = Verifier(KEY)
    assert v.verify(sender.sign(_frames()[1], 1.0)).accepted
    forged = _forged_future(sender.sign(_frames()[1], 1.04))
    assert forged[5:7] == bytes((2, COMPONENT_ID))  # the genuine sender's system and component
    verdict = v.verify(forged)
    assert verdict.reason == "bad_signature"
    assert v.newest < EPOCH_OFFSET + YEAR  # the window did not move
    assert v.verify(sender.sign(_frames()[1], 1.08)).accepted  # still heard
    assert v.verify(sender.sign(_frames()[2], 1.12)).accepted


def test_pymavlinks_check_signature_is_locked_out_by_that_frame():
    """Documents pymavlink's behaviour (the reason our Verifier checks the tag first):
    its check_signature records the stream's timestamp before it compares the tag."""
    sender = Signer(KEY)
    mav = mavlink.MAVLink(None)
    mav.signing.secret_key = KEY.secret
    mav.signing.sign_outgoing = False
    assert mav.decode(bytearray(sender.sign(_frames()[1], 1.0))) is not None
    with pytest.raises(mavlink.MAVError, match="signature"):
        mav.decode(bytearray(_forged_future(sender.sign(_frames()[1], 1.04))))
    genuine = sender.sign(_frames()[1], 1.08)
    try:
        mav.decode(bytearray(genuine))
    except mavlink.MAVError:
        locked_out = True
    else:
        locked_out = False
    if not locked_out:
        pytest.skip("this pymavlink checks the tag before the timestamp")
    assert mav.signing.badsig_count == 2  # the forgery and then the genuine frame
    assert Verifier(KEY).verify(genuine).accepted  # ours, for contrast


# ---------------------------------------------------------------------------------------
# Oracle: pymavlink
# ---------------------------------------------------------------------------------------
def _pymavlink_receiver() -> mavlink.MAVLink:
    mav = mavlink.MAVLink(None)
    mav.signing.secret_key = KEY.secret
    mav.signing.sign_outgoing = False
    return mav


def test_frames_we_sign_pass_pymavlinks_signature_check():
    mav = _pymavlink_receiver()
    signed = Signer(KEY).sign_frames(_frames(), 3.0)
    got = [mav.decode(bytearray(f)) for f in signed]
    assert mav.signing.goodsig_count == len(signed) and mav.signing.badsig_count == 0
    assert all(m.get_signed() for m in got)
    assert got[1].get_type() == "SWARMSEARCH_MODE" and got[1].msg_seq == 2
    # and pymavlink refuses one we signed with another key
    with pytest.raises(mavlink.MAVError, match="signature"):
        _pymavlink_receiver().decode(bytearray(Signer(OTHER).sign(_frames()[1], 3.0)))


def test_frames_pymavlink_signs_pass_our_verifier_and_decoder():
    mav = mavlink.MAVLink(None, srcSystem=3, srcComponent=COMPONENT_ID)
    mav.signing.secret_key = KEY.secret
    mav.signing.sign_outgoing = True
    mav.signing.link_id = 4
    mav.signing.timestamp = EPOCH_OFFSET + 12_345
    records = [BuildingRecord(i, (10.0 * i, 5.0), 8.0, 6.0, 0.1, 7.0) for i in range(3)]
    msgs = [
        mavlink.MAVLink_swarmsearch_mode_message(1, 0, 1000, 2),
        mavlink.MAVLink_swarmsearch_claim_message(1, 1, 1000, 9),
    ]
    frames = [m.pack(mav) for m in msgs]
    ours = encode(BuildingList(2, 2, 1.0, tuple(records)))[0]
    mav.seq = ours[4]
    frames.append(
        mavlink.MAVLink_swarmsearch_buildings_message(
            1, 2, 1000, 0, 1, 3, 3, [0, 1, 2, 0, 0, 0, 0, 0, 0],
            [r.center_xy[0] for r in records] + [0.0] * 6, [5.0] * 3 + [0.0] * 6,
            [8.0] * 3 + [0.0] * 6, [6.0] * 3 + [0.0] * 6, [0.1] * 3 + [0.0] * 6,
            [7.0] * 3 + [0.0] * 6,
        ).pack(mav)
    )  # fmt: skip
    assert all(f[2] == 0x01 for f in frames)
    assert strip_signature(frames[2]) == ours  # the same frame as our encoder's
    v = Verifier(KEY)
    accepted = v.filter(frames)
    assert accepted == frames and v.streams == {(3, COMPONENT_ID, 4): EPOCH_OFFSET + 12_347}
    d = Decoder()
    got = d.feed_frames(accepted)
    assert d.errors == {} and [type(m).__name__ for m in got] == [
        "ModeReport", "SearchClaim", "BuildingList",
    ]  # fmt: skip
    assert got[2].buildings == Decoder().feed_frames([ours])[0].buildings
    assert v.filter(frames) == [] and v.refused["replay"] == 3  # pymavlink's, replayed
