"""The world: scenario files, the ground truth they describe, and the built-in scenarios.

Only the simulator and the truth-side sensors may import this package; an aircraft's
brain never does (DESIGN.md, "the one rule of decentralization").

Quick start::

    from swarmsearch.world import build_world, load_scenario
    scenario = load_scenario("mckenna")        # a built-in, or a path to a .toml file
    world = build_world(scenario)              # the truth DSM raster
    world.surface_height([[50.0, 60.0]])       # metres

Built-ins (``builtin_scenarios()``): ``mckenna`` (the paper's 480 ft x 530 ft area with
an ASSUMED 15-building village after McKenna MOUT), ``tiny`` (60 m x 60 m, for tests),
``geojson-demo`` (buildings from a GeoJSON file), ``city`` (a GENERATED 1 km x 1 km
town of about 700 buildings, :mod:`swarmsearch.world.city`, ``docs/city.md``), and
``osm-marttila``, ``osm-ristinkallio``, ``osm-helsinki``, ``osm-suurniitty`` (real
OpenStreetMap footprints, 150 m x 160 m each, (c) OpenStreetMap contributors, ODbL;
``docs/real-towns.md``).

Scenario file schema
--------------------
TOML (read with :mod:`tomllib`). Lengths are metres, or feet when the top-level
``units = "ft"``: then EVERY length (area, terrain resolution/margin/ground, centres,
sizes, footprints, heights, radii, starts) is in feet and is converted once, at load.
Angles are degrees in the file, radians inside. Positions are local ENU (x east,
y north, z up); headings are counterclockwise from east. Unknown keys are errors
(they are usually typos), except inside ``[network]`` and ``[parameters]``.

.. code-block:: toml

    name = "village"              # optional, default: the file name without .toml
    description = "one line"      # optional, shown by listings
    units = "m"                   # optional, "m" (default) or "ft"
    buildings_geojson = "x.geojson"  # optional, path relative to this file (see below)

    [area]                        # required: the search area, axis-aligned
    min = [0.0, 0.0]
    max = [146.3, 161.5]
    # or, for a geo-referenced site (then min = [0, 0] and max = size):
    # lonlat_min = [lon, lat]     # WGS84 degrees of the south-west corner = ENU origin
    # size = [x, y]

    [terrain]                     # optional
    resolution = 0.5              # truth raster cell, default 0.5 m
    margin = 80.0                 # world beyond the area on each side, default 80 m
    ground = 0.0                  # ground height at area min, default 0
    slope = [0.0, 0.0]            # ground gradient [dz/dx, dz/dy], m per m (never
                                  # scaled by units), magnitude < 0.3, default flat
    # or the surface from GeoTIFF rasters (needs [area] lonlat_min; no ground, slope
    # or [[vegetation]] then; see docs/elevation.md and swarmsearch.world.elevation):
    # dsm = "dsm.tif"             # surface (ground, roofs, crowns), path relative to
    #                             # this file, any projected CRS, heights in metres
    # dtm = "dtm.tif"             # optional bare earth; without it a filter of the DSM

    [[buildings]]                 # a rotated rectangle ...
    center = [30.0, 40.0]
    size = [20.0, 12.0]           # length along heading, width across
    heading_deg = 15.0            # optional, default 0
    height = 7.0                  # required, above the ground under each point
    name = "school"               # optional, any building
    [[buildings]]                 # ... or any simple polygon (either order of vertices)
    footprint = [[60.0, 60.0], [80.0, 60.0], [80.0, 75.0], [60.0, 75.0]]
    height = 9.0

    [[vegetation]]                # bushes and trees: round domes
    center = [100.0, 20.0]
    radius = 2.0
    height = 2.5
    extinction = 0.3              # optional: a crown porous to the laser, per unit of
                                  # length (docs/vegetation.md); default [canopy]'s

    [canopy]                      # optional: every crown porous by default
    extinction = 0.3              # per unit of length, >= 0 (0, the default: solid)

    [generate]                    # optional: a generated town over the whole [area]
    kind = "city"                 # required: the generator (swarmsearch.world.city)
    seed = 0                      # optional, default 0: same seed, same town
    block_size = [80.0, 150.0]    # optional city parameters, lengths in the file's
    min_gap = 7.0                 # unit (all keys: swarmsearch.world.city.CITY_KEYS)

    [fugitive]                    # optional table
    building = 1                  # 0-based index; omitted: drawn from the run's seed;
                                  # "none": nobody hides
    radius = 15.0                 # surrender radius, default 15 m
    speed = 1.5                   # with --fugitive-moves only (docs/fugitive.md):
    move_rate = 0.008333          #   running speed (length/s), decisions per s,
    move_range = 60.0             #   how far he runs (length), and how long the
    hold = 30.0                   #   run goes on once he is found (s)

    [[aircraft]]                  # optional, one table per aircraft
    start = [-40.0, -40.0, 22.86] # required, z at or above the ground under it
    heading_deg = 225.0           # optional, default: facing away from the area centre
    sensor = "laser"              # optional, default "laser"

    [network]                     # optional, passed through raw (no unit conversion)
    [parameters]                  # optional, passed through raw (no unit conversion)

Without ``[[aircraft]]`` one aircraft starts at ``area min - (40 m, 40 m)``, 22.86 m
(75 ft, the paper's mapping altitude) above the ground, heading 225 degrees (away from
the area), with the laser. :func:`with_aircraft_count` adds more beside the last one.

``buildings_geojson`` names an RFC 7946 FeatureCollection of Polygon/MultiPolygon
features in WGS84 lon/lat. Each needs a ``height`` property (metres, whatever
``units`` says) or ``building:levels`` (3 m a level). Interior rings are holes; a
MultiPolygon is one building per polygon. They need ``[area] lonlat_min`` and are
projected onto the ENU tangent plane there (:func:`pymap3d.geodetic2enu`). They come
AFTER the ``[[buildings]]`` tables in the building index (for ``fugitive.building``).

``[generate]`` draws a town (streets, blocks, parcels, buildings, park bushes) over the
search area from its seed (:func:`swarmsearch.world.city.generate_city`); its buildings
come after the ``[[buildings]]`` and GeoJSON ones, its bushes after ``[[vegetation]]``.
Not with ``terrain.dsm``. A bad parameter is a :class:`ScenarioError` naming the key
(``town.toml: generate.block_size: expected a range with max >= min, got min 150, max 80``;
lengths in the detail are metres).

Ground: the plane ``ground(x, y) = ground + sx * (x - min_x) + sy * (y - min_y)``
(:meth:`Scenario.ground_height`, :meth:`World.ground_height`). Buildings and
vegetation stand on it cell by cell: a roof is ``height`` above the ground under each
raster cell, so on a slope it tilts with the ground (a level roof would need a base
height, which scenario files do not have). ``World.ground_m`` stays the ground at the
area's south-west corner: the simulator's ground reference.

Checks: every building vertex and vegetation crown inside the world (area +
margin); polygons simple (no crossing edges, no zero area); sizes, heights, radii and
resolution positive; ``min < max``. A mistake in a file raises :class:`ScenarioError`
(an :class:`~swarmsearch.errors.InputError`) with one line such as
``village.toml: buildings[2].height: expected a positive number, got -3``; the same
mistake in a record built in code raises :class:`~swarmsearch.errors.ParameterError`
(``Building.height_m: expected a positive number, got -3.0``).
"""

