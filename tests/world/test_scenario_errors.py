"""Every mistake in a scenario file gives a one-line message naming file and field."""

from __future__ import annotations

import json

import pytest

from swarmsearch.world import ScenarioError, load_scenario

AREA = """
[area]
min = [0.0, 0.0]
max = [100.0, 100.0]
[terrain]
margin = 20.0
"""
# The world is [-20, -20]..[120, 120] m.

GEO_AREA = """
buildings_geojson = "blocks.geojson"
[area]
lonlat_min = [8.5, 47.3]
size = [100.0, 100.0]
[terrain]
margin = 20.0
"""

HOUSE = """
[[buildings]]
center = [50.0, 50.0]
size = [10.0, 8.0]
height = 4.0
"""


def test_the_example_message_exactly(scenario_error):
    text = (
        AREA + HOUSE * 2 + "[[buildings]]\ncenter = [10.0, 10.0]\nsize = [4.0, 4.0]\nheight = -3\n"
    )
    msg = scenario_error(text)
    assert msg == "village.toml: buildings[2].height: expected a positive number, got -3"


CASES = [
    # (id, toml text, field path that must appear, other fragment that must appear)
    ("toml-syntax", 'name = "x"\n[area\nmin = [0, 0]\n', "invalid TOML", "line 2"),
    ("toml-syntax-value", AREA + "[[buildings]]\nheight = \n", "invalid TOML", "line 8"),
    ("missing-area", 'name = "x"\n', "area", "missing required field"),
    ("missing-area-max", "[area]\nmin = [0, 0]\n", "area.max", "missing required field"),
    (
        "missing-height",
        AREA + "[[buildings]]\ncenter = [5, 5]\nsize = [2, 2]\n",
        "buildings[0].height",
        "missing required field",
    ),
    (
        "missing-shape",
        AREA + "[[buildings]]\nheight = 5\n",
        "buildings[0]",
        "center and size (a rectangle) or footprint",
    ),
    (
        "missing-size",
        AREA + "[[buildings]]\ncenter = [5, 5]\nheight = 5\n",
        "buildings[0].size",
        "missing required field",
    ),
    (
        "missing-veg-radius",
        AREA + "[[vegetation]]\ncenter = [5, 5]\nheight = 1\n",
        "vegetation[0].radius",
        "missing required field",
    ),
    ("missing-start", AREA + "[[aircraft]]\nheading_deg = 0\n", "aircraft[0].start", "missing"),
    (
        "type-resolution",
        '[area]\nmin = [0, 0]\nmax = [9, 9]\n[terrain]\nresolution = "fine"\n',
        "terrain.resolution",
        'expected a positive number, got "fine"',
    ),
    (
        "type-area-min",
        "[area]\nmin = [0, 0, 0]\nmax = [9, 9]\n",
        "area.min",
        "expected a list of 2 numbers [x, y], got [0, 0, 0]",
    ),
    (
        "type-buildings-table",
        AREA + "[buildings]\ncenter = [5, 5]\n",
        "buildings",
        "expected an array of tables ([[buildings]] blocks), got a table",
    ),
    ("type-name", "name = 3\n" + AREA, "name", "expected a string, got 3"),
    (
        "type-heading",
        AREA + HOUSE + 'heading_deg = "north"\n',
        "buildings[0].heading_deg",
        'expected a number, got "north"',
    ),
    ("type-bool", AREA + HOUSE.replace("4.0", "true"), "buildings[0].height", "got true"),
    ("type-nan", AREA + HOUSE.replace("4.0", "nan"), "buildings[0].height", "got nan"),
    ("type-inf", AREA + HOUSE.replace("4.0", "inf"), "buildings[0].height", "got inf"),
    (
        "heading-inf",
        AREA + HOUSE + "heading_deg = -inf\n",
        "buildings[0].heading_deg",
        "expected a number, got -inf",
    ),
    ("ground-nan", AREA + "ground = nan\n", "terrain.ground", "expected a number, got nan"),
    (
        "start-inf",
        AREA + "[[aircraft]]\nstart = [0, inf, 20]\n",
        "aircraft[0].start",
        "expected a list of 3 numbers [x, y, z], got [0, inf, 20]",
    ),
    ("type-area", 'area = "big"\n', "area", 'expected a table [area], got "big"'),
    ("type-network", 'network = "wifi"\n' + AREA, "network", "expected a table"),
    ("units", 'units = "yards"\n' + AREA, "units", 'expected "m" or "ft", got "yards"'),
    ("unknown-top", "buildigns = 3\n" + AREA, "buildigns", "did you mean 'buildings'"),
    (
        "unknown-building-key",
        AREA + HOUSE + "heigth = 3\n",
        "buildings[0].heigth",
        "unknown key (did you mean 'height'?",
    ),
    ("unknown-terrain-key", AREA + "res = 1\n", "terrain.res", "unknown key"),
    (
        "unknown-area-key",
        "[area]\nmin = [0, 0]\nmax = [9, 9]\nmid = 3\n",
        "area.mid",
        "unknown key",
    ),
    (
        "unknown-fugitive-key",
        AREA + "[fugitive]\nbuilding_id = 0\n",
        "fugitive.building_id",
        "unknown",
    ),
    (
        "unknown-aircraft-key",
        AREA + "[[aircraft]]\nstart = [0, 0, 9]\nspeed = 3\n",
        "aircraft[0].speed",
        "unknown",
    ),
    ("min-max", "[area]\nmin = [0, 50]\nmax = [100, 50]\n", "area", "expected min < max"),
    (
        "rect-outside",
        AREA + "[[buildings]]\ncenter = [118, 50]\nsize = [10, 4]\nheight = 3\n",
        "buildings[0]",
        "expected every corner inside the world [-20, -20]..[120, 120] m (area + margin), "
        "got a corner at [123, 48]",
    ),
    (
        "polygon-outside",
        AREA + "[[buildings]]\nfootprint = [[0, 0], [10, 0], [130, 10], [0, 10]]\nheight = 3\n",
        "buildings[0].footprint[2]",
        "got [130, 10]",
    ),
    (
        "veg-outside",
        AREA + "[[vegetation]]\ncenter = [-19, 50]\nradius = 2\nheight = 1\n",
        "vegetation[0].center",
        "expected the crown inside the world",
    ),
    (
        "self-intersecting",
        AREA + "[[buildings]]\nfootprint = [[0, 0], [10, 10], [10, 0], [0, 10]]\nheight = 3\n",
        "buildings[0].footprint",
        "expected a simple polygon, got edges 0 and 2 cross near (5, 5)",
    ),
    (
        "collinear",
        AREA + "[[buildings]]\nfootprint = [[0, 0], [5, 0], [10, 0]]\nheight = 3\n",
        "buildings[0].footprint",
        "zero area",
    ),
    (
        "repeated-vertices",
        AREA + "[[buildings]]\nfootprint = [[0, 0], [5, 0], [5, 0], [0, 0]]\nheight = 3\n",
        "buildings[0].footprint",
        "2 distinct vertices",
    ),
    (
        "spike",
        AREA + "[[buildings]]\nfootprint = [[0, 0], [10, 0], [5, 0], [5, 5]]\nheight = 3\n",
        "buildings[0].footprint",
        "spike",
    ),
    (
        "footprint-too-short",
        AREA + "[[buildings]]\nfootprint = [[0, 0], [5, 0]]\nheight = 3\n",
        "buildings[0].footprint",
        "at least 3 points",
    ),
    (
        "footprint-and-center",
        AREA + "[[buildings]]\nfootprint = [[0, 0], [5, 0], [5, 5]]\ncenter = [1, 1]\nheight = 3\n",
        "buildings[0]",
        "got both",
    ),
    (
        "size-zero",
        AREA + HOUSE.replace("[10.0, 8.0]", "[0.0, 8.0]"),
        "buildings[0].size",
        "positive",
    ),
    (
        "veg-radius-zero",
        AREA + "[[vegetation]]\ncenter = [5, 5]\nradius = 0\nheight = 1\n",
        "vegetation[0].radius",
        "expected a positive number, got 0",
    ),
    (
        "veg-height-negative",
        AREA + "[[vegetation]]\ncenter = [5, 5]\nradius = 1\nheight = -1.5\n",
        "vegetation[0].height",
        "expected a positive number, got -1.5",
    ),
    ("resolution-negative", AREA + "resolution = -0.5\n", "terrain.resolution", "got -0.5"),
    (
        "margin-negative",
        AREA.replace("20.0", "-1"),
        "terrain.margin",
        "non-negative number, got -1",
    ),
    ("too-many-cells", AREA + "resolution = 0.01\n", "terrain.resolution", "at most"),
    # A truth coarser than the map: a 500 m cell was the whole town as one cell, and flew.
    ("too-coarse", AREA + "resolution = 500\n", "terrain.resolution", "at most 3.048 m"),
    # Found by the fuzz test: an area of 1e308 m overflowed the cell count (OverflowError),
    # a NUL in a path was the operating system's ValueError, units = [] a TypeError.
    (
        "huge-area",
        AREA.replace("100.0, 100.0", "1e308, 100.0"),
        "terrain.resolution",
        "cells, got inf",
    ),
    (
        "nul-path",
        'buildings_geojson = "a\\u0000b"\n' + AREA,
        "buildings_geojson",
        "expected a string",
    ),
    ("units-list", "units = []\n" + AREA, "units", 'expected "m" or "ft", got []'),
    ("fugitive-radius", AREA + "[fugitive]\nradius = 0\n", "fugitive.radius", "positive"),
    (
        "fugitive-index",
        AREA + HOUSE + "[fugitive]\nbuilding = 1\n",
        "fugitive.building",
        'expected "none" or a building index 0..0',
    ),
    (
        "fugitive-negative",
        AREA + HOUSE + "[fugitive]\nbuilding = -1\n",
        "fugitive.building",
        "got -1",
    ),
    (
        "fugitive-no-buildings",
        AREA + "[fugitive]\nbuilding = 0\n",
        "fugitive.building",
        "the scenario has no buildings",
    ),
    (
        "fugitive-word",
        AREA + HOUSE + '[fugitive]\nbuilding = "nobody"\n',
        "fugitive.building",
        '"nobody"',
    ),
    (
        "fugitive-float",
        AREA + HOUSE + "[fugitive]\nbuilding = 0.0\n",
        "fugitive.building",
        "got 0.0",
    ),
    (
        "sensor",
        AREA + '[[aircraft]]\nstart = [0, 0, 20]\nsensor = "radar"\n',
        "aircraft[0].sensor",
        'expected "laser" or "camera" or "laser+camera", got "radar"',
    ),
    (
        "aircraft-underground",
        AREA + "ground = 5.0\n[[aircraft]]\nstart = [0, 0, 2]\n",
        "aircraft[0].start",
        "at or above the ground",
    ),
    (
        "lonlat-without-size",
        "[area]\nlonlat_min = [8.5, 47.3]\n",
        "area.size",
        "missing required field",
    ),
    (
        "size-without-lonlat",
        "[area]\nsize = [10, 10]\n",
        "area.lonlat_min",
        "missing required field",
    ),
    (
        "min-max-and-size",
        "[area]\nmin = [0, 0]\nmax = [9, 9]\nsize = [9, 9]\n",
        "area",
        "expected either min and max, or lonlat_min and size, got both",
    ),
    (
        "lonlat-and-min",
        "[area]\nlonlat_min = [8.5, 47.3]\nsize = [9, 9]\nmin = [0, 0]\n",
        "area",
        "got both",
    ),
    (
        "lonlat-range",
        "[area]\nlonlat_min = [200, 47.3]\nsize = [9, 9]\n",
        "area.lonlat_min",
        "|lon| <= 180",
    ),
    (
        "geojson-needs-lonlat",
        'buildings_geojson = "b.geojson"\n' + AREA,
        "buildings_geojson",
        "lonlat_min",
    ),
    ("geojson-type", "buildings_geojson = 3\n" + AREA, "buildings_geojson", "expected a string"),
    ("description", 'description = """two\nlines"""\n' + AREA, "description", "one-line"),
]


