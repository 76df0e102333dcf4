"""Speed of the camera aircraft's simulation: feature detection, tracking, mapping.

Two scenes, one camera aircraft at the default rates (20 frames/s) and 20 ft/s:

* ``demo``: the vision demo (``swarmsearch vision-demo``) as it runs, through the
  simulation loop (25 Hz dynamics steps) with its oval pilot
  (:func:`swarmsearch.experiments.vision_demo.demo_simulation`), without the per-frame
  recording for the figures;
* ``mckenna``: the built-in McKenna village (31 k landmarks at the default densities),
  east-west lanes 40 m apart at the 75 ft mapping altitude, heading along the track.

Per frame it times the camera simulation (:meth:`FeatureDetector.detect`, truth side)
and the aircraft's tracker (:meth:`CameraMapper.insert_frame`: matching, EKF updates,
deletion, conversion and map insertion), plus the guidance, climb rule and dynamics in
the demo (the rest of the loop's step). It reports detections and tracked features per
frame, EKF updates per second of wall time, and the real-time factor (simulated seconds
per wall second) of the whole loop on one core. JIT compilation is done before timing.

Target (issue #6): at least 50x real time.

With ``--outliers`` it also flies the demo with 0% and 10% wrong descriptors (same
seed) and with 0% under another seed, and prints how the camera-built maps differ
(:func:`swarmsearch.experiments.vision_demo.compare_height_maps`).

Run: ``.venv/bin/python benchmarks/bench_vision.py [--seconds S] [--outliers]``
"""

from __future__ import annotations

import argparse
import math
import os
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np

from swarmsearch import paper
from swarmsearch.experiments.vision_demo import (
    VisionDemoConfig,
    compare_height_maps,
    demo_simulation,
    run_vision_demo,
)
from swarmsearch.mapping import EvidenceGrid, HeightMap
from swarmsearch.mapping.camera_mapping import CameraMapper
from swarmsearch.sensors.camera import Camera
from swarmsearch.sensors.dsm_bounds import surface_bounds
from swarmsearch.sensors.features import FeatureDetector
from swarmsearch.vehicles.state import State
from swarmsearch.world import build_world, load_scenario
from swarmsearch.world.landmarks import generate_landmarks


def _lanes(world, n_frames: int, dt: float) -> list[State]:
    lo = world.scenario.area_min
    hi = world.scenario.area_max
    v = paper.DEFAULT_SPEED_MPS
    z = world.ground_m + paper.MAPPING_ALTITUDE_M
    states = []
    x, y, heading = lo[0], lo[1], 0.0
    for _ in range(n_frames):
        states.append(
            State(position=[x, y, z], velocity=[v * math.cos(heading), 0, 0], yaw=heading)
        )
        x += v * dt * math.cos(heading)
        if not lo[0] <= x <= hi[0]:
            heading = math.pi - heading
            x = min(max(x, lo[0]), hi[0])
            y += 40.0
            if y > hi[1]:
                y = lo[1]
    return states


def bench_mckenna(seconds: float) -> dict:
    world = build_world(load_scenario("mckenna"))
    ss = np.random.SeedSequence(0).spawn(3)
    lm = generate_landmarks(world, rng=np.random.default_rng(ss[0]))
    cam = Camera()
    det = FeatureDetector(lm.positions, cam, rng=np.random.default_rng(ss[1]))
    rng = np.random.default_rng(ss[2])
    dt = cam.params.frame_period_s
    bounds = surface_bounds(world.dsm)
    hm = HeightMap.covering(world.scenario.world_min, world.scenario.world_max)
    eg = EvidenceGrid(hm.grid, z_min=world.ground_m)
    mapper = CameraMapper(hm, eg)
    states = _lanes(world, int(seconds / dt), dt)
    for s in states[:40]:  # warm-up (JIT, caches)
        mapper.insert_frame(det.detect(world.dsm, world.grid, s, 0.0, rng, bounds=bounds).frame, s)
    mapper = CameraMapper(HeightMap(hm.grid), EvidenceGrid(hm.grid, z_min=world.ground_m))
    t_det = t_map = 0.0
    n_det = n_trk = 0
    for i, s in enumerate(states):
        t0 = time.perf_counter()
        d = det.detect(world.dsm, world.grid, s, i * dt, rng, bounds=bounds)
        t1 = time.perf_counter()
        mapper.insert_frame(d.frame, s)
        t2 = time.perf_counter()
        t_det += t1 - t0
        t_map += t2 - t1
        n_det += d.frame.n_detections
        n_trk += mapper.n_tracked
    n = len(states)
    return {
        "scene": "mckenna lanes",
        "landmarks": len(lm),
        "frames": n,
        "detect_ms": 1e3 * t_det / n,
        "track_ms": 1e3 * t_map / n,
        "other_ms": 0.0,
        "detections_per_frame": n_det / n,
        "tracked_per_frame": n_trk / n,
        "ekf_updates_per_s": mapper.updates / t_map,
        "ekf_updates_per_sim_s": mapper.updates / (n * dt),
        "converged": mapper.features_converged,
        "realtime_factor": n * dt / (t_det + t_map),
    }


