"""The scenario data model: what a scenario file describes, in SI, frozen.

Everything here is ground truth: only the simulator (``swarmsearch.sim``) and the
truth-side sensors see it, never an aircraft's brain (DESIGN.md, decentralization).
Lengths are metres, angles radians, positions local ENU (x east, y north, z up).

The classes validate themselves at construction (a
:class:`~swarmsearch.errors.ParameterError` naming the record and the attribute), so
scenarios built in code are as safe as loaded ones; the loader checks the same things
first to give file-and-field messages.

A scenario changed for one run (its team size, sensors, the fugitive's building) is
made by :mod:`swarmsearch.world.variants`; files are read by
:mod:`swarmsearch.world.loader`, the truth raster built by :mod:`swarmsearch.world.raster`.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsearch import paper
from swarmsearch.geometry.frames import wrap_angle
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.validate import finite, nonnegative, one_of, positive, refuse
from swarmsearch.world import polygons
from swarmsearch.world.elevation import Elevation

SENSOR_KINDS: tuple[str, ...] = ("laser", "camera", "laser+camera")
"""Sensors an aircraft may carry. ``"camera"`` joins when its model exists."""

BUILDING_SOURCES = ("rectangle", "polygon", "geojson")
"""Where a building's footprint came from."""

DEFAULT_RESOLUTION_M = 0.5
"""Truth raster cell, m: six times finer than the paper's 10 ft map cell (Table 1),
so map cells average several truth cells and walls are placed to 0.25 m."""

MAX_RESOLUTION_M = paper.MAP_RESOLUTION_M
"""Coarsest truth raster cell, m: the paper's 10 ft map cell (3.048 m). The truth is what the maps
are scored against and what the sensors see, so it is never coarser than the map (a
500 m cell made the whole town one cell and still flew)."""

DEFAULT_MARGIN_M = 80.0
"""World beyond the search area on each side, m: more than the 200 ft (60.96 m)
sensor range (Table 1), so an aircraft outside the area still sees modelled ground."""

DEFAULT_SURRENDER_RADIUS_M = 15.0
"""The fugitive surrenders when an aircraft comes this close, m. The paper says only
"within a specified radius"; 15 m is this project's choice (about 50 ft)."""

DEFAULT_FUGITIVE_SPEED_MPS = 1.5
"""How fast a moving fugitive runs between buildings (``--fugitive-moves``), m/s: a brisk
walk, this project's choice (the paper's fugitive never moves; docs/fugitive.md)."""

DEFAULT_FUGITIVE_MOVE_RATE_PER_S = 1.0 / 120.0
"""How often a moving fugitive decides to run, per s (a Poisson rate: once in two
minutes on average); he runs only when no aircraft can see him leave."""

DEFAULT_FUGITIVE_MOVE_RANGE_M = 60.0
"""A moving fugitive runs to another building whose centre is at most this far, m."""

DEFAULT_FUGITIVE_HOLD_S = 30.0
"""With a moving fugitive, how long the run goes on after he is found, s: the time in
which CORRAL must keep him in sight (the result reports the share it did)."""

DEFAULT_START_OFFSET_M = 40.0
"""Default aircraft start: this far west and south of the area's south-west corner, m."""

MAX_SLOPE = 0.3
"""Steepest ground gradient a scenario may ask for, m per m (about 16.7 degrees): a
plane tilted more than this is no village site, and a 10 ft (3.048 m, Table 1) map
cell would then span about a metre of ground rise, a third of the threshold height."""

DEFAULT_START_HEADING_RAD = math.radians(225.0)
"""Default start heading, facing south-west, away from the area (the paper starts the
aircraft "with sensors oriented away from the area")."""


