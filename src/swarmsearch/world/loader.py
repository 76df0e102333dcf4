"""Scenario files (TOML, optionally with GeoJSON buildings) -> :class:`Scenario`.

The schema is documented in :mod:`swarmsearch.world` (the package docstring). Every
mistake becomes a :class:`ScenarioError` whose message is one line naming the file,
the dotted field and what was expected, e.g.
``village.toml: buildings[2].height: expected a positive number, got -3``.
Lengths are converted to metres once, here; angles to radians once, here.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from importlib import resources
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from swarmsearch import paper
from swarmsearch.errors import ParameterError
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.inputs import Reader, builtin_names, locate, parse_toml, read_toml, show
from swarmsearch.world import city, geojson, polygons
from swarmsearch.world import elevation as rasters
from swarmsearch.world import scenario as model
from swarmsearch.world.errors import ScenarioError
from swarmsearch.world.scenario import AircraftStart, Building, FugitiveSpec, Scenario, Vegetation

MAX_WORLD_CELLS = 25_000_000
"""Largest truth raster a scenario may ask for (about 300 MB of arrays): beyond this a
resolution or margin is almost surely a typo (a 2.5 km square at 0.5 m fits)."""

# The top-level keys: what the file is, the world, the mission (network and parameters
# are passed through to the comms and mission code).
_TOP_KEYS = (
    *("name", "description", "units"),
    *("area", "terrain", "buildings", "buildings_geojson", "generate", "vegetation", "canopy"),
    *("fugitive", "aircraft", "network", "parameters"),
)
_AREA_KEYS = ("min", "max", "size", "lonlat_min")
_TERRAIN_KEYS = ("resolution", "margin", "ground", "slope", "dsm", "dtm")
_BUILDING_KEYS = ("center", "size", "heading_deg", "height", "footprint", "name")
_VEGETATION_KEYS = ("center", "radius", "height", "extinction")
_CANOPY_KEYS = ("extinction",)
MAX_EXTINCTION_PER_M = 50.0
"""Largest crown extinction coefficient accepted, per metre: a beam then returns within
10 cm with probability 0.99, as from a solid surface; beyond it a value is a typo."""
_FUGITIVE_KEYS = ("building", "radius", "speed", "move_rate", "move_range", "hold")
_AIRCRAFT_KEYS = ("start", "heading_deg", "sensor")
_GENERATORS = ("city",)
"""The ``[generate]`` kinds: a generated town (:mod:`swarmsearch.world.city`)."""
_UNITS = {"m": 1.0, "ft": paper.FT_M}


def _builtin_dir() -> Traversable:
    return resources.files("swarmsearch.world").joinpath("builtin")


def builtin_scenarios() -> list[str]:
    """Names of the built-in scenarios, sorted (``load_scenario`` accepts each).

    >>> "mckenna" in builtin_scenarios()
    True
    """
    return builtin_names(_builtin_dir())


def builtin_descriptions() -> dict[str, str]:
    """One line describing each built-in scenario, by name (from its ``description``).

    >>> sorted(builtin_descriptions()) == builtin_scenarios()
    True
    """
    out = {}
    for name in builtin_scenarios():
        _, raw = read_toml(
            _builtin_dir().joinpath(f"{name}.toml"), error=ScenarioError, kind="scenario"
        )
        out[name] = str(raw.get("description", ""))
    return out


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a scenario: a built-in by name (``"mckenna"``) or a ``.toml`` file by path.

    Parameters
    ----------
    name_or_path : str or Path
        A name from :func:`builtin_scenarios`, or a path to a scenario TOML file.

    Returns
    -------
    Scenario
        Everything in metres and radians.

    Raises
    ------
    ScenarioError
        With a one-line message naming the file and field, for any mistake in the file,
        a missing file, or an unknown built-in name.

    >>> s = load_scenario("tiny")
    >>> s.name, s.area_size.tolist(), len(s.buildings)
    ('tiny', [60.0, 60.0], 3)
    """
    folder = _builtin_dir()
    src = locate(name_or_path, folder, error=ScenarioError, kind="scenario")
    _, data = read_toml(src, error=ScenarioError, kind="scenario")
    # GeoJSON paths are relative to the scenario file (a zipped built-in's: its folder).
    base = src.parent if isinstance(src, Path) else folder
    # A built-in inside a zip has no file-system path; an installed tree has one.
    path = src.resolve() if isinstance(src, Path) else None
    return scenario_from_dict(data, filename=src.name, base_dir=base, path=path)


