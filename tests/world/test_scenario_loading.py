"""Loading scenario files: units, defaults, GeoJSON placement, built-ins, records
(a scenario varied for one run: test_variants.py)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from shapely.geometry import Polygon

from swarmsearch import paper
from swarmsearch.errors import ParameterError
from swarmsearch.world import (
    AircraftStart,
    Building,
    FugitiveSpec,
    Scenario,
    Vegetation,
    build_world,
    builtin_descriptions,
    builtin_scenarios,
    load_scenario,
    parse_scenario,
    scenario_from_dict,
)

FT_SCENARIO = """
name = "feet"
units = "ft"
[area]
min = [0.0, 0.0]
max = [480.0, 530.0]
[terrain]
resolution = 2.0
margin = 100.0
ground = 10.0
[[buildings]]
center = [100.0, 200.0]
size = [40.0, 20.0]
heading_deg = 90.0
height = 10.0
[[buildings]]
footprint = [[300.0, 300.0], [350.0, 300.0], [350.0, 340.0]]
height = 20.0
[[vegetation]]
center = [50.0, 50.0]
radius = 5.0
height = 8.0
[fugitive]
building = 1
radius = 50.0
[[aircraft]]
start = [-50.0, -50.0, 85.0]
heading_deg = 180.0
"""


def test_feet_are_converted_once(write_scenario):
    s = load_scenario(write_scenario(FT_SCENARIO, "feet.toml"))
    ft = paper.FT_M
    assert s.units_in_file == "ft"
    np.testing.assert_allclose(s.area_max, [146.304, 161.544])
    np.testing.assert_allclose(s.area_size, paper.SEARCH_AREA_M)
    assert s.resolution_m == pytest.approx(2 * ft)
    assert s.margin_m == pytest.approx(30.48)
    assert s.ground_m == pytest.approx(3.048)
    a, b = s.buildings
    assert a.height_m == pytest.approx(3.048)  # a 10 ft building is 3.048 m
    np.testing.assert_allclose(a.center, [30.48, 60.96])
    np.testing.assert_allclose(a.size, [12.192, 6.096])
    assert a.heading_rad == pytest.approx(math.pi / 2)
    np.testing.assert_allclose(b.footprint[0], [91.44, 91.44])
    assert b.height_m == pytest.approx(6.096)
    (v,) = s.vegetation
    assert (v.radius_m, v.height_m) == (pytest.approx(1.524), pytest.approx(2.4384))
    assert s.fugitive.radius_m == pytest.approx(15.24)
    np.testing.assert_allclose(s.aircraft[0].position, [-15.24, -15.24, 25.908])
    assert s.aircraft[0].heading_rad == pytest.approx(-math.pi)  # wrapped to [-pi, pi)


def test_feet_and_metres_describe_the_same_world(write_scenario):
    metres = FT_SCENARIO.replace('units = "ft"', 'units = "m"')
    s_m = load_scenario(write_scenario(metres, "m.toml"))
    s_ft = load_scenario(write_scenario(FT_SCENARIO, "ft.toml"))
    np.testing.assert_allclose(s_ft.buildings[0].footprint, s_m.buildings[0].footprint * paper.FT_M)


def test_defaults_when_optional_tables_are_absent():
    s = parse_scenario("[area]\nmin = [10.0, 20.0]\nmax = [50.0, 60.0]\n", filename="bare.toml")
    assert s.name == "bare" and s.path is None and s.units_in_file == "m"
    assert (s.resolution_m, s.margin_m, s.ground_m) == (0.5, 80.0, 0.0)
    assert s.buildings == () and s.vegetation == ()
    assert s.fugitive == FugitiveSpec(building=None, radius_m=15.0)
    (a,) = s.aircraft
    np.testing.assert_allclose(a.position, [-30.0, -20.0, paper.MAPPING_ALTITUDE_M])
    assert a.heading_rad == pytest.approx(math.radians(225.0) - 2 * math.pi)
    assert a.sensor == "laser"
    assert s.network == {} and s.parameters == {} and s.lonlat_min is None


def test_default_aircraft_sits_above_raised_ground():
    s = parse_scenario("[area]\nmin = [0, 0]\nmax = [9, 9]\n[terrain]\nground = 100.0\n")
    assert s.aircraft[0].position[2] == pytest.approx(100.0 + 22.86)


def test_aircraft_heading_defaults_to_facing_away_from_the_area():
    text = "[area]\nmin = [0, 0]\nmax = [100, 100]\n[[aircraft]]\nstart = [150.0, 50.0, 20.0]\n"
    assert parse_scenario(text).aircraft[0].heading_rad == pytest.approx(0.0)


def test_network_and_parameters_pass_through_raw():
    text = (
        'units = "ft"\n[area]\nmin = [0, 0]\nmax = [9, 9]\n'
        "[network]\nbandwidth_bps = 9600\nlinks = [[0, 1]]\n[network.loss]\np = 0.1\n"
        "[parameters]\nspeed = 20\nanything_goes = true\n"
    )
    s = parse_scenario(text)
    assert s.network == {"bandwidth_bps": 9600, "links": [[0, 1]], "loss": {"p": 0.1}}
    assert s.parameters == {"speed": 20, "anything_goes": True}  # no unit conversion


def test_fugitive_none_and_fixed():
    base = "[area]\nmin = [0, 0]\nmax = [50, 50]\n"
    base += "[[buildings]]\ncenter = [9, 9]\nsize = [4, 4]\nheight = 5\n"
    assert parse_scenario(base + '[fugitive]\nbuilding = "none"\n').fugitive.building == "none"
    assert parse_scenario(base + "[fugitive]\nbuilding = 0\n").fugitive.building == 0


# ------------------------------------------------------------------ GeoJSON


LAT0, LON0 = 33.775, -84.399


def _geo_toml(units="m", size="[200.0, 200.0]"):
    return (
        f'units = "{units}"\nbuildings_geojson = "b.geojson"\n'
        f"[area]\nlonlat_min = [{LON0}, {LAT0}]\nsize = {size}\n"
        "[[buildings]]\ncenter = [150.0, 150.0]\nsize = [10.0, 10.0]\nheight = 4.0\n"
    )


def _square(lon, lat, d):
    return [[lon, lat], [lon + d, lat], [lon + d, lat + d], [lon, lat + d], [lon, lat]]


def test_geojson_footprint_lands_where_its_lonlat_says(write_scenario, tmp_path):
    d = 0.0004
    fc = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "properties": {"height": 7.5, "name": "sq"},
                "geometry": {
                    "type": "Polygon",
                    "coordinates": [_square(LON0 + 0.001, LAT0 + 0.0005, d)],
                },
            }
        ],
    }
    (tmp_path / "b.geojson").write_text(json.dumps(fc))
    s = load_scenario(write_scenario(_geo_toml()))
    np.testing.assert_allclose(s.lonlat_min, [LON0, LAT0])
    geo = s.buildings[1]  # after the [[buildings]] table
    assert geo.source == "geojson" and geo.name == "sq" and geo.height_m == 7.5
    m_per_deg_lon = 111320.0 * math.cos(math.radians(LAT0))
    sw = geo.footprint[np.argmin(geo.footprint.sum(axis=1))]
    assert sw[0] == pytest.approx(m_per_deg_lon * 0.001, abs=0.5)
    assert sw[1] == pytest.approx(111320.0 * 0.0005, abs=0.5)
    assert geo.bbox[1][0] - geo.bbox[0][0] == pytest.approx(m_per_deg_lon * d, abs=0.2)
    assert np.all(s.area_min == 0) and np.all(s.area_max == 200.0)


def test_geojson_heights_are_metres_even_in_a_feet_file(write_scenario, tmp_path):
    fc = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "properties": {"height": "12 m"},
                "geometry": {
                    "type": "Polygon",
                    "coordinates": [_square(LON0 + 1e-4, LAT0 + 1e-4, 1e-4)],
                },
            }
        ],
    }
    (tmp_path / "b.geojson").write_text(json.dumps(fc))
    s = load_scenario(write_scenario(_geo_toml("ft", "[600.0, 600.0]")))
    assert s.buildings[1].height_m == 12.0
    np.testing.assert_allclose(s.area_max, [600 * paper.FT_M] * 2)


def test_geojson_holes_multipolygons_and_levels(tmp_path, write_scenario):
    outer = _square(LON0 + 2e-4, LAT0 + 2e-4, 4e-4)
    hole = _square(LON0 + 3e-4, LAT0 + 3e-4, 2e-4)[::-1]
    fc = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "id": 42,
                "properties": {"building:levels": 3},
                "geometry": {"type": "Polygon", "coordinates": [outer, hole]},
            },
            {
                "type": "Feature",
                "properties": {"height": 5, "name": "pair", "roof": "gabled"},
                "geometry": {
                    "type": "MultiPolygon",
                    "coordinates": [
                        [_square(LON0 + 8e-4, LAT0 + 1e-4, 1e-4)],
                        [_square(LON0 + 1.0e-3, LAT0 + 1e-4, 1e-4)],
                    ],
                },
            },
        ],
    }
    (tmp_path / "b.geojson").write_text(json.dumps(fc))
    s = load_scenario(write_scenario(_geo_toml() + "[fugitive]\nbuilding = 3\n"))
    assert len(s.buildings) == 4 and s.fugitive.building == 3
    court = s.buildings[1]
    assert court.height_m == 9.0 and court.name == "42" and len(court.holes) == 1
    assert court.area_m2 == pytest.approx(0.75 * abs(_shoelace(court.footprint)), rel=1e-3)
    assert [b.name for b in s.buildings[2:]] == ["pair #0", "pair #1"]
    world = build_world(s)
    hole_centre = court.holes[0].mean(axis=0)
    assert world.building_at(hole_centre) == -1
    assert world.surface_height(hole_centre) == 0.0


def _shoelace(p):
    x, y = p[:, 0], p[:, 1]
    return 0.5 * (np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


# --------------------------------------------------------------- built-ins


@pytest.mark.parametrize("name", builtin_scenarios())
def test_each_builtin_loads_and_builds(name):
    s = load_scenario(name)
    assert s.name == name and s.path is not None and s.path.name == f"{name}.toml"
    assert s.buildings and s.aircraft
    w = build_world(s)
    assert w.dsm.shape == w.grid.shape == w.building_id.shape
    owners = set(np.unique(w.building_id).tolist())
    assert -1 in owners and owners <= {-1, *range(len(s.buildings))}
    # Every building owns truth cells, unless it lies under a taller footprint (where
    # overlapping footprints meet the taller one wins: osm-helsinki-city's cathedral
    # covers five small ones that OpenStreetMap maps on its platform).
    for i, b in enumerate(s.buildings):
        if i not in owners:
            mine = Polygon(b.footprint)
            assert any(o.height_m > b.height_m and Polygon(o.footprint).intersection(mine).area
                       > 0.9 * mine.area for o in s.buildings), (name, i)  # fmt: skip
    # Aircraft start outside the area, above the surface.
    for a in s.aircraft:
        assert np.any(a.position[:2] < s.area_min) or np.any(a.position[:2] > s.area_max)
        assert a.position[2] > w.surface_height(a.position[:2]) + 10


def test_builtin_listing_and_descriptions():
    names = builtin_scenarios()
    assert names == sorted(names) and {"mckenna", "tiny", "geojson-demo"} <= set(names)
    desc = builtin_descriptions()
    assert set(desc) == set(names)
    assert all(d and "\n" not in d for d in desc.values())


def test_geojson_demo_uses_every_geojson_feature():
    s = load_scenario("geojson-demo")
    sources = [b.source for b in s.buildings]
    assert sources[0] == "rectangle" and sources[1:] == ["geojson"] * 5
    assert s.buildings[s.fugitive.building].name == "courtyard block"
    assert len(s.buildings[1].holes) == 1
    assert s.buildings[1].height_m == 9.0  # building:levels = 3
    assert s.buildings[5].height_m == 6.0  # building:levels = "2"


def test_loading_is_deterministic_and_compares_by_value():
    a, b = load_scenario("mckenna"), load_scenario("mckenna")
    assert a == b and a is not b
    assert a != load_scenario("tiny")


def test_scenario_from_dict_matches_toml():
    d = {
        "area": {"min": [0, 0], "max": [40, 40]},
        "vegetation": [{"center": [5, 5], "radius": 1, "height": 2}],
    }
    text = "[area]\nmin = [0, 0]\nmax = [40, 40]\n"
    text += "[[vegetation]]\ncenter = [5, 5]\nradius = 1\nheight = 2\n"
    assert scenario_from_dict(d, filename="x.toml") == parse_scenario(text, filename="x.toml")


# ------------------------------------------------- data model construction


def test_building_orientation_is_normalised():
    cw = Building(footprint=[[0, 0], [0, 5], [5, 5], [5, 0], [0, 0]], height_m=3)
    assert len(cw.footprint) == 4 and _shoelace(cw.footprint) > 0
    holed = Building(
        footprint=[[0, 0], [9, 0], [9, 9], [0, 9]],
        holes=([[3, 3], [6, 3], [6, 6], [3, 6]],),
        height_m=3,
    )
    assert _shoelace(holed.holes[0]) < 0
    assert holed.area_m2 == 81 - 9
    with pytest.raises(ValueError):
        holed.footprint[0, 0] = 1.0  # frozen means frozen


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"footprint": [[0, 0], [1, 1], [1, 0], [0, 1]], "height_m": 3}, "simple polygon"),
        ({"footprint": [[0, 0], [1, 0], [1, 1]], "height_m": 0}, "height_m"),
        ({"footprint": [[0, 0], [1, 0], [1, 1]], "height_m": 3, "source": "osm"}, "source"),
        ({"footprint": [[0, 0], [1, 0], [1, 1]], "height_m": 3, "heading_rad": 0.1}, "rectangles"),
        ({"footprint": [[0, 0, 0], [1, 0, 0], [1, 1, 0]], "height_m": 3}, "shape"),
        ({"footprint": [[0, 0], [1, 0], [1, np.nan]], "height_m": 3}, "finite"),
    ],
)
def test_building_rejects_impossible_values(kwargs, match):
    with pytest.raises(ParameterError, match=match) as err:
        Building(**kwargs)
    assert str(err.value).startswith("Building.")


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: Vegetation([0, 0], -1, 2), "radius_m"),
        (lambda: AircraftStart([0, 0, 0], 0.0, "sonar"), "sensor"),
        (lambda: AircraftStart([0, 0], 0.0), "position"),
        (lambda: FugitiveSpec(building=-2), "building"),
        (lambda: FugitiveSpec(building=True), "building"),
        (lambda: FugitiveSpec(radius_m=0), "radius_m"),
        (lambda: Scenario(name="s", area_min=[5, 0], area_max=[5, 9]), "min < max"),
        (lambda: Scenario(name="s", area_min=[0, 0], area_max=[9, 9], margin_m=-1), "margin_m"),
        (
            lambda: Scenario(
                name="s",
                area_min=[0, 0],
                area_max=[9, 9],
                margin_m=1,
                buildings=(Building.rectangle([20, 0], [4, 4], 0.0, height_m=3),),
            ),
            "leaves the world",
        ),
        (
            lambda: Scenario(name="s", area_min=[0, 0], area_max=[9, 9], fugitive=FugitiveSpec(0)),
            "fugitive.building",
        ),
    ],
)
def test_records_validate_at_construction(make, match):
    with pytest.raises(ParameterError, match=match) as err:
        make()
    assert "\n" not in str(err.value)


def test_record_messages_name_the_record_and_field():
    with pytest.raises(ParameterError) as err:
        Vegetation([0, 0], -1, 2)
    assert str(err.value) == "Vegetation.radius_m: expected a positive number, got -1.0"
    with pytest.raises(ParameterError, match=r"^AircraftStart\.heading_rad: expected a finite"):
        AircraftStart([0, 0, 0], math.inf)
    with pytest.raises(ParameterError, match=r"^Scenario\.ground_m: expected a finite number"):
        Scenario(name="s", area_min=[0, 0], area_max=[9, 9], ground_m="low")


def test_numpy_scalars_are_stored_as_python_floats():
    v = Vegetation(np.zeros(2), np.float32(1.5), np.int64(2))
    assert type(v.radius_m) is float and (v.radius_m, v.height_m) == (1.5, 2.0)
    s = Scenario(name="s", area_min=[0, 0], area_max=[9, 9], margin_m=np.int64(3))
    assert type(s.margin_m) is float and s.world_min.tolist() == [-3.0, -3.0]
