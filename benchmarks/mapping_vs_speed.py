"""Mapping time against commanded speed, one and two aircraft (the paper's Figs. 11, 13).

    python benchmarks/mapping_vs_speed.py [--seeds 3] [--aircraft 1 2] [--workers 2]

Runs 5..30 ft/s in steps of 5 with seeds 0..N-1 for each team size and prints a table
of mapping time (mean, min, max over seeds), the observed share at the end of MAP,
the minimum separation and the radio traffic (team total, bytes per second). Uses a
process pool; each run is deterministic from its seed.
"""

from __future__ import annotations

import argparse
import statistics
from concurrent.futures import ProcessPoolExecutor

from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec, speed_mps


def one_run(job: tuple[str, int, float, int, float, str]) -> dict:
    scenario, n, speed_fts, seed, max_time, network = job
    spec = RunSpec(
        scenario=scenario,
        aircraft=n,
        speed_mps=speed_mps(fts=speed_fts),
        seed=seed,
        max_time_s=max_time,
        network=network,
    )
    r = build_simulation(spec).run()
    d = r.to_dict()
    return {
        "n": n,
        "speed": speed_fts,
        "seed": seed,
        "mapping": d["mapping_time_s"],
        "observed": d["observed_fraction"],
        "sep": d["separation"]["min_m"],
        "bps": d["comms"]["bytes_per_s_mean"],
        "outcome": d["outcome"],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="mckenna")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--aircraft", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--max-time", type=float, default=1800.0)
    ap.add_argument("--network", default="ethernet-11mbps")
    args = ap.parse_args()
    speeds = (5, 10, 15, 20, 25, 30)
    jobs = [
        (args.scenario, n, s, seed, args.max_time, args.network)
        for n in args.aircraft
        for s in speeds
        for seed in range(args.seeds)
    ]
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(one_run, jobs))
    print(f"network {args.network}, {args.seeds} seeds per point\n")
    print(
        "| aircraft | speed (ft/s) | mapping time (s), mean [min, max] | observed at end "
        "of MAP | min separation (m) | radio (B/s) | outcomes |"
    )
    print("|---|---|---|---|---|---|---|")
    for n in args.aircraft:
        for s in speeds:
            rows = [r for r in results if r["n"] == n and r["speed"] == s]
            times = [r["mapping"] for r in rows if r["mapping"] is not None]
            obs = [r["observed"] for r in rows if r["observed"] is not None]
            seps = [r["sep"] for r in rows if r["sep"] is not None]
            cell = (
                f"{statistics.mean(times):.0f} [{min(times):.0f}, {max(times):.0f}]"
                if times
                else "-"
            )
            outcomes = ", ".join(sorted({r["outcome"] for r in rows}))
            obs_cell = f"{100 * statistics.mean(obs):.1f} %" if obs else "-"
            sep_cell = f"{min(seps):.1f}" if seps else "-"
            bps = statistics.mean(r["bps"] for r in rows)
            print(f"| {n} | {s} | {cell} | {obs_cell} | {sep_cell} | {bps:.0f} | {outcomes} |")


if __name__ == "__main__":
    main()