@pytest.mark.parametrize(
    ("text", "field", "fragment"), [c[1:] for c in CASES], ids=[c[0] for c in CASES]
)
def test_error_names_file_field_and_problem(scenario_error, text, field, fragment):
    msg = scenario_error(text)
    assert f"village.toml: {field}" in msg
    assert fragment in msg


def test_feet_file_reports_feet(scenario_error):
    text = 'units = "ft"\n[area]\nmin = [0, 0]\nmax = [100, 100]\n[terrain]\nmargin = 10\n'
    text += "[[buildings]]\ncenter = [105, 50]\nsize = [20, 10]\nheight = 10\n"
    msg = scenario_error(text)
    assert "[-10, -10]..[110, 110] ft" in msg


def test_feet_file_reports_the_coarsest_cell_in_feet(scenario_error):
    text = 'units = "ft"\n[area]\nmin = [0, 0]\nmax = [100, 100]\n[terrain]\nresolution = 11\n'
    msg = scenario_error(text)
    assert "terrain.resolution: expected a truth cell of at most 10 ft" in msg, msg
    assert msg.endswith("got 11"), msg


def test_scenario_in_code_refuses_a_truth_coarser_than_the_map():
    import numpy as np

    from swarmsearch.world.scenario import Scenario

    corners = {"area_min": np.zeros(2), "area_max": np.array([50.0, 40.0])}
    assert Scenario(name="at-limit", resolution_m=3.048, **corners).resolution_m == 3.048
    with pytest.raises(ValueError, match=r"resolution: expected a truth cell of at most 3\.048"):
        Scenario(name="coarse", resolution_m=3.1, **corners)


