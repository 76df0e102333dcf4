"""IncrementalEnd: exactly the full distance transform and Voronoi nodes, mask by mask."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning import AimpointParams, MappingPlanner
from swarmsearch.planning.base import end_rule
from swarmsearch.planning.incremental import IncrementalEnd
from swarmsearch.planning.voronoi import unobserved_distance, voronoi_nodes


def assert_same(inc: IncrementalEnd, mask: np.ndarray) -> None:
    d, rows, cols, values, count = inc.update(mask)
    want = unobserved_distance(mask)
    assert d.dtype == want.dtype and d.shape == want.shape
    np.testing.assert_array_equal(d, want)
    nodes = voronoi_nodes(want, min_value=inc.min_value)
    for got, exp in zip((rows, cols, values), nodes, strict=True):
        assert got.dtype == exp.dtype
        np.testing.assert_array_equal(got, exp)
    assert count == np.count_nonzero(mask)


def grow(rng: np.random.Generator, mask: np.ndarray) -> None:
    """Add a random rectangle (a swath) and sometimes scattered cells, in place."""
    rows, cols = mask.shape
    r, c = rng.integers(0, rows), rng.integers(0, cols)
    mask[r : r + rng.integers(1, 8), c : c + rng.integers(1, 8)] = True
    if rng.random() < 0.3:
        mask |= rng.random(mask.shape) < 0.01


@pytest.mark.parametrize("seed", range(6))
def test_adds_only_match_full_transform(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(15):
        shape = tuple(int(v) for v in rng.integers(1, 45, 2))
        inc = IncrementalEnd(int(rng.integers(1, 4)))
        mask = rng.random(shape) < 0.2 * rng.random()
        for _ in range(12):
            grow(rng, mask)
            assert_same(inc, mask)
        assert inc.full_updates == 1  # only the first call recomputed everything


@pytest.mark.parametrize("seed", range(4))
def test_adds_and_removals_match_full_transform(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    for _ in range(10):
        shape = tuple(int(v) for v in rng.integers(1, 45, 2))
        inc = IncrementalEnd(int(rng.integers(1, 4)))
        mask = np.zeros(shape, dtype=bool)
        for _ in range(15):
            if rng.random() < 0.2:
                mask &= rng.random(shape) < 0.8  # a merge replaced the map
            else:
                grow(rng, mask)
            assert_same(inc, mask.copy())


def test_blobby_grid_with_plateaus() -> None:
    """Smooth blobs give long crests and merging plateaus; a strip crosses them."""
    rng = np.random.default_rng(7)
    field = ndimage.gaussian_filter(rng.standard_normal((160, 200)), 6.0)
    mask = field > np.median(field)
    inc = IncrementalEnd(2)
    assert_same(inc, mask)
    for c in range(0, 190, 3):
        mask[70:85, c : c + 3] = True
        assert_same(inc, mask)
    # A rectangle's flat crest, cut in two and then shortened from one end.
    mask = np.zeros((30, 80), dtype=bool)
    inc = IncrementalEnd(1)
    assert_same(inc, mask)
    for cells in ((slice(None), 40), (slice(0, 14), 60), (slice(None), 10)):
        mask[cells] = True
        assert_same(inc, mask)


def test_unchanged_mask_and_shape_change() -> None:
    inc = IncrementalEnd(1)
    mask = np.zeros((12, 9), dtype=bool)
    assert_same(inc, mask)
    assert_same(inc, mask)
    assert_same(inc, np.zeros((9, 12), dtype=bool))
    assert inc.full_updates == 2
    assert_same(inc, np.zeros((0, 5), dtype=bool))


def test_outputs_kept_by_the_caller_never_change() -> None:
    """Buffers are reused only once nobody holds them (nor a view of them)."""
    inc = IncrementalEnd(1)
    mask = np.zeros((20, 20), dtype=bool)
    kept = []
    for k in range(8):
        mask[k, :] = True
        d = inc.update(mask)[0]
        if k % 2 == 0:
            kept.append((mask.copy(), d if k % 4 == 0 else d[1:, :]))
        del d
    for m, d in kept:
        want = unobserved_distance(m)
        np.testing.assert_array_equal(d, want if d.shape == want.shape else want[1:, :])


def test_outputs_are_read_only() -> None:
    inc = IncrementalEnd(1)
    d = inc.update(np.zeros((6, 6), dtype=bool))[0]
    with pytest.raises(ValueError, match="read-only"):
        d[0, 0] = 5


def test_planner_plans_equal_the_stateless_end_rule() -> None:
    rng = np.random.default_rng(3)
    grid = GridSpec((0.0, 0.0), 3.048, (60, 70))
    params = AimpointParams(give_up_s=1e9)
    planner = MappingPlanner(grid, params)
    mask = rng.random(grid.shape) < 0.05
    for k in range(20):
        grow(rng, mask)
        plan = planner.plan(float(k), mask, (-20.0, -20.0), 0.0)
        end = end_rule(
            grid,
            mask,
            min_node_value_cells=planner.min_node_value_cells,
            coverage_goal=params.coverage_goal,
        )
        np.testing.assert_array_equal(plan.distance, end.distance)
        np.testing.assert_array_equal(plan.nodes_xy, end.nodes_xy)
        np.testing.assert_array_equal(plan.node_values_m, end.values_m)
        assert plan.coverage == end.coverage
        assert not plan.distance.flags.writeable


def test_end_rule_refuses_a_state_for_another_min_value() -> None:
    grid = GridSpec((0.0, 0.0), 1.0, (4, 4))
    with pytest.raises(ValueError, match="min_node_value_cells"):
        end_rule(
            grid,
            np.zeros((4, 4), bool),
            min_node_value_cells=2,
            coverage_goal=1.0,
            state=IncrementalEnd(1),
        )
