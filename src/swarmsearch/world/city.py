"""A generated town: a street grid of blocks with buildings along the block edges.

This is a GENERATOR, not a survey: every street, parcel and building is drawn from a
seed (the same seed and parameters give the same town, bit for bit). It models what
a low/mid-rise town looks like from 75 ft, so the mapping and search have a realistic
amount of work:

- **Streets**: a grid of street centrelines, north-south and east-west, the area's
  edges included. Blocks are drawn between ``block_size`` (default 80-150 m, kerb to
  kerb), then scaled together so the grid fills the area. Every ``avenue_every``-th
  interior line is an avenue (``avenue_width``), the others are streets
  (``street_width``). Irregularity: each interior line's two ends are moved across it
  by up to ``irregularity`` metres, independently, so the streets are slightly tilted
  and the blocks are quadrilaterals, not all rectangles.
- **Blocks**: the area minus the streets (shapely). A fraction ``park_fraction`` are
  parks (no buildings; low bushes when ``trees``).
- **Parcels**: each block edge is walked from corner to corner; each parcel is vacant
  (``vacant_fraction``) or holds one building facing the street, set back from the
  kerb by ``setback`` (default 3-6 m), with a side gap of at least ``min_gap`` to the
  next building (default 7 m: at the paper's 10 ft map cell two buildings closer than
  about two cells would merge into one blob, and the search would see one object).
- **Footprints**: houses (frontage 8-16 m, depth 9-15 m), mid-size buildings (14-30 m
  by 12-22 m) and large ones (24-40 m square-ish), clipped to ``footprint``
  (default 8-40 m). Mid and large ones are L-shaped with probability ``l_shapes``;
  large ones have a courtyard (a hole, at least 8 m across) with probability
  ``courtyards``. Each follows its street's direction. A candidate that leaves the
  block (less the smallest setback) or comes closer than ``min_gap`` to a building
  already placed is shrunk once, then given up (the parcel stays empty).
- **Heights**: ``storey_height`` (3.2 m) a storey plus up to 1 m of roof/parapet;
  1 to ``max_storeys`` (5) storeys, binomial, taller toward the area's centre (a
  downtown). With the defaults every roof is below 17 m, under the 75 ft (22.86 m)
  mapping altitude.
- **Vegetation**: bushes in parks, all below the 10 ft (3.048 m) detection threshold
  (street trees taller than that would be buildings to the paper's detector).

Not modelled: terraced (touching) rows, pitched roofs, street furniture, cars, trees
over roofs, curved streets. The order of the buildings (the index the fugitive's
``building`` uses) is block by block, the blocks by their centroid's northing (then
easting), each block's edges counterclockwise from its first kerb corner.

Use it from a scenario file with a ``[generate]`` table (:mod:`swarmsearch.world`,
built-in ``city``), or in code with :func:`generate_city`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from swarmsearch.errors import ParameterError
from swarmsearch.validate import refuse
from swarmsearch.world.scenario import Building, Vegetation

__all__ = ["CITY_KEYS", "CityLayout", "CityParams", "generate_city"]

_BUSH_MAX_M = 2.8
"""Tallest park bush, m: below the 10 ft (3.048 m) threshold of building detection."""

_COURTYARD_MIN_M = 8.0
"""Smallest courtyard side, m: a smaller hole is a light well, not a courtyard."""


@dataclass(frozen=True)
class CityParams:
    """The generator's parameters (see the module docstring); metres unless said.

    Attributes
    ----------
    block_min_m, block_max_m : float
        Range of block sides, kerb to kerb, before the grid is scaled to the area.
    street_width_m, avenue_width_m : float
        Kerb-to-kerb width of a street and of an avenue.
    avenue_every : int
        Every n-th interior grid line is an avenue; 0: none.
    irregularity_m : float
        Largest sideways move of each end of an interior street line.
    setback_min_m, setback_max_m : float
        Range of a building's distance from the kerb.
    min_gap_m : float
        Smallest distance between two buildings' footprints.
    footprint_min_m, footprint_max_m : float
        Range of a footprint's frontage and depth.
    max_storeys : int
        Tallest building, storeys (>= 1).
    storey_height_m : float
        Height of one storey.
    park_fraction, vacant_fraction, l_shapes, courtyards : float
        Probabilities in [0, 1): a block is a park, a parcel is vacant, a mid/large
        building is L-shaped, a large building has a courtyard.
    trees : bool
        Low bushes in the parks.

    >>> CityParams(block_min_m=200.0, block_max_m=100.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    swarmsearch.errors.ParameterError: CityParams.block_max_m: expected a range with max >= ...
    """

    block_min_m: float = 80.0
    block_max_m: float = 150.0
    street_width_m: float = 14.0
    avenue_width_m: float = 22.0
    avenue_every: int = 4
    irregularity_m: float = 6.0
    setback_min_m: float = 3.0
    setback_max_m: float = 6.0
    min_gap_m: float = 7.0
    footprint_min_m: float = 8.0
    footprint_max_m: float = 40.0
    max_storeys: int = 5
    storey_height_m: float = 3.2
    park_fraction: float = 0.05
    vacant_fraction: float = 0.1
    l_shapes: float = 0.2
    courtyards: float = 0.4
    trees: bool = True

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.type == "bool":
                if not isinstance(v, bool):
                    refuse(self, f.name, f"expected true or false, got {v!r}")
                continue
            ok = isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool)
            if f.type == "int":
                ok = ok and float(v).is_integer()
            if not ok or not math.isfinite(v):
                refuse(self, f.name, f"expected a number, got {v!r}")
        self._at_least("block_min_m", 30.0, "m (a block must hold a building on each side)")
        self._relation("block_max_m", "block_min_m")
        self._at_least("street_width_m", 3.0, "m")
        self._at_least("avenue_width_m", 3.0, "m")
        self._at_least("avenue_every", 0, "")
        self._at_least("irregularity_m", 0.0, "m")
        if self.irregularity_m > 0.25 * self.block_min_m:
            refuse(
                self,
                "irregularity_m",
                "expected at most a quarter of the smallest block "
                f"({0.25 * self.block_min_m:g} m), got {self.irregularity_m:g}",
            )
        self._at_least("setback_min_m", 0.0, "m")
        self._relation("setback_max_m", "setback_min_m")
        self._at_least("min_gap_m", 1.0, "m (buildings must stay separate objects)")
        self._at_least("footprint_min_m", 4.0, "m")
        self._relation("footprint_max_m", "footprint_min_m")
        if 2 * (self.setback_max_m + self.footprint_min_m) > self.block_min_m:
            refuse(
                self,
                "block_min_m",
                "expected the smallest block at least 2 * (largest setback + smallest "
                f"footprint) = {2 * (self.setback_max_m + self.footprint_min_m):g} m, "
                f"got {self.block_min_m:g}",
            )
        self._at_least("max_storeys", 1, "")
        if self.max_storeys > 40:
            refuse(self, "max_storeys", f"expected at most 40, got {self.max_storeys}")
        self._at_least("storey_height_m", 2.0, "m")
        for name in ("park_fraction", "vacant_fraction", "l_shapes", "courtyards"):
            v = getattr(self, name)
            if not 0.0 <= v < 1.0:
                refuse(self, name, f"expected a probability in [0, 1), got {v!r}")

    def _at_least(self, name: str, low: float, unit: str) -> None:
        v = getattr(self, name)
        if v < low:
            refuse(self, name, f"expected at least {low:g} {unit}".rstrip() + f", got {v!r}")

    def _relation(self, hi: str, lo: str) -> None:
        if getattr(self, hi) < getattr(self, lo):
            low, high = getattr(self, lo), getattr(self, hi)
            refuse(self, hi, f"expected a range with max >= min, got min {low:g}, max {high:g}")


CITY_KEYS: dict[str, tuple[str, ...]] = {
    "block_size": ("block_min_m", "block_max_m"),
    "street_width": ("street_width_m",),
    "avenue_width": ("avenue_width_m",),
    "avenue_every": ("avenue_every",),
    "irregularity": ("irregularity_m",),
    "setback": ("setback_min_m", "setback_max_m"),
    "min_gap": ("min_gap_m",),
    "footprint": ("footprint_min_m", "footprint_max_m"),
    "max_storeys": ("max_storeys",),
    "storey_height": ("storey_height_m",),
    "park_fraction": ("park_fraction",),
    "vacant_fraction": ("vacant_fraction",),
    "l_shapes": ("l_shapes",),
    "courtyards": ("courtyards",),
    "trees": ("trees",),
}
"""The ``[generate]`` keys of a city (TOML) and the :class:`CityParams` fields each
sets: a range key (``block_size = [80, 150]``) sets two. Lengths are in the file's
unit; counts (``avenue_every``, ``max_storeys``) and probabilities have none."""

LENGTH_KEYS = frozenset(
    {"block_size", "street_width", "avenue_width", "irregularity", "setback", "min_gap"}
    | {"footprint", "storey_height"}
)
"""The :data:`CITY_KEYS` that are lengths (scaled by the file's ``units``)."""


def toml_key(field_name: str) -> str:
    """The ``[generate]`` key that sets a :class:`CityParams` field.

    >>> toml_key("setback_max_m")
    'setback'
    """
    for key, names in CITY_KEYS.items():
        if field_name in names:
            return key
    return field_name


@dataclass(frozen=True)
class CityLayout:
    """What :func:`generate_city` made.

    Attributes
    ----------
    buildings : tuple of Building
        In block order (see the module docstring).
    vegetation : tuple of Vegetation
    blocks : tuple of ndarray of shape (K, 2)
        Each block's outer ring (kerb line), metres, counterclockwise, parks included.
    parks : tuple of int
        Indices into ``blocks`` of the parks.
    """

    buildings: tuple[Building, ...]
    vegetation: tuple[Vegetation, ...]
    blocks: tuple[NDArray[np.float64], ...]
    parks: tuple[int, ...]


def generate_city(
    area_min: ArrayLike,
    area_max: ArrayLike,
    *,
    seed: int = 0,
    params: CityParams | None = None,
) -> CityLayout:
    """A town filling the area ``area_min``..``area_max`` (metres, ENU), from ``seed``.

    Parameters
    ----------
    area_min, area_max : array_like of shape (2,)
        The area's south-west and north-east corners, metres. The area's edges are
        street centrelines, so every building is at least half a street plus the
        smallest setback inside it.
    seed : int
        Seed of the generator's own ``numpy.random.default_rng`` (>= 0).
    params : CityParams, optional
        Default: ``CityParams()``.

    Returns
    -------
    CityLayout

    Raises
    ------
    ParameterError
        The area is smaller than one block and its streets, or ``seed`` is no
        integer >= 0 (the loader reports both as the file's ``[generate]`` fields).

    >>> town = generate_city([0, 0], [400, 400], seed=1)
    >>> len(town.buildings) > 50, len(town.blocks)
    (True, 9)
    """
    p = params if params is not None else CityParams()
    lo = np.asarray(area_min, dtype=float)
    hi = np.asarray(area_max, dtype=float)
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ParameterError(f"city.seed: expected a whole number >= 0, got {seed!r}")
    need = p.block_min_m + 2 * p.street_width_m
    if np.any(hi - lo < need):
        size = (hi - lo).tolist()
        raise ParameterError(
            f"city.area: expected at least {need:g} m a side (one block and its streets), "
            f"got {size[0]:g} x {size[1]:g} m"
        )
    rng = np.random.default_rng(int(seed))
    streets = [
        _street_band(pos, width, axis, jitter, lo, hi)
        for axis in (0, 1)
        for pos, width, jitter in _grid_lines(rng, p, float(lo[axis]), float(hi[axis]))
    ]
    town = shapely.difference(shapely.box(*lo, *hi), shapely.union_all(streets))
    pieces = [g for g in shapely.get_parts(town) if g.area > p.footprint_min_m**2]
    # A fixed order (by northing, then easting) whatever order GEOS returns them in.
    pieces.sort(key=lambda g: (round(g.centroid.y, 3), round(g.centroid.x, 3)))
    centre, reach = 0.5 * (lo + hi), 0.5 * float(np.hypot(*(hi - lo)))

    buildings: list[Building] = []
    vegetation: list[Vegetation] = []
    blocks: list[NDArray[np.float64]] = []
    parks: list[int] = []
    for block in pieces:
        block = shapely.orient_polygons(block)  # exterior counterclockwise
        ring = np.asarray(block.exterior.coords)[:-1]
        blocks.append(ring)
        if rng.random() < p.park_fraction:
            parks.append(len(blocks) - 1)
            if p.trees:
                vegetation += _park_bushes(rng, block)
            continue
        buildings += _block_buildings(rng, p, block, ring, centre, reach, len(buildings))
    return CityLayout(tuple(buildings), tuple(vegetation), tuple(blocks), tuple(parks))


def _grid_lines(
    rng: np.random.Generator, p: CityParams, lo: float, hi: float
) -> list[tuple[float, float, tuple[float, float]]]:
    """Street centrelines across one axis: (position, width, end offsets), the edges included."""
    length = hi - lo
    mean = 0.5 * (p.block_min_m + p.block_max_m)
    n = max(1, round((length - p.street_width_m) / (mean + p.street_width_m)))

    def width(k: int) -> float:
        inner = 0 < k < n
        avenue = p.avenue_every > 0 and inner and k % p.avenue_every == 0
        return p.avenue_width_m if avenue else p.street_width_m

    widths = [width(k) for k in range(n + 1)]
    sizes = rng.uniform(p.block_min_m, p.block_max_m, n)
    # Half of each edge street lies outside the area: the blocks fill the rest.
    free = length - sum(widths[1:-1]) - 0.5 * (widths[0] + widths[-1])
    sizes *= free / sizes.sum()
    lines = [(lo, widths[0], (0.0, 0.0))]
    pos = lo + 0.5 * widths[0]
    for k in range(1, n + 1):
        pos += sizes[k - 1] + 0.5 * widths[k]
        ends = (0.0, 0.0) if k == n else tuple(rng.uniform(-1, 1, 2) * p.irregularity_m)
        lines.append((hi if k == n else pos, widths[k], ends))
        pos += 0.5 * widths[k]
    return lines


def _street_band(
    pos: float,
    width: float,
    axis: int,
    ends: tuple[float, float],
    lo: NDArray[np.float64],
    hi: NDArray[np.float64],
) -> shapely.Polygon:
    """The street of the centreline at ``pos`` across ``axis`` (0: a north-south street
    at x = pos), its two ends moved by ``ends``, ``width`` wide, beyond the area's edges."""
    other = 1 - axis
    a, b = float(lo[other]) - width, float(hi[other]) + width
    p0, p1 = np.zeros(2), np.zeros(2)
    p0[axis], p0[other] = pos + ends[0], a
    p1[axis], p1[other] = pos + ends[1], b
    return shapely.buffer(shapely.LineString([p0, p1]), 0.5 * width, cap_style="flat")


def _park_bushes(rng: np.random.Generator, block: shapely.Polygon) -> list[Vegetation]:
    """Low bushes on a jittered 15 m lattice inside a park block."""
    x0, y0, x1, y1 = block.bounds
    inner = block.buffer(-4.0)
    out = []
    for y in np.arange(y0 + 8.0, y1 - 4.0, 15.0):
        for x in np.arange(x0 + 8.0, x1 - 4.0, 15.0):
            c = np.array([x, y]) + rng.uniform(-4.0, 4.0, 2)
            r = float(rng.uniform(1.0, 2.5))
            h = float(rng.uniform(1.2, _BUSH_MAX_M))
            if inner.contains(shapely.Point(c).buffer(r)):
                out.append(Vegetation(c, r, h))
    return out


def _block_buildings(
    rng: np.random.Generator,
    p: CityParams,
    block: shapely.Polygon,
    ring: NDArray[np.float64],
    centre: NDArray[np.float64],
    reach: float,
    first: int,
) -> list[Building]:
    """The buildings of one block: parcels walked along each edge, counterclockwise."""
    room = block.buffer(-p.setback_min_m, join_style="mitre")
    shapely.prepare(room)
    placed: list[shapely.Polygon] = []
    out: list[Building] = []
    for k in range(len(ring)):
        a, b = ring[k], ring[(k + 1) % len(ring)]
        edge = float(np.hypot(*(b - a)))
        t = (b - a) / edge
        n = np.array([-t[1], t[0]])  # left of the edge: into a counterclockwise block
        heading = math.atan2(t[1], t[0])
        s = float(rng.uniform(0.0, p.min_gap_m))
        while s < edge - p.footprint_min_m:
            if rng.random() < p.vacant_fraction:
                s += float(rng.uniform(10.0, 25.0))
                continue
            w, d, kind = _draw_size(rng, p)
            setback = float(rng.uniform(p.setback_min_m, p.setback_max_m))
            shape = _draw_shape(rng, p, kind, w, d)
            built = None
            for shrink in (1.0, 0.75):
                ws, ds = w * shrink, d * shrink
                if min(ws, ds) < p.footprint_min_m:
                    break
                centre_xy = a + t * (s + 0.5 * ws) + n * (setback + 0.5 * ds)
                outer, holes = _footprint(shape, ws, ds, p)
                poly = _place(outer, holes, centre_xy, heading)
                if room.contains(poly) and all(
                    shapely.distance(poly, q) >= p.min_gap_m for q in placed
                ):
                    built = (poly, centre_xy, ws, ds)
                    break
            if built is None:
                s += 3.0
                continue
            poly, centre_xy, ws, ds = built
            placed.append(poly)
            height = _draw_height(rng, p, kind, poly, centre, reach)
            outer_xy = np.asarray(poly.exterior.coords)[:-1]
            holes_xy = tuple(np.asarray(h.coords)[:-1] for h in poly.interiors)
            name = f"{shape} {first + len(out)}"
            if shape == "rectangle":
                b_ = Building.rectangle(centre_xy, [ws, ds], heading, height_m=height, name=name)
            else:
                b_ = Building(footprint=outer_xy, holes=holes_xy, height_m=height, name=name)
            out.append(b_)
            s += ws + float(rng.uniform(p.min_gap_m, p.min_gap_m + 8.0))
    return out


def _draw_size(rng: np.random.Generator, p: CityParams) -> tuple[float, float, str]:
    """(frontage, depth, kind) of one building, metres, clipped to the footprint range."""
    u = rng.random()
    if u < 0.6:
        kind, w, d = "house", rng.uniform(8.0, 16.0), rng.uniform(9.0, 15.0)
    elif u < 0.92:
        kind, w, d = "mid", rng.uniform(14.0, 30.0), rng.uniform(12.0, 22.0)
    else:
        kind, w, d = "large", rng.uniform(24.0, 40.0), rng.uniform(24.0, 40.0)
    lo, hi = p.footprint_min_m, p.footprint_max_m
    return float(np.clip(w, lo, hi)), float(np.clip(d, lo, hi)), kind


def _draw_shape(rng: np.random.Generator, p: CityParams, kind: str, w: float, d: float) -> str:
    """ "rectangle", "L" or "courtyard" (both draws always made: a fixed stream)."""
    u_court, u_l = rng.random(), rng.random()
    wing = _wing(p)
    if kind == "large" and u_court < p.courtyards and min(w, d) - 2 * wing >= _COURTYARD_MIN_M:
        return "courtyard"
    if kind != "house" and u_l < p.l_shapes and min(w, d) >= 2 * p.footprint_min_m:
        return "L"
    return "rectangle"


def _wing(p: CityParams) -> float:
    """Depth of a building's wing (an L's arm, a courtyard's side), metres."""
    return max(p.footprint_min_m, 9.0)


def _footprint(
    shape: str, w: float, d: float, p: CityParams
) -> tuple[NDArray[np.float64], list[NDArray[np.float64]]]:
    """Local outer ring and holes, (u along the street, v away from it), centred."""
    hw, hd = 0.5 * w, 0.5 * d
    box = np.array([[-hw, -hd], [hw, -hd], [hw, hd], [-hw, hd]])
    wing = _wing(p)
    if shape == "L" and min(w, d) >= 2 * wing:
        # A full-width front range on the street and a wing back along one side.
        return np.array(
            [[-hw, -hd], [hw, -hd], [hw, -hd + wing], [-hw + wing, -hd + wing],
             [-hw + wing, hd], [-hw, hd]]
        ), []  # fmt: skip
    if shape == "courtyard" and min(w, d) - 2 * wing >= _COURTYARD_MIN_M:
        iw, id_ = hw - wing, hd - wing
        return box, [np.array([[-iw, -id_], [-iw, id_], [iw, id_], [iw, -id_]])]
    return box, []


def _place(
    outer: NDArray[np.float64],
    holes: list[NDArray[np.float64]],
    centre: NDArray[np.float64],
    heading: float,
) -> shapely.Polygon:
    """The local footprint turned to ``heading`` and moved to ``centre`` (world metres)."""
    c, s = math.cos(heading), math.sin(heading)
    rot = np.array([[c, -s], [s, c]])
    return shapely.Polygon(outer @ rot.T + centre, [h @ rot.T + centre for h in holes])


def _draw_height(
    rng: np.random.Generator,
    p: CityParams,
    kind: str,
    poly: shapely.Polygon,
    centre: NDArray[np.float64],
    reach: float,
) -> float:
    """Roof height, m: binomial storeys, taller near the centre, large ones >= 2 storeys."""
    xy = np.asarray(poly.centroid.coords)[0]
    downtown = max(0.0, 1.0 - float(np.hypot(*(xy - centre))) / reach)
    storeys = 1 + int(rng.binomial(p.max_storeys - 1, 0.1 + 0.45 * downtown))
    if kind == "large" and p.max_storeys > 1:
        storeys = max(storeys, 2)
    return round(storeys * p.storey_height_m + float(rng.uniform(0.2, 1.0)), 2)


def params_from_table(table: dict[str, Any], scale: float) -> dict[str, Any]:
    """:class:`CityParams` keyword arguments from a ``[generate]`` table's city keys.

    Values are passed as written (lengths times ``scale``, metres per file unit); the
    caller has checked the keys, the dataclass checks the values.
    """
    out: dict[str, Any] = {}
    for key, names in CITY_KEYS.items():
        if key not in table:
            continue
        v = table[key]
        values = v if len(names) == 2 else [v]
        if len(names) == 2 and not (isinstance(v, list) and len(v) == 2):
            raise ParameterError(f"CityParams.{names[0]}: expected a list [min, max], got {v!r}")
        for name, x in zip(names, values, strict=True):
            number = isinstance(x, int | float) and not isinstance(x, bool)
            out[name] = x * scale if key in LENGTH_KEYS and number else x
    return out
