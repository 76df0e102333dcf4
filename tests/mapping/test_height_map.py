"""HeightMap, the stateful map: its grid, read-only layers, observed cells, input checks, copy."""

from __future__ import annotations

import numpy as np
import pytest

from swarmsearch import paper
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.mapping.height_map import HeightMap, HeightMapParams

RES = paper.MAP_RESOLUTION_M
GRID = GridSpec((0.0, 0.0), RES, (4, 5))
# The rule for scenes where things move: later lower returns inflate a cell.
FORGETTING = HeightMapParams(lower_outlier_inflation_m2=0.1)


def centre(r: int, c: int, z: float) -> list[float]:
    x, y = GRID.cell_to_world(r, c)
    return [float(x), float(y), z]


def one_cell_map(params: HeightMapParams | None = None) -> HeightMap:
    return HeightMap(GRID, params)


# -- the map and its grid --------------------------------------------------------------
def test_grid_resolution_must_match_params() -> None:
    with pytest.raises(ValueError, match="resolution"):
        HeightMap(GridSpec((0.0, 0.0), 1.0, (3, 3)))


def test_covering_uses_the_map_resolution() -> None:
    hm = HeightMap.covering((0.0, 0.0), (30.0, 20.0))
    assert hm.grid.resolution == RES and hm.grid.shape == (7, 10)


def test_copy_is_independent() -> None:
    a = one_cell_map()
    a.insert_points([centre(0, 0, 1.0)], [0.1], 0.0)
    b = a.copy()
    b.insert_points([centre(0, 0, 9.0)], [0.1], 1.0)
    assert a.height[0, 0] == 1.0 and b.height[0, 0] == 9.0


# -- the empty map and the derived layers ----------------------------------------------
def test_empty_map_is_unknown_everywhere() -> None:
    hm = one_cell_map()
    assert np.all(np.isnan(hm.height)) and np.all(np.isinf(hm.variance))
    assert np.all(np.isnan(hm.time))
    assert np.all(hm.confidence == 0) and not hm.observed.any()


def test_layers_are_read_only_views() -> None:
    hm = one_cell_map()
    with pytest.raises(ValueError):
        hm.height[0, 0] = 1.0


@pytest.mark.parametrize("threshold", [0.2, 0.5, 0.9])
def test_observed_threshold(threshold: float) -> None:
    params = HeightMapParams(observed_confidence=threshold)
    s2_ref = params.confidence_sigma_m**2
    # Variance at which the confidence equals the threshold.
    v_edge = s2_ref * (1 - threshold) / threshold
    hm = HeightMap(GRID, params)
    hm.insert_points([centre(0, 0, 1.0), centre(0, 1, 1.0)], [0.9 * v_edge, 1.1 * v_edge], 0.0)
    assert hm.observed[0, 0] and not hm.observed[0, 1]
    assert hm.observed.sum() == 1


def test_observed_is_sticky_when_later_lower_returns_inflate_a_cell():
    # A roof-edge cell: first the roof, then many newer ground returns below it.
    # Rule 5 inflates its variance past the observed threshold, but the cell has been
    # seen, and the mapping strategy must not send the aircraft back for it.
    from swarmsearch.mapping.height_map import HeightMap

    hm = HeightMap.covering((0.0, 0.0), (6.0, 6.0), FORGETTING)
    hm.insert_points([[1.0, 1.0, 7.0]], [0.01], t=0.0)
    assert hm.observed[0, 0]
    for k in range(1, 60):
        hm.insert_points([[1.0, 1.0, 0.0]], [0.01], t=float(k))
    assert hm.confidence[0, 0] < hm.params.observed_confidence
    assert hm.observed[0, 0]
    assert not hm.observed[0, 1]


# -- input -----------------------------------------------------------------------------
def test_empty_input_changes_nothing() -> None:
    hm = one_cell_map()
    assert hm.insert_points(np.empty((0, 3)), np.empty(0), t=0.0).size == 0
    assert hm.merge_cells(np.empty(0, np.int64), [], [], []).size == 0


@pytest.mark.parametrize(
    "points, variances, match",
    [
        (np.zeros((2, 2)), [0.1, 0.1], "points"),
        ([[0.0, 0.0, np.nan]], [0.1], "points"),
        ([[1.0, 1.0, 1.0]], [-0.1], "var"),
        ([[1.0, 1.0, 1.0]], [np.inf], "var"),
        ([[1.0, 1.0, 1.0]], [0.1, 0.2], "variances"),
    ],
)
def test_insert_rejects_bad_input(points, variances, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        one_cell_map().insert_points(points, variances, t=0.0)
