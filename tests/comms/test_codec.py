"""Codec: round trips within the documented quantisation, framing, foreign and bad input."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch.comms import codec
from swarmsearch.comms.codec import (
    BUILDINGS_PER_FRAME,
    COMPONENT_ID,
    TERRAIN_CELLS_PER_FRAME,
    DecodeError,
    Decoder,
    decode,
    encode,
    frame_info,
    grid_id,
    max_terrain_cells,
    terrain_update_bytes,
)
from swarmsearch.comms.dialect import mavlink
from swarmsearch.comms.messages import (
    MAX_TIME_S,
    MODES,
    BuildingList,
    BuildingRecord,
    MappingAimpoint,
    ModeReport,
    SearchClaim,
    SearchResult,
    StateReport,
    TerrainUpdate,
)
from swarmsearch.geometry.grid import GridSpec

DIALECT_DIR = Path(codec.__file__).parent / "dialect"
VAR_MAX = (0.01 * 10 ** (254 / 64)) ** 2
SIGMA_STEP = 10 ** (1 / 64)
FUZZ = settings(max_examples=150, deadline=None, derandomize=True)


def f32(x: float) -> float:
    return float(np.float32(x))


# ---------------------------------------------------------------------------------------
# Strategies
# ---------------------------------------------------------------------------------------
senders = st.integers(0, 254)
seqs = st.integers(0, 2**16 - 1)
times = st.floats(0.0, MAX_TIME_S)
coords = st.floats(-1e5, 1e5, allow_nan=False)
xyz = st.tuples(coords, coords, coords)


LOW_RELIEF = st.floats(-500.0, 800.0)  # fits one fragment's 1310 m span


@st.composite
def terrain_updates(draw, max_cells: int = 90, heights=LOW_RELIEF):
    n = draw(st.integers(0, max_cells))
    t = draw(st.floats(0.0, 1e6))
    idx = draw(st.lists(st.integers(0, 2**32 - 1), min_size=n, max_size=n, unique=True))
    h = draw(st.lists(heights, min_size=n, max_size=n))
    var = draw(
        st.lists(
            st.one_of(st.floats(0.0, 1e5), st.floats(1e-6, 1.0), st.just(math.inf)),
            min_size=n,
            max_size=n,
        )
    )
    age = draw(st.lists(st.floats(0.0, 6000.0), min_size=n, max_size=n))
    tm = np.maximum(t - np.asarray(age, dtype=float), 0.0) if n else np.zeros(0)
    return TerrainUpdate(
        draw(senders), draw(seqs), t, idx, h, var, tm, grid_id=draw(st.integers(0, 65535))
    )


buildings = st.builds(
    BuildingRecord,
    st.integers(0, 65534),
    st.tuples(coords, coords),
    st.floats(0.0, 500.0),
    st.floats(0.0, 500.0),
    st.floats(-math.pi, math.pi),
    st.floats(-100.0, 500.0),
)
building_lists = st.builds(
    BuildingList,
    senders,
    seqs,
    times,
    st.lists(buildings, max_size=40, unique_by=lambda b: b.building_id).map(tuple),
)
simple_messages = st.one_of(
    st.builds(StateReport, senders, seqs, times, xyz, xyz, st.floats(-10.0, 10.0)),
    st.builds(ModeReport, senders, seqs, times, st.sampled_from(MODES)),
    st.builds(SearchClaim, senders, seqs, times, st.one_of(st.none(), st.integers(0, 65534))),
    st.builds(SearchResult, senders, seqs, times, st.integers(0, 65534), st.just(False)),
    st.builds(SearchResult, senders, seqs, times, st.integers(0, 65534), st.just(True), xyz),
    st.builds(MappingAimpoint, senders, seqs, times, st.tuples(coords, coords)),
)
any_messages = st.one_of(simple_messages, building_lists, terrain_updates(max_cells=40))


# ---------------------------------------------------------------------------------------
# Round trips
# ---------------------------------------------------------------------------------------
def assert_header(got, sent) -> None:
    assert type(got) is type(sent)
    assert (got.sender, got.seq) == (sent.sender, sent.seq)
    assert abs(got.t - sent.t) <= 0.0005 + 1e-9


def assert_terrain_within_bounds(got: TerrainUpdate, sent: TerrainUpdate) -> None:
    assert_header(got, sent)
    assert got.grid_id == sent.grid_id
    order = np.argsort(got.flat_idx)
    ref = np.argsort(sent.flat_idx)
    np.testing.assert_array_equal(got.flat_idx[order], sent.flat_idx[ref])
    h, v, tm = got.height[order], got.variance[order], got.time[order]
    h0, v0, tm0 = sent.height[ref], sent.variance[ref], sent.time[ref]
    assert np.all(np.abs(h - h0) <= 0.01 + 1e-9)
    # Variance: never smaller; floor 1e-4; at most one sigma step larger; inf beyond.
    assert np.all(v >= v0)
    mid = (v0 > 1e-4) & (v0 <= VAR_MAX)
    assert np.all(v[mid] <= v0[mid] * SIGMA_STEP**2 * (1 + 1e-12))
    assert np.all(v[v0 <= 1e-4] == pytest.approx(1e-4))
    assert np.all(np.isinf(v[v0 > VAR_MAX]))
    # Time of observation: never later, at most 0.1 s earlier (ages < 6553.5 s).
    assert np.all(tm <= tm0)
    assert np.all(tm > tm0 - 0.1 - 1e-6)


@given(terrain_updates())
@settings(max_examples=120, deadline=None)
def test_terrain_round_trip_within_quantisation(update):
    frames = encode(update)
    assert len(frames) == max(1, math.ceil(update.n_cells / TERRAIN_CELLS_PER_FRAME))
    assert sum(map(len, frames)) <= terrain_update_bytes(update.n_cells)
    (got,) = decode(frames)
    assert_terrain_within_bounds(got, update)


@given(terrain_updates(max_cells=60, heights=st.floats(-31000.0, 31000.0)))
@settings(max_examples=60, deadline=None)
def test_terrain_of_any_relief_round_trips(update):
    # Over 1310 m of relief in one fragment: the encoder regroups cells by height.
    (got,) = decode(encode(update))
    assert_terrain_within_bounds(got, update)


def test_terrain_fragments_are_full_except_the_last():
    n = 3 * TERRAIN_CELLS_PER_FRAME + 5
    u = TerrainUpdate(1, 2, 10.0, np.arange(n), np.full(n, 5.0), np.full(n, 0.04), np.full(n, 9.0))
    frames = encode(u)
    infos = [frame_info(f) for f in frames]
    assert [i.part for i in infos] == [0, 1, 2, 3]
    assert {i.parts for i in infos} == {4}
    assert [len(f) for f in frames[:3]] == [260, 260, 260]
    assert len(frames[3]) == 12 + 14 + 9 * 5


@given(simple_messages)
@settings(max_examples=200, deadline=None)
def test_simple_messages_round_trip(msg):
    frames = encode(msg)
    assert len(frames) == 1
    (got,) = decode(frames)
    assert_header(got, msg)
    if isinstance(msg, StateReport):
        assert got.position == tuple(f32(x) for x in msg.position)
        assert got.velocity == tuple(f32(x) for x in msg.velocity)
        assert got.heading == f32(msg.heading)
    elif isinstance(msg, SearchResult):
        assert (got.building_id, got.found) == (msg.building_id, msg.found)
        if msg.found:
            assert got.fugitive_xyz == tuple(f32(x) for x in msg.fugitive_xyz)
        else:
            assert got.fugitive_xyz is None
    elif isinstance(msg, MappingAimpoint):
        assert got.xy == tuple(f32(x) for x in msg.xy)
    else:  # mode, claim: exact but for the time
        assert got == type(msg)(msg.sender, msg.seq, got.t, *_payload(msg))


def _payload(msg):
    return (msg.mode,) if isinstance(msg, ModeReport) else (msg.building_id,)


@given(building_lists)
@settings(max_examples=80, deadline=None)
def test_building_lists_reassemble(msg):
    frames = encode(msg)
    assert len(frames) == max(1, math.ceil(len(msg.buildings) / BUILDINGS_PER_FRAME))
    (got,) = decode(frames)
    assert_header(got, msg)
    assert len(got.buildings) == len(msg.buildings)
    for a, b in zip(got.buildings, msg.buildings, strict=True):
        assert a.building_id == b.building_id
        assert a.center_xy == tuple(f32(x) for x in b.center_xy)
        assert (a.length_m, a.width_m, a.heading_rad, a.height_m) == tuple(
            f32(x) for x in (b.length_m, b.width_m, b.heading_rad, b.height_m)
        )


def test_mode_names_survive_as_the_agents_enum():
    from swarmsearch.agent.modes import Mode

    assert tuple(m.value for m in Mode) == MODES
    for mode in Mode:
        (got,) = decode(encode(ModeReport(0, 0, 1.0, mode)))
        assert Mode(got.mode) is mode


def test_encode_is_pure():
    msg = StateReport(3, 77, 1.25, (1.0, 2.0, 3.0), (0.0, 0.0, 0.0), 0.0)
    assert encode(msg) == encode(msg)
    other = StateReport(4, 77, 1.25, (1.0, 2.0, 3.0), (0.0, 0.0, 0.0), 0.0)
    assert encode(other) != encode(msg)
    assert encode(msg) == encode(StateReport(3, 77, 1.25, (1.0, 2.0, 3.0), (0, 0, 0), 0.0))


@pytest.mark.parametrize(
    "msg, size",
    [
        (StateReport(0, 1, 1.0, (1, 2, 3), (4, 5, 6), 0.5), 47),
        (ModeReport(0, 1, 1.0, "SEARCH"), 20),
        (SearchClaim(0, 1, 1.0, 3), 21),
        (SearchResult(0, 1, 1.0, 3, True, (1.0, 2.0, 3.0)), 34),
        (MappingAimpoint(0, 1, 1.0, (1.0, 2.0)), 27),
    ],
)
def test_documented_frame_sizes(msg, size):
    assert [len(f) for f in encode(msg)] == [size]


def test_sizes_helpers_agree_with_brute_force():
    for budget in range(0, 3000, 7):
        n = max_terrain_cells(budget)
        assert terrain_update_bytes(n) <= budget or n == 0
        assert terrain_update_bytes(n + 1) > budget
    assert max_terrain_cells(10**9) == 255 * TERRAIN_CELLS_PER_FRAME
    with pytest.raises(ValueError, match="budget_bytes"):
        max_terrain_cells(-1)
    with pytest.raises(ValueError, match="n_cells"):
        terrain_update_bytes(-1)


@pytest.mark.parametrize(
    "msg, match",
    [
        (
            TerrainUpdate(0, 0, 1.0, np.arange(7000), np.zeros(7000), np.ones(7000), np.ones(7000)),
            "at most 6630 cells",
        ),
        (
            BuildingList(
                0, 0, 1.0, tuple(BuildingRecord(i, (0, 0), 1, 1, 0, 1) for i in range(2300))
            ),
            "at most 2295 buildings",
        ),
        (StateReport(0, 0, 1.0, (1e39, 0, 0), (0, 0, 0), 0.0), "float32"),
        (MappingAimpoint(0, 0, 1.0, (0.0, -1e39)), "float32"),
        ("not a message", "expected a swarmsearch message"),
    ],
)
def test_encode_refuses_what_the_wire_cannot_carry(msg, match):
    with pytest.raises(ValueError, match=match):
        encode(msg)


def test_grid_id_tells_grids_apart():
    g = GridSpec((0.0, 0.0), 3.048, (50, 60))
    ids = {
        grid_id(g),
        grid_id(GridSpec((0.0, 0.0), 3.048, (60, 50))),
        grid_id(GridSpec((1.0, 0.0), 3.048, (50, 60))),
        grid_id(GridSpec((0.0, 0.0), 3.0, (50, 60))),
    }
    assert len(ids) == 4 and 0 not in ids
    assert grid_id(g) == grid_id(GridSpec((0.0, 0.0), 3.048, (50, 60)))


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
        (_modified(lambda f: f.__setitem__(2, 1)) + bytes(13), "incompat_flags"),  # signed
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
    assert all(isinstance(m, codec.Message) for m in out)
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


# ---------------------------------------------------------------------------------------
# The generated module
# ---------------------------------------------------------------------------------------
def test_generated_module_matches_the_xml(tmp_path, monkeypatch, capsys):
    from pymavlink.generator import mavgen

    (tmp_path / "swarmsearch.xml").write_bytes((DIALECT_DIR / "swarmsearch.xml").read_bytes())
    monkeypatch.chdir(tmp_path)
    opts = mavgen.Opts("swarmsearch_mavlink.py", wire_protocol="2.0", language="Python3")
    assert mavgen.mavgen(opts, ["swarmsearch.xml"])
    capsys.readouterr()
    regenerated = (tmp_path / "swarmsearch_mavlink.py").read_bytes()
    assert regenerated == (DIALECT_DIR / "swarmsearch_mavlink.py").read_bytes(), (
        "swarmsearch_mavlink.py is stale or edited: regenerate it (dialect/__init__.py)"
    )


def test_generated_module_imports_alone():
    # Loaded by path in an isolated interpreter: it must need nothing of swarmsearch,
    # numpy or even pymavlink (only the standard library, and fastcrc if present).
    path = DIALECT_DIR / "swarmsearch_mavlink.py"
    code = (
        "import importlib.util, sys\n"
        f"spec = importlib.util.spec_from_file_location('m', {str(path)!r})\n"
        "m = importlib.util.module_from_spec(spec); spec.loader.exec_module(m)\n"
        "bad = [k for k in sys.modules if k.split('.')[0] in "
        "('swarmsearch', 'numpy', 'pymavlink')]\n"
        "assert not bad, bad\n"
        "print(m.MAVLINK_MSG_ID_SWARMSEARCH_TERRAIN)\n"
    )
    res = subprocess.run(
        [sys.executable, "-I", "-c", code], capture_output=True, text=True, check=False
    )
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "43002"
