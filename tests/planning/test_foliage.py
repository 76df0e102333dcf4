"""Detection drops what the laser saw through (tree crowns) and keeps the roofs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.mapping.echo_counts import MIN_ECHO_GAP_M, EchoCounts
from swarmsearch.planning.buildings import DETECTION_METHODS, detect_buildings
from swarmsearch.planning.foliage import (
    FOLIAGE_ECHO_FRACTION,
    MIN_FOLIAGE_ECHOES,
    vegetation_blobs,
)
from swarmsearch.sensors.readings import LaserScan
from swarmsearch.vehicles.state import State

G = GridSpec((0.0, 0.0), 3.048, (12, 12))


def town_map():
    """Flat ground at 0, a 4 x 3 cell roof 6 m up and a 3 x 3 cell crown dome 7 m up."""
    h = np.zeros(G.shape)
    h[1:4, 1:5] = 6.0
    h[7:10, 7:10] = [[4.0, 5.5, 4.0], [5.5, 7.0, 5.5], [4.0, 5.5, 4.0]]
    first = np.full(G.shape, 20, dtype=np.int64)
    multi = np.zeros(G.shape, dtype=np.int64)
    multi[7:10, 7:10] = 9  # 45 % of the crown's first echoes had a second
    multi[7:10, 6] = 20  # and the ground beside it too (beams through its rim)
    return h, first, multi


@pytest.mark.parametrize("method", ["rectangle", "split"])
def test_the_foliage_method_drops_the_tree_and_keeps_the_building(method):
    h, first, multi = town_map()
    paper = detect_buildings(h, G, ground=0.0, method=method)
    assert len(paper) == 2  # the paper's method: the tree is a hiding place
    found = detect_buildings(h, G, ground=0.0, method=f"{method}-foliage", echoes=(first, multi))
    assert len(found) == 1
    b = found[0]
    assert b.id == 0 and b.cell_count == 12 and b.height_m == 6.0
    assert b.echo_share == 0.0
    # The building's detection is the paper's, unchanged (and so are the shares).
    with_shares = detect_buildings(h, G, ground=0.0, method=method, echoes=(first, multi))
    assert b == with_shares[0] and with_shares[0].to_dict() == paper[0].to_dict()
    assert with_shares[1].echo_share == pytest.approx(0.45)
    assert math.isnan(paper[0].echo_share)


def test_a_crown_touching_a_roof_is_cut_off_and_the_building_kept():
    h, first, multi = town_map()
    h[4:7, 2:5] = [[4.0, 5.0, 4.0], [5.0, 6.5, 5.0], [4.0, 5.0, 4.0]]  # one blob with the roof
    multi[4:7, 2:5] = 12
    multi[6, 4] = 0  # a rim cell of the crown with no second echo ...
    first[6, 4] = 2  # ... and too few echoes to vouch for it: it goes with the crown
    [merged, _tree] = detect_buildings(h, G, ground=0.0)
    assert merged.cell_count == 21  # the paper's method: roof and crown one building
    for method in ("rectangle-foliage", "split-foliage"):
        [b] = detect_buildings(h, G, ground=0.0, method=method, echoes=(first, multi))
        assert b.cell_count == 12 and b.echo_share == 0.0 and b.height_m == 6.0


def test_a_crowns_low_rim_seen_through_goes_with_the_crown():
    h, first, multi = town_map()
    h[4:7, 2:5] = [[5.0, 6.0, 5.0], [5.5, 6.5, 5.5], [3.5, 4.0, 3.5]]
    multi[4:7, 2:5] = 12
    multi[6, 2:4] = 0  # two rim cells whose first echoes are mostly the ground's
    for method in ("rectangle-foliage", "split-foliage"):
        [b] = detect_buildings(h, G, ground=0.0, method=method, echoes=(first, multi))
        assert b.cell_count == 12


def test_without_echoes_the_foliage_method_is_the_papers():
    h, _, _ = town_map()
    for base in ("rectangle", "split"):
        assert detect_buildings(h, G, ground=0.0, method=f"{base}-foliage") == detect_buildings(
            h, G, ground=0.0, method=base
        )
    assert set(DETECTION_METHODS) == {"rectangle", "split", "rectangle-foliage", "split-foliage"}


def test_the_share_threshold_and_the_smallest_count():
    labels = np.array([[1, 1, 0, 2, 2, 0, 3]])
    first = np.array([[50, 50, 0, 50, 50, 0, MIN_FOLIAGE_ECHOES - 1]])
    at = round(50 * FOLIAGE_ECHO_FRACTION)
    # Blob 1 exactly at the threshold (kept), blob 2 one echo above, blob 3 too few echoes.
    multi = np.array([[at, at, 0, at, at + 1, 0, MIN_FOLIAGE_ECHOES - 1]])
    assert vegetation_blobs(labels, 3, (first, multi)).tolist() == [False, True, False]
    assert vegetation_blobs(labels, 3, (first, multi), 0.5).tolist() == [False, False, False]
    h, first, multi = town_map()
    with pytest.raises(ValueError, match="max_echo_fraction"):
        detect_buildings(h, G, method="rectangle-foliage", echoes=(first, multi),
                         max_echo_fraction=1.5)  # fmt: skip
    with pytest.raises(ValueError, match="echoes"):
        detect_buildings(h, G, ground=0.0, method="rectangle-foliage", echoes=(first[:-1], multi))


def _scan(ranges, last, dirs):
    return LaserScan(
        t=0.0,
        ranges=np.asarray(ranges, float),
        directions_body=np.asarray(dirs, float),
        origin_body=np.zeros(3),
        max_range=60.0,
        range_sigma=0.1,
        last_ranges=None if last is None else np.asarray(last, float),
    )


def test_echo_counts_place_first_echoes_and_mark_the_ones_with_a_second():
    counts = EchoCounts(G)
    down = [[0.0, 0.0, -1.0]] * 4
    est = State(np.array([5.0, 5.0, 20.0]))  # over cell (1, 1)
    assert counts.insert_scan(_scan([13.0, 20.0, 20.0, np.nan], None, down), est) == 0
    assert counts.first.sum() == 0  # a scan without last echoes counts nothing
    gap = MIN_ECHO_GAP_M
    n = counts.insert_scan(_scan([13.0, 20.0, 19.5, np.nan],
                                 [20.0, np.nan, 19.5 + 0.5 * gap, 20.0], down), est)  # fmt: skip
    assert n == 1 and counts.first[1, 1] == 3 and counts.multi[1, 1] == 1
    assert counts.first.sum() == 3 and counts.any
    frac = counts.multi_echo_fraction()
    assert frac[1, 1] == pytest.approx(1 / 3) and math.isnan(frac[0, 0])
