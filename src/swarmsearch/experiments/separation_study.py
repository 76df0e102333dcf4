"""The separation study: two aircraft on a bad link, closest approach per run.

Issue 11, item 7: the separation rule must hold whatever the link does. This study
flies two aircraft on the paper's scenario at 20 ft/s over the serial link at 50 % loss
with 2 s latency, at 90 % loss with 2 s latency, and with the radio cut (the ``none``
preset: nothing delivered, the in-process stand-in for a partition), for a number of
seeds each, and reports per run the closest approach (horizontal, and 3D, which counts
the altitude layers), the time below the commanded separation, the outcome and the
mapping and mission times. Targets (the issue): at 50 % loss the closest approach never
below the commanded separation minus 1 m, at 90 % loss and cut never below half of it,
every mission ending in CORRAL.

Run::

    PYTHONPATH=src python -m swarmsearch.experiments.separation_study --seeds 10 --jobs 2 \\
        --out docs/separation-after.json

It imports whichever ``swarmsearch`` is on the path, so the same file measures the code
before the change (a checkout of main on ``PYTHONPATH``); a result without the 3D
fields (older code) gets them from its trajectory (sampled at the record rate).
"""

from __future__ import annotations

import argparse
import json
import math
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["LINKS", "StudyRun", "compare", "fly_one", "load_runs", "main", "table"]

LINKS: dict[str, dict[str, Any]] = {
    "loss50-lat2": {"network": "serial-900mhz", "loss": 0.5, "latency_s": 2.0},
    "loss90-lat2": {"network": "serial-900mhz", "loss": 0.9, "latency_s": 2.0},
    "cut": {"network": "none"},
}
"""The links studied: name -> RunSpec network fields."""


@dataclass(frozen=True)
class StudyRun:
    """One run's row: link, seed and what the result says (metres, seconds)."""

    link: str
    seed: int
    outcome: str
    min_h_m: float
    min_3d_m: float
    below_h_s: float
    below_3d_s: float
    mapping_time_s: float | None
    mission_time_s: float


def _min_3d_from_trajectory(sim: Any, separation_m: float) -> tuple[float, float]:
    # Older code records the horizontal distance only: the 3D one from the trajectory.
    traj = sim.recorder.trajectory_array()
    a, b = traj[traj[:, 1] == 0], traj[traj[:, 1] == 1]
    n = min(len(a), len(b))
    d = np.linalg.norm(a[:n, 2:5] - b[:n, 2:5], axis=1)
    dt = float(np.median(np.diff(a[:n, 0]))) if n > 1 else 0.0
    return float(d.min()), float((d < separation_m).sum() * dt)


def fly_one(
    link: str, seed: int, max_time_s: float, overrides: dict[str, Any] | None = None
) -> StudyRun:
    """Fly one mission of the study (two aircraft, 20 ft/s, mckenna) and summarise it;
    ``overrides``: dotted parameters, as ``run --set`` gives them."""
    from swarmsearch.sim.build import build_simulation
    from swarmsearch.sim.runspec import RunSpec

    spec = RunSpec(aircraft=2, seed=seed, max_time_s=max_time_s, **LINKS[link])
    if overrides:
        spec = spec.with_overrides(overrides)
    sim = build_simulation(spec)
    result = sim.run()
    sep = result.to_dict()["separation"]
    if "min_3d_m" in sep:
        d3, below3 = sep["min_3d_m"], sep["time_below_commanded_3d_s"]
    else:
        d3, below3 = _min_3d_from_trajectory(sim, sep["commanded_m"])
    return StudyRun(
        link=link,
        seed=seed,
        outcome=result.outcome.value,
        min_h_m=sep["min_m"],
        min_3d_m=d3,
        below_h_s=sep["time_below_commanded_s"],
        below_3d_s=below3,
        mapping_time_s=result.mapping_time_s,
        mission_time_s=result.mission_time_s,
    )


def table(runs: list[StudyRun], separation_m: float = 22.86) -> str:
    """A Markdown table of the runs, then one summary line per link."""
    head = ("| link | seed | outcome | closest horiz. m | closest 3D m | below (horiz.) s "
            "| below (3D) s | mapping s | mission s |")  # fmt: skip
    lines = [head, "|" + "---|" * 9]
    for r in runs:
        mt = "-" if r.mapping_time_s is None else f"{r.mapping_time_s:.1f}"
        lines.append(
            f"| {r.link} | {r.seed} | {r.outcome} | {r.min_h_m:.2f} | {r.min_3d_m:.2f} | "
            f"{r.below_h_s:.1f} | {r.below_3d_s:.1f} | {mt} | {r.mission_time_s:.1f} |"
        )
    lines.append("")
    for link in dict.fromkeys(r.link for r in runs):
        rs = [r for r in runs if r.link == link]
        target = separation_m - 1.0 if link.startswith("loss50") else 0.5 * separation_m
        lines.append(
            f"- {link}: {len(rs)} runs, {sum(r.outcome == 'CORRAL' for r in rs)} CORRAL; "
            f"closest horizontal {min(r.min_h_m for r in rs):.2f} m, 3D "
            f"{min(r.min_3d_m for r in rs):.2f} m (target >= {target:.2f} m); median mission "
            f"{float(np.median([r.mission_time_s for r in rs])):.0f} s"
        )
    return "\n".join(lines)


