"""Encoding: every message round-trips, frames are pure and of the documented sizes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings

from swarmsearch.comms.decoder import decode
from swarmsearch.comms.encoding import encode
from swarmsearch.comms.messages import (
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
from swarmsearch.comms.wire import BUILDINGS_PER_FRAME

from .codec_cases import assert_header, building_lists, f32, simple_messages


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