def _frozen(
    record: object, values: ArrayLike, shape: tuple[int | None, ...], name: str
) -> NDArray[np.float64]:
    """A read-only float64 copy of ``values`` for ``record.name``, checked for shape
    and finiteness."""
    a = np.array(values, dtype=float)
    if a.ndim != len(shape) or any(
        s is not None and n != s for n, s in zip(a.shape, shape, strict=False)
    ):
        want = "x".join("K" if s is None else str(s) for s in shape)
        refuse(record, name, f"expected an array of shape ({want}), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        refuse(record, name, f"expected finite numbers, got {a.tolist()}")
    a.setflags(write=False)
    return a


def _floats(record: object, *names: str) -> None:
    """Store each named number as a Python float (numpy scalars too).

    A value that is no number is left as it is, for the check after this to refuse.
    """
    for name in names:
        v = getattr(record, name)
        if isinstance(v, numbers.Real) and not isinstance(v, bool):
            object.__setattr__(record, name, float(v))


def _ring(record: object, values: ArrayLike, name: str, *, ccw: bool) -> NDArray[np.float64]:
    """A simple polygon's ring for ``record.name``, oriented counterclockwise or not."""
    # The shape first: clean_ring reshapes, which would hide a wrong column count.
    ring = _frozen(record, values, (None, 2), name)
    ring = _frozen(record, polygons.clean_ring(ring), (None, 2), name)
    problem = polygons.ring_problem(ring)
    if problem:
        refuse(record, name, f"expected a simple polygon, got {problem}")
    if (polygons.signed_area(ring) > 0) != ccw:
        ring = _frozen(record, ring[::-1], (None, 2), name)
    return ring


def _same(a: Any, b: Any) -> bool:
    """Structural equality that understands ndarrays inside tuples and dicts."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (
            isinstance(a, np.ndarray)
            and isinstance(b, np.ndarray)
            and a.shape == b.shape
            and bool(np.array_equal(a, b))
        )
    if isinstance(a, tuple | list) and isinstance(b, tuple | list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return bool(a == b)


class _ArrayEq:
    """Mixin: dataclass equality field by field, arrays compared by value."""

    def __eq__(self, other: object) -> bool:
        if type(self) is not type(other):
            return NotImplemented
        return all(
            _same(getattr(self, f), getattr(other, f))
            for f in self.__dataclass_fields__  # type: ignore[attr-defined]
        )

    __hash__ = None  # type: ignore[assignment]  # arrays inside: not hashable


@dataclass(frozen=True, eq=False, kw_only=True)
class Building(_ArrayEq):
    """A building: a flat-roofed prism over a simple polygon (holes allowed).

    Attributes
    ----------
    footprint : ndarray of shape (K, 2), float64
        Outer ring, metres, counterclockwise, each vertex once (a clockwise ring
        given at construction is reversed).
    height_m : float
        Roof height above the ground, metres (> 0).
    source : {"rectangle", "polygon", "geojson"}
        Where the footprint came from.
    holes : tuple of ndarray of shape (K_i, 2)
        Interior rings (courtyards), clockwise, each inside the outer ring.
    center, size : ndarray of shape (2,) or None
        For rectangles only: centre (x, y) and (length, width), metres.
    heading_rad : float or None
        For rectangles only: direction of the length axis, radians CCW from east,
        wrapped to [-pi, pi).
    name : str or None
        A label for people (plots, logs); nothing depends on it.

    >>> b = Building.rectangle([10.0, 5.0], [8.0, 6.0], 0.0, height_m=4.0)
    >>> b.area_m2, b.footprint.shape, b.source
    (48.0, (4, 2), 'rectangle')
    """

    footprint: NDArray[np.float64]
    height_m: float
    source: Literal["rectangle", "polygon", "geojson"] = "polygon"
    holes: tuple[NDArray[np.float64], ...] = ()
    center: NDArray[np.float64] | None = None
    size: NDArray[np.float64] | None = None
    heading_rad: float | None = None
    name: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "footprint", _ring(self, self.footprint, "footprint", ccw=True))
        holes = tuple(_ring(self, h, f"holes[{i}]", ccw=False) for i, h in enumerate(self.holes))
        object.__setattr__(self, "holes", holes)
        _floats(self, "height_m")
        positive(self, "height_m")
        one_of(self, "source", BUILDING_SOURCES)
        rect_parts = (self.center, self.size, self.heading_rad)
        if self.source == "rectangle":
            if any(p is None for p in rect_parts):
                refuse(self, "source", "a rectangle needs center, size and heading_rad")
            object.__setattr__(self, "center", _frozen(self, self.center, (2,), "center"))
            size = _frozen(self, self.size, (2,), "size")
            if np.any(size <= 0):
                refuse(self, "size", f"expected two positive numbers, got {size.tolist()}")
            object.__setattr__(self, "size", size)
            object.__setattr__(self, "heading_rad", float(wrap_angle(float(self.heading_rad))))
        elif any(p is not None for p in rect_parts):
            refuse(
                self,
                "source",
                f"center, size and heading_rad are for rectangles, not {self.source}",
            )

    @classmethod
    def rectangle(
        cls,
        center: ArrayLike,
        size: ArrayLike,
        heading_rad: float,
        *,
        height_m: float,
        name: str | None = None,
    ) -> Building:
        """A rectangle of (length, width) ``size``, its length along ``heading_rad``."""
        corners = polygons.rectangle_corners(center, size, heading_rad)
        return cls(
            footprint=corners,
            height_m=height_m,
            source="rectangle",
            center=np.asarray(center, dtype=float),
            size=np.asarray(size, dtype=float),
            heading_rad=heading_rad,
            name=name,
        )

    @property
    def area_m2(self) -> float:
        """Footprint area (outer ring minus holes), m^2."""
        return polygons.polygon_area(self.footprint, self.holes)

    @property
    def centroid(self) -> NDArray[np.float64]:
        """Area centroid of the footprint, metres, shape (2,)."""
        return polygons.polygon_centroid(self.footprint, self.holes)

    @property
    def bbox(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Axis-aligned bounds (xy_min, xy_max) of the footprint, metres, each shape (2,)."""
        return self.footprint.min(axis=0), self.footprint.max(axis=0)


@dataclass(frozen=True, eq=False)
class Vegetation(_ArrayEq):
    """A bush or tree: a round crown, modelled in the raster as a half-ellipsoid dome.

    Attributes
    ----------
    center : ndarray of shape (2,), float64
        Centre (x, y), metres.
    radius_m : float
        Crown radius, metres (> 0).
    height_m : float
        Top above the ground, metres (> 0).
    extinction_per_m : float
        How porous the crown is to a laser: a beam inside it returns from it with
        probability ``1 - exp(-k s)`` over a path of ``s`` metres, else goes on
        (docs/vegetation.md). 0 (default): a solid dome, as the truth DSM draws it.
    """

    center: NDArray[np.float64]
    radius_m: float
    height_m: float
    extinction_per_m: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _frozen(self, self.center, (2,), "center"))
        _floats(self, "radius_m", "height_m", "extinction_per_m")
        positive(self, "radius_m", "height_m")
        nonnegative(self, "extinction_per_m")

    @property
    def porous(self) -> bool:
        """Whether a laser may pass through the crown (``extinction_per_m > 0``)."""
        return self.extinction_per_m > 0


