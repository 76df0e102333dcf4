"""The paper's Figs. 6-7: a camera aircraft flies an oval over an obstacle and maps it.

"The vehicle was flown in an oval and an obstacle was placed in the middle of one of
the legs" (Johnson et al. 2013, "Vision-based Mapping"). Here one aircraft with the
monocular camera only (no laser) flies a racetrack at the paper's 75 ft mapping
altitude and 20 ft/s; a building taller than that altitude stands in the middle of
the south leg. It is flown by the mission's own loop
(:class:`~swarmsearch.sim.simulation.Simulation`, 25 Hz dynamics steps) with a
different brain, :class:`OvalPilot`, in place of the mission's agent:

1. the loop steps the dynamics and takes a camera frame at 20 Hz
   (:class:`~swarmsearch.sim.aircraft.CameraSlot`: the
   :class:`~swarmsearch.sensors.features.FeatureDetector` over landmarks placed by
   :func:`~swarmsearch.world.landmarks.generate_landmarks`, from the true state);
2. the pilot's :class:`~swarmsearch.mapping.camera_mapping.CameraMapper` tracks
   the features with its navigation estimate (the true state, as in the main
   simulation) and puts the converged points into its own height map and evidence grid;
3. its guidance follows the oval (pure pursuit of a point ``lookahead_m`` ahead on it)
   and commands ``max(mapping altitude, required altitude)``, the climb rule of the
   obstacle avoidance (:func:`~swarmsearch.planning.avoidance.required_altitude`) on
   the camera-built height map;
4. :func:`swarmsearch.vehicles.rotorcraft.step` flies the command.

The scene: an ASSUMED village-like layout (ours; the paper shows only the flight path
and the map): the obstacle (``obstacle_height_m``, default 27 m, 4 m above the
mapping altitude) plus a few low houses and trees around the oval.

Measures (:class:`VisionDemoResult`): the tracker's counts; the accuracy of the
converged points against the landmarks their features were started from (error
median and 95th percentile, and the mean NEES ``e^T C^-1 e``, 3 for a consistent
filter); whether the obstacle is in the map (a map cell over its footprint at least
``THRESHOLD_HEIGHT_M`` above the ground, the paper's building threshold); and the
smallest clearance, the 3D distance from the aircraft to the truth surface (the solid
below the DSM) over the flight.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from swarmsearch import paper
from swarmsearch.agent import Mode
from swarmsearch.comms.network import SimulatedNetwork
from swarmsearch.comms.presets import network_params
from swarmsearch.errors import ParameterError
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.mapping.camera_mapping import CameraMapper, CameraMappingParams, ConvergedPoints
from swarmsearch.mapping.evidence_grid import EvidenceGrid
from swarmsearch.mapping.height_map import HeightMap
from swarmsearch.planning.avoidance import TerrainAvoidanceParams, required_altitude
from swarmsearch.sensors.camera import Camera, CameraParams
from swarmsearch.sensors.features import FeatureDetector, FeatureParams
from swarmsearch.sensors.laser import LaserParams
from swarmsearch.sensors.readings import CameraFrame
from swarmsearch.sim.aircraft import Aircraft, CameraSlot
from swarmsearch.sim.config import SimConfig
from swarmsearch.sim.fugitive import Fugitive
from swarmsearch.sim.navigation import NavigationEstimator, NavigationParams
from swarmsearch.sim.runspec import RunSpec
from swarmsearch.sim.simulation import RunSetup, Simulation
from swarmsearch.vehicles.rotorcraft import RotorcraftParams
from swarmsearch.vehicles.state import Command, State
from swarmsearch.world import Building, FugitiveSpec, Scenario, Vegetation, World, build_world
from swarmsearch.world.landmarks import LandmarkParams, Landmarks, generate_landmarks

__all__ = [
    "OvalPilot",
    "VisionDemoConfig",
    "VisionDemoResult",
    "compare_height_maps",
    "demo_simulation",
    "oval_path",
    "run_vision_demo",
]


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
    # ground straight below when reach exceeds the height). The cell arithmetic
    # repeats GridSpec's on the scalars passed in.
    n_rows, n_cols = dsm.shape
    out = np.empty(positions.shape[0])
    for k in range(positions.shape[0]):
        px, py, pz = positions[k, 0], positions[k, 1], positions[k, 2]
        c0 = max(int(math.floor((px - reach - x0) / res)), 0)
        c1 = min(int(math.floor((px + reach - x0) / res)), n_cols - 1)
        r0 = max(int(math.floor((py - reach - y0) / res)), 0)
        r1 = min(int(math.floor((py + reach - y0) / res)), n_rows - 1)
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


# ---------------------------------------------------------------------------------------
# The run
# ---------------------------------------------------------------------------------------
@dataclass(eq=False)
class VisionDemoResult:
    """Everything the demo measured (arrays for the figures, numbers for the JSON).

    Attributes
    ----------
    config : VisionDemoConfig
    seed : int
    world : World
        The truth scene.
    obstacle : Building
    landmarks : Landmarks
    oval : ndarray of shape (K, 2)
        The commanded path.
    trajectory : ndarray of shape (F, 8)
        Per frame: t, x, y, z, commanded altitude, required altitude (nan: none),
        detections, tracked features.
    height_map : HeightMap
        The camera-built map.
    converged : ConvergedPoints
        Every point put into the map.
    landmark_of_converged : ndarray of shape (K,), int64
        Row in ``landmarks`` of the landmark each converged feature was started from.
    truth_of_converged : ndarray of shape (K, 3)
        Its position.
    depth_tracks : dict of int to ndarray of shape (n, 4)
        For a few features: frame, inverse depth, its sigma, true inverse depth.
    stats : dict
        The JSON summary (see :meth:`summary`).
    """

    config: VisionDemoConfig
    seed: int
    world: World
    obstacle: Building
    landmarks: Landmarks
    oval: NDArray[np.float64]
    trajectory: NDArray[np.float64]
    height_map: HeightMap
    converged: ConvergedPoints
    landmark_of_converged: NDArray[np.int64]
    truth_of_converged: NDArray[np.float64]
    depth_tracks: dict[int, NDArray[np.float64]]
    stats: dict[str, Any]

    def summary(self) -> dict[str, Any]:
        """The ``vision.json`` document (plain numbers, no NaN)."""
        return dict(self.stats)


def _finite_or_none(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


class OvalPilot:
    """The demo's brain: pure pursuit around the oval, camera mapping, the climb rule.

    A :class:`~swarmsearch.sim.aircraft.Brain` the simulation loop steps like an
    :class:`~swarmsearch.agent.Agent`: it sees only its navigation estimate and its
    camera frames, maps them into its own height map and evidence grid with a
    :class:`~swarmsearch.mapping.camera_mapping.CameraMapper`, and commands the speed
    towards a point ``lookahead_m`` ahead on the oval at
    ``max(mapping altitude, required altitude)`` over its own map. It never plans a
    mission (its mode stays MAP) and sends nothing.

    Attributes
    ----------
    frames : list of tuple
        Per camera frame: t (s), the estimate's x, y, z (m), the commanded altitude,
        the required altitude (nan: none), detections, tracked features.
    camera_centres : list of ndarray of shape (3,)
        The camera's position at each frame, world ENU m.
    history : list of tuple of ndarray
        Per frame, :meth:`CameraMapper.inverse_depths` (when recording depths).
    """

    mode = Mode.MAP

    def __init__(
        self,
        cfg: VisionDemoConfig,
        map_grid: GridSpec,
        *,
        ground_m: float,
        start_index: int,
        camera: Camera,
        record_depths: bool,
    ) -> None:
        self.cfg = cfg
        self.oval = oval_path(cfg, spacing_m=0.5)
        self.map_grid = map_grid
        self.height_map = HeightMap(map_grid)
        self.evidence = EvidenceGrid(map_grid, z_min=ground_m)
        self.mapper = CameraMapper(self.height_map, self.evidence, cfg.mapping)
        self.camera = camera
        self.record_depths = record_depths
        self.z_map = ground_m + cfg.mapping_altitude_m
        spacing = cfg.perimeter_m / len(self.oval)
        self._look = max(1, int(round(cfg.lookahead_m / spacing)))
        self._window = max(self._look, int(round(20.0 / spacing)))
        self._progress = start_index  # index along the oval, unwrapped
        self.estimate: State | None = None
        self._new_frame: tuple[int, int] | None = None
        self.detections_total = 0
        self.frames: list[tuple[float, ...]] = []
        self.camera_centres: list[NDArray[np.float64]] = []
        self.history: list[tuple[NDArray, NDArray, NDArray]] = []

    # -- the Brain interface ------------------------------------------------------------
    def sense(self, t: float, estimate: State, *readings: Any) -> None:
        self.estimate = estimate
        for r in readings:
            if isinstance(r, CameraFrame):
                self.camera_centres.append(self.camera.pose(estimate)[1])
                self.mapper.insert_frame(r, estimate)
                self.detections_total += r.n_detections
                self._new_frame = (r.n_detections, self.mapper.n_tracked)
                if self.record_depths:
                    self.history.append(self.mapper.inverse_depths())

    def receive(self, t: float, frames: Sequence[bytes]) -> None:
        pass  # alone in the sky

    def plan(self, t: float) -> bool:
        return False  # the route is fixed: the oval

    def command(self, t: float) -> Command:
        est = self.estimate
        assert est is not None, "sense() comes first"
        oval, n = self.oval, len(self.oval)
        ahead = (self._progress + np.arange(self._window)) % n
        d = np.sum((oval[ahead] - est.position[:2]) ** 2, axis=1)
        self._progress += int(np.argmin(d))
        target = oval[(self._progress + self._look) % n]
        to = target - est.position[:2]
        v_cmd = self.cfg.speed_mps * to / max(float(np.hypot(*to)), 1e-9)
        req = required_altitude(
            self.map_grid, self.height_map.height, est.position[:2], est.velocity[:2],
            params=self.cfg.avoidance,
        )  # fmt: skip
        alt = max(self.z_map, req)
        if self._new_frame is not None:
            n_det, n_tracked = self._new_frame
            self.frames.append((t, *est.position, alt, req if math.isfinite(req) else np.nan,
                                n_det, n_tracked))  # fmt: skip
            self._new_frame = None
        return Command(v_cmd, alt, None)

    def outbox(self, t: float) -> list[bytes]:
        return []

    def refused(self, frames: Sequence[bytes]) -> None:
        pass

    def observed_area(self) -> NDArray[np.bool_]:
        return self.height_map.observed


def demo_simulation(cfg: VisionDemoConfig, seed: int, record_depths: bool):
    """The demo as a :class:`~swarmsearch.sim.simulation.Simulation`: its world, one
    camera aircraft flown by an :class:`OvalPilot`, the truth landmarks; and the
    number of dynamics steps the flight takes."""
    scenario, obstacle = demo_scenario(cfg)
    world = build_world(scenario)
    ss_land, ss_app, ss_det, ss_net = np.random.SeedSequence(int(seed)).spawn(4)
    landmarks = generate_landmarks(world, cfg.landmarks, rng=np.random.default_rng(ss_land))
    fparams = cfg.features
    if cfg.outlier_share is not None:
        fparams = replace(fparams, outlier_share=cfg.outlier_share)
    camera = Camera(cfg.camera)
    detector = FeatureDetector(
        landmarks.positions, camera, fparams, rng=np.random.default_rng(ss_app)
    )

    # The aircraft's own maps, over the area plus a margin (as the agent's).
    res = paper.MAP_RESOLUTION_M
    k = math.ceil(40.0 / res)
    area = GridSpec.covering(scenario.area_min, scenario.area_max, res)
    map_grid = GridSpec(
        (area.origin[0] - k * res, area.origin[1] - k * res),
        res,
        (area.rows + 2 * k, area.cols + 2 * k),
    )
    oval = oval_path(cfg, spacing_m=0.5)
    s_idx = int(round(cfg.start_s_m / (cfg.perimeter_m / len(oval)))) % len(oval)
    pilot = OvalPilot(cfg, map_grid, ground_m=world.ground_m, start_index=s_idx,
                      camera=camera, record_depths=record_depths)  # fmt: skip
    slot = CameraSlot(detector, np.random.default_rng(ss_det), period_s=cfg.camera.frame_period_s)
    truth_nav = NavigationEstimator(NavigationParams(), np.random.default_rng(0))  # no draws
    team = [Aircraft(index=0, kinds=("camera",), agent=pilot, navigator=truth_nav, slots=[slot])]

    # Start on the oval at speed, heading along it, at the mapping altitude.
    p0 = oval[s_idx]
    heading = oval[(s_idx + 1) % len(oval)] - p0
    v0 = cfg.speed_mps * heading / np.linalg.norm(heading)
    start = State(position=[p0[0], p0[1], pilot.z_map], velocity=[v0[0], v0[1], 0.0],
                  yaw=math.atan2(heading[1], heading[0]))  # fmt: skip
    config = SimConfig()
    duration = cfg.laps * cfg.perimeter_m / cfg.speed_mps
    steps = int(math.ceil(duration / config.dt_s))
    spec = RunSpec(scenario=scenario.name, aircraft=1, sensors=("camera",), seed=int(seed),
                   speed_mps=cfg.speed_mps, network="ideal",
                   max_time_s=steps * config.dt_s)  # fmt: skip
    setup = RunSetup(
        spec=spec,
        config=config,
        vehicle=cfg.vehicle or RotorcraftParams().with_speed(cfg.speed_mps),
        laser=LaserParams(),
        camera=cfg.camera,
        navigation=NavigationParams(),
        landmarks=landmarks,
    )
    network = SimulatedNetwork(network_params("ideal"), 1, np.random.default_rng(ss_net))
    fugitive = Fugitive(world, np.random.default_rng(ss_net), emerges=config.fugitive_emerges)
    sim = Simulation(world, team, network=network, fugitive=fugitive, setup=setup,
                     initial_states=[start])  # fmt: skip
    return sim, obstacle, fparams, steps


def run_vision_demo(
    config: VisionDemoConfig | None = None,
    *,
    seed: int = 0,
    record_depths: bool = True,
    n_depth_tracks: int = 4,
) -> VisionDemoResult:
    """Fly the demo through the simulation loop and measure it (see the module docstring).

    Parameters
    ----------
    config : VisionDemoConfig, optional
    seed : int, keyword-only
        Run seed: landmarks, detector appearance, and per-frame detection noise come
        from independent streams spawned from it.
    record_depths : bool, keyword-only
        Record every feature's inverse depth per frame, for the convergence figure.
    n_depth_tracks : int, keyword-only
        How many feature histories to keep.

    Returns
    -------
    VisionDemoResult
    """
    cfg = VisionDemoConfig() if config is None else config
    if not isinstance(seed, int | np.integer) or isinstance(seed, bool) or seed < 0:
        raise ParameterError(f"seed: expected a non-negative whole number, got {seed!r}")
    wall0 = time.perf_counter()
    sim, obstacle, fparams, steps = demo_simulation(cfg, int(seed), record_depths)
    world, pilot, slot = sim.world, sim.team[0].agent, sim.team[0].camera
    assert isinstance(pilot, OvalPilot) and slot is not None and sim.landmarks is not None
    landmarks = sim.landmarks
    truth_path = np.empty((steps, 3))
    for k in range(steps):
        sim.step()
        truth_path[k] = sim.states[0].position

    # --- evaluation (truth side) ---
    mapper, height_map, map_grid = pilot.mapper, pilot.height_map, pilot.map_grid
    traj = np.array(pilot.frames, dtype=np.float64).reshape(-1, 8)
    n_frames = len(traj)
    conv = mapper.converged_points()
    if len(conv):
        lm_idx = np.array([slot.landmarks[s][d] for s, d in conv.source], dtype=np.int64)
        truth = landmarks.positions[lm_idx]
        err = conv.position - truth
        dist = np.linalg.norm(err, axis=1)
        nees = np.einsum("ki,ki->k", err, np.linalg.solve(conv.covariance, err[..., None])[..., 0])
    else:
        lm_idx = np.zeros(0, np.int64)
        truth = np.zeros((0, 3))
        dist = nees = np.zeros(0)

    # Obstacle in the map: a cell over its footprint at least the threshold height up.
    lo, hi = obstacle.bbox
    over = map_grid.mask_of_box(lo, hi)
    h_over = np.where(over, height_map.height, np.nan)
    top = float(np.nanmax(h_over)) if np.isfinite(h_over).any() else math.nan
    obstacle_in_map = bool(math.isfinite(top) and top - world.ground_m >= paper.THRESHOLD_HEIGHT_M)
    clear = clearance(world, truth_path)

    tracks: dict[int, NDArray[np.float64]] = {}
    if record_depths and len(conv):
        tracks = _depth_tracks(
            pilot.history, conv, lm_idx, landmarks, obstacle_index=0,
            centres=np.array(pilot.camera_centres), n=n_depth_tracks,
        )  # fmt: skip

    stats = mapper.stats()
    wall = time.perf_counter() - wall0
    summary = {
        "features_initialised": stats["features_initialised"],
        "features_converged": stats["features_converged"],
        "outliers_rejected": stats["outliers_rejected"],
        "position_error_m_median": _finite_or_none(np.median(dist)) if len(dist) else None,
        "position_error_m_p95": _finite_or_none(np.percentile(dist, 95)) if len(dist) else None,
        "nees_mean": _finite_or_none(np.mean(nees)) if len(nees) else None,
        "obstacle_in_map": obstacle_in_map,
        "min_clearance_m": float(clear.min()),
        # Beyond the list:
        "nees_median": _finite_or_none(np.median(nees)) if len(nees) else None,
        "features_deleted": stats["features_deleted"],
        "ekf_updates": stats["ekf_updates"],
        "switched_to_euclidean": stats["switched_to_euclidean"],
        "frames": stats["frames"],
        "detections_per_frame_mean": pilot.detections_total / max(n_frames, 1),
        "tracked_per_frame_mean": float(traj[:, 7].mean()) if n_frames else 0.0,
        "obstacle_height_m": cfg.obstacle_height_m,
        "obstacle_mapped_top_m": _finite_or_none(top - world.ground_m),
        "max_altitude_m": float(truth_path[:, 2].max() - world.ground_m),
        "map_cells_observed": int(height_map.observed.sum()),
        "outlier_share": fparams.outlier_share,
        "landmarks": len(landmarks),
        "sim_time_s": sim.t,
        "wall_time_s": wall,
        "seed": int(seed),
    }
    return VisionDemoResult(
        config=cfg,
        seed=int(seed),
        world=world,
        obstacle=obstacle,
        landmarks=landmarks,
        oval=pilot.oval,
        trajectory=traj,
        height_map=height_map,
        converged=conv,
        landmark_of_converged=lm_idx,
        truth_of_converged=truth,
        depth_tracks=tracks,
        stats=summary,
    )


def _depth_tracks(
    history: list[tuple[NDArray, NDArray, NDArray]],
    conv: ConvergedPoints,
    lm_idx: NDArray[np.int64],
    landmarks: Landmarks,
    *,
    obstacle_index: int,
    centres: NDArray[np.float64],
    n: int,
) -> dict[int, NDArray[np.float64]]:
    """Histories (frame, rho, sigma_rho, true rho) of a few converged features, half on
    the obstacle (the longest tracked) and half elsewhere (those at the 90th percentile
    of the track lengths: long enough to show the convergence, not the far-field
    stragglers that take the longest)."""
    on_obstacle = landmarks.building[lm_idx] == obstacle_index
    order = np.argsort(-conv.matches, kind="stable")
    pick = [int(i) for i in order if on_obstacle[i]][: n // 2]
    rest = np.flatnonzero(~on_obstacle)
    if rest.size:
        target = np.percentile(conv.matches[rest], 90)
        near = rest[np.argsort(np.abs(conv.matches[rest] - target), kind="stable")]
        pick += [int(i) for i in near[: n - len(pick)]]
    want = {int(conv.feature_id[i]): i for i in pick}
    rows: dict[int, list] = {fid: [] for fid in want}
    for f, (ids, rho, sig) in enumerate(history):
        hit = np.flatnonzero(np.isin(ids, list(want)))
        for j in hit:
            rows[int(ids[j])].append((f, rho[j], sig[j]))
    out = {}
    for fid, i in want.items():
        seq = int(conv.source[i, 0])
        true_rho = 1.0 / float(np.linalg.norm(landmarks.positions[lm_idx[i]] - centres[seq]))
        arr = np.array(rows[fid], dtype=float).reshape(-1, 3)
        out[fid] = np.column_stack([arr, np.full(len(arr), true_rho)])
    return out


def compare_height_maps(
    a: HeightMap,
    b: HeightMap,
    *,
    ground_m: float = 0.0,
    threshold_m: float = paper.THRESHOLD_HEIGHT_M,
) -> dict[str, float]:
    """How two height maps of the same grid differ (for the outlier experiment).

    Returns
    -------
    dict
        ``cells_a``, ``cells_b``: known cells of each; ``cells_both``;
        ``mean_abs_diff_m`` and ``p95_abs_diff_m`` over the cells known in both;
        ``tall_cells_a``, ``tall_cells_b``: cells at least ``threshold_m`` above the
        ground (what building detection thresholds), and ``tall_jaccard`` of the two
        sets (1 = the same cells).
    """
    ha, hb = a.height, b.height
    ka, kb = np.isfinite(ha), np.isfinite(hb)
    both = ka & kb
    diff = np.abs(ha[both] - hb[both])
    ta = ka & (np.where(ka, ha, -np.inf) - ground_m >= threshold_m)
    tb = kb & (np.where(kb, hb, -np.inf) - ground_m >= threshold_m)
    union = int((ta | tb).sum())
    return {
        "cells_a": int(ka.sum()),
        "cells_b": int(kb.sum()),
        "cells_both": int(both.sum()),
        "mean_abs_diff_m": float(diff.mean()) if diff.size else 0.0,
        "p95_abs_diff_m": float(np.percentile(diff, 95)) if diff.size else 0.0,
        "tall_cells_a": int(ta.sum()),
        "tall_cells_b": int(tb.sum()),
        "tall_jaccard": float((ta & tb).sum() / union) if union else 1.0,
    }
