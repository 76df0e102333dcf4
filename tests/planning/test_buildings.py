"""Hide-location detection: threshold, blobs, moment rectangles (the ground estimate's
own tests: test_ground.py)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

from swarmsearch import paper
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning.buildings import (
    detect_buildings,
    estimate_ground,
    fit_rectangles,
    threshold_mask,
)
from swarmsearch.planning.detected_building import SQUARE_ASPECT, DetectedBuilding

A = paper.MAP_RESOLUTION_M  # the paper's 10 ft cell


def _corners(center, size, heading):
    hl, hw = 0.5 * size[0], 0.5 * size[1]
    local = np.array([[-hl, -hw], [hl, -hw], [hl, hw], [-hl, hw]])
    c, s = math.cos(heading), math.sin(heading)
    return local @ np.array([[c, s], [-s, c]]) + np.asarray(center, dtype=float)


def _centre_rule(ring, grid):
    """Cells whose centre is inside the polygon (no dilation)."""
    x, y = grid.cell_centers()
    return shapely.contains_xy(shapely.Polygon(ring), x, y).reshape(grid.shape)


def _top_surface_rule(ring, grid, sub=8):
    """Cells any part of which is inside the polygon (what a top-surface map sees)."""
    fine = GridSpec(grid.origin, grid.resolution / sub, (grid.rows * sub, grid.cols * sub))
    m = _centre_rule(ring, fine)
    return m.reshape(grid.rows, sub, grid.cols, sub).any(axis=(1, 3))


def _axis_error_deg(a, b):
    d = math.fmod(abs(a - b), math.pi)
    return math.degrees(min(d, math.pi - d))


# -- the moment fit ---------------------------------------------------------------


@pytest.mark.parametrize("shape", [(1, 1), (1, 5), (2, 2), (3, 7), (6, 4), (10, 1)])
def test_whole_blocks_are_fitted_exactly(shape):
    g = GridSpec((100.0, -50.0), A, (14, 14))
    lab = np.zeros(g.shape, int)
    r, c = shape
    lab[2 : 2 + r, 3 : 3 + c] = 1
    center, length, width, heading = fit_rectangles(lab, g)
    np.testing.assert_allclose(center[0], g.cell_to_world(2 + (r - 1) / 2, 3 + (c - 1) / 2))
    np.testing.assert_allclose([length[0], width[0]], [max(r, c) * A, min(r, c) * A])
    assert heading[0] == (0.0 if c >= r else pytest.approx(math.pi / 2))
    # The half-cell correction makes L * W the blob's area for whole blocks.
    assert length[0] * width[0] == pytest.approx(r * c * A * A)


def test_fit_rectangles_of_no_blobs_and_bad_labels():
    g = GridSpec((0.0, 0.0), 1.0, (3, 3))
    c, L, W, h = fit_rectangles(np.zeros((3, 3), int), g)
    assert c.shape == (0, 2) and L.shape == W.shape == h.shape == (0,)
    with pytest.raises(ValueError, match="labels: expected the grid's shape"):
        fit_rectangles(np.zeros((2, 3), int), g)
    lab = np.zeros((3, 3), int)
    lab[0, 0] = 2
    with pytest.raises(ValueError, match=r"every label 1\.\.n"):
        fit_rectangles(lab, g)


@pytest.mark.parametrize("deg", range(0, 180, 10))
def test_heading_of_an_elongated_rectangle_at_every_angle(deg):
    g = GridSpec((0.0, 0.0), 1.0, (60, 60))
    ring = _corners([30.3, 29.8], [36.0, 9.0], math.radians(deg))
    h = np.where(_centre_rule(ring, g), 5.0, 0.0)
    [b] = detect_buildings(h, g, ground=0.0)
    assert _axis_error_deg(b.heading_rad, math.radians(deg)) < 2.0
    assert abs(b.length_m - 36.0) <= 1.5 and abs(b.width_m - 9.0) <= 1.0
    assert 0.0 <= b.heading_rad < math.pi
    assert b.heading_defined


@settings(max_examples=80, deadline=None)
@given(
    length=st.floats(8.0, 40.0),
    aspect=st.floats(1.0, 4.0),
    deg=st.floats(0.0, 180.0),
    dx=st.floats(0.0, 1.0),
    dy=st.floats(0.0, 1.0),
)
def test_moment_fit_recovers_rasterised_rectangles(length, aspect, deg, dx, dy):
    """Sides within about a cell, heading within a cell's worth of the length."""
    width = max(length / aspect, 3.0)
    g = GridSpec((0.0, 0.0), 1.0, (56, 56))
    ring = _corners([28.0 + dx, 28.0 + dy], [length, width], math.radians(deg))
    h = np.where(_centre_rule(ring, g), 5.0, 0.0)
    [b] = detect_buildings(h, g, ground=0.0, min_cells=1)
    assert abs(b.length_m - max(length, width)) <= 2.0
    assert abs(b.width_m - min(length, width)) <= 1.0 + 1e-9  # a cell, less rounding
    assert np.hypot(*(b.center_xy - [28.0 + dx, 28.0 + dy])) <= 1.0
    if length >= 12.0 and length / width >= 2.0:
        # A heading error e moves the rectangle's ends by L * e / 2: at most a cell.
        assert math.radians(_axis_error_deg(b.heading_rad, math.radians(deg))) * length <= 2.0


