"""A detected building: one blob of the threshold image, its rectangle and outline.

What :func:`swarmsearch.planning.buildings.detect_buildings` returns, what the team
shares over the radio (the rectangle) and what ``result.json`` records
(:meth:`DetectedBuilding.to_dict`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["ROOF_TOLERANCE_M", "SQUARE_ASPECT", "DetectedBuilding"]


ROOF_TOLERANCE_M = 0.5
"""A blob's cell within this of the blob's median height counts as flat roof, metres
(see :attr:`DetectedBuilding.flat_fraction`): several laser noise sigmas (10 cm), a
sixth of the 10 ft threshold height."""


SQUARE_ASPECT = 1.1
"""A fitted rectangle with ``length / width`` below this has no meaningful heading: its
two principal moments differ by under 21%, and one cell more or less on a staircase
edge can turn the axis by tens of degrees."""


@dataclass(frozen=True, eq=False)
class DetectedBuilding:
    """One detected building: a blob of the threshold image and its fitted rectangle.

    Attributes
    ----------
    id : int
        0, 1, ... in the order of the blobs' first cells in a row-major scan from the
        map's south-west corner (row 0 is south): deterministic for a given map.
    center_xy : ndarray of shape (2,), float64, read-only
        Centre of mass of the blob's cells (x, y), metres, world ENU.
    length_m, width_m : float
        Sides of the rectangle with the blob's second moments, metres,
        ``length_m >= width_m``.
    heading_rad : float
        Direction of the length axis, radians counterclockwise from east, in [0, pi).
        Meaningless when the blob is nearly square (see :attr:`heading_defined`).
    height_m : float
        Median height of the blob's cells above the estimated ground, metres (the roof
        of a flat-roofed building; a steeple or chimney does not move it).
    area_m2 : float
        Blob footprint: ``cell_count`` times the cell area, m^2.
    cell_count : int
        Number of map cells in the blob (>= ``min_cells``).
    max_height_m : float
        Highest cell of the blob above the estimated ground, metres.
    fill_ratio : float
        Blob area over the area of its moment rectangle (before any ``wall_offset_cells``
        correction): 1 for a rectangle, pi/3 for a disc, well under 1 for L-shapes and
        merged buildings, whose mass lies far from the centre.
    flat_fraction : float
        Share of the blob's cells within :data:`ROOF_TOLERANCE_M` of its median height:
        1 for a flat roof, about the larger part's share for a building of two roof
        levels, low for a tree crown (a dome).
    outline : ndarray of shape (K, 2), float64, or None
        The blob's outline, the outer ring counterclockwise, each vertex once, metres
        (:func:`~swarmsearch.planning.outlines.blob_outline`); None when not known (a
        building received over the radio as a rectangle).
    holes : tuple of ndarray of shape (K_i, 2)
        The outline's interior rings (courtyards), clockwise, metres.
    echo_share : float
        Share of the laser's first echoes in the blob's cells that had a second echo
        behind them (``detect_buildings(echoes=...)``; a crown's mark, docs/vegetation.md);
        nan when not known. Not part of :meth:`to_dict`.
    """

    id: int
    center_xy: NDArray[np.float64]
    length_m: float
    width_m: float
    heading_rad: float
    height_m: float
    area_m2: float
    cell_count: int
    max_height_m: float
    fill_ratio: float = 1.0
    flat_fraction: float = 1.0
    outline: NDArray[np.float64] | None = None
    holes: tuple[NDArray[np.float64], ...] = ()
    echo_share: float = math.nan

    def __post_init__(self) -> None:
        c = np.array(self.center_xy, dtype=float)
        if c.shape != (2,):
            raise ValueError(f"center_xy: expected shape (2,), got {c.shape}")
        c.setflags(write=False)
        object.__setattr__(self, "center_xy", c)
        rings = []
        for name, ring in [("outline", self.outline), *(("holes", h) for h in self.holes)]:
            if ring is None:
                continue
            r = np.array(ring, dtype=float)
            if r.ndim != 2 or r.shape[1] != 2 or len(r) < 3:
                raise ValueError(f"{name}: expected a ring of shape (K >= 3, 2), got {r.shape}")
            r.setflags(write=False)
            rings.append(r)
        if self.outline is not None:
            object.__setattr__(self, "outline", rings.pop(0))
        object.__setattr__(self, "holes", tuple(rings))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, DetectedBuilding):
            return NotImplemented
        if len(self.holes) != len(other.holes) or (self.outline is None) != (other.outline is None):
            return False
        return all(
            np.array_equal(getattr(self, f), getattr(other, f), equal_nan=f == "echo_share")
            for f in self.__dataclass_fields__
            if f != "holes"
        ) and all(np.array_equal(a, b) for a, b in zip(self.holes, other.holes, strict=True))

    __hash__ = None  # type: ignore[assignment]  # an array inside: not hashable

    @property
    def aspect_ratio(self) -> float:
        """``length_m / width_m``, >= 1."""
        return self.length_m / self.width_m

    @property
    def heading_defined(self) -> bool:
        """Whether the blob is elongated enough (aspect >= :data:`SQUARE_ASPECT`) for
        its heading to mean anything."""
        return self.aspect_ratio >= SQUARE_ASPECT

    def corners(self) -> NDArray[np.float64]:
        """Corners of the fitted rectangle, metres, shape (4, 2), counterclockwise,
        starting at the rear right (as :func:`swarmsearch.world.polygons.rectangle_corners`)."""
        hl, hw = 0.5 * self.length_m, 0.5 * self.width_m
        local = np.array([[-hl, -hw], [hl, -hw], [hl, hw], [-hl, hw]])
        c, s = math.cos(self.heading_rad), math.sin(self.heading_rad)
        return local @ np.array([[c, s], [-s, c]]) + self.center_xy

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description (the ``result.json`` building record).

        Keys: ``id``, ``center_m`` [x, y], ``length_m``, ``width_m``, ``heading_deg``
        (length axis, [0, 180)), ``height_m``, ``area_m2``, ``cells``, ``outline``
        (the outer ring ``[[x, y], ...]``, metres, or None) and ``holes`` (a list of
        such rings).
        """
        return {
            "id": int(self.id),
            "center_m": [float(self.center_xy[0]), float(self.center_xy[1])],
            "length_m": float(self.length_m),
            "width_m": float(self.width_m),
            "heading_deg": math.degrees(self.heading_rad),
            "height_m": float(self.height_m),
            "area_m2": float(self.area_m2),
            "cells": int(self.cell_count),
            "outline": None if self.outline is None else self.outline.tolist(),
            "holes": [h.tolist() for h in self.holes],
        }
