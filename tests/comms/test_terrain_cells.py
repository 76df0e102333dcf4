"""Terrain cells: the quantised round trip within its documented bounds, sizes, grid ids."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch.comms.decoder import decode
from swarmsearch.comms.encoding import encode
from swarmsearch.comms.messages import TerrainUpdate
from swarmsearch.comms.terrain_cells import (
    TERRAIN_CELLS_PER_FRAME,
    grid_id,
    max_terrain_cells,
    terrain_update_bytes,
)
from swarmsearch.comms.wire import frame_info
from swarmsearch.geometry.grid import GridSpec

from .codec_cases import assert_terrain_within_bounds, terrain_updates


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


def _ages_with_np_clip(time_ms, t_obs):
    """The age codes as first written (np.clip), for the faster form to match."""
    from swarmsearch.comms.terrain_cells import _decoded_times

    code = np.clip(np.ceil((time_ms / 1000.0 - t_obs) / 0.1), 0, 2**16 - 1)
    late = (_decoded_times(time_ms, code) > t_obs) & (code < 2**16 - 1)
    code[late] += 1
    return code.astype(np.uint16)


@given(
    st.integers(0, 2**32 - 1),
    st.lists(st.floats(-1e4, 1e4) | st.sampled_from([0.0, -0.0, 0.05, 0.1]), max_size=40),
)
@settings(max_examples=300, deadline=None, derandomize=True)
def test_age_codes_are_the_np_clip_ones(time_ms, offsets):
    from swarmsearch.comms.terrain_cells import _ages

    t_obs = time_ms / 1000.0 - np.asarray(offsets, dtype=np.float64)
    got = _ages(time_ms, t_obs)
    assert got.dtype == np.uint16
    np.testing.assert_array_equal(got, _ages_with_np_clip(time_ms, t_obs))
