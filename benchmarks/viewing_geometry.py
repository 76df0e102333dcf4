"""Mapping (and mission) time against the viewing geometry: altitude and fan pitch.

    python benchmarks/viewing_geometry.py [--scenario osm-helsinki-city] [--aircraft 16]
        [--geometry 22.86:30 35:45 45:60 50:75] [--seeds 1] [--speed-fts 20]
        [--mission] [--max-time 3000] [--workers 2] [--set KEY=VALUE ...] [--out FILE.json]

The paper flies at 75 ft (22.86 m) with the LD-MRS pitched 30 degrees down: the fan
then meets the ground 38-43 m ahead in an 81 m swath, the widest it can at that
height within the 200 ft range, and a wall of height h hides h / tan(30 deg) = 1.7 h
of ground behind it. Among a city's tall blocks that hides whole streets and every
courtyard (docs/city.md). Each ``--geometry ALT:PITCH`` flies the scenario with
``agent.mapping_altitude_m = ALT`` and ``laser.mount_pitch_deg = PITCH`` (the planner's
stand-off and the lawnmower's lanes follow the sensor's footprint by themselves) and
reports, beside the flat-ground footprint (swath, distance ahead, share of the beams
that reach the ground within range), the mapping time (the last aircraft's end of MAP,
as ``result.json`` counts it), the coverage then, the building detection's recall,
precision and rectangle IoU and the map's height RMSE against the truth; with
``--mission`` the runs go on to CORRAL or LOITER and the mission time and the time the
fugitive was found are added (``--set fugitive`` is not a key: use the scenario's).

Without ``--mission`` a run stops once every aircraft has mapped (``until = "mapped"``).
A run that has not finished by ``--max-time`` shows its outcome (TIMEOUT).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from concurrent.futures import ProcessPoolExecutor

from swarmsearch.cli.mission import parse_settings
from swarmsearch.paper import FT_M, MAPPING_ALTITUDE_M
from swarmsearch.sensors.laser import LaserParams, LaserScanner
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec


def parse_geometry(text: str) -> tuple[float, float]:
    """``"ALT:PITCH"`` -> (altitude m, pitch deg), both finite, altitude > 0."""
    try:
        alt, pitch = (float(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected ALT:PITCH in metres and degrees, e.g. 50:75, got {text!r}"
        ) from None
    if not (math.isfinite(alt) and alt > 0 and math.isfinite(pitch) and -90 < pitch < 90):
        raise argparse.ArgumentTypeError(
            f"expected a positive altitude and a pitch in (-90, 90), got {text!r}"
        )
    return alt, pitch


def footprint(alt: float, pitch: float) -> dict:
    """The fan's flat-ground footprint in level flight at ``alt`` m, pitched ``pitch``."""
    scanner = LaserScanner(LaserParams(mount_pitch_deg=pitch))
    near, far, width = scanner.ground_footprint(alt)
    reach = scanner.ground_ranges(alt) <= scanner.params.max_range_m
    return {
        "swath_m": round(width, 1),
        "ahead_m": [round(near, 1), round(far, 1)] if math.isfinite(near) else None,
        "beams_on_ground": round(float(reach.mean()), 3),
        # Ground hidden behind a 20 m wall by the fan's centre beam (its depression
        # is the pitch): the street width a block of that height shadows.
        "shadow_20m_wall_m": round(20.0 / math.tan(math.radians(pitch)), 1) if pitch > 0 else None,
    }


def one_run(job: tuple) -> dict:
    scenario, n, seed, speed_fts, alt, pitch, mission, max_time, extra = job
    spec = RunSpec(
        scenario=scenario,
        aircraft=n,
        seed=seed,
        speed_mps=speed_fts * FT_M,
        max_time_s=max_time,
        until="mission" if mission else "mapped",
    )
    settings = dict(extra)
    settings["agent.mapping_altitude_m"] = alt
    settings["laser.mount_pitch_deg"] = pitch
    t0 = time.perf_counter()
    r = build_simulation(spec.with_overrides(settings)).run().to_dict()
    b, m = r.get("buildings") or {}, r.get("mapping") or {}
    return {
        "altitude_m": alt,
        "pitch_deg": pitch,
        "seed": seed,
        "outcome": r["outcome"],
        "mapping_time_s": r["mapping_time_s"],
        "mission_time_s": r["mission_time_s"],
        "found_time_s": r["fugitive"]["found_time_s"],
        # At the end of mapping; a run that never finished it: at the time limit.
        "observed": r["observed_fraction"]
        if r["observed_fraction"] is not None
        else (r["coverage_curve"][-1][1] if r["coverage_curve"] else None),
        "recall": b.get("recall"),
        "precision": b.get("precision"),
        "mean_iou": b.get("mean_iou"),
        "n_detected": b.get("n_detected"),
        "height_rmse_m": m.get("height_rmse_m"),
        "wall_s": round(time.perf_counter() - t0, 1),
    }


