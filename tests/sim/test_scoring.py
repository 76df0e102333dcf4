"""Scoring building detection against the truth: clipping, moments, matching, numbers."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch import paper
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning.buildings import detect_buildings
from swarmsearch.planning.detected_building import DetectedBuilding
from swarmsearch.sim.footprints import (
    clip_to_convex,
    intersection_area,
    polygon_rectangle,
    truth_building_dicts,
)
from swarmsearch.sim.scoring import HEADING_ASPECT, score_detections
from swarmsearch.world import Building, build_world, load_scenario
from swarmsearch.world.polygons import as_polygon, rectangle_corners, signed_area

DATA = Path(__file__).resolve().parents[1] / "data"
A = paper.MAP_RESOLUTION_M
L_RING = [[60.0, 10.0], [85.0, 10.0], [85.0, 18.0], [68.0, 18.0], [68.0, 35.0], [60.0, 35.0]]


def _detected(center, length, width, heading_rad, *, id=0, height=5.0):
    return DetectedBuilding(
        id=id,
        center_xy=center,
        length_m=length,
        width_m=width,
        heading_rad=heading_rad % math.pi,
        height_m=height,
        area_m2=length * width,
        cell_count=max(1, round(length * width / A**2)),
        max_height_m=height,
    )


def _raster_area(ring, holes, convex, step=0.05):
    """Intersection area by counting fine cells (slow, independent reference)."""
    pts = np.vstack([np.asarray(ring, float), np.asarray(convex, float)])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    xs = np.arange(lo[0] + step / 2, hi[0], step)
    ys = np.arange(lo[1] + step / 2, hi[1], step)
    xx, yy = np.meshgrid(xs, ys)
    p = np.stack([xx.ravel(), yy.ravel()], axis=-1)

    def inside(r):
        return shapely.contains_xy(shapely.Polygon(np.asarray(r, float)), p[:, 0], p[:, 1])

    m = inside(ring) & inside(convex)
    for h in holes:
        m &= ~inside(h)
    return m.sum() * step * step


# -- geometry ----------------------------------------------------------------------


def test_clipping_simple_cases():
    sq = [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]]
    assert intersection_area(sq, [], [[10, 10], [11, 10], [11, 11], [10, 11]]) == 0.0
    assert intersection_area(sq, [], [[1, 1], [2, 1], [2, 2], [1, 2]]) == pytest.approx(1.0)
    assert intersection_area(sq, [], [[-1, -1], [5, -1], [5, 5], [-1, 5]]) == pytest.approx(16.0)
    assert len(clip_to_convex(sq, [[10, 10], [11, 10], [11, 11], [10, 11]])) == 0
    # Either orientation of the subject gives the same area.
    assert abs(signed_area(clip_to_convex(sq[::-1], [[1, 1], [3, 1], [3, 3], [1, 3]]))) == 4.0


def test_clipping_a_concave_footprint_that_splits_in_two():
    # A U-shape clipped by a band across both prongs: two pieces, 2 x 2 m each.
    u = [[0, 0], [6, 0], [6, 6], [4, 6], [4, 2], [2, 2], [2, 6], [0, 6]]
    band = [[-1, 4], [7, 4], [7, 6], [-1, 6]]
    assert intersection_area(u, [], band) == pytest.approx(8.0)


@settings(max_examples=40, deadline=None)
@given(
    cx=st.floats(60.0, 85.0),
    cy=st.floats(10.0, 35.0),
    length=st.floats(2.0, 30.0),
    width=st.floats(2.0, 20.0),
    heading=st.floats(0.0, math.pi),
    with_hole=st.booleans(),
)
def test_intersection_area_matches_a_fine_raster(cx, cy, length, width, heading, with_hole):
    holes = [[[62.0, 12.0], [62.0, 15.0], [66.0, 15.0], [66.0, 12.0]]] if with_hole else []
    rect = rectangle_corners([cx, cy], [length, width], heading)
    exact = intersection_area(L_RING, holes, rect)
    # The raster's error is about its step times the perimeters.
    assert exact == pytest.approx(_raster_area(L_RING, holes, rect), abs=0.05 * 2 * (90 + length))


@settings(max_examples=200, deadline=None)
@given(
    cx=st.floats(55.0, 90.0),
    cy=st.floats(5.0, 40.0),
    length=st.floats(0.5, 40.0),
    width=st.floats(0.5, 20.0),
    heading=st.floats(0.0, math.pi),
    with_hole=st.booleans(),
)
def test_intersection_area_agrees_with_shapely(cx, cy, length, width, heading, with_hole):
    # Our clipper is kept for bit-for-bit results (module docstring); GEOS is the oracle.
    holes = [[[62.0, 12.0], [62.0, 15.0], [66.0, 15.0], [66.0, 12.0]]] if with_hole else []
    rect = rectangle_corners([cx, cy], [length, width], heading)
    geos = shapely.intersection(as_polygon(L_RING, holes), shapely.Polygon(rect)).area
    assert intersection_area(L_RING, holes, rect) == pytest.approx(geos, rel=1e-12, abs=1e-9)


@pytest.mark.parametrize("heading_deg", [0.0, 30.0, 90.0, 135.0, 179.0])
def test_moment_rectangle_of_a_rectangle_is_itself(heading_deg):
    h = math.radians(heading_deg)
    ring = rectangle_corners([1000.0, -2000.0], [20.0, 8.0], h)
    for r in (ring, ring[::-1], np.roll(ring, 2, axis=0)):
        c, length, width, heading = polygon_rectangle(r)
        np.testing.assert_allclose(c, [1000.0, -2000.0], atol=1e-9)
        assert (length, width) == (pytest.approx(20.0), pytest.approx(8.0))
        assert heading == pytest.approx(h % math.pi, abs=1e-9)


def test_moment_rectangle_of_an_l_and_of_a_courtyard():
    c, length, width, heading = polygon_rectangle(L_RING)
    np.testing.assert_allclose(c, [69.0595238, 19.0595238], atol=1e-6)
    assert heading == pytest.approx(math.radians(135.0))
    # Equal second moments, not equal area: an L's rectangle is bigger than the L.
    assert length * width > 336.0
    assert (round(length, 2), round(width, 2)) == (30.23, 17.31)
    # A 10 m square with a 4 m square courtyard: J = (10^4 - 4^4) / 12 / 84 per axis.
    outer = rectangle_corners([0, 0], [10, 10], 0.0)
    hole = rectangle_corners([0, 0], [4, 4], 0.0)[::-1]
    c, length, width, heading = polygon_rectangle(outer, [hole])
    side = math.sqrt((10**4 - 4**4) / 84)
    assert (length, width) == (pytest.approx(side), pytest.approx(side))
    np.testing.assert_allclose(c, 0.0, atol=1e-12)
    with pytest.raises(ValueError, match="positive area"):
        polygon_rectangle([[0, 0], [1, 0], [2, 0]])


def test_truth_dicts():
    b = [
        Building.rectangle([5, 5], [4, 8], math.radians(30), height_m=3.0, name="tall way"),
        Building(footprint=np.array(L_RING), height_m=7.0, name="L"),
        Building.rectangle([50, 5], [6, 6], math.radians(-10), height_m=4.0),
    ]
    d = truth_building_dicts(b)
    json.dumps(d, allow_nan=False)
    assert [x["id"] for x in d] == [0, 1, 2]
    assert d[0]["length_m"] == 8.0 and d[0]["width_m"] == 4.0  # the longer side is the length
    assert d[0]["heading_deg"] == pytest.approx(120.0)
    assert d[1]["source"] == "polygon" and d[1]["area_m2"] == pytest.approx(336.0)
    assert d[1]["heading_deg"] == pytest.approx(135.0)
    assert d[2]["heading_deg"] == pytest.approx(170.0)
    for x in d:
        assert 0.0 <= x["heading_deg"] < 180.0
        assert {"center_m", "length_m", "width_m", "heading_deg", "height_m"} <= set(x)


# -- matching and the numbers ------------------------------------------------------------


def _truth():
    return [
        Building.rectangle([20.0, 20.0], [20.0, 10.0], math.radians(30), height_m=6.0),
        Building.rectangle([60.0, 20.0], [12.0, 12.0], 0.0, height_m=5.0),  # square
        Building(footprint=np.add(L_RING, [0.0, 40.0]), height_m=7.0),  # L polygon
        Building.rectangle([20.0, 60.0], [14.0, 8.0], math.radians(-20), height_m=4.0),
    ]


def _perfect(truth):
    out = []
    for i, t in enumerate(truth_building_dicts(truth)):
        out.append(
            _detected(
                t["center_m"], t["length_m"], t["width_m"], math.radians(t["heading_deg"]), id=i
            )
        )
    return out


def test_perfect_detection():
    truth = _truth()
    det = _perfect(truth)
    s = score_detections(det, truth, map_resolution_m=A)
    assert (s.recall, s.precision) == (1.0, 1.0)
    ious = [m.iou for m in s.matches]
    # Rectangles overlap themselves exactly; the L's moment rectangle only partly.
    assert [ious[0], ious[1], ious[3]] == pytest.approx([1.0, 1.0, 1.0])
    assert 0.4 < ious[2] < 0.9
    assert s.center_error_m_mean == pytest.approx(0.0, abs=1e-9)
    assert s.heading_error_deg_mean == pytest.approx(0.0, abs=1e-6)
    # Heading errors: only for non-square rectangles.
    assert [m.heading_error_deg is not None for m in s.matches] == [True, False, False, True]
    assert s.unresolvable == 0 and s.false_positives == ()
    assert [m.detected for m in s.matches] == [0, 1, 2, 3]


def test_a_missing_building_lowers_recall_and_a_false_one_precision():
    truth = _truth()
    det = _perfect(truth)
    s = score_detections(det[:3], truth, map_resolution_m=A)
    assert s.recall == 0.75 and s.precision == 1.0
    assert s.matches[3].detected is None and s.matches[3].iou is None
    extra = _detected([120.0, 120.0], 10.0, 8.0, 0.0, id=9)
    s = score_detections([*det, extra], truth, map_resolution_m=A)
    assert s.recall == 1.0 and s.precision == 0.8 and s.false_positives == (9,)


def test_matching_is_one_to_one_and_maximises_total_overlap():
    truth = [
        Building.rectangle([0.0, 0.0], [10.0, 10.0], 0.0, height_m=5.0),
        Building.rectangle([11.0, 0.0], [10.0, 10.0], 0.0, height_m=5.0),
    ]
    # Detection 0 overlaps truth 0 a little more than truth 1; detection 1 overlaps only
    # truth 0. Greedy by best IoU would give truth 0 to detection 0 and leave detection 1
    # unmatched; the optimum pairs 1 -> truth 0 and 0 -> truth 1.
    d0 = _detected([5.4, 0.0], 10.0, 10.0, 0.0, id=0)
    d1 = _detected([-1.0, 0.0], 10.0, 10.0, 0.0, id=1)
    s = score_detections([d0, d1], truth, map_resolution_m=A)
    assert [m.detected for m in s.matches] == [1, 0]
    assert s.precision == 1.0 and s.recall == 1.0
    # Two detections on one building: one matches, the other is a false positive.
    s = score_detections(
        [d1, _detected([0.5, 0.0], 10, 10, 0.0, id=5)], truth[:1], map_resolution_m=A
    )
    assert s.precision == 0.5 and s.matches[0].detected == 5 and s.false_positives == (1,)


def test_minimum_iou_for_a_match():
    truth = [Building.rectangle([0.0, 0.0], [10.0, 10.0], 0.0, height_m=5.0)]
    barely = _detected([9.0, 0.0], 10.0, 10.0, 0.0)  # IoU 10 / 190
    s = score_detections([barely], truth, map_resolution_m=A)
    assert s.recall == 0.0 and s.precision == 0.0 and s.mean_iou is None
    s = score_detections([barely], truth, map_resolution_m=A, min_iou=0.05)
    assert s.recall == 1.0 and s.mean_iou == pytest.approx(10 / 190)


def test_unresolvable_buildings_are_counted_apart():
    truth = [
        Building.rectangle([0.0, 0.0], [10.0, 10.0], 0.0, height_m=5.0),
        Building.rectangle([40.0, 0.0], [3.0, 3.0], 0.0, height_m=5.0),  # under 2 cells
    ]
    det = [_detected([0.0, 0.0], 10.0, 10.0, 0.0, id=0)]
    s = score_detections(det, truth, map_resolution_m=A)
    assert s.unresolvable == 1 and s.recall == 1.0 and s.precision == 1.0
    assert s.matches[1].resolvable is False and s.matches[1].detected is None
    # Found anyway: not a false positive, and not in the means.
    det.append(_detected([40.5, 0.0], 6.1, 6.1, 0.0, id=1))
    s = score_detections(det, truth, map_resolution_m=A)
    assert s.precision == 1.0 and s.matches[1].detected == 1
    assert s.mean_iou == pytest.approx(1.0)
    # At a finer map the shed is resolvable, and missing it is a miss.
    s = score_detections(det[:1], truth, map_resolution_m=1.0)
    assert s.unresolvable == 0 and s.recall == 0.5


@pytest.mark.parametrize(
    ("truth_deg", "det_deg", "error"),
    [(1.0, 179.0, 2.0), (0.0, 90.0, 90.0), (170.0, 10.0, 20.0), (-30.0, 150.0, 0.0)],
)
def test_heading_error_is_modulo_180(truth_deg, det_deg, error):
    truth = [Building.rectangle([0.0, 0.0], [30.0, 10.0], math.radians(truth_deg), height_m=5.0)]
    det = [_detected([0.0, 0.0], 30.0, 10.0, math.radians(det_deg))]
    s = score_detections(det, truth, map_resolution_m=A, min_iou=0.01)
    assert s.heading_error_deg_mean == pytest.approx(error, abs=1e-9)


def test_heading_error_needs_an_elongated_rectangle():
    just_square = [Building.rectangle([0.0, 0.0], [12.0, 12.0 / HEADING_ASPECT], 0.3, height_m=5.0)]
    s = score_detections(_perfect(just_square), just_square, map_resolution_m=A)
    assert s.heading_error_deg_mean is None and s.matches[0].heading_error_deg is None


def test_empty_inputs_and_json_safety():
    s = score_detections([], [], map_resolution_m=A)
    d = s.to_dict()
    assert d["recall"] is None and d["precision"] is None and d["mean_iou"] is None
    json.dumps(d, allow_nan=False)
    truth = _truth()
    d = score_detections([], truth, map_resolution_m=A).to_dict()
    assert d["recall"] == 0.0 and d["precision"] is None and len(d["matches"]) == 4
    # No truth (a raster scenario without footprints) scores nothing, and still lists
    # what was detected.
    d = score_detections(_perfect(truth), [], map_resolution_m=A).to_dict()
    assert d["recall"] is None and d["precision"] is None
    assert d["n_detected"] == 4 and len(d["false_positives"]) == 4
    for key in (
        "recall",
        "precision",
        "mean_iou",
        "center_error_m_mean",
        "heading_error_deg_mean",
        "unresolvable",
        "matches",
    ):
        assert key in d
    json.dumps(d, allow_nan=False)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"map_resolution_m": 0.0}, "map_resolution_m"),
        ({"map_resolution_m": A, "min_resolvable_cells": -1}, "min_resolvable_cells"),
        ({"map_resolution_m": A, "min_iou": 0.0}, "min_iou"),
        ({"map_resolution_m": A, "min_iou": 1.5}, "min_iou"),
    ],
)
def test_bad_parameters(kwargs, message):
    with pytest.raises(ValueError, match=message):
        score_detections([], [], **kwargs)


# -- whole scenarios, on a perfect map ----------------------------------------------------


def standin_map(world, margin_m=15.0):
    """A perfect 10 ft map from the truth: the highest 0.5 m truth cell in each map cell
    (the top-surface rule of the aircraft's height map, without noise or gaps)."""
    s = world.scenario
    g = GridSpec.covering(s.area_min - margin_m, s.area_max + margin_m, A)
    x, y = world.grid.cell_centers()
    r, c = g.world_to_cell(np.stack([x, y], axis=-1))
    ok = g.contains_cell(r, c)
    out = np.full(g.shape, -np.inf)
    np.maximum.at(out, (r[ok], c[ok]), world.dsm[ok])
    out[np.isinf(out)] = np.nan
    return out, g


@pytest.fixture(scope="module")
def mckenna():
    world = build_world(load_scenario("mckenna"))
    return world, *standin_map(world)


def test_mckenna_on_a_perfect_map(mckenna):
    """All 15 buildings found, nothing else. The paper's fit on a top-surface map gives
    a mean IoU of 0.66: each blob reaches half a cell beyond each wall on average."""
    world, h, g = mckenna
    truth = world.scenario.buildings
    det = detect_buildings(h, g)
    s = score_detections(det, truth, map_resolution_m=A)
    assert len(det) == 15
    assert (s.recall, s.precision, s.unresolvable) == (1.0, 1.0, 0)
    assert 0.62 < s.mean_iou < 0.70
    assert s.center_error_m_mean < 1.0
    assert s.heading_error_deg_mean < 10.0
    for m, b in zip(s.matches, truth, strict=True):
        d = det[m.detected]
        assert d.height_m == pytest.approx(b.height_m)
        assert m.iou > 0.5


def test_mckenna_with_the_wall_offset_correction(mckenna):
    world, h, g = mckenna
    s = score_detections(
        detect_buildings(h, g, wall_offset_cells=0.5), world.scenario.buildings, map_resolution_m=A
    )
    assert (s.recall, s.precision) == (1.0, 1.0)
    assert s.mean_iou >= 0.7
    assert min(m.iou for m in s.matches) > 0.55
    json.dumps(s.to_dict(), allow_nan=False)


@pytest.mark.parametrize("name", ["buildings-hard.toml", "buildings-hard-slope.toml"])
def test_hard_cases_flat_and_sloped(name):
    """Rotated, L-shaped, touching, tiny and square buildings, trees above the
    threshold; on flat ground and on ground raised 50 m sloping 9.4%: the same blobs."""
    world = build_world(load_scenario(DATA / name))
    h, g = standin_map(world)
    truth = world.scenario.buildings
    det = detect_buildings(h, g)
    s = score_detections(det, truth, map_resolution_m=A)
    by_truth = {m.truth: m for m in s.matches}
    # The touching pair (2, 3) is one blob, matched to one of them: one miss.
    assert s.recall == pytest.approx(5 / 6)
    assert (by_truth[2].detected is None) != (by_truth[3].detected is None)
    merged = det[by_truth[2].detected if by_truth[2].detected is not None else by_truth[3].detected]
    assert merged.length_m == pytest.approx(9 * A)  # both buildings, 26 m, in one blob
    # The shed is unresolvable; the L is one rectangle of equal moments.
    assert s.unresolvable == 1 and not by_truth[4].resolvable
    assert by_truth[1].iou > 0.4 and det[by_truth[1].detected].fill_ratio < 0.8
    # The two trees over the threshold are buildings to the paper's method ...
    assert s.precision == pytest.approx(6 / 8) and len(s.false_positives) == 2
    # ... and the documented filters drop them, and nothing else that counts.
    kept = detect_buildings(h, g, min_area_m2=40.0, min_flat_fraction=0.5)
    f = score_detections(kept, truth, map_resolution_m=A)
    assert f.precision == 1.0 and f.recall == s.recall
    assert all(d.height_m == pytest.approx(t.height_m, abs=0.25) for d, t in _pairs(f, kept, truth))


def _pairs(score, det, truth):
    return [
        (det[m.detected], truth[m.truth])
        for m in score.matches
        if m.detected is not None and m.truth not in (2, 3)
    ]


def test_hard_cases_sloped_ground_changes_nothing():
    flat, sloped = (
        detect_buildings(*standin_map(build_world(load_scenario(DATA / n))))
        for n in ("buildings-hard.toml", "buildings-hard-slope.toml")
    )
    trees = ([99.3, 39.9],)  # the tall tree's top-surface blob depends on the slope
    assert len(flat) == len(sloped)
    for a, b in zip(flat, sloped, strict=True):
        if any(np.hypot(*(a.center_xy - t)) < 3 for t in trees):
            continue
        assert a.cell_count == b.cell_count
        np.testing.assert_allclose(a.center_xy, b.center_xy)
        assert a.height_m == pytest.approx(b.height_m, abs=0.25)