@pytest.mark.parametrize("deg", [0.0, 17.0, 45.0, 72.0, 130.0])
@pytest.mark.parametrize("size", [(12.0, 8.0), (30.0, 15.0), (20.0, 10.0)])
def test_paper_resolution_rectangles_within_a_cell(deg, size):
    """At the paper's 10 ft cells, on a top-surface raster (a cell touched by the roof
    is roof), over placements across a cell: the paper's fit overshoots each side by about a
    cell (half a cell beyond each wall); wall_offset_cells=0.5 takes that back."""
    g = GridSpec((0.0, 0.0), A, (24, 24))
    raw_err, fixed_err = [], []
    # Placements spread evenly over a cell (stratified): the averages are close to the
    # expectation over a uniformly random wall position.
    for i, j in np.ndindex(4, 4):
        centre = np.array([36.0, 35.0]) + (np.array([i, j]) + 0.5) / 4 * A
        h = np.where(_top_surface_rule(_corners(centre, size, math.radians(deg)), g), 6.0, 0.0)
        [raw] = detect_buildings(h, g, ground=0.0)
        [fixed] = detect_buildings(h, g, ground=0.0, wall_offset_cells=0.5)
        assert raw.cell_count == fixed.cell_count and raw.area_m2 == fixed.area_m2
        assert np.all(np.abs(raw.center_xy - centre) <= 0.5 * A + 1e-9)
        raw_err.append([raw.length_m - size[0], raw.width_m - size[1]])
        fixed_err.append([fixed.length_m - size[0], fixed.width_m - size[1]])
    raw_err, fixed_err = np.array(raw_err) / A, np.array(fixed_err) / A
    assert np.all((raw_err >= -0.2) & (raw_err <= 2.0))
    assert np.all(np.abs(fixed_err) <= 1.0)
    assert np.all((raw_err.mean(axis=0) > 0.7) & (raw_err.mean(axis=0) < 1.4))
    assert np.all(np.abs(fixed_err.mean(axis=0)) < 0.35)


# -- rotations, determinism ------------------------------------------------------------


def _village(rng, n, grid):
    h = np.zeros(grid.shape)
    for _ in range(n):
        size = rng.uniform([6, 4], [30, 14])
        ring = _corners(
            rng.uniform(20, grid.cols * grid.resolution - 20, 2), size, rng.uniform(0, 3)
        )
        h = np.maximum(h, np.where(_top_surface_rule(ring, grid, sub=4), rng.uniform(4, 12), 0.0))
    return h


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(1, 3), n=st.integers(0, 6))
def test_detection_is_invariant_to_quarter_turns(seed, k, n):
    rng = np.random.default_rng(seed)
    g = GridSpec((0.0, 0.0), A, (40, 40))
    h = _village(rng, n, g)
    h[rng.random(g.shape) < 0.05] = np.nan  # unknown cells turn with the map
    base = detect_buildings(h, g)
    turned = detect_buildings(np.rot90(h, k), g)
    assert len(base) == len(turned)
    # np.rot90 turns (x, y) about the grid centre by -90 degrees k times.
    c = np.array(g.xy_min + g.xy_max) / 2.0
    rot = np.linalg.matrix_power(np.array([[0.0, 1.0], [-1.0, 0.0]]), k)

    def key(b, centre):
        return tuple(np.round(centre, 6))

    expect = sorted(base, key=lambda b: key(b, (b.center_xy - c) @ rot.T + c))
    got = sorted(turned, key=lambda b: key(b, b.center_xy))
    for b, t in zip(expect, got, strict=True):
        np.testing.assert_allclose(t.center_xy, (b.center_xy - c) @ rot.T + c, atol=1e-9)
        assert t.length_m == pytest.approx(b.length_m)
        assert t.width_m == pytest.approx(b.width_m)
        assert t.cell_count == b.cell_count
        assert t.height_m == pytest.approx(b.height_m)
        if b.aspect_ratio > 1.01:
            assert _axis_error_deg(t.heading_rad, b.heading_rad + k * math.pi / 2) < 1e-6


