"""strips: the area cut into one strip per aircraft, each strip into lanes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning.strips import strip_cells, strip_lanes

from .conftest import AREA, SWATH_M


@settings(max_examples=60, deadline=None)
@given(rows=st.integers(1, 40), cols=st.integers(1, 40), n=st.integers(1, 5))
def test_strips_partition_the_area_across_its_longer_side(rows, cols, n):
    grid = GridSpec((0.0, 0.0), 3.0, (rows, cols))
    cover = np.zeros((rows, cols), int)
    for i in range(n):
        r, c = strip_cells(grid, n_strips=n, index=i)
        cover[r, c] += 1
        if rows >= cols:  # cut across the rows; each strip spans every column
            assert c == slice(0, cols)
            length = r.stop - r.start
        else:
            assert r == slice(0, rows)
            length = c.stop - c.start
        assert abs(length - max(rows, cols) / n) < 1.0  # as equal as whole cells allow
    assert np.all(cover == 1)


@settings(max_examples=60, deadline=None)
@given(
    rows=st.integers(1, 40),
    cols=st.integers(1, 40),
    spacing=st.floats(2.0, 80.0),
    res=st.sampled_from([1.0, 3.048]),
)
def test_lanes_partition_a_strip_and_put_every_cell_within_half_a_spacing(rows, cols, spacing, res):
    grid = GridSpec((10.0, -5.0), res, (rows, cols))
    strip = strip_cells(grid, n_strips=1, index=0)
    lanes = strip_lanes(grid, strip, lane_spacing_m=spacing)
    cover = np.zeros(grid.shape, int)
    x, y = grid.cell_centers()
    for lane in lanes:
        cover[lane.cells] += 1
        (x0, y0), (x1, y1) = lane.endpoints_xy(grid)
        across = y - y0 if lane.along == "x" else x - x0
        assert (y0 == y1) if lane.along == "x" else (x0 == x1)
        assert lane.width_m(grid) <= spacing + res + 1e-9
        # Every cell centre lies within half a spacing of its lane's centre line ...
        assert np.all(np.abs(across[lane.cells]) <= 0.5 * spacing + 1e-9)
    assert np.all(cover == 1)
    # ... and one lane fewer could not do it (unless there is one per cell already).
    n, n_cross = len(lanes), min(rows, cols)
    if 1 < n < n_cross:
        assert (n_cross - 1) * res > (n - 1) * spacing - 1e-6


def test_lanes_run_along_the_strips_longer_side():
    one = strip_lanes(AREA, strip_cells(AREA, n_strips=1, index=0), lane_spacing_m=SWATH_M)
    two = strip_lanes(AREA, strip_cells(AREA, n_strips=2, index=0), lane_spacing_m=SWATH_M)
    assert {lane.along for lane in one} == {"y"} and len(one) == 5  # 146 m / 30 m
    assert {lane.along for lane in two} == {"x"} and len(two) == 3  # 82 m / 30 m
    assert strip_lanes(AREA, (slice(5, 5), slice(0, 48)), lane_spacing_m=30.0) == ()
    with pytest.raises(ValueError, match="lane_spacing_m"):
        strip_lanes(AREA, (slice(0, 5), slice(0, 5)), lane_spacing_m=-1.0)
    with pytest.raises(ValueError, match="n_strips"):
        strip_cells(AREA, n_strips=0, index=0)
