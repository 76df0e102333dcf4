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

import itertools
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


def split_places(
    places: list[DetectedBuilding], *, max_area_m2: float, band_m: float | None = None
) -> list[DetectedBuilding]:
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
    band_m : float, optional
        The width one pass of the search serves across it, metres (for a cover,
        :func:`~swarmsearch.planning.search_path.cover_band_m`). Given, the strips are
        whole numbers of the place's own bands (``ceil(W / band_m)`` of them across its
        width ``W``, as the cover of the whole would fly), as even as they can be and
        never more strips than bands, so cutting adds no pass: equal strips could
        (two strips of 1.5 bands fly four passes where the whole flies three).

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
    if band_m is not None and not (math.isfinite(band_m) and band_m > 0):
        raise ValueError(f"split_places: band_m must be a positive number, got {band_m!r}")
    out: list[DetectedBuilding] = []
    for b in places:
        first = len(out)
        strips = _strips(b, float(max_area_m2), band_m)
        out += [replace(p, id=first + k) for k, p in enumerate(strips)]
    return out


def _strips(
    b: DetectedBuilding, max_area_m2: float, band_m: float | None
) -> list[DetectedBuilding]:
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
    edges = _strip_edges(y0, y1, n, band_m)
    if len(edges) <= 2:
        return [b]  # one band across: nothing to share
    parts: list[shapely.Polygon] = []
    for lo, hi in itertools.pairwise(edges):
        cut = local.intersection(shapely.box(x0, lo, x1, hi))
        # A cut of a concave shape may fall apart: each part is its own piece.
        parts.extend(g for g in getattr(cut, "geoms", [cut]) if g.geom_type == "Polygon")
    strip = shape.area / (len(edges) - 1)
    parts = _merge_slivers([p for p in parts if p.area > 1e-6], MIN_PIECE_SHARE * strip)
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


def _strip_edges(y0: float, y1: float, n: int, band_m: float | None) -> list[float]:
    """Where ``n`` strips across ``[y0, y1]`` meet, ``[y0, ..., y1]``: equal strips, or
    with ``band_m`` whole bands of the ``ceil((y1 - y0) / band_m)`` equal ones, the
    first strips one band more where they do not divide evenly (at most as many strips
    as bands)."""
    if band_m is None:
        return [y0 + (y1 - y0) * j / n for j in range(n)] + [y1]
    bands = max(1, math.ceil((y1 - y0) / band_m - 1e-9))
    n = min(n, bands)
    width = (y1 - y0) / bands
    counts = [bands // n + (1 if j < bands % n else 0) for j in range(n)]
    edges, k = [y0], 0
    for c in counts:
        k += c
        edges.append(y0 + k * width if k < bands else y1)
    return edges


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
