"""A team maps and searches the generated `city` (1 km x 1 km): times and peak memory.

    python benchmarks/bench_city.py [--aircraft 16] [--speed-fts 20] [--seed 0]
                                    [--max-time 3600] [--mapping-only] [--every 60]
                                    [--scenario city] [--set KEY=VALUE ...]

Flies ``build_simulation(RunSpec(scenario="city", ...))`` (the laser, the scenario's
line abreast along the south edge) one step at a time, as ``Simulation.fly`` does,
and prints a progress line every ``--every`` simulated seconds (wall time, the modes,
the process's peak memory), then the mapping time (simulated s at which the last
aircraft left MAP: the team's mapping time, as ``result.json`` has it), the outcome,
the real-time factor (simulated s / wall s; also per CPU s of this process, the
figure that does not depend on what else the shared machine runs) and the peak memory
(``resource.getrusage(RUSAGE_SELF).ru_maxrss``). It also gives the peak right after
building the simulation, and the bytes of numpy arrays each agent holds (its maps and
planner state), so a memory target can be checked at any team size: for the issue's
32-aircraft figure, ``--aircraft 32 --max-time 60``.

The numba kernels are compiled (or loaded from their disk cache) by a 2 s ``tiny``
mission first; that is not counted. Single process, so one core. Not a test.
"""

from __future__ import annotations

import argparse
import resource
import signal
import sys
import time
from collections import Counter

import numpy as np

from swarmsearch.agent import Mode
from swarmsearch.cli.mission import parse_settings
from swarmsearch.paper import FT_M
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec
from swarmsearch.sim.stop import StopReason

MIB = 1024.0 * 1024.0


class Stopped(Exception):
    """SIGTERM (``timeout`` sends it): stop flying and report what was measured."""


def _stop(signum: int, frame: object) -> None:
    raise Stopped


def peak_mib() -> float:
    """This process's peak resident memory so far, MiB (Linux reports ru_maxrss in KiB)."""
    kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return kib / 1024.0 if sys.platform != "darwin" else kib / MIB


def array_bytes(obj: object, seen: set[int] | None = None, depth: int = 0) -> int:
    """Bytes of the numpy arrays reachable from ``obj`` through attributes and containers
    (each array once; views count their base's bytes once)."""
    seen = set() if seen is None else seen
    if id(obj) in seen or depth > 8:
        return 0
    seen.add(id(obj))
    if isinstance(obj, np.ndarray):
        base = obj.base if isinstance(obj.base, np.ndarray) else None
        if base is not None:
            return array_bytes(base, seen, depth + 1)
        return int(obj.nbytes)
    if isinstance(obj, str | bytes | int | float | bool | type(None)):
        return 0
    if isinstance(obj, dict):
        return sum(array_bytes(v, seen, depth + 1) for v in obj.values())
    if isinstance(obj, list | tuple | set | frozenset):
        return sum(array_bytes(v, seen, depth + 1) for v in obj)
    total = 0
    attrs = getattr(obj, "__dict__", None)
    if isinstance(attrs, dict):
        total += sum(array_bytes(v, seen, depth + 1) for v in attrs.values())
    for name in getattr(type(obj), "__slots__", ()):
        total += array_bytes(getattr(obj, name, None), seen, depth + 1)
    return total


def agent_memory(agent: object) -> dict[str, float]:
    """MiB of arrays in one agent: its evidence grid, height map, and everything else."""
    seen: set[int] = set()
    ev = array_bytes(agent.evidence_grid, seen)  # type: ignore[attr-defined]
    hm = array_bytes(agent.height_map, seen)  # type: ignore[attr-defined]
    rest = array_bytes(agent, seen)
    return {"evidence_grid": ev / MIB, "height_map": hm / MIB, "other": rest / MIB}