def test_error_is_a_value_error(write_scenario):
    path = write_scenario("units = 'yards'\n" + AREA)
    with pytest.raises(ValueError, match="units"):
        load_scenario(path)


def test_missing_scenario_file(tmp_path):
    with pytest.raises(ScenarioError) as info:
        load_scenario(tmp_path / "nowhere.toml")
    assert str(info.value) == "nowhere.toml: cannot read the scenario file: no such file"


def test_unknown_builtin_name_lists_the_builtins():
    with pytest.raises(ScenarioError) as info:
        load_scenario("mckena")
    msg = str(info.value)
    assert msg.startswith("mckena: unknown scenario") and "mckenna" in msg and "\n" not in msg


def test_not_utf8(tmp_path):
    p = tmp_path / "bin.toml"
    p.write_bytes(b'name = "\xff\xfe"\n')
    with pytest.raises(ScenarioError, match=r"^bin\.toml: expected UTF-8"):
        load_scenario(p)


# ---------------------------------------------------------------- GeoJSON errors


def _square(lon, lat, d=1e-4):
    return [[[lon, lat], [lon + d, lat], [lon + d, lat + d], [lon, lat + d], [lon, lat]]]


def _feature(geometry, **props):
    return {"type": "Feature", "properties": props, "geometry": geometry}


