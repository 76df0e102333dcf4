"""GeoTIFF elevation rasters: the tiny town, on a hill, written in UTM and read back."""

import json
import math
import time
from dataclasses import replace

import numpy as np
import pymap3d
import pyproj
import pytest
import rasterio
import shapely
from affine import Affine

from swarmsearch.cli.main import main
from swarmsearch.errors import InputError, ParameterError
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec
from swarmsearch.sim.stop import Outcome
from swarmsearch.world import build_world, load_scenario
from swarmsearch.world.elevation import low_envelope, read_raster
from swarmsearch.world.polygons import as_polygon
from swarmsearch.world.raster import footprint_mask

LONLAT = (-84.4, 33.776)  # the area's south-west corner: UTM zone 16N
UTM = "EPSG:32616"
BASE_M = 100.0  # the town's ground above the datum: heights are absolute
HILL_M, HILL_SIGMA_M, HILL_XY = 5.0, 15.0, (30.0, 25.0)
PIXEL_M = 0.5
TINY = load_scenario("tiny")


def ground_enu(xy):
    """The known ground: BASE_M plus a smooth bump of HILL_M, metres."""
    d2 = np.sum((np.asarray(xy) - HILL_XY) ** 2, axis=-1)
    return BASE_M + HILL_M * np.exp(-0.5 * d2 / HILL_SIGMA_M**2)


def surface_enu(xy):
    """The tiny town on the hill at world points (..., 2): roofs parallel to the ground."""
    xy = np.asarray(xy, dtype=float)
    above = np.zeros(xy.shape[:-1])
    for b in TINY.buildings:
        inside = footprint_mask(b.footprint, b.holes, xy, PIXEL_M)
        above = np.where(inside, np.maximum(above, b.height_m), above)
    for v in TINY.vegetation:
        d2 = np.sum((xy - v.center) ** 2, axis=-1) / v.radius_m**2
        above = np.maximum(above, np.where(d2 < 1, v.height_m * np.sqrt(np.clip(1 - d2, 0, 1)), 0))
    return ground_enu(xy) + above


def write_tif(path, fn, *, crs=UTM, nodata=None, mask=None, extent_m=(-80.0, 140.0)):
    """A north-up UTM GeoTIFF of ``fn`` (ENU world points -> height) over the ENU box."""
    to_utm = pyproj.Transformer.from_crs("EPSG:4326", UTM, always_xy=True)
    to_ll = pyproj.Transformer.from_crs(UTM, "EPSG:4326", always_xy=True)
    lo, hi = extent_m
    lat, lon, _ = pymap3d.enu2geodetic(
        np.array([lo, hi, lo, hi]), np.array([lo, lo, hi, hi]), 0, LONLAT[1], LONLAT[0], 0
    )
    ex, ny = to_utm.transform(lon, lat)
    west, north = math.floor(min(ex)), math.ceil(max(ny))
    cols = int(math.ceil((max(ex) - west) / PIXEL_M))
    rows = int(math.ceil((north - min(ny)) / PIXEL_M))
    e = west + (np.arange(cols) + 0.5) * PIXEL_M
    n = north - (np.arange(rows) + 0.5) * PIXEL_M
    ee, nn = np.meshgrid(e, n)
    plon, plat = to_ll.transform(ee, nn)
    x, y, _ = pymap3d.geodetic2enu(plat, plon, 0, LONLAT[1], LONLAT[0], 0)
    data = fn(np.stack([x, y], axis=-1)).astype("float32")
    if mask is not None:
        data[mask(np.stack([x, y], axis=-1))] = nodata
    profile = dict(driver="GTiff", width=cols, height=rows, count=1, dtype="float32",
                   transform=Affine(PIXEL_M, 0.0, west, 0.0, -PIXEL_M, north))  # fmt: skip
    if crs is not None:
        profile["crs"] = crs
    if nodata is not None:
        profile["nodata"] = nodata
    with rasterio.open(path, "w", **profile) as ds:
        ds.write(data, 1)
    return path