from swarmsearch.world.errors import ScenarioError
from swarmsearch.world.geojson import LEVEL_HEIGHT_M, lonlat_to_enu, read_geojson_buildings
from swarmsearch.world.loader import (
    builtin_descriptions,
    builtin_scenarios,
    load_scenario,
    parse_scenario,
    scenario_from_dict,
)
from swarmsearch.world.raster import NO_BUILDING, World, build_world
from swarmsearch.world.scenario import (
    MAX_SLOPE,
    SENSOR_KINDS,
    AircraftStart,
    Building,
    FugitiveSpec,
    Scenario,
    Vegetation,
    default_aircraft,
)
from swarmsearch.world.variants import (
    FUGITIVE_CHOICES,
    draw_fugitive_building,
    with_aircraft_count,
    with_fugitive,
    with_sensors,
)

__all__ = [
    "FUGITIVE_CHOICES",
    "LEVEL_HEIGHT_M",
    "MAX_SLOPE",
    "NO_BUILDING",
    "SENSOR_KINDS",
    "AircraftStart",
    "Building",
    "FugitiveSpec",
    "Scenario",
    "ScenarioError",
    "Vegetation",
    "World",
    "build_world",
    "builtin_descriptions",
    "builtin_scenarios",
    "default_aircraft",
    "draw_fugitive_building",
    "load_scenario",
    "lonlat_to_enu",
    "parse_scenario",
    "read_geojson_buildings",
    "scenario_from_dict",
    "with_aircraft_count",
    "with_fugitive",
    "with_sensors",
]