GOOD_POLY = {"type": "Polygon", "coordinates": _square(8.5001, 47.3001)}

GEO_CASES = [
    ("not-an-object", [1, 2], "", "expected a GeoJSON FeatureCollection object, got an array"),
    (
        "not-a-collection",
        {"type": "Feature"},
        "type",
        'expected "FeatureCollection", got "Feature"',
    ),
    ("no-features", {"type": "FeatureCollection"}, "features", "expected an array of features"),
    (
        "not-a-feature",
        {"type": "FeatureCollection", "features": [{"type": "Point"}]},
        "features[0].type",
        'expected "Feature", got "Point"',
    ),
    (
        "point-geometry",
        {
            "type": "FeatureCollection",
            "features": [
                _feature(GOOD_POLY, height=5),
                _feature({"type": "Point", "coordinates": [8.5, 47.3]}, height=5),
            ],
        },
        "features[1].geometry.type",
        'expected "Polygon" or "MultiPolygon", got "Point"',
    ),
    (
        "null-geometry",
        {"type": "FeatureCollection", "features": [_feature(None, height=5)]},
        "features[0].geometry.type",
        "got null",
    ),
    (
        "no-height",
        {"type": "FeatureCollection", "features": [_feature(GOOD_POLY, name="x")]},
        "features[0].properties",
        'expected a "height" (metres) or "building:levels" property, got neither',
    ),
    (
        "bad-height",
        {"type": "FeatureCollection", "features": [_feature(GOOD_POLY, height="tall")]},
        "features[0].properties.height",
        'expected a positive number, got "tall"',
    ),
    (
        "bad-levels",
        {"type": "FeatureCollection", "features": [_feature(GOOD_POLY, **{"building:levels": 0})]},
        "features[0].properties.building:levels",
        "got 0",
    ),
    (
        "bad-ring",
        {
            "type": "FeatureCollection",
            "features": [_feature({"type": "Polygon", "coordinates": [[1, 2]]}, height=3)],
        },
        "features[0].geometry.coordinates[0]",
        "expected a ring",
    ),
    (
        "bowtie",
        {
            "type": "FeatureCollection",
            "features": [
                _feature(
                    {
                        "type": "Polygon",
                        "coordinates": [
                            [
                                [8.5001, 47.3001],
                                [8.5002, 47.3002],
                                [8.5002, 47.3001],
                                [8.5001, 47.3002],
                                [8.5001, 47.3001],
                            ]
                        ],
                    },
                    height=3,
                )
            ],
        },
        "features[0].geometry.coordinates[0]",
        "cross",
    ),
    (
        "hole-outside",
        {
            "type": "FeatureCollection",
            "features": [
                _feature(
                    {
                        "type": "Polygon",
                        "coordinates": _square(8.5001, 47.3001) + _square(8.5004, 47.3004, 5e-5),
                    },
                    height=3,
                )
            ],
        },
        "features[0].geometry.coordinates[1]",
        "expected a hole inside the outer ring",
    ),
    (
        "multipolygon-part",
        {
            "type": "FeatureCollection",
            "features": [
                _feature(
                    {
                        "type": "MultiPolygon",
                        "coordinates": [_square(8.5001, 47.3001), [[[8.5, 47.3]]]],
                    },
                    height=3,
                )
            ],
        },
        "features[0].geometry.coordinates[1][0]",
        "simple polygon",
    ),
    (
        "outside-world",
        {
            "type": "FeatureCollection",
            "features": [
                _feature({"type": "Polygon", "coordinates": _square(8.51, 47.3001)}, height=3)
            ],
        },
        "features[0]",
        "expected a footprint inside the world",
    ),
    (
        "latitude-range",
        {
            "type": "FeatureCollection",
            "features": [
                _feature({"type": "Polygon", "coordinates": _square(8.5, 95.0)}, height=3)
            ],
        },
        "features[0].geometry.coordinates[0][0]",
        "|lat| <= 90",
    ),
]


