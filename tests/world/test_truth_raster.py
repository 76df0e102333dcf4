"""The truth raster: heights, building ids, holes, domes, determinism, lookups."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from scipy import ndimage

from swarmsearch import paper
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.world import (
    Building,
    Scenario,
    Vegetation,
    build_world,
    builtin_scenarios,
    load_scenario,
)
from swarmsearch.world.polygons import as_polygon
from swarmsearch.world.raster import _block, footprint_mask

DATA = Path(__file__).parents[1] / "data"


def _scenario(*buildings, vegetation=(), ground=0.0, resolution=0.5):
    return Scenario(
        name="t",
        area_min=np.zeros(2),
        area_max=np.full(2, 60.0),
        margin_m=10.0,
        resolution_m=resolution,
        ground_m=ground,
        buildings=tuple(buildings),
        vegetation=tuple(vegetation),
    )


@pytest.fixture(scope="module")
def tiny_world():
    return build_world(load_scenario("tiny"))


def test_grid_covers_area_plus_margin(tiny_world):
    g, s = tiny_world.grid, tiny_world.scenario
    np.testing.assert_allclose(g.xy_min, s.world_min)
    assert np.all(g.xy_max >= s.world_max - 1e-9)
    assert g.resolution == s.resolution_m


def test_mckenna_raster_size():
    w = build_world(load_scenario("mckenna"))
    assert w.grid.shape == (644, 613)  # 321.5 m x 306.3 m at 0.5 m


def test_building_cells_have_roof_height_and_id(tiny_world):
    s = tiny_world.scenario
    for i, b in enumerate(s.buildings):
        cells = tiny_world.building_id == i
        assert cells.any()
        np.testing.assert_array_equal(tiny_world.dsm[cells], s.ground_m + b.height_m)
        # Every such cell centre is really inside the footprint.
        rows, cols = np.nonzero(cells)
        xy = tiny_world.grid.cell_to_world(rows, cols)
        assert shapely.intersects_xy(as_polygon(b.footprint, b.holes), xy[:, 0], xy[:, 1]).all()


def test_cells_off_buildings_and_vegetation_are_ground(tiny_world):
    s = tiny_world.scenario
    x, y = tiny_world.grid.cell_centers()
    near_veg = np.zeros(tiny_world.grid.shape, dtype=bool)
    for v in s.vegetation:
        near_veg |= np.hypot(x - v.center[0], y - v.center[1]) < v.radius_m
    off = (tiny_world.building_id == -1) & ~near_veg
    assert np.all(tiny_world.dsm[off] == s.ground_m)
    assert off.sum() > 0.9 * off.size


@pytest.mark.parametrize("heading_deg", [0.0, 17.0, 30.0, 45.0, 63.0, 90.0, 151.0])
def test_rotated_rectangle_area_matches(heading_deg):
    L, W = 14.0, 6.0
    b = Building.rectangle([30.0, 30.0], [L, W], math.radians(heading_deg), height_m=5.0)
    w = build_world(_scenario(b))
    area = np.count_nonzero(w.building_id == 0) * w.grid.cell_area
    assert area == pytest.approx(L * W, rel=0.03)
    # Its long axis points along the heading (second moments of the cells).
    rows, cols = np.nonzero(w.building_id == 0)
    xy = w.grid.cell_to_world(rows, cols)
    evals, evecs = np.linalg.eigh(np.cov(xy.T))
    axis = evecs[:, np.argmax(evals)]
    angle = math.degrees(math.atan2(axis[1], axis[0])) % 180.0
    assert min(abs(angle - heading_deg % 180), 180 - abs(angle - heading_deg % 180)) < 2.0


def test_polygon_with_hole_leaves_the_hole_at_ground():
    b = Building(
        footprint=[[10, 10], [40, 10], [40, 40], [10, 40]],
        holes=([[20, 20], [30, 20], [30, 30], [20, 30]],),
        height_m=9.0,
    )
    w = build_world(_scenario(b, ground=2.0))
    assert w.surface_height([25.0, 25.0]) == 2.0
    assert w.building_at([25.0, 25.0]) == -1
    assert w.surface_height([15.0, 25.0]) == 11.0
    assert w.building_at([15.0, 25.0]) == 0
    area = np.count_nonzero(w.building_id == 0) * w.grid.cell_area
    assert area == pytest.approx(900 - 100)


def test_walls_snap_to_cell_centres():
    # An edge at x = 10.1 with 0.5 m cells: the cell whose centre is 10.25 is inside,
    # the one centred at 9.75 is not.
    b = Building(footprint=[[10.1, 10.1], [20.1, 10.1], [20.1, 20.1], [10.1, 20.1]], height_m=4.0)
    w = build_world(_scenario(b))
    assert w.building_at([10.3, 15.0]) == 0 and w.building_at([9.9, 15.0]) == -1
    assert w.building_at([10.15, 15.0]) == 0  # same cell as 10.3: snapped
    # x = 20.05 is inside the true footprint, but its cell's centre (20.25) is not.
    assert w.building_at([20.05, 15.0]) == -1 and w.building_at([19.9, 15.0]) == 0


def test_vegetation_is_a_dome_and_not_a_building():
    v = Vegetation([30.0, 30.0], 2.0, 2.5)
    w = build_world(_scenario(vegetation=[v], resolution=0.25))
    assert np.all(w.building_id == -1)
    top = w.dsm.max()
    assert 2.4 < top <= 2.5
    r = np.array([0.0, 1.0, 1.6, 1.95, 2.1])
    h = w.surface_height(np.stack([30.0 + r, np.full_like(r, 30.125)], axis=-1))
    assert np.all(np.diff(h) <= 0) and h[-1] == 0.0  # falls off to the rim
    assert h[1] == pytest.approx(2.5 * math.sqrt(1 - (1.125 / 2) ** 2 - (0.125 / 2) ** 2), abs=1e-9)


def test_vegetation_on_a_roof_keeps_the_higher_surface():
    b = Building.rectangle([30.0, 30.0], [10.0, 10.0], 0.0, height_m=3.0)
    tall = Vegetation([30.0, 30.0], 1.0, 5.0)
    w = build_world(_scenario(b, vegetation=[tall]))
    assert w.surface_height([30.25, 30.25]) > 3.0
    assert w.building_at([30.25, 30.25]) == 0
    assert w.surface_height([34.0, 34.0]) == 3.0


def test_overlapping_buildings_taller_wins():
    low = Building.rectangle([25.0, 30.0], [20.0, 10.0], 0.0, height_m=4.0)
    high = Building.rectangle([35.0, 30.0], [20.0, 10.0], 0.0, height_m=8.0)
    w = build_world(_scenario(low, high))
    assert w.building_at([30.0, 30.0]) == 1 and w.surface_height([30.0, 30.0]) == 8.0
    w2 = build_world(_scenario(high, low))
    assert w2.building_at([30.0, 30.0]) == 0 and w2.surface_height([30.0, 30.0]) == 8.0
    assert w.building_at([17.0, 30.0]) == 0


def test_surface_height_lookup_shapes_and_outside(tiny_world):
    pts = np.array(
        [[[15.0, 15.0], [1e5, 1e5], [-1e5, 0.0]], [[30.0, 45.0], [0.5, 0.5], [15.0, 15.0]]]
    )
    h = tiny_world.surface_height(pts)
    assert h.shape == (2, 3)
    np.testing.assert_array_equal(h, [[6.0, 0.0, 0.0], [8.0, 0.0, 6.0]])
    assert tiny_world.surface_height(np.empty((0, 2))).shape == (0,)
    assert tiny_world.building_at(pts).shape == (2, 3)
    assert tiny_world.building_at(pts).dtype == np.int32
    np.testing.assert_array_equal(tiny_world.building_at(pts), [[0, -1, -1], [2, -1, 0]])


def test_raised_ground_everywhere():
    w = build_world(
        _scenario(Building.rectangle([30.0, 30.0], [4, 4], 0.0, height_m=3.0), ground=12.5)
    )
    assert w.ground_m == 12.5
    assert w.surface_height([1e6, 0.0]) == 12.5
    assert w.dsm.min() == 12.5 and w.dsm.max() == 15.5
    np.testing.assert_array_equal(w.height_above_ground.max(), 3.0)


def test_world_arrays_are_read_only(tiny_world):
    with pytest.raises(ValueError):
        tiny_world.dsm[0, 0] = 99.0
    with pytest.raises(ValueError):
        tiny_world.building_id[0, 0] = 3


def test_build_is_deterministic():
    s = load_scenario("mckenna")
    a, b = build_world(s), build_world(load_scenario("mckenna"))
    np.testing.assert_array_equal(a.dsm, b.dsm)
    np.testing.assert_array_equal(a.building_id, b.building_id)
    assert a.grid == b.grid


def test_mckenna_buildings_are_distinct_blobs_at_the_paper_map_resolution():
    """The file's claim: at 10 ft cells, thresholded at 10 ft, every building is one blob."""
    w = build_world(load_scenario("mckenna"))
    s = w.scenario
    coarse = GridSpec.covering(s.area_min, s.area_max, paper.MAP_RESOLUTION_M)
    x, y = w.grid.cell_centers()
    rows, cols = coarse.world_to_cell(np.stack([x, y], axis=-1))
    inside = coarse.contains_cell(rows, cols)
    top = np.full(coarse.shape, -np.inf)
    np.maximum.at(top, (rows[inside], cols[inside]), w.height_above_ground[inside])
    labels, n = ndimage.label(top >= paper.THRESHOLD_HEIGHT_M, structure=np.ones((3, 3)))
    assert n == len(s.buildings)
    # And each blob holds exactly one building's cells.
    ids_per_blob = [
        set(np.unique(w.building_id[inside][labels[rows[inside], cols[inside]] == k])) - {-1}
        for k in range(1, n + 1)
    ]
    assert all(len(ids) == 1 for ids in ids_per_blob)


