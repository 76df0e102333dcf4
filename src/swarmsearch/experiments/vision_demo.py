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
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from swarmsearch import paper
from swarmsearch.comms.network import SimulatedNetwork
from swarmsearch.comms.presets import network_params
from swarmsearch.errors import ParameterError
from swarmsearch.experiments.oval_pilot import OvalPilot
from swarmsearch.experiments.vision_scene import (
    VisionDemoConfig,
    clearance,
    demo_scenario,
    oval_path,
)
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.mapping.camera_records import ConvergedPoints
from swarmsearch.mapping.height_map import HeightMap
from swarmsearch.sensors.camera import Camera
from swarmsearch.sensors.features import FeatureDetector
from swarmsearch.sensors.laser import LaserParams
from swarmsearch.sim.aircraft import Aircraft, CameraSlot
from swarmsearch.sim.config import SimConfig
from swarmsearch.sim.fugitive import Fugitive
from swarmsearch.sim.navigation import NavigationEstimator, NavigationParams
from swarmsearch.sim.runspec import RunSpec
from swarmsearch.sim.simulation import RunSetup, Simulation
from swarmsearch.vehicles.rotorcraft import RotorcraftParams
from swarmsearch.vehicles.state import State
from swarmsearch.world import Building, World, build_world
from swarmsearch.world.landmarks import Landmarks, generate_landmarks

__all__ = [
    "OvalPilot",
    "VisionDemoConfig",
    "VisionDemoResult",
    "compare_height_maps",
    "demo_simulation",
    "oval_path",
    "run_vision_demo",
]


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


def demo_simulation(cfg: VisionDemoConfig, seed: int, record_depths: bool):
    """The demo as a :class:`~swarmsearch.sim.simulation.Simulation`: its world, one
    camera aircraft flown by an :class:`OvalPilot`, the truth landmarks; and the
    number of dynamics steps the flight takes."""
    scenario, obstacle = demo_scenario(cfg)
    world = build_world(scenario)
    ss_land, ss_app, ss_det, ss_net, ss_fug = np.random.SeedSequence(int(seed)).spawn(5)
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
        network_preset="ideal",
    )
    network = SimulatedNetwork(network_params("ideal"), 1, np.random.default_rng(ss_net))
    fugitive = Fugitive(world, np.random.default_rng(ss_fug), emerges=config.fugitive_emerges)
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
