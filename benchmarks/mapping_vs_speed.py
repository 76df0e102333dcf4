"""Mapping time against commanded speed, one aircraft (the paper's Fig. 11 study).

    python benchmarks/mapping_vs_speed.py [--seeds 3] [--workers 2] [--scenario mckenna]

Runs 5..30 ft/s in steps of 5 with seeds 0..N-1 and prints a table of mapping time
(mean, min, max over seeds) and the observed share at the end of MAP. Uses a process
pool; each run is deterministic from its seed.
"""

from __future__ import annotations

import argparse
import statistics
from concurrent.futures import ProcessPoolExecutor

from swarmsearch.paper import FT_M
from swarmsearch.sim.simulation import SimConfig, Simulation
from swarmsearch.world import build_world, load_scenario


def one_run(job: tuple[str, float, int, float]) -> tuple[float, int, float | None, float | None]:
    scenario, speed_fts, seed, max_time = job
    world = build_world(load_scenario(scenario))
    r = Simulation(
        world, speed_mps=speed_fts * FT_M, seed=seed, config=SimConfig(max_time_s=max_time)
    ).run()
    return speed_fts, seed, r.mapping_time_s, r.observed_fraction


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="mckenna")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--max-time", type=float, default=1800.0)
    args = ap.parse_args()
    speeds = (5, 10, 15, 20, 25, 30)
    jobs = [(args.scenario, s, seed, args.max_time) for s in speeds for seed in range(args.seeds)]
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(one_run, jobs))
    print(
        f"| speed (ft/s) | mapping time (s), mean [min, max] over {args.seeds} seeds "
        "| observed at end of MAP | unfinished |"
    )
    print("|---|---|---|---|")
    for s in speeds:
        rows = [r for r in results if r[0] == s]
        times = [r[2] for r in rows if r[2] is not None]
        obs = [r[3] for r in rows if r[3] is not None]
        cell = (
            f"{statistics.mean(times):.0f} [{min(times):.0f}, {max(times):.0f}]" if times else "-"
        )
        obs_cell = f"{100 * statistics.mean(obs):.1f} %" if obs else "-"
        print(f"| {s} | {cell} | {obs_cell} | {len(rows) - len(times)} |")


if __name__ == "__main__":
    main()
