"""The vision demo's scene and route: its settings, the oval, the village, clearance.

What :mod:`swarmsearch.experiments.vision_demo` flies: :class:`VisionDemoConfig` (the
scene, the flight and the sensor settings), :func:`oval_path` (the racetrack),
:func:`demo_scenario` (the obstacle mid-way along the south leg, and an ASSUMED
village around it) and :func:`clearance` (the truth-side distance from a flight path
to the surface solid).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from swarmsearch import paper
from swarmsearch.geometry.grid import cell_index
from swarmsearch.mapping.camera_records import CameraMappingParams
from swarmsearch.planning.avoidance import TerrainAvoidanceParams
from swarmsearch.sensors.camera import CameraParams
from swarmsearch.sensors.features import FeatureParams
from swarmsearch.vehicles.rotorcraft import RotorcraftParams
from swarmsearch.world import Building, FugitiveSpec, Scenario, Vegetation, World
from swarmsearch.world.landmarks import LandmarkParams

__all__ = ["VisionDemoConfig", "clearance", "demo_scenario", "oval_path"]


@dataclass(frozen=True)
class VisionDemoConfig:
    """The demo's scene, flight and sensor settings.

    Attributes
    ----------
    leg_length_m, turn_radius_m : float
        The oval: two straight legs along x joined by half circles (racetrack).
    obstacle_height_m : float
        Height of the obstacle above the ground, metres; above the 22.86 m mapping
        altitude so that the aircraft must climb over it.
    obstacle_size_m : tuple of 2 float
        Its footprint (along x, along y), metres.
    extra_buildings : bool
        Add the low houses and trees around the oval.
    laps : float
        Length of the flight, in laps of the oval.
    start_s_m : float
        Where on the oval the flight starts, metres of arc length from the east end of
        the north leg (the oval is flown counterclockwise: north leg westbound, west
        turn, south leg eastbound over the obstacle, east turn).
    speed_mps : float
        Commanded speed, m/s (default the paper's 20 ft/s).
    lookahead_m : float
        Pure-pursuit lookahead along the oval, metres.
    margin_m : float
        World beyond the oval's box on each side, metres (terrain and landmarks).
    outlier_share : float or None
        Overrides ``features.outlier_share`` when given.
    camera, features, landmarks, mapping, avoidance, vehicle
        Parameters of the parts.
    """

    leg_length_m: float = 140.0
    turn_radius_m: float = 35.0
    obstacle_height_m: float = 27.0
    obstacle_size_m: tuple[float, float] = (16.0, 16.0)
    extra_buildings: bool = True
    laps: float = 1.0
    start_s_m: float = 0.0
    speed_mps: float = paper.DEFAULT_SPEED_MPS
    lookahead_m: float = 15.0
    margin_m: float = 80.0
    outlier_share: float | None = None
    camera: CameraParams = field(default_factory=CameraParams)
    features: FeatureParams = field(default_factory=FeatureParams)
    landmarks: LandmarkParams = field(default_factory=LandmarkParams)
    mapping: CameraMappingParams = field(default_factory=CameraMappingParams)
    avoidance: TerrainAvoidanceParams = field(default_factory=TerrainAvoidanceParams)
    vehicle: RotorcraftParams | None = None

    def __post_init__(self) -> None:
        for name in (
            "leg_length_m",
            "turn_radius_m",
            "obstacle_height_m",
            "laps",
            "speed_mps",
            "lookahead_m",
        ):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ValueError(f"VisionDemoConfig.{name}: expected a positive number, got {v!r}")
        if not (math.isfinite(self.margin_m) and self.margin_m >= 0):
            raise ValueError(
                f"VisionDemoConfig.margin_m: expected a number >= 0, got {self.margin_m}"
            )
        if len(self.obstacle_size_m) != 2 or min(self.obstacle_size_m) <= 0:
            raise ValueError(
                f"VisionDemoConfig.obstacle_size_m: expected two positive numbers, "
                f"got {self.obstacle_size_m}"
            )
        if self.outlier_share is not None and not 0 <= self.outlier_share <= 1:
            raise ValueError(
                "VisionDemoConfig.outlier_share: expected a number in [0, 1], "
                f"got {self.outlier_share}"
            )

    @classmethod
    def small(cls, **overrides: Any) -> VisionDemoConfig:
        """A scaled-down demo for tests: a shorter oval, sparser landmarks, half a lap
        from the west turn, so the obstacle leg is flown within a few seconds of wall time."""
        kw: dict[str, Any] = dict(
            leg_length_m=90.0,
            turn_radius_m=25.0,
            laps=0.55,
            start_s_m=90.0,
            margin_m=40.0,
            extra_buildings=False,
            landmarks=LandmarkParams(ground_density_per_m2=0.08, roof_density_per_m2=0.15),
            features=FeatureParams(max_features=120, max_range_m=110.0),
            mapping=CameraMappingParams(max_tracked=160, max_new_per_frame=40),
        )
        kw.update(overrides)
        return cls(**kw)

    @property
    def perimeter_m(self) -> float:
        return 2.0 * self.leg_length_m + 2.0 * math.pi * self.turn_radius_m

    @property
    def mapping_altitude_m(self) -> float:
        return paper.MAPPING_ALTITUDE_M


# ---------------------------------------------------------------------------------------
# Scene and path
# ---------------------------------------------------------------------------------------
def _layout(cfg: VisionDemoConfig) -> tuple[NDArray, NDArray, NDArray]:
    """Area min, max and the oval's centre."""
    half = np.array([0.5 * cfg.leg_length_m + cfg.turn_radius_m, cfg.turn_radius_m])
    pad = 20.0  # the area reaches a little beyond the oval
    lo = np.zeros(2)
    hi = 2 * (half + pad)
    return lo, hi, 0.5 * (lo + hi)


def oval_path(cfg: VisionDemoConfig, *, spacing_m: float = 0.5) -> NDArray[np.float64]:
    """The oval as a closed polyline, shape (K, 2): K points evenly spaced along it, about
    ``spacing_m`` apart (exactly ``perimeter / K``), from arc length 0.

    Arc length 0 is the east end of the north leg; the oval is flown counterclockwise.

    >>> p = oval_path(VisionDemoConfig(), spacing_m=1.0)
    >>> len(p), p[0].tolist()
    (500, [195.0, 90.0])
    """
    _, _, c = _layout(cfg)
    L, R = cfg.leg_length_m, cfg.turn_radius_m
    n = max(4, round(cfg.perimeter_m / spacing_m))
    s = np.arange(n) * (cfg.perimeter_m / n)
    xy = np.empty((len(s), 2))
    half_turn = math.pi * R
    for k, sk in enumerate(s):
        if sk < L:  # north leg, westbound
            xy[k] = (c[0] + L / 2 - sk, c[1] + R)
        elif sk < L + half_turn:  # west turn
            a = math.pi / 2 + (sk - L) / R
            xy[k] = (c[0] - L / 2 + R * math.cos(a), c[1] + R * math.sin(a))
        elif sk < 2 * L + half_turn:  # south leg, eastbound
            xy[k] = (c[0] - L / 2 + (sk - L - half_turn), c[1] - R)
        else:  # east turn
            a = -math.pi / 2 + (sk - 2 * L - half_turn) / R
            xy[k] = (c[0] + L / 2 + R * math.cos(a), c[1] + R * math.sin(a))
    return xy


def demo_scenario(cfg: VisionDemoConfig) -> tuple[Scenario, Building]:
    """The scene: the obstacle mid-way along the south leg (and low buildings, trees)."""
    lo, hi, c = _layout(cfg)
    R = cfg.turn_radius_m
    obstacle = Building.rectangle(
        [c[0], c[1] - R], cfg.obstacle_size_m, 0.0, height_m=cfg.obstacle_height_m, name="obstacle"
    )
    buildings = [obstacle]
    vegetation = []
    if cfg.extra_buildings:
        # Low houses (under the threshold of the climb rule) inside and outside the
        # oval, and trees: ASSUMED, to give the map something besides the obstacle.
        for dx, dy, sx, sy, h, hd in (
            (-40.0, 0.0, 14.0, 9.0, 6.0, 0.0),
            (25.0, 8.0, 10.0, 10.0, 8.0, 20.0),
            (-20.0, -R - 28.0, 12.0, 8.0, 5.0, 0.0),
            (45.0, R + 26.0, 12.0, 10.0, 7.0, -15.0),
        ):
            buildings.append(
                Building.rectangle([c[0] + dx, c[1] + dy], [sx, sy], math.radians(hd), height_m=h)
            )
        for dx, dy, rr, h in (
            (0.0, 5.0, 3.0, 6.0),
            (-60.0, -R - 20.0, 2.5, 4.0),
            (70.0, 0.0, 3.5, 7.0),
        ):
            vegetation.append(Vegetation(np.array([c[0] + dx, c[1] + dy]), rr, h))
    sc = Scenario(
        name="vision-demo",
        area_min=lo,
        area_max=hi,
        margin_m=cfg.margin_m,
        buildings=tuple(buildings),
        vegetation=tuple(vegetation),
        description="oval with a tall obstacle mid-way along the south leg (Figs. 6-7)",
        fugitive=FugitiveSpec(building="none"),  # a mapping flight: nobody hides
    )
    return sc, obstacle


@njit(cache=True)
def _clearance_kernel(dsm, x0, y0, res, positions, reach):
    # Smallest 3D distance from each position to the solid under the DSM: cell
    # (r, c) is the box [x0 + c res, +res] x [y0 + r res, +res] x (-inf, dsm[r, c]].
    # Cells beyond `reach` horizontally are skipped (they cannot be nearer than the
    # ground straight below when reach exceeds the height).
    n_rows, n_cols = dsm.shape
    out = np.empty(positions.shape[0])
    for k in range(positions.shape[0]):
        px, py, pz = positions[k, 0], positions[k, 1], positions[k, 2]
        c0 = max(cell_index(px - reach, x0, res), 0)
        c1 = min(cell_index(px + reach, x0, res), n_cols - 1)
        r0 = max(cell_index(py - reach, y0, res), 0)
        r1 = min(cell_index(py + reach, y0, res), n_rows - 1)
        best = np.inf
        for r in range(r0, r1 + 1):
            ya = y0 + r * res
            dy = max(ya - py, 0.0, py - (ya + res))
            for c in range(c0, c1 + 1):
                xa = x0 + c * res
                dx = max(xa - px, 0.0, px - (xa + res))
                dz = max(pz - dsm[r, c], 0.0)
                d2 = dx * dx + dy * dy + dz * dz
                if d2 < best:
                    best = d2
        out[k] = math.sqrt(best)
    return out


def clearance(world: World, positions: NDArray[np.float64], *, reach_m: float = 40.0) -> NDArray:
    """3D distance from each position (K, 3) to the world's truth surface solid, metres."""
    pts = np.ascontiguousarray(positions, dtype=np.float64).reshape(-1, 3)
    g = world.grid
    return _clearance_kernel(world.dsm, g.origin[0], g.origin[1], g.resolution, pts, reach_m)
