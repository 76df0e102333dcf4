"""Vegetation seen as vegetation (issue 14 item 2): tree detections with and without.

Flies ``tests/data/trees-town.toml`` (five buildings, six porous trees 5-9 m tall),
``tests/data/trees-touch.toml`` (one tree against a building's corner: one blob with
it) and ``tests/data/trees-town-bare.toml`` (the same buildings, no trees) for a few
seeds and team sizes, with the defaults. Every run's ``result.json`` scores each detection method
on the detecting aircraft's map at detection time (``buildings.methods``), so one run
gives the paper's methods (``rectangle``, ``split``) and the foliage ones
(``rectangle-foliage``, ``split-foliage``) on the same map. It prints recall, precision,
rectangle IoU and tree detections per method, and the echo shares
(:attr:`DetectedBuilding.echo_share`) of the paper method's blobs, trees against
buildings: the margin the threshold :data:`FOLIAGE_ECHO_FRACTION` has on each side.

Run (about 10 min on two cores)::

    PYTHONPATH=src .venv/bin/python benchmarks/trees_study.py --out out/trees-study
    PYTHONPATH=src .venv/bin/python benchmarks/trees_study.py --out out/trees-study --table

``--extinction K`` flies the treed town with every crown's coefficient set to K per
metre instead of the file's 0.3 (a sensitivity check; its runs are kept apart).
Results go to ``OUT/runs.jsonl`` (one line a run; a run already there is not flown again).
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import re
from pathlib import Path

import numpy as np

TREES = "tests/data/trees-town.toml"
TOUCH = "tests/data/trees-touch.toml"
BARE = "tests/data/trees-town-bare.toml"
METHODS = ("rectangle", "split", "rectangle-foliage", "split-foliage")
KEYS = ("recall", "precision", "mean_iou", "vegetation_detections")


def fly(job: tuple[str, int, int, float | None]) -> dict:
    from swarmsearch.sim.build import build_simulation
    from swarmsearch.sim.runspec import RunSpec
    from swarmsearch.sim.shape_overlaps import on_vegetation

    scenario, aircraft, seed, k = job
    spec = RunSpec(scenario=scenario, aircraft=aircraft, seed=seed)
    sim = build_simulation(spec)
    result = sim.run()
    d = result.to_dict()
    b = d["buildings"]
    shares: dict[str, list[float]] = {"tree": [], "building": []}
    agent = result.detecting_agent()
    if agent is not None:
        w = sim.world.scenario
        found = agent.mission.by_method["rectangle"]
        for det, tree in zip(found, on_vegetation(found, w.buildings, w.vegetation), strict=True):
            if math.isfinite(det.echo_share):
                shares["tree" if tree else "building"].append(det.echo_share)
    return {
        "scenario": TREES if k is not None else scenario,
        "job_scenario": scenario,
        "extinction": k,
        "aircraft": aircraft,
        "seed": seed,
        "outcome": d["outcome"],
        "mapping_time_s": d["mapping_time_s"],
        "n_truth": len(b["truth"]),
        "methods": b.get("methods"),
        "echo_shares": shares,
        "wall_time_s": d["wall_time_s"],
    }


def _fmt(v: float | None, digits: int = 2) -> str:
    return "-" if v is None or not np.isfinite(v) else f"{v:.{digits}f}"


def table(rows: list[dict]) -> str:
    out = [
        "| town | crowns k (/m) | aircraft | method | runs | recall | precision | IoU | "
        "tree detections (sum) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    groups = sorted({(r["scenario"], r["extinction"] or 0.0, r["aircraft"]) for r in rows})
    for scenario, k, n in groups:
        runs = [r for r in rows if (r["scenario"], r["extinction"] or 0.0, r["aircraft"]) ==
                (scenario, k, n) and r["methods"]]  # fmt: skip
        if not runs:
            continue
        for method in METHODS:
            cells = []
            for key in KEYS:
                v = [r["methods"][method][key] for r in runs]
                v = [x for x in v if x is not None]
                if key == "vegetation_detections":
                    cells.append(str(int(sum(v))) if v else "-")
                else:
                    cells.append(_fmt(float(np.mean(v)) if v else None))
            name = Path(scenario).stem
            bare = name == "trees-town-bare"
            kk = ("-" if bare else "0.3") if k == 0.0 else f"{k:g}"
            out.append(f"| {name} | {kk} | {n} | {method} | {len(runs)} | " + " | ".join(cells)
                       + " |")  # fmt: skip
    return "\n".join(out)


def share_table(rows: list[dict]) -> str:
    out = ["| crowns k (/m) | blobs | echo share min | median | max |", "|---|---|---|---|---|"]
    for k in sorted({r["extinction"] or 0.0 for r in rows if r["scenario"] == TREES}):
        runs = [r for r in rows if r["scenario"] == TREES and (r["extinction"] or 0.0) == k]
        for kind in ("tree", "building"):
            v = [x for r in runs for x in r["echo_shares"][kind]]
            kk = "0.3" if k == 0.0 else f"{k:g}"
            if v:
                out.append(f"| {kk} | {kind} ({len(v)}) | {min(v):.3f} | {np.median(v):.3f} | "
                           f"{max(v):.3f} |")  # fmt: skip
    return "\n".join(out)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("out/trees-study"))
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    p.add_argument("--aircraft", type=int, nargs="+", default=[1, 2])
    p.add_argument("--extinction", type=float, default=None)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--table", action="store_true", help="only print the tables")
    a = p.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    log = a.out / "runs.jsonl"
    rows = [json.loads(x) for x in log.read_text().splitlines()] if log.exists() else []
    if not a.table:
        done = {(r["scenario"], r["aircraft"], r["seed"], r["extinction"]) for r in rows}
        done |= {(r["job_scenario"], r["aircraft"], r["seed"], r["extinction"]) for r in rows}
        towns = [(TREES, None), (TOUCH, None), (BARE, None)]
        if a.extinction is not None:
            # The treed town with another coefficient: a copy of the file beside the log.
            text = Path(TREES).read_text()
            text = re.sub(r"(?m)^extinction = 0\.3", f"extinction = {a.extinction!r}", text)
            text = text.replace('name = "trees-town"', f'name = "trees-town-k{a.extinction:g}"')
            copy = a.out / f"trees-town-k{a.extinction:g}.toml"
            copy.write_text(text)
            towns = [(str(copy), a.extinction)]
        jobs = [(s, n, seed, k) for s, k in towns for n in a.aircraft for seed in a.seeds
                if (s, n, seed, k) not in done]  # fmt: skip
        with mp.get_context("spawn").Pool(a.workers, maxtasksperchild=1) as pool:
            for r in pool.imap_unordered(fly, jobs):
                rows.append(r)
                with log.open("a") as f:
                    f.write(json.dumps(r) + "\n")
                print(Path(r["scenario"]).stem, r["extinction"], r["aircraft"], r["seed"],
                      r["outcome"], f"{r['wall_time_s']:.0f} s", flush=True)  # fmt: skip
    print(table(rows))
    print()
    print(share_table(rows))


if __name__ == "__main__":
    main()
