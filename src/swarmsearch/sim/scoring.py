"""Truth-side scoring of building detection: detected rectangles against true footprints.

The simulator holds the truth, so the score lives here, not on the aircraft. The match
is one-to-one by overlap: the intersection-over-union (IoU) of every detected rectangle
with every true footprint, exact (polygon clipping), then the assignment that maximises
the total IoU (:func:`scipy.optimize.linear_sum_assignment`, the Hungarian method) among
pairs with ``IoU >= min_iou`` (default 0.1: a detection that overlaps a building by less
than that is not "that building found", and a 0.1 floor still accepts the worst honest
fit seen, a 5 m x 4 m hut on 3 m cells, IoU 0.36). The clipping, and why it is done by
hand and not by shapely: :mod:`swarmsearch.sim.footprints`.

Truth buildings too small for the map (footprint under ``min_resolvable_cells`` map
cells) are ``unresolvable``: not misses (recall ignores them), not scored for IoU or
centre error, but a detection matched to one is not a false positive either.

Outlines (issue 14): a detection that carries an outline (a polygon with holes,
:attr:`DetectedBuilding.outline`) is also scored by the IoU of its outline with the
footprint it was matched to (``outline_iou``; the match itself is still the
rectangles'), and split and merge errors are counted on the outlines (the rectangles
when there is none) by :func:`~swarmsearch.sim.shape_overlaps.split_merge_errors`.
These areas come from shapely: they are new keys, not pinned by the golden missions.

How a true footprint is described (the heading error, ``result.json``'s ``truth``
list): :mod:`swarmsearch.sim.footprints`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment

from swarmsearch.planning.detected_building import DetectedBuilding
from swarmsearch.sim.footprints import intersection_area, truth_rectangle
from swarmsearch.sim.shape_overlaps import SplitMerge, outline_iou, split_merge_errors
from swarmsearch.world.scenario import Building

__all__ = [
    "DEFAULT_MIN_IOU",
    "HEADING_ASPECT",
    "BuildingMatch",
    "DetectionScore",
    "score_detections",
]


DEFAULT_MIN_IOU = 0.1
"""Smallest IoU of a detected rectangle and a footprint that counts as a match."""


HEADING_ASPECT = 1.2
"""A true rectangle's length / width must exceed this for its heading error to count:
a square has no heading, and a nearly square one is fitted at an arbitrary angle."""


def _heading_error_deg(a: float, b: float) -> float:
    """Angle between two undirected axes, degrees, in [0, 90]."""
    d = math.fmod(abs(a - b), math.pi)
    return math.degrees(min(d, math.pi - d))


def _none_if_nan(v: float | None) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


@dataclass(frozen=True)
class BuildingMatch:
    """How one true building fared.

    Attributes
    ----------
    truth : int
        Index of the building in the scenario.
    detected : int or None
        ``DetectedBuilding.id`` matched to it, or None (missed, or unresolvable and
        not found).
    resolvable : bool
        Footprint of at least ``min_resolvable_cells`` map cells.
    iou : float or None
        Intersection over union of the matched rectangle and the footprint.
    center_error_m : float or None
        Distance from the detected centre to the footprint's centroid, metres.
    heading_error_deg : float or None
        Angle between the length axes, degrees in [0, 90]; None unless the truth is a
        rectangle with length / width above :data:`HEADING_ASPECT`.
    outline_iou : float or None
        Intersection over union of the matched detection's outline and the footprint;
        None when the detection has no outline.
    """

    truth: int
    detected: int | None
    resolvable: bool
    iou: float | None = None
    center_error_m: float | None = None
    heading_error_deg: float | None = None
    outline_iou: float | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "truth": self.truth,
            "detected": self.detected,
            "resolvable": self.resolvable,
            "iou": _none_if_nan(self.iou),
            "center_error_m": _none_if_nan(self.center_error_m),
            "heading_error_deg": _none_if_nan(self.heading_error_deg),
            "outline_iou": _none_if_nan(self.outline_iou),
        }


@dataclass(frozen=True)
class DetectionScore:
    """Building detection scored against the truth (see the module docstring).

    Attributes
    ----------
    recall : float or None
        Matched resolvable buildings / resolvable buildings; None when there are none.
    precision : float or None
        Matched detections (to any building) / detections; None when nothing was
        detected or there is no truth building to match (a raster scenario without
        footprints scores nothing).
    mean_iou, center_error_m_mean, heading_error_deg_mean : float or None
        Means over the matched resolvable buildings (heading: only those eligible, see
        :class:`BuildingMatch`); None when there are none.
    unresolvable : int
        True buildings under ``min_resolvable_cells`` map cells.
    matches : tuple of BuildingMatch
        One per true building, in scenario order.
    false_positives : tuple of int
        Ids of the detections matched to no building.
    n_truth, n_detected : int
    min_iou : float
        The matching floor used.
    outline_mean_iou : float or None
        Mean :attr:`BuildingMatch.outline_iou` over the matched resolvable buildings
        whose detection has an outline; None when there are none.
    split_merge : SplitMerge or None
        Split and merge errors (:func:`split_merge_errors`).
    """

    recall: float | None
    precision: float | None
    mean_iou: float | None
    center_error_m_mean: float | None
    heading_error_deg_mean: float | None
    unresolvable: int
    matches: tuple[BuildingMatch, ...]
    false_positives: tuple[int, ...]
    n_truth: int
    n_detected: int
    min_iou: float
    outline_mean_iou: float | None = None
    split_merge: SplitMerge | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe (None, never nan): the ``result.json`` ``buildings`` scores."""
        sm = self.split_merge
        return {
            "recall": _none_if_nan(self.recall),
            "precision": _none_if_nan(self.precision),
            "mean_iou": _none_if_nan(self.mean_iou),
            "center_error_m_mean": _none_if_nan(self.center_error_m_mean),
            "heading_error_deg_mean": _none_if_nan(self.heading_error_deg_mean),
            "unresolvable": int(self.unresolvable),
            "matches": [m.to_dict() for m in self.matches],
            "false_positives": list(self.false_positives),
            "n_truth": self.n_truth,
            "n_detected": self.n_detected,
            "min_iou": self.min_iou,
            "outline_mean_iou": _none_if_nan(self.outline_mean_iou),
            **({} if sm is None else sm.to_dict()),
        }

    def summary(self) -> dict[str, Any]:
        """The headline numbers only (one method's line in the ``methods`` block)."""
        d = self.to_dict()
        keys = ("recall", "precision", "mean_iou", "outline_mean_iou", "split_errors",
                "merge_errors", "n_detected")  # fmt: skip
        return {k: d.get(k) for k in keys}


