"""The generated town (swarmsearch.world.city) and the built-in `city` scenario."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from swarmsearch.errors import InputError
from swarmsearch.world import build_world, load_scenario, scenario_from_dict
from swarmsearch.world.city import CityParams, generate_city
from swarmsearch.world.polygons import as_polygon


@pytest.fixture(scope="module")
def city():
    return load_scenario("city")


@pytest.fixture(scope="module")
def city_world(city):
    return build_world(city)


def _polys(buildings):
    return [as_polygon(b.footprint, b.holes) for b in buildings]


def test_the_generator_is_deterministic_and_the_seed_matters():
    a = generate_city([0, 0], [300, 300], seed=3)
    b = generate_city([0, 0], [300, 300], seed=3)
    c = generate_city([0, 0], [300, 300], seed=4)
    assert a.buildings == b.buildings and a.vegetation == b.vegetation and a.parks == b.parks
    assert a.buildings != c.buildings


def test_the_builtin_city_has_300_buildings_in_a_square_kilometre(city):
    assert city.name == "city"
    assert city.area_size.tolist() == [1000.0, 1000.0]
    assert len(city.buildings) >= 300
    assert city.fugitive.building is None  # drawn from the run's seed among all of them
    lo, hi = city.area_min, city.area_max
    for b in city.buildings:
        assert np.all(b.footprint >= lo) and np.all(b.footprint <= hi)


def test_footprints_keep_their_gaps_sizes_and_heights(city):
    p = CityParams()
    polys = _polys(city.buildings)
    tree = shapely.STRtree(polys)
    # Every pair closer than the smallest gap (less a rounding allowance) is an error.
    left, right = tree.query(polys, predicate="dwithin", distance=p.min_gap_m - 1e-6)
    close = [(int(i), int(j)) for i, j in zip(left, right, strict=True) if i < j]
    assert close == []
    for b, poly in zip(city.buildings, polys, strict=True):
        box = shapely.minimum_rotated_rectangle(poly)
        ring = np.asarray(box.exterior.coords)
        sides = np.hypot(*np.diff(ring[:3], axis=0).T)
        assert p.footprint_min_m - 1e-6 <= sides.min() and sides.max() <= p.footprint_max_m + 1e-6
        assert 2.0 < b.height_m < p.max_storeys * p.storey_height_m + 1.0
    kinds = {b.name.split()[0] for b in city.buildings}
    assert kinds == {"rectangle", "L", "courtyard"}
    assert any(b.holes for b in city.buildings)
    # Buildings follow their slightly irregular streets: not all on the axes.
    headings = [b.heading_rad for b in city.buildings if b.heading_rad is not None]
    off_axis = [h for h in headings if min(abs(math.sin(h)), abs(math.cos(h))) > 1e-3]
    assert len(off_axis) > 0.5 * len(headings)


def test_buildings_stand_back_from_the_streets_and_parks_have_low_bushes(city):
    town = generate_city(city.area_min, city.area_max, seed=0)
    assert town.buildings == city.buildings
    blocks = [shapely.Polygon(r) for r in town.blocks]
    built = [k for k in range(len(blocks)) if k not in town.parks]
    room = shapely.union_all([blocks[k].buffer(-CityParams().setback_min_m + 1e-6) for k in built])
    assert all(room.contains(p) for p in _polys(town.buildings))
    assert town.parks and town.vegetation
    assert all(v.height_m < 3.048 for v in town.vegetation)  # below the 10 ft threshold
    parks = shapely.union_all([blocks[k] for k in town.parks])
    assert all(parks.contains(shapely.Point(v.center)) for v in town.vegetation)


def test_the_builtin_builds_its_truth(city, city_world):
    w = city_world
    ids = np.unique(w.building_id)
    assert set(ids.tolist()) == {-1, *range(len(city.buildings))}
    roof = max(b.height_m for b in city.buildings)
    assert math.isclose(float(w.dsm.max()), roof)
    courtyard = next(b for b in city.buildings if b.holes)
    middle = shapely.Polygon(courtyard.holes[0]).centroid
    assert w.surface_height([[middle.x, middle.y]])[0] == 0.0


def test_other_sizes_and_parameters_from_a_scenario_table():
    s = scenario_from_dict(
        {
            "area": {"min": [0, 0], "max": [400, 250]},
            "generate": {"kind": "city", "seed": 2, "block_size": [60, 90], "max_storeys": 2},
        },
        filename="town.toml",
    )
    assert 20 < len(s.buildings) and all(b.height_m < 2 * 3.2 + 1 for b in s.buildings)
    feet = scenario_from_dict(
        {
            "units": "ft",
            "area": {"min": [0, 0], "max": [1000, 800]},
            "generate": {"kind": "city", "min_gap": 30},
        },
        filename="ft.toml",
    )
    polys = _polys(feet.buildings)
    gaps = [a.distance(b) for i, a in enumerate(polys) for b in polys[i + 1 :]]
    assert min(gaps) >= 30 * 0.3048 - 1e-6


@pytest.mark.parametrize(
    ("table", "field"),
    [
        ({"kind": "village"}, "generate.kind"),
        ({}, "generate.kind"),
        ({"kind": "city", "seed": -1}, "generate.seed"),
        ({"kind": "city", "blocks": 3}, "generate.blocks"),
        ({"kind": "city", "block_size": [150, 80]}, "generate.block_size"),
        ({"kind": "city", "block_size": 100}, "generate.block_size"),
        ({"kind": "city", "min_gap": 0}, "generate.min_gap"),
        ({"kind": "city", "setback": [3, "far"]}, "generate.setback"),
        ({"kind": "city", "park_fraction": 1.5}, "generate.park_fraction"),
        ({"kind": "city", "max_storeys": 2.5}, "generate.max_storeys"),
        ({"kind": "city", "trees": "yes"}, "generate.trees"),
        ({"kind": "city", "irregularity": 50}, "generate.irregularity"),
        ({"kind": "city", "footprint": [40, 60], "block_size": [80, 90]}, "generate.block_size"),
    ],
)
def test_bad_generator_parameters_are_one_line_input_errors(table, field):
    data = {"area": {"min": [0, 0], "max": [300, 300]}, "generate": table}
    with pytest.raises(InputError) as e:
        scenario_from_dict(data, filename="town.toml")
    msg = str(e.value)
    assert msg.startswith(f"town.toml: {field}: ") and "\n" not in msg


def test_an_area_too_small_for_a_block_is_an_input_error():
    data = {"area": {"min": [0, 0], "max": [60, 300]}, "generate": {"kind": "city"}}
    with pytest.raises(InputError, match=r"^town.toml: area: expected at least 108 m a side"):
        scenario_from_dict(data, filename="town.toml")
