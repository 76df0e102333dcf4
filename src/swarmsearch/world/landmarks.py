"""Physical feature points on the truth surfaces: what a camera's corner detector finds.

The paper's vision-based mapping tracks "feature points from a video stream" (Johnson
et al. 2013, "Vision-based Mapping"): corners and texture that a detector finds again
from frame to frame. The simulator places such points on the truth scene once per
run, seeded, and :mod:`swarmsearch.sensors.features` projects them into each image.

Where and how many (:class:`LandmarkParams`; a Poisson process of the given density
on each kind of surface, so counts scale with the area):

* ground texture (``GROUND``, ``VEGETATION``): uniform over the world's raster outside
  buildings, at the raster's surface height (so a point on a crown sits on the dome);
* roof texture (``ROOF``): uniform over each footprint (holes excluded), at roof height;
* roof outline: every footprint vertex at roof height (``ROOF_CORNER``) and points
  along every footprint edge every ``edge_spacing_m`` (``ROOF_EDGE``);
* wall corners (``WALL_EDGE``): the vertical edges at the footprint vertices, from the
  ground up to just below the roof, every ``edge_spacing_m``;
* facade texture (``FACADE``): uniform over each wall (windows, doors, signs).

Texture points take the truth raster's height and are kept only where the raster
agrees about what they lie on (a roof point on a roof cell), so they lie exactly on
the surface the sensors ray-cast against. Outline and wall points are placed on the
exact polygon, which the raster approximates to half a cell (0.25 m at 0.5 m): the
camera's occlusion test allows for that.

The result is plain arrays (:class:`Landmarks`): the sensors take them as arrays and
never see the world object (import contract).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from swarmsearch.validate import nonnegative, positive
from swarmsearch.world.raster import NO_BUILDING, World

__all__ = [
    "KIND_NAMES",
    "LandmarkParams",
    "Landmarks",
    "generate_landmarks",
]

GROUND, VEGETATION, ROOF, ROOF_EDGE, ROOF_CORNER, WALL_EDGE, FACADE = range(7)
KIND_NAMES = ("ground", "vegetation", "roof", "roof_edge", "roof_corner", "wall_edge", "facade")
"""Name of each landmark kind code, by code."""

# A crown lower than this above the ground is ground texture, not vegetation.
_VEGETATION_MIN_M = 0.05


@dataclass(frozen=True)
class LandmarkParams:
    """Densities of the feature points placed on the truth scene.

    Attributes
    ----------
    ground_density_per_m2 : float
        Texture points per square metre of open ground and vegetation. Default 0.3:
        about 2.8 per 10 ft map cell, so that 95% of the cells hold at least one
        (Poisson: ``1 - exp(-2.8)``). Urban ground offers a corner detector texture
        almost everywhere (kerbs, joints, markings, grass tufts); the density decides
        how many map cells the camera can ever observe, not how accurate they are.
    roof_density_per_m2 : float
        Texture points per square metre of roof. Default 0.3, as the ground.
    facade_density_per_m2 : float
        Texture points per square metre of wall (windows, doors, signs). Default 0.1.
    edge_spacing_m : float
        Spacing of the points along roof edges and vertical wall corners, metres (> 0).
        Default 1.5 m, about half a map cell, so every map cell a wall or roof edge
        crosses holds outline points.
    """

    ground_density_per_m2: float = 0.3
    roof_density_per_m2: float = 0.3
    facade_density_per_m2: float = 0.1
    edge_spacing_m: float = 1.5

    def __post_init__(self) -> None:
        nonnegative(self, "ground_density_per_m2", "roof_density_per_m2", "facade_density_per_m2")
        positive(self, "edge_spacing_m")


@dataclass(frozen=True, eq=False)
class Landmarks:
    """Feature points on the truth scene (truth: for the simulator and its sensors only).

    Attributes
    ----------
    positions : ndarray of shape (N, 3), float64, read-only
        World ENU positions, metres.
    kind : ndarray of shape (N,), int8, read-only
        Kind code, an index into :data:`KIND_NAMES`.
    building : ndarray of shape (N,), int32, read-only
        Index of the building a point lies on, or -1 (ground, vegetation).
    """

    positions: NDArray[np.float64]
    kind: NDArray[np.int8]
    building: NDArray[np.int32]

    __hash__ = None  # type: ignore[assignment]

    def __len__(self) -> int:
        return int(self.kind.shape[0])

    def counts(self) -> dict[str, int]:
        """Number of points of each kind, by name."""
        c = np.bincount(self.kind, minlength=len(KIND_NAMES))
        return {name: int(c[i]) for i, name in enumerate(KIND_NAMES)}


def _uniform_in_box(
    rng: np.random.Generator, lo: NDArray, hi: NDArray, density: float
) -> NDArray[np.float64]:
    area = float(np.prod(hi - lo))
    n = int(rng.poisson(density * area)) if density > 0 and area > 0 else 0
    return lo + rng.random((n, 2)) * (hi - lo)


def _edges(ring: NDArray) -> tuple[NDArray, NDArray]:
    return ring, np.roll(ring, -1, axis=0)


def generate_landmarks(
    world: World, params: LandmarkParams | None = None, *, rng: np.random.Generator
) -> Landmarks:
    """Place feature points on a world's truth surfaces (see the module docstring).

    Parameters
    ----------
    world : World
        The truth raster and the scenario it was drawn from.
    params : LandmarkParams, optional
        Densities (defaults if omitted).
    rng : numpy.random.Generator, keyword-only
        Source of the random placement; the same generator state and world give the
        same points, bit for bit.

    Returns
    -------
    Landmarks

    Examples
    --------
    >>> from swarmsearch.world import build_world, load_scenario
    >>> w = build_world(load_scenario("tiny"))
    >>> lm = generate_landmarks(w, rng=np.random.default_rng(0))
    >>> c = lm.counts()
    >>> c["roof_corner"], 11_000 < c["ground"] < 13_000   # 0.3 per m^2 over 200 m x 200 m
    (12, True)
    """
    p = LandmarkParams() if params is None else params
    ground = world.ground_m
    pos: list[NDArray] = []
    kinds: list[NDArray] = []
    owner: list[NDArray] = []

    def add(xyz: NDArray, kind: int | NDArray, building: int) -> None:
        xyz = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
        pos.append(xyz)
        kinds.append(np.broadcast_to(np.asarray(kind, dtype=np.int8), (len(xyz),)))
        owner.append(np.full(len(xyz), building, dtype=np.int32))

    # Ground and vegetation texture over the whole raster, off the buildings.
    xy = _uniform_in_box(rng, world.grid.xy_min, world.grid.xy_max, p.ground_density_per_m2)
    off = world.building_at(xy) == NO_BUILDING
    xy = xy[off]
    z = world.surface_height(xy)
    kind = np.where(z > ground + _VEGETATION_MIN_M, VEGETATION, GROUND)
    add(np.column_stack([xy, z]), kind, -1)

    for i, b in enumerate(world.scenario.buildings):
        roof = ground + b.height_m
        rings = (b.footprint, *b.holes)
        # Roof texture, where the raster agrees the point is on this building's roof.
        lo, hi = b.bbox
        xy = _uniform_in_box(rng, lo, hi, p.roof_density_per_m2)
        xy = xy[world.building_at(xy) == i]
        add(np.column_stack([xy, world.surface_height(xy)]), ROOF, i)
        for ring in rings:
            a, c = _edges(ring)
            # Roof corners and edges.
            add(np.column_stack([ring, np.full(len(ring), roof)]), ROOF_CORNER, i)
            for a_k, c_k in zip(a, c, strict=True):
                length = float(np.hypot(*(c_k - a_k)))
                n = max(1, math.floor(length / p.edge_spacing_m))
                s = np.arange(1, n) / n
                add(np.column_stack([a_k + s[:, None] * (c_k - a_k), np.full(len(s), roof)]),
                    ROOF_EDGE, i)  # fmt: skip
            # Vertical wall corners, from the ground to below the roof corner.
            zs = ground + np.arange(0.0, b.height_m - 1e-9, p.edge_spacing_m)
            for v in ring:
                add(np.column_stack([np.tile(v, (len(zs), 1)), zs]), WALL_EDGE, i)
            # Facade texture on every wall.
            for a_k, c_k in zip(a, c, strict=True):
                length = float(np.hypot(*(c_k - a_k)))
                n = int(rng.poisson(p.facade_density_per_m2 * length * b.height_m))
                s = rng.random(n)
                zf = ground + rng.random(n) * b.height_m
                add(np.column_stack([a_k + s[:, None] * (c_k - a_k), zf]), FACADE, i)

    positions = np.ascontiguousarray(np.concatenate(pos) if pos else np.zeros((0, 3)))
    kind_all = np.concatenate(kinds) if kinds else np.zeros(0, np.int8)
    building_all = np.concatenate(owner) if owner else np.zeros(0, np.int32)
    for a in (positions, kind_all, building_all):
        a.setflags(write=False)
    return Landmarks(positions=positions, kind=kind_all, building=building_all)
