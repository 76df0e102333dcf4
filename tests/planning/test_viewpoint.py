"""Choosing where to stand to see an aimpoint, from the own map only."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning.viewpoint import (
    choose_viewpoint,
    line_of_sight_clear,
    standoff_distance,
    target_height,
)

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


# -- the target's height and the stand-off it needs ------------------------------------
def _church(hole: tuple[slice, slice]) -> np.ndarray:
    """A 13.5 m roof (30 x 14 m) on flat ground, with a patch of cells never hit."""
    surface = np.zeros(GRID.shape)
    surface[23:30, 20:35] = 13.5
    surface[hole] = np.nan
    return surface


def test_a_hole_in_a_roof_is_aimed_at_as_roof():
    surface = _church((slice(25, 28), slice(24, 30)))  # a 3 x 6 cell hole
    assert target_height(surface, 26, 27, 0.0) == 13.5
    # Straight from the hole's cell: the cell itself, if known, wins.
    surface[26, 27] = 12.0
    assert target_height(surface, 26, 27, 0.0) == 12.0


def test_a_shadow_between_wall_and_street_is_aimed_at_as_ground():
    surface = np.zeros(GRID.shape)
    surface[30:40, 20:40] = 9.0
    surface[29, 20:40] = np.nan  # the strip at the wall's foot nobody saw
    assert target_height(surface, 29, 30, 0.0) == 0.0


def test_an_open_unknown_region_is_ground():
    surface = np.full(GRID.shape, np.nan)
    surface[:, 40:] = 13.5
    assert target_height(surface, 30, 10, -2.0) == -2.0
    assert target_height(surface, -1, 10, -2.0) == -2.0  # off the map


def test_standoff_shrinks_with_the_targets_height_by_similar_triangles():
    assert standoff_distance(45.0, 22.86, 0.0, 0.0) == 45.0
    assert standoff_distance(45.0, 22.86, 13.5, 0.0) == pytest.approx(45.0 * 9.36 / 22.86)
    assert standoff_distance(45.0, 122.86, 113.5, 100.0) == pytest.approx(45.0 * 9.36 / 22.86)
    assert standoff_distance(45.0, 22.86, 30.0, 0.0) == pytest.approx(9.0)  # floor: 1/5
    assert standoff_distance(45.0, 22.86, -5.0, 0.0) == 45.0  # never beyond the range


def test_a_roof_hole_is_viewed_from_the_roofs_stand_off():
    # From the ground stand-off (40 m) no line reaches a ground-level point inside the
    # block, and the beam that does reach 13.5 m would do so 16.4 m from the aircraft.
    surface = _church((slice(25, 28), slice(24, 30)))
    aim = np.array(GRID.cell_to_world(26, 27))
    vp = choose_viewpoint(
        aim,
        [0.0, float(aim[1])],
        0.0,
        grid=GRID,
        surface=surface,
        sensor_z_m=22.86,
        ground_m=0.0,
        view_range_m=40.0,
    )
    assert vp.clear
    assert math.dist(vp.xy, aim) == pytest.approx(40.0 * (22.86 - 13.5) / 22.86)


def test_a_roof_hole_taken_as_ground_is_a_courtyard_no_stand_off_sees():
    surface = _church((slice(25, 28), slice(24, 30)))
    aim = np.array(GRID.cell_to_world(26, 27))
    kw = dict(grid=GRID, surface=surface, sensor_z_m=22.86, ground_m=0.0, view_range_m=40.0)
    assert choose_viewpoint(aim, [0.0, float(aim[1])], 0.0, **kw).clear
    vp = choose_viewpoint(aim, [0.0, float(aim[1])], 0.0, target_z_m=0.0, **kw)
    assert not vp.clear and math.dist(vp.xy, aim) == pytest.approx(40.0)


def _corridor():
    """An east-west gap (y 44..70) between two 7 m blocks; its middle unobserved."""
    surface = np.zeros(GRID.shape)
    surface[35:40, 10:40] = 7.0  # north block, y 70..80, x 20..80
    surface[15:22, 10:40] = 7.0  # south block, y 30..44
    unobserved = np.zeros(GRID.shape, bool)
    unobserved[22:35, 24:36] = True  # the gap, x 48..72
    return surface, unobserved


def _view(surface, unobserved, **kw):
    return choose_viewpoint(
        [60.0, 55.0], [60.0, 119.0], 0.0, grid=GRID, surface=surface, sensor_z_m=22.86,
        ground_m=0.0, view_range_m=40.0,
        observed=None if unobserved is None else ~unobserved, **kw,
    )  # fmt: skip


def test_the_coverage_rule_views_a_pocket_along_its_gap():
    surface, unobserved = _corridor()
    nearest = _view(surface, None)
    # From the north (the aircraft's side) the aimpoint is in view, but the north
    # block's shadow (12 m at the fan's 30 degree slant) hides a third of the gap.
    np.testing.assert_allclose(nearest.xy, [60.0, 95.0])
    best = _view(surface, unobserved, pocket_radius_m=12.0, near_best=1.0)
    assert best.clear and abs(best.xy[1] - 55.0) <= 20.0 + 1e-9  # along the gap
    assert best.yaw_rad == pytest.approx(math.atan2(55.0 - best.xy[1], 60.0 - best.xy[0]))
    # The default takes the nearest stand-off that sees 80 % of the best: off the north.
    near = _view(surface, unobserved, pocket_radius_m=12.0)
    assert near.clear and near.xy[1] < 95.0 - 1.0
    assert math.hypot(*(near.xy - [60.0, 55.0])) == pytest.approx(40.0)


def test_the_coverage_rule_falls_back_to_the_nearest_without_a_pocket():
    surface, unobserved = _corridor()
    nearest = _view(surface, None)
    for mask, radius in ((np.zeros(GRID.shape, bool), 12.0), (unobserved, 0.0)):
        vp = _view(surface, mask, pocket_radius_m=radius)
        np.testing.assert_allclose(vp.xy, nearest.xy)
