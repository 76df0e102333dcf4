"""Real-time factor of a McKenna run, and where the time goes.

    python benchmarks/bench_sim.py [--aircraft 1] [--speed-fts 20] [--seed 0]
                                   [--mapping-only] [--profile]

Real-time factor = simulated seconds / wall seconds, for the whole mission or, with
``--mapping-only``, for the MAP phase alone (the foundation issue's figure: one
aircraft, 20 ft/s, full LD-MRS rate). ``--profile`` adds a cProfile breakdown of the
top functions by own time. Single process, so one core.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time

from swarmsearch.agent import Mode
from swarmsearch.paper import FT_M
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec
from swarmsearch.world import build_world, load_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="mckenna")
    ap.add_argument("--speed-fts", type=float, default=20.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-time", type=float, default=1800.0)
    ap.add_argument("--aircraft", type=int, default=1)
    ap.add_argument(
        "--mapping-only",
        action="store_true",
        help="stop when MAP ends (the issue's MAP-run figure)",
    )
    ap.add_argument("--profile", action="store_true")
    args = ap.parse_args()

    world = build_world(load_scenario(args.scenario))
    # Warm-up: JIT compilation (cached on disk after the first run) is not simulation time.
    build_simulation(
        RunSpec(
            speed_mps=args.speed_fts * FT_M, seed=args.seed, aircraft=args.aircraft, max_time_s=2.0
        ),
        world=world,
    ).run()
    sim = build_simulation(
        RunSpec(
            speed_mps=args.speed_fts * FT_M,
            seed=args.seed,
            aircraft=args.aircraft,
            max_time_s=args.max_time,
        ),
        world=world,
    )
    prof = cProfile.Profile() if args.profile else None
    t0 = time.perf_counter()
    if prof:
        prof.enable()
    if args.mapping_only:
        # Step the loop by hand until every aircraft has left MAP.
        while any(a.mode is Mode.MAP for a in sim.agents) and sim.t < args.max_time:
            sim.step()
        sim_time, what = sim.t, "MAP phase"
    else:
        result = sim.run()
        sim_time, what = result.sim_time_s, f"mission ({result.outcome})"
    if prof:
        prof.disable()
    wall = time.perf_counter() - t0
    print(
        f"scenario {args.scenario}, {args.aircraft} aircraft, {args.speed_fts:g} ft/s, "
        f"seed {args.seed}: {what}"
    )
    print(f"  simulated        {sim_time:9.1f} s")
    print(f"  wall             {wall:9.2f} s")
    print(f"  real-time factor {sim_time / wall:9.1f}")
    if prof:
        pstats.Stats(prof).sort_stats("tottime").print_stats(15)


if __name__ == "__main__":
    main()