@dataclass(frozen=True)
class FugitiveSpec:
    """Where the fugitive hides and how close an aircraft must come for him to surrender.

    Attributes
    ----------
    building : int, None or "none"
        Index into ``Scenario.buildings``; None: drawn from the run's seed (see
        :func:`~swarmsearch.world.variants.draw_fugitive_building`); ``"none"``:
        nobody hides (a mapping-only run).
    radius_m : float
        Surrender radius, metres (> 0).
    speed_mps : float
        With ``--fugitive-moves``: his running speed, m/s (> 0).
    move_rate_per_s : float
        With ``--fugitive-moves``: how often he decides to run, per s (a Poisson
        rate, >= 0; 0: he never runs).
    move_range_m : float
        With ``--fugitive-moves``: he runs to another building whose centre is at
        most this far from his own building's, m (> 0; the nearest other one if none).
    hold_s : float
        With ``--fugitive-moves``: how long the run goes on once he is found, s
        (>= 0), the time CORRAL must keep him in sight.

    The last four are read only when the fugitive moves (:mod:`swarmsearch.sim.
    fugitive_motion`); the paper's fugitive stays in his building.
    """

    building: int | Literal["none"] | None = None
    radius_m: float = DEFAULT_SURRENDER_RADIUS_M
    speed_mps: float = DEFAULT_FUGITIVE_SPEED_MPS
    move_rate_per_s: float = DEFAULT_FUGITIVE_MOVE_RATE_PER_S
    move_range_m: float = DEFAULT_FUGITIVE_MOVE_RANGE_M
    hold_s: float = DEFAULT_FUGITIVE_HOLD_S

    def __post_init__(self) -> None:
        b = self.building
        ok = (
            b is None
            or b == "none"
            or (isinstance(b, int | np.integer) and not isinstance(b, bool))
        )
        if not ok or (b not in (None, "none") and int(b) < 0):  # type: ignore[arg-type]
            refuse(self, "building", f'expected a building index >= 0, None or "none", got {b!r}')
        if isinstance(b, np.integer):
            object.__setattr__(self, "building", int(b))
        _floats(self, "radius_m", "speed_mps", "move_rate_per_s", "move_range_m", "hold_s")
        positive(self, "radius_m", "speed_mps", "move_range_m")
        nonnegative(self, "move_rate_per_s", "hold_s")


