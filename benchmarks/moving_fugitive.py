"""A fugitive who moves: how often and how fast the team finds him, against his speed.

    python benchmarks/moving_fugitive.py [--speeds 0.5 1.5 3] [--seeds 0 1 2 3 4]
                                         [--rate 0.008333] [--aircraft 2]
                                         [--scenario mckenna] [--max-time 900]
                                         [--speed-fts 20]
                                         [--jobs 2] [--static] [--out FILE.json]

Each run flies ``--fugitive-moves`` (docs/fugitive.md) with the scenario's ``[fugitive]``
table changed to each speed (and ``--rate``, decisions per s, if given): his hiding
building drawn from the seed, the team mapping, detecting and searching by the paper's
rules, re-searching by its belief once every place is searched. Found means found
within ``--max-time`` s of simulated time (then held ``hold_s`` more in CORRAL).
``--static`` adds the paper's fugitive (he never moves) on the same seeds.

Prints, per speed: runs, the found fraction, the median and worst time to find him,
how many finds were in the open, his mean number of runs and time in the open, and the
mean share of the hold in which CORRAL kept him in sight. ``--out`` keeps every run.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace

from swarmsearch.sim.build import build_simulation, load_world
from swarmsearch.sim.runspec import RunSpec, speed_mps


def one(job: tuple[str, int, float | None, float | None, int, float, float]) -> dict:
    """One run: (scenario, seed, his speed m/s or None for the paper's fugitive, rate,
    aircraft, max time s, the team's speed m/s) -> its row."""
    scenario, seed, speed, rate, aircraft, max_time, team_mps = job
    world = load_world(scenario)
    moves = speed is not None
    if moves:
        f = replace(world.scenario.fugitive, speed_mps=speed)
        if rate is not None:
            f = replace(f, move_rate_per_s=rate)
        world = replace(world, scenario=replace(world.scenario, fugitive=f))
    spec = RunSpec(
        scenario=scenario,
        aircraft=aircraft,
        seed=seed,
        fugitive_moves=moves,
        max_time_s=max_time,
        speed_mps=team_mps,
    )
    wall = time.perf_counter()
    d = build_simulation(spec, world=world).run().to_dict()
    fug = d["fugitive"]
    m = fug.get("moving") or {}
    found_how = m.get("found_how", "inside" if fug["found_by"] is not None else None)
    return {
        "seed": seed,
        "speed_mps": speed,
        "aircraft": aircraft,
        "team_speed_mps": team_mps,
        "rate_per_s": m.get("move_rate_per_s"),
        "outcome": d["outcome"],
        "found": d["fugitive"]["found_time_s"] is not None,
        "found_time_s": d["fugitive"]["found_time_s"],
        "found_how": found_how,
        "start_building": (m.get("path") or [{"building": fug["building"]}])[0]["building"],
        "final_building": d["fugitive"]["building"],
        "moves": m.get("moves", 0),
        "refused_seen": m.get("refused_seen", 0),
        "reopened_places": sum(x or 0 for x in m.get("reopened_places") or []),
        "time_in_open_s": m.get("time_in_open_s", 0.0),
        "in_sight_fraction": m.get("in_sight_fraction"),
        "mapping_time_s": d["mapping_time_s"],
        "min_separation_m": d["separation"]["min_m"],
        "wall_s": time.perf_counter() - wall,
    }


def summary(rows: list[dict]) -> dict:
    """The found fraction and times of one speed's runs."""
    times = [r["found_time_s"] for r in rows if r["found"]]
    sights = [r["in_sight_fraction"] for r in rows if r["in_sight_fraction"] is not None]
    return {
        "runs": len(rows),
        "found_fraction": len(times) / len(rows) if rows else None,
        "median_found_s": statistics.median(times) if times else None,
        "max_found_s": max(times) if times else None,
        "found_in_open": sum(r["found_how"] == "open" for r in rows),
        "mean_moves": statistics.fmean(r["moves"] for r in rows),
        "mean_time_in_open_s": statistics.fmean(r["time_in_open_s"] for r in rows),
        "mean_in_sight_fraction": statistics.fmean(sights) if sights else None,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--scenario", default="mckenna")
    ap.add_argument("--aircraft", type=int, default=2)
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.5, 1.5, 3.0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--rate", type=float, default=None, help="decisions per s (default: scenario)")
    ap.add_argument("--max-time", type=float, default=900.0)
    ap.add_argument("--speed-fts", type=float, default=20.0, help="the team's speed, ft/s")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--static", action="store_true", help="add the paper's fugitive")
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    speeds: list[float | None] = [*([None] if args.static else []), *args.speeds]
    team_mps = speed_mps(fts=args.speed_fts)
    jobs = [
        (args.scenario, seed, v, args.rate, args.aircraft, args.max_time, team_mps)
        for v in speeds
        for seed in args.seeds
    ]
    wall = time.perf_counter()
    if args.jobs > 1:
        with ProcessPoolExecutor(args.jobs) as pool:
            rows = list(pool.map(one, jobs))
    else:
        rows = [one(j) for j in jobs]
    print(
        f"{args.scenario}, {args.aircraft} aircraft at {args.speed_fts:g} ft/s, "
        f"seeds {args.seeds}, max time {args.max_time:g} s, rate {args.rate or 'scenario'}"
    )
    print(
        f"{'speed m/s':>10} {'runs':>5} {'found':>6} {'median s':>9} {'worst s':>8} "
        f"{'in open':>8} {'moves':>6} {'open s':>7} {'in sight':>9}"
    )
    table = {}
    for v in speeds:
        s = summary([r for r in rows if r["speed_mps"] == v])
        table["paper" if v is None else f"{v:g}"] = s

        def fmt(x, spec):
            return "-" if x is None else format(x, spec)

        print(
            f"{'paper' if v is None else format(v, 'g'):>10} {s['runs']:>5} "
            f"{fmt(s['found_fraction'], '.0%'):>6} {fmt(s['median_found_s'], '.0f'):>9} "
            f"{fmt(s['max_found_s'], '.0f'):>8} {s['found_in_open']:>8} "
            f"{s['mean_moves']:>6.1f} {s['mean_time_in_open_s']:>7.0f} "
            f"{fmt(s['mean_in_sight_fraction'], '.2f'):>9}"
        )
    print(f"wall {time.perf_counter() - wall:.0f} s")
    if args.out:
        with open(args.out, "w") as fh:
            json.dump({"args": vars(args), "summary": table, "runs": rows}, fh, indent=1)


if __name__ == "__main__":
    main()