def scenario_toml(path, *, dsm="dsm.tif", dtm="dtm.tif", buildings=True, extra=""):
    lines = [
        'name = "tiny-geotiff"',
        "[area]",
        f"lonlat_min = [{LONLAT[0]}, {LONLAT[1]}]",
        "size = [60.0, 60.0]",
        "[terrain]",
        "resolution = 0.5",
        "margin = 70.0",
        f'dsm = "{dsm}"',
    ]
    if dtm:
        lines.append(f'dtm = "{dtm}"')
    lines.append(extra)
    for b in TINY.buildings if buildings else ():
        lines += [
            "[[buildings]]",
            f"center = [{b.center[0]}, {b.center[1]}]",
            f"size = [{b.size[0]}, {b.size[1]}]",
            f"heading_deg = {math.degrees(b.heading_rad)}",
            f"height = {b.height_m}",
        ]
    fugitive = "0" if buildings else '"none"'
    lines += ["[fugitive]", f"building = {fugitive}", "radius = 15.0"]
    lines += ["[[aircraft]]", f"start = [-20.0, -20.0, {BASE_M + 22.86}]", "heading_deg = 225.0"]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="module")
def town(tmp_path_factory):
    d = tmp_path_factory.mktemp("geotiff")
    write_tif(d / "dsm.tif", surface_enu)
    write_tif(d / "dtm.tif", ground_enu)
    return d


def near_a_wall(grid, within_m):
    """Cells whose centre lies within ``within_m`` of a footprint edge or the bush."""
    x, y = grid.cell_centers()
    pts = shapely.points(x, y)
    edges = [as_polygon(b.footprint, b.holes).boundary for b in TINY.buildings]
    edges += [shapely.Point(v.center).buffer(v.radius_m) for v in TINY.vegetation]
    return shapely.dwithin(shapely.union_all(edges), pts, within_m)


def test_the_truth_surface_is_the_source_to_the_resampling_error(town):
    t0 = time.perf_counter()
    s = load_scenario(scenario_toml(town / "town.toml"))
    load_s = time.perf_counter() - t0
    w = build_world(s)
    x, y = w.grid.cell_centers()
    xy = np.stack([x, y], axis=-1)
    err = np.abs(w.dsm - surface_enu(xy))
    away = ~near_a_wall(w.grid, 1.0)
    # Bilinear between 0.5 m pixels, rotated by the grid convergence: smooth ground to
    # millimetres; a wall moves by at most a pixel.
    assert err[away].max() < 0.02
    assert np.median(err) < 1e-3
    assert not np.any(err[~near_a_wall(w.grid, 1.5 * PIXEL_M + 0.5)] > 0.02)
    # The ground is the DTM (the hill), and the truth still knows the buildings.
    assert s.elevation.ground_source == "dtm"
    assert np.abs(w.ground - ground_enu(xy)).max() < 0.01
    assert w.ground_m == pytest.approx(ground_enu([0.0, 0.0]), abs=0.01)
    assert w.building_at([[15.0, 15.0], [5.0, 5.0]]).tolist() == [0, -1]
    assert float(w.ground_height([30.0, 25.0])) == pytest.approx(BASE_M + HILL_M, abs=0.01)
    assert load_s < 10.0, load_s
    # A variant that changes the world's extent cannot keep rasters of the old one.
    with pytest.raises(ParameterError, match="elevation: expected rasters on the world"):
        replace(s, margin_m=60.0)
    assert replace(s, aircraft=s.aircraft[:1]) == s