def _bbox_overlap(a: NDArray, b: NDArray) -> bool:
    return bool(np.all(a.min(axis=0) <= b.max(axis=0)) and np.all(b.min(axis=0) <= a.max(axis=0)))


def _mean(values: list[float]) -> float | None:
    return float(np.mean(values)) if values else None


def score_detections(
    detected: Sequence[DetectedBuilding],
    truth_buildings: Sequence[Building],
    *,
    map_resolution_m: float,
    min_resolvable_cells: float = 2.0,
    min_iou: float = DEFAULT_MIN_IOU,
) -> DetectionScore:
    """Match detected buildings to the true footprints one-to-one and score them.

    Parameters
    ----------
    detected : sequence of DetectedBuilding
        What the aircraft found (:func:`swarmsearch.planning.buildings.detect_buildings`).
    truth_buildings : sequence of Building
        ``world.scenario.buildings`` (footprints CCW, holes, heights).
    map_resolution_m : float
        The aircraft's map cell side, metres (> 0): decides which buildings are
        resolvable.
    min_resolvable_cells : float
        A footprint under this many map cells of area is unresolvable (>= 0).
    min_iou : float
        Matching floor, in (0, 1].

    Returns
    -------
    DetectionScore

    >>> from swarmsearch.planning.buildings import detect_buildings
    >>> from swarmsearch.geometry.grid import GridSpec
    >>> g = GridSpec((0.0, 0.0), 2.0, (10, 10))
    >>> h = np.zeros(g.shape); h[2:5, 2:8] = 5.0          # a 12 m x 6 m roof
    >>> truth = [Building.rectangle([10.0, 7.0], [12.0, 6.0], 0.0, height_m=5.0)]
    >>> s = score_detections(detect_buildings(h, g, ground=0.0), truth, map_resolution_m=2.0)
    >>> s.recall, s.precision, round(s.mean_iou, 6), s.heading_error_deg_mean
    (1.0, 1.0, 1.0, 0.0)
    """
    if not (map_resolution_m > 0 and math.isfinite(map_resolution_m)):
        raise ValueError(f"map_resolution_m: expected a positive number, got {map_resolution_m}")
    if not (min_resolvable_cells >= 0 and math.isfinite(min_resolvable_cells)):
        raise ValueError(
            f"min_resolvable_cells: expected a non-negative number, got {min_resolvable_cells}"
        )
    if not 0 < min_iou <= 1:
        raise ValueError(f"min_iou: expected a number in (0, 1], got {min_iou}")
    det = list(detected)
    truth = list(truth_buildings)
    cell_area = map_resolution_m * map_resolution_m
    resolvable = [b.area_m2 >= min_resolvable_cells * cell_area for b in truth]

    iou = np.zeros((len(truth), len(det)))
    corners = [d.corners() for d in det]
    for i, b in enumerate(truth):
        a_truth = b.area_m2
        for j, (d, cj) in enumerate(zip(det, corners, strict=True)):
            if not _bbox_overlap(b.footprint, cj):
                continue
            inter = intersection_area(b.footprint, b.holes, cj)
            union = a_truth + d.length_m * d.width_m - inter
            iou[i, j] = inter / union if union > 0 else 0.0
    # Pairs under the floor must not sway the assignment: they count as no overlap.
    iou_gated = np.where(iou >= min_iou, iou, 0.0)
    pairs: dict[int, int] = {}
    if iou.size:
        rows, cols = linear_sum_assignment(iou_gated, maximize=True)
        pairs = {int(r): int(c) for r, c in zip(rows, cols, strict=True) if iou_gated[r, c] > 0}

    matches = []
    ious: list[float] = []
    outline_ious: list[float] = []
    centre_errors: list[float] = []
    heading_errors: list[float] = []
    for i, b in enumerate(truth):
        j = pairs.get(i)
        if j is None:
            matches.append(BuildingMatch(truth=i, detected=None, resolvable=resolvable[i]))
            continue
        d = det[j]
        centre, length, width, heading = truth_rectangle(b)
        ce = float(np.hypot(*(d.center_xy - centre)))
        he = None
        if b.source == "rectangle" and length > HEADING_ASPECT * width:
            he = _heading_error_deg(d.heading_rad, heading)
        oiou = outline_iou(d, b)
        matches.append(
            BuildingMatch(
                truth=i,
                detected=int(d.id),
                resolvable=resolvable[i],
                iou=float(iou[i, j]),
                center_error_m=ce,
                heading_error_deg=he,
                outline_iou=oiou,
            )
        )
        if resolvable[i]:
            if oiou is not None:
                outline_ious.append(oiou)
            ious.append(float(iou[i, j]))
            centre_errors.append(ce)
            if he is not None:
                heading_errors.append(he)
    matched_det = set(pairs.values())
    n_res = sum(resolvable)
    n_res_found = sum(1 for i in pairs if resolvable[i])
    return DetectionScore(
        recall=n_res_found / n_res if n_res else None,
        # No truth (a raster scenario without footprints) scores nothing, not 0.
        precision=len(matched_det) / len(det) if det and truth else None,
        mean_iou=_mean(ious),
        center_error_m_mean=_mean(centre_errors),
        heading_error_deg_mean=_mean(heading_errors),
        unresolvable=len(truth) - n_res,
        matches=tuple(matches),
        false_positives=tuple(int(det[j].id) for j in range(len(det)) if j not in matched_det),
        n_truth=len(truth),
        n_detected=len(det),
        min_iou=float(min_iou),
        outline_mean_iou=_mean(outline_ious),
        split_merge=split_merge_errors(det, truth, counted=resolvable),
    )