# -- the footprint rule on ties (centres exactly on a ring) ---------------------------


def _crossing_reference(rings, pts):
    """Even-odd crossing test with vertices at the point's height counted above it:
    the rule matplotlib.path applied before shapely, written out for the test."""
    tx, ty = pts[:, 0], pts[:, 1]
    inside = np.zeros(len(pts), dtype=bool)
    for ring in rings:
        ring = np.asarray(ring, dtype=float)
        for (x0, y0), (x1, y1) in zip(ring, np.roll(ring, -1, axis=0), strict=True):
            f0, f1 = y0 >= ty, y1 >= ty
            right = ((y1 - ty) * (x0 - x1) >= (x1 - tx) * (y0 - y1)) == f1
            inside ^= (f0 != f1) & right
    return inside


def _lattice(lo, hi, res=0.5):
    g = np.arange(lo + 0.5 * res, hi, res)
    xx, yy = np.meshgrid(g, g)
    return np.stack([xx.ravel(), yy.ravel()], axis=1)


# Vertices on cell centres of a 0.5 m grid from 0: every edge runs through centres.
TIE_POLYGONS = {
    "square": ([[1.25, 1.25], [4.25, 1.25], [4.25, 3.75], [1.25, 3.75]], ()),
    "concave L": (
        [[0.75, 0.75], [5.25, 0.75], [5.25, 2.75], [2.75, 2.75], [2.75, 5.25], [0.75, 5.25]],
        (),
    ),
    "diamond (45 degree edges)": ([[3.25, 0.25], [6.25, 3.25], [3.25, 6.25], [0.25, 3.25]], ()),
    "triangle, corner on top": ([[0.75, 0.75], [5.75, 0.75], [2.25, 4.75]], ()),
    "square with a hole": (
        [[0.25, 0.25], [5.75, 0.25], [5.75, 5.75], [0.25, 5.75]],
        ([[2.25, 2.25], [2.25, 3.75], [3.75, 3.75], [3.75, 2.25]],),
    ),
}


