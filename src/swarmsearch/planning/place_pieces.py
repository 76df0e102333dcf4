"""Large hiding places cut into strips that several aircraft can search at once.

The paper searches each detected building as one place, flown by one aircraft. In a
city that is the search's tail: a block of touching buildings is one blob (one
detection), and its search, hundreds of metres of passes, is one aircraft's while the
rest of the team has nothing left to do (docs/city.md: a 481 s cover of one merged
block on the real kilometre). :func:`split_places` cuts every place larger than a given
area into strips along its length axis, each strip a hiding place of its own: its own
id, rectangle, outline, claim and search. Nothing else changes: the claims, the
sequencing rule, the radio's building list and the belief of a moving fugitive all
work on places, whatever they are cut from.

A strip is the search area of its building (the rectangle with the outline's outer
ring, :func:`~swarmsearch.planning.search_path.building_shape`, the area a search of
the whole building covers) cut by a band, so the strips of a building together cover
exactly what its own search would. A strip's rectangle is the one that holds it in the
building's frame, so a teammate that receives only rectangles still searches all of it.

Nothing here reads the world or the simulator.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import shapely
import shapely.affinity
from shapely.geometry.polygon import orient

from swarmsearch.planning.detected_building import DetectedBuilding
from swarmsearch.planning.search_path import building_shape

__all__ = ["MIN_PIECE_SHARE", "split_places"]

MIN_PIECE_SHARE = 0.25
"""A piece smaller than this share of a full strip joins the neighbour it shares the
longest edge with: a sliver is a stop and a turn for a few square metres."""


def split_places(places: list[DetectedBuilding], *, max_area_m2: float) -> list[DetectedBuilding]:
    """The hiding places with every one larger than ``max_area_m2`` cut into strips,
    renumbered ``0, 1, ...`` in order (a building's strips in place of it).

    Parameters
    ----------
    places : list of DetectedBuilding
        The detected hiding places (rectangle and, where known, outline).
    max_area_m2 : float
        Largest search area of a place, m^2 (> 0). A place whose search area ``A``
        (:func:`~swarmsearch.planning.search_path.building_shape`) is larger is cut
        into ``ceil(A / max_area_m2)`` strips of equal width along its length axis.

    Returns
    -------
    list of DetectedBuilding
        The places; a strip keeps its building's height, roof figures and heading, gets
        its part of the search area as its outline (holes where the cut left any) and
        that part's bounding rectangle in the building's frame, and a share of the
        building's cells by area. Deterministic for given places.

    Why strips along the length: a search that covers (``search.loop = "cover"``)
    flies passes along the length axis, one per band across it, so strips split the
    passes between aircraft and add no turns; tiles across the length would add a
    turn per pass per cut. A strip's bounding rectangle holds all of it, so a teammate
    that receives only rectangles searches all of it too.

    >>> hall = DetectedBuilding(7, [50.0, 30.0], 100.0, 60.0, 0.0, 8.0, 6000.0, 645, 8.0)
    >>> [(p.id, round(float(p.center_xy[1]), 2), p.length_m, p.width_m)
    ...  for p in split_places([hall], max_area_m2=2500)]
    [(0, 10.0, 100.0, 20.0), (1, 30.0, 100.0, 20.0), (2, 50.0, 100.0, 20.0)]
    """
    ok = isinstance(max_area_m2, int | float) and math.isfinite(max_area_m2)
    if not (ok and max_area_m2 > 0):
        raise ValueError(
            f"split_places: max_area_m2 must be a positive number, got {max_area_m2!r}"
        )
    out: list[DetectedBuilding] = []
    for b in places:
        first = len(out)
        out += [replace(p, id=first + k) for k, p in enumerate(_strips(b, float(max_area_m2)))]
    return out


def _strips(b: DetectedBuilding, max_area_m2: float) -> list[DetectedBuilding]:
    """``b`` cut into strips of at most about ``max_area_m2`` along its length (ids
    unset); ``[b]`` when it is no larger."""
    shape = building_shape(b)
    n = math.ceil(shape.area / max_area_m2 - 1e-9)
    if n <= 1:
        return [b]
    cx, cy = (float(v) for v in b.center_xy)
    # Into the building's frame: its length axis along x, about its centre.
    deg = math.degrees(b.heading_rad)
    local = shapely.affinity.rotate(shape, -deg, origin=(cx, cy))
    x0, y0, x1, y1 = local.bounds
    dy = (y1 - y0) / n
    parts: list[shapely.Polygon] = []
    for j in range(n):
        cut = local.intersection(shapely.box(x0, y0 + j * dy, x1, y0 + (j + 1) * dy))
        # A cut of a concave shape may fall apart: each part is its own piece.
        parts.extend(g for g in getattr(cut, "geoms", [cut]) if g.geom_type == "Polygon")
    parts = _merge_slivers([p for p in parts if p.area > 1e-6], MIN_PIECE_SHARE * shape.area / n)
    total = sum(p.area for p in parts)
    pieces = []
    for p in parts:
        share = p.area / total
        px0, py0, px1, py1 = p.bounds
        along, across = px1 - px0, py1 - py0
        centre = shapely.affinity.rotate(
            shapely.Point(0.5 * (px0 + px1), 0.5 * (py0 + py1)), deg, origin=(cx, cy)
        )
        world = orient(shapely.affinity.rotate(p, deg, origin=(cx, cy)), 1.0)
        # The length axis is the longer side (DetectedBuilding: length >= width).
        heading = b.heading_rad if along >= across else (b.heading_rad + 0.5 * math.pi) % math.pi
        pieces.append(
            replace(
                b,
                center_xy=np.array([centre.x, centre.y]),
                length_m=max(along, across),
                width_m=min(along, across),
                heading_rad=heading,
                area_m2=b.area_m2 * share,
                cell_count=max(1, round(b.cell_count * share)),
                fill_ratio=p.area / (along * across),
                outline=np.asarray(world.exterior.coords)[:-1],
                holes=tuple(np.asarray(h.coords)[:-1] for h in world.interiors),
            )
        )
    return pieces


def _merge_slivers(parts: list[shapely.Polygon], min_area: float) -> list[shapely.Polygon]:
    """``parts`` with each one smaller than ``min_area`` joined, smallest first, to the
    neighbour it shares the longest edge with (kept as it is when it touches none along
    an edge). Order otherwise kept."""
    parts = list(parts)
    while True:
        small = [k for k, p in enumerate(parts) if p.area < min_area]
        best = None
        for k in sorted(small, key=lambda k: (parts[k].area, k)):
            edges = [
                (parts[k].boundary.intersection(parts[j].boundary).length, -j)
                for j in range(len(parts))
                if j != k
            ]
            if edges and max(edges)[0] > 1e-6:
                best = (k, -max(edges)[1])
                break
        if best is None:
            return parts
        k, j = best
        joined = shapely.union(parts[j], parts[k])
        if joined.geom_type != "Polygon":
            return parts
        parts[j] = joined
        del parts[k]
