"""The ground estimate: noise and bushes, unknown cells, bad input named."""

from __future__ import annotations

import numpy as np
import pytest

from swarmsearch import paper
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning.buildings import detect_buildings
from swarmsearch.planning.ground import estimate_ground

A = paper.MAP_RESOLUTION_M  # the paper's 10 ft cell

# A building on raised or sloped ground, found while the slope is not:
# test_buildings.py (it needs the detection too).


def test_ground_estimate_with_noise_and_bushes():
    rng = np.random.default_rng(3)
    g = GridSpec((0.0, 0.0), A, (40, 40))
    x, y = g.cell_centers()
    plane = 0.05 * x + 0.02 * y
    h = plane + rng.normal(0.0, 0.1, g.shape)
    h[10:15, 10:18] += 7.0  # a building
    h[30, 30] += 2.0  # a bush
    ground = estimate_ground(h, np.ones(g.shape, bool), g)
    assert np.abs(ground - plane).max() < 0.5
    assert np.abs(ground[10:15, 10:18] - plane[10:15, 10:18]).max() < 0.3
    [b] = detect_buildings(h, g)
    assert b.cell_count == 40 and b.height_m == pytest.approx(7.0, abs=0.3)


def test_ground_of_an_unknown_map_is_nan_and_partial_knowledge_is_filled():
    g = GridSpec((0.0, 0.0), A, (12, 12))
    assert np.isnan(estimate_ground(np.full(g.shape, np.nan), np.ones(g.shape, bool), g)).all()
    assert np.isnan(estimate_ground(np.zeros(g.shape), np.zeros(g.shape, bool), g)).all()
    h = np.full(g.shape, np.nan)
    h[:, :6] = 2.0
    ground = estimate_ground(h, np.isfinite(h), g)
    np.testing.assert_allclose(ground, 2.0)  # harmonic fill of unknown cells


def test_bad_arrays_and_parameters_are_named():
    g = GridSpec((0.0, 0.0), A, (6, 6))
    with pytest.raises(ValueError, match="observed: expected shape"):
        estimate_ground(np.zeros((6, 6)), np.ones((5, 5), bool), g)
    with pytest.raises(ValueError, match="tolerance_m"):
        estimate_ground(np.zeros((6, 6)), np.ones((6, 6), bool), g, tolerance_m=-1.0)
    with pytest.raises(ValueError, match="min_known_fraction"):
        estimate_ground(np.zeros((6, 6)), np.ones((6, 6), bool), g, min_known_fraction=0.0)
