"""Greedy against allocated search: the time to find the fugitive in each building.

    python benchmarks/allocated_search.py [--aircraft 1 2 4] [--seeds 0 1 2]
                                          [--scenario mckenna] [--out FILE.json]
                                          [--speed-fts 20] [--max-time 1800] [--workers 1]
                                          [--strategy voronoi] [--rules greedy allocated]
                                          [--loss P]
                                          [--configs voronoi/greedy voronoi/greedy+early
                                                     partition/allocated+early ...]

Until the fugitive gives himself up, a mission does not depend on where he hides: he
only waits (his spot is drawn from his own random stream), and nothing he does reaches
the aircraft before his surrender. So one mission with nobody hiding, flown until
every building is searched (LOITER), gives the find time for every building at once:
an observer applies his own surrender test (``Fugitive.surrender_check``: an aircraft
in SEARCH within his radius, horizontally, in index order) to each building's hiding
spot at every step, exactly where the loop applies it. The spot of building ``b`` is
the one a run with ``--fugitive b`` draws. A run with him in building ``b`` ends its
mission (MAP to CORRAL) at that find time plus the radio's hand-on to the rest of the
team (0.04-0.1 s); ``--check N`` flies N such runs in full and compares.

``--configs`` names each configuration as ``STRATEGY/RULE`` with ``+early`` for
searching while mapping (``--search-while-mapping``; an early search is flown in SEARCH,
so the same surrender test applies), ``+cover`` for the cover search path
(``search.loop = "cover"``) and ``+giveway`` for waiting aircraft that give way
(``guidance.give_way_m = 45.72``), ``+fast`` and ``+straights`` for the flight to
the path and along it at up to the mapping speed, ``+tail`` (``search.tail_first``)
and ``+yield`` (``search.yield_claims``); without it, ``--strategy`` with each of
``--rules``.

Prints one table row per team size and configuration (mean, median and worst find time
over the buildings and seeds) and the paired differences against the first
configuration and of each ``+early`` against the same one without; ``--out`` keeps every
find time.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace

from swarmsearch.agent.modes import Mode
from swarmsearch.cli.mission import parse_settings
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec, speed_mps


class FindTimes:
    """Observer: when each hiding spot's surrender test first passes (it changes nothing)."""

    def __init__(self, spots: dict[int, tuple[float, float]], radius_m: float) -> None:
        self.spots = dict(spots)
        self.radius_m = radius_m
        self.found: dict[int, tuple[float, int]] = {}

    def start(self, sim) -> None:
        pass

    def step(self, sim, planned: bool) -> None:
        for b, (fx, fy) in self.spots.items():
            if b in self.found:
                continue
            for i, (s, a) in enumerate(zip(sim.states, sim.agents, strict=True)):
                if a.mode is not Mode.SEARCH:
                    continue
                if math.hypot(s.position[0] - fx, s.position[1] - fy) <= self.radius_m:
                    self.found[b] = (sim.t, i)
                    break

    def finish(self, sim, result) -> None:
        pass


def spots_for(spec: RunSpec) -> tuple[dict[int, tuple[float, float]], float]:
    """Each building's hiding spot as a run of ``spec`` with him there draws it."""
    n = len(build_simulation(spec).world.scenario.buildings)
    spots, radius = {}, 0.0
    for b in range(n):
        f = build_simulation(replace(spec, fugitive=b)).fugitive
        spots[b], radius = f.xy, f.radius_m
    return spots, radius


OPTIONS = {
    "cover": {"search.loop": "cover"},
    "giveway": {"guidance.give_way_m": 45.72},
    "fast": {"search.approach": "mapping"},
    "straights": {"search.straights": "mapping"},
    "tail": {"search.tail_first": True},
    "yield": {"search.yield_claims": True},
}
"""Configuration suffixes beside ``+early`` and the parameters each sets (``+giveway``:
waiting aircraft give way within two separations; ``+fast``: the flight to each search
path's start at the mapping speed; ``+straights``: the path itself at up to the mapping
speed between its corners; ``+tail``: the team's tail first; ``+yield``: claims given up
in SEARCH to a teammate that wins them)."""


def parse_config(name: str) -> tuple[str, str, bool, dict]:
    """``"partition/allocated+early+cover"`` -> ``("partition", "allocated", True,
    {"search.loop": "cover"})``: strategy, rule, searching while mapping, parameters."""
    base, *suffixes = name.split("+")
    strategy, _, rule = base.partition("/")
    sets: dict = {}
    for x in suffixes:
        if x != "early" and x not in OPTIONS:
            raise SystemExit(f"--configs: unknown option +{x} in {name!r}")
        sets.update(OPTIONS.get(x, {}))
    return strategy, rule or "greedy", "early" in suffixes, sets


def label(r: dict) -> str:
    """A row's configuration name (rows of older files have no ``early``)."""
    name = f"{r['strategy']}/{r['search']}" + ("+early" if r.get("early") else "")
    sets = r.get("overrides") or {}
    return name + "".join(f" {k}={v}" for k, v in sorted(sets.items()))


