"""Buildings as they are (issue 14): the split method, outlines and outline loops.

``split_blobs`` on its own: ``test_blob_split.py``.

Synthetic top-surface maps: footprints rasterised at 0.25 m and each 10 ft map cell
given the highest roof in it (the aircraft's height-map rule, no noise), so blobs
widen and merge exactly as on a live map.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from scipy import ndimage
from shapely import affinity

from swarmsearch.agent.search import SearchParams
from swarmsearch.errors import ParameterError
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.paper import THRESHOLD_HEIGHT_M
from swarmsearch.planning.buildings import detect_buildings, fit_rectangles
from swarmsearch.planning.outlines import blob_outline
from swarmsearch.planning.search_path import loop_waypoints, outline_waypoints

A = 3.048
GRID = GridSpec((0.0, 0.0), A, (24, 24))


def top_surface(shapes, grid=GRID, fine=0.25):
    """Heights (R, C): each cell the highest roof of ``shapes`` [(polygon, height)] in it."""
    h = np.zeros(grid.shape)
    x0, y0 = grid.xy_min
    for poly, z in shapes:
        minx, miny, maxx, maxy = poly.bounds
        xs = np.arange(minx + fine / 2, maxx, fine)
        ys = np.arange(miny + fine / 2, maxy, fine)
        x, y = np.meshgrid(xs, ys)
        inside = shapely.contains_xy(poly, x, y)
        r = np.floor((y[inside] - y0) / A).astype(int)
        c = np.floor((x[inside] - x0) / A).astype(int)
        np.maximum.at(h, (r, c), z)
    return h


def iou(outline, holes, poly):
    p = shapely.Polygon(outline, holes)
    return p.intersection(poly).area / p.union(poly).area


def both(shapes, **kw):
    h = top_surface(shapes)
    rect = detect_buildings(h, GRID, ground=0.0, wall_offset_cells=0.5, **kw)
    split = detect_buildings(h, GRID, ground=0.0, wall_offset_cells=0.5, method="split", **kw)
    return rect, split


def test_two_roofs_of_different_height_wall_to_wall_come_apart():
    west, east = shapely.box(20.3, 30.2, 34.3, 40.2), shapely.box(34.3, 30.2, 46.3, 40.2)
    rect, split = both([(west, 5.0), (east, 8.0)])
    assert len(rect) == 1  # the paper's method: one blob, one building
    assert len(split) == 2
    assert sorted(round(b.height_m) for b in split) == [5, 8]
    assert sorted(b.max_height_m for b in split) == [5.0, 8.0]
    # Each part's outline lies on its own roof.
    for b in split:
        truth = west if b.height_m < 6 else east
        assert iou(b.outline, b.holes, truth) > 0.6


def test_two_roofs_3m_apart_of_different_heights_come_apart():
    a, b = shapely.box(20.3, 30.2, 32.3, 40.2), shapely.box(35.3, 30.2, 47.3, 40.2)
    rect, split = both([(a, 5.0), (b, 9.0)])
    assert (len(rect), len(split)) == (1, 2)


@pytest.mark.parametrize("angle", [15, 30])
def test_two_boxes_6m_apart_touching_through_a_staircase_come_apart(angle):
    """Rotated, their blobs touch at a few staircase cells (8-connected): a neck. Over
    placements across a cell, the split method always parts them; the paper's mostly
    does not."""
    merged = 0
    for dx, dy in [(0.0, 0.0), (0.8, 1.9), (1.6, 0.5), (2.3, 2.7), (2.9, 1.2)]:
        a, b = (
            shapely.box(14 + dx, 30 + dy, 26 + dx, 40 + dy),
            shapely.box(32 + dx, 30 + dy, 44 + dx, 40 + dy),
        )
        shapes = [(affinity.rotate(p, angle, origin=(30, 35)), 6.0) for p in (a, b)]
        rect, split = both(shapes)
        merged += len(rect) == 1
        assert len(split) == 2
        for d in split:
            assert max(iou(d.outline, d.holes, p) for p, _ in shapes) > 0.55
    assert merged >= 3


def test_same_height_3m_apart_stays_one_the_documented_limit():
    """The cell holding a 3 m gap holds both roof edges: no neck, no step to cut at."""
    a, b = shapely.box(20.3, 30.2, 32.3, 40.2), shapely.box(35.3, 30.2, 47.3, 40.2)
    rect, split = both([(a, 6.0), (b, 6.0)])
    assert (len(rect), len(split)) == (1, 1)


def test_an_l_shape_stays_one_and_its_outline_fits_better_than_its_rectangle():
    ell = shapely.Polygon([(20, 20), (45, 20), (45, 28), (28, 28), (28, 45), (20, 45)])
    ell = affinity.translate(ell, 0.4, 0.7)
    rect, split = both([(ell, 7.0)])
    assert (len(rect), len(split)) == (1, 1)
    b = split[0]
    assert b.holes == ()
    outline_iou = iou(b.outline, (), ell)
    rect_iou = iou(b.corners(), (), ell)
    assert outline_iou > 0.75 and rect_iou < 0.6
    assert len(b.outline) <= 10  # simplified: the staircase is gone


def test_a_courtyard_building_stays_one_with_one_hole():
    outer = [(15, 15), (51, 15), (51, 51), (15, 51)]
    court = [(25, 25), (25, 41), (41, 41), (41, 25)]
    ring = shapely.Polygon(outer, [court])
    rect, split = both([(ring, 8.0)])
    assert (len(rect), len(split)) == (1, 1)
    b = split[0]
    assert len(b.holes) == 1
    assert iou(b.outline, b.holes, ring) > 0.75
    hole = shapely.Polygon(b.holes[0])
    assert hole.area == pytest.approx(16 * 16, rel=0.35)
    # Orientation: the outer ring counterclockwise, the hole clockwise.
    assert shapely.Polygon(b.outline).exterior.is_ccw and not shapely.LinearRing(b.holes[0]).is_ccw


def test_the_rectangle_method_is_the_paper_fit_unchanged():
    """The default method, its records' rectangle fields, and the split method's
    agreement where there is nothing to split."""
    west, east = shapely.box(20.3, 30.2, 34.3, 40.2), shapely.box(34.3, 30.2, 46.3, 40.2)
    h = top_surface([(west, 5.0), (east, 8.0)])
    default = detect_buildings(h, GRID, ground=0.0)
    assert default == detect_buildings(h, GRID, ground=0.0, method="rectangle")
    [b] = default
    labels, n = ndimage.label(h > THRESHOLD_HEIGHT_M, structure=np.ones((3, 3)))
    center, length, width, heading = fit_rectangles(labels, GRID, n)
    assert n == 1 and np.array_equal(b.center_xy, center[0])
    assert (b.length_m, b.width_m, b.heading_rad) == (length[0], width[0], heading[0])
    assert b.cell_count == int((labels > 0).sum())
    single = top_surface([(west, 5.0)])
    r = detect_buildings(single, GRID, ground=0.0)
    s = detect_buildings(single, GRID, ground=0.0, method="split")
    assert r == s
    d = r[0].to_dict()
    assert set(d) == {"id", "center_m", "length_m", "width_m", "heading_deg", "height_m",
                      "area_m2", "cells", "outline", "holes"}  # fmt: skip
    assert d["holes"] == [] and len(d["outline"]) == 4


def test_bad_parameters_are_refused():
    above = np.full((5, 8), 6.0)
    with pytest.raises(ValueError, match="method"):
        detect_buildings(above, GridSpec((0, 0), 1.0, (5, 8)), ground=0.0, method="watershed")
    with pytest.raises(ValueError, match="mask"):
        blob_outline(np.zeros((3, 3), bool), GridSpec((0, 0), 1.0, (3, 3)))
    with pytest.raises(ParameterError, match="detection"):
        SearchParams(detection="blobs")
    with pytest.raises(ParameterError, match="loop"):
        SearchParams(loop="circle")


# -- the outline loop ------------------------------------------------------------------


def test_outline_loop_circles_an_l_at_the_standoff():
    ell = shapely.Polygon([(0, 0), (25, 0), (25, 8), (8, 8), (8, 25), (0, 25)])
    path = outline_waypoints(
        np.asarray(ell.exterior.coords)[:-1], start_xy=[40, 40], standoff_m=5.0, spacing_m=10.0
    )
    assert np.allclose(path[0], path[-1])
    line = shapely.LineString(path)
    # Never closer than the stand-off, and it hugs the L (not its bounding rectangle).
    assert line.distance(ell) == pytest.approx(5.0, abs=0.05)
    assert max(shapely.Point(p).distance(ell) for p in path) < 5.0 * 2**0.5 + 0.1
    assert shapely.Polygon(path).contains(ell)
    assert not shapely.Polygon(path).contains(shapely.Point(20, 20))  # the yard is outside
    assert shapely.LinearRing(path).is_ccw
    assert np.max(np.hypot(*np.diff(path, axis=0).T)) <= 10.0 + 1e-9


def test_outline_loop_adds_inner_passes_over_a_wide_building():
    wide = [(0, 0), (60, 0), (60, 50), (0, 50)]
    path = outline_waypoints(wide, start_xy=[0, -20], standoff_m=5.0, coverage_radius_m=15.0)
    poly = shapely.Polygon(wide)
    covered = shapely.LineString(path).buffer(15.0 + 1e-6)
    assert covered.contains(poly)
    plain = outline_waypoints(wide, start_xy=[0, -20], standoff_m=5.0)
    assert len(path) > len(plain)
    # A narrow one needs none.
    narrow = [(0, 0), (40, 0), (40, 18), (0, 18)]
    assert len(outline_waypoints(narrow, start_xy=[0, 0], coverage_radius_m=15.0)) == len(
        outline_waypoints(narrow, start_xy=[0, 0])
    )


def test_loop_waypoints_dispatch_and_fallback():
    ell = shapely.Polygon([(20, 20), (45, 20), (45, 28), (28, 28), (28, 45), (20, 45)])
    [b] = detect_buildings(top_surface([(ell, 7.0)]), GRID, ground=0.0, wall_offset_cells=0.5)
    rect = loop_waypoints(b, shape="rectangle", start_xy=[0, 0])
    out = loop_waypoints(b, shape="outline", start_xy=[0, 0])
    # The outline's loop holds the L and leaves its yard; the moment rectangle's (at
    # 45 degrees, round the crook) cuts the L's arm ends off.
    assert shapely.Polygon(out).contains(ell) and not shapely.Polygon(out).contains(
        shapely.Point(40, 40)
    )
    assert not shapely.Polygon(rect).contains(ell)
    from dataclasses import replace

    bare = replace(b, outline=None, holes=())  # as received over the radio
    assert np.array_equal(loop_waypoints(bare, shape="outline", start_xy=[0, 0]), rect)
    with pytest.raises(ValueError, match="shape"):
        loop_waypoints(b, shape="spiral", start_xy=[0, 0])


# -- regular outlines (orientation fit) ------------------------------------------------


def _outline_ious(poly, **kw):
    h = top_surface([(poly, 7.0)])
    [b] = detect_buildings(h, GRID, ground=0.0, wall_offset_cells=0.5, **kw)
    return b, iou(b.outline, b.holes, poly)


@pytest.mark.parametrize("angle", [12.0, 20.0, 33.0])
def test_a_rotated_house_gets_a_regular_outline_closer_than_the_cells_one(angle):
    house = affinity.rotate(shapely.box(22.3, 28.6, 44.3, 39.6), angle, origin="centroid")
    cells, old = _outline_ious(house, outline="cells")
    reg, new = _outline_ious(house)  # the default
    assert new > old + 0.02 and new > 0.83
    assert len(reg.outline) <= 6 < len(cells.outline)
    # Its long walls are straight lines at the house's angle, within a few degrees.
    d = np.diff(np.vstack([reg.outline, reg.outline[:1]]), axis=0)
    longest = d[np.argmax(np.hypot(d[:, 0], d[:, 1]))]
    off = (np.degrees(np.arctan2(longest[1], longest[0])) - angle) % 90.0
    assert min(off, 90.0 - off) < 6.0


def test_a_rotated_l_stays_an_l_and_a_courtyard_keeps_its_hole():
    ell = shapely.Polygon([(20, 20), (46, 20), (46, 29), (29, 29), (29, 46), (20, 46)])
    ell = affinity.rotate(ell, 18.0, origin="centroid")
    b, new = _outline_ious(ell)
    _, old = _outline_ious(ell, outline="cells")
    assert new > old and new > 0.8
    reflex = shapely.Polygon(b.outline)
    assert 6 <= len(b.outline) <= 8 and reflex.convex_hull.area > 1.15 * reflex.area
    court = shapely.Polygon(
        [(15, 15), (51, 15), (51, 51), (15, 51)], [[(25, 25), (25, 41), (41, 41), (41, 25)]]
    )
    court = affinity.rotate(court, 15.0, origin="centroid")
    c, new = _outline_ious(court)
    _, old = _outline_ious(court, outline="cells")
    assert len(c.holes) == 1 and new >= old - 0.01 and new > 0.75
    assert shapely.Polygon(c.outline).exterior.is_ccw and not shapely.LinearRing(c.holes[0]).is_ccw


def test_regular_outlines_of_degenerate_blobs():
    g = GridSpec((0.0, 0.0), 3.0, (5, 5))
    for cells in ([(2, 2)], [(2, 2), (2, 3)], [(1, 1), (2, 2), (3, 3)], [(1, 1), (1, 2), (2, 1)]):
        m = np.zeros(g.shape, bool)
        m[tuple(np.array(cells).T)] = True
        for method in ("regular", "cells"):
            outer, holes = blob_outline(m, g, wall_offset_cells=0.5, method=method)
            p = shapely.Polygon(outer, holes)
            assert p.is_valid and p.area > 0 and p.exterior.is_ccw
    # An axis-aligned rectangle is the same either way.
    m = np.zeros(g.shape, bool)
    m[1:3, 1:4] = True
    a = blob_outline(m, g, wall_offset_cells=0.5)
    b = blob_outline(m, g, wall_offset_cells=0.5, method="cells")
    assert shapely.Polygon(a[0]).symmetric_difference(shapely.Polygon(b[0])).area < 1e-9
    with pytest.raises(ValueError, match="method"):
        blob_outline(m, g, method="smooth")
    with pytest.raises(ValueError, match="snap_deg"):
        blob_outline(m, g, snap_deg=45.0)


def test_the_outline_option_changes_only_the_outline():
    house = affinity.rotate(shapely.box(22.3, 28.6, 44.3, 39.6), 20.0, origin="centroid")
    h = top_surface([(house, 7.0)])
    [a] = detect_buildings(h, GRID, ground=0.0, wall_offset_cells=0.5, method="split")
    [b] = detect_buildings(h, GRID, ground=0.0, wall_offset_cells=0.5, method="split",
                           outline="cells")  # fmt: skip
    da, db = a.to_dict(), b.to_dict()
    assert da.pop("outline") != db.pop("outline")
    assert da == db


def _chord_orientation_by_loop(ring, half_m):
    """chord_orientation as first written: the smoothing one bin at a time."""
    import math

    closed = np.vstack([ring, ring[:1]])
    seg = np.hypot(*np.diff(closed, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    total = float(s[-1])
    t = np.arange(0.0, total, half_m / 8.0)

    def at(u):
        u = np.mod(u, total)
        return np.column_stack([np.interp(u, s, closed[:, 0]), np.interp(u, s, closed[:, 1])])

    d = at(t + half_m) - at(t - half_m)
    phi4 = 4.0 * np.arctan2(d[:, 1], d[:, 0])
    deg = np.degrees(np.mod(phi4, 2 * math.pi)) / 4.0
    hist = np.bincount(np.floor(deg).astype(int) % 90, minlength=90).astype(float)
    k = np.arange(-9, 10)
    kern = np.exp(-0.5 * (k / 3.0) ** 2)
    smooth = np.array([np.sum(kern * hist[(i + k) % 90]) for i in range(90)])
    mode = (int(np.argmax(smooth)) + 0.5) * 4.0 * math.pi / 180.0
    near = np.abs(np.angle(np.exp(1j * (phi4 - mode)))) <= math.radians(40.0)
    out = float(np.angle(np.exp(1j * phi4[near]).sum()) / 4.0) % (math.pi / 2)
    return 0.0 if out >= math.pi / 2 - 1e-12 else out


def test_the_chord_vote_smoothing_all_at_once_is_the_loop_bit_for_bit():
    from swarmsearch.planning.outlines import chord_orientation

    rng = np.random.default_rng(3)
    for _ in range(200):
        n = int(rng.integers(4, 40))
        angles = np.sort(rng.uniform(0, 2 * np.pi, n))
        radii = rng.uniform(5, 30, n)
        ring = np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])
        ring = np.round(ring / 3.048) * 3.048  # on a map's lattice, as blobs are
        ring = ring[np.any(np.diff(np.vstack([ring, ring[:1]]), axis=0) != 0, axis=1)]
        if len(ring) < 3:
            continue
        for half in (3.0, 6.0, 9.0):
            assert chord_orientation(ring, half) == _chord_orientation_by_loop(ring, half)