def test_without_a_dtm_the_ground_is_the_low_envelope(town):
    s = load_scenario(scenario_toml(town / "nodtm.toml", dtm=None))
    w = build_world(s)
    assert s.elevation.ground_source == "low-envelope"
    x, y = w.grid.cell_centers()
    err = w.ground - ground_enu(np.stack([x, y], axis=-1))
    assert np.all(w.ground <= w.dsm)
    # The hill (slopes to 0.2) stays and every building goes; under a roof the ground
    # is its nearest foot's, metres off on the hillside (measured 1.11 m; 0.30 off roofs).
    assert np.abs(err[w.building_id < 0]).max() < 0.35
    assert np.abs(err).max() < 1.5
    above = (w.dsm - w.ground)[w.building_id >= 0]
    assert np.percentile(above, 5) > 3.0  # the edge cells: walls half-way, bilinear
    lone = np.zeros((60, 60))
    lone[20:40, 20:40] = 6.0
    assert low_envelope(lone, 1.0, 25.0).max() == 0.0


def step_enu(xy):
    """A terrace: the ground 4 m higher north of y = 30 m (no building crosses it)."""
    return BASE_M + 4.0 * (np.asarray(xy)[..., 1] > 30.0)


def step_surface_enu(xy):
    return surface_enu(xy) - ground_enu(xy) + step_enu(xy)


FLIGHT = dict(seed=0, max_time_s=600, speed_mps=6.096)


@pytest.fixture(scope="module")
def twin():
    return build_simulation(RunSpec(scenario="tiny", **FLIGHT)).run()


@pytest.mark.parametrize("ground", ["hill", "step"])
def test_the_geotiff_town_flies_and_scores_like_its_toml_twin(town, twin, ground):
    if ground == "step":
        write_tif(town / "step_dsm.tif", step_surface_enu)
        write_tif(town / "step_dtm.tif", step_enu)
        path = scenario_toml(town / "step.toml", dsm="step_dsm.tif", dtm="step_dtm.tif")
    else:
        path = scenario_toml(town / "fly.toml")
    r = build_simulation(RunSpec(scenario=str(path), **FLIGHT)).run()
    assert r.outcome is twin.outcome is Outcome.CORRAL
    d, dt = r.buildings_dict(), twin.buildings_dict()
    assert d["recall"] == dt["recall"] == 1.0
    assert dt["precision"] == 1.0
    assert r.observed_fraction > 0.8
    if ground == "step":  # measured: IoU 0.76 against the flat twin's 0.74
        assert d["precision"] == 1.0
        assert d["mean_iou"] > dt["mean_iou"] - 0.05
    else:
        # The detector's own ground (a 45 m grey opening) shaves the hill's top, so
        # 3-4 m of hilltop stand above the threshold beside the shed 14 m from it. The
        # paper's method makes one blob of both (the shed's IoU 0.16, the others 0.77
        # and 0.81); the default split method parts them at the roof step: the shed
        # is found on its own (IoU 0.76) and the hilltop is a false hiding place
        # (precision 0.75). A finding of the ground estimate, kept visible.
        assert d["method"] == "split-foliage"
        assert d["precision"] == 0.75 and len(d["detected"]) == 4
        assert min(m["iou"] for m in d["matches"]) > 0.7
        paper = d["methods"]["rectangle"]  # scored on the same map
        assert paper["recall"] == paper["precision"] == 1.0 and paper["n_detected"] == 3
        assert paper["mean_iou"] < 0.65 < 0.75 < d["mean_iou"]


def test_without_footprints_it_maps_and_searches_but_scores_nothing(town):
    path = scenario_toml(town / "nofoot.toml", buildings=False)
    r = build_simulation(RunSpec(scenario=str(path), seed=0, max_time_s=600)).run()
    d = r.buildings_dict()
    assert d["recall"] is None and d["precision"] is None
    # the three roofs and the shaved hilltop (above), unscored
    assert d["n_truth"] == 0 and d["n_detected"] == 4
    assert r.observed_fraction > 0.8
    assert r.outcome is Outcome.LOITER and r.fugitive_building is None


def _grid():
    return GridSpec.covering((-70.0, -70.0), (130.0, 130.0), 0.5)


