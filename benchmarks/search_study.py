"""The whole mission against speed and seed, one aircraft (issue #3's acceptance study).

    python benchmarks/search_study.py [--seeds 3] [--workers 2] [--scenario mckenna]

For each speed 5..30 ft/s and seeds 0..N-1 (the fugitive's building is drawn from the
seed), prints the outcome, mapping and mission times, detection recall, precision and
mean IoU, and whether the fugitive was found; then a summary line.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor

from swarmsearch.paper import FT_M
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec
from swarmsearch.world import build_world, load_scenario


def one_run(job: tuple[str, float, int, float]) -> dict:
    scenario, speed_fts, seed, max_time = job
    world = build_world(load_scenario(scenario))
    r = build_simulation(
        RunSpec(speed_mps=speed_fts * FT_M, seed=seed, aircraft=1, max_time_s=max_time), world=world
    ).run()
    d = r.to_dict()
    b = d["buildings"]
    return {
        "speed_fts": speed_fts,
        "seed": seed,
        "outcome": d["outcome"],
        "mapping_s": d["mapping_time_s"],
        "mission_s": d["mission_time_s"],
        "recall": b.get("recall"),
        "precision": b.get("precision"),
        "iou": b.get("mean_iou"),
        "building": d["fugitive"]["building"],
        "found": d["fugitive"]["found_time_s"],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="mckenna")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--max-time", type=float, default=1800.0)
    args = ap.parse_args()
    jobs = [
        (args.scenario, s, seed, args.max_time)
        for s in (5, 10, 15, 20, 25, 30)
        for seed in range(args.seeds)
    ]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(one_run, jobs))
    print(
        "| ft/s | seed | outcome | mapping (s) | mission (s) | recall | precision | IoU "
        "| fugitive in | found at (s) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        iou = "-" if r["iou"] is None else f"{r['iou']:.2f}"
        found = "-" if r["found"] is None else f"{r['found']:.0f}"
        mapping = "-" if r["mapping_s"] is None else f"{r['mapping_s']:.0f}"
        print(
            f"| {r['speed_fts']} | {r['seed']} | {r['outcome']} | {mapping} "
            f"| {r['mission_s']:.0f} | {r['recall']} | {r['precision']} | {iou} "
            f"| {r['building']} | {found} |"
        )
    n = len(rows)
    print(
        f"\n{sum(r['outcome'] == 'CORRAL' for r in rows)}/{n} corralled, "
        f"{sum(r['recall'] == 1.0 and r['precision'] == 1.0 for r in rows)}/{n} with "
        f"recall = precision = 1, mean IoU >= 0.7 in "
        f"{sum((r['iou'] or 0) >= 0.7 for r in rows)}/{n}"
    )


if __name__ == "__main__":
    main()