def _mean(rows: list[dict], key: str, digits: int | None = None) -> str:
    """The mean of ``key`` over the rows that have it (a run stopped before it mapped
    has no detection: None), or "-"."""
    vals = [r[key] for r in rows if r.get(key) is not None]
    if digits is None:
        digits = 0 if key.endswith("_s") else 2
    return "-" if not vals else f"{statistics.fmean(vals):.{digits}f}"


def summarise(rows: list[dict], args) -> str:
    lines = [
        f"{args.scenario}, {args.aircraft} aircraft, {args.speed_fts:g} ft/s, "
        f"seeds {args.seeds}, {'whole missions' if args.mission else 'mapping only'}",
        "",
        "| altitude (m) | pitch (deg) | swath (m) | ground ahead (m) | beams on ground "
        "| 20 m wall's shadow (m) | outcomes | mapping (s) | observed | recall | precision "
        "| IoU | height RMSE (m) |" + (" mission (s) | found (s) |" if args.mission else ""),
        "|---" * (13 + (2 if args.mission else 0)) + "|",
    ]
    for alt, pitch in args.geometry:
        mine = [r for r in rows if (r["altitude_m"], r["pitch_deg"]) == (alt, pitch)]
        f = footprint(alt, pitch)
        ahead = "-" if f["ahead_m"] is None else f"{f['ahead_m'][0]:g}-{f['ahead_m'][1]:g}"
        outcomes = ", ".join(sorted({r["outcome"] for r in mine}))
        cells = [
            f"{alt:g}",
            f"{pitch:g}",
            f"{f['swath_m']:g}",
            ahead,
            f"{f['beams_on_ground']:.2f}",
            "-" if f["shadow_20m_wall_m"] is None else f"{f['shadow_20m_wall_m']:g}",
            outcomes,
            _mean(mine, "mapping_time_s"),
            _mean(mine, "observed", 3),
            _mean(mine, "recall"),
            _mean(mine, "precision"),
            _mean(mine, "mean_iou"),
            _mean(mine, "height_rmse_m"),
        ]
        if args.mission:
            cells += [_mean(mine, "mission_time_s"), _mean(mine, "found_time_s")]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="osm-helsinki-city")
    p.add_argument("--aircraft", type=int, default=16)
    p.add_argument(
        "--geometry",
        type=parse_geometry,
        nargs="+",
        default=[(MAPPING_ALTITUDE_M, 30.0), (35.0, 45.0), (45.0, 60.0), (50.0, 75.0)],
        metavar="ALT:PITCH",
    )
    p.add_argument("--seeds", type=int, default=1)
    p.add_argument("--speed-fts", type=float, default=20.0)
    p.add_argument("--mission", action="store_true", help="fly on to CORRAL or LOITER")
    p.add_argument("--max-time", type=float, default=3000.0)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--out", help="also write the rows as JSON")
    args = p.parse_args()
    try:
        extra = parse_settings(args.set)
        for alt, pitch in args.geometry:
            footprint(alt, pitch)  # an impossible geometry fails here, not in a worker
    except ValueError as exc:  # InputError, ParameterError: one line each
        p.error(str(exc))
    common = (args.speed_fts,)
    jobs = [
        (args.scenario, args.aircraft, s, *common, alt, pitch, args.mission, args.max_time, extra)
        for alt, pitch in args.geometry
        for s in range(args.seeds)
    ]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = []
        for row in pool.map(one_run, jobs):
            rows.append(row)
            print(json.dumps(row), flush=True)
    print()
    print(summarise(rows, args))
    if args.out:
        with open(args.out, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
