"""CPU seconds of a fixed set of paper-table1 runs, and a hash of each result (issue 13).

    PYTHONPATH=src python benchmarks/bench_runs.py [--repeat 3] [--out hashes.json]
                                                   [--check hashes.json] [--drop a.b.c]

Five runs of the paper's study, stopped once mapped (``until = "mapped"``, the
``paper-table1`` spec's settings: mckenna, laser, Voronoi, ethernet-11mbps): one
aircraft at 20 and 10 ft/s, two at 10, 20 and 30 ft/s, each on its own seed. Per run it
prints the simulated time, the process CPU seconds of ``Simulation.run`` (steadier than
wall time on a shared machine; numba compiles before, in a warm-up mission), the
real-time factor on that CPU time and a SHA-256 (first 12 hex digits) of the run's
``result.json`` document without its wall time. ``--repeat N`` flies the set N times
and prints each run's median CPU time.

The hashes are the point of ``--check``: a change meant to make the loop faster must
leave every one of them as it was (write them before with ``--out``, compare after with
``--check``; the exit status is 1 on any difference). ``--drop parameters.agent.x.y``
(repeatable) leaves a dotted path out of the hashed document: a parameter the change
adds to the echo, so that hashes written before it still compare. The golden missions of
``tests/regression`` check the same on other settings.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import statistics
import sys
import time
from pathlib import Path

from swarmsearch.paper import FT_M
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec
from swarmsearch.sim.warmup import warm_up

CASES = [(1, 20, 0), (2, 20, 0), (2, 10, 1), (1, 10, 2), (2, 30, 3)]
"""(aircraft, speed ft/s, seed) of each run."""


def _spec(aircraft: int, speed_fts: float, seed: int) -> RunSpec:
    return RunSpec(
        scenario="mckenna",
        speed_mps=speed_fts * FT_M,
        seed=seed,
        aircraft=aircraft,
        sensors=("laser",),
        strategy="voronoi",
        network="ethernet-11mbps",
        max_time_s=1800.0,
        until="mapped",
    )


def _digest(document: dict, drop: list[str] = ()) -> str:
    d = dict(document)
    d.pop("wall_time_s", None)
    for path in drop:
        *parents, last = path.split(".")
        node = d
        for key in parents:
            node = node.get(key, {}) if isinstance(node, dict) else {}
        if isinstance(node, dict):
            node.pop(last, None)
    text = json.dumps(d, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1, help="fly the set this many times")
    ap.add_argument("--out", type=Path, help="write the hashes to this JSON file")
    ap.add_argument("--check", type=Path, help="compare the hashes with this JSON file")
    ap.add_argument(
        "--drop", action="append", default=[], metavar="PATH",
        help="a dotted path of result.json left out of the hash (repeatable)",
    )  # fmt: skip
    args = ap.parse_args()
    if args.repeat < 1:
        ap.error(f"--repeat: expected at least 1, got {args.repeat}")
    warm_up(sensors=["laser"])
    # A short pair: the team's kernels loaded (or compiled) before the timed runs.
    build_simulation(RunSpec(scenario="tiny", aircraft=2, max_time_s=2.0)).run()
    cpu: dict[str, list[float]] = {}
    hashes: dict[str, str] = {}
    sim_t: dict[str, float] = {}
    for _ in range(args.repeat):
        for ac, fts, seed in CASES:
            key = f"{ac}ac-{fts}fts-seed{seed}"
            sim = build_simulation(_spec(ac, fts, seed))
            c0 = time.process_time()
            result = sim.run()
            cpu.setdefault(key, []).append(time.process_time() - c0)
            h = _digest(result.to_dict(), args.drop)
            if hashes.setdefault(key, h) != h:
                print(f"{key}: the result changed between repeats", file=sys.stderr)
                return 1
            sim_t[key] = sim.t
    total = 0.0
    print(f"{'run':<22} {'sim s':>7} {'CPU s':>7} {'RTF':>5}  result hash")
    for key, times in cpu.items():
        c = statistics.median(times)
        total += c
        print(f"{key:<22} {sim_t[key]:7.1f} {c:7.2f} {sim_t[key] / c:5.0f}  {hashes[key]}")
    print(f"{'total':<22} {'':>7} {total:7.2f}")
    if args.out is not None:
        args.out.write_text(json.dumps(hashes, indent=1) + "\n")
    if args.check is not None:
        try:
            want = json.loads(args.check.read_text())
        except (OSError, ValueError) as exc:
            print(f"--check {args.check}: not a hashes file ({exc})", file=sys.stderr)
            return 2
        diff = sorted(k for k in set(want) | set(hashes) if want.get(k) != hashes.get(k))
        if diff:
            print(f"results differ from {args.check}: {', '.join(diff)}", file=sys.stderr)
            return 1
        print(f"every result as in {args.check}")
    return 0


if __name__ == "__main__":
    try:
        raise SystemExit(main())
    except BrokenPipeError:  # piped into head: the reader has what it wanted
        sys.stderr.close()
        raise SystemExit(1) from None