def one(
    scenario: str,
    aircraft: int,
    rule: str,
    seed: int,
    strategy: str = "voronoi",
    early: bool = False,
    overrides: dict | None = None,
    speed_fts: float = 20.0,
    max_time_s: float = 1800.0,
    loss: float | None = None,
) -> dict:
    spec = RunSpec(scenario=scenario, aircraft=aircraft, seed=seed, search=rule,
                   strategy=strategy, search_while_mapping=early,
                   speed_mps=speed_mps(fts=speed_fts), max_time_s=max_time_s,
                   loss=loss)  # fmt: skip
    if overrides:
        spec = spec.with_overrides(overrides)
    spots, radius = spots_for(spec)
    sim = build_simulation(replace(spec, fugitive="none"))
    obs = FindTimes(spots, radius)
    sim.observers.append(obs)
    wall = time.perf_counter()
    d = sim.run().to_dict()
    return {
        "scenario": scenario,
        "speed_fts": speed_fts,
        "max_time_s": max_time_s,
        "loss": loss,
        "aircraft": aircraft,
        "search": rule,
        "strategy": strategy,
        "early": early,
        "overrides": dict(overrides or {}),
        "seed": seed,
        "outcome": d["outcome"],
        "mapping_time_s": d["mapping_time_s"],
        "loiter_time_s": d["mission_time_s"],
        "found": {str(b): list(v) for b, v in sorted(obs.found.items())},
        "missed": sorted(set(spots) - set(obs.found)),
        "wall_s": time.perf_counter() - wall,
        "separation_min_m": d["separation"]["min_m"],
        "early_searches": sum(len(x) for x in d.get("early_searches") or ()),
    }


def _one_job(job: tuple) -> dict:
    return one(*job)


def check(scenario: str, rows: list[dict], n: int) -> None:
    """Fly ``n`` missions with the fugitive placed and compare with the find times."""
    for r in rows[:n]:
        b = int(next(iter(r["found"])))
        spec = RunSpec(scenario=scenario, aircraft=r["aircraft"], seed=r["seed"],
                       search=r["search"], strategy=r["strategy"],
                       search_while_mapping=bool(r.get("early")), fugitive=b,
                       speed_mps=speed_mps(fts=r.get("speed_fts", 20.0)),
                       max_time_s=r.get("max_time_s", 1800.0), loss=r.get("loss"))  # fmt: skip
        spec = spec.with_overrides(r.get("overrides") or {})
        d = build_simulation(spec).run().to_dict()
        print(f"check: {r['aircraft']} aircraft, {label(r)}, seed {r['seed']}, building {b}: "
              f"observer {r['found'][str(b)][0]:.2f} s, run found {d['fugitive']['found_time_s']} s"
              f", mission {d['mission_time_s']:.2f} s")  # fmt: skip


def _min_sep(rs: list[dict]) -> str:
    seps = [r["separation_min_m"] for r in rs if r["separation_min_m"] is not None]
    return f"{min(seps):.2f}" if seps else "-"


def table(rows: list[dict]) -> None:
    print("| aircraft | configuration | runs | buildings found | mean find (s) | median (s) "
          "| worst (s) | mapping (s) | early searches | min separation (m) |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|")
    configs = list(dict.fromkeys(label(r) for r in rows))
    keyed = {}
    for n in sorted({r["aircraft"] for r in rows}):
        for c in configs:
            rs = [r for r in rows if r["aircraft"] == n and label(r) == c]
            if not rs:
                continue
            times = [v[0] for r in rs for v in r["found"].values()]
            keyed[n, c] = {(r["seed"], b): v[0] for r in rs for b, v in r["found"].items()}
            found = sum(len(r["found"]) for r in rs)
            total = found + sum(len(r["missed"]) for r in rs)
            early = sum(r.get("early_searches", 0) for r in rs) / len(rs)
            print(f"| {n} | {c} | {len(rs)} | {found}/{total} | {statistics.mean(times):.1f} | "
                  f"{statistics.median(times):.1f} | {max(times):.1f} | "
                  f"{statistics.mean(r['mapping_time_s'] for r in rs):.1f} | {early:.1f} | "
                  f"{_min_sep(rs)} |")  # fmt: skip
    pairs = [(configs[0], c) for c in configs[1:]]
    for c in configs:
        base = c.removesuffix("+early")
        if c.endswith("+early") and base in configs and (base, c) not in pairs:
            pairs.append((base, c))
    for n in sorted({r["aircraft"] for r in rows}):
        for g_name, a_name in pairs:
            g, a = keyed.get((n, g_name)), keyed.get((n, a_name))
            if g and a:
                paired(n, g_name, g, a_name, a)


