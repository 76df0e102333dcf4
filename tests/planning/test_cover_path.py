"""Cover search paths: within the radius of every point of the building, and short."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely import affinity

from swarmsearch.agent.search import SearchParams, search_path
from swarmsearch.errors import ParameterError
from swarmsearch.planning.buildings import DetectedBuilding
from swarmsearch.planning.search_path import (
    building_shape,
    cover_waypoints,
    path_length_m,
    perimeter_waypoints,
)


def farthest_from_path(shape: shapely.Polygon, path: np.ndarray, step: float = 0.1) -> float:
    """The largest distance from a point of ``shape`` (sampled every ``step`` m, and its
    vertices) to the path, m."""
    x0, y0, x1, y1 = shape.bounds
    gx, gy = np.meshgrid(np.arange(x0, x1 + step, step), np.arange(y0, y1 + step, step))
    gx, gy = gx.ravel(), gy.ravel()
    inside = shapely.contains_xy(shape, gx, gy)
    pts = np.vstack([np.column_stack([gx[inside], gy[inside]]), shape.exterior.coords])
    line = shapely.Point(path[0]) if len(path) == 1 else shapely.LineString(path)
    return float(shapely.distance(line, shapely.points(pts)).max())


def l_shape(size: float, arm: float) -> shapely.Polygon:
    return shapely.Polygon([(0, 0), (size, 0), (size, arm), (arm, arm), (arm, size), (0, size)])


@settings(max_examples=60, deadline=None)
@given(
    length=st.floats(3, 80),
    width=st.floats(3, 50),
    heading=st.floats(0, math.pi),
    radius=st.floats(4, 15),
    sx=st.floats(-150, 150),
    sy=st.floats(-150, 150),
)
def test_every_point_of_a_rectangle_comes_within_the_radius(length, width, heading, radius, sx, sy):
    box = affinity.rotate(
        shapely.box(-length / 2, -width / 2, length / 2, width / 2), heading, use_radians=True
    )
    path = cover_waypoints(box, start_xy=[sx, sy], radius_m=radius, heading_rad=heading)
    assert farthest_from_path(box, path) <= radius + 1e-6


@pytest.mark.parametrize("start", [(-40.0, 5.0), (60.0, 60.0), (10.0, -30.0)])
def test_every_point_of_an_l_comes_within_the_radius(start):
    shape = l_shape(40.0, 12.0)
    path = cover_waypoints(shape, start_xy=start, radius_m=8.0, heading_rad=0.0)
    assert farthest_from_path(shape, path) <= 8.0 + 1e-6
    # Shorter than the perimeter loop 5 m out, which also covers it.
    loop = np.asarray(shape.buffer(5.0, join_style="mitre").exterior.coords)
    assert path_length_m(path) < 0.75 * path_length_m(loop)


def test_a_small_building_is_one_point_the_nearest_that_reaches_all_of_it():
    house = shapely.box(0, 0, 10, 8)
    path = cover_waypoints(house, start_xy=[50.0, 4.0], radius_m=11.0)
    assert path.shape == (1, 2)
    p = path[0]
    corners = np.array(house.exterior.coords)[:-1]
    far = np.hypot(*(corners - p).T).max()
    assert far <= 11.0
    assert far > 10.5  # as far out as the radius lets it: the aircraft flies no further
    assert p[0] > 10.0 and abs(p[1] - 4.0) < 1e-6  # on its own side, level with it
    # From inside the reachable spot, the path is where the aircraft is.
    np.testing.assert_allclose(cover_waypoints(house, start_xy=[5, 4], radius_m=11.0), [[5, 4]])


def test_a_long_building_is_one_pass_along_its_axis_from_the_nearer_end():
    hall = shapely.box(0, 0, 60, 8)
    path = cover_waypoints(hall, start_xy=[100.0, 0.0], radius_m=10.0, heading_rad=0.0)
    assert len(path) == 2
    np.testing.assert_allclose(path[:, 1], 4.0)
    assert path[0, 0] > path[1, 0]  # from the east end, where the aircraft is
    # Both ends stop short of the walls by the reach at the corners' distance across.
    reach = math.sqrt((10.0 - 0.5 / math.sqrt(2)) ** 2 - 16.0)
    np.testing.assert_allclose(path[:, 0], [60 - reach, reach], atol=1e-6)


def test_a_wide_building_gets_several_passes_back_and_forth():
    block = shapely.box(0, 0, 60, 40)
    path = cover_waypoints(block, start_xy=[-10.0, -10.0], radius_m=8.0, heading_rad=0.0)
    ys = sorted(set(np.round(path[:, 1], 6)))
    assert len(ys) == math.ceil(40 / (1.8 * (8.0 - 0.5 / math.sqrt(2))))
    assert path[0, 1] == pytest.approx(min(ys))  # the band nearest the start first
    assert farthest_from_path(block, path) <= 8.0 + 1e-6


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="radius"):
        cover_waypoints(shapely.box(0, 0, 5, 5), start_xy=[0, 0], radius_m=0.2)
    with pytest.raises(ValueError, match="positive area"):
        cover_waypoints(shapely.Polygon(), start_xy=[0, 0], radius_m=5.0)


def building(outline=None, **kw) -> DetectedBuilding:
    d = dict(id=0, center_xy=np.array([10.0, 5.0]), length_m=20.0, width_m=10.0,
             heading_rad=0.0, height_m=6.0, area_m2=200.0, cell_count=22, max_height_m=6.0,
             fill_ratio=1.0, flat_fraction=1.0, outline=outline)  # fmt: skip
    d.update(kw)
    return DetectedBuilding(**d)


def test_the_shape_is_the_rectangle_with_the_outline_added():
    assert building_shape(building()).equals(shapely.box(0, 0, 20, 10))
    wing = np.array([[0, 0], [30, 0], [30, 10], [0, 10]], float)
    assert building_shape(building(outline=wing)).equals(shapely.box(0, 0, 30, 10))


def test_search_path_follows_the_parameters():
    b = building()
    loop = search_path(b, SearchParams(), (50.0, 5.0))
    np.testing.assert_allclose(
        loop,
        perimeter_waypoints(
            b.center_xy, 20, 10, 0.0, start_xy=(50.0, 5.0), spacing_m=10.0, coverage_radius_m=15.0
        ),
    )
    s = SearchParams(loop="cover")
    assert s.cover_radius_m == pytest.approx(15.0 - 4.0 - 3.048)
    cover = search_path(b, s, (50.0, 5.0))
    assert farthest_from_path(shapely.box(0, 0, 20, 10), cover) <= s.cover_radius_m + 1e-6
    assert path_length_m(cover) + math.dist((50, 5), cover[0]) < math.dist((50, 5), loop[0]) + (
        path_length_m(loop)
    )


def test_a_margin_that_leaves_no_radius_is_a_one_line_error():
    with pytest.raises(ParameterError, match="cover_margin_m: expected at most"):
        SearchParams(loop="cover", cover_margin_m=10.5)
    SearchParams(loop="rectangle", cover_margin_m=10.5)  # only a cover needs the radius
    with pytest.raises(ParameterError, match="cover_margin_m"):
        SearchParams(cover_margin_m=-1.0)
