"""Building footprints from GeoJSON (RFC 7946), projected onto the local ENU plane.

A FeatureCollection of Polygon or MultiPolygon features in WGS84 (lon, lat) degrees.
Each feature needs a ``height`` property (metres, as OpenStreetMap uses; a number or a
numeric string such as ``"12"`` or ``"12 m"``) or else ``building:levels``
(:data:`LEVEL_HEIGHT_M` per level). Interior rings are holes (courtyards). A
MultiPolygon gives one building per polygon, in order. Other properties and foreign
members are ignored, as RFC 7946 allows; ``name`` (or the feature ``id``) becomes
the building's name.

Coordinates go through :func:`pymap3d.geodetic2enu` on the WGS84 ellipsoid at zero
height about the origin ``lonlat_min`` (the search area's south-west corner); the
vertical offset of the tangent plane (curvature) is dropped, which is below 1 mm
across a few hundred metres.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any

import numpy as np
import pymap3d
import shapely
from numpy.typing import ArrayLike, NDArray

from swarmsearch.inputs import show
from swarmsearch.world import polygons
from swarmsearch.world.errors import ScenarioError
from swarmsearch.world.scenario import Building

LEVEL_HEIGHT_M = 3.0
"""Height per storey when only ``building:levels`` is given, m (a common OSM rule)."""


def lonlat_to_enu(lonlat: ArrayLike, lonlat_origin: ArrayLike) -> NDArray[np.float64]:
    """Project WGS84 (lon, lat) degrees onto the local east-north plane at an origin.

    Parameters
    ----------
    lonlat : array_like of shape (..., 2)
        Longitude, latitude, degrees.
    lonlat_origin : array_like of shape (2,)
        Longitude, latitude of the plane's origin, degrees.

    Returns
    -------
    ndarray of shape (..., 2), float64
        (east, north), metres.

    >>> xy = lonlat_to_enu([[-84.399, 33.776]], [-84.4, 33.776])
    >>> round(float(xy[0, 0]), 1), round(float(xy[0, 1]), 3)
    (92.6, 0.0)
    """
    p = np.asarray(lonlat, dtype=float)
    o = np.asarray(lonlat_origin, dtype=float)
    e, n, _ = pymap3d.geodetic2enu(p[..., 1], p[..., 0], 0.0, o[1], o[0], 0.0, deg=True)
    return np.stack([np.asarray(e, dtype=float), np.asarray(n, dtype=float)], axis=-1)


def _kind(value: Any) -> str:
    return {dict: "an object", list: "an array", str: "a string", type(None): "null"}.get(
        type(value), show(value)
    )


def _height_m(props: dict[str, Any], filename: str, where: str) -> float:
    """The feature's height in metres from ``height`` or ``building:levels``."""

    def number(key: str) -> float | None:
        raw = props.get(key)
        if raw is None:
            return None
        value: float | None = None
        if isinstance(raw, int | float) and not isinstance(raw, bool):
            value = float(raw)
        elif isinstance(raw, str):
            text = raw.strip().removesuffix("m").strip()
            try:
                value = float(text)
            except ValueError:
                value = None
        if value is None or not (math.isfinite(value) and value > 0):
            raise ScenarioError(
                filename,
                f"{where}.properties.{key}",
                f"expected a positive number, got {show(raw)}",
            )
        return value

    h = number("height")
    if h is not None:
        return h
    levels = number("building:levels")
    if levels is not None:
        return levels * LEVEL_HEIGHT_M
    raise ScenarioError(
        filename,
        f"{where}.properties",
        'expected a "height" (metres) or "building:levels" property, got neither',
    )


def _ring(raw: Any, origin: NDArray, filename: str, where: str) -> NDArray[np.float64]:
    """One linear ring of [lon, lat] positions, projected and cleaned."""
    if not isinstance(raw, list) or not all(
        isinstance(p, list)
        and len(p) in (2, 3)
        and all(isinstance(c, int | float) and not isinstance(c, bool) for c in p)
        for p in raw
    ):
        raise ScenarioError(
            filename, where, f"expected a ring: an array of [lon, lat] positions, got {show(raw)}"
        )
    ll = np.array([p[:2] for p in raw], dtype=float).reshape(-1, 2)
    bad = ~(np.isfinite(ll).all(axis=1) & (np.abs(ll[:, 0]) <= 180) & (np.abs(ll[:, 1]) <= 90))
    if np.any(bad):
        k = int(np.argmax(bad))
        raise ScenarioError(
            filename,
            f"{where}[{k}]",
            f"expected [lon, lat] in degrees (|lon| <= 180, |lat| <= 90), got {show(raw[k])}",
        )
    ring = polygons.clean_ring(lonlat_to_enu(ll, origin))
    problem = polygons.ring_problem(ring)
    if problem:
        raise ScenarioError(filename, where, f"expected a simple polygon ring, got {problem}")
    return ring


def _polygon(
    raw: Any, origin: NDArray, filename: str, where: str
) -> tuple[NDArray[np.float64], tuple[NDArray[np.float64], ...]]:
    """A GeoJSON Polygon's coordinates -> (outer ring, holes), metres."""
    if not isinstance(raw, list) or not raw:
        raise ScenarioError(
            filename, where, f"expected a non-empty array of rings, got {show(raw)}"
        )
    outer = _ring(raw[0], origin, filename, f"{where}[0]")
    outer_polygon = polygons.as_polygon(outer)
    holes = []
    for r in range(1, len(raw)):
        hole = _ring(raw[r], origin, filename, f"{where}[{r}]")
        # A hole must sit strictly inside the outer ring and clear of the other holes,
        # else "outer minus holes" is not the polygon the file meant.
        if not shapely.contains_properly(outer_polygon, polygons.as_polygon(hole)):
            raise ScenarioError(
                filename,
                f"{where}[{r}]",
                "expected a hole inside the outer ring, got one outside it",
            )
        for q, other in enumerate(holes, start=1):
            if polygons.ring_distance(hole, other) == 0.0:
                raise ScenarioError(
                    filename, f"{where}[{r}]", f"expected holes apart, got one meeting hole {q}"
                )
        holes.append(hole)
    return outer, tuple(holes)


