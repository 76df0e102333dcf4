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

Steady state (issue 13): a planner keeps its distance transform and nodes from plan
to plan (:class:`~swarmsearch.planning.incremental.IncrementalEnd`) and each plan
adds one swath strip, 80 m wide and 6 m long (6 m/s at 1 Hz), along a straight
track across the half-observed grid. Targets: <= 3 ms per plan update on
1000 x 1000, <= 60 ms on 4000 x 4000. Each step is timed once (the mask differs every
step); the median over the steps is reported, next to the full recomputation
(``end_rule`` without state) on the same masks.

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
from swarmsearch.planning.base import depth_cells, end_rule
from swarmsearch.planning.incremental import IncrementalEnd

TARGET_MS = 50.0
STEADY_TARGET_MS = {1000: 3.0, 4000: 60.0}
SWATH_M = (80.0, 6.0)  # strip width across the track, length along it (6 m/s at 1 Hz)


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
    depth = depth_cells(params.min_node_value_m, grid.resolution)
    rows, cols, values = voronoi_nodes(d, min_value=depth)
    nodes_xy = grid.cell_to_world(rows, cols).reshape(-1, 2)
    values_m = values * grid.resolution

    print(
        f"\n{name}: {grid.shape[0]} x {grid.shape[1]} cells, "
        f"{observed.mean():.0%} observed, {len(rows)} nodes"
    )
    for method in ("numba", "numpy", "scipy"):
        ms = median_ms(lambda m=method: unobserved_distance(observed, method=m), repeats)
        print(f"  unobserved_distance[{method:5s}] {ms:9.3f} ms")
    ms = median_ms(lambda: voronoi_nodes(d, min_value=depth), repeats)
    print(f"  voronoi_nodes               {ms:9.3f} ms")
    ms = median_ms(lambda: score_nodes(nodes_xy, values_m, position, 0.0, params=params), repeats)
    print(f"  score_nodes                 {ms:9.3f} ms")

    planner = MappingPlanner(grid, params)
    clock = iter(range(10**9))
    planner.plan(float(next(clock)), observed, position, 0.0)  # found the target

    def cold():
        # Forget the incremental state: the distance and nodes from scratch.
        planner._end_state = None
        planner.plan(float(next(clock)), observed, position, 0.0)

    full = median_ms(cold, repeats)
    print(f"  MappingPlanner.plan (full)  {full:9.3f} ms")
    same = median_ms(lambda: planner.plan(float(next(clock)), observed, position, 0.0), repeats)
    print(f"  MappingPlanner.plan (same mask again, incremental) {same:9.3f} ms")
    return full


def swath_steps(grid: GridSpec, observed: np.ndarray, steps: int):
    """Masks after each of ``steps`` plans: a strip added per plan along a track.

    The track runs east along the middle row from 10 % of the width; each strip is
    ``SWATH_M`` (across x along), cells rounded up."""
    width = int(np.ceil(SWATH_M[0] / grid.resolution))
    length = int(np.ceil(SWATH_M[1] / grid.resolution))
    mask = observed.copy()
    r0 = grid.shape[0] // 2 - width // 2
    c = grid.shape[1] // 10
    for _ in range(steps):
        mask[r0 : r0 + width, c : c + length] = True
        c = (c + length) % (grid.shape[1] - length)
        yield mask


def bench_steady(n: int, observed: np.ndarray, steps: int, *, target: bool = True) -> float:
    """Median ms of one steady-state plan update on an n x n grid (see the module doc)."""
    grid = GridSpec((0.0, 0.0), MAP_RESOLUTION_M, (n, n))
    params = AimpointParams(give_up_s=1e9)
    position = grid.xy_min - 20.0
    planner = MappingPlanner(grid, params)
    state = IncrementalEnd(planner.min_node_value_cells)
    warm = 5
    plan_ms, inc_ms, full_ms = [], [], []
    for k, mask in enumerate(swath_steps(grid, observed, warm + steps)):
        t0 = time.perf_counter()
        planner.plan(float(k), mask, position, 0.0)
        t1 = time.perf_counter()
        state.update(mask)
        t2 = time.perf_counter()
        if k >= warm and k < warm + max(3, steps // 10):  # the slow path, a few times
            end_rule(grid, mask, min_node_value_cells=planner.min_node_value_cells,
                     coverage_goal=params.coverage_goal)  # fmt: skip
            full_ms.append(time.perf_counter() - t2)
        if k >= warm:
            plan_ms.append(t1 - t0)
            inc_ms.append(t2 - t1)
    plan, inc, full = (1e3 * float(np.median(x)) for x in (plan_ms, inc_ms, full_ms))
    limit = STEADY_TARGET_MS[n]
    verdict = (
        ("meets" if plan <= limit else "MISSES") + f" the {limit:.0f} ms target"
        if target
        else f"(the {limit:.0f} ms target is for half observed)"
    )
    print(
        f"\n{n} x {n} steady state ({observed.mean():.0%} observed, one "
        f"{SWATH_M[0]:.0f} x {SWATH_M[1]:.0f} m strip per plan, {steps} plans):\n"
        f"  IncrementalEnd.update       {inc:9.3f} ms\n"
        f"  end_rule, full recompute    {full:9.3f} ms\n"
        f"  MappingPlanner.plan         {plan:9.3f} ms  {verdict}"
    )
    return plan


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=30, help="timed calls per measurement")
    ap.add_argument("--seed", type=int, default=0, help="seed of the observed pattern")
    ap.add_argument(
        "--steady-only", action="store_true", help="only the steady-state incremental updates"
    )
    args = ap.parse_args()
    if args.repeats < 1:
        ap.error("--repeats must be >= 1")

    for n in (1000, 4000):
        sigma = 20.0 * n / 1000
        bench_steady(n, blobby_half_observed((n, n), sigma, args.seed), max(20, args.repeats))
    # Early in a mission: little observed, the target's unobserved region is the grid.
    bench_steady(1000, np.zeros((1000, 1000), bool), max(20, args.repeats), target=False)
    if args.steady_only:
        return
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
