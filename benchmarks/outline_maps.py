"""Outlines re-scored offline: the detecting aircraft's map saved once per run.

Flies each (scenario, team size, seed) with the defaults, as
``benchmarks/buildings_study.py`` does, and saves the inputs of the detecting
aircraft's detection (its height map, observed cells, ground, echoes, the search
area) to ``OUT/maps/<scenario>-<n>-<seed>.pkl``, plus the run's study row to
``OUT/runs.jsonl``. Recording only wraps ``detect_buildings`` (the wrapper calls it
unchanged and keeps its arguments): the mission is the same.

Then ``--score`` re-runs both detection methods on every saved map with each outline
(``blob_outline(method=...)``) and prints the mean outline IoU, rectangle IoU, recall
and precision per (scenario, team size): an outline change is measured in seconds
instead of a study of missions.

Run::

    PYTHONPATH=src .venv/bin/python benchmarks/outline_maps.py --out out/outline-maps \
        --scenarios mckenna osm-marttila osm-ristinkallio osm-helsinki --seeds 0 1 2
    PYTHONPATH=src .venv/bin/python benchmarks/outline_maps.py --out out/outline-maps --score
"""

from __future__ import annotations

import argparse
import json
import pickle
from pathlib import Path

import numpy as np

KEYS = ("recall", "precision", "mean_iou", "outline_mean_iou", "split_errors", "merge_errors")


def fly(job: tuple[str, int, int, Path]) -> dict:
    import swarmsearch.agent.behaviours as behaviours
    from swarmsearch.sim.build import build_simulation
    from swarmsearch.sim.runspec import RunSpec

    scenario, aircraft, seed, out = job
    calls: list[tuple[tuple, dict, list]] = []
    real = behaviours.detect_buildings

    def recording(*args, **kwargs):
        # Copies: the map goes on filling after the detection.
        def copy(v):
            if isinstance(v, np.ndarray):
                return v.copy()
            if isinstance(v, tuple):
                return tuple(copy(x) for x in v)
            return v

        found = real(*args, **kwargs)
        calls.append((copy(args), {k: copy(v) for k, v in kwargs.items()}, found))
        return found

    behaviours.detect_buildings = recording
    try:
        sim = build_simulation(RunSpec(scenario=scenario, aircraft=aircraft, seed=seed))
        d = sim.run().to_dict()
    finally:
        behaviours.detect_buildings = real
    agent = next((a for a in sim.agents if a.buildings is not None), None)
    saved = None
    if agent is not None:
        chosen = agent.mission.by_method["rectangle"]
        for args, kwargs, found in calls:
            if (
                kwargs.get("method") == "rectangle"
                and chosen
                and any(x is chosen[0] for x in found)
            ):
                saved = {
                    "height": np.array(args[0]),
                    "grid": args[1],
                    "kwargs": {k: v for k, v in kwargs.items() if k != "method"},
                    "area": (np.asarray(agent.config.area_min), np.asarray(agent.config.area_max)),
                    "truth": sim.world.scenario.buildings,
                    "methods": d["buildings"]["methods"],
                }
                break
    name = Path(scenario).stem
    if saved is not None:
        (out / "maps").mkdir(parents=True, exist_ok=True)
        with (out / "maps" / f"{name}-{aircraft}-{seed}.pkl").open("wb") as f:
            pickle.dump(saved, f)
    b = d["buildings"]
    return {
        "scenario": scenario,
        "aircraft": aircraft,
        "seed": seed,
        "variant": "default",
        "outcome": d["outcome"],
        "mapping_time_s": d["mapping_time_s"],
        "mission_time_s": d["mission_time_s"],
        "n_truth": len(b["truth"]),
        "methods": b.get("methods"),
        "wall_time_s": d["wall_time_s"],
        "saved": saved is not None,
    }


