"""What a run produced: :class:`RunResult`, the source of ``result.json`` and the figures.

``RunResult.to_dict()`` is the ``result.json`` document; its keys are a contract (see
the README). It reads the agents' public state and the recorder, the simulation's
reporters, and the truth for the scoring; nothing here feeds back into a run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from swarmsearch.agent import Agent, Mode
from swarmsearch.agent.agent import map_grids
from swarmsearch.comms.network import SimulatedNetwork
from swarmsearch.fileio import plain_json
from swarmsearch.paper import FT_M
from swarmsearch.sensors.laser import LaserParams
from swarmsearch.sim.config import SimConfig
from swarmsearch.sim.footprints import truth_building_dicts
from swarmsearch.sim.map_error import height_error
from swarmsearch.sim.recorder import Recorder
from swarmsearch.sim.runspec import RunSpec
from swarmsearch.sim.scoring import score_detections
from swarmsearch.sim.shape_overlaps import vegetation_detections
from swarmsearch.sim.stop import Outcome, StopReason
from swarmsearch.vehicles.rotorcraft import RotorcraftParams
from swarmsearch.world import World

__all__ = ["RunResult"]

_COMMS_KEYS = (
    "messages", "bytes", "offered_bytes", "dropped", "lost_frames", "decode_errors",
    "refused_unsigned", "refused_bad_signature", "refused_replay", "messages_received",
    "terrain_updates", "cells_per_terrain_update_mean", "terrain_cells_rejected",
    "bytes_per_s_mean",
)  # fmt: skip
"""The keys of one aircraft's ``comms`` entry (null for a brain lost in flight)."""


