"""Shared by the codec's tests: hypothesis strategies for every message, round-trip checks.

Used by ``test_terrain_cells.py``, ``test_encoding.py`` and ``test_decoder.py``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import settings
from hypothesis import strategies as st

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