def bench_demo(seconds: float) -> dict:
    """The demo as it runs: the simulation loop with the oval pilot, parts timed."""
    cfg = VisionDemoConfig(laps=seconds * paper.DEFAULT_SPEED_MPS / VisionDemoConfig().perimeter_m)
    run_vision_demo(VisionDemoConfig.small(), seed=1, record_depths=False)  # warm-up (JIT)
    sim, _, _, steps = demo_simulation(cfg, 0, record_depths=False)
    pilot, slot = sim.team[0].agent, sim.team[0].camera
    spent = {"detect": 0.0, "track": 0.0}

    def timed(fn, key):
        def wrapper(*args, **kwargs):
            t0 = time.perf_counter()
            out = fn(*args, **kwargs)
            spent[key] += time.perf_counter() - t0
            return out

        return wrapper

    # Instance attributes shadow the methods: the loop calls the timed ones.
    slot.read = timed(slot.read, "detect")
    pilot.mapper.insert_frame = timed(pilot.mapper.insert_frame, "track")
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.step()
    wall = time.perf_counter() - t0
    n = len(pilot.frames)
    mapper = pilot.mapper
    return {
        "scene": "vision demo oval",
        "landmarks": len(sim.landmarks),
        "frames": n,
        "detect_ms": 1e3 * spent["detect"] / n,
        "track_ms": 1e3 * spent["track"] / n,
        "other_ms": 1e3 * (wall - spent["detect"] - spent["track"]) / n,
        "detections_per_frame": pilot.detections_total / n,
        "tracked_per_frame": float(np.mean([f[7] for f in pilot.frames])),
        "ekf_updates_per_s": mapper.updates / spent["track"],
        "ekf_updates_per_sim_s": mapper.updates / sim.t,
        "converged": mapper.features_converged,
        "realtime_factor": sim.t / wall,
    }


def outlier_experiment() -> None:
    runs = {
        "0% seed 0": run_vision_demo(
            VisionDemoConfig(outlier_share=0.0), seed=0, record_depths=False
        ),
        "10% seed 0": run_vision_demo(
            VisionDemoConfig(outlier_share=0.1), seed=0, record_depths=False
        ),
        "0% seed 1": run_vision_demo(
            VisionDemoConfig(outlier_share=0.0), seed=1, record_depths=False
        ),
    }
    for name, r in runs.items():
        s = r.summary()
        print(
            f"{name:>11}: converged {s['features_converged']}, rejected {s['outliers_rejected']}, "
            f"error median {s['position_error_m_median']:.3f} m "
            f"p95 {s['position_error_m_p95']:.3f} m, "
            f"NEES {s['nees_mean']:.2f}, obstacle top {s['obstacle_mapped_top_m']:.2f} m, "
            f"cells observed {s['map_cells_observed']}, min clearance {s['min_clearance_m']:.2f} m"
        )
    base = runs["0% seed 0"].height_map
    for name in ("10% seed 0", "0% seed 1"):
        d = compare_height_maps(base, runs[name].height_map)
        print(f"0% seed 0 vs {name}: " + ", ".join(f"{k} {v:.3g}" for k, v in d.items()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated seconds per scene")
    ap.add_argument("--outliers", action="store_true", help="also run the outlier experiment")
    args = ap.parse_args()
    for res in (bench_demo(args.seconds), bench_mckenna(args.seconds)):
        print(
            f"{res['scene']}: {res['landmarks']} landmarks, {res['frames']} frames; "
            f"detect {res['detect_ms']:.3f} ms + track {res['track_ms']:.3f} ms "
            f"+ guidance/dynamics {res['other_ms']:.3f} ms per frame; "
            f"{res['detections_per_frame']:.0f} detections and {res['tracked_per_frame']:.0f} "
            f"tracked features per frame; {res['ekf_updates_per_s'] / 1e3:.0f} k EKF updates/s "
            f"({res['ekf_updates_per_sim_s']:.0f} per simulated s); "
            f"{res['converged']} points converged; real-time factor {res['realtime_factor']:.0f}x"
        )
    if args.outliers:
        outlier_experiment()


if __name__ == "__main__":
    main()
