"""Cost of one mapping-plan update: distance transform, Voronoi nodes, scoring, bookkeeping.

Scenes: the paper's search area at its 10 ft map resolution (480 x 530 ft = 48 x 53
cells, Table 1) and a 1000 x 1000 grid, each half observed in a blobby pattern
(Gaussian-smoothed noise thresholded at its median, seeded). The aircraft sits
outside the south-west corner. Timings are medians over repeated calls on one core,
after JIT compilation; the full update is ``MappingPlanner.plan`` in steady state
(a current target, no set-asides), also with nothing observed yet, the worst case
for the bookkeeping's flood of the target's region. The distance transform is timed for each of its
three kernels (numba two-pass, vectorised numpy, scipy ``distance_transform_cdt``).

Target: a full update on the 1000 x 1000 grid within 50 ms (the plan runs at most at
1 Hz, paper Table 1, and the simulator wants to run far faster than real time).

Run: ``.venv/bin/python benchmarks/bench_plan.py [--repeats N] [--seed S]``
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np
from scipy import ndimage

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.paper import MAP_RESOLUTION_M, SEARCH_AREA_M
from swarmsearch.planning import (
    AimpointParams,
    MappingPlanner,
    score_nodes,
    unobserved_distance,
    voronoi_nodes,
)

TARGET_MS = 50.0


def blobby_half_observed(shape: tuple[int, int], sigma_cells: float, seed: int) -> np.ndarray:
    """A bool mask, True on about half the cells, in smooth blobs of ~sigma cells."""
    rng = np.random.default_rng(seed)
    field = ndimage.gaussian_filter(rng.standard_normal(shape), sigma_cells)
    return field > np.median(field)


def median_ms(fn: Callable[[], object], repeats: int) -> float:
    fn()  # warm-up (JIT, caches)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(times))


def bench(name: str, grid: GridSpec, observed: np.ndarray, repeats: int) -> float:
    params = AimpointParams(give_up_s=1e9)  # steady state: never sets aside
    position = grid.xy_min - 20.0
    d = unobserved_distance(observed)
    rows, cols, values = voronoi_nodes(d, min_value=params.min_node_value_cells)
    nodes_xy = grid.cell_to_world(rows, cols).reshape(-1, 2)
    values_m = values * grid.resolution

    print(
        f"\n{name}: {grid.shape[0]} x {grid.shape[1]} cells, "
        f"{observed.mean():.0%} observed, {len(rows)} nodes"
    )
    for method in ("numba", "numpy", "scipy"):
        ms = median_ms(lambda m=method: unobserved_distance(observed, method=m), repeats)
        print(f"  unobserved_distance[{method:5s}] {ms:9.3f} ms")
    ms = median_ms(lambda: voronoi_nodes(d, min_value=params.min_node_value_cells), repeats)
    print(f"  voronoi_nodes               {ms:9.3f} ms")
    ms = median_ms(lambda: score_nodes(nodes_xy, values_m, position, 0.0, params=params), repeats)
    print(f"  score_nodes                 {ms:9.3f} ms")

    planner = MappingPlanner(grid, params)
    clock = iter(range(10**9))
    planner.plan(float(next(clock)), observed, position, 0.0)  # found the target
    full = median_ms(lambda: planner.plan(float(next(clock)), observed, position, 0.0), repeats)
    print(f"  MappingPlanner.plan (full)  {full:9.3f} ms")
    return full


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=30, help="timed calls per measurement")
    ap.add_argument("--seed", type=int, default=0, help="seed of the observed pattern")
    args = ap.parse_args()
    if args.repeats < 1:
        ap.error("--repeats must be >= 1")

    mckenna = GridSpec.covering((0.0, 0.0), SEARCH_AREA_M, MAP_RESOLUTION_M)
    bench(
        "McKenna search area at 10 ft",
        mckenna,
        blobby_half_observed(mckenna.shape, 3.0, args.seed),
        args.repeats,
    )
    big = GridSpec((0.0, 0.0), MAP_RESOLUTION_M, (1000, 1000))
    few = max(5, args.repeats // 3)
    full = bench("1000 x 1000 grid", big, blobby_half_observed(big.shape, 20.0, args.seed), few)
    # Worst case for the bookkeeping: the target's region is the whole grid.
    worst = bench("1000 x 1000 grid, nothing observed yet", big, np.zeros(big.shape, bool), few)
    for label, ms in (("half observed", full), ("nothing observed", worst)):
        verdict = "meets" if ms <= TARGET_MS else "MISSES"
        print(
            f"1000 x 1000 {label}: full update {ms:.1f} ms {verdict} the {TARGET_MS:.0f} ms target"
        )


if __name__ == "__main__":
    main()