def parse_scenario(
    text: str,
    *,
    filename: str = "<string>",
    base_dir: Path | Traversable | None = None,
    path: Path | None = None,
) -> Scenario:
    """Parse scenario TOML text (what :func:`load_scenario` does after reading the file).

    Parameters
    ----------
    text : str
        The TOML document.
    filename : str
        Name used in error messages; its stem is the default scenario name.
    base_dir : Path or Traversable, optional
        Where ``buildings_geojson`` paths are resolved (default: the working directory).
    path : Path, optional
        Recorded as ``Scenario.path``.

    >>> s = parse_scenario('[area]\\nmin = [0, 0]\\nmax = [30, 20]', filename="x.toml")
    >>> s.name, s.area_max.tolist(), s.aircraft[0].position.tolist()
    ('x', [30.0, 20.0], [-40.0, -40.0, 22.86])
    """
    data = parse_toml(text, filename=filename, error=ScenarioError)
    return scenario_from_dict(data, filename=filename, base_dir=base_dir, path=path)


def scenario_from_dict(
    data: dict[str, Any],
    *,
    filename: str = "<dict>",
    base_dir: Path | Traversable | None = None,
    path: Path | None = None,
) -> Scenario:
    """Build a scenario from the parsed TOML tables (the same checks as a file gets).

    Useful for scenarios generated in code (sweeps, property tests): write the dict a
    TOML file would parse to.

    >>> scenario_from_dict({"units": "ft", "area": {"min": [0, 0], "max": [100, 100]},
    ...     "buildings": [{"center": [50, 50], "size": [20, 10], "height": 10}]}
    ... ).buildings[0].height_m
    3.048
    """
    r = Reader(filename, ScenarioError)
    r.table(data, "")
    r.check_keys(data, "", _TOP_KEYS)

    stem = filename.rsplit("/", 1)[-1].removesuffix(".toml")
    name = r.string(data["name"], "name") if "name" in data else stem
    if not name.strip():
        r.expect("name", "a non-empty string", name)
    description = r.string(data.get("description", ""), "description")
    if "\n" in description.strip():
        r.expect("description", "a one-line string", description)

    units = data.get("units", "m")
    if not isinstance(units, str) or units not in _UNITS:
        r.expect("units", '"m" or "ft"', units)
    r.scale, r.unit = _UNITS[units], units

    area_min, area_max, lonlat_min = _read_area(r, data)
    terrain = r.table(data.get("terrain", {}), "terrain")
    r.check_keys(terrain, "terrain.", _TERRAIN_KEYS)
    resolution = (
        r.length(terrain["resolution"], "terrain.resolution", sign="positive")
        if "resolution" in terrain
        else model.DEFAULT_RESOLUTION_M
    )
    if resolution > model.MAX_RESOLUTION_M:
        r.expect(
            "terrain.resolution",
            f"a truth cell of at most {model.MAX_RESOLUTION_M / r.scale:.6g} {r.unit} (the "
            "paper's 10 ft map cell: the truth is never coarser than the map)",
            terrain["resolution"],
        )
    margin = (
        r.length(terrain["margin"], "terrain.margin", sign="nonnegative")
        if "margin" in terrain
        else model.DEFAULT_MARGIN_M
    )
    ground = r.length(terrain["ground"], "terrain.ground") if "ground" in terrain else 0.0
    # A gradient is m per m, the same number in feet per foot: never scaled by units.
    slope = r.vector(terrain["slope"], "terrain.slope", 2) if "slope" in terrain else np.zeros(2)
    if not math.hypot(*slope) < model.MAX_SLOPE:
        r.expect(
            "terrain.slope",
            f"[sx, sy] m per m with a gradient magnitude below {model.MAX_SLOPE} (about 17 deg)",
            terrain["slope"],
        )
    world_min, world_max = area_min - margin, area_max + margin
    # The raster's cells per axis, rounded up, in Python floats: an extent of 1e308 m
    # overflows numpy (with a warning) and an infinite one has no integer count; a
    # product beyond the floats' range is inf, still above the bound.
    lo, hi = world_min.tolist(), world_max.tolist()
    per_axis = [(b - a) / resolution for a, b in zip(lo, hi, strict=True)]
    cells = math.prod(float(math.ceil(n)) if math.isfinite(n) else n for n in per_axis)
    if cells > MAX_WORLD_CELLS:
        got = f"{cells:,.0f}" if cells < 1e15 else f"{cells:.3g}"
        r.fail(
            "terrain.resolution",
            f"expected a truth raster of at most {MAX_WORLD_CELLS:,} cells, got {got} "
            "(raise resolution or lower margin, or shrink the area)",
        )
    bounds = (world_min, world_max)
    surface = _read_elevation(
        r, terrain, lonlat_min, base_dir, (area_min, area_max), (world_min, world_max, resolution)
    )
    if surface is not None:
        ground, slope = float(surface.ground_height(area_min)), np.zeros(2)

    buildings = [
        _read_building(r, b, f"buildings[{i}]", bounds)
        for i, b in enumerate(r.tables(data.get("buildings", []), "buildings"))
    ]
    if "buildings_geojson" in data:
        buildings += _read_geojson(r, data["buildings_geojson"], lonlat_min, base_dir, bounds)

    if surface is not None and data.get("vegetation"):
        r.fail("vegetation", "expected no [[vegetation]] with terrain.dsm (the DSM holds crowns)")
    canopy = r.table(data.get("canopy", {}), "canopy")
    r.check_keys(canopy, "canopy.", _CANOPY_KEYS)
    if surface is not None and canopy:
        r.fail("canopy", "expected no [canopy] with terrain.dsm (the DSM has no crowns of its own)")
    default_k = _extinction(r, canopy["extinction"], "canopy.extinction") if canopy else 0.0
    vegetation = [
        _read_vegetation(r, v, f"vegetation[{i}]", bounds, default_k)
        for i, v in enumerate(r.tables(data.get("vegetation", []), "vegetation"))
    ]
    if "generate" in data:
        if surface is not None:
            r.fail("generate", "expected no [generate] with terrain.dsm (the DSM holds the town)")
        town = _generate(r, data["generate"], area_min, area_max)
        buildings += town.buildings
        vegetation += [
            dataclasses.replace(v, extinction_per_m=default_k) if default_k else v
            for v in town.vegetation
        ]
    fugitive = _read_fugitive(r, data.get("fugitive", {}), len(buildings))
    area_center = 0.5 * (area_min + area_max)
    aircraft = [
        _read_aircraft(r, a, f"aircraft[{i}]", (ground, slope, area_min), area_center, surface)
        for i, a in enumerate(r.tables(data.get("aircraft", []), "aircraft"))
    ]
    network = copy.deepcopy(r.table(data.get("network", {}), "network"))
    parameters = copy.deepcopy(r.table(data.get("parameters", {}), "parameters"))

    return Scenario(
        name=name,
        path=path,
        units_in_file=units,
        area_min=area_min,
        area_max=area_max,
        resolution_m=resolution,
        margin_m=margin,
        ground_m=ground,
        slope=slope,
        buildings=tuple(buildings),
        vegetation=tuple(vegetation),
        fugitive=fugitive,
        aircraft=tuple(aircraft),
        lonlat_min=lonlat_min,
        description=description.strip(),
        elevation=surface,
        network=network,
        parameters=parameters,
    )