def test_same_map_same_result_and_ids_in_label_order():
    rng = np.random.default_rng(7)
    g = GridSpec((0.0, 0.0), A, (40, 40))
    h = _village(rng, 6, g)
    a, b = detect_buildings(h, g), detect_buildings(h.copy(), g)
    assert a == b
    assert [d.id for d in a] == list(range(len(a)))
    # Label order: blobs numbered by their first cell in a row-major scan from the south.
    labels, n = ndimage.label(threshold_mask(h, 0.0), structure=np.ones((3, 3)))
    assert n == len(a) >= 2
    first = [np.flatnonzero(labels.ravel() == i + 1)[0] for i in range(n)]
    assert first == sorted(first)
    for i, d in enumerate(a):
        rows, cols = np.nonzero(labels == i + 1)
        np.testing.assert_allclose(d.center_xy, g.cell_to_world(rows, cols).mean(axis=0))


def test_an_outline_memo_changes_nothing_and_draws_each_blob_once():
    rng = np.random.default_rng(7)
    g = GridSpec((0.0, 0.0), A, (40, 40))
    h = _village(rng, 6, g)
    plain = {
        m: detect_buildings(h, g, method=m, wall_offset_cells=0.5) for m in ("rectangle", "split")
    }
    memo: dict = {}
    shared = {
        m: detect_buildings(h, g, method=m, wall_offset_cells=0.5, outline_memo=memo)
        for m in ("rectangle", "split")
    }
    for m in plain:
        assert len(plain[m]) == len(shared[m]) >= 2
        for a, b in zip(plain[m], shared[m], strict=True):
            np.testing.assert_array_equal(a.outline, b.outline)
            assert len(a.holes) == len(b.holes)
    # Blobs the two methods share were drawn once; another wall offset is another outline.
    assert len(plain["rectangle"]) <= len(memo) < len(plain["rectangle"]) + len(plain["split"])
    n = len(memo)
    detect_buildings(h, g, method="rectangle", wall_offset_cells=0.0, outline_memo=memo)
    assert len(memo) == n + len(plain["rectangle"])


# -- blobs, thresholds, unknown cells ----------------------------------------------


def test_single_pixel_blobs_are_dropped_and_min_cells_is_honoured():
    g = GridSpec((0.0, 0.0), A, (10, 10))
    h = np.zeros(g.shape)
    h[1, 1] = 8.0  # one pixel
    h[5, 5:7] = 8.0  # two pixels
    h[8, 2:5] = 8.0  # three pixels
    assert [b.cell_count for b in detect_buildings(h, g, ground=0.0)] == [2, 3]
    assert [b.cell_count for b in detect_buildings(h, g, ground=0.0, min_cells=1)] == [1, 2, 3]
    assert [b.cell_count for b in detect_buildings(h, g, ground=0.0, min_cells=3)] == [3]


@pytest.mark.parametrize(
    "height",
    [np.zeros((8, 8)), np.full((8, 8), np.nan), np.full((8, 8), 2.9)],
    ids=["flat", "unknown", "under-threshold"],
)
def test_nothing_to_find(height):
    g = GridSpec((0.0, 0.0), A, (8, 8))
    assert detect_buildings(height, g) == []
    assert detect_buildings(height, g, ground=0.0) == []


