"""voronoi: the taxicab distance into unobserved space, its ridge and its nodes."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from swarmsearch.planning.voronoi import ridge_mask, unobserved_distance, voronoi_nodes

METHODS = ["numba", "numpy", "scipy"]

masks = st.tuples(st.integers(1, 24), st.integers(1, 24)).flatmap(
    lambda shape: arrays(np.bool_, shape)
)


def brute_distance(observed: np.ndarray) -> np.ndarray:
    """min over edges (observed cells and the outside frame) of |dr| + |dc|, by enumeration."""
    rows, cols = observed.shape
    r, c = np.mgrid[0:rows, 0:cols]
    best = np.minimum(np.minimum(r + 1, rows - r), np.minimum(c + 1, cols - c))
    for sr, sc in zip(*np.nonzero(observed), strict=True):
        best = np.minimum(best, np.abs(r - sr) + np.abs(c - sc))
    return best


def reference_nodes(d: np.ndarray, min_value: int):
    """Slow reference: plateaus of cells >= their 8 neighbours, by breadth-first search."""
    rows, cols = d.shape

    def nbrs(r, c):
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                if (dr or dc) and 0 <= r + dr < rows and 0 <= c + dc < cols:
                    yield r + dr, c + dc

    cand = np.zeros(d.shape, bool)
    for r in range(rows):
        for c in range(cols):
            cand[r, c] = d[r, c] >= min_value and all(d[r, c] >= d[q] for q in nbrs(r, c))
    seen = np.zeros(d.shape, bool)
    out = []
    for r in range(rows):
        for c in range(cols):
            if not cand[r, c] or seen[r, c]:
                continue
            comp, queue = [], deque([(r, c)])
            seen[r, c] = True
            while queue:
                p = queue.popleft()
                comp.append(p)
                for q in nbrs(*p):
                    if cand[q] and not seen[q]:
                        seen[q] = True
                        queue.append(q)
            cr = np.mean([p[0] for p in comp])
            cc = np.mean([p[1] for p in comp])
            rep = min(comp, key=lambda p: ((p[0] - cr) ** 2 + (p[1] - cc) ** 2, p[0], p[1]))
            out.append((-int(d[rep]), rep[0], rep[1]))
    out.sort()
    return [(r, c, -v) for v, r, c in out]


# -- unobserved_distance ----------------------------------------------------------


@settings(max_examples=150, deadline=None)
@given(masks)
def test_all_methods_agree_with_scipy_and_brute_force(observed):
    ref = unobserved_distance(observed, method="scipy")
    assert ref.dtype == np.int32
    np.testing.assert_array_equal(ref, brute_distance(observed))
    for method in ("numba", "numpy"):
        d = unobserved_distance(observed, method=method)
        assert d.dtype == np.int32 and d.shape == observed.shape
        np.testing.assert_array_equal(d, ref)


@pytest.mark.parametrize("method", METHODS)
def test_single_observed_cell_in_a_5x5_gives_the_diamond_clipped_by_the_border(method):
    observed = np.zeros((5, 5), bool)
    observed[2, 2] = True
    expected = np.array(
        [
            [1, 1, 1, 1, 1],
            [1, 2, 1, 2, 1],
            [1, 1, 0, 1, 1],
            [1, 2, 1, 2, 1],
            [1, 1, 1, 1, 1],
        ]
    )
    np.testing.assert_array_equal(unobserved_distance(observed, method=method), expected)


@pytest.mark.parametrize("method", METHODS)
def test_single_observed_cell_far_from_the_border_gives_a_taxicab_diamond(method):
    observed = np.zeros((21, 21), bool)
    observed[10, 10] = True
    d = unobserved_distance(observed, method=method)
    r, c = np.mgrid[0:21, 0:21]
    diamond = np.abs(r - 10) + np.abs(c - 10)
    # Where the border is farther than the centre, the diamond shows unclipped.
    near_centre = diamond <= 5
    np.testing.assert_array_equal(d[near_centre], diamond[near_centre])
    assert set(np.unique(d[diamond == 3]).tolist()) == {3}


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("shape", [(1, 1), (1, 7), (6, 1), (4, 9)])
def test_border_cells_of_an_unobserved_area_are_at_distance_one(method, shape):
    d = unobserved_distance(np.zeros(shape, bool), method=method)
    assert np.all(d[0, :] == 1) and np.all(d[-1, :] == 1)
    assert np.all(d[:, 0] == 1) and np.all(d[:, -1] == 1)
    assert d.max() == (min(shape) + 1) // 2


@pytest.mark.parametrize("method", METHODS)
def test_observed_cells_are_zero_and_fully_observed_is_all_zero(method):
    np.testing.assert_array_equal(
        unobserved_distance(np.ones((4, 6), bool), method=method), np.zeros((4, 6))
    )


@pytest.mark.parametrize("method", METHODS)
def test_empty_array_gives_empty_result(method):
    d = unobserved_distance(np.zeros((0, 5), bool), method=method)
    assert d.shape == (0, 5) and d.dtype == np.int32


@settings(max_examples=60, deadline=None)
@given(masks)
def test_distance_grows_by_at_most_one_per_step(observed):
    d = unobserved_distance(observed).astype(int)
    assert np.all(np.abs(np.diff(d, axis=0)) <= 1)
    assert np.all(np.abs(np.diff(d, axis=1)) <= 1)
    assert np.all((d == 0) == observed)


def test_input_is_not_modified_and_non_contiguous_input_works():
    rng = np.random.default_rng(3)
    observed = rng.random((12, 14)) < 0.3
    copy = observed.copy()
    view = observed[::2, ::-1]
    np.testing.assert_array_equal(
        unobserved_distance(view), unobserved_distance(view, method="scipy")
    )
    np.testing.assert_array_equal(observed, copy)


@pytest.mark.parametrize(
    ("observed", "kwargs", "match"),
    [
        (np.zeros((2, 2, 2), bool), {}, "2D"),
        (np.zeros((3, 3), int), {}, "dtype bool"),
        (np.zeros((3, 3), bool), {"method": "fast"}, "method"),
    ],
)
def test_unobserved_distance_rejects_bad_input(observed, kwargs, match):
    with pytest.raises(ValueError, match=match):
        unobserved_distance(observed, **kwargs)


# -- voronoi_nodes ----------------------------------------------------------------


def rect_region(shape, r0, r1, c0, c1):
    """An observed area with one unobserved rectangle rows r0:r1, cols c0:c1."""
    observed = np.ones(shape, bool)
    observed[r0:r1, c0:c1] = False
    return observed


@pytest.mark.parametrize(("h", "w"), [(5, 5), (5, 11), (6, 14), (9, 4), (1, 8), (2, 2)])
def test_one_rectangle_gives_one_node_near_its_centre_valued_half_its_short_side(h, w):
    observed = rect_region((20, 24), 3, 3 + h, 5, 5 + w)
    rows, cols, values = voronoi_nodes(unobserved_distance(observed))
    assert len(rows) == 1
    assert values[0] == (min(h, w) + 1) // 2
    centre_r, centre_c = 3 + (h - 1) / 2, 5 + (w - 1) / 2
    assert abs(rows[0] - centre_r) <= 0.5 and abs(cols[0] - centre_c) <= 0.5


def test_two_separated_regions_give_two_nodes_deepest_first():
    observed = np.ones((30, 30), bool)
    observed[2:6, 2:8] = False  # value 2
    observed[15:27, 12:28] = False  # value 6
    rows, cols, values = voronoi_nodes(unobserved_distance(observed))
    assert values.tolist() == [6, 2]
    assert 15 <= rows[0] < 27 and 12 <= cols[0] < 28
    assert 2 <= rows[1] < 6 and 2 <= cols[1] < 8


def test_fully_observed_gives_no_nodes():
    rows, cols, values = voronoi_nodes(unobserved_distance(np.ones((8, 8), bool)))
    assert rows.size == cols.size == values.size == 0
    assert values.dtype == np.int64


def test_min_value_drops_shallow_regions():
    observed = np.ones((20, 20), bool)
    observed[1, 1:10] = False  # sliver, value 1
    observed[8:16, 8:16] = False  # value 4
    assert voronoi_nodes(unobserved_distance(observed))[2].tolist() == [4, 1]
    assert voronoi_nodes(unobserved_distance(observed), min_value=2)[2].tolist() == [4]
    assert voronoi_nodes(unobserved_distance(observed), min_value=5)[2].size == 0


def test_a_ring_plateau_yields_one_node_on_the_ring():
    observed = np.ones((9, 9), bool)
    observed[1:8, 1:8] = False
    observed[2:7, 2:7] = True  # leaves a ring one cell wide, all of value 1
    d = unobserved_distance(observed)
    rows, cols, values = voronoi_nodes(d)
    assert len(rows) == 1 and values[0] == 1
    assert not observed[rows[0], cols[0]]


@settings(max_examples=120, deadline=None)
@given(masks, st.integers(1, 3))
def test_nodes_match_a_slow_reference_and_lie_on_the_ridge(observed, min_value):
    d = unobserved_distance(observed)
    rows, cols, values = voronoi_nodes(d, min_value=min_value)
    got = list(zip(rows.tolist(), cols.tolist(), values.tolist(), strict=True))
    assert got == reference_nodes(d, min_value)
    assert np.all(ridge_mask(d)[rows, cols])
    assert np.all(values == d[rows, cols])


@pytest.mark.parametrize(
    ("distance", "kwargs", "match"),
    [
        (np.zeros((3, 3), float), {}, "integer"),
        (np.zeros(3, int), {}, "2D"),
        (np.zeros((3, 3), int), {"min_value": 0}, "min_value"),
        (np.zeros((3, 3), int), {"min_value": 1.5}, "min_value"),
    ],
)
def test_voronoi_nodes_rejects_bad_input(distance, kwargs, match):
    with pytest.raises(ValueError, match=match):
        voronoi_nodes(distance, **kwargs)


def test_nodes_of_empty_and_single_cell_arrays():
    assert voronoi_nodes(np.zeros((0, 4), np.int32))[0].size == 0
    rows, cols, values = voronoi_nodes(unobserved_distance(np.zeros((1, 1), bool)))
    assert (rows.tolist(), cols.tolist(), values.tolist()) == ([0], [0], [1])


# -- ridge_mask -------------------------------------------------------------------


def test_ridge_of_a_rectangle_is_its_roof_crest_and_corner_diagonals():
    d = unobserved_distance(np.zeros((5, 9), bool))
    expected = np.array(
        [
            [1, 0, 0, 0, 0, 0, 0, 0, 1],
            [0, 1, 0, 0, 0, 0, 0, 1, 0],
            [0, 0, 1, 1, 1, 1, 1, 0, 0],
            [0, 1, 0, 0, 0, 0, 0, 1, 0],
            [1, 0, 0, 0, 0, 0, 0, 0, 1],
        ],
        bool,
    )
    np.testing.assert_array_equal(ridge_mask(d), expected)


def test_ridge_of_a_corridor_between_observed_strips_is_its_midline():
    observed = np.zeros((7, 30), bool)
    observed[0, :] = observed[-1, :] = True  # corridor rows 1..5, open ends at the border
    ridge = ridge_mask(unobserved_distance(observed))
    assert np.all(ridge[3, 3:27])
    assert not np.any(ridge[[1, 2, 4, 5], 5:25])
    assert not np.any(ridge[observed])


def test_ridge_of_a_sliver_is_the_whole_sliver_and_never_an_observed_cell():
    observed = np.ones((5, 8), bool)
    observed[2, 1:7] = False
    ridge = ridge_mask(unobserved_distance(observed))
    np.testing.assert_array_equal(ridge, ~observed)
