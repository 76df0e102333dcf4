"""Scores from the overlaps of detected shapes with the truth (shapely).

A detection's shape is its outline (a polygon with holes,
:attr:`~swarmsearch.planning.detected_building.DetectedBuilding.outline`), or its rectangle
when it has none. From their overlaps with the true footprints (and the crowns):
split and merge errors (:func:`split_merge_errors`), the outline IoU of a match
(:func:`outline_iou`) and the detections that are trees
(:func:`vegetation_detections`). These areas come from shapely: they are keys of
``result.json`` the golden missions do not pin (the pinned rectangle IoUs use the exact
clipping of :mod:`swarmsearch.sim.footprints`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely

from swarmsearch.planning.detected_building import DetectedBuilding
from swarmsearch.world.scenario import Building, Vegetation

__all__ = [
    "DEFAULT_MIN_SHARE",
    "SplitMerge",
    "on_vegetation",
    "outline_iou",
    "split_merge_errors",
    "vegetation_detections",
]


DEFAULT_MIN_SHARE = 0.25
"""Share of a footprint (of a detection) that a detection (a footprint) must cover to
count in the split and merge errors (:func:`split_merge_errors`)."""


@dataclass(frozen=True)
class SplitMerge:
    """Split and merge errors of a detection against the truth.

    Attributes
    ----------
    split_errors : int
        Detections sharing a true building: for each building, the detections whose
        main building it is, less one, summed.
    merge_errors : int
        True buildings sharing a detection: for each detection, the buildings whose
        main detection it is, less one, summed.
    split : tuple of int
        True buildings split among several detections.
    merged : tuple of int
        Detections that hold several true buildings.
    """

    split_errors: int
    merge_errors: int
    split: tuple[int, ...]
    merged: tuple[int, ...]

    def to_dict(self) -> dict[str, Any]:
        return {
            "split_errors": self.split_errors,
            "merge_errors": self.merge_errors,
            "split": list(self.split),
            "merged": list(self.merged),
        }


def _shape(d: DetectedBuilding) -> shapely.Polygon:
    """A detection's outline as a polygon, or its rectangle when it has none."""
    if d.outline is not None:
        return shapely.Polygon(d.outline, d.holes)
    return shapely.Polygon(d.corners())


def _overlaps(det: Sequence[DetectedBuilding], truth: Sequence[Building]):
    """(intersection areas (T, D), detection areas (D,), footprint areas (T,)), m^2."""
    shapes = [_shape(d) for d in det]
    feet = [shapely.Polygon(b.footprint, b.holes) for b in truth]
    inter = np.zeros((len(truth), len(det)))
    for i, f in enumerate(feet):
        for j, p in enumerate(shapes):
            if f.intersects(p):
                inter[i, j] = f.intersection(p).area
    return inter, np.array([p.area for p in shapes]), np.array([f.area for f in feet])


def vegetation_detections(
    detected: Sequence[DetectedBuilding],
    truth_buildings: Sequence[Building],
    vegetation: Sequence[Vegetation],
    *,
    margin_m: float = 0.0,
) -> int:
    """How many detections are trees: over a crown and clear of every building.

    A detection counts when its shape (outline, else rectangle) meets a crown's disc
    (its radius grown by ``margin_m``) and no true footprint. Issue 14's done-when for
    vegetation asks this to be 0 with trees above the threshold (docs/vegetation.md).

    >>> from swarmsearch.planning.detected_building import DetectedBuilding
    >>> d = DetectedBuilding(0, (50.0, 50.0), 6.0, 6.0, 0.0, 7.0, 36.0, 4, 7.0)
    >>> vegetation_detections([d], [], [Vegetation(np.array([51.0, 50.0]), 3.0, 7.0)])
    1
    """
    return sum(on_vegetation(detected, truth_buildings, vegetation, margin_m=margin_m))


def on_vegetation(
    detected: Sequence[DetectedBuilding],
    truth_buildings: Sequence[Building],
    vegetation: Sequence[Vegetation],
    *,
    margin_m: float = 0.0,
) -> list[bool]:
    """Which detections are trees (see :func:`vegetation_detections`)."""
    if not vegetation:
        return [False] * len(detected)
    crowns = [shapely.Point(v.center).buffer(v.radius_m + margin_m) for v in vegetation]
    feet = [shapely.Polygon(b.footprint, b.holes) for b in truth_buildings]
    out = []
    for d in detected:
        p = _shape(d)
        out.append(any(p.intersects(c) for c in crowns) and not any(p.intersects(f) for f in feet))
    return out


def split_merge_errors(
    detected: Sequence[DetectedBuilding],
    truth_buildings: Sequence[Building],
    *,
    min_share: float = DEFAULT_MIN_SHARE,
    counted: Sequence[bool] | None = None,
) -> SplitMerge:
    """Count split and merge errors by overlap (outlines, else rectangles).

    Each true building's *main detection* is the one covering most of its footprint,
    if that covers at least ``min_share`` of it; each detection's *main building* is
    the footprint covering most of it, if at least ``min_share`` of the detection.
    Buildings sharing a main detection are merge errors, detections sharing a main
    building split errors (see :class:`SplitMerge`).

    Parameters
    ----------
    detected : sequence of DetectedBuilding
    truth_buildings : sequence of Building
    min_share : float
        In (0, 1].
    counted : sequence of bool, optional
        Which true buildings take part (default all; the score passes the resolvable).

    >>> truth = [Building.rectangle([5, 5], [8, 8], 0.0, height_m=4.0),
    ...          Building.rectangle([15, 5], [8, 8], 0.0, height_m=6.0)]
    >>> both = DetectedBuilding(0, np.array([10.0, 5.0]), 18.0, 8.0, 0.0, 5.0, 144.0, 16, 6.0)
    >>> split_merge_errors([both], truth).merge_errors
    1
    """
    if not 0 < min_share <= 1:
        raise ValueError(f"min_share: expected a number in (0, 1], got {min_share}")
    det, truth = list(detected), list(truth_buildings)
    ok = np.ones(len(truth), bool) if counted is None else np.asarray(counted, dtype=bool)
    if not det or not ok.any():
        return SplitMerge(0, 0, (), ())
    inter, a_det, a_truth = _overlaps(det, truth)
    inter[~ok] = 0.0
    main_det = {}  # truth -> detection
    for i in np.flatnonzero(ok):
        j = int(np.argmax(inter[i]))
        if inter[i, j] >= min_share * a_truth[i] and inter[i, j] > 0:
            main_det[int(i)] = j
    main_truth = {}  # detection -> truth
    for j in range(len(det)):
        i = int(np.argmax(inter[:, j]))
        if a_det[j] > 0 and inter[i, j] >= min_share * a_det[j] and inter[i, j] > 0:
            main_truth[j] = i
    per_det = np.bincount(list(main_det.values()), minlength=len(det))
    per_truth = np.bincount(list(main_truth.values()), minlength=len(truth))
    return SplitMerge(
        split_errors=int(np.maximum(per_truth - 1, 0).sum()),
        merge_errors=int(np.maximum(per_det - 1, 0).sum()),
        split=tuple(int(i) for i in np.flatnonzero(per_truth > 1)),
        merged=tuple(int(det[j].id) for j in np.flatnonzero(per_det > 1)),
    )


def outline_iou(d: DetectedBuilding, b: Building) -> float | None:
    if d.outline is None:
        return None
    p, f = _shape(d), shapely.Polygon(b.footprint, b.holes)
    union = p.union(f).area
    return float(p.intersection(f).area / union) if union > 0 else 0.0
