"""What IoU a *perfect* map can score when its frame is off by single-point GPS (issue 14).

A map built from a navigation estimate sits in the estimate's horizontal frame. With no
absolute reference (ground control points, a prior map, RTK) nothing in the map can
show that frame's offset from the truth, so even a map that is perfect in its own frame
scores every footprint against the truth shifted by it. This script draws that offset
from the ``gps`` preset's error model (a Gauss-Markov process per axis, ``sigma`` and
``tau`` of :data:`swarmsearch.sim.navigation.NAVIGATION_PRESETS`) and scores each truth
footprint of a scenario against itself shifted by it.

Two cases bracket what a mission can do: the frame locked to the error of one instant
(scan-to-map registration holds the map to its first scans: offset sd ``sigma``), and
the frame the error's mean over the mapping flight (offset sd
``sigma sqrt(2 (x - 1 + e^-x)) / x``, ``x = T / tau``; the variance of a
first-order Gauss-Markov process's time average).

With ``--flown N`` it also flies N one-aircraft ``--nav gps`` missions with
navigation-aware mapping (seeds 0..N-1, stopped once mapped) and scores each map's
detections once as they are and once moved by their own mean centre offset from the
matched truth (an oracle absolute reference that removes the frame's offset): what is
left is the smear of a frame that moved while the map was made.

    PYTHONPATH=src python benchmarks/gps_iou_bound.py [--scenario mckenna] [--flight-s 165]
        [--flown 3]
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from shapely import affinity

from swarmsearch.sim.navigation import NAVIGATION_PRESETS
from swarmsearch.world import load_scenario
from swarmsearch.world.polygons import as_polygon


def mean_offset_sd(sigma: float, tau: float, flight_s: float) -> float:
    """Per-axis sd of the time average over ``flight_s`` of a Gauss-Markov error, m."""
    if flight_s <= 0:
        return sigma
    x = flight_s / tau
    return sigma * math.sqrt(2.0 * (x - 1.0 + math.exp(-x))) / x


def shifted_iou(polys, sd: float, *, draws: int, rng: np.random.Generator) -> np.ndarray:
    """Mean footprint IoU against the footprint shifted by N(0, sd^2) per axis, (draws,)."""
    out = np.empty(draws)
    for k in range(draws):
        dx, dy = rng.normal(0.0, sd, 2)
        ious = []
        for p in polys:
            q = affinity.translate(p, dx, dy)
            ious.append(p.intersection(q).area / p.union(q).area)
        out[k] = np.mean(ious)
    return out


def flown(scenario: str, seeds: range, overrides: dict | None = None) -> None:
    """Fly gps missions; score each map as it is and with its frame offset removed."""
    import dataclasses

    from swarmsearch.sim.build import build_simulation
    from swarmsearch.sim.runspec import RunSpec
    from swarmsearch.sim.scoring import score_detections

    for seed in seeds:
        spec = RunSpec(scenario=scenario, aircraft=1, seed=seed, nav="gps", until="mapped",
                       overrides={"mapping.nav_aware": True, **(overrides or {})})  # fmt: skip
        sim = build_simulation(spec)
        sim.run()
        agent = next(a for a in sim.agents if a.buildings is not None)
        truth = sim.world.scenario.buildings
        res = agent.map_grid.resolution
        raw = score_detections(agent.buildings, truth, map_resolution_m=res)
        by_id = {b.id: b for b in agent.buildings}
        offsets = [
            np.asarray(by_id[m.detected].center_xy)
            - np.mean(np.asarray(truth[m.truth].footprint, dtype=float), axis=0)
            for m in raw.matches
            if m.detected is not None
        ]
        off = np.mean(offsets, axis=0)
        moved = [
            dataclasses.replace(b, center_xy=np.asarray(b.center_xy) - off) for b in agent.buildings
        ]
        fixed = score_detections(moved, truth, map_resolution_m=res)
        print(f"  seed {seed}: frame offset ({off[0]:+.2f}, {off[1]:+.2f}) m; rectangle IoU "
              f"{raw.mean_iou:.3f}, with the offset removed {fixed.mean_iou:.3f}")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="mckenna")
    ap.add_argument("--preset", default="gps", choices=sorted(NAVIGATION_PRESETS))
    ap.add_argument("--flight-s", type=float, default=165.0,
                    help="mapping flight, s (mckenna, one aircraft, gps: about 165 s)")  # fmt: skip
    ap.add_argument("--draws", type=int, default=400)
    ap.add_argument("--flown", type=int, default=0, help="also fly this many gps missions")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a dotted parameter of the flown missions")  # fmt: skip
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    nav = NAVIGATION_PRESETS[a.preset]
    sigma, tau = nav.horizontal_sigma_m, nav.position_correlation_time_s
    polys = [
        as_polygon(b.footprint, getattr(b, "holes", ()))
        for b in load_scenario(a.scenario).buildings
    ]
    rng = np.random.default_rng(a.seed)
    print(
        f"{a.scenario}, {len(polys)} footprints, {a.preset}: sigma {sigma} m per axis, tau {tau} s"
    )
    frames = (
        ("locked to one instant", sigma),
        (f"mean over {a.flight_s:g} s", mean_offset_sd(sigma, tau, a.flight_s)),
    )
    for name, sd in frames:
        iou = shifted_iou(polys, sd, draws=a.draws, rng=rng)
        print(f"  frame {name}: offset sd {sd:.2f} m per axis; IoU of a perfect map: "
              f"mean {iou.mean():.3f}, median {np.median(iou):.3f}, "
              f"share of draws >= 0.7: {np.mean(iou >= 0.7):.2f}")  # fmt: skip
    if a.flown:
        print(f"flown ({a.preset} nav-aware mapping, one aircraft, stopped once mapped):")
        from swarmsearch.cli.mission import parse_settings

        flown(a.scenario, range(a.flown), parse_settings(a.set))


if __name__ == "__main__":
    main()