@pytest.mark.parametrize(
    ("doc", "field", "fragment"), [c[1:] for c in GEO_CASES], ids=[c[0] for c in GEO_CASES]
)
def test_geojson_error_names_geojson_file_and_field(scenario_error, tmp_path, doc, field, fragment):
    (tmp_path / "blocks.geojson").write_text(json.dumps(doc))
    msg = scenario_error(GEO_AREA, expect_file="blocks.geojson")
    assert f"blocks.geojson: {field}" in msg
    assert fragment in msg


def test_geojson_bad_json_gives_line(scenario_error, tmp_path):
    (tmp_path / "blocks.geojson").write_text('{"type": "FeatureCollection",\n "features": [}\n')
    msg = scenario_error(GEO_AREA, expect_file="blocks.geojson")
    assert "invalid JSON" in msg and "line 2" in msg


def test_geojson_missing_file_is_the_toml_field(scenario_error):
    msg = scenario_error(GEO_AREA)
    assert msg.startswith("village.toml: buildings_geojson: cannot read")
    assert "blocks.geojson" in msg and "No such file" in msg


def test_scenario_error_fields():
    e = ScenarioError("a.toml", "x.y", "expected\nsomething,  got  that")
    assert (e.filename, e.field) == ("a.toml", "x.y")
    assert str(e) == "a.toml: x.y: expected something, got that"
    assert str(ScenarioError("a.toml", "", "bad")) == "a.toml: bad"


def test_feet_file_reports_crossings_in_feet(scenario_error):
    text = 'units = "ft"\n[area]\nmin = [0, 0]\nmax = [100, 100]\n'
    text += "[[buildings]]\nfootprint = [[0, 0], [10, 10], [10, 0], [0, 10]]\nheight = 10\n"
    assert "cross near (5, 5)" in scenario_error(text)
