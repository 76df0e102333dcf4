"""Outline IoU, split and merge errors (issue 14), and both methods on stand-in maps."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from swarmsearch.planning.buildings import detect_buildings
from swarmsearch.planning.detected_building import DetectedBuilding
from swarmsearch.sim.scoring import score_detections
from swarmsearch.sim.shape_overlaps import split_merge_errors
from swarmsearch.world import Building, build_world, load_scenario

from .test_scoring import standin_map  # a perfect 10 ft map from the truth

DATA = Path(__file__).parents[1] / "data"
A = 3.048


def _box(id_, x0, y0, x1, y1, *, outline=True):
    c = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
    ring = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
    return DetectedBuilding(
        id=id_,
        center_xy=c,
        length_m=max(x1 - x0, y1 - y0),
        width_m=min(x1 - x0, y1 - y0),
        heading_rad=0.0 if x1 - x0 >= y1 - y0 else np.pi / 2,
        height_m=5.0,
        area_m2=(x1 - x0) * (y1 - y0),
        cell_count=10,
        max_height_m=5.0,
        outline=ring if outline else None,
    )


TRUTH = [
    Building.rectangle([5.0, 5.0], [10.0, 10.0], 0.0, height_m=5.0),  # 0..10
    Building.rectangle([18.0, 5.0], [10.0, 10.0], 0.0, height_m=5.0),  # 13..23
    Building.rectangle([50.0, 5.0], [20.0, 10.0], 0.0, height_m=5.0),  # 40..60
]


def test_split_and_merge_errors_are_counted():
    # One detection over buildings 0 and 1 (a merge), two halves of building 2 (a split).
    det = [_box(0, 0, 0, 23, 10), _box(1, 40, 0, 50, 10), _box(2, 50, 0, 60, 10)]
    sm = split_merge_errors(det, TRUTH)
    assert (sm.merge_errors, sm.split_errors) == (1, 1)
    assert sm.merged == (0,) and sm.split == (2,)
    # Perfect detections: none.
    perfect = [_box(0, 0, 0, 10, 10), _box(1, 13, 0, 23, 10), _box(2, 40, 0, 60, 10)]
    sm = split_merge_errors(perfect, TRUTH)
    assert (sm.merge_errors, sm.split_errors, sm.merged, sm.split) == (0, 0, (), ())
    # A sliver under the share floor is neither.
    sliver = [*perfect, _box(3, 59, 0, 61, 10)]
    assert split_merge_errors(sliver, TRUTH).split_errors == 1  # half of it is on 2
    tiny = [*perfect, _box(3, 22.5, 0, 26, 10)]  # 14 % of it on building 1
    assert split_merge_errors(tiny, TRUTH).split_errors == 0
    # Without outlines the rectangles count.
    assert split_merge_errors([_box(0, 0, 0, 23, 10, outline=False)], TRUTH).merge_errors == 1
    assert split_merge_errors([], TRUTH).merge_errors == 0
    with pytest.raises(ValueError, match="min_share"):
        split_merge_errors(det, TRUTH, min_share=0.0)


def test_the_score_carries_outline_iou_and_the_errors():
    ell = Building(
        footprint=np.array([[0, 0], [25, 0], [25, 8], [8, 8], [8, 25], [0, 25]], float),
        height_m=6.0,
    )
    # The exact outline, with its moment rectangle as the rectangle fields.
    from swarmsearch.sim.footprints import polygon_rectangle

    c, length, width, heading = polygon_rectangle(ell.footprint)
    d = DetectedBuilding(0, c, length, width, heading, 6.0, ell.area_m2, 36, 6.0,
                         outline=ell.footprint)  # fmt: skip
    s = score_detections([d], [ell], map_resolution_m=A)
    assert s.matches[0].outline_iou == pytest.approx(1.0)
    assert s.outline_mean_iou == pytest.approx(1.0)
    assert s.mean_iou < 0.6  # the L's own moment rectangle
    doc = s.to_dict()
    for key in ("outline_mean_iou", "split_errors", "merge_errors", "split", "merged"):
        assert key in doc
    assert doc["matches"][0]["outline_iou"] == pytest.approx(1.0)
    json.dumps(doc, allow_nan=False)
    assert set(s.summary()) == {"recall", "precision", "mean_iou", "outline_mean_iou",
                                "split_errors", "merge_errors", "n_detected"}  # fmt: skip
    # No outline: None, not 0.
    bare = DetectedBuilding(0, c, length, width, heading, 6.0, ell.area_m2, 36, 6.0)
    s = score_detections([bare], [ell], map_resolution_m=A)
    assert s.matches[0].outline_iou is None and s.outline_mean_iou is None


@pytest.fixture(scope="module")
def hard():
    world = build_world(load_scenario(DATA / "buildings-hard.toml"))
    return world, *standin_map(world)


def test_hard_cases_both_methods(hard):
    """The touching pair of different heights: one blob and a merge error for the
    paper's method, two buildings for the split one; the L stays one either way."""
    world, h, g = hard
    truth = world.scenario.buildings
    rect = score_detections(detect_buildings(h, g, wall_offset_cells=0.5), truth,
                            map_resolution_m=A)  # fmt: skip
    split = score_detections(
        detect_buildings(h, g, wall_offset_cells=0.5, method="split"), truth, map_resolution_m=A
    )
    assert rect.recall == pytest.approx(5 / 6) and split.recall == 1.0
    assert rect.split_merge.merge_errors == 1 and split.split_merge.merge_errors == 0
    assert split.split_merge.split_errors == 0
    by = {m.truth: m for m in split.matches}
    assert by[1].outline_iou > 0.75 > by[1].iou  # the L: outline beats rectangle
    assert by[2].outline_iou > 0.7 and by[3].outline_iou > 0.6
