"""The real-footprint towns (OpenStreetMap, docs/real-towns.md) and their converter."""

from __future__ import annotations

import doctest
import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import Polygon, box

from swarmsearch.world import build_world, load_scenario

ROOT = Path(__file__).resolve().parents[2]
BUILTIN = ROOT / "src" / "swarmsearch" / "world" / "builtin"
TOWNS = ("osm-marttila", "osm-ristinkallio", "osm-helsinki", "osm-suurniitty")
FIXTURE = ROOT / "tests" / "data" / "osm" / "tiny.osm"
FIXTURE_BBOX = (24.8999, 60.0999, 24.9020, 60.1008)


@pytest.fixture(scope="module")
def osm2gj():
    """tools/osm_to_geojson.py as a module (it is a script, not part of the package)."""
    path = ROOT / "tools" / "osm_to_geojson.py"
    spec = importlib.util.spec_from_file_location("osm_to_geojson", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    yield mod
    sys.modules.pop(spec.name, None)


@pytest.mark.parametrize("name", TOWNS)
def test_town_loads_with_real_footprints_inside_its_area(name):
    s = load_scenario(name)
    assert 8 <= len(s.buildings) <= 30
    assert all(b.source == "geojson" and b.name.startswith("way/") for b in s.buildings)
    size = s.area_max - s.area_min
    assert np.allclose(size, [150.0, 160.0], atol=1.0)
    area = box(*s.area_min, *s.area_max)
    for b in s.buildings:
        poly = Polygon(b.footprint)
        assert poly.is_valid and area.contains(poly)
        # Every height is one of the stated rules: a tag, storeys x 3.5 m or a default.
        assert b.height_m >= 3.5
    w = build_world(s)
    assert set(np.unique(w.building_id)) == {-1, *range(len(s.buildings))}


@pytest.mark.parametrize("name", TOWNS)
def test_town_files_carry_the_odbl_attribution_and_source(name):
    fc = json.loads((BUILTIN / f"{name}.geojson").read_text())
    assert "OpenStreetMap contributors" in fc["attribution"] and "ODbL" in fc["attribution"]
    assert "pyrosm" in fc["source"]
    assert all(f["properties"]["height_source"] in {"height", "building:levels", "default"}
               for f in fc["features"])  # fmt: skip
    toml = (BUILTIN / f"{name}.toml").read_text()
    assert "OpenStreetMap contributors" in toml and "ODbL" in toml
    assert (BUILTIN / f"{name}.geojson").stat().st_size < 100_000


def test_converter_doctests(osm2gj):
    assert doctest.testmod(osm2gj).failed == 0


def test_converter_keeps_whole_closed_buildings_in_the_box(osm2gj):
    ways, places = osm2gj.read_osm(FIXTURE)
    # building=no, the open way, the landuse and the way with a missing node are gone.
    assert sorted(w[0] for w in ways) == [100, 101, 102, 103]
    assert places == [("Testikylä", 24.901, 60.1008)]
    fc = osm2gj.feature_collection(ways, FIXTURE_BBOX, "fixture")
    feats = {f["id"]: f for f in fc["features"]}
    assert sorted(feats) == ["way/100", "way/101", "way/102"]  # 103 crosses the east edge
    p = {k: (f["properties"]["height"], f["properties"]["height_source"]) for k, f in feats.items()}
    assert p == {"way/100": (12.0, "height"), "way/101": (3.5, "building:levels"),
                 "way/102": (3.5, "default")}  # fmt: skip
    for f in feats.values():  # RFC 7946: exterior rings counterclockwise, closed
        ring = f["geometry"]["coordinates"][0]
        assert ring[0] == ring[-1] and osm2gj._signed_area(ring) > 0
    assert feats["way/100"]["properties"]["name"] == "block"


def test_converter_output_is_a_scenario_that_builds(osm2gj, tmp_path, capsys):
    osm2gj.main([str(FIXTURE), "--bbox", *map(str, FIXTURE_BBOX), "--name", "tiny-osm",
                 "--out", str(tmp_path)])  # fmt: skip
    assert "3 buildings near Testikylä" in capsys.readouterr().out
    s = load_scenario(tmp_path / "tiny-osm.toml")
    assert [b.height_m for b in s.buildings] == [12.0, 3.5, 3.5]
    assert np.allclose(s.area_max - s.area_min, osm2gj.size_m(FIXTURE_BBOX), atol=0.1)
    block = Polygon(s.buildings[0].footprint)
    assert block.area == pytest.approx(123.0, rel=0.05)  # 0.0002 deg x 0.0001 deg at 60.1 N
    build_world(s)


def test_converter_reads_pbf_with_pyosmium(osm2gj, tmp_path):
    osmium = pytest.importorskip("osmium")  # the `osm` extra
    path = tmp_path / "t.osm.pbf"
    w = osmium.SimpleWriter(str(path))
    node = osmium.osm.mutable.Node
    corners = [(1, 24.9, 60.1), (2, 24.9002, 60.1), (3, 24.9002, 60.1001), (4, 24.9, 60.1001)]
    for i, lon, lat in corners:
        w.add_node(node(id=i, location=osmium.osm.Location(lon, lat), tags={}))
    place = {"place": "hamlet", "name": "P"}
    w.add_node(node(id=9, location=osmium.osm.Location(24.9001, 60.1003), tags=place))
    way = osmium.osm.mutable.Way
    w.add_way(way(id=100, nodes=[1, 2, 3, 4, 1], tags={"building": "yes", "building:levels": "2"}))
    w.add_way(way(id=101, nodes=[1, 2, 3, 1], tags={"highway": "service"}))
    w.add_way(way(id=102, nodes=[1, 2, 77, 1], tags={"building": "yes"}))  # node 77 absent
    w.close()
    ways, places = osm2gj.read_osm(path)
    assert [(wid, tags["building:levels"], len(pts)) for wid, tags, pts in ways] == [(100, "2", 5)]
    assert places == [("P", 24.9001, 60.1003)]
    fc = osm2gj.feature_collection(ways, (24.89, 60.09, 24.91, 60.11), "t")
    assert fc["features"][0]["properties"]["height"] == 7.0


def test_the_helsinki_square_kilometre_holds_300_real_buildings():
    # Issue 13's city with real footprints: the extract's south-west kilometre.
    s = load_scenario("osm-helsinki-city")
    assert len(s.buildings) == 300
    assert all(b.source == "geojson" for b in s.buildings)  # named ones keep their names
    assert np.allclose(s.area_max - s.area_min, [1002.8, 1008.1], atol=0.01)
    area = box(*s.area_min, *s.area_max)
    assert all(area.contains(Polygon(b.footprint)) for b in s.buildings)
    heights = np.array([b.height_m for b in s.buildings])
    assert heights.min() >= 3.5 and (heights > 22.86).sum() == 19  # as its TOML says
    fc = json.loads((BUILTIN / "osm-helsinki-city.geojson").read_text())
    assert "OpenStreetMap contributors" in fc["attribution"] and "pyrosm" in fc["source"]
    assert "ODbL" in (BUILTIN / "osm-helsinki-city.toml").read_text()
    assert (BUILTIN / "osm-helsinki-city.geojson").stat().st_size < 200_000
    w = build_world(s)
    # Touching footprints each keep their own cells; five lie inside the cathedral's
    # taller footprint (OSM maps its platform too), where the taller building wins.
    hidden = {253, 254, 255, 256, 257}
    assert set(np.unique(w.building_id)) == {-1, *range(300)} - hidden
    cathedral = next(i for i, b in enumerate(s.buildings) if b.name == "Helsingin tuomiokirkko")
    assert all(Polygon(s.buildings[cathedral].footprint).contains(Polygon(s.buildings[i].footprint))
               for i in hidden - {253})  # fmt: skip