def _read_area(r: Reader, data: dict[str, Any]) -> tuple[NDArray, NDArray, NDArray | None]:
    if "area" not in data:
        r.missing("area", "an [area] table with min and max (or lonlat_min and size)")
    area = r.table(data["area"], "area")
    r.check_keys(area, "area.", _AREA_KEYS)
    has_box = "min" in area or "max" in area
    if "size" in area and has_box:
        r.fail("area", "expected either min and max, or lonlat_min and size, got both")
    lonlat_min = None
    if "lonlat_min" in area or "size" in area:
        if "size" not in area:
            r.missing("area.size", "size = [x, y] alongside lonlat_min")
        if "lonlat_min" not in area:
            r.missing("area.lonlat_min", "lonlat_min = [lon, lat] alongside size")
        if has_box:
            r.fail("area", "expected either min and max, or lonlat_min and size, got both")
        ll = r.vector(area["lonlat_min"], "area.lonlat_min", 2)
        if not (abs(ll[0]) <= 180 and abs(ll[1]) < 90):
            r.expect(
                "area.lonlat_min",
                "[lon, lat] degrees with |lon| <= 180, |lat| < 90",
                area["lonlat_min"],
            )
        lonlat_min = ll
        size = r.point(area["size"], "area.size", sign="positive")
        return np.zeros(2), size, lonlat_min
    for key in ("min", "max"):
        if key not in area:
            r.missing(f"area.{key}", f"{key} = [x, y]")
    lo = r.point(area["min"], "area.min")
    hi = r.point(area["max"], "area.max")
    if np.any(hi <= lo):
        r.fail(
            "area",
            f"expected min < max in both x and y, got min {show(area['min'])}, "
            f"max {show(area['max'])}",
        )
    return lo, hi, None


