"""How often a mapping planner finds every remaining target set aside, and what it costs.

    PYTHONPATH=src python benchmarks/set_aside_wait.py --scenario mckenna \\
        --aircraft 2 4 8 --speed-fts 20 30 \\
        --strategies voronoi partition frontier lawnmower sweep --seeds 5 [--jobs 2]

Flies each combination to the end of mapping (``until = "mapped"``) with
``aimpoint.early_return = false`` (the rule before 2026-12-25: stand by for the
set-aside place that returns first) and counts the plans that stood by; each run that
did is flown again with the default (the place back at once) and both mapping times
are printed (docs/strategies.md, "Standing by for a set-aside place"). A run that never
stands by is the same either way, so it is not flown twice.
"""

from __future__ import annotations

import argparse
import itertools
from concurrent.futures import ProcessPoolExecutor


def _fly(case: tuple) -> tuple[tuple, int, float | None]:
    """(case, plans that stood by, mapping time s) of one run."""
    scenario, n, fts, seed, strategy, early = case
    from swarmsearch.paper import FT_M
    from swarmsearch.planning import places
    from swarmsearch.sim.build import build_simulation
    from swarmsearch.sim.runspec import RunSpec

    waits = 0
    first_back = places.PlaceBook._first_back

    def counted(self, holders):
        # Without early returns this is asked only when every target is set aside.
        nonlocal waits
        back = first_back(self, holders)
        waits += back is not None and not self.params.early_return
        return back

    spec = RunSpec(
        scenario=scenario,
        aircraft=n,
        speed_mps=fts * FT_M,
        seed=seed,
        strategy=strategy,
        until="mapped",
        overrides={"aimpoint.early_return": early},
    )
    # Counted for this run only: the main process flies the second runs itself.
    places.PlaceBook._first_back = counted
    try:
        result = build_simulation(spec).run()
    finally:
        places.PlaceBook._first_back = first_back
    return case, waits, result.mapping_time_s


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", nargs="+", default=["mckenna"])
    ap.add_argument("--aircraft", nargs="+", type=int, default=[2])
    ap.add_argument("--speed-fts", nargs="+", type=float, default=[20.0])
    ap.add_argument("--strategies", nargs="+", default=["voronoi"])
    ap.add_argument("--seeds", type=int, default=3, help="seeds FIRST..FIRST+N-1")
    ap.add_argument("--first-seed", type=int, default=0, metavar="FIRST")
    ap.add_argument("--jobs", type=int, default=1)
    args = ap.parse_args()
    cases = [
        (sc, n, v, seed, st, False)
        for sc, n, v, st, seed in itertools.product(
            args.scenario,
            args.aircraft,
            args.speed_fts,
            args.strategies,
            range(args.first_seed, args.first_seed + args.seeds),
        )
        if not (n == 1 and st in ("partition", "sweep"))  # alone, they are voronoi/lawnmower
    ]
    waited = 0
    with ProcessPoolExecutor(args.jobs) as pool:
        # Each run that stood by is printed as soon as it has been flown both ways.
        for case, waits, t_wait in pool.map(_fly, cases):
            if not waits:
                continue
            waited += 1
            _, _, t_back = _fly((*case[:5], True))
            sc, n, v, seed, st, _ = case
            print(
                f"  {sc} {n} ac {v:g} ft/s {st} seed {seed}: {waits} plans standing by; "
                f"mapping {t_wait} s standing by, {t_back} s back at once",
                flush=True,
            )
    print(f"{len(cases)} runs, {waited} stood by for a set-aside place")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
