"""Polygon helpers (property tests) and the claims the built-in scenario files make."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch import paper
from swarmsearch.world import load_scenario
from swarmsearch.world import polygons as pg

coord = st.floats(-500, 500, allow_nan=False)
size = st.floats(0.5, 50, allow_nan=False)
angle = st.floats(-2 * math.pi, 2 * math.pi, allow_nan=False)


@st.composite
def convex_rings(draw):
    """Star-shaped-about-the-centre rings with sorted angles: always simple."""
    n = draw(st.integers(3, 12))
    angles = np.sort(
        draw(st.lists(st.floats(0, 2 * math.pi - 1e-3), min_size=n, max_size=n, unique=True))
    )
    if np.min(np.diff(np.r_[angles, angles[0] + 2 * math.pi])) < 0.05:
        angles = np.linspace(0, 2 * math.pi, n, endpoint=False)
    r = draw(st.floats(1, 40))
    cx, cy = draw(coord), draw(coord)
    return np.c_[cx + r * np.cos(angles), cy + r * np.sin(angles)]


@settings(max_examples=60, deadline=None)
@given(convex_rings())
def test_circle_rings_are_simple_and_reverse_flips_area(ring):
    assert pg.ring_problem(ring) is None
    assert pg.signed_area(ring) > 0
    assert pg.signed_area(ring[::-1]) == pytest.approx(-pg.signed_area(ring))


@settings(max_examples=60, deadline=None)
@given(coord, coord, size, size, angle)
def test_rectangle_corners_area_centroid(cx, cy, length, width, heading):
    c = pg.rectangle_corners([cx, cy], [length, width], heading)
    assert pg.signed_area(c) == pytest.approx(length * width, rel=1e-9)
    np.testing.assert_allclose(pg.polygon_centroid(c), [cx, cy], atol=1e-6)
    np.testing.assert_allclose(
        c[1] - c[0], length * np.array([math.cos(heading), math.sin(heading)]), atol=1e-9
    )
    assert pg.ring_problem(c) is None


@settings(max_examples=40, deadline=None)
@given(convex_rings(), convex_rings(), coord, coord)
def test_ring_distance_symmetric_and_translation_invariant(a, b, dx, dy):
    d = pg.ring_distance(a, b)
    assert d >= 0
    assert d == pytest.approx(pg.ring_distance(b, a), abs=1e-9)
    shift = np.array([dx, dy])
    assert pg.ring_distance(a + shift, b + shift) == pytest.approx(d, abs=1e-6)


def test_ring_distance_nested_and_touching():
    big = pg.rectangle_corners([0, 0], [20, 20], 0.0)
    small = pg.rectangle_corners([0, 0], [2, 2], 0.3)
    assert pg.ring_distance(big, small) == 0.0
    right = pg.rectangle_corners([15, 0], [10, 4], 0.0)  # shares the x = 10 wall
    assert pg.ring_distance(big, right) == 0.0


@pytest.mark.parametrize(
    ("ring", "fragment"),
    [
        ([], "0 distinct vertices"),
        ([[1, 1]], "1 distinct vertex "),
        ([[0, 0], [1, 0], [2, 0], [3, 0]], "zero area"),
        ([[0, 0], [4, 0], [4, 4], [2, -1], [0, 4]], "cross"),
        ([[0, 0], [4, 0], [4, 4], [4, 0.0 + 2], [0, 4]], "spike"),
        # A figure-eight touching itself at one vertex is not simple either.
        ([[0, 0], [2, 2], [4, 0], [4, 4], [2, 2], [0, 4]], "cross"),
        ([[0, 0], [1e-4, 0], [1e-4, 1e-4]], "degenerate"),
    ],
)
def test_ring_problems(ring, fragment):
    problem = pg.ring_problem(pg.clean_ring(ring))
    assert problem is not None and fragment in problem


def test_clean_ring_drops_only_repeats():
    r = pg.clean_ring([[0, 0], [0, 0], [1, 0], [1, 1], [1, 1], [0, 0]])
    np.testing.assert_array_equal(r, [[0, 0], [1, 0], [1, 1]])
    assert pg.clean_ring(np.empty((0, 2))).shape == (0, 2)


# ------------------------------------------------------------ built-in claims


@pytest.fixture(scope="module")
def mckenna():
    return load_scenario("mckenna")


def test_mckenna_is_the_paper_area(mckenna):
    np.testing.assert_array_equal(mckenna.area_min, [0.0, 0.0])
    np.testing.assert_allclose(mckenna.area_size, paper.SEARCH_AREA_M)
    assert mckenna.resolution_m == 0.5 and mckenna.margin_m == 80.0


def test_mckenna_buildings_match_the_description(mckenna):
    bs = mckenna.buildings
    assert len(bs) == 15
    church = next(b for b in bs if b.name == "church")
    assert 12.0 <= church.height_m <= 14.0
    assert church.height_m == max(b.height_m for b in bs)
    others = [b.height_m for b in bs if b is not church]
    assert min(others) > paper.THRESHOLD_HEIGHT_M and max(others) <= 12.0  # 1-3 storeys
    rotated = {round(math.degrees(b.heading_rad)) % 90 for b in bs if b.source == "rectangle"} - {0}
    assert len(rotated) >= 4
    assert 1 <= sum(b.source == "polygon" for b in bs) <= 2
    areas = [b.area_m2 for b in bs]
    assert min(areas) >= 75 and max(areas) <= 460
    lo, hi = mckenna.area_min, mckenna.area_max
    for b in bs:
        assert np.all(b.footprint >= lo + 6) and np.all(b.footprint <= hi - 6)


def test_mckenna_buildings_at_least_8_m_apart(mckenna):
    gaps = [
        pg.ring_distance(a.footprint, b.footprint)
        for a, b in itertools.combinations(mckenna.buildings, 2)
    ]
    assert min(gaps) >= 8.0


def test_mckenna_vegetation_is_below_the_threshold_and_off_buildings(mckenna):
    veg = mckenna.vegetation
    assert 10 <= len(veg) <= 20
    assert all(v.height_m < paper.THRESHOLD_HEIGHT_M for v in veg)
    for v in veg:
        disc = np.c_[
            v.center[0] + v.radius_m * np.cos(np.linspace(0, 2 * np.pi, 24, endpoint=False)),
            v.center[1] + v.radius_m * np.sin(np.linspace(0, 2 * np.pi, 24, endpoint=False)),
        ]
        assert all(pg.ring_distance(disc, b.footprint) > 1.0 for b in mckenna.buildings)
        assert np.all(v.center - v.radius_m >= mckenna.area_min)
        assert np.all(v.center + v.radius_m <= mckenna.area_max)


def test_mckenna_start_and_fugitive(mckenna):
    a, b = mckenna.aircraft  # the paper's pair
    np.testing.assert_allclose(a.position, [-40.0, -40.0, paper.MAPPING_ALTITUDE_M])
    assert math.dist(a.position, b.position) == pytest.approx(paper.SEPARATION_M, abs=0.01)
    assert b.heading_rad == a.heading_rad
    assert math.degrees(a.heading_rad) % 360 == pytest.approx(225.0)
    assert a.sensor == "laser"
    assert mckenna.fugitive.building is None and mckenna.fugitive.radius_m == 15.0


def test_mckenna_file_says_the_layout_is_an_assumption(mckenna):
    head = mckenna.path.read_text().split("\nname")[0]
    assert "ASSUMPTION" in head and "McKenna MOUT" in head and "church" in head


def test_tiny_is_as_promised():
    s = load_scenario("tiny")
    np.testing.assert_allclose(s.area_size, [60.0, 60.0])
    assert s.margin_m == 70.0 and 2 <= len(s.buildings) <= 3 and len(s.vegetation) >= 1
    assert any(b.heading_rad % (math.pi / 2) > 1e-6 for b in s.buildings)
    assert s.fugitive.building == 0 and len(s.aircraft) == 1
    a = s.aircraft[0]
    assert np.all(a.position[:2] < s.area_min)
    away = a.position[:2] - s.area_center
    facing = np.array([math.cos(a.heading_rad), math.sin(a.heading_rad)])
    assert facing @ away > 0.9 * np.linalg.norm(away)