def _fly(sim, args, max_steps: int, every: int, wall0: float, cpu0: float) -> None:
    """Step until the limit, the mission's end or (``--mapping-only``) the team's MAP end."""
    map_end = None
    while sim.step_index < max_steps:
        sim.step()
        if map_end is None and not any(a.mode is Mode.MAP for a in sim.agents):
            map_end = sim.t
            print(f"  t {sim.t:7.1f} s: the team's MAP ended", flush=True)
            if args.mapping_only:
                break
        if sim.step_index % every == 0:
            wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
            modes = Counter(a.mode.name for a in sim.agents)
            cov = sim.recorder.coverage_curve[-1][1] if sim.recorder.coverage_curve else 0.0
            print(
                f"  t {sim.t:7.1f} s  wall {wall:8.1f} s  cpu {cpu:8.1f} s  "
                f"rtf {sim.t / wall:5.2f} (cpu {sim.t / cpu:5.2f})  "
                f"coverage {cov:5.3f}  peak {peak_mib():6.0f} MiB  "
                + " ".join(f"{k}:{v}" for k, v in sorted(modes.items())),
                flush=True,
            )
        if sim.done():
            break


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="city")
    ap.add_argument("--aircraft", type=int, default=16)
    ap.add_argument("--speed-fts", type=float, default=20.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-time", type=float, default=3600.0, help="simulated s")
    ap.add_argument("--mapping-only", action="store_true", help="stop when MAP ends")
    ap.add_argument("--every", type=float, default=60.0, help="progress every S simulated s")
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a dotted parameter override, as run --set reads it; repeatable",
    )
    args = ap.parse_args()

    print(f"start peak {peak_mib():.0f} MiB", flush=True)
    build_simulation(RunSpec(scenario="tiny", max_time_s=2.0)).run()  # numba warm-up
    print(f"after warm-up peak {peak_mib():.0f} MiB", flush=True)
    t0 = time.perf_counter()
    sim = build_simulation(
        RunSpec(
            scenario=args.scenario,
            aircraft=args.aircraft,
            speed_mps=args.speed_fts * FT_M,
            seed=args.seed,
            max_time_s=args.max_time,
            overrides=parse_settings(args.set),
        )
    )
    build_s = time.perf_counter() - t0
    w = sim.world
    print(
        f"scenario {args.scenario}: {len(w.scenario.buildings)} buildings, truth "
        f"{w.grid.shape[0]}x{w.grid.shape[1]} cells "
        f"({(w.dsm.nbytes + w.building_id.nbytes) / MIB:.0f} MiB); "
        f"fugitive in building {sim.fugitive.building}",
        flush=True,
    )
    mem = agent_memory(sim.agents[0])
    print(
        f"built {args.aircraft} aircraft in {build_s:.1f} s; peak {peak_mib():.0f} MiB; "
        "arrays per agent: "
        + ", ".join(f"{k} {v:.1f} MiB" for k, v in mem.items())
        + f" (x{args.aircraft} = {sum(mem.values()) * args.aircraft:.0f} MiB)",
        flush=True,
    )

    dt = sim.config.dt_s
    max_steps = round(args.max_time / dt)
    every = max(1, round(args.every / dt))
    sim.recorder.record_states(0.0, sim.states, sim.agents)
    stop = StopReason.TIME_LIMIT
    stopped = False
    signal.signal(signal.SIGTERM, _stop)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    try:
        _fly(sim, args, max_steps, every, wall0, cpu0)
    except Stopped:
        stopped = True
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sim.done():
        stop = StopReason.MISSION_COMPLETE
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    sim.recorder.record_states(sim.t, sim.states, sim.agents)
    result = sim.result(stop, wall)
    mem = agent_memory(sim.agents[0])
    print(
        f"scenario {args.scenario}, {args.aircraft} aircraft, {args.speed_fts:g} ft/s, "
        f"seed {args.seed}, max {args.max_time:g} s"
        + (" (stopped by SIGTERM: the figures so far)" if stopped else "")
    )
    mapping = "not reached" if result.mapping_time_s is None else f"{result.mapping_time_s:.1f} s"
    print(f"  mapping time     {mapping}")
    print(f"  outcome          {result.outcome.value} ({result.stop_reason.value})")
    found = "-" if result.found_time_s is None else f"{result.found_time_s:.1f} s"
    print(f"  fugitive found   {found}")
    detected = max((len(a.buildings or ()) for a in sim.agents), default=0)
    searched = set().union(*(a.searched or () for a in sim.agents))
    truth = len(sim.world.scenario.buildings)
    print(f"  buildings        {detected} detected (truth {truth}), {len(searched)} searched")
    print(f"  simulated        {sim.t:9.1f} s")
    print(f"  wall             {wall:9.1f} s")
    print(f"  cpu              {cpu:9.1f} s (this process; the machine is shared)")
    print(f"  real-time factor {sim.t / wall:9.2f} (per cpu s: {sim.t / cpu:.2f})")
    print(f"  peak memory      {peak_mib():9.0f} MiB (ru_maxrss)")
    print(
        "  arrays per agent "
        + ", ".join(f"{k} {v:.1f} MiB" for k, v in mem.items())
        + f" (x{args.aircraft} = {sum(mem.values()) * args.aircraft:.0f} MiB)"
    )


if __name__ == "__main__":
    main()