def test_threshold_is_strict_and_relative_to_the_ground():
    g = GridSpec((0.0, 0.0), A, (6, 6))
    h = np.zeros(g.shape)
    h[1:3, 1:3] = paper.THRESHOLD_HEIGHT_M  # exactly at the threshold: not higher
    h[4:6, 3:6] = paper.THRESHOLD_HEIGHT_M + 0.01
    [b] = detect_buildings(h, g, ground=0.0)
    assert b.cell_count == 6
    assert len(detect_buildings(h, g, ground=0.0, threshold_m=2.0)) == 2
    assert len(detect_buildings(h + 50.0, g, ground=50.0, threshold_m=2.0)) == 2
    [whole] = detect_buildings(h + 50.0, g, ground=0.0)  # ground too low: all one blob
    assert whole.cell_count == 36


def test_nan_cells_are_never_part_of_a_blob_and_ground_comes_from_the_rest():
    g = GridSpec((0.0, 0.0), A, (20, 20))
    h = np.full(g.shape, 3.0)
    h[5:10, 5:12] = 10.0
    h[7, 8] = np.nan  # a hole in the roof
    h[:, 15:] = np.nan  # an unmapped strip
    [b] = detect_buildings(h, g)
    assert b.cell_count == 5 * 7 - 1
    assert b.height_m == pytest.approx(7.0)
    ground = estimate_ground(h, np.isfinite(h), g)
    np.testing.assert_allclose(ground, 3.0)


def test_observed_mask_excludes_cells():
    g = GridSpec((0.0, 0.0), A, (10, 10))
    h = np.zeros(g.shape)
    h[2:4, 2:6] = 9.0
    observed = np.ones(g.shape, bool)
    observed[2:4, 2:4] = False
    [b] = detect_buildings(h, g, observed=observed)
    assert b.cell_count == 4
    assert detect_buildings(h, g, observed=np.zeros(g.shape, bool)) == []


def test_threshold_mask():
    h = np.array([[0.0, 4.0, np.nan], [4.0, 4.0, 4.0]])
    g = np.array([[0.0, 0.0, 0.0], [np.nan, 0.0, 2.0]])
    np.testing.assert_array_equal(
        threshold_mask(h, g), [[False, True, False], [False, True, False]]
    )
    obs = np.array([[True, False, True], [True, True, True]])
    assert threshold_mask(h, 0.0, observed=obs).tolist() == [
        [False, False, False],
        [True, True, True],
    ]


@pytest.mark.parametrize(("connectivity", "blobs"), [(1, 2), (2, 1)])
def test_connectivity_decides_corner_contacts(connectivity, blobs):
    g = GridSpec((0.0, 0.0), A, (8, 8))
    h = np.zeros(g.shape)
    h[1:3, 1:3] = 6.0
    h[3:5, 3:5] = 6.0  # meets the first only at a cell corner
    got = detect_buildings(h, g, ground=0.0, connectivity=connectivity)
    assert len(got) == blobs


def test_a_staircase_wall_stays_one_blob_with_8_connectivity():
    g = GridSpec((0.0, 0.0), 1.0, (20, 20))
    h = np.zeros(g.shape)
    for i in range(2, 16):
        h[i, i] = 5.0  # a one-cell-wide wall at 45 degrees
    assert len(detect_buildings(h, g, ground=0.0)) == 1
    assert len(detect_buildings(h, g, ground=0.0, connectivity=1)) == 0  # all single pixels
    [wall] = detect_buildings(h, g, ground=0.0)
    assert _axis_error_deg(wall.heading_rad, math.pi / 4) < 1e-9


# -- ground: raised, sloped ------------------------------------------------------------


@pytest.mark.parametrize(
    ("slope", "raise_m"), [((0.0, 0.0), 120.0), ((0.1, 0.0), 0.0), ((0.06, -0.08), 35.0)]
)
def test_a_building_on_raised_or_sloped_ground_is_found_and_the_slope_is_not(slope, raise_m):
    g = GridSpec((-30.0, -30.0), A, (50, 50))
    x, y = g.cell_centers()
    plane = raise_m + slope[0] * (x - x.min()) + slope[1] * (y - y.min())
    ring = _corners([40.0, 45.0], [18.0, 10.0], math.radians(25.0))
    hut = _corners([90.0, 20.0], [8.0, 6.0], 0.0)
    h = plane + np.where(_top_surface_rule(ring, g), 4.0, 0.0)
    h += np.where(_top_surface_rule(hut, g), 3.5, 0.0)  # only 0.45 m over the threshold
    ground = estimate_ground(h, np.ones(g.shape, bool), g)
    np.testing.assert_allclose(ground, plane, atol=1e-9)
    found = detect_buildings(h, g)
    assert len(found) == 2
    big = max(found, key=lambda b: b.cell_count)
    assert big.height_m == pytest.approx(4.0)
    assert np.hypot(*(big.center_xy - [40.0, 45.0])) < 0.5 * A
    # A flat threshold at the lowest ground would take the slope's high side instead.
    if slope != (0.0, 0.0):
        flat = detect_buildings(h, g, ground=float(plane.min()))
        assert sum(b.cell_count for b in flat) > 3 * sum(b.cell_count for b in found)


