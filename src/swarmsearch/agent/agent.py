"""The own-ship brain: maps, planners and the finite-state machine of one aircraft.

An :class:`Agent` knows only what a real aircraft would know (DESIGN.md, the one rule
of decentralization): its configuration (the mission), its navigation estimate, its
sensor readings and the messages it received. The simulator drives it through five
calls, in this order each tick (the same calls a flight process would make)::

    agent.sense(t, estimate, reading)    # own state + a sensor reading (or None)
    agent.receive(t, messages)           # what the network delivered
    agent.plan(t)                        # the FSM; rate-limited to plan_rate_hz inside
    command = agent.command(t)           # guidance + avoidance, every dynamics step
    messages = agent.outbox()            # what to send

Modes follow the paper's Fig. 1. This release implements MAP and the transition out
of it; FIND_BLDGS hands over to LOITER until the search phase is built (issue #3), and
the transition's reason says so.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from swarmsearch.agent.config import AgentConfig
from swarmsearch.agent.modes import Mode, Transition
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.mapping.evidence_grid import EvidenceGrid
from swarmsearch.mapping.height_map import HeightMap
from swarmsearch.mapping.scan_points import insert_scan
from swarmsearch.planning.aimpoint import MappingPlan, MappingPlanner
from swarmsearch.planning.avoidance import required_altitude
from swarmsearch.planning.guidance import approach_velocity, orbit_velocity
from swarmsearch.planning.viewpoint import Viewpoint, choose_viewpoint
from swarmsearch.sensors.readings import LaserScan
from swarmsearch.vehicles.state import Command, State

SEARCH_NOT_IMPLEMENTED = (
    "search phase not implemented yet (issue #3): FIND_BLDGS hands over to LOITER"
)


def map_grids(config: AgentConfig) -> tuple[GridSpec, GridSpec, tuple[slice, slice]]:
    """The own-ship map grid, the search-area grid, and the area's slice of the map.

    The map covers the area plus ``map_margin_m`` on every side, rounded up to whole
    cells, so the area grid's cells are exactly a block of the map's cells.
    """
    res = config.height_map.resolution_m
    area = GridSpec.covering(config.area_min, config.area_max, res)
    k = math.ceil(config.map_margin_m / res - 1e-9)
    origin = (area.origin[0] - k * res, area.origin[1] - k * res)
    grid = GridSpec(origin, res, (area.rows + 2 * k, area.cols + 2 * k))
    return grid, area, (slice(k, k + area.rows), slice(k, k + area.cols))


class Agent:
    """One aircraft's decision-making, from its own sensors and received messages only."""

    def __init__(self, config: AgentConfig) -> None:
        self.config = config
        self.map_grid, self.area_grid, self._area = map_grids(config)
        self.height_map = HeightMap(self.map_grid, config.height_map)
        self.evidence_grid = EvidenceGrid(
            self.map_grid, config.evidence_grid, z_min=config.ground_reference_m
        )
        self.mapping = MappingPlanner(self.area_grid, config.aimpoint)
        self.mode = Mode.MAP
        self.transitions: list[Transition] = [Transition(0.0, None, Mode.MAP, "mission start")]
        self.estimate: State | None = None
        self.aimpoint: NDArray[np.float64] | None = None
        self.viewpoint: Viewpoint | None = None
        self.last_plan: MappingPlan | None = None
        self.messages_received = 0
        self.scans_inserted = 0
        self._next_plan_t = -math.inf
        self._clearance_z = -math.inf
        self._area_center = 0.5 * (np.asarray(config.area_min) + np.asarray(config.area_max))

    # -- queries -----------------------------------------------------------------
    @property
    def id(self) -> int:
        return self.config.aircraft_id

    def observed_area(self) -> NDArray[np.bool_]:
        """Observed mask of the search area's map cells, shape (area rows, area cols)."""
        return self.height_map.observed[self._area]

    def coverage(self) -> float:
        """Share of the search area's map cells observed so far, in [0, 1]."""
        return float(self.observed_area().mean())

    # -- the five calls ------------------------------------------------------------
    def sense(self, t: float, estimate: State, reading: LaserScan | None = None) -> None:
        """Take the navigation estimate and, if one arrived, a sensor reading."""
        self.estimate = estimate
        if reading is not None:
            insert_scan(
                self.height_map,
                self.evidence_grid,
                reading,
                estimate,
                evidence_stride=self.config.evidence_beam_stride,
            )
            self.scans_inserted += 1
            # The climb rule looks at the own map; recomputed at the sensor rate.
            self._clearance_z = required_altitude(
                self.map_grid,
                self.height_map.height,
                estimate.position[:2],
                estimate.velocity[:2],
                params=self.config.avoidance,
            )

    def receive(self, t: float, messages: Sequence[object]) -> None:
        """Messages delivered by the network (none are exchanged before the comms issue)."""
        self.messages_received += len(messages)

    def plan(self, t: float) -> bool:
        """Run the state machine if a plan update is due; returns whether it ran."""
        if t < self._next_plan_t or self.estimate is None:
            return False
        self._next_plan_t = t + 1.0 / self.config.plan_rate_hz
        # A mode may finish at once (FIND_BLDGS is a computation, not a flight), so
        # the machine steps until it settles; every mode can change at most once.
        for _ in range(len(Mode)):
            before = self.mode
            self._step_mode(t)
            if self.mode == before:
                break
        return True

    def command(self, t: float) -> Command:
        """Guidance for the current mode, with the terrain-clearance climb applied."""
        est = self.estimate
        if est is None:
            raise RuntimeError("Agent.command called before the first sense()")
        altitude = max(self.config.mapping_altitude_z, self._clearance_z)
        p = est.position[:2]
        g = self.config.guidance
        if self.mode is Mode.MAP and self.viewpoint is not None:
            v = approach_velocity(
                p,
                self.viewpoint.xy,
                self.config.speed_mps,
                braking_accel_mps2=g.braking_accel_mps2,
                arrive_radius_m=g.arrive_radius_m,
            )
            return Command(v, altitude, self.viewpoint.yaw_rad)
        if self.mode is Mode.LOITER:
            speed = min(self.config.speed_mps, g.loiter_speed_mps)
            v = orbit_velocity(p, self._area_center, g.loiter_radius_m, speed)
            return Command(v, altitude, None)
        return Command(np.zeros(2), altitude, None)

    def outbox(self) -> list[object]:
        """Messages to send (none before the comms issue)."""
        return []

    # -- the state machine ---------------------------------------------------------
    def _transition(self, t: float, target: Mode, reason: str) -> None:
        self.transitions.append(Transition(t, self.mode, target, reason))
        self.mode = target

    def _step_mode(self, t: float) -> None:
        est = self.estimate
        assert est is not None
        if self.mode is Mode.MAP:
            plan = self.mapping.plan(t, self.observed_area(), est.position[:2], est.yaw)
            self.last_plan = plan
            if plan.done:
                self.aimpoint = self.viewpoint = None
                self._transition(t, Mode.FIND_BLDGS, f"mapping complete: {plan.reason}")
            else:
                self.aimpoint = plan.aimpoint_xy
                self.viewpoint = None
                if self.aimpoint is not None:
                    # Where to stand: the nearest stand-off with a clear line of sight
                    # over the own map (recomputed with each plan, at <= 1 Hz).
                    self.viewpoint = choose_viewpoint(
                        self.aimpoint,
                        est.position[:2],
                        est.yaw,
                        grid=self.map_grid,
                        surface=self.height_map.height,
                        sensor_z_m=self.config.mapping_altitude_z,
                        ground_m=self.config.ground_reference_m,
                        view_range_m=self.config.aimpoint.view_range_m,
                    )
        elif self.mode is Mode.FIND_BLDGS:
            self._transition(t, Mode.LOITER, SEARCH_NOT_IMPLEMENTED)