@dataclass(frozen=True, eq=False)
class AircraftStart(_ArrayEq):
    """One aircraft's initial pose and payload.

    Attributes
    ----------
    position : ndarray of shape (3,), float64
        Start position (x, y, z), metres, local ENU.
    heading_rad : float
        Initial yaw, radians CCW from east, wrapped to [-pi, pi).
    sensor : str
        One of :data:`SENSOR_KINDS`.
    """

    position: NDArray[np.float64]
    heading_rad: float
    sensor: str = "laser"

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _frozen(self, self.position, (3,), "position"))
        _floats(self, "heading_rad")
        finite(self, "heading_rad")
        object.__setattr__(self, "heading_rad", float(wrap_angle(self.heading_rad)))
        one_of(self, "sensor", SENSOR_KINDS)


def default_aircraft(
    area_min: ArrayLike, ground_m: float, slope: ArrayLike = (0.0, 0.0)
) -> AircraftStart:
    """The aircraft used when a scenario lists none.

    It starts 40 m west and 40 m south of the area's south-west corner at the paper's
    mapping altitude (75 ft above the ground under it, Table 1), facing south-west,
    away from the area, with the laser.

    Parameters
    ----------
    area_min : array_like of shape (2,)
        The search area's south-west corner, metres.
    ground_m : float
        Ground height at ``area_min``, metres.
    slope : array_like of shape (2,), optional
        Ground gradient (dz/dx, dz/dy), m per m (see :attr:`Scenario.slope`).

    >>> a = default_aircraft([0.0, 0.0], 0.0)
    >>> a.position.tolist(), round(math.degrees(a.heading_rad))
    ([-40.0, -40.0, 22.86], -135)
    >>> default_aircraft([0.0, 0.0], 0.0, slope=(0.1, 0.0)).position.tolist()
    [-40.0, -40.0, 18.86]
    """
    lo = np.asarray(area_min, dtype=float)
    xy = lo - DEFAULT_START_OFFSET_M
    ground = float(ground_m) + float(np.dot(np.asarray(slope, dtype=float), xy - lo))
    z = ground + paper.MAPPING_ALTITUDE_M
    return AircraftStart(np.array([xy[0], xy[1], z]), DEFAULT_START_HEADING_RAD, "laser")


