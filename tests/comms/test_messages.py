"""Message records: validation at construction, plain immutable values."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch.agent.modes import Mode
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

B = BuildingRecord(1, (0.0, 0.0), 10.0, 5.0, 0.0, 6.0)


def test_modes_are_the_agents_modes():
    assert MODES == tuple(m.value for m in Mode)


def test_records_hold_plain_values():
    m = ModeReport(0, 0, 1.0, Mode.SEARCH)
    assert type(m.mode) is str and m == ModeReport(0, 0, 1.0, "SEARCH")
    s = StateReport(np.int64(2), 3, 1, np.array([1, 2, 3]), [0, 0, 1], np.float32(0.5))
    assert s == StateReport(2, 3, 1.0, (1.0, 2.0, 3.0), (0.0, 0.0, 1.0), 0.5)
    assert type(s.sender) is int and type(s.t) is float
    assert BuildingList(0, 0, 0.0, [B]).buildings == (B,)
    assert BuildingList(0, 0, 0.0).buildings == ()
    u = TerrainUpdate(0, 0, 5.0, [1, 2], [1.0, 2.0], [0.1, np.inf], [4.0, 5.0])
    with pytest.raises(ValueError):
        u.height[0] = 3.0  # read-only
    assert u.flat_idx.dtype == np.int64 and u.n_cells == 2
    empty = TerrainUpdate(0, 0, 5.0, [], [], [], [])
    assert empty.n_cells == 0


@pytest.mark.parametrize(
    "build, match",
    [
        (lambda: ModeReport(255, 0, 1.0, "MAP"), "sender"),
        (lambda: ModeReport(-1, 0, 1.0, "MAP"), "sender"),
        (lambda: ModeReport(True, 0, 1.0, "MAP"), "sender"),
        (lambda: ModeReport(0, 65536, 1.0, "MAP"), "seq"),
        (lambda: ModeReport(0, 0, -0.1, "MAP"), r"\.t:"),
        (lambda: ModeReport(0, 0, MAX_TIME_S + 1, "MAP"), r"\.t:"),
        (lambda: ModeReport(0, 0, math.nan, "MAP"), r"\.t:"),
        (lambda: ModeReport(0, 0, 1.0, "HOVER"), "mode"),
        (lambda: StateReport(0, 0, 1.0, (1, 2), (0, 0, 0), 0.0), "position"),
        (lambda: StateReport(0, 0, 1.0, (1, 2, math.inf), (0, 0, 0), 0.0), "position"),
        (lambda: StateReport(0, 0, 1.0, (1, 2, 3), "abc", 0.0), "velocity"),
        (lambda: StateReport(0, 0, 1.0, (1, 2, 3), (0, 0, 0), math.nan), "heading"),
        (lambda: BuildingRecord(65535, (0, 0), 1, 1, 0, 1), "building_id"),
        (lambda: BuildingRecord(0, (0, 0), -1, 1, 0, 1), "length_m"),
        (lambda: BuildingList(0, 0, 0.0, [B, B]), "unique"),
        (lambda: BuildingList(0, 0, 0.0, [(1, 2)]), "BuildingRecord"),
        (lambda: SearchClaim(0, 0, 0.0, -2), "building_id"),
        (lambda: SearchResult(0, 0, 0.0, 1, True), "fugitive_xyz"),
        (lambda: SearchResult(0, 0, 0.0, 1, False, (0, 0, 0)), "fugitive_xyz"),
        (lambda: SearchResult(0, 0, 0.0, 1, 1), "found"),
        (lambda: MappingAimpoint(0, 0, 0.0, (1.0,)), "xy"),
        (lambda: TerrainUpdate(0, 0, 5.0, [[1]], [1.0], [0.1], [1.0]), "flat_idx"),
        (lambda: TerrainUpdate(0, 0, 5.0, [1.5], [1.0], [0.1], [1.0]), "flat_idx"),
        (lambda: TerrainUpdate(0, 0, 5.0, [2**32], [1.0], [0.1], [1.0]), "flat_idx"),
        (lambda: TerrainUpdate(0, 0, 5.0, [1], [1.0, 2.0], [0.1], [1.0]), "height"),
        (lambda: TerrainUpdate(0, 0, 5.0, [1], [math.nan], [0.1], [1.0]), "height"),
        (lambda: TerrainUpdate(0, 0, 5.0, [1], [1.0], [-0.1], [1.0]), "variance"),
        (lambda: TerrainUpdate(0, 0, 5.0, [1], [1.0], [math.nan], [1.0]), "variance"),
        (lambda: TerrainUpdate(0, 0, 5.0, [1], [1.0], [0.1], [5.5]), "after the message"),
        (lambda: TerrainUpdate(0, 0, 5.0, [1], [1.0], [0.1], [math.nan]), "time"),
        (lambda: TerrainUpdate(0, 0, 5.0, [1], [1.0], [0.1], [1.0], grid_id=-1), "grid_id"),
    ],
)
def test_invalid_messages_are_refused(build, match):
    with pytest.raises(ValueError, match=match):
        build()


_SPECIAL = st.sampled_from([0.0, -0.0, 1.0, -1.0, 31999.0, 32000.0, -32000.0, 5.0, 6.0])
_VALUES = st.one_of(_SPECIAL, st.just(math.nan), st.just(math.inf), st.just(-math.inf))


def _elementwise_refusal(t, h, v, tm):
    """Which check refuses, by the elementwise tests the reductions stand for."""
    h, v, tm = (np.array(a, dtype=np.float64) for a in (h, v, tm))
    if not np.all(np.isfinite(h) & (np.abs(h) < 32000.0)):
        return "expected finite heights"
    if np.any(np.isnan(v) | (v < 0)):
        return "expected variances >= 0"
    if not np.all(np.isfinite(tm)):
        return "expected finite observation times"
    if np.any(tm > t):
        return f"got up to {tm.max()}"
    return None


@given(
    st.integers(0, 6).flatmap(lambda n: st.tuples(*[st.lists(_VALUES, min_size=n, max_size=n)] * 3))
)
@settings(max_examples=400, deadline=None, derandomize=True)
def test_terrain_checks_refuse_exactly_what_the_elementwise_tests_refuse(arrays):
    h, v, tm = arrays
    want = _elementwise_refusal(5.5, h, v, tm)
    try:
        TerrainUpdate(0, 0, 5.5, list(range(len(h))), h, v, tm)
    except ValueError as e:
        assert want is not None and want in str(e), (str(e), want)
    else:
        assert want is None