def _check_inside(
    r: Reader, field: str, xy: NDArray, bounds: tuple[NDArray, NDArray], what: str, got: str = ""
) -> None:
    """Fail if any point (K, 2) lies outside the world box (area + margin)."""
    lo, hi = bounds
    out = np.any((xy < lo) | (xy > hi), axis=-1)
    if np.any(out):
        k = int(np.argmax(out))
        r.fail(
            field if "{k}" not in field else field.format(k=k),
            f"expected {what} inside the world {r.fmt_xy(lo)}..{r.fmt_xy(hi)} {r.unit} "
            f"(area + margin), got {got}{r.fmt_xy(xy[k])}",
        )


def _read_building(
    r: Reader, raw: dict[str, Any], field: str, bounds: tuple[NDArray, NDArray]
) -> Building:
    r.check_keys(raw, f"{field}.", _BUILDING_KEYS)
    if "height" not in raw:
        r.missing(f"{field}.height", "height = a positive number")
    height = r.length(raw["height"], f"{field}.height", sign="positive")
    name = r.string(raw["name"], f"{field}.name") if "name" in raw else None
    rect_keys = [k for k in ("center", "size", "heading_deg") if k in raw]
    if "footprint" in raw:
        if rect_keys:
            r.fail(
                field,
                "expected either footprint or center and size, "
                f"got both (footprint and {rect_keys[0]})",
            )
        fp = raw["footprint"]
        if not isinstance(fp, list) or len(fp) < 3:
            r.expect(f"{field}.footprint", "a list of at least 3 points [[x, y], ...]", fp)
        pts = np.array([r.point(p, f"{field}.footprint[{k}]") for k, p in enumerate(fp)])
        ring = polygons.clean_ring(pts)
        # Checked in the file's unit, so a crossing is reported where the user wrote it.
        problem = polygons.ring_problem(ring / r.scale)
        if problem:
            r.fail(f"{field}.footprint", f"expected a simple polygon, got {problem}")
        _check_inside(r, f"{field}.footprint[{{k}}]", pts, bounds, "every vertex")
        return Building(footprint=ring, height_m=height, source="polygon", name=name)
    if not rect_keys:
        r.missing(field, "center and size (a rectangle) or footprint (a polygon)")
    for key in ("center", "size"):
        if key not in raw:
            r.missing(f"{field}.{key}", f"{key} = [x, y] for a rectangle")
    center = r.point(raw["center"], f"{field}.center")
    size = r.point(raw["size"], f"{field}.size", sign="positive")
    heading = math.radians(r.number(raw.get("heading_deg", 0.0), f"{field}.heading_deg"))
    corners = polygons.rectangle_corners(center, size, heading)
    _check_inside(r, field, corners, bounds, "every corner", "a corner at ")
    return Building.rectangle(center, size, heading, height_m=height, name=name)


def _read_geojson(
    r: Reader,
    rel: Any,
    lonlat_min: NDArray | None,
    base_dir: Path | Traversable | None,
    bounds: tuple[NDArray, NDArray],
) -> list[Building]:
    rel = r.string(rel, "buildings_geojson")
    if lonlat_min is None:
        r.fail(
            "buildings_geojson",
            "expected [area] lonlat_min and size to place lon/lat on the map, got min/max",
        )
    src = (base_dir if base_dir is not None else Path.cwd()).joinpath(rel)
    raw = geojson.read_bytes(src, filename=r.filename, field="buildings_geojson")
    gname = Path(rel).name
    data = geojson.parse_geojson(raw, filename=gname)
    out = []
    for where, b in geojson.buildings_from_geojson(data, lonlat_min, filename=gname):
        lo, hi = bounds
        out_of = np.any((b.footprint < lo) | (b.footprint > hi), axis=1)
        if np.any(out_of):
            xy = b.footprint[int(np.argmax(out_of))]
            raise ScenarioError(
                gname,
                where,
                f"expected a footprint inside the world {r.fmt_xy(lo)}..{r.fmt_xy(hi)} {r.unit} "
                f"(area + margin, from lonlat_min), got a vertex at {r.fmt_xy(xy)} {r.unit}",
            )
        out.append(b)
    return out