def paired(n: int, g_name: str, g: dict, a_name: str, a: dict) -> None:
    """The paired difference ``a - g`` of two configurations' find times (s)."""
    common = sorted(set(g) & set(a))
    diff = [a[k] - g[k] for k in common]
    better = sum(d < -0.5 for d in diff)
    worse = sum(d > 0.5 for d in diff)
    mg = statistics.mean(g[k] for k in common)
    ma = statistics.mean(a[k] for k in common)
    half = 1.96 * statistics.stdev(diff) / math.sqrt(len(diff)) if len(diff) > 1 else math.nan
    worst = max(a[k] for k in common) - max(g[k] for k in common)
    seeds = sorted({k[0] for k in common})
    # The expected find time (the mean over the buildings) of each seed, both ways.
    t_a = [statistics.mean(a[k] for k in common if k[0] == s) for s in seeds]
    t_g = [statistics.mean(g[k] for k in common if k[0] == s) for s in seeds]
    per_seed = [x - y for x, y in zip(t_a, t_g, strict=True)]
    print(f"{n} aircraft: {a_name} - {g_name}, paired over {len(common)} (seed, building): "
          f"mean {statistics.mean(diff):+.1f} s [{statistics.mean(diff) - half:+.1f}, "
          f"{statistics.mean(diff) + half:+.1f}] ({100 * (ma - mg) / mg:+.1f} %), "
          f"worst {worst:+.1f} s, faster in {better}, slower in {worse}")  # fmt: skip
    if len(per_seed) > 1:
        from scipy.stats import t as student

        def t_half(xs: list[float]) -> float:
            return student.ppf(0.975, len(xs) - 1) * statistics.stdev(xs) / math.sqrt(len(xs))

        m, h = statistics.mean(per_seed), t_half(per_seed)
        print(f"  the expected find time (mean over the buildings), per seed: "
              f"{', '.join(f'{d:+.1f}' for d in per_seed)} s; over the {len(per_seed)} "
              f"seeds {m:+.1f} s, 95 % t-interval [{m - h:+.1f}, {m + h:+.1f}]")  # fmt: skip
        # The saving as claim (s8) of the report judges it: g = 1 - T / T_other per seed.
        gains = [1.0 - x / y for x, y in zip(t_a, t_g, strict=True)]
        m, h = statistics.mean(gains), t_half(gains)
        print(f"  saving g = 1 - T/T_{g_name} per seed: mean {m:+.1%}, 95 % t-interval "
              f"[{m - h:+.1%}, {m + h:+.1%}], least {min(gains):+.1%}")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="mckenna")
    ap.add_argument("--aircraft", type=int, nargs="+", default=[1, 2, 4])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--strategy", default="voronoi", help="mapping strategy of every run")
    ap.add_argument(
        "--rules", nargs="+", default=["greedy", "allocated"], help="search rules to fly"
    )
    ap.add_argument(
        "--configs",
        nargs="+",
        default=None,
        help="configurations STRATEGY/RULE[+early][+cover][+giveway][+fast][+straights]"
        "[+tail][+yield] (or --strategy, --rules)",
    )
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a dotted parameter of every run, e.g. early_search.max_share=1 (read as run --set)",
    )
    ap.add_argument("--speed-fts", type=float, default=20.0, help="search and mapping speed")
    ap.add_argument("--max-time", type=float, default=1800.0, help="simulated s a mission may fly")
    ap.add_argument("--loss", type=float, default=None, help="frame loss (default: the preset's)")
    ap.add_argument("--workers", type=int, default=1, help="missions flown at once (processes)")
    ap.add_argument("--out", default=None, help="write every find time here (JSON)")
    ap.add_argument("--check", type=int, default=0, help="fly this many placed runs to compare")
    ap.add_argument("--table", default=None, help="only print the table of this JSON file")
    args = ap.parse_args()
    if args.table:
        with open(args.table) as fh:
            table(json.load(fh))
        return
    configs = (
        [parse_config(c) for c in args.configs]
        if args.configs
        else [(args.strategy, rule, False, {}) for rule in args.rules]
    )
    sets = parse_settings(args.set)
    jobs = [
        (
            args.scenario,
            n,
            rule,
            seed,
            strategy,
            early,
            {**sets, **own},
            args.speed_fts,
            args.max_time,
            args.loss,
        )
        for seed in args.seeds
        for n in args.aircraft
        for strategy, rule, early, own in configs
    ]
    rows: list[dict] = []
    with ProcessPoolExecutor(args.workers) as pool:
        # In the jobs' order, so the file and the table do not depend on the workers.
        for r in pool.map(_one_job, jobs):
            rows.append(r)
            print(f"seed {r['seed']}, {r['aircraft']} aircraft, {label(r)}: {r['outcome']} at "
                  f"{r['loiter_time_s']:.1f} s, mapping {r['mapping_time_s']} s, "
                  f"{len(r['found'])} found, wall {r['wall_s']:.0f} s", flush=True)  # fmt: skip
            if args.out:
                with open(args.out, "w") as fh:
                    json.dump(rows, fh, indent=1)
    table(rows)
    if args.check:
        check(args.scenario, rows, args.check)


if __name__ == "__main__":
    main()
