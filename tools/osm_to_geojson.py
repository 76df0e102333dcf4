"""OpenStreetMap building footprints of a bounding box to GeoJSON and a scenario TOML.

Reads an OSM extract (``.osm`` XML with the standard library, ``.osm.pbf`` with
``pyosmium``, ``pip install osmium``, imported only for ``.pbf``), keeps the closed ways
tagged ``building=*`` (not ``building=no``) whose every node lies inside the box, and
writes them as an RFC 7946 FeatureCollection (WGS84 lon/lat, 1e-7 degrees, about 1 cm)
that ``buildings_geojson`` in a scenario reads. Multipolygon relations and
``building:part`` ways are skipped; a building cut by the box edge is dropped (pick a box
that cuts few: ``--scan`` lists boxes by how many they cut).

Height rule (every feature gets a numeric ``height`` in metres, and ``height_source``):

1. the ``height`` tag, when it parses as metres (``"12"``, ``"12 m"``);
2. else ``building:levels`` x 3.5 m (a storey with its share of floor and roof; the
   loader's own rule for ``building:levels`` alone is 3 m, which puts a one-storey
   building at 3.0 m, under the paper's 10 ft = 3.05 m threshold, so the converter
   writes the height itself);
3. else a default: one storey, 3.5 m (just above the paper's 10 ft = 3.05 m threshold,
   so it counts as a hiding place), for ``garage``, ``garages``, ``shed``, ``carport``,
   ``hut``, ``roof``, ``kiosk`` and any footprint under 30 m^2 (garden sheds); else
   2 storeys, 7 m.

Run::

    python tools/osm_to_geojson.py EXTRACT.osm.pbf --bbox W S E N --name NAME --out DIR
    python tools/osm_to_geojson.py EXTRACT.osm.pbf --scan 150 160   # candidate boxes

The data are OpenStreetMap's: (c) OpenStreetMap contributors, ODbL 1.0
(https://www.openstreetmap.org/copyright); the outputs keep the attribution.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

LEVEL_HEIGHT_M = 3.5
SMALL_KINDS = {"garage", "garages", "shed", "carport", "hut", "roof", "kiosk"}
SMALL_AREA_M2 = 30.0
SMALL_HEIGHT_M = 3.5
DEFAULT_HEIGHT_M = 2 * LEVEL_HEIGHT_M
ATTRIBUTION = "(c) OpenStreetMap contributors, ODbL 1.0 (https://www.openstreetmap.org/copyright)"


def read_osm(path: str | Path) -> tuple[list, list]:
    """Building ways and named place nodes of an OSM extract.

    Returns
    -------
    ways : list of (way id, tags, [(lon, lat), ...])
        Closed ways tagged ``building`` (not ``no``), nodes in order (first == last).
    places : list of (name, lon, lat)
        Nodes tagged ``place`` and ``name`` (to name a box after its neighbourhood).
    """
    path = Path(path)
    if path.name.endswith(".pbf"):
        return _read_pbf(path)
    root = ET.parse(path).getroot()
    nodes, places, ways = {}, [], []
    for n in root.iter("node"):
        lon, lat = float(n.get("lon")), float(n.get("lat"))
        nodes[int(n.get("id"))] = (lon, lat)
        tags = {t.get("k"): t.get("v") for t in n.iter("tag")}
        if "place" in tags and "name" in tags:
            places.append((tags["name"], lon, lat))
    for w in root.iter("way"):
        tags = {t.get("k"): t.get("v") for t in w.iter("tag")}
        refs = [int(nd.get("ref")) for nd in w.iter("nd")]
        if not _is_building(tags) or len(refs) < 4 or refs[0] != refs[-1]:
            continue
        if all(r in nodes for r in refs):
            ways.append((int(w.get("id")), tags, [nodes[r] for r in refs]))
    return ways, places


def _is_building(tags: dict) -> bool:
    return tags.get("building", "no") != "no"


def _read_pbf(path: Path):
    import osmium  # only for .pbf: pip install osmium

    ways, places = [], []

    class Handler(osmium.SimpleHandler):
        def node(self, n):
            if "place" in n.tags and "name" in n.tags:
                places.append((n.tags["name"], n.location.lon, n.location.lat))

        def way(self, w):
            tags = dict(w.tags)
            if not _is_building(tags) or not w.is_closed() or len(w.nodes) < 4:
                return
            try:
                pts = [(n.lon, n.lat) for n in w.nodes]
            except osmium.InvalidLocationError:  # a node outside the extract
                return
            ways.append((w.id, tags, pts))

    Handler().apply_file(str(path), locations=True)
    return ways, places


def height_m(tags: dict, area_m2: float = math.inf) -> tuple[float, str]:
    """The building's height (m) and which rule gave it (see the module docstring).

    ``area_m2`` is the footprint's area (m^2), for the small-building default.

    >>> height_m({"building": "yes", "height": "12 m"})
    (12.0, 'height')
    >>> height_m({"building": "apartments", "building:levels": "5"})
    (17.5, 'building:levels')
    >>> height_m({"building": "garage"}), height_m({"building": "house"})
    ((3.5, 'default'), (7.0, 'default'))
    >>> height_m({"building": "yes"}, area_m2=9.0)
    (3.5, 'default')
    """
    m = re.fullmatch(r"\s*([0-9]+(?:\.[0-9]+)?)\s*(m)?\s*", tags.get("height", ""))
    if m and float(m.group(1)) > 0:
        return float(m.group(1)), "height"
    m = re.fullmatch(r"\s*([0-9]+(?:\.[0-9]+)?)\s*", tags.get("building:levels", ""))
    if m and float(m.group(1)) > 0:
        return float(m.group(1)) * LEVEL_HEIGHT_M, "building:levels"
    if tags.get("building") in SMALL_KINDS or area_m2 < SMALL_AREA_M2:
        return SMALL_HEIGHT_M, "default"
    return DEFAULT_HEIGHT_M, "default"


def inside(pts: list, bbox: tuple[float, float, float, float]) -> bool:
    """Whether every (lon, lat) point lies in ``bbox`` = (west, south, east, north)."""
    w, s, e, n = bbox
    return all(w <= lon <= e and s <= lat <= n for lon, lat in pts)


def feature_collection(ways: list, bbox: tuple[float, float, float, float], source: str) -> dict:
    """The ways wholly inside ``bbox`` as a GeoJSON FeatureCollection (ids ``way/N``)."""
    feats = []
    for wid, tags, pts in sorted(ways, key=lambda x: x[0]):
        if not inside(pts, bbox):
            continue
        h, rule = height_m(tags, area_m2(pts))
        props = {"building": tags["building"], "height": h, "height_source": rule}
        for k in ("building:levels", "name"):
            if k in tags:
                props[k] = tags[k]
        ring = [[round(lon, 7), round(lat, 7)] for lon, lat in pts]
        if _signed_area(ring) < 0:  # RFC 7946: exterior rings counterclockwise
            ring.reverse()
        feats.append({"type": "Feature", "id": f"way/{wid}", "properties": props,
                      "geometry": {"type": "Polygon", "coordinates": [ring]}})  # fmt: skip
    return {"type": "FeatureCollection", "attribution": ATTRIBUTION, "source": source,
            "bbox": list(bbox), "features": feats}  # fmt: skip


def area_m2(pts: list) -> float:
    """A (lon, lat) ring's area in m^2 (local equirectangular; ample for a building).

    >>> round(area_m2([(0, 0), (1e-4, 0), (1e-4, 1e-4), (0, 1e-4), (0, 0)]))
    123
    """
    lat = math.radians(sum(p[1] for p in pts) / len(pts))
    kx, ky = 111_320.0 * math.cos(lat), 110_540.0
    return abs(_signed_area([(lon * kx, lat_ * ky) for lon, lat_ in pts]))


def _signed_area(ring: list) -> float:
    return 0.5 * sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in itertools.pairwise(ring))


def size_m(bbox: tuple[float, float, float, float]) -> tuple[float, float]:
    """The box's east and north extent in metres, in the loader's own frame.

    The loader puts a footprint in the local east-north plane at the box's south-west
    corner on the WGS84 ellipsoid (``swarmsearch.world.geojson.lonlat_to_enu``), so the
    area is the largest east and north coordinate of the box's corners there, rounded
    up to 0.1 m: every building wholly inside the box is then inside the area. (A flat
    111,320 / 110,540 m a degree, as this once used, is the equator's figure for the
    latitude: at 60 N a kilometre's box came out 8 m short in the north.)
    """
    from swarmsearch.world.geojson import lonlat_to_enu  # the loader's projection

    w, s, e, n = bbox
    corners = lonlat_to_enu([[e, s], [w, n], [e, n]], [w, s])
    east, north = corners.max(axis=0)
    return math.ceil(float(east) * 10.0) / 10.0, math.ceil(float(north) * 10.0) / 10.0


def scenario_toml(name: str, geojson_name: str, bbox, n_buildings: int, source: str,
                  place: str) -> str:  # fmt: skip
    """A scenario TOML for the box: mckenna's terrain, fugitive and two aircraft."""
    w, s, _, _ = bbox
    sx, sy = size_m(bbox)
    return f"""# {name}: real building footprints from OpenStreetMap, near {place}.
# (c) OpenStreetMap contributors, ODbL 1.0 (https://www.openstreetmap.org/copyright).
# Source extract: {source}
# Box (lon/lat): {bbox[0]:.7f} {bbox[1]:.7f} {bbox[2]:.7f} {bbox[3]:.7f}; made by
# tools/osm_to_geojson.py (closed building=* ways wholly inside the box; heights from
# height, else building:levels x 3.5 m, else 7 m; 3.5 m for sheds, garages and
# footprints under 30 m^2). Flat ground.
name = "{name}"
description = "Real OSM footprints near {place}: {n_buildings} buildings in {sx:.0f} m x {sy:.0f} m"
units = "m"
buildings_geojson = "{geojson_name}"

[area]
lonlat_min = [{w:.7f}, {s:.7f}]
size = [{sx:.1f}, {sy:.1f}]

[terrain]
resolution = 0.5
margin = 80.0
ground = 0.0

[fugitive]
# building omitted: drawn from the run's seed
radius = 15.0

[[aircraft]]
start = [-40.0, -40.0, 22.86]
heading_deg = 225.0
sensor = "laser"

[[aircraft]]
start = [-23.836, -56.164, 22.86]
heading_deg = 225.0
sensor = "laser"
"""


def scan(ways: list, width_m: float, height_m_: float, lo: int = 8, hi: int = 30) -> list:
    """Boxes of the given size (20 m steps) holding lo..hi whole buildings, fewest cut first."""
    boxes = [(min(p[0] for p in pts), min(p[1] for p in pts), max(p[0] for p in pts),
              max(p[1] for p in pts)) for _, _, pts in ways]  # fmt: skip
    lat = math.radians(sum(b[1] for b in boxes) / len(boxes))
    kx, ky = 111_320.0 * math.cos(lat), 110_540.0
    dw, dh = width_m / kx, height_m_ / ky
    x0, y0 = min(b[0] for b in boxes), min(b[1] for b in boxes)
    x1, y1 = max(b[2] for b in boxes), max(b[3] for b in boxes)
    out, x = [], x0
    while x + dw <= x1:
        y = y0
        while y + dh <= y1:
            n_in = sum(x <= b[0] and b[2] <= x + dw and y <= b[1] and b[3] <= y + dh for b in boxes)
            n_touch = sum(b[2] > x and b[0] < x + dw and b[3] > y and b[1] < y + dh for b in boxes)
            if lo <= n_in <= hi:
                out.append((n_touch - n_in, -n_in, (x, y, x + dw, y + dh)))
            y += 20.0 / ky
        x += 20.0 / kx
    return sorted(out)


def nearest_place(places: list, bbox) -> str:
    """The name of the place node nearest the box centre ("unnamed" if none)."""
    cx, cy = 0.5 * (bbox[0] + bbox[2]), 0.5 * (bbox[1] + bbox[3])
    if not places:
        return "unnamed"
    return min(places, key=lambda p: (p[1] - cx) ** 2 + (p[2] - cy) ** 2)[0]


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("extract", type=Path)
    p.add_argument("--bbox", type=float, nargs=4, metavar=("W", "S", "E", "N"))
    p.add_argument("--name", help="scenario name (writes NAME.geojson and NAME.toml)")
    p.add_argument("--out", type=Path, default=Path("."))
    p.add_argument("--source", default=None, help="how to cite the extract (default: its name)")
    p.add_argument("--scan", type=float, nargs=2, metavar=("WIDTH_M", "HEIGHT_M"))
    a = p.parse_args(argv)
    ways, places = read_osm(a.extract)
    if a.scan:
        for cut, neg_n, box in scan(ways, *a.scan)[:20]:
            print(f"{-neg_n:3d} buildings, {cut} cut, near {nearest_place(places, box)}: "
                  + " ".join(f"{v:.7f}" for v in box))  # fmt: skip
        return
    if not (a.bbox and a.name):
        p.error("give --bbox and --name (or --scan)")
    bbox = tuple(a.bbox)
    source = a.source or a.extract.name
    fc = feature_collection(ways, bbox, source)
    a.out.mkdir(parents=True, exist_ok=True)
    gj = a.out / f"{a.name}.geojson"
    gj.write_text(json.dumps(fc, separators=(",", ":")) + "\n")
    place = nearest_place(places, bbox)
    toml = scenario_toml(a.name, gj.name, bbox, len(fc["features"]), source, place)
    (a.out / f"{a.name}.toml").write_text(toml)
    print(f"{a.name}: {len(fc['features'])} buildings near {place} -> {gj}")


if __name__ == "__main__":
    main()