def rescore(path: Path, outline: str, methods=("rectangle", "split")) -> dict:
    """Both methods' summaries on one saved map with the outline ``outline``."""
    from swarmsearch.planning.buildings import detect_buildings
    from swarmsearch.sim.scoring import score_detections

    s = pickle.loads(path.read_bytes())
    lo, hi = s["area"]
    res = {}
    for m in methods:
        found = detect_buildings(s["height"], s["grid"], method=m, outline=outline, **s["kwargs"])
        found = [b for b in found if np.all(b.center_xy >= lo) and np.all(b.center_xy <= hi)]
        res[m] = score_detections(
            found, s["truth"], map_resolution_m=s["grid"].resolution
        ).summary()
    return res


def score_table(out: Path, outlines: list[str]) -> str:
    """Per (scenario, team size, method): the recorded run's recall, precision,
    rectangle IoU and errors (the flown code's), and the outline IoU of each outline in
    ``outlines`` re-scored on the saved maps. Whether the re-scored keys other than the
    outline IoU equal the recorded ones is checked (they must: only outlines change)."""
    log = out / "runs.jsonl"
    rows = [json.loads(x) for x in log.read_text().splitlines()]
    groups: dict[tuple[str, int], list[tuple[dict, dict]]] = {}
    for r in rows:
        name = Path(r["scenario"]).stem
        path = out / "maps" / f"{name}-{r['aircraft']}-{r['seed']}.pkl"
        if not path.exists() or not r["methods"]:
            continue
        new = {o: rescore(path, o) for o in outlines}
        groups.setdefault((name, r["aircraft"]), []).append((r["methods"], new))
    head = ["recall", "precision", "rectangle IoU", "recorded outline IoU"]
    head += [f"{o} outline IoU" for o in outlines] + ["split errors", "merge errors", "same"]
    lines = ["| scenario | aircraft | method | runs | " + " | ".join(head) + " |",
             "|" + "---|" * (4 + len(head))]  # fmt: skip
    for (name, n), runs in sorted(groups.items()):
        for m in ("rectangle", "split"):

            def mean(ds, k):
                v = [d[k] for d in ds if d[k] is not None]
                return float(np.mean(v)) if v else float("nan")

            old = [o[m] for o, _ in runs]
            cells = [f"{mean(old, k):.2f}" for k in ("recall", "precision", "mean_iou")]
            cells.append(f"{mean(old, 'outline_mean_iou'):.3f}")
            cells += [f"{mean([x[o][m] for _, x in runs], 'outline_mean_iou'):.3f}"
                      for o in outlines]  # fmt: skip
            cells += [f"{mean(old, k):.1f}" for k in ("split_errors", "merge_errors")]
            same = all(
                o[m][k] == x[o2][m][k]
                for o, x in runs
                for o2 in outlines
                for k in (
                    "recall",
                    "precision",
                    "mean_iou",
                    "n_detected",
                    "split_errors",
                    "merge_errors",
                )
            )
            cells.append("yes" if same else "NO")
            lines.append(f"| {name} | {n} | {m} | {len(runs)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    import multiprocessing as mp

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("out/outline-maps"))
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--scenarios", nargs="+", default=["mckenna"])
    p.add_argument("--score", action="store_true", help="re-score the saved maps")
    p.add_argument("--outlines", nargs="+", default=["cells", "regular"])
    a = p.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    if a.score:
        print(score_table(a.out, a.outlines))
        return
    log = a.out / "runs.jsonl"
    rows = [json.loads(x) for x in log.read_text().splitlines()] if log.exists() else []
    done = {(r["scenario"], r["aircraft"], r["seed"]) for r in rows}
    jobs = [(s, n, seed, a.out) for s in a.scenarios for n in (1, 2) for seed in a.seeds
            if (s, n, seed) not in done]  # fmt: skip
    with mp.get_context("spawn").Pool(a.workers, maxtasksperchild=1) as pool:
        for r in pool.imap_unordered(fly, jobs):
            with log.open("a") as f:
                f.write(json.dumps(r) + "\n")
            print(r["scenario"], r["aircraft"], r["seed"], r["outcome"], r["saved"],
                  f"{r['wall_time_s']:.0f} s", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