def load_runs(path: Path) -> list[StudyRun]:
    """The rows a ``--out`` file holds."""
    return [StudyRun(**row) for row in json.loads(Path(path).read_text())]


def compare(before: list[StudyRun], after: list[StudyRun], separation_m: float = 22.86) -> str:
    """A Markdown table, one row per link: the worst seed and the outcomes, before/after."""
    lines = [
        "| link | target m | closest horiz. m before / after | closest 3D m before / after "
        "| worst time below (horiz.) s before / after | CORRAL before / after "
        "| median mission s before / after |",
        "|" + "---|" * 7,
    ]
    for link in dict.fromkeys(r.link for r in before + after):
        b = [r for r in before if r.link == link]
        a = [r for r in after if r.link == link]
        target = separation_m - 1.0 if link.startswith("loss50") else 0.5 * separation_m

        def cell(rs: list[StudyRun], f: Any, fmt: str = ".2f") -> str:
            return "-" if not rs else format(f(rs), fmt)

        lines.append(
            f"| {link} | {target:.2f} "
            f"| {cell(b, lambda rs: min(r.min_h_m for r in rs))} / "
            f"{cell(a, lambda rs: min(r.min_h_m for r in rs))} "
            f"| {cell(b, lambda rs: min(r.min_3d_m for r in rs))} / "
            f"{cell(a, lambda rs: min(r.min_3d_m for r in rs))} "
            f"| {cell(b, lambda rs: max(r.below_h_s for r in rs), '.1f')} / "
            f"{cell(a, lambda rs: max(r.below_h_s for r in rs), '.1f')} "
            f"| {sum(r.outcome == 'CORRAL' for r in b)}/{len(b)} / "
            f"{sum(r.outcome == 'CORRAL' for r in a)}/{len(a)} "
            f"| {cell(b, lambda rs: float(np.median([r.mission_time_s for r in rs])), '.0f')} / "
            f"{cell(a, lambda rs: float(np.median([r.mission_time_s for r in rs])), '.0f')} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Command line: fly the study, print the table, write the rows as JSON."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10, help="seeds 0..N-1 per link (10)")
    ap.add_argument("--links", default=",".join(LINKS), help="comma-separated link names")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (2)")
    ap.add_argument("--max-time", type=float, default=1200.0, help="simulated s limit (1200)")
    ap.add_argument("--out", type=Path, default=None, help="JSON file for the rows")
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a dotted parameter of every run, read as run --set reads it; repeatable",
    )
    ap.add_argument(
        "--compare",
        type=Path,
        nargs=2,
        metavar=("BEFORE", "AFTER"),
        help="print the before/after table of two --out files, fly nothing",
    )
    args = ap.parse_args(argv)
    if args.compare is not None:
        print(compare(load_runs(args.compare[0]), load_runs(args.compare[1])))
        return 0
    links = [x for x in args.links.split(",") if x]
    unknown = [x for x in links if x not in LINKS]
    if unknown or args.seeds < 1 or args.jobs < 1 or not math.isfinite(args.max_time):
        ap.error(f"links must be among {sorted(LINKS)}, seeds and jobs >= 1")
    from swarmsearch.cli.mission import parse_settings
    from swarmsearch.errors import InputError, ParameterError
    from swarmsearch.sim.build import build_simulation
    from swarmsearch.sim.runspec import RunSpec

    try:
        overrides = parse_settings(args.set)
        if overrides:  # a bad name or value refused here, in one line, not in every worker
            build_simulation(RunSpec(aircraft=2, **LINKS[links[0]]).with_overrides(overrides))
    except (InputError, ParameterError) as exc:
        ap.error(str(exc))
    jobs = [(link, s, args.max_time, overrides) for link in links for s in range(args.seeds)]
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        runs = list(pool.map(fly_one, *zip(*jobs, strict=True)))
    print(table(runs))
    if args.out is not None:
        args.out.write_text(json.dumps([r.__dict__ for r in runs], indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
