"""What the first run on a machine spends compiling numba kernels, kernel by kernel (issue 13).

Each run starts from an empty numba cache (a fresh ``NUMBA_CACHE_DIR``, so neither the
in-tree ``__pycache__`` nor an earlier run's cache is used) and flies the warm-up
mission (:func:`swarmsearch.sim.warmup.warm_up`: the built-in ``tiny`` town, one
aircraft with a laser and a camera, through every mode), listening to numba's own
``numba:compile`` events. It prints

- the total compile time (s), the outermost compilations only (a kernel compiled
  because another one calls it is inside its caller's time), as ``warm_up`` reports it,
  and the process's CPU seconds in them (steadier on a shared machine);
- the kernels by *self* time (s): the time of each compilation less the compilations
  nested in it, summed over the kernel's specializations, with the count of
  specializations (each is a compile of its own);
- the number of kernels and specializations in all, and every kernel that got more
  than one, with its signatures.

``--sensors laser`` warms up for a laser-only run (``warm_up(sensors=...)``: the
camera's kernels are left out). ``--repeat N`` runs it N times, each in a fresh process
with its own empty cache, and prints the median of the totals (the machine is shared
and noisy). ``--mission`` also flies the start of the default mission (two aircraft,
laser, mckenna) after the warm-up, to show what, if anything, the warm-up left for the
first real run to compile.

Run: ``PYTHONPATH=src python benchmarks/bench_compile.py [--repeat 3] [--top 25]``
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time


def _kernel_name(dispatcher) -> str:
    fn = dispatcher.py_func
    return f"{fn.__module__.removeprefix('swarmsearch.')}.{fn.__qualname__}"


def measure(mission: bool, sensors: list[str] | None = None, mission_s: float = 120.0) -> dict:
    """Fly the warm-up (and optionally a short default mission) in this process; the
    compile events, summarised. The numba cache must already point at an empty dir."""
    from numba.core import event

    records: list[dict] = []  # one per compilation, in the order they finished
    stack: list[list] = []  # [start, nested seconds, kernel] of the compilations under way

    class _Listener(event.Listener):
        def on_start(self, ev):
            name = _kernel_name(ev.data["dispatcher"])
            stack.append([time.perf_counter(), 0.0, name, time.process_time()])

        def on_end(self, ev):
            start, nested, name, cpu0 = stack.pop()
            took = time.perf_counter() - start
            cpu = time.process_time() - cpu0
            if stack:
                stack[-1][1] += took
            records.append(
                {
                    "kernel": name,
                    "sig": str(ev.data["args"]),
                    "total_s": took,
                    "cpu_s": cpu,
                    "self_s": took - nested,
                    "outer": not stack,
                    "parent": stack[-1][2] if stack else None,
                    "phase": phase[0],
                }
            )

    phase = ["warm-up"]
    wall0 = time.perf_counter()
    with event.install_listener("numba:compile", _Listener()):
        from swarmsearch.sim.warmup import warm_up

        warm_up(force=True, **({} if sensors is None else {"sensors": sensors}))
        warm_wall = time.perf_counter() - wall0
        if mission:
            from swarmsearch.sim.build import build_simulation
            from swarmsearch.sim.runspec import RunSpec

            phase[0] = "mission"
            spec = RunSpec(scenario="mckenna", aircraft=2, seed=0, overrides={})
            sim = build_simulation(spec)
            for _ in range(round(mission_s / sim.config.dt_s)):  # a short start of it
                sim.step()
                if sim.done():
                    break
    return {"records": records, "warm_wall_s": warm_wall}


def report(result: dict, top: int) -> None:
    recs = result["records"]
    for phase in ("warm-up", "mission"):
        rs = [r for r in recs if r["phase"] == phase]
        if not rs:
            continue
        total = sum(r["total_s"] for r in rs if r["outer"])
        cpu = sum(r["cpu_s"] for r in rs if r["outer"])
        print(f"{phase}: {total:.1f} s compiling ({cpu:.1f} CPU s), {len(rs)} compilations")
    print(f"warm-up wall time: {result['warm_wall_s']:.1f} s")
    lib = sum(r["self_s"] for r in recs if r["kernel"].startswith("numba."))
    own = sum(r["self_s"] for r in recs if not r["kernel"].startswith("numba."))
    print(f"self time: package kernels {own:.1f} s, numba's library functions {lib:.1f} s")
    by_kernel: dict[str, dict] = {}
    for r in recs:
        k = by_kernel.setdefault(r["kernel"], {"self_s": 0.0, "sigs": []})
        k["self_s"] += r["self_s"]
        k["sigs"].append(r["sig"])
    ranked = sorted(by_kernel.items(), key=lambda kv: -kv[1]["self_s"])
    print(f"\n{'kernel (self time)':62s} {'s':>6s} {'specs':>5s}")
    for name, k in ranked[:top]:
        print(f"{name[:62]:62s} {k['self_s']:6.2f} {len(k['sigs']):5d}")
    n_spec = sum(len(k["sigs"]) for k in by_kernel.values())
    print(f"\n{len(by_kernel)} kernels, {n_spec} specializations")
    multi = [(n, k) for n, k in ranked if len(k["sigs"]) > 1]
    if multi:
        print("\nkernels compiled more than once:")
        for name, k in multi:
            print(f"  {name} ({len(k['sigs'])}, {k['self_s']:.2f} s)")
            for s in k["sigs"]:
                print(f"      {s}")


def _child(args) -> None:
    result = measure(args.mission, args.sensors)
    if args.json:
        json.dump(result, sys.stdout)
    else:
        report(result, args.top)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1, help="fresh-cache runs (median printed)")
    ap.add_argument("--top", type=int, default=25, help="kernels listed by self time")
    ap.add_argument("--mission", action="store_true", help="also fly the default mission")
    ap.add_argument(
        "--sensors",
        nargs="+",
        metavar="KIND",
        help="warm up for these sensor kinds only (warm_up(sensors=...)); default: all",
    )
    ap.add_argument("--json", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        _child(args)
        return
    totals = []
    cpus = []
    last = None
    for i in range(args.repeat):
        with tempfile.TemporaryDirectory(prefix="numba-cache-") as cache:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache)
            cmd = [sys.executable, __file__, "--child", "--json"]
            if args.mission:
                cmd.append("--mission")
            if args.sensors:
                cmd += ["--sensors", *args.sensors]
            out = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True)
        last = json.loads(out.stdout)
        total = sum(r["total_s"] for r in last["records"] if r["outer"])
        cpu = sum(r["cpu_s"] for r in last["records"] if r["outer"])
        totals.append(total)
        cpus.append(cpu)
        print(
            f"run {i + 1}: {total:.1f} s compiling, {cpu:.1f} CPU s "
            f"(warm-up wall {last['warm_wall_s']:.1f} s)"
        )
    med = statistics.median(totals)
    print(
        f"median compile time over {len(totals)} fresh-cache runs: {med:.1f} s "
        f"({statistics.median(cpus):.1f} CPU s)\n"
    )
    report(last, args.top)


if __name__ == "__main__":
    main()
