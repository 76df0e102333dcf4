"""Choosing where to stand to see an aimpoint, from the own map only."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning.viewpoint import choose_viewpoint, line_of_sight_clear

GRID = GridSpec((0.0, 0.0), 2.0, (60, 60))


def test_unobstructed_view_takes_the_direct_stand_off():
    surface = np.zeros(GRID.shape)
    vp = choose_viewpoint(
        [60.0, 60.0],
        [0.0, 60.0],
        0.0,
        grid=GRID,
        surface=surface,
        sensor_z_m=22.86,
        ground_m=0.0,
        view_range_m=40.0,
    )
    assert vp.clear
    np.testing.assert_allclose(vp.xy, [20.0, 60.0])
    assert vp.yaw_rad == pytest.approx(0.0)


def test_a_wall_between_sends_the_aircraft_round():
    surface = np.zeros(GRID.shape)
    surface[20:40, 24:26] = 14.0  # a tall wall at x = 48..52, west of the aimpoint
    aim = np.array([60.0, 60.0])
    vp = choose_viewpoint(
        aim,
        [0.0, 60.0],
        0.0,
        grid=GRID,
        surface=surface,
        sensor_z_m=22.86,
        ground_m=0.0,
        view_range_m=40.0,
    )
    assert vp.clear
    assert math.dist(vp.xy, aim) == pytest.approx(40.0)
    assert abs(vp.xy[1] - 60.0) > 5.0  # not on the blocked straight line
    assert line_of_sight_clear(GRID, surface, (*vp.xy, 22.86), (*aim, 0.0))
    # it faces the aimpoint
    assert vp.yaw_rad == pytest.approx(math.atan2(aim[1] - vp.xy[1], aim[0] - vp.xy[0]))


def test_unknown_cells_never_block():
    surface = np.full(GRID.shape, np.nan)
    assert line_of_sight_clear(GRID, surface, (0.0, 0.0, 22.0), (100.0, 100.0, 0.0))


def test_boxed_in_aimpoint_falls_back_to_the_direct_line_and_says_so():
    surface = np.zeros(GRID.shape)
    surface[25:36, 25:36] = 30.0
    surface[28:33, 28:33] = 0.0  # a courtyard deep inside a taller block
    vp = choose_viewpoint(
        [61.0, 61.0],
        [0.0, 61.0],
        0.0,
        grid=GRID,
        surface=surface,
        sensor_z_m=22.86,
        ground_m=0.0,
        view_range_m=40.0,
    )
    assert not vp.clear
    np.testing.assert_allclose(vp.xy, [21.0, 61.0])


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_a_clear_line_never_passes_below_a_known_surface(seed):
    rng = np.random.default_rng(seed)
    surface = np.where(rng.random(GRID.shape) < 0.05, rng.uniform(0, 20, GRID.shape), 0.0)
    a = rng.uniform(5, 115, 2)
    b = rng.uniform(5, 115, 2)
    za = 22.86
    if line_of_sight_clear(GRID, surface, (*a, za), (*b, 0.0), skip_end_m=0.0):
        for s in np.linspace(0.0, 1.0, 400)[:-1]:
            p = a + s * (b - a)
            z = za * (1 - s)
            r, c = GRID.world_to_cell(p)
            assert surface[r, c] <= z + 1e-9


def test_bad_bearing_count():
    with pytest.raises(ValueError, match="n_bearings"):
        choose_viewpoint(
            [0, 0],
            [1, 1],
            0.0,
            grid=GRID,
            surface=np.zeros(GRID.shape),
            sensor_z_m=20.0,
            ground_m=0.0,
            view_range_m=10.0,
            n_bearings=0,
        )