@dataclass(frozen=True, eq=False, kw_only=True)
class Scenario(_ArrayEq):
    """A complete scenario: the search area, the truth terrain, the fugitive, the aircraft.

    Attributes
    ----------
    name : str
    area_min, area_max : ndarray of shape (2,), float64
        The search area's south-west and north-east corners, metres, local ENU.
    path : Path or None
        The TOML file it was loaded from (None when built in code).
    units_in_file : {"m", "ft"}
        The length unit the file used; every length here is already metres.
    resolution_m : float
        Truth raster cell, metres.
    margin_m : float
        World extent beyond the area on each side, metres (>= 0).
    ground_m : float
        Ground height at the area's south-west corner ``area_min``, metres (the flat
        ground height when ``slope`` is zero).
    slope : ndarray of shape (2,), float64
        Ground gradient (dz/dx, dz/dy), m per m, magnitude below :data:`MAX_SLOPE`;
        default (0, 0). The ground is the plane
        ``ground_m + slope[0] * (x - area_min[0]) + slope[1] * (y - area_min[1])``
        (:meth:`ground_height`). Building and vegetation heights are above the
        ground under each point, so a roof is parallel to the slope.
    buildings : tuple of Building
        The [[buildings]] tables in file order, then the GeoJSON features.
    vegetation : tuple of Vegetation
    fugitive : FugitiveSpec
    aircraft : tuple of AircraftStart
        At least one; an empty tuple becomes :func:`default_aircraft`.
    lonlat_min : ndarray of shape (2,) or None
        WGS84 (lon, lat) degrees of the area's south-west corner (the local ENU
        origin) when the scenario is geo-referenced.
    description : str
        One line for listings.
    elevation : Elevation or None
        The surface and ground from GeoTIFF rasters (``[terrain] dsm``, ``dtm``) on the
        truth grid, or None for the plane of ``ground_m`` and ``slope``. With it
        ``slope`` is zero, ``ground_m`` is its ground at ``area_min``, and the truth
        DSM is its ``dsm`` (buildings and vegetation are not drawn on it: the raster
        holds them; buildings still give ``building_id`` for scoring).
    network, parameters : dict
        Raw tables passed through for the comms and mission code (no unit conversion;
        read ``units_in_file`` to interpret them).

    >>> s = Scenario(name="empty", area_min=np.zeros(2), area_max=np.array([50.0, 40.0]))
    >>> s.area_size.tolist(), s.world_min.tolist(), len(s.aircraft)
    ([50.0, 40.0], [-80.0, -80.0], 1)
    """

    name: str
    area_min: NDArray[np.float64]
    area_max: NDArray[np.float64]
    path: Path | None = None
    units_in_file: Literal["m", "ft"] = "m"
    resolution_m: float = DEFAULT_RESOLUTION_M
    margin_m: float = DEFAULT_MARGIN_M
    ground_m: float = 0.0
    slope: NDArray[np.float64] = field(default_factory=lambda: np.zeros(2))
    buildings: tuple[Building, ...] = ()
    vegetation: tuple[Vegetation, ...] = ()
    fugitive: FugitiveSpec = field(default_factory=FugitiveSpec)
    aircraft: tuple[AircraftStart, ...] = ()
    lonlat_min: NDArray[np.float64] | None = None
    description: str = ""
    elevation: Elevation | None = None
    network: dict[str, Any] = field(default_factory=dict)
    parameters: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        lo = _frozen(self, self.area_min, (2,), "area_min")
        hi = _frozen(self, self.area_max, (2,), "area_max")
        if np.any(hi <= lo):
            refuse(self, "area", f"expected min < max, got min {lo.tolist()}, max {hi.tolist()}")
        object.__setattr__(self, "area_min", lo)
        object.__setattr__(self, "area_max", hi)
        one_of(self, "units_in_file", ("m", "ft"))
        _floats(self, "resolution_m", "margin_m", "ground_m")
        positive(self, "resolution_m")
        if self.resolution_m > MAX_RESOLUTION_M:
            refuse(self, "resolution", f"expected a truth cell of at most {MAX_RESOLUTION_M:g} m "
                   f"(the paper's 10 ft map cell), got {self.resolution_m:g} m")  # fmt: skip
        nonnegative(self, "margin_m")
        finite(self, "ground_m")
        slope = _frozen(self, self.slope, (2,), "slope")
        if not math.hypot(*slope) < MAX_SLOPE:
            refuse(
                self,
                "slope",
                f"expected a gradient of magnitude below {MAX_SLOPE}, got {slope.tolist()}",
            )
        object.__setattr__(self, "slope", slope)
        object.__setattr__(self, "buildings", tuple(self.buildings))
        object.__setattr__(self, "vegetation", tuple(self.vegetation))
        w_lo, w_hi = self.world_min, self.world_max
        for i, b in enumerate(self.buildings):
            if np.any(b.footprint < w_lo) or np.any(b.footprint > w_hi):
                refuse(self, f"buildings[{i}]", "footprint leaves the world (area + margin)")
        for i, v in enumerate(self.vegetation):
            if np.any(v.center - v.radius_m < w_lo) or np.any(v.center + v.radius_m > w_hi):
                refuse(self, f"vegetation[{i}]", "crown leaves the world (area + margin)")
        fb = self.fugitive.building
        if isinstance(fb, int) and fb >= len(self.buildings):
            n = len(self.buildings)
            refuse(self, "fugitive.building", f"expected an index below {n}, got {fb}")
        if self.elevation is not None:
            if np.any(slope != 0):
                refuse(self, "slope", "expected no slope with an elevation raster")
            if not isinstance(self.elevation, Elevation):
                refuse(self, "elevation", f"expected an Elevation, got {self.elevation!r}")
            # The truth raster takes the DSM as it is: it must be on the world's grid.
            grid = GridSpec.covering(self.world_min, self.world_max, self.resolution_m)
            if self.elevation.grid != grid:
                refuse(self, "elevation", f"expected rasters on the world's grid {grid}")
        if self.aircraft:
            aircraft = tuple(self.aircraft)
        elif self.elevation is not None:
            # 75 ft above the raster's ground under the default start, not at area_min.
            start = lo - DEFAULT_START_OFFSET_M
            aircraft = (default_aircraft(lo, float(self.elevation.ground_height(start)), slope),)
        else:
            aircraft = (default_aircraft(lo, self.ground_m, slope),)
        object.__setattr__(self, "aircraft", aircraft)
        if self.lonlat_min is not None:
            lonlat = _frozen(self, self.lonlat_min, (2,), "lonlat_min")
            object.__setattr__(self, "lonlat_min", lonlat)
        object.__setattr__(self, "network", dict(self.network))
        object.__setattr__(self, "parameters", dict(self.parameters))

    @property
    def area_size(self) -> NDArray[np.float64]:
        """Search area (width east, height north), metres, shape (2,)."""
        return self.area_max - self.area_min

    @property
    def area_center(self) -> NDArray[np.float64]:
        """Centre of the search area, metres, shape (2,)."""
        return 0.5 * (self.area_min + self.area_max)

    def ground_height(self, xy: ArrayLike) -> NDArray[np.float64]:
        """Ground height under world points (the plane of ``ground_m`` and ``slope``,
        or the elevation raster's ground, bilinear, when there is one).

        Parameters
        ----------
        xy : array_like of shape (..., 2)
            World (x, y), metres; anywhere (the plane continues beyond the world).

        Returns
        -------
        ndarray of shape (...), float64
            Ground height, metres.

        >>> s = Scenario(name="s", area_min=np.array([10.0, 0.0]), area_max=np.full(2, 50.0),
        ...              ground_m=2.0, slope=np.array([0.1, -0.05]))
        >>> s.ground_height([[10.0, 0.0], [20.0, 40.0]]).tolist()
        [2.0, 1.0]
        """
        if self.elevation is not None:
            return self.elevation.ground_height(xy)
        p = np.asarray(xy, dtype=float)
        d = p - self.area_min
        return self.ground_m + self.slope[0] * d[..., 0] + self.slope[1] * d[..., 1]

    @property
    def world_min(self) -> NDArray[np.float64]:
        """South-west corner of the modelled world (area minus margin), metres, shape (2,)."""
        return self.area_min - self.margin_m

    @property
    def world_max(self) -> NDArray[np.float64]:
        """North-east corner of the modelled world (area plus margin), metres, shape (2,)."""
        return self.area_max + self.margin_m