def buildings_from_geojson(
    data: Any, lonlat_min: ArrayLike, *, filename: str = "<geojson>"
) -> list[tuple[str, Building]]:
    """Buildings from a parsed GeoJSON FeatureCollection, with the field each came from.

    Parameters
    ----------
    data : object
        The parsed JSON document.
    lonlat_min : array_like of shape (2,)
        (lon, lat) degrees of the local ENU origin.
    filename : str
        Name used in error messages.

    Returns
    -------
    list of (str, Building)
        ``("features[i]", building)`` in file order; a MultiPolygon feature yields one
        entry per polygon (``"features[i].geometry.coordinates[j]"``).

    Raises
    ------
    ScenarioError
        If the document is not a FeatureCollection of valid polygons with heights.

    >>> fc = {"type": "FeatureCollection", "features": [{"type": "Feature",
    ...     "properties": {"building:levels": 2},
    ...     "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [1e-4, 0],
    ...         [1e-4, 1e-4], [0, 1e-4], [0, 0]]]}}]}
    >>> [(where, b.height_m) for where, b in buildings_from_geojson(fc, [0.0, 0.0])]
    [('features[0]', 6.0)]
    """
    origin = np.asarray(lonlat_min, dtype=float)
    if not isinstance(data, dict):
        raise ScenarioError(
            filename, "", f"expected a GeoJSON FeatureCollection object, got {_kind(data)}"
        )
    if data.get("type") != "FeatureCollection":
        raise ScenarioError(
            filename, "type", f'expected "FeatureCollection", got {show(data.get("type"))}'
        )
    features = data.get("features")
    if not isinstance(features, list):
        raise ScenarioError(
            filename, "features", f"expected an array of features, got {_kind(features)}"
        )
    out: list[tuple[str, Building]] = []
    for i, feat in enumerate(features):
        where = f"features[{i}]"
        if not isinstance(feat, dict) or feat.get("type") != "Feature":
            got = show(feat.get("type")) if isinstance(feat, dict) else _kind(feat)
            raise ScenarioError(filename, f"{where}.type", f'expected "Feature", got {got}')
        props = feat.get("properties") or {}
        if not isinstance(props, dict):
            raise ScenarioError(
                filename, f"{where}.properties", f"expected an object, got {_kind(props)}"
            )
        geom = feat.get("geometry")
        gtype = geom.get("type") if isinstance(geom, dict) else None
        if gtype not in ("Polygon", "MultiPolygon"):
            got = show(gtype) if isinstance(geom, dict) else _kind(geom)
            raise ScenarioError(
                filename,
                f"{where}.geometry.type",
                f'expected "Polygon" or "MultiPolygon", got {got}',
            )
        height = _height_m(props, filename, where)
        name = props.get("name", feat.get("id"))
        name = None if name is None else str(name)
        coords = geom.get("coordinates")
        cwhere = f"{where}.geometry.coordinates"
        if gtype == "Polygon":
            parts = [(where, _polygon(coords, origin, filename, cwhere))]
        else:
            if not isinstance(coords, list) or not coords:
                raise ScenarioError(
                    filename, cwhere, f"expected a non-empty array of polygons, got {show(coords)}"
                )
            parts = [
                (f"{cwhere}[{j}]", _polygon(c, origin, filename, f"{cwhere}[{j}]"))
                for j, c in enumerate(coords)
            ]
        for j, (w, (outer, holes)) in enumerate(parts):
            part_name = name if len(parts) == 1 or name is None else f"{name} #{j}"
            out.append(
                (
                    w,
                    Building(
                        footprint=outer,
                        holes=holes,
                        height_m=height,
                        source="geojson",
                        name=part_name,
                    ),
                )
            )
    return out


def parse_geojson(raw: bytes | str, *, filename: str = "<geojson>") -> Any:
    """Parse GeoJSON text, turning bad encoding or bad JSON into a one-line ScenarioError."""
    try:
        text = raw.decode("utf-8-sig") if isinstance(raw, bytes) else raw
    except UnicodeDecodeError as exc:
        raise ScenarioError(filename, "", f"expected UTF-8 text, got {exc.reason}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ScenarioError(
            filename, "", f"invalid JSON: {exc.msg} (at line {exc.lineno}, column {exc.colno})"
        ) from None


def read_bytes(source: Path | Traversable, *, filename: str, field: str) -> bytes:
    """A file's bytes, or a ScenarioError naming ``filename`` and ``field`` when unreadable."""
    try:
        return source.read_bytes()
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise ScenarioError(filename, field, f"cannot read {str(source)!r}: {reason}") from None


def read_geojson_buildings(path: str | Path, lonlat_min: Sequence[float]) -> list[Building]:
    """Buildings from a GeoJSON file (see the module docstring for the accepted form).

    Parameters
    ----------
    path : str or Path
        The ``.geojson`` file.
    lonlat_min : sequence of 2 floats
        (lon, lat) degrees of the local ENU origin.

    Returns
    -------
    list of Building
        Footprints in metres east/north of ``lonlat_min``, ``source="geojson"``.
    """
    p = Path(path)
    data = parse_geojson(read_bytes(p, filename=p.name, field=""), filename=p.name)
    return [b for _, b in buildings_from_geojson(data, lonlat_min, filename=p.name)]
