"""The height map's fusion rule and merge: per-point fusion, the pure functions, determinism."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch import paper
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.mapping.height_fusion import fuse_cells, fuse_points
from swarmsearch.mapping.height_layers import HeightMapParams, empty_height_map
from swarmsearch.mapping.height_map import HeightMap

RES = paper.MAP_RESOLUTION_M
GRID = GridSpec((0.0, 0.0), RES, (4, 5))
P = HeightMapParams()
# The rule for scenes where things move: later lower returns inflate a cell.
FORGETTING = HeightMapParams(lower_outlier_inflation_m2=0.1)


def centre(r: int, c: int, z: float) -> list[float]:
    x, y = GRID.cell_to_world(r, c)
    return [float(x), float(y), z]


def one_cell_map(params: HeightMapParams | None = None) -> HeightMap:
    return HeightMap(GRID, params)


# -- the fusion rule -------------------------------------------------------------------
def test_empty_cell_takes_the_measurement() -> None:
    hm = one_cell_map()
    changed = hm.insert_points([centre(1, 2, 7.5)], [0.3], t=4.0)
    assert changed.tolist() == [1 * GRID.cols + 2]
    assert hm.height[1, 2] == 7.5 and hm.variance[1, 2] == 0.3 and hm.time[1, 2] == 4.0


def test_measurement_variance_is_raised_to_the_floor() -> None:
    hm = one_cell_map()
    hm.insert_points([centre(0, 0, 1.0)], [0.0], t=0.0)
    assert hm.variance[0, 0] == P.min_variance_m2


def test_inlier_is_kalman_fused_and_variance_shrinks() -> None:
    hm = one_cell_map()
    hm.insert_points([centre(0, 0, 2.0)], [0.04], t=1.0)
    hm.insert_points([centre(0, 0, 2.3)], [0.02], t=2.0)
    s2, s2z = 0.04, 0.02
    assert hm.height[0, 0] == pytest.approx((s2 * 2.3 + s2z * 2.0) / (s2 + s2z))
    assert hm.variance[0, 0] == pytest.approx(s2 * s2z / (s2 + s2z))
    assert hm.variance[0, 0] < min(s2, s2z)
    assert hm.time[0, 0] == 2.0


def test_mahalanobis_gate_includes_the_measurement_variance() -> None:
    # |dz| = 1 with s2 = s2_z = 0.09: d = 1 / sqrt(0.18) = 2.36 <= 2.5, an inlier;
    # with ETH's sqrt(s2) alone it would be 3.33, an outlier.
    hm = one_cell_map()
    hm.insert_points([centre(0, 0, 0.0)], [0.09], t=0.0)
    hm.insert_points([centre(0, 0, 1.0)], [0.09], t=1.0)
    assert hm.height[0, 0] == pytest.approx(0.5)


def test_higher_outlier_wins() -> None:
    hm = one_cell_map()
    for k in range(20):
        hm.insert_points([centre(0, 0, 0.0)], [0.01], t=float(k))
    changed = hm.insert_points([centre(0, 0, 6.0)], [0.05], t=30.0)
    assert changed.tolist() == [0]
    assert (hm.height[0, 0], hm.variance[0, 0], hm.time[0, 0]) == (6.0, 0.05, 30.0)


def test_lower_outlier_from_a_later_scan_inflates_the_variance() -> None:
    hm = one_cell_map(FORGETTING)
    hm.insert_points([centre(0, 0, 9.0)], [0.01], t=1.0)
    changed = hm.insert_points([centre(0, 0, 0.0)], [0.01], t=2.0)
    assert changed.tolist() == [0]
    assert hm.height[0, 0] == 9.0
    assert hm.variance[0, 0] == pytest.approx(0.01 + FORGETTING.lower_outlier_inflation_m2)
    assert hm.time[0, 0] == 2.0


def test_by_default_a_roof_edge_cell_keeps_its_roof_however_long_the_street_is_seen() -> None:
    # A 3 m cell holding a roof edge and the street: a later view that sees only its
    # street part must not hand the cell to the street (the static world's rule).
    hm = one_cell_map()
    hm.insert_points([centre(0, 0, 7.5)] * 8, [0.01] * 8, t=0.0)
    for k in range(1, 500):  # 40 s of scans at 12.5 Hz
        hm.insert_points([centre(0, 0, 0.0)] * 8, [0.01] * 8, t=k / 12.5)
    assert hm.height[0, 0] == pytest.approx(7.5)
    assert hm.variance[0, 0] < 0.01
    # With forgetting on, the same views give the cell to the street.
    moving = one_cell_map(FORGETTING)
    moving.insert_points([centre(0, 0, 7.5)] * 8, [0.01] * 8, t=0.0)
    for k in range(1, 500):
        moving.insert_points([centre(0, 0, 0.0)] * 8, [0.01] * 8, t=k / 12.5)
    assert moving.height[0, 0] == pytest.approx(0.0, abs=0.05)


def test_lower_outlier_from_the_same_scan_is_ignored() -> None:
    hm = one_cell_map()
    # A roof and the street beside it in one cell, one scan: the roof stands.
    changed = hm.insert_points(
        [centre(0, 0, 9.0), centre(0, 0, 0.0), centre(0, 0, 0.1)], [0.01] * 3, 1.0
    )
    assert changed.tolist() == [0]
    assert (hm.height[0, 0], hm.variance[0, 0]) == (9.0, 0.01)
    assert hm.insert_points([centre(0, 0, 0.0)], [0.01], 1.0).size == 0


def test_a_moved_object_is_forgotten_after_enough_later_scans() -> None:
    hm = one_cell_map(FORGETTING)
    for k in range(5):
        hm.insert_points([centre(0, 0, paper.THRESHOLD_HEIGHT_M)], [0.01], t=float(k))
    scans = 0
    while hm.height[0, 0] > 1.0:
        scans += 1
        hm.insert_points([centre(0, 0, 0.0)] * 40, [0.01] * 40, t=10.0 + scans)
        assert scans < 40, "the vanished object never left the map"
    # (3.048 / 2.5)^2 / 0.1 ~ 15 scans, as the parameter's docstring says.
    assert 10 <= scans <= 20
    assert hm.height[0, 0] == pytest.approx(0.0, abs=0.05)


def test_variance_floor_holds_after_many_inliers() -> None:
    hm = one_cell_map()
    pts = [centre(2, 3, 1.0)] * 500
    hm.insert_points(pts, [0.01] * 500, t=0.0)
    assert hm.variance[2, 3] == P.min_variance_m2
    # Still able to move: a slightly different inlier shifts the height.
    hm.insert_points([centre(2, 3, 1.2)], [0.01], t=1.0)
    assert hm.height[2, 3] > 1.0


def test_points_outside_are_ignored() -> None:
    hm = one_cell_map()
    outside = [
        [-0.1, 1.0, 3.0],
        [1.0, -5.0, 3.0],
        [GRID.xy_max[0] + 0.1, 1.0, 3.0],
        [1.0, 1e6, 3.0],
    ]
    changed = hm.insert_points(outside, [0.01] * 4, t=0.0)
    assert changed.size == 0 and changed.dtype == np.int64
    assert np.all(np.isnan(hm.height))


def test_changed_indices_are_sorted_unique_and_exact() -> None:
    rng = np.random.default_rng(7)
    hm = one_cell_map()
    hm.insert_points(rng.uniform(0, 15, (30, 3)), np.full(30, 0.05), t=0.0)
    before = (hm.height.copy(), hm.variance.copy(), hm.time.copy())
    pts = np.column_stack([rng.uniform(-3, 18, (60, 2)), rng.uniform(0, 15, 60)])
    changed = hm.insert_points(pts, np.full(60, 0.05), t=1.0)
    after = (hm.height, hm.variance, hm.time)

    def differs(a, b):
        return ~((a == b) | (np.isnan(a) & np.isnan(b)))

    diff = np.logical_or.reduce([differs(a, b) for a, b in zip(after, before, strict=True)])
    diff = diff.ravel()
    assert np.array_equal(changed, np.flatnonzero(diff))
    assert np.all(np.diff(changed) > 0)


# -- pure functions --------------------------------------------------------------------
def test_fuse_points_returns_new_arrays_and_leaves_inputs_alone() -> None:
    h, s2, t = empty_height_map((2, 2))
    h2, _, t2, changed = fuse_points(h, s2, t, [0, 1], [1, 1], [3.0, 4.0], [0.1, 0.1], 5.0)
    assert np.all(np.isnan(h)) and np.all(np.isinf(s2))
    assert changed.tolist() == [1, 3] and h2[0, 1] == 3.0 and t2[1, 1] == 5.0


def test_fuse_points_out_updates_in_place() -> None:
    h, s2, t = empty_height_map((2, 2))
    res = fuse_points(h, s2, t, [0], [0], [3.0], [0.1], 5.0, out=(h, s2, t))
    assert res[0] is h and h[0, 0] == 3.0


def test_fuse_points_ignores_out_of_range_cells_and_takes_per_point_times() -> None:
    h, s2, t = empty_height_map((2, 2))
    h, s2, t, changed = fuse_points(
        h, s2, t, [-1, 2, 0], [0, 0, 0], [1.0, 1.0, 1.0], [0.1] * 3, [1.0, 2.0, 3.0]
    )
    assert changed.tolist() == [0] and t[0, 0] == 3.0


def test_determinism_bit_for_bit() -> None:
    rng = np.random.default_rng(3)
    pts = np.column_stack([rng.uniform(0, 15, (400, 2)), rng.normal(2.0, 1.5, 400)])
    var = rng.uniform(0.001, 0.5, 400)
    maps = []
    for _ in range(2):
        hm = one_cell_map()
        for k in range(4):
            hm.insert_points(pts[k * 100 : (k + 1) * 100], var[k * 100 : (k + 1) * 100], t=float(k))
        maps.append(hm)
    for a, b in [(maps[0].height, maps[1].height), (maps[0].variance, maps[1].variance)]:
        assert np.array_equal(a, b, equal_nan=True)
    assert np.array_equal(maps[0].time, maps[1].time, equal_nan=True)


# -- merge -----------------------------------------------------------------------------
def _state(hm: HeightMap):
    return hm.height.copy(), hm.variance.copy(), hm.time.copy()


def _same(a, b) -> bool:
    return all(np.array_equal(x, y, equal_nan=True) for x, y in zip(a, b, strict=True))


scans = st.lists(
    st.tuples(
        st.lists(
            st.tuples(
                st.floats(-2.0, 17.0),
                st.floats(-2.0, 14.0),
                st.floats(-5.0, 20.0),
                st.floats(0.0, 2.0),
            ),
            min_size=0,
            max_size=25,
        ),
        st.floats(0.0, 100.0),
    ),
    min_size=0,
    max_size=5,
)


def _build(scan_list) -> HeightMap:
    hm = one_cell_map()
    for pts, t in scan_list:
        if pts:
            a = np.array(pts)
            hm.insert_points(a[:, :3], a[:, 3], t)
    return hm


@settings(max_examples=60, deadline=None)
@given(scans)
def test_merging_a_map_with_itself_changes_nothing(scan_list) -> None:
    hm = _build(scan_list)
    before = _state(hm)
    idx = np.arange(hm.height.size)
    changed = hm.merge_cells(idx, *hm.cells(idx))
    assert changed.size == 0
    assert _same(before, _state(hm))


@settings(max_examples=60, deadline=None)
@given(scans, scans)
def test_merge_is_idempotent(mine, theirs) -> None:
    a, b = _build(mine), _build(theirs)
    idx = np.arange(a.height.size)
    a.merge_cells(idx, *b.cells(idx))
    once = _state(a)
    assert a.merge_cells(idx, *b.cells(idx)).size == 0
    assert _same(once, _state(a))


def _merged(
    own: tuple[float, float, float] | None,
    incoming: tuple[float, float, float],
    params: HeightMapParams = FORGETTING,
):
    hm = one_cell_map(params)
    if own is not None:
        hm.insert_points([centre(0, 0, own[0])], [own[1]], own[2])
    changed = hm.merge_cells([0], [incoming[0]], [incoming[1]], [incoming[2]])
    return (float(hm.height[0, 0]), float(hm.variance[0, 0]), float(hm.time[0, 0])), changed


@pytest.mark.parametrize(
    "own, incoming, expected, changes",
    [
        (None, (4.0, 0.2, 3.0), (4.0, 0.2, 3.0), True),  # empty: copy
        ((4.0, 0.2, 3.0), (np.nan, np.inf, np.nan), (4.0, 0.2, 3.0), False),  # unknown: skip
        ((4.0, 0.2, 3.0), (4.1, 0.05, 1.0), (4.1, 0.05, 1.0), True),  # CI: more certain wins
        ((4.0, 0.05, 3.0), (4.1, 0.2, 9.0), (4.0, 0.05, 3.0), False),  # CI: keep ours
        ((4.0, 0.1, 3.0), (4.1, 0.1, 5.0), (4.1, 0.1, 5.0), True),  # CI tie: newer
        ((0.0, 0.01, 3.0), (8.0, 0.05, 1.0), (8.0, 0.05, 1.0), True),  # higher wins
        ((8.0, 0.01, 3.0), (0.0, 0.01, 5.0), (8.0, 0.11, 5.0), True),  # newer lower: inflate
        ((8.0, 0.01, 3.0), (0.0, 0.01, 2.0), (8.0, 0.01, 3.0), False),  # older lower: ignore
    ],
)
def test_merge_rule(own, incoming, expected, changes: bool) -> None:
    got, changed = _merged(own, incoming)
    assert got == pytest.approx(expected, nan_ok=True)
    assert changed.tolist() == ([0] if changes else [])


def test_by_default_a_newer_lower_incoming_cell_leaves_ours_alone() -> None:
    got, changed = _merged((8.0, 0.01, 3.0), (0.0, 0.01, 5.0), P)
    assert got == pytest.approx((8.0, 0.01, 3.0))
    assert changed.tolist() == []


def test_merge_does_not_double_count() -> None:
    # Kalman-fusing the same information twice would halve the variance each time.
    a, b = one_cell_map(), one_cell_map()
    a.insert_points([centre(0, 0, 2.0)], [0.1], 0.0)
    b.insert_points([centre(0, 0, 2.0)], [0.1], 0.0)
    for _ in range(5):
        a.merge_cells([0], *b.cells([0]))
        b.merge_cells([0], *a.cells([0]))
    assert a.variance[0, 0] == b.variance[0, 0] == 0.1


@pytest.mark.parametrize(
    "idx, h, v, t, match",
    [
        ([20], [1.0], [0.1], [0.0], "flat_idx"),
        ([-1], [1.0], [0.1], [0.0], "flat_idx"),
        ([0.5], [1.0], [0.1], [0.0], "flat_idx"),
        ([0], [1.0], [-0.1], [0.0], "cell_variance"),
        ([0], [1.0], [0.1], [np.nan], "cell_time"),
        ([0, 1], [1.0], [0.1], [0.0], "cell_height"),
    ],
)
def test_merge_rejects_bad_input(idx, h, v, t, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        one_cell_map().merge_cells(idx, h, v, t)


def test_fuse_cells_pure_form_matches_the_method() -> None:
    a = one_cell_map()
    a.insert_points([centre(1, 1, 3.0)], [0.2], 1.0)
    h, s2, t = empty_height_map(GRID.shape)
    idx = np.arange(GRID.rows * GRID.cols)
    h, s2, t, changed = fuse_cells(h, s2, t, idx, *a.cells(idx))
    assert changed.tolist() == [GRID.cols + 1]
    assert _same((h, s2, t), _state(a))