@pytest.mark.parametrize("name", TIE_POLYGONS)
def test_footprint_mask_matches_the_crossing_rule_with_centres_on_the_ring(name):
    outer, holes = TIE_POLYGONS[name]
    pts = _lattice(-0.5, 7.0)
    poly = as_polygon(outer, holes)
    on_ring = shapely.intersects_xy(poly.boundary, pts[:, 0], pts[:, 1])
    assert on_ring.sum() >= 8  # the case under test: many centres exactly on edges
    got = footprint_mask(
        np.asarray(outer, float), tuple(np.asarray(h, float) for h in holes), pts, 0.5
    )
    np.testing.assert_array_equal(got, _crossing_reference([outer, *holes], pts))
    # Strictly inside and strictly outside are shapely's plain answers.
    np.testing.assert_array_equal(got[~on_ring], shapely.contains_xy(poly, *pts[~on_ring].T))


def test_footprint_mask_tie_rule_edge_by_edge():
    sq = np.array([[0.25, 0.25], [2.25, 0.25], [2.25, 2.25], [0.25, 2.25]])
    pts = np.array(
        [
            [1.25, 0.25],
            [1.25, 2.25],
            [0.25, 1.25],
            [2.25, 1.25],  # S, N, W, E
            [0.25, 0.25],
            [2.25, 2.25],
            [0.25, 2.25],
        ]
    )  # SW, NE, NW corners
    np.testing.assert_array_equal(
        footprint_mask(sq, (), pts, 0.5), [False, True, True, True, False, True, True]
    )
    # A reflex corner with both edges running down from it (the peak of a W-shaped
    # south wall): the polygon reaches it from below, so it is in (matplotlib's
    # crossing test alone said out; no built-in or test scenario has such a centre).
    w = np.array([[0.25, 0.25], [1.25, 1.25], [2.25, 0.25], [2.25, 3.25], [0.25, 3.25]])
    assert footprint_mask(w, (), np.array([[1.25, 1.25]]), 0.5).tolist() == [True]
    assert not _crossing_reference([w], np.array([[1.25, 1.25]]))[0]


def test_footprint_mask_keeps_the_shape_of_its_centres():
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    centres = _lattice(-1.0, 2.0).reshape(6, 6, 2)
    assert footprint_mask(sq, (), centres, 0.5).shape == (6, 6)
    assert footprint_mask(sq, (), centres[..., :0, :], 0.5).shape == (6, 0)


SCENARIOS = [*builtin_scenarios(), *(str(p) for p in sorted(DATA.glob("*.toml")))]


@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("resolution", [0.5, 1.0, 2.0])
def test_every_scenario_rasterises_as_the_crossing_rule_does(name, resolution):
    """Cell for cell, the built-in and test scenarios' footprints at the default truth
    resolution and two coarser ones (where more centres fall on edges)."""
    s = load_scenario(name)
    grid = GridSpec.covering(s.world_min, s.world_max, resolution)
    for b in s.buildings:
        block = _block(grid, b.footprint.min(axis=0), b.footprint.max(axis=0))
        if block is None:
            continue
        pts = block[2].reshape(-1, 2)
        got = footprint_mask(b.footprint, b.holes, pts, resolution)
        np.testing.assert_array_equal(got, _crossing_reference([b.footprint, *b.holes], pts))