def test_a_building_wider_than_the_window_is_ground_unless_the_window_grows():
    g = GridSpec((0.0, 0.0), A, (50, 50))
    h = np.zeros(g.shape)
    h[10:30, 10:30] = 8.0  # 61 m square
    assert detect_buildings(h, g) == []
    [b] = detect_buildings(h, g, ground_window_m=90.0)
    assert b.cell_count == 400


# -- trees, L-shapes, touching buildings -----------------------------------------------


def _dome(grid, center, radius, top, sub=8):
    fine = GridSpec(grid.origin, grid.resolution / sub, (grid.rows * sub, grid.cols * sub))
    x, y = fine.cell_centers()
    d2 = ((x - center[0]) ** 2 + (y - center[1]) ** 2) / radius**2
    z = np.where(d2 < 1, top * np.sqrt(np.clip(1 - d2, 0, None)), 0.0)
    return z.reshape(grid.rows, sub, grid.cols, sub).max(axis=(1, 3))


def test_trees_above_the_threshold_are_buildings_unless_filtered():
    g = GridSpec((0.0, 0.0), A, (30, 30))
    h = np.zeros(g.shape)
    h = np.maximum(h, np.where(_top_surface_rule(_corners([20, 20], [5, 4], 0), g), 4.0, 0))
    h = np.maximum(h, np.where(_top_surface_rule(_corners([60, 25], [16, 9], 0.3), g), 7, 0))
    h = np.maximum(h, _dome(g, [25.0, 65.0], 3.5, 9.0))  # tall tree
    h = np.maximum(h, _dome(g, [70.0, 70.0], 2.0, 5.0))  # small tree
    paper_way = detect_buildings(h, g)
    assert len(paper_way) == 4  # the paper's method: trees over 10 ft are buildings
    trees = [b for b in paper_way if b.center_xy[1] > 50]
    assert all(b.flat_fraction < 0.5 or b.area_m2 < 40 for b in trees)
    kept = detect_buildings(h, g, min_area_m2=40.0, min_flat_fraction=0.5)
    assert sorted(b.cell_count for b in kept) == sorted(
        b.cell_count for b in paper_way if b.center_xy[1] < 50
    )


def test_an_l_shape_is_one_rectangle_of_equal_moments():
    g = GridSpec((0.0, 0.0), 1.0, (40, 40))
    lab = np.zeros(g.shape, int)
    lab[5:13, 5:30] = 1  # 25 x 8 arm along x
    lab[5:30, 5:13] = 1  # 8 x 25 arm along y
    h = np.where(lab > 0, 6.0, 0.0)
    [b] = detect_buildings(h, g, ground=0.0)
    assert b.cell_count == 25 * 8 * 2 - 64
    # Symmetric about the diagonal: the long axis is the 135-degree diagonal.
    assert _axis_error_deg(b.heading_rad, math.radians(135)) < 1e-6
    assert b.fill_ratio < 0.8  # far from a rectangle
    # The centre of mass of the L: outside the building, in the corner's crook.
    cx = (200 * 17.5 + 136 * 9.0) / 336
    np.testing.assert_allclose(b.center_xy, [cx, cx])
    assert lab[g.world_to_cell(b.center_xy)] == 1 or cx > 13


def test_touching_buildings_merge_into_one_blob():
    g = GridSpec((0.0, 0.0), A, (20, 20))
    h = np.zeros(g.shape)
    h[5:9, 3:8] = 5.0
    h[5:9, 8:12] = 8.0  # shares a wall with the first
    [b] = detect_buildings(h, g, ground=0.0)
    assert b.cell_count == 36
    assert b.length_m == pytest.approx(9 * A) and b.width_m == pytest.approx(4 * A)
    assert b.height_m == pytest.approx(5.0) and b.max_height_m == pytest.approx(8.0)
    assert b.flat_fraction == pytest.approx(20 / 36)


