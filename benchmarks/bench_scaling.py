"""How the simulator's cost grows with the team and the town (issue 13's scaling figure).

    PYTHONPATH=src python benchmarks/bench_scaling.py [--aircraft 1 2 4 8 16 32]
        [--scenarios tiny mckenna] [--sim-s 60] [--json out/scaling.json]
        [--figure docs/img/scaling.png]

Each point is one run in this process (one core): the scenario flown by N laser
aircraft at 20 ft/s, seed 0, for ``--sim-s`` simulated seconds (the MAP phase: where
every aircraft scans, inserts and shares terrain at full rate, the costliest part of
a mission) or, with ``--whole``, to the end of the mission. Reported per point: wall
seconds, CPU seconds of this process (``time.process_time``: less sensitive than the
wall clock to other work on a shared machine) and the real-time factor by each
(simulated s / wall s, simulated s / CPU s). The JIT warm-up runs first and is not
timed.

The figure is log-log: wall seconds per simulated second against the team size, one
line per town, with the least-squares slope of log(cost) on log(N) over the points
from 2 aircraft up (a slope of 1 is cost linear in the team, 2 quadratic), and the
same against the town's area for the largest team measured in every town.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from swarmsearch.paper import FT_M
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec
from swarmsearch.sim.warmup import warm_up
from swarmsearch.world import build_world, load_scenario


def area_km2(world) -> float:
    """The search area of the world's scenario, km^2."""
    (x0, y0), (x1, y1) = world.scenario.area_min, world.scenario.area_max
    return (x1 - x0) * (y1 - y0) / 1e6


def measure(world, n: int, sim_s: float | None, max_time_s: float) -> dict:
    """One run of ``n`` aircraft: wall, CPU and simulated seconds, the outcome."""
    spec = RunSpec(
        scenario=world.scenario.name,
        speed_mps=20 * FT_M,
        seed=0,
        aircraft=n,
        max_time_s=max_time_s if sim_s is None else sim_s,
    )
    sim = build_simulation(spec, world=world)
    c0, w0 = time.process_time(), time.perf_counter()
    result = sim.run()
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    return {
        "scenario": world.scenario.name,
        "area_km2": area_km2(world),
        "aircraft": n,
        "sim_s": result.sim_time_s,
        "outcome": result.outcome,
        "wall_s": wall,
        "cpu_s": cpu,
        "rtf_wall": result.sim_time_s / wall,
        "rtf_cpu": result.sim_time_s / cpu,
    }


def slope(xs, ys) -> float:
    """Least-squares slope of log(y) on log(x)."""
    if len(xs) < 2:
        return math.nan
    return float(np.polyfit(np.log(xs), np.log(ys), 1)[0])


def figure(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))
    towns = sorted({r["scenario"] for r in rows}, key=lambda s: _area(rows, s))
    for town in towns:
        pts = sorted((r for r in rows if r["scenario"] == town), key=lambda r: r["aircraft"])
        n = [r["aircraft"] for r in pts]
        cost = [r["cpu_s"] / r["sim_s"] for r in pts]
        fit = [(a, c) for a, c in zip(n, cost, strict=True) if a >= 2]
        k = slope(*zip(*fit, strict=True)) if len(fit) >= 2 else math.nan
        ax.loglog(n, cost, "o-", label=f"{town} ({_area(rows, town):.2g} km², slope {k:.2f})")
    ax.axhline(1.0, color="0.6", lw=0.8, ls="--")
    ax.text(1, 1.05, "real time", color="0.4", fontsize=8)
    ax.set_xlabel("aircraft")
    ax.set_ylabel("CPU s per simulated s (one core)")
    ax.set_title("cost against the team")
    ax.legend(fontsize=8)
    # Against the town: every team size measured in every town.
    common = sorted(set.intersection(*({r["aircraft"] for r in rows if r["scenario"] == t}
                                       for t in towns)))  # fmt: skip
    for n in common:
        pts = sorted((r for r in rows if r["aircraft"] == n), key=lambda r: r["area_km2"])
        a = [r["area_km2"] for r in pts]
        cost = [r["cpu_s"] / r["sim_s"] for r in pts]
        bx.loglog(a, cost, "o-", label=f"{n} aircraft (slope {slope(a, cost):.2f})")
    bx.set_xlabel("search area, km²")
    bx.set_ylabel("CPU s per simulated s")
    bx.set_title("cost against the town")
    bx.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def _area(rows: list[dict], town: str) -> float:
    return next(r["area_km2"] for r in rows if r["scenario"] == town)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--aircraft", type=int, nargs="+", default=[1, 2, 4, 8, 16, 32])
    ap.add_argument("--scenarios", nargs="+", default=["tiny", "mckenna"])
    ap.add_argument("--sim-s", type=float, default=60.0, help="simulated seconds a point")
    ap.add_argument("--whole", action="store_true", help="whole missions instead")
    ap.add_argument("--max-time", type=float, default=1800.0, help="limit with --whole, s")
    ap.add_argument("--json", type=Path, help="write the rows here")
    ap.add_argument("--figure", type=Path, help="draw the log-log figure here")
    args = ap.parse_args()

    warm_up()
    rows = []
    for name in args.scenarios:
        world = build_world(load_scenario(name))
        for n in args.aircraft:
            r = measure(world, n, None if args.whole else args.sim_s, args.max_time)
            rows.append(r)
            print(
                f"{name:>12} {n:3d} aircraft: {r['sim_s']:6.1f} sim s in {r['wall_s']:7.2f} wall s "
                f"/ {r['cpu_s']:7.2f} CPU s: real-time factor {r['rtf_wall']:7.2f} (wall) "
                f"{r['rtf_cpu']:7.2f} (CPU), {r['outcome']}",
                flush=True,
            )
        pts = [r for r in rows if r["scenario"] == name and r["aircraft"] >= 2]
        if len(pts) >= 2:
            k = slope([r["aircraft"] for r in pts], [r["cpu_s"] / r["sim_s"] for r in pts])
            print(f"{name:>12}: CPU cost per simulated second grows as N^{k:.2f} (N >= 2)")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(rows, indent=1) + "\n")
    if args.figure:
        figure(rows, args.figure)
        print(f"wrote {args.figure}")


if __name__ == "__main__":
    main()
