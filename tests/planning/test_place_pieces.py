"""Large hiding places cut into strips (``search.max_place_m2``)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from swarmsearch.agent.search import SearchParams
from swarmsearch.planning.detected_building import DetectedBuilding
from swarmsearch.planning.place_pieces import MIN_PIECE_SHARE, split_places
from swarmsearch.planning.search_path import building_shape, cover_band_m, cover_waypoints


def _hall(id_=0, centre=(50.0, 30.0), length=100.0, width=60.0, heading=0.0, outline=None):
    area = length * width
    return DetectedBuilding(
        id_, list(centre), length, width, heading, 8.0, area, round(area / 9.29), 9.0,
        outline=outline,
    )  # fmt: skip


def _union(pieces):
    return shapely.union_all([shapely.Polygon(p.outline, p.holes) for p in pieces])


def test_a_small_place_stays_whole_and_ids_run_on_across_the_list():
    small, big = _hall(4, length=20, width=10), _hall(9, centre=(200, 30))
    out = split_places([small, big], max_area_m2=2500)
    assert [p.id for p in out] == [0, 1, 2, 3]
    assert out[0] == DetectedBuilding(**{**small.__dict__, "id": 0})
    assert len(out[1:]) == 3  # 6000 m^2 in strips of at most about 2500


@pytest.mark.parametrize("heading", [0.0, 0.5, 2.6])
def test_strips_cover_the_place_exactly_and_run_along_its_length(heading):
    b = _hall(heading=heading, centre=(10.0, -5.0))
    pieces = split_places([b], max_area_m2=2000)
    shape = building_shape(b)
    assert len(pieces) == 3
    # Together exactly the search area of the whole, without overlaps.
    assert _union(pieces).symmetric_difference(shape).area < 1e-6 * shape.area
    assert sum(shapely.Polygon(p.outline).area for p in pieces) == pytest.approx(shape.area)
    for p in pieces:
        # Strips along the length: each as long as the hall, a third of its width, the
        # same heading, and its rectangle holds its outline (a teammate that gets only
        # the rectangle searches all of it).
        assert p.length_m == pytest.approx(100.0)
        assert p.width_m == pytest.approx(20.0)
        assert p.heading_rad == pytest.approx(heading)
        assert shapely.Polygon(p.corners()).buffer(1e-6).contains(shapely.Polygon(p.outline))
        assert p.height_m == b.height_m and p.max_height_m == b.max_height_m
    assert sum(p.area_m2 for p in pieces) == pytest.approx(b.area_m2)


def test_an_l_shaped_place_in_pieces_without_slivers():
    # An L: 120 m x 30 m with a 30 m x 70 m wing; its rectangle is the moment fit's.
    ring = [[0, 0], [120, 0], [120, 30], [30, 30], [30, 100], [0, 100]]
    b = _hall(centre=(45.0, 35.0), length=110.0, width=50.0, heading=0.3, outline=ring)
    pieces = split_places([b], max_area_m2=1500)
    shape = building_shape(b)
    assert _union(pieces).symmetric_difference(shape).area < 1e-6 * shape.area
    strip = shape.area / math.ceil(shape.area / 1500)
    for p in pieces:
        poly = shapely.Polygon(p.outline, p.holes)
        assert poly.is_valid and poly.area >= MIN_PIECE_SHARE * strip - 1e-6
        assert p.length_m >= p.width_m
        assert 0.0 <= p.heading_rad < math.pi


def test_the_strips_searched_reach_every_point_of_the_place():
    # What a cover of each strip flies comes within the radius of every point of the
    # whole building: cutting loses no ground to search.
    b = _hall(heading=0.4)
    radius = SearchParams(loop="cover").cover_radius_m
    pieces = split_places([b], max_area_m2=2000)
    paths = [
        shapely.LineString(w) if len(w) > 1 else shapely.Point(w[0])
        for w in (
            cover_waypoints(
                building_shape(p), start_xy=[-50, -50], radius_m=radius, heading_rad=p.heading_rad
            )
            for p in pieces
        )
    ]
    track = shapely.union_all(paths)
    x0, y0, x1, y1 = building_shape(b).bounds
    gx, gy = np.meshgrid(np.arange(x0, x1, 1.0), np.arange(y0, y1, 1.0))
    pts = shapely.points(gx.ravel(), gy.ravel())
    inside = pts[shapely.contains(building_shape(b), pts)]
    assert len(inside) > 5000
    assert float(shapely.distance(track, inside).max()) <= radius + 1e-6


def test_deterministic():
    b = _hall(heading=1.1, outline=[[0, 0], [90, -10], [110, 50], [10, 70]])
    one, two = split_places([b], max_area_m2=1200), split_places([b], max_area_m2=1200)
    assert one == two and len(one) > 2


@pytest.mark.parametrize("bad", [0, -5.0, math.inf, math.nan, "big"])
def test_a_bad_largest_area_is_refused(bad):
    with pytest.raises(ValueError, match="max_area_m2"):
        split_places([_hall()], max_area_m2=bad)


def test_search_params_refuse_a_place_smaller_than_the_surrender_disc():
    assert SearchParams(max_place_m2=0.0).max_place_m2 == 0.0
    assert SearchParams(max_place_m2=5000.0).max_place_m2 == 5000.0
    with pytest.raises(ValueError, match=r"max_place_m2.*225"):
        SearchParams(max_place_m2=100.0)
    with pytest.raises(ValueError, match="max_place_m2"):
        SearchParams(max_place_m2=-1.0)


def test_a_sliver_joins_its_neighbour(monkeypatch):
    # A hall with a thin mast 40 m tall on its roof line: cut in three, the top strip
    # holds only 107 m^2 of mast, under a quarter of a strip, and joins the middle one.
    ring = [[0, 0], [100, 0], [100, 40], [52, 40], [52, 80], [48, 80], [48, 40], [0, 40]]
    b = _hall(centre=(50.0, 20.0), length=100.0, width=40.0, outline=ring)
    pieces = split_places([b], max_area_m2=1500)
    assert len(pieces) == 2
    assert _union(pieces).symmetric_difference(building_shape(b)).area < 1e-6
    assert max(p.width_m for p in pieces) == pytest.approx(80.0 - 80.0 / 3)
    monkeypatch.setattr("swarmsearch.planning.place_pieces.MIN_PIECE_SHARE", 0.0)
    assert len(split_places([b], max_area_m2=1500)) == 3


def _passes(b, radius):
    """How many passes a cover of ``b`` flies (distinct offsets across its heading)."""
    w = cover_waypoints(building_shape(b), start_xy=[-50, -50], radius_m=radius)
    return len({round(float(y), 3) for y in w[:, 1]})


def test_strips_of_whole_bands_fly_no_more_passes_than_the_whole():
    # 60 m across is 5 bands of a 7.95 m cover; two equal 30 m strips would fly 3 + 3.
    b = _hall(length=100.0, width=60.0)
    radius = SearchParams(loop="cover").cover_radius_m
    band = cover_band_m(radius)
    assert math.ceil(60.0 / band) == 5 == _passes(b, radius)
    equal = split_places([b], max_area_m2=3500)
    assert [_passes(p, radius) for p in equal] == [3, 3]
    banded = split_places([b], max_area_m2=3500, band_m=band)
    assert [_passes(p, radius) for p in banded] == [3, 2]
    assert _union(banded).symmetric_difference(building_shape(b)).area < 1e-6
    # Never more strips than bands: a strip of less than one pass is no use.
    assert len(split_places([b], max_area_m2=300, band_m=band)) == 5
    with pytest.raises(ValueError, match="band_m"):
        split_places([b], max_area_m2=3500, band_m=0.0)