@dataclass
class RunResult:
    """Everything a run produced (what ``result.json`` and the figures are made from).

    ``spec`` is the :class:`~swarmsearch.sim.runspec.RunSpec` it was built from:
    ``result.json`` echoes it as ``run_spec``, so any result can be flown again.
    """

    world: World
    seed: int
    speed_mps: float
    outcome: Outcome
    stop_reason: StopReason
    sim_time_s: float
    wall_time_s: float
    mapping_time_s: float | None
    mission_time_s: float
    observed_fraction: float | None
    recorder: Recorder
    agents: list[Agent]
    config: SimConfig
    strategy: str
    overrides: dict[str, Any]
    laser: LaserParams
    vehicle: RotorcraftParams
    network: SimulatedNetwork
    sensors: list[str]
    vision: list[dict[str, Any] | None]
    fugitive_building: int | None
    fugitive_xy: tuple[float, float] | None
    found_time_s: float | None
    found_by: int | None
    notes: list[str] = field(default_factory=list)
    navigation: dict[str, Any] = field(default_factory=dict)
    spec: RunSpec | None = None
    flight: dict[str, Any] | None = None
    """A flight of separate processes: its clock, faults and failsafes (else None)."""
    fugitive_motion: dict[str, Any] | None = None
    """With ``--fugitive-moves``: how he ran and was found (``fugitive.moving``; else None)."""
    early_searches: list[list[dict[str, Any]]] | None = None
    """With ``--search-while-mapping``: each aircraft's early searches (start and end
    time s, centre m, early id, the listed building matched); else None (no key)."""

    def to_dict(self) -> dict[str, Any]:
        """The ``result.json`` document (keys are a contract; see the README)."""
        rec = self.recorder
        scenario = self.world.scenario
        per_aircraft = []
        for a in self.agents:
            map_end = next(
                (tr.t for tr in a.transitions
                 if tr.source is Mode.MAP and tr.target is not Mode.SEARCH),  # (early search)
                None,
            )  # fmt: skip
            per_aircraft.append(
                {
                    "id": a.id,
                    "mapping_time_s": map_end,
                    "final_mode": a.mode.value,
                    "sensor": self.sensors[a.id],
                    "scans": a.scans_inserted,
                    "frames": a.frames_inserted,
                    "vision": self.vision[a.id],
                    "coverage": a.coverage(),
                    "places_abandoned_unviewable": a.places_found_unviewable,
                    "detected_buildings_itself": a.detected_self,
                    "searched": None if a.searched is None else sorted(a.searched),
                    "distance_flown_m": float(rec.distance_flown_m[a.id]),
                }
            )
        doc = {
            "scenario": scenario.name,
            "seed": self.seed,
            "aircraft": len(self.agents),
            "sensors": self.sensors,
            "speed_mps": self.speed_mps,
            "speed_fts": self.speed_mps / FT_M,
            "outcome": self.outcome.value,
            "stop_reason": self.stop_reason.value,
            "mapping_time_s": self.mapping_time_s,
            "mission_time_s": self.mission_time_s,
            "sim_time_s": self.sim_time_s,
            "wall_time_s": self.wall_time_s,
            "observed_fraction": self.observed_fraction,
            "coverage_curve": [[round(t, 3), round(f, 6)] for t, f in rec.coverage_curve],
            "distance_flown_m": [float(d) for d in rec.distance_flown_m],
            "modes": [[[tr.t, tr.target.value] for tr in a.transitions] for a in self.agents],
            "transitions": [
                [
                    {
                        "t": tr.t,
                        "from": tr.source.value if tr.source else None,
                        "to": tr.target.value,
                        "reason": tr.reason,
                    }
                    for tr in a.transitions
                ]
                for a in self.agents
            ],
            "per_aircraft": per_aircraft,
            "buildings": self.buildings_dict(),
            "fugitive": {
                "building": self.fugitive_building,
                "position_m": None if self.fugitive_xy is None else list(self.fugitive_xy),
                "found_time_s": self.found_time_s,
                "found_by": self.found_by,
            },
            "search_order": [
                None if a.search_order is None else list(a.search_order) for a in self.agents
            ],
            "separation": self.separation_dict(),
            "comms": self.comms_dict(),
            "navigation": self.navigation,
            "mapping": self.mapping_dict(),
            "notes": self.notes,
            "strategy": self.strategy,
            "run_spec": None if self.spec is None else self.spec.to_dict(),
            "parameters": {
                "overrides": plain_json(self.overrides),
                "dt_s": self.config.dt_s,
                "max_time_s": self.config.max_time_s,
                "laser": plain_json(self.laser),
                "vehicle": plain_json(self.vehicle),
                "agent": plain_json(self.agents[0].config) if self.agents else None,
            },
        }
        if self.fugitive_motion is not None:
            doc["fugitive"]["moving"] = self.fugitive_motion
        if self.flight is not None:
            doc["flight"] = self.flight
        if self.early_searches is not None:
            doc["early_searches"] = self.early_searches
        allocation = self.allocation_dict()
        if allocation is not None:
            doc["allocation"] = allocation
            stopped = sum(n for n in allocation["time_limited"] if n)
            if stopped:
                doc["notes"] = [
                    *doc["notes"],
                    f"the allocated rule's solver reached allocation.time_limit_s "
                    f"{stopped} times (the greedy rule chose then); "
                    "allocation.first_solution=greedy with a small "
                    "allocation.max_solutions solves a large town in time "
                    "(docs/strategies.md, 'At a city's size')",
                ]
        return doc

    def mapping_dict(self) -> dict[str, Any]:
        """The ``mapping`` block: each own map against the truth at the end of the run
        (:mod:`swarmsearch.sim.map_error`), the detecting aircraft's figures on top."""
        per = []
        for a in self.agents:
            if getattr(a, "lost", False) or not hasattr(a, "height_map"):
                per.append({"id": a.id, "lost": True})
                continue
            mask = np.zeros(a.map_grid.shape, np.bool_)
            mask[map_grids(a.config)[2]] = a.observed_area()
            err = height_error(self.world, a.map_grid, np.asarray(a.height_map.height), mask)
            correction = getattr(a, "map_correction", None)
            per.append(
                {
                    "id": a.id,
                    **err,
                    "nav_aware": bool(a.config.mapping.nav_aware),
                    "final_correction_m": (
                        None if correction is None else [float(x) for x in correction]
                    ),
                }
            )
        top = self.detecting_agent() or (self.agents[0] if self.agents else None)
        head = next((p for p in per if top is not None and p["id"] == top.id), {})
        return {
            "height_rmse_m": head.get("height_rmse_m"),
            "height_bias_m": head.get("height_bias_m"),
            "height_sd_m": head.get("height_sd_m"),
            "height_rmse_flat_m": head.get("height_rmse_flat_m"),
            "per_aircraft": per,
        }

    def separation_dict(self) -> dict[str, Any]:
        """The ``separation`` block: closest approach and time below the commanded."""
        rec = self.recorder
        return {
            "min_m": None if not math.isfinite(rec.min_separation_m) else rec.min_separation_m,
            "commanded_m": rec.separation_m,
            "time_below_commanded_s": rec.time_below_separation_s,
            # 3D: the altitude layers of a silent link count (see Recorder.record_separation)
            "min_3d_m": (
                None if not math.isfinite(rec.min_separation_3d_m) else rec.min_separation_3d_m
            ),
            "time_below_commanded_3d_s": rec.time_below_separation_3d_s,
        }

    def allocation_dict(self) -> dict[str, Any] | None:
        """The ``allocation`` block, with the allocated search rule only (None else):
        per aircraft, the allocations solved and those stopped by the solver's time
        limit (None for an aircraft whose process was lost)."""
        if all(a.config.search_rule != "allocated" for a in self.agents):
            return None
        counters = [None if getattr(a, "lost", False) else a.counters for a in self.agents]
        return {
            "solves": [None if c is None else c.allocation_solves for c in counters],
            "time_limited": [None if c is None else c.allocation_time_limited for c in counters],
        }

    def comms_dict(self) -> dict[str, Any]:
        """The ``comms`` block: traffic and errors, totals and per aircraft."""
        per: list[dict[str, Any]] = []
        for a, c in zip(self.agents, self.network.counters, strict=True):
            if getattr(a, "lost", False):
                # Its process was killed: what only its memory held is unknown.
                per.append(dict.fromkeys(_COMMS_KEYS) | {"lost": True})
                continue
            log = a.link.terrain_log
            cells = [n for _, n, _ in log]
            per.append(
                {
                    "messages": a.link.messages_sent,
                    "bytes": c.sent_bytes,
                    "offered_bytes": c.offered_bytes,
                    "dropped": c.dropped_frames,
                    "lost_frames": c.lost_frames,
                    "decode_errors": a.link.decoder.error_count,
                    # refused by the signature check before the decoder (0 unsigned)
                    "refused_unsigned": a.counters.refused_unsigned,
                    "refused_bad_signature": a.counters.refused_bad_signature,
                    "refused_replay": a.counters.refused_replay,
                    "messages_received": a.messages_received,
                    "terrain_updates": len(log),
                    "cells_per_terrain_update_mean": float(np.mean(cells)) if cells else None,
                    "terrain_cells_rejected": a.terrain_cells_rejected,
                    "bytes_per_s_mean": c.sent_bytes / self.sim_time_s if self.sim_time_s else 0.0,
                }
            )
        total = {
            k: sum(p[k] for p in per if p[k] is not None)
            for k in ("messages", "bytes", "dropped", "decode_errors", "terrain_updates")
        }
        all_cells = [n for a in self.agents for _, n, _ in a.link.terrain_log]
        total["cells_per_terrain_update_mean"] = float(np.mean(all_cells)) if all_cells else None
        total["bytes_per_s_mean"] = total["bytes"] / self.sim_time_s if self.sim_time_s else 0.0
        return {"network": plain_json(self.network.params), **total, "per_aircraft": per}

    def detecting_agent(self) -> Agent | None:
        """The agent whose detection is reported, or None: the first (in time, then id)
        that ran it on its own map; when none did (a list from a process not in this
        result), the first that holds a list.

        Not merely the lowest id with a list: aircraft 0 may have received aircraft 1's
        list (its own came too late), and then its map never went through detection
        (``buildings.methods`` would be empty and ``detected_by`` wrong)."""
        ran = [a for a in self.agents if a.buildings is not None and a.detected_self]
        if ran:
            return min(ran, key=lambda a: (a.detected_at, a.id))
        return next((a for a in self.agents if a.buildings is not None), None)

    def buildings_dict(self) -> dict[str, Any]:
        """The ``buildings`` block: detections, truth, and how well they match."""
        truth = truth_building_dicts(self.world.scenario.buildings)
        agent = self.detecting_agent()
        if agent is None:
            return {"detected": None, "truth": truth, "detected_by": None}
        assert agent.buildings is not None
        # The detection as detected (large places cut into pieces are scored whole).
        detected = agent.detected_buildings
        score = score_detections(
            detected,
            self.world.scenario.buildings,
            map_resolution_m=agent.map_grid.resolution,
        )
        # Every detection method on the detecting aircraft's map at detection time,
        # scored alike (docs/buildings.md); the hiding places are the chosen one's.
        scenario = self.world.scenario
        methods = {
            m: score_detections(
                found, scenario.buildings, map_resolution_m=agent.map_grid.resolution
            ).summary()
            # Detections that are trees (docs/vegetation.md): 0 is the aim.
            | {
                "vegetation_detections": vegetation_detections(
                    found, scenario.buildings, scenario.vegetation
                )
            }
            for m, found in agent.mission.by_method.items()
        }
        block = {
            "detected_by": agent.id,
            "detected_time_s": agent.detected_at,
            "detected": [b.to_dict() for b in detected],
            "truth": truth,
            **score.to_dict(),
            "method": agent.config.search.detection,
            "methods": methods,
        }
        if agent.config.search.max_place_m2 > 0:
            # The hiding places searched, as cut (their ids are the searched lists').
            block["places"] = [b.to_dict() for b in agent.buildings]
        return block
