"""Laser rays cast per second against the McKenna DSM, one core.

Fires the default LD-MRS-like pattern (4 layers x 340 azimuths = 1,360 rays a scan,
60.96 m range) from aircraft positions over the area at the paper's 22.86 m mapping
altitude with random headings, in batches of one scan (the simulator's call pattern)
and as one large batch: the plain DDA, with the max-height start (REFERENCE.md measured
3.2 M and 6.6 M rays/s on this machine), and with the default 16 x 16-cell tile level
(flat tiles in closed form) on top. The machine is shared: each row is the best of 5.

Usage::

    .venv/bin/python benchmarks/bench_raycast.py [--rays 1360000] [--seed 0] [--parallel]

Falls back to a synthetic 0.5 m DSM of a 306 x 322 m world with 15 box buildings of
4-13 m when ``swarmsearch.world`` cannot build the McKenna scenario yet.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from swarmsearch import paper
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.sensors import LaserScanner, cast_rays, surface_bounds
from swarmsearch.vehicles.state import State


def synthetic_town(seed: int = 0) -> tuple[np.ndarray, GridSpec, float, str]:
    """A 0.5 m DSM of a 306 x 322 m world with 15 non-overlapping box buildings, 4-13 m."""
    rng = np.random.default_rng(seed)
    grid = GridSpec((0.0, 0.0), 0.5, (644, 612))  # 322 m north x 306 m east
    dsm = np.zeros(grid.shape)
    boxes: list[tuple[float, float, float, float]] = []
    while len(boxes) < 15:
        w, d = rng.uniform(8.0, 25.0, size=2)
        x = rng.uniform(53.0, 253.0 - w)  # the village: the central ~200 m square
        y = rng.uniform(61.0, 261.0 - d)
        if any(x < bx1 + 4 and bx0 < x + w + 4 and y < by1 + 4 and by0 < y + d + 4
               for bx0, by0, bx1, by1 in boxes):  # fmt: skip
            continue
        boxes.append((x, y, x + w, y + d))
        dsm[grid.mask_of_box((x, y), (x + w, y + d))] = rng.uniform(4.0, 13.0)
    return dsm, grid, 0.0, "synthetic 306 x 322 m town, 15 boxes 4-13 m (fallback)"


def load_dsm(seed: int) -> tuple[np.ndarray, GridSpec, float, str]:
    try:
        from swarmsearch.world import build_world, load_scenario  # type: ignore[attr-defined]

        world = build_world(load_scenario("mckenna"))
        return (
            np.asarray(world.dsm, dtype=float),
            world.grid,
            float(world.ground_m),
            "McKenna scenario (swarmsearch.world)",
        )
    except (ImportError, AttributeError, FileNotFoundError) as exc:
        print(f"note: McKenna world unavailable ({exc.__class__.__name__}: {exc})")
        return synthetic_town(seed)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rays", type=int, default=1_360_000, help="rays per measurement")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--parallel", action="store_true", help="also time numba prange")
    args = ap.parse_args()

    dsm, grid, ground, label = load_dsm(args.seed)
    # A writable copy (bounds recomputed every scan) and a read-only one (the scanner
    # caches its bounds), whichever the world hands out.
    dsm = np.array(dsm, dtype=float)
    read_only = dsm.copy()
    read_only.setflags(write=False)
    rng = np.random.default_rng(args.seed)
    scanner = LaserScanner()
    n_scans = max(1, args.rays // scanner.n_rays)
    lo = grid.xy_min + 30.0
    hi = grid.xy_max - 30.0
    xy = rng.uniform(lo, hi, size=(n_scans, 2))
    yaw = rng.uniform(-np.pi, np.pi, size=n_scans)
    z = ground + paper.MAPPING_ALTITUDE_M
    rays = [scanner.world_rays(State([x, y, z], yaw=h)) for (x, y), h in zip(xy, yaw, strict=True)]
    big_o = np.repeat(np.array([o for o, _ in rays]), scanner.n_rays, axis=0)
    big_d = np.concatenate([d for _, d in rays])
    r_max = scanner.params.max_range_m
    tiled = surface_bounds(dsm)
    t0 = time.perf_counter()
    tiled = surface_bounds(dsm)
    t_bounds = time.perf_counter() - t0
    top_only = surface_bounds(dsm, tile_cells=1)
    plain = dataclasses.replace(top_only, top=np.inf)  # no bound: start at the origin
    h_top = tiled.top

    # Warm-up: JIT (or load the cache) before timing.
    cast_rays(dsm, grid, rays[0][0], rays[0][1], r_max, outside_height=ground)

    def per_scan(bounds) -> float:
        t0 = time.perf_counter()
        for o, d in rays:
            cast_rays(dsm, grid, o, d, r_max, outside_height=ground, bounds=bounds)
        return time.perf_counter() - t0

    def one_batch(bounds, parallel: bool = False) -> float:
        t0 = time.perf_counter()
        cast_rays(
            dsm, grid, big_o, big_d, r_max,
            outside_height=ground, bounds=bounds, parallel=parallel,
        )  # fmt: skip
        return time.perf_counter() - t0

    def full_scan(dsm, bounds) -> float:
        srng = np.random.default_rng(1)
        states = [State([x, y, z], yaw=h) for (x, y), h in zip(xy, yaw, strict=True)]
        t0 = time.perf_counter()
        for s in states:
            scanner.scan(dsm, grid, s, 0.0, srng, outside_height=ground, bounds=bounds)
        return time.perf_counter() - t0

    n = n_scans * scanner.n_rays
    ref = cast_rays(dsm, grid, big_o, big_d, r_max, outside_height=ground, bounds=plain)
    got = cast_rays(dsm, grid, big_o, big_d, r_max, outside_height=ground, bounds=tiled)
    assert np.allclose(ref, got, atol=1e-9, equal_nan=True), "tiled and plain DDA disagree"
    hits = np.isfinite(got).mean()
    rows = [
        ("per scan (1,360 rays), plain DDA", lambda: per_scan(plain)),
        ("per scan, max-height start", lambda: per_scan(top_only)),
        ("per scan, max-height + tiles", lambda: per_scan(tiled)),
        ("one batch, plain DDA", lambda: one_batch(plain)),
        ("one batch, max-height start", lambda: one_batch(top_only)),
        ("one batch, max-height + tiles", lambda: one_batch(tiled)),
        ("LaserScanner.scan, bounds passed", lambda: full_scan(dsm, tiled)),
        ("LaserScanner.scan, read-only dsm", lambda: full_scan(read_only, None)),
        ("LaserScanner.scan, writable dsm", lambda: full_scan(dsm, None)),
    ]
    if args.parallel:
        one_batch(tiled, parallel=True)  # JIT the parallel kernel
        rows.append(("one batch, tiles, parallel, 2 threads", lambda: one_batch(tiled, True)))

    print(f"scene: {label}; dsm {dsm.shape} at {grid.resolution} m, tallest {h_top:.1f} m")
    print(f"{n:,} rays = {n_scans} scans at {paper.MAPPING_ALTITUDE_M} m, {hits:.1%} return")
    print(f"surface_bounds(dsm): {t_bounds * 1e3:.2f} ms (once per DSM)")
    print(f"{'method':<36} {'M rays/s':>9} {'us/scan':>8}")
    for name, fn in rows:
        best = min(fn() for _ in range(5))
        print(f"{name:<36} {n / best / 1e6:9.2f} {best / n_scans * 1e6:8.1f}")


if __name__ == "__main__":
    main()
