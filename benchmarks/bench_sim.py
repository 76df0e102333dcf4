"""Real-time factor of a one-aircraft McKenna MAP run, and where the time goes.

    python benchmarks/bench_sim.py [--speed-fts 20] [--seed 0] [--profile]

Real-time factor = simulated seconds / wall seconds for the whole run (MAP, then the
hand-over). ``--profile`` adds a cProfile breakdown of the top functions by own time.
Single process, so one core.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time

from swarmsearch.paper import FT_M
from swarmsearch.sim.simulation import SimConfig, Simulation
from swarmsearch.world import build_world, load_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="mckenna")
    ap.add_argument("--speed-fts", type=float, default=20.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-time", type=float, default=1800.0)
    ap.add_argument("--profile", action="store_true")
    args = ap.parse_args()

    world = build_world(load_scenario(args.scenario))
    # Warm-up: JIT compilation (cached on disk after the first run) is not simulation time.
    Simulation(
        world, speed_mps=args.speed_fts * FT_M, seed=args.seed, config=SimConfig(max_time_s=2.0)
    ).run()
    sim = Simulation(
        world,
        speed_mps=args.speed_fts * FT_M,
        seed=args.seed,
        config=SimConfig(max_time_s=args.max_time),
    )
    prof = cProfile.Profile() if args.profile else None
    t0 = time.perf_counter()
    if prof:
        prof.enable()
    result = sim.run()
    if prof:
        prof.disable()
    wall = time.perf_counter() - t0
    print(f"scenario {args.scenario}, 1 aircraft, {args.speed_fts:g} ft/s, seed {args.seed}")
    print(f"  simulated      {result.sim_time_s:9.1f} s (mapping {result.mapping_time_s} s)")
    print(f"  wall           {wall:9.2f} s")
    print(f"  real-time factor {result.sim_time_s / wall:7.1f}")
    if prof:
        pstats.Stats(prof).sort_stats("tottime").print_stats(15)


if __name__ == "__main__":
    main()