def _generate(r: Reader, raw: Any, area_min: NDArray, area_max: NDArray) -> city.CityLayout:
    """The [generate] table's town over the search area (ScenarioError for any mistake)."""
    raw = r.table(raw, "generate")
    r.check_keys(raw, "generate.", ("kind", "seed", *city.CITY_KEYS))
    kind = raw.get("kind")
    if kind is None:
        r.missing("generate.kind", " or ".join(f'"{k}"' for k in _GENERATORS))
    if kind not in _GENERATORS:
        r.expect("generate.kind", " or ".join(f'"{k}"' for k in _GENERATORS), kind)
    seed = r.whole(raw.get("seed", 0), "generate.seed", minimum=0)
    try:
        params = city.CityParams(**city.params_from_table(raw, r.scale))
        return city.generate_city(area_min, area_max, seed=seed, params=params)
    except ParameterError as e:
        # "CityParams.block_max_m: expected ..." -> the file's key, in the file's unit.
        name, _, detail = str(e).partition(": ")
        record, _, attr = name.partition(".")
        if record not in ("CityParams", "city"):
            raise  # a generated record refused: a bug in the generator, not the file
        field = "area" if attr == "area" else f"generate.{city.toml_key(attr)}"
        r.fail(field, detail)


def _read_elevation(
    r: Reader,
    terrain: dict[str, Any],
    lonlat_min: NDArray | None,
    base_dir: Path | Traversable | None,
    area: tuple[NDArray, NDArray],
    world: tuple[NDArray, NDArray, float],
) -> rasters.Elevation | None:
    """The [terrain] dsm and dtm rasters on the truth grid, or None without a dsm."""
    if "dsm" not in terrain:
        if "dtm" in terrain:
            r.missing("terrain.dsm", "dsm = a GeoTIFF path alongside dtm")
        return None
    for key in ("ground", "slope"):
        if key in terrain:
            r.fail(
                f"terrain.{key}",
                "expected no ground or slope with terrain.dsm (the rasters give it)",
            )
    if lonlat_min is None:
        r.fail(
            "terrain.dsm",
            "expected [area] lonlat_min and size to place the raster on the map, got min/max",
        )
    base = base_dir if base_dir is not None else Path.cwd()
    paths = []
    for key in ("dsm", "dtm"):
        if key not in terrain:
            paths.append(None)
            continue
        rel = r.string(terrain[key], f"terrain.{key}")
        src = base.joinpath(rel)
        if not isinstance(src, Path):
            r.fail(f"terrain.{key}", "expected a raster on the file system, got one in a package")
        paths.append(src)
    world_min, world_max, resolution = world
    grid = GridSpec.covering(world_min, world_max, resolution)
    return rasters.load_elevation(paths[0], paths[1], grid, lonlat_min, area, filename=r.filename)


def _extinction(r: Reader, value: Any, field: str) -> float:
    """A crown extinction coefficient, per the file's unit of length, in per metre."""
    k = r.number(value, field, sign="nonnegative", expected=f"a non-negative number per {r.unit}")
    k /= r.scale
    if k > MAX_EXTINCTION_PER_M:
        r.expect(field, f"at most {MAX_EXTINCTION_PER_M * r.scale:g} per {r.unit}", value)
    return k