# -- the record ---------------------------------------------------------------------


def test_record_corners_and_flags():
    b = DetectedBuilding(
        id=3,
        center_xy=[10.0, 20.0],
        length_m=8.0,
        width_m=4.0,
        heading_rad=math.pi / 2,
        height_m=5.0,
        area_m2=32.0,
        cell_count=4,
        max_height_m=6.0,
    )
    np.testing.assert_allclose(b.corners(), [[12, 16], [12, 24], [8, 24], [8, 16]], atol=1e-12)
    ring = b.corners()
    x, y = ring[:, 0], ring[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) == pytest.approx(32.0)  # CCW
    d = b.to_dict()
    assert d == {
        "id": 3,
        "center_m": [10.0, 20.0],
        "length_m": 8.0,
        "width_m": 4.0,
        "heading_deg": 90.0,
        "height_m": 5.0,
        "area_m2": 32.0,
        "cells": 4,
        "outline": None,  # a record without an outline (as received over the radio)
        "holes": [],
    }
    json.dumps(d)
    assert b.heading_defined and b.aspect_ratio == 2.0
    square = DetectedBuilding(
        id=0,
        center_xy=[0, 0],
        length_m=4.1,
        width_m=4.0,
        heading_rad=0.0,
        height_m=5.0,
        area_m2=16.0,
        cell_count=4,
        max_height_m=5.0,
    )
    assert square.aspect_ratio < SQUARE_ASPECT and not square.heading_defined
    with pytest.raises(ValueError):
        b.center_xy[0] = 1.0
    with pytest.raises(ValueError, match="center_xy"):
        DetectedBuilding(0, [1.0], 1.0, 1.0, 0.0, 1.0, 1.0, 1, 1.0)
    assert b != square and b == DetectedBuilding(**{**b.__dict__})


def test_detected_records_are_json_ready():
    g = GridSpec((0.0, 0.0), A, (10, 10))
    h = np.zeros(g.shape)
    h[2:5, 2:8] = 7.0
    [b] = detect_buildings(h, g)
    d = json.loads(json.dumps(b.to_dict()))
    assert set(d) == {
        "id",
        "center_m",
        "length_m",
        "width_m",
        "heading_deg",
        "height_m",
        "area_m2",
        "cells",
        "outline",
        "holes",
    }
    assert d["holes"] == [] and len(d["outline"]) == 4  # the 6 x 3 cell block's outline
    assert 0.0 <= d["heading_deg"] < 180.0
    assert d["area_m2"] == pytest.approx(18 * A * A) and d["cells"] == 18


# -- bad input ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"threshold_m": 0.0}, "threshold_m: expected a positive"),
        ({"threshold_m": math.nan}, "threshold_m: expected a positive"),
        ({"min_cells": 0}, "min_cells: expected an integer >= 1"),
        ({"min_cells": True}, "min_cells: expected an integer >= 1"),
        ({"min_cells": 2.5}, "min_cells: expected an integer >= 1"),
        ({"connectivity": 3}, "connectivity: expected 1"),
        ({"min_area_m2": -1.0}, "min_area_m2: expected a non-negative"),
        ({"min_flat_fraction": 1.5}, "min_flat_fraction: expected a number in"),
        ({"wall_offset_cells": -0.5}, "wall_offset_cells: expected a non-negative"),
        ({"ground": np.zeros((3, 3))}, "ground: expected a number or an array of shape"),
        ({"observed": np.ones((3, 3), bool)}, "observed: expected shape"),
        ({"ground_window_m": 0.0}, "window_m: expected a positive"),
    ],
)
def test_bad_parameters_are_named(kwargs, message):
    g = GridSpec((0.0, 0.0), A, (6, 6))
    with pytest.raises(ValueError, match=message):
        detect_buildings(np.zeros(g.shape), g, **kwargs)


def test_bad_arrays_are_named():
    g = GridSpec((0.0, 0.0), A, (6, 6))
    with pytest.raises(ValueError, match=r"height: expected an array of the grid's shape \(6, 6\)"):
        detect_buildings(np.zeros((5, 6)), g)
    with pytest.raises(ValueError, match="height: expected a 2D array"):
        threshold_mask(np.zeros(4), 0.0)
