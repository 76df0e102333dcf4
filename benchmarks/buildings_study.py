"""Buildings as they are (issue 14): the paper's rectangle method against the split one.

Flies every (scenario, team size, seed) once with the defaults and once with
``search.detection = "split"`` and ``search.loop = "outline"``. Every run's
``result.json`` scores both detection methods on the detecting aircraft's map at
detection time (``buildings.methods``), so the detection table comes from the default
runs; the second set shows the split method and the outline loop flying the whole
mission (outcome, mission time) and checks that the mapping, hence the detections,
are the same.

Run (about 20-40 min on two cores)::

    PYTHONPATH=src .venv/bin/python benchmarks/buildings_study.py --out out/buildings-study
    PYTHONPATH=src .venv/bin/python benchmarks/buildings_study.py --out out/buildings-study --table

The real-footprint towns (docs/real-towns.md)::

    PYTHONPATH=src .venv/bin/python benchmarks/buildings_study.py --out out/real-towns \
        --scenarios mckenna osm-marttila osm-ristinkallio osm-helsinki \
        --variants default --seeds 0 1 2 3 4 5 6 7 8 9

On a map of 5 ft cells (``--variants map-5ft``, docs/real-towns.md)::

    PYTHONPATH=src .venv/bin/python benchmarks/buildings_study.py --out out/real-towns-5ft \
        --scenarios mckenna osm-marttila osm-ristinkallio osm-helsinki osm-suurniitty \
        --variants map-5ft --seeds 0 1 2 3 4 5 6 7 8 9

Results go to ``OUT/runs.jsonl`` (one line a run; a run already there is not flown
again) and the markdown tables to stdout.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
from pathlib import Path

import numpy as np

SCENARIOS = ("mckenna", "geojson-demo", "tests/data/close-town.toml")
VARIANTS = {
    "default": {},
    "split+outline": {"search.detection": "split", "search.loop": "outline"},
    # The same missions on a map of 5 ft cells (half the paper's 10 ft): every
    # parameter given in cells (the split's neck, the wall offset) halves in metres
    # with it; the evidence grid follows the map.
    # The end rule's depth is in metres (aimpoint.min_node_value_m, 6.096 m: two cells
    # of 10 ft, four of 5 ft); "map-5ft" holds it at two cells of 5 ft (3.048 m), as
    # first flown when it was given in cells.
    "map-5ft": {"height_map.resolution_m": 1.524, "aimpoint.min_node_value_m": 3.048},
    # The same with the default depth, the paper's 6.1 m: what the finer map costs in
    # mapping time by itself.
    "map-5ft-end6m": {"height_map.resolution_m": 1.524},
}
MAP_VARIANTS = ("default", "map-5ft", "map-5ft-end6m")
"""Variants that change the maps, so each has its own detection table."""
KEYS = ("recall", "precision", "mean_iou", "outline_mean_iou", "split_errors", "merge_errors")


def fly(job: tuple[str, int, int, str]) -> dict:
    from swarmsearch.sim.build import build_simulation
    from swarmsearch.sim.runspec import RunSpec

    scenario, aircraft, seed, variant = job
    spec = RunSpec(scenario=scenario, aircraft=aircraft, seed=seed,
                   overrides=dict(VARIANTS[variant]))  # fmt: skip
    d = build_simulation(spec).run().to_dict()
    b = d["buildings"]
    return {
        "scenario": scenario,
        "aircraft": aircraft,
        "seed": seed,
        "variant": variant,
        "outcome": d["outcome"],
        "mapping_time_s": d["mapping_time_s"],
        "mission_time_s": d["mission_time_s"],
        "n_truth": len(b["truth"]),
        "methods": b.get("methods"),
        "wall_time_s": d["wall_time_s"],
    }


def _fmt(v: float | None, digits: int = 2) -> str:
    return "-" if v is None or not np.isfinite(v) else f"{v:.{digits}f}"


def table(
    rows: list[dict], scenarios: tuple[str, ...] = SCENARIOS, variant: str = "default"
) -> str:
    out = [
        "| scenario | aircraft | method | runs | recall | precision | rectangle IoU | "
        "outline IoU | split errors | merge errors |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    base = [r for r in rows if r["variant"] == variant and r["methods"]]
    for scenario in scenarios:
        for n in (1, 2):
            runs = [r for r in base if r["scenario"] == scenario and r["aircraft"] == n]
            if not runs:
                continue
            for method in ("rectangle", "split"):
                vals = {k: [r["methods"][method][k] for r in runs] for k in KEYS}
                cells = []
                for k in KEYS:
                    v = [x for x in vals[k] if x is not None]
                    digits = 1 if k.endswith("errors") else 2
                    cells.append(_fmt(float(np.mean(v)) if v else None, digits))
                name = Path(scenario).stem
                out.append(f"| {name} | {n} | {method} | {len(runs)} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def mission_table(rows: list[dict], scenarios: tuple[str, ...] = SCENARIOS) -> str:
    out = [
        "| scenario | aircraft | variant | runs | CORRAL | mapping time (s) | mission time (s) "
        "| same detections |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for scenario in scenarios:
        for n in (1, 2):
            for variant in VARIANTS:
                runs = [r for r in rows if (r["scenario"], r["aircraft"], r["variant"]) ==
                        (scenario, n, variant)]  # fmt: skip
                if not runs:
                    continue
                corral = sum(r["outcome"] == "CORRAL" for r in runs)
                t = np.mean([r["mission_time_s"] for r in runs])
                tm = [x for r in runs if (x := r["mapping_time_s"]) is not None]
                tm_text = _fmt(float(np.mean(tm)) if tm else None, 0)
                same = "-"
                if variant not in MAP_VARIANTS:
                    base = {(r["seed"]): r["methods"] for r in rows if (r["scenario"],
                            r["aircraft"], r["variant"]) == (scenario, n, "default")}  # fmt: skip
                    pairs = [(r["methods"], base.get(r["seed"])) for r in runs]
                    same = f"{sum(a == b for a, b in pairs if b is not None)}/{len(pairs)}"
                name = Path(scenario).stem
                out.append(f"| {name} | {n} | {variant} | {len(runs)} | {corral}/{len(runs)} | "
                           f"{tm_text} | {t:.0f} | {same} |")  # fmt: skip
    return "\n".join(out)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("out/buildings-study"))
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--scenarios", nargs="+", default=list(SCENARIOS),
                   help="scenario names or TOML paths (default: %(default)s)")  # fmt: skip
    p.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    p.add_argument("--table", action="store_true", help="only print the tables")
    a = p.parse_args()
    scenarios = tuple(a.scenarios)
    a.out.mkdir(parents=True, exist_ok=True)
    log = a.out / "runs.jsonl"
    rows = [json.loads(x) for x in log.read_text().splitlines()] if log.exists() else []
    if not a.table:
        done = {(r["scenario"], r["aircraft"], r["seed"], r["variant"]) for r in rows}
        jobs = [(s, n, seed, v) for v in a.variants for s in scenarios for n in (1, 2)
                for seed in a.seeds if (s, n, seed, v) not in done]  # fmt: skip
        with mp.get_context("spawn").Pool(a.workers, maxtasksperchild=1) as pool:
            for r in pool.imap_unordered(fly, jobs):
                rows.append(r)
                with log.open("a") as f:
                    f.write(json.dumps(r) + "\n")
                print(r["scenario"], r["aircraft"], r["seed"], r["variant"], r["outcome"],
                      f"{r['wall_time_s']:.0f} s", flush=True)  # fmt: skip
    for variant in MAP_VARIANTS:
        if any(r["variant"] == variant for r in rows):
            print(f"Detection, {variant} maps:")
            print(table(rows, scenarios, variant))
            print()
    print(mission_table(rows, scenarios))


if __name__ == "__main__":
    main()