def _read_vegetation(
    r: Reader, raw: dict[str, Any], field: str, bounds: tuple[NDArray, NDArray], default_k: float
) -> Vegetation:
    r.check_keys(raw, f"{field}.", _VEGETATION_KEYS)
    for key, what in (
        ("center", "center = [x, y]"),
        ("radius", "radius = a positive number"),
        ("height", "height = a positive number"),
    ):
        if key not in raw:
            r.missing(f"{field}.{key}", what)
    center = r.point(raw["center"], f"{field}.center")
    radius = r.length(raw["radius"], f"{field}.radius", sign="positive")
    height = r.length(raw["height"], f"{field}.height", sign="positive")
    lo, hi = bounds
    if np.any(center - radius < lo) or np.any(center + radius > hi):
        r.fail(
            f"{field}.center",
            f"expected the crown inside the world {r.fmt_xy(lo)}..{r.fmt_xy(hi)} {r.unit} "
            f"(area + margin), got center {r.fmt_xy(center)} radius {radius / r.scale:.6g}",
        )
    k = default_k
    if "extinction" in raw:
        k = _extinction(r, raw["extinction"], f"{field}.extinction")
    return Vegetation(center, radius, height, k)


def _read_fugitive(r: Reader, raw: Any, n_buildings: int) -> FugitiveSpec:
    raw = r.table(raw, "fugitive")
    r.check_keys(raw, "fugitive.", _FUGITIVE_KEYS)

    def optional(key: str, read: Any, default: float, **how: str) -> float:
        # raw[key] read as fugitive.<key>, or the model's default where it is absent.
        return read(raw[key], f"fugitive.{key}", **how) if key in raw else default

    radius = optional("radius", r.length, model.DEFAULT_SURRENDER_RADIUS_M, sign="positive")
    # How a moving fugitive moves (read only with --fugitive-moves): speed in the
    # file's length unit per s, the Poisson rate per s, the range a length, hold in s.
    motion = {
        "speed_mps": optional(
            "speed", r.length, model.DEFAULT_FUGITIVE_SPEED_MPS, sign="positive"
        ),
        "move_rate_per_s": optional(
            "move_rate", r.number, model.DEFAULT_FUGITIVE_MOVE_RATE_PER_S,
            sign="nonnegative", expected="a rate >= 0 per second",
        ),
        "move_range_m": optional(
            "move_range", r.length, model.DEFAULT_FUGITIVE_MOVE_RANGE_M, sign="positive"
        ),
        "hold_s": optional(
            "hold", r.number, model.DEFAULT_FUGITIVE_HOLD_S,
            sign="nonnegative", expected="a number of seconds >= 0",
        ),
    }  # fmt: skip
    b = raw.get("building")
    if b is None or b == "none":
        return FugitiveSpec(building=b, radius_m=radius, **motion)
    if n_buildings:
        what = f'"none" or a building index 0..{n_buildings - 1} ([[buildings]], then GeoJSON)'
    else:
        what = '"none" or no building key (the scenario has no buildings)'
    if not isinstance(b, int) or isinstance(b, bool) or not 0 <= b < n_buildings:
        r.expect("fugitive.building", what, b)
    return FugitiveSpec(building=b, radius_m=radius, **motion)


def _read_aircraft(
    r: Reader,
    raw: dict[str, Any],
    field: str,
    terrain: tuple[float, NDArray, NDArray],
    area_center: NDArray,
    surface: rasters.Elevation | None = None,
) -> AircraftStart:
    """One [[aircraft]] table; ``terrain`` is (ground at area_min, slope, area_min),
    ``surface`` the elevation rasters if any (then their ground is used)."""
    r.check_keys(raw, f"{field}.", _AIRCRAFT_KEYS)
    if "start" not in raw:
        r.missing(f"{field}.start", "start = [x, y, z]")
    start = r.point(raw["start"], f"{field}.start", 3)
    ground0, slope, area_min = terrain
    if surface is not None:
        ground = float(surface.ground_height(start[:2]))
    else:
        ground = ground0 + float(np.dot(slope, start[:2] - area_min))
    if start[2] < ground:
        r.fail(
            f"{field}.start",
            f"expected z at or above the ground ({ground / r.scale:.6g} {r.unit}), "
            f"got {show(raw['start'])}",
        )
    if "heading_deg" in raw:
        heading = math.radians(r.number(raw["heading_deg"], f"{field}.heading_deg"))
    else:
        # The paper's start: sensors facing away from the area.
        away = start[:2] - area_center
        heading = math.atan2(away[1], away[0]) if np.any(away != 0) else 0.0
    sensor = raw.get("sensor", "laser")
    if sensor not in model.SENSOR_KINDS:
        r.expect(f"{field}.sensor", " or ".join(f'"{s}"' for s in model.SENSOR_KINDS), sensor)
    return AircraftStart(start, heading, sensor)
