"""Mapping time of each strategy against team size, seed and message loss (issue #15 item 1).

    python benchmarks/coordinated_mapping.py [--aircraft 1 2 4 8] [--seeds 10]
        [--strategies voronoi lawnmower frontier partition] [--speed-fts 20]
        [--loss 0.0] [--scenario mckenna] [--guidance stop pass coverage] [--workers 2]
        [--out FILE.json]
    python benchmarks/coordinated_mapping.py --matrix FILE.json [FILE.json ...]

Each run flies the mission (nobody hiding) only until every aircraft has left MAP, so
a study of many runs takes minutes, and reports the team's mapping time (the last
aircraft's end of MAP, as ``result.json`` counts it), the team's observed fraction
then, the closest horizontal approach between two aircraft while mapping, and the
efficiency against the lower bound (``swarmsearch.experiments.bounds``). A run that
has not finished mapping by ``--max-time`` counts as not finished.

The summary compares every strategy with the paper's Voronoi rule, seed by seed (the
same seed gives the same start, sensors and radio draws to every strategy): the mean
paired difference of mapping time, in percent of Voronoi's, with a 95 % t interval,
and the same against the best other existing strategy of each team size.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from scipy import stats

from swarmsearch.agent.modes import Mode
from swarmsearch.cli.mission import parse_settings
from swarmsearch.experiments.bounds import efficiency, lower_bound
from swarmsearch.paper import FT_M
from swarmsearch.sensors.laser import LaserParams
from swarmsearch.sim.build import build_simulation, load_world
from swarmsearch.sim.runspec import RunSpec

EXISTING = ("voronoi", "lawnmower", "frontier")
GUIDANCE = {
    "stop": {},
    "pass": {"guidance.mapping": "pass"},
    "coverage": {"guidance.viewpoint": "coverage"},
    "pass-coverage": {"guidance.mapping": "pass", "guidance.viewpoint": "coverage"},
}
"""MAP guidance variants (``--guidance``): the dotted overrides of each."""


def one_run(job: tuple) -> dict:
    scenario, strategy, n, seed, speed_fts, loss, max_time, guidance, extra = job
    spec = RunSpec(
        scenario=scenario,
        aircraft=n,
        strategy=strategy,
        seed=seed,
        speed_mps=speed_fts * FT_M,
        fugitive="none",
        max_time_s=max_time,
        loss=loss,
    )
    spec = spec.with_overrides({**GUIDANCE[guidance], **dict(extra)})
    sim = build_simulation(spec)
    wall = time.perf_counter()
    while sim.t < max_time and any(a.mode is Mode.MAP for a in sim.agents):
        sim.step()
    closest = sim.recorder.min_separation_m  # horizontal, as result.json's separation.min_m
    ends = [next((tr.t for tr in a.transitions if tr.source is Mode.MAP), None) for a in sim.agents]
    mapping = None if any(e is None for e in ends) else max(ends)
    observed = float(np.mean([a.observed_area().mean() for a in sim.agents]))
    return {
        "strategy": strategy if guidance == "stop" else f"{strategy}+{guidance}",
        "aircraft": n,
        "seed": seed,
        "loss": loss,
        "speed_fts": speed_fts,
        "mapping_s": mapping,
        "observed": observed,
        "closest_m": None if not math.isfinite(closest) else closest,
        "wall_s": time.perf_counter() - wall,
    }


def interval(diffs: list[float]) -> tuple[float, float, float]:
    """Mean and 95 % t interval of paired differences."""
    m = statistics.fmean(diffs)
    if len(diffs) < 2:
        return m, math.nan, math.nan
    half = stats.t.ppf(0.975, len(diffs) - 1) * statistics.stdev(diffs) / math.sqrt(len(diffs))
    return m, m - half, m + half


def paired(times: dict, by: dict, strategy: str, other: str | None, *, named: bool = True) -> str:
    """Mean paired difference of ``strategy``'s mapping times from ``other``'s, % of it
    (``named``: followed by the other's name)."""
    if other is None or other not in by or other == strategy:
        return "-"
    pairs = [
        (times[k], by[other][k])
        for k in times
        if times[k] is not None and by[other].get(k) is not None
    ]
    if not pairs:
        return "-"
    m, lo, hi = interval([100.0 * (a - b) / b for a, b in pairs])
    text = f"{m:+.1f} [{lo:+.1f}, {hi:+.1f}]"
    return f"{text} ({other})" if named else text


def bound_settings(extra: dict) -> dict:
    """The lower bound's sensor and altitude from the runs' ``--set`` overrides, so a
    study of another viewing geometry (``laser.*``, ``agent.mapping_altitude_m``,
    ``height_map.resolution_m``) is scored against that geometry's own bound."""
    out: dict = {}
    laser = {k.split(".", 1)[1]: v for k, v in extra.items() if k.startswith("laser.")}
    if laser:
        out["laser_params"] = LaserParams(**laser)
    if "agent.mapping_altitude_m" in extra:
        out["altitude_m"] = float(extra["agent.mapping_altitude_m"])
    if "height_map.resolution_m" in extra:
        out["resolution_m"] = float(extra["height_map.resolution_m"])
    return out


def summarise(rows: list[dict], scenario: str, speed_fts: float, extra: dict | None = None) -> str:
    world = load_world(scenario)
    geometry = bound_settings(extra or {})
    out = [
        "| aircraft | strategy | mean mapping (s) | finished | efficiency | closest (m) "
        "| vs voronoi, % [95 % CI] | vs best other existing, % [95 % CI] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for n in sorted({r["aircraft"] for r in rows}):
        bound = lower_bound(
            world, speed_mps=speed_fts * FT_M, n_aircraft=n, sensor="laser", **geometry
        )
        by = {}
        for r in rows:
            if r["aircraft"] == n:
                by.setdefault(r["strategy"], {})[r["seed"]] = r["mapping_s"]
        means = {
            s: statistics.fmean(v for v in t.values() if v is not None)
            for s, t in by.items()
            if any(v is not None for v in t.values())
        }
        for s, times in by.items():
            done = [v for v in times.values() if v is not None]
            closest = [
                r["closest_m"]
                for r in rows
                if r["aircraft"] == n and r["strategy"] == s and r["closest_m"] is not None
            ]

            others = [o for o in EXISTING if o in means and o != s]
            best = min(others, key=means.get) if others else None
            eff = statistics.fmean(efficiency(bound.bound_s, v) for v in done) if done else math.nan
            out.append(
                f"| {n} | {s} | {means.get(s, math.nan):.1f} | {len(done)}/{len(times)} "
                f"| {eff:.2f} | {min(closest) if closest else math.nan:.1f} "
                f"| {paired(times, by, s, 'voronoi')} | {paired(times, by, s, best)} |"
            )
    return "\n".join(out)


COORDINATED = ("partition", "sweep")
"""The built-in strategies told the team's positions (TeamAwareStrategy)."""


def matrix(files: list[str]) -> str:
    """One line per (scenario, speed, team size) of the ``--out`` files given: each
    strategy's mean mapping time, the best coordinated strategy against the paper's rule
    and against the best existing strategy (voronoi, lawnmower, frontier), paired by
    seed, and the efficiency of the fastest coordinated strategy (of the fastest
    strategy with one aircraft, where coordination has nobody to divide with)."""
    runs: dict[tuple, list[dict]] = {}
    for f in files:
        with open(f) as fh:
            doc = json.load(fh)
        scenario = doc["args"]["scenario"]
        for r in doc["rows"]:
            runs.setdefault((scenario, r["speed_fts"], r["aircraft"]), []).append(r)
    names = [s for s in (*EXISTING, *COORDINATED) if any(
        r["strategy"] == s for rs in runs.values() for r in rs)]  # fmt: skip
    out = [
        "| scenario | speed ft/s | aircraft | " + " | ".join(names) + " | best coordinated "
        "vs voronoi, % [95 % CI] | vs the best existing, % [95 % CI] | efficiency |",
        "|---|---|---|" + "---|" * len(names) + "---|---|---|",
    ]
    worlds: dict[str, object] = {}
    for (scenario, v, n), rows in sorted(runs.items()):
        by: dict[str, dict[int, float | None]] = {}
        for r in rows:
            by.setdefault(r["strategy"], {})[r["seed"]] = r["mapping_s"]
        means = {
            s: statistics.fmean(x for x in t.values() if x is not None)
            for s, t in by.items()
            if any(x is not None for x in t.values())
        }
        cells = [f"{means[s]:.1f}" if s in means else "-" for s in names]
        coord = [s for s in COORDINATED if s in means]
        existing = [s for s in EXISTING if s in means]
        best_existing = min(existing, key=means.get) if existing else None
        if n > 1 and coord:
            best = min(coord, key=means.get)
            vs_v = f"{best} " + paired(by[best], by, best, "voronoi", named=False)
            vs_b = paired(by[best], by, best, best_existing)
        else:
            best = min(means, key=means.get)
            vs_v = vs_b = "-"
        world = worlds.setdefault(scenario, load_world(scenario))
        bound = lower_bound(world, speed_mps=v * FT_M, n_aircraft=n, sensor="laser")
        done = [x for x in by[best].values() if x is not None]
        eff = statistics.fmean(efficiency(bound.bound_s, x) for x in done)
        out.append(
            f"| {scenario} | {v:g} | {n} | " + " | ".join(cells)
            + f" | {vs_v} | {vs_b} | {eff:.2f} ({best}) |"
        )  # fmt: skip
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="mckenna")
    ap.add_argument("--aircraft", type=int, nargs="+", default=[1, 2, 4, 8])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=0, help="seeds FIRST .. FIRST + SEEDS - 1")
    ap.add_argument("--strategies", nargs="+", default=[*EXISTING, "partition"])
    ap.add_argument("--speed-fts", type=float, default=20.0)
    ap.add_argument("--loss", type=float, default=None, help="frame loss (default: the preset's)")
    ap.add_argument("--max-time", type=float, default=600.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--guidance",
        nargs="+",
        default=["stop"],
        choices=list(GUIDANCE),
        help="MAP's stand-off guidance (guidance.mapping, guidance.viewpoint); a strategy "
        "flown with another than 'stop' is reported as STRATEGY+VARIANT",
    )
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a dotted parameter override for every run, read as run --set reads it; repeatable",
    )
    ap.add_argument("--out", default=None)
    ap.add_argument(
        "--matrix",
        nargs="+",
        metavar="FILE",
        help="fly nothing: one table of the --out files given (scenarios, speeds, teams)",
    )
    args = ap.parse_args()
    if args.matrix:
        print(matrix(args.matrix))
        return
    extra = tuple(parse_settings(args.set).items())
    jobs = [
        (args.scenario, s, n, seed, args.speed_fts, args.loss, args.max_time, g, extra)
        for n in args.aircraft
        for seed in range(args.first_seed, args.first_seed + args.seeds)
        for s in args.strategies
        for g in args.guidance
    ]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(one_run, jobs))
    table = summarise(rows, args.scenario, args.speed_fts, dict(extra))
    print(
        f"{args.scenario}, {args.speed_fts:g} ft/s, loss {args.loss}, "
        f"seeds {args.first_seed}-{args.first_seed + args.seeds - 1}:\n{table}"
    )
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"args": vars(args), "rows": rows, "table": table}, f, indent=1)


if __name__ == "__main__":
    main()