@pytest.mark.parametrize(
    ("make", "fragment"),
    [
        (lambda p: write_tif(p, surface_enu, crs=None), "got none"),
        (lambda p: write_tif(p, surface_enu, crs="EPSG:4326"), "got geographic EPSG:4326"),
        (
            lambda p: write_tif(p, surface_enu, nodata=-9999.0, mask=lambda xy: xy[..., 0] > -1e9),
            "only nodata",
        ),
        (
            lambda p: write_tif(p, surface_enu, nodata=-9999.0, mask=lambda xy: xy[..., 0] > 40),
            "nodata over the search area, got 33%",
        ),
        (lambda p: p.write_text("not a raster\n") and p, "expected a readable GeoTIFF"),
        (lambda p: write_tif(p, surface_enu, extent_m=(-80.0, 30.0)), "covering the search area"),
    ],
    ids=["no-crs", "geographic", "all-nodata", "too-much-nodata", "unreadable", "not-covering"],
)
def test_bad_rasters_give_one_line_errors(tmp_path, make, fragment, capsys):
    make(tmp_path / "dsm.tif")
    toml = scenario_toml(tmp_path / "bad.toml", dtm=None)
    with pytest.raises(InputError) as e:
        load_scenario(toml)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith("bad.toml: terrain.dsm: dsm.tif: "), msg
    assert fragment in msg, msg
    # The command line: exit status 2, one line on stderr, no traceback.
    assert main(["run", "--scenario", str(toml), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and fragment in err and "Traceback" not in err


def test_small_nodata_holes_are_filled_from_their_neighbours(tmp_path):
    hole = lambda xy: np.hypot(xy[..., 0] - 5.0, xy[..., 1] - 50.0) < 2.0  # noqa: E731
    src = write_tif(tmp_path / "holed.tif", ground_enu, nodata=-9999.0, mask=hole)
    g = _grid()
    out = read_raster(src, g, LONLAT, ((0, 0), (60, 60)), filename="t.toml", field="terrain.dsm")
    x, y = g.cell_centers()
    assert np.abs(out - ground_enu(np.stack([x, y], axis=-1))).max() < 0.1


def test_the_scenario_file_mistakes_around_rasters(tmp_path):
    text = '[area]\nmin = [0, 0]\nmax = [10, 10]\n[terrain]\ndsm = "x.tif"\n'
    (tmp_path / "a.toml").write_text(text)
    with pytest.raises(InputError, match=r"terrain\.dsm: expected \[area\] lonlat_min"):
        load_scenario(tmp_path / "a.toml")
    toml = scenario_toml(tmp_path / "b.toml", dtm=None, extra="ground = 3.0")
    with pytest.raises(InputError, match=r"terrain\.ground: expected no ground or slope"):
        load_scenario(toml)
    with pytest.raises(InputError, match=r"terrain\.dsm: missing\.tif: expected an existing"):
        load_scenario(scenario_toml(tmp_path / "c.toml", dsm="missing.tif", dtm=None))


def test_geojson_footprints_share_the_rasters_frame(town, tmp_path):
    # The same footprints as lon/lat GeoJSON: the loader projects them about the same
    # origin the rasters are resampled to, so each cell keeps its building.
    feats = []
    for b in TINY.buildings:
        x, y = b.footprint[:, 0], b.footprint[:, 1]
        lat, lon, _ = pymap3d.enu2geodetic(x, y, 0, LONLAT[1], LONLAT[0], 0)
        ring = [[float(a), float(c)] for a, c in zip(lon, lat, strict=True)]
        geom = {"type": "Polygon", "coordinates": [ring + ring[:1]]}
        feats.append({"type": "Feature", "properties": {"height": b.height_m}, "geometry": geom})
    (town / "tiny.geojson").write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    toml = scenario_toml(town / "geo.toml", buildings=False)
    text = toml.read_text().replace("[area]", 'buildings_geojson = "tiny.geojson"\n[area]')
    toml.write_text(text.replace('building = "none"', "building = 0"))
    geo = build_world(load_scenario(toml))
    tables = build_world(load_scenario(scenario_toml(town / "tab.toml")))
    assert np.array_equal(geo.dsm, tables.dsm)
    assert np.mean(geo.building_id != tables.building_id) < 1e-3  # cells on a wall line
