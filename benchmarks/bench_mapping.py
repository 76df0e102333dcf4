"""Throughput of the own-ship maps with laser-like scans.

Scene: a map grid covering 306 x 322 m at the paper's 10 ft (3.048 m) resolution, an
evidence grid over it from 3 m below to 45 m above the reference height (32 layers of
1.524 m). An aircraft flies east-west lanes at the 75 ft mapping altitude and 20 ft/s,
yawing along its track, with an LD-MRS-like pattern: 4 layers 0.8 deg apart x 340
azimuths over 85 deg = 1,360 beams a scan at 12.5 Hz, the fan pitched down so that it
meets flat ground 60 m ahead; every beam is 60 m long and returns (endpoints on the
ground). Each scan goes through ``scan_to_world``, ``HeightMap.insert_points`` and
``EvidenceGrid.insert_rays``; JIT compilation is done before timing.

Budget: a full-rate LD-MRS gives 17,000 rays per simulated second and the simulator
wants a real-time factor of at least 100, so a 1,360-ray scan should cost well under
1 ms for both maps together.

Run: ``.venv/bin/python benchmarks/bench_mapping.py [--scans N]``
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from swarmsearch.geometry.frames import rot_y
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.mapping import EvidenceGrid, HeightMap, scan_to_world
from swarmsearch.paper import DEFAULT_SPEED_MPS, MAP_RESOLUTION_M, MAPPING_ALTITUDE_M
from swarmsearch.sensors.readings import LaserScan
from swarmsearch.vehicles.state import State

EXTENT_M = (306.0, 322.0)
RANGE_M = 60.0
SCAN_HZ = 12.5


def ldmrs_directions() -> np.ndarray:
    """Unit beam directions in the body frame, shape (1360, 3): 4 layers x 340 azimuths."""
    layers = np.radians([-1.2, -0.4, 0.4, 1.2])
    az = np.radians(np.linspace(35.0, -50.0, 340))
    el, a = np.meshgrid(layers, az, indexing="ij")
    d = np.stack([np.cos(el) * np.cos(a), np.cos(el) * np.sin(a), np.sin(el)], axis=-1)
    # Mount pitched nose-down so the fan's centre meets the ground at RANGE_M.
    depression = math.asin(MAPPING_ALTITUDE_M / RANGE_M)
    return (d.reshape(-1, 3) @ rot_y(depression).T).copy()


def flight(n_scans: int) -> list[State]:
    """East-west lanes 40 m apart across the grid, one state per scan."""
    states = []
    step = DEFAULT_SPEED_MPS / SCAN_HZ
    x, y, heading = 20.0, 20.0, 0.0
    for _ in range(n_scans):
        states.append(State(position=[x, y, MAPPING_ALTITUDE_M], yaw=heading))
        x += step * math.cos(heading)
        if not 20.0 <= x <= EXTENT_M[0] - 20.0:
            heading = math.pi - heading
            x = min(max(x, 20.0), EXTENT_M[0] - 20.0)
            y = 20.0 + (y + 40.0 - 20.0) % (EXTENT_M[1] - 40.0)
    return states


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scans", type=int, default=2000, help="scans to time (default 2000)")
    args = ap.parse_args()

    grid = GridSpec.covering((0.0, 0.0), EXTENT_M, MAP_RESOLUTION_M)
    dirs = ldmrs_directions()
    states = flight(args.scans)
    # Ranges to flat ground at z = 0 are RANGE_M for the fan centre; make every beam
    # exactly RANGE_M long as the brief asks (endpoints within ~2 m of the ground).
    ranges = np.full(len(dirs), RANGE_M)
    scans = [
        LaserScan(i / SCAN_HZ, ranges, dirs, np.zeros(3), RANGE_M, 0.1) for i in range(len(states))
    ]

    hm = HeightMap(grid)
    eg = EvidenceGrid(grid, z_min=0.0)
    sp = scan_to_world(scans[0], states[0])  # JIT warm-up on a throwaway copy
    hm.copy().insert_points(sp.points, sp.point_variance, 0.0)
    eg.copy().insert_rays(sp.origin, sp.endpoints, sp.hit)

    t_conv = t_hm = t_eg = 0.0
    voxels = 0
    for scan, est in zip(scans, states, strict=True):
        t0 = time.perf_counter()
        sp = scan_to_world(scan, est)
        t1 = time.perf_counter()
        hm.insert_points(sp.points, sp.point_variance, scan.t)
        t2 = time.perf_counter()
        voxels += eg.insert_rays(sp.origin, sp.endpoints, sp.hit)
        t3 = time.perf_counter()
        t_conv += t1 - t0
        t_hm += t2 - t1
        t_eg += t3 - t2

    n = len(scans)
    rays = n * len(dirs)
    print(
        f"grid {grid.shape[0]} x {grid.shape[1]} cells x {eg.nz} layers; "
        f"{n} scans of {len(dirs)} rays"
    )
    print(f"scan_to_world        {1e3 * t_conv / n:7.3f} ms/scan")
    print(
        f"height map insert    {1e3 * t_hm / n:7.3f} ms/scan  {rays / t_hm / 1e6:6.2f} M points/s"
    )
    print(
        f"evidence grid insert {1e3 * t_eg / n:7.3f} ms/scan  {rays / t_eg / 1e6:6.2f} M rays/s"
        f"  ({voxels / n:.0f} voxels updated/scan)"
    )
    total = t_conv + t_hm + t_eg
    print(
        f"all three            {1e3 * total / n:7.3f} ms/scan  -> real-time factor "
        f"{1.0 / SCAN_HZ / (total / n):.0f} for one aircraft at {SCAN_HZ} Hz"
    )
    print(f"cells observed: {int(hm.observed.sum())} of {hm.observed.size}")


if __name__ == "__main__":
    main()
