"""Landmarks on the truth scene: where, how many, seeded."""

from __future__ import annotations

import numpy as np
import pytest

from swarmsearch.world import Building, Scenario, build_world
from swarmsearch.world.landmarks import (
    FACADE,
    GROUND,
    KIND_NAMES,
    ROOF,
    ROOF_CORNER,
    ROOF_EDGE,
    WALL_EDGE,
    LandmarkParams,
    generate_landmarks,
)


@pytest.fixture(scope="module")
def world():
    b = Building.rectangle([30.0, 20.0], [20.0, 10.0], 0.0, height_m=9.0)
    sc = Scenario(
        name="one", area_min=np.zeros(2), area_max=np.array([60.0, 40.0]), margin_m=10.0,
        buildings=(b,), ground_m=2.0,
    )  # fmt: skip
    return build_world(sc)


def test_same_seed_same_points_and_other_seeds_differ(world):
    a = generate_landmarks(world, rng=np.random.default_rng(3))
    b = generate_landmarks(world, rng=np.random.default_rng(3))
    c = generate_landmarks(world, rng=np.random.default_rng(4))
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.kind, b.kind)
    assert len(a) != len(c) or not np.array_equal(a.positions, c.positions)
    assert not a.positions.flags.writeable


def test_points_lie_on_the_surfaces_they_are_said_to(world):
    lm = generate_landmarks(world, rng=np.random.default_rng(0))
    g = world.ground_m
    kinds = lm.kind
    z = lm.positions[:, 2]
    assert np.allclose(z[kinds == GROUND], g)
    assert np.allclose(z[(kinds == ROOF) | (kinds == ROOF_EDGE) | (kinds == ROOF_CORNER)], g + 9.0)
    walls = (kinds == WALL_EDGE) | (kinds == FACADE)
    assert np.all((z[walls] >= g) & (z[walls] <= g + 9.0))
    # Outline and wall points on the footprint's boundary: x in {20, 40} or y in {15, 25}.
    xy = lm.positions[walls | (kinds == ROOF_EDGE) | (kinds == ROOF_CORNER), :2]
    on_x = np.isclose(xy[:, 0], 20.0) | np.isclose(xy[:, 0], 40.0)
    on_y = np.isclose(xy[:, 1], 15.0) | np.isclose(xy[:, 1], 25.0)
    assert np.all(on_x | on_y)
    # Texture takes the raster's height at its place: the truth the sensors ray-cast.
    tex = (kinds == GROUND) | (kinds == ROOF)
    assert np.allclose(world.surface_height(lm.positions[tex, :2]), z[tex])
    assert np.all(lm.building[kinds == GROUND] == -1)
    assert np.all(lm.building[kinds == ROOF] == 0)


def test_counts_follow_the_densities(world):
    p = LandmarkParams(ground_density_per_m2=0.5, roof_density_per_m2=0.2,
                       facade_density_per_m2=0.05, edge_spacing_m=2.0)  # fmt: skip
    lm = generate_landmarks(world, p, rng=np.random.default_rng(1))
    c = lm.counts()
    assert set(c) == set(KIND_NAMES)
    ground_area = world.grid.rows * world.grid.cols * world.grid.resolution**2 - 200.0
    expect = {"ground": 0.5 * ground_area, "roof": 0.2 * 200.0, "facade": 0.05 * 60.0 * 9.0}
    for name, mean in expect.items():
        assert abs(c[name] - mean) < 5 * np.sqrt(mean) + 2, (name, c[name], mean)
    assert c["roof_corner"] == 4
    # 20 m edges in 10 steps and 10 m edges in 5: 9 + 4 inner points each, twice.
    assert c["roof_edge"] == 2 * (9 + 4)
    # Vertical corners every 2 m from the ground up to below the 9 m roof: 0, 2, 4, 6, 8.
    assert c["wall_edge"] == 4 * 5


def test_zero_densities_leave_only_the_outline(world):
    p = LandmarkParams(ground_density_per_m2=0, roof_density_per_m2=0, facade_density_per_m2=0)
    lm = generate_landmarks(world, p, rng=np.random.default_rng(0))
    c = lm.counts()
    assert c["ground"] == c["roof"] == c["facade"] == c["vegetation"] == 0
    assert c["roof_corner"] == 4 and c["roof_edge"] > 0


@pytest.mark.parametrize(
    "kwargs",
    [{"ground_density_per_m2": -1.0}, {"edge_spacing_m": 0.0}, {"facade_density_per_m2": np.inf}],
)
def test_bad_densities_are_refused(kwargs):
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        LandmarkParams(**kwargs)
