"""The allocated search's solve at growing sizes: wall time and objective by start and budget.

    PYTHONPATH=src python benchmarks/bench_allocation.py [--sizes 15:2 50:4 100:8 216:16]
                                                         [--budgets 1 5 20 100]
                                                         [--seed 0] [--time-limit 60]

For each ``PLACES:AIRCRAFT`` size, a random town of that many places over 1 km x 1 km
(loops of 20-120 s, the aircraft at random points, 4 m/s between places; the places
of the real kilometre, ``osm-helsinki-city``, are 216 with 16 aircraft) is allocated
(:func:`swarmsearch.planning.allocation.allocate`) with each first solution
(``cheapest-arc``, ``greedy``), objective (``latency``, ``makespan``) and budget of
solutions (``max_solutions``), under a generous time limit so the budget is what stops
the search. Prints the wall time of each solve, the solver's status (``SUCCESS``: the
local optimum was reached) and the allocation's makespan and latency (s). The first
solve of the process (OR-Tools' start-up) is not counted. Not a test.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from swarmsearch.planning.allocation import (
    FIRST_SOLUTIONS,
    OBJECTIVES,
    AllocationParams,
    Vehicle,
    allocate,
)


def town(n: int, nv: int, rng: np.random.Generator) -> tuple[list[Vehicle], dict, dict]:
    places = {k: tuple(rng.uniform(0.0, 1000.0, 2)) for k in range(n)}
    service = {k: float(rng.uniform(20.0, 120.0)) for k in places}
    fleet = [Vehicle(i, tuple(rng.uniform(0.0, 1000.0, 2))) for i in range(nv)]
    return fleet, places, service


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", nargs="+", default=["15:2", "50:4", "100:8", "216:16"])
    ap.add_argument("--budgets", nargs="+", type=int, default=[1, 5, 20, 100])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--time-limit", type=float, default=60.0)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    allocate([Vehicle(0, (0.0, 0.0))], {1: (1.0, 1.0)}, {}, speed_mps=4.0)  # start-up
    print(f"{'places':>6} {'ac':>3} {'start':<12} {'objective':<9} {'budget':>6} "
          f"{'wall ms':>8} {'status':<8} {'makespan':>9} {'latency':>10}")  # fmt: skip
    for size in args.sizes:
        n, nv = (int(x) for x in size.split(":"))
        fleet, places, service = town(n, nv, rng)
        for first in FIRST_SOLUTIONS:
            for objective in OBJECTIVES:
                for budget in args.budgets:
                    params = AllocationParams(
                        objective=objective,
                        first_solution=first,
                        max_solutions=budget,
                        time_limit_s=args.time_limit,
                    )
                    t0 = time.perf_counter()
                    a = allocate(fleet, places, service, speed_mps=4.0, params=params)
                    ms = 1000.0 * (time.perf_counter() - t0)
                    if a is None:
                        print(f"{n:>6} {nv:>3} {first:<12} {objective:<9} {budget:>6} "
                              f"{ms:>8.0f} time limit")  # fmt: skip
                        continue
                    status = "SUCCESS" if a.status == "ROUTING_SUCCESS" else "budget"
                    print(f"{n:>6} {nv:>3} {first:<12} {objective:<9} {budget:>6} {ms:>8.0f} "
                          f"{status:<8} {a.makespan_s:>9.0f} {a.latency_s:>10.0f}")  # fmt: skip


if __name__ == "__main__":
    main()
