"""Synthetic sweeps for the report's tests: a known quadratic, written as ``results.csv``.

``make_rows`` builds the rows a sweep would write (by default mapping time
``a (v - 17.5)^2 + c`` per aircraft count plus Gaussian noise), ``write_csv`` writes
them, ``analyse`` reads them back into an :class:`Analysis`.
"""

import csv
from pathlib import Path

import numpy as np

from swarmsearch.experiments.report import Analysis, evaluate_claims, read_results
from swarmsearch.paper import FT_M

PNG = b"\x89PNG\r\n\x1a\n"
COLUMNS = [
    "key", "scenario", "strategy", "aircraft", "speed_mps", "speed_fts", "sensor",
    "network", "seed", "outcome", "stop_reason", "mapping_time_s", "mission_time_s",
    "observed_fraction", "recall", "precision", "mean_iou", "found_time_s",
    "separation_min_m", "separation_commanded_m", "separation_time_below_s",
    "comms_bytes", "comms_bytes_per_s", "terrain_cells_per_update_mean", "wall_time_s",
    "error",
]  # fmt: skip
SPEEDS = (5, 10, 15, 20, 25, 30)
# T = a (v - 17.5)^2 + c per aircraft count: the paper's shape, optimum at 17.5 ft/s.
TRUTH = {1: (2.0, 300.0), 2: (1.2, 220.0)}


def make_rows(
    *,
    speeds=SPEEDS,
    seeds=3,
    aircraft=(1, 2),
    strategies=("voronoi", "lawnmower"),
    scenario="mckenna",
    noise=8.0,
    time=None,
):
    """Synthetic runs: by default the known quadratic plus Gaussian noise."""
    rng = np.random.default_rng(7)
    rows = []
    for strategy in strategies:
        for n in aircraft:
            for v in speeds:
                for seed in range(seeds):
                    if time is None:
                        a, c = TRUTH[n]
                        t = a * (v - 17.5) ** 2 + c + (strategy != "voronoi") * 40.0
                    else:
                        t = time(scenario, n, v)
                    t += rng.normal(0.0, noise)
                    rows.append(
                        {
                            "key": f"{scenario}-{strategy}-{n}-{v}-{seed}",
                            "scenario": scenario,
                            "strategy": strategy,
                            "aircraft": n,
                            "speed_mps": repr(v * FT_M),
                            "speed_fts": v,
                            "sensor": "laser",
                            "network": "ethernet-11mbps",
                            "seed": seed,
                            "outcome": "CORRAL",
                            "stop_reason": "mission_complete",
                            "mapping_time_s": repr(t),
                            "mission_time_s": repr(t + 150.0),
                            "observed_fraction": 0.98,
                            "recall": 1.0,
                            "precision": 1.0,
                            "mean_iou": 0.8,
                            "found_time_s": repr(t + 100.0),
                            "separation_min_m": "" if n == 1 else 24.0 + rng.random(),
                            "separation_commanded_m": "" if n == 1 else 22.86,
                            "separation_time_below_s": "" if n == 1 else 0.0,
                            "comms_bytes": 900.0 * n * t,
                            "comms_bytes_per_s": 900.0 * n,
                            "terrain_cells_per_update_mean": 40.0,
                            "wall_time_s": 2.0,
                            "error": "",
                        }
                    )
    return rows


def write_csv(folder: Path, rows, columns=COLUMNS) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / "results.csv", "w", newline="") as f:
        w = csv.DictWriter(f, columns, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    return folder


def analyse(folder: Path, n_boot=300) -> Analysis:
    runs, columns = read_results(folder / "results.csv")
    return Analysis(runs, columns, sweep_dir=folder, n_boot=n_boot, seed=0)


def verdicts(an: Analysis) -> dict[str, str]:
    claims, _ = evaluate_claims(an)
    return {c.name[:3]: c.verdict for c in claims}
