"""The own-ship brain: maps, planners and the finite-state machine of one aircraft.

An :class:`Agent` knows only what a real aircraft would know (DESIGN.md, the one rule
of decentralization): its configuration (the mission), its navigation estimate, its
sensor readings and the messages it received. The simulator drives it through five
calls, in this order each tick (the same calls a flight process would make)::

    agent.sense(t, estimate, *readings)  # own state + sensor readings (scans, sightings)
    agent.receive(t, messages)           # what the network delivered
    agent.plan(t)                        # the FSM; rate-limited to plan_rate_hz inside
    command = agent.command(t)           # guidance + avoidance, every dynamics step
    messages = agent.outbox()            # what to send

Modes follow the paper's Fig. 1::

    MAP --mapping ended--> FIND_BLDGS --places found--> SELECT_NEXT <--> SEARCH
                                 |                          |
                                 +--none found--> LOITER <--+--all searched
    any mode --fugitive sighted--> CORRAL

With searching while mapping (``config.early_search.enabled``, off by default;
:mod:`~swarmsearch.agent.early_search`) MAP may also go to SEARCH for a building
already mapped completely and come back ("searching early at ...", "early search at
... done"); FIND_BLDGS then counts the early searches against the list.

A sighting can only come while searching by default (the simulator's fugitive stays
hidden while aircraft map overhead; see ``SimConfig.fugitive_emerges``); the agent
goes to CORRAL from whatever mode it is in when one arrives.

The agent's parts, each in its own module:

- :mod:`~swarmsearch.agent.behaviours`: one handler per mode (what it does at a plan
  tick, how it steers) and the :class:`~swarmsearch.agent.behaviours.Mission` record;
- :mod:`~swarmsearch.agent.team`: the picture of the other aircraft;
- :mod:`~swarmsearch.agent.link` and :mod:`~swarmsearch.agent.terrain_outbox`: the radio
  endpoint and its changed-cell bookkeeping;
- :mod:`~swarmsearch.agent.counters`: the running totals the run's result reads;
- :mod:`swarmsearch.planning.avoidance`: the climb rule and the separation rule.

Collaboration (paper, Data Sharing): terrain, mode, state, the building list, claims
and results travel as MAVLink frames (:mod:`swarmsearch.agent.link`). Received terrain
is merged by the trust rule (:mod:`swarmsearch.mapping.sharing`), so each aircraft maps
on its merged map; mapping aimpoints another aircraft announced are avoided. When an
aircraft's mapping ends it waits in FIND_BLDGS for the building list of the lowest-id
aircraft in contact; the lowest-id aircraft itself runs detection and sends the list;
if no list arrives within ``building_list_timeout_s`` an aircraft runs detection
itself (a lost aircraft does not stall the team). A fugitive found by one aircraft
ends the search for all: the others fly to him in CORRAL (support), holding the
commanded separation from the aircraft already there.

LOITER pattern: a counterclockwise orbit of ``GuidanceParams.loiter_radius_m`` round
the search area's centre at the mapping altitude and at most
``GuidanceParams.loiter_speed_mps``. CORRAL: hold (hover) over the sighting.

A fugitive who moves (``--fugitive-moves``, :meth:`Agent.expect_moving_fugitive`;
docs/fugitive.md): searched places are opened again by the agent's belief
(:mod:`~swarmsearch.agent.belief`) instead of ending in LOITER, and CORRAL follows his
latest sighting.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from swarmsearch.agent import behaviours as bh
from swarmsearch.agent.config import AgentConfig
from swarmsearch.agent.counters import AgentCounters
from swarmsearch.agent.early_search import EarlyFind, EarlyMap, EarlySearch, EarlySearchMode
from swarmsearch.agent.link import AgentLink
from swarmsearch.agent.modes import Mode, Transition
from swarmsearch.agent.sensing import ScanInsertion
from swarmsearch.agent.team import Team
from swarmsearch.comms.messages import BuildingList, Message, SearchResult, TerrainUpdate
from swarmsearch.comms.signing import LinkSigning
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.mapping.camera_mapping import CameraMapper
from swarmsearch.mapping.echo_counts import EchoCounts
from swarmsearch.mapping.evidence_grid import EvidenceGrid
from swarmsearch.mapping.height_map import HeightMap
from swarmsearch.mapping.registration import ReferenceMap, received_offset
from swarmsearch.mapping.scan_points import (
    LaserHeightModel,
)
from swarmsearch.mapping.sharing import accept_other_cells
from swarmsearch.planning.avoidance import (
    layer_altitude,
    layer_index,
    may_be_close,
    report_region,
    separation_velocity,
    stopping_clearance,
    vertically_separated,
)
from swarmsearch.planning.sequencing import OtherAircraft
from swarmsearch.planning.strategies import MappingStrategy, make_mapping_planner
from swarmsearch.sensors.readings import CameraFrame, LaserScan, Sighting
from swarmsearch.vehicles.state import Command, State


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


def _reads(part: str, name: str) -> property:
    """A read-only attribute that is ``self.<part>.<name>`` (the older flat names)."""
    return property(
        lambda self: getattr(getattr(self, part), name), doc=f"``{part}.{name}`` (read-only)."
    )


class Agent(ScanInsertion):
    """One aircraft's decision-making, from its own sensors and received messages only.

    Attributes
    ----------
    config : AgentConfig
    map_grid, area_grid : GridSpec
        The own map's grid and the search area's (see :func:`map_grids`).
    height_map, evidence_grid : HeightMap, EvidenceGrid
        The own maps; ``camera_mapper`` feeds them from camera frames (or is None).
    mode : Mode
        The mode now; ``transitions`` is every change so far.
    estimate : State or None
        The latest navigation estimate.
    team : Team
        The picture of the other aircraft.
    mission : Mission
        What the search has found and done (buildings, searched, claim, sighting).
    counters : AgentCounters
        The running totals the run's result reads.
    link : AgentLink
        The radio endpoint.
    own_time : ndarray of shape (R, C)
        When the own sensors last changed each map cell, s (nan: never).
    """

    def __init__(self, config: AgentConfig, *, signing: LinkSigning | None = None) -> None:
        self.config = config
        self.map_grid, self.area_grid, self._area = map_grids(config)
        self.height_map = HeightMap(self.map_grid, config.height_map)
        self.evidence_grid = EvidenceGrid(
            self.map_grid, config.evidence_grid, z_min=config.ground_reference_m
        )
        self.camera_mapper = (
            CameraMapper(self.height_map, self.evidence_grid)
            if "camera" in config.sensors
            else None
        )
        self.mode = Mode.MAP
        self.transitions: list[Transition] = [Transition(0.0, None, Mode.MAP, "mission start")]
        self.estimate: State | None = None
        self.counters = AgentCounters()
        self.team = Team()
        self.mission = bh.Mission()
        self.link = AgentLink(
            config.aircraft_id, self.height_map, config.link, self.counters, signing=signing
        )
        self.own_time = np.full(self.map_grid.shape, np.nan)  # when own sensors saw a cell
        # First and second laser echoes per cell: what the -foliage detection reads.
        self.echo_counts = EchoCounts(self.map_grid)
        ctx = bh.Context(
            config,
            self.map_grid,
            self._area,
            self.height_map,
            self.team,
            self.link,
            self.counters,
            self.mission,
            self.echo_counts,
        )
        # The paper's Voronoi planner, or a baseline strategy with the same interface.
        self.mapping = make_mapping_planner(
            config.strategy,
            self.area_grid,
            aimpoint_params=config.aimpoint,
            aircraft_index=config.aircraft_id,
            n_aircraft=config.team_size,
            swath_m=config.swath_m,
        )
        self._map_area = bh.MapArea(ctx, self.mapping)
        self._find = bh.FindBuildings(ctx)
        self._corral = bh.Corral(ctx)
        self.handlers = {
            Mode.MAP: self._map_area,
            Mode.FIND_BLDGS: self._find,
            Mode.SELECT_NEXT: bh.SelectNext(ctx),
            Mode.SEARCH: bh.Search(ctx),
            Mode.CORRAL: self._corral,
            Mode.LOITER: bh.Loiter(ctx),
        }
        # Searching while mapping (off by default): MAP may hand over to an early
        # SEARCH, and FIND_BLDGS matches the early searches to the list.
        self.early: EarlySearch | None = None
        if config.early_search.enabled:
            self.early = early = EarlySearch(ctx, self.area_grid)
            for mode, wrap in ((Mode.MAP, EarlyMap), (Mode.SEARCH, EarlySearchMode),
                               (Mode.FIND_BLDGS, EarlyFind)):  # fmt: skip
                self.handlers[mode] = wrap(self.handlers[mode], early)
            self.handlers[Mode.SELECT_NEXT].claim_namer = early
        self._next_plan_t = -math.inf
        self._clearance_z = -math.inf
        self._start_t: float | None = None  # the first command: "silent since" for the unheard
        self._silent: set[int] = set()  # teammates the separation rule treats as silent
        # Navigation-aware mapping (config.mapping): the correction added to the
        # estimate's position when placing scans, world ENU m, and its bookkeeping.
        self.map_correction = np.zeros(3)
        self._last_registered_t = math.nan
        # With mapping.terrain_relative: the ground round the aircraft as its own map
        # shows it, in the estimate's frame, m (nan until the map has some).
        self._ground_z = math.nan
        self._kf_t = math.nan
        self._kf_p = np.zeros(3)  # the correction's variance per axis, m^2
        self._reference = (
            ReferenceMap(self.map_grid.shape, self.map_grid.origin, self.map_grid.resolution)
            if config.mapping.nav_aware
            else None
        )
        self._received_dz: dict[int, list[float]] = {}
        self.registration_log: list[tuple[float, float, float, float, int]] = []
        acc = config.nav_accuracy
        self._laser_model = LaserHeightModel(
            angular_sigma_rad=math.hypot(LaserHeightModel().angular_sigma_rad, acc.tilt_sigma_rad)
        )

    # -- queries -----------------------------------------------------------------------
    @property
    def id(self) -> int:
        return self.config.aircraft_id

    def observed_area(self) -> NDArray[np.bool_]:
        """Observed mask of the search area's map cells, shape (area rows, area cols)."""
        return self.height_map.observed[self._area]

    def area_heights(self) -> NDArray[np.float64]:
        """The own top-surface map over the search area, m, shape (area rows, area cols);
        ``nan`` where unknown (a read-only view)."""
        return self.height_map.height[self._area]

    def use_mapping_planner(self, planner: MappingStrategy) -> None:
        """Map with ``planner`` from the next plan on, in place of the strategy's own.

        For a harness that chooses the aimpoints from outside (the reinforcement
        learning environment, :mod:`swarmsearch.rl`); the aircraft still flies, views,
        ends mapping and searches by its own rules.
        """
        if not isinstance(planner, MappingStrategy):
            raise ValueError(f"planner must be a MappingStrategy, got {type(planner).__name__}")
        self.mapping = planner
        self._map_area.planner = planner

    def expect_moving_fugitive(self, belief: bh.BeliefParams) -> None:
        """Search for a fugitive who moves (``--fugitive-moves``): searched places are
        opened again by the belief (:mod:`swarmsearch.agent.belief`) instead of ending
        in LOITER, and CORRAL follows his latest sighting."""
        self.mission.belief = belief

    def use_search_chooser(self, chooser: bh.SearchChooser | None) -> None:
        """Let ``chooser(t, buildings, searched) -> place id or None`` pick the next
        place to search (:class:`~swarmsearch.agent.behaviours.SelectNext`); None
        gives the choice back to the paper's rule. A place it may not take (unknown,
        searched, claimed by another aircraft) is left to the paper's rule."""
        select = self.handlers[Mode.SELECT_NEXT]
        assert isinstance(select, bh.SelectNext)
        select.chooser = chooser

    def coverage(self) -> float:
        """Share of the search area's map cells observed so far, in [0, 1]."""
        return float(self.observed_area().mean())

    @property
    def search_path(self) -> NDArray[np.float64] | None:
        """Waypoints (K, 2) of the loop being flown in SEARCH, metres, or None."""
        loop = self.mission.loop
        return None if loop is None else loop.path

    @property
    def base_altitude_z(self) -> float:
        """The altitude the aircraft flies at when nothing climbs it, estimate frame, m:
        the mission's mapping altitude, or, with ``mapping.terrain_relative``, the
        mapping height above the ground its own map shows round it."""
        if math.isnan(self._ground_z):
            return self.config.mapping_altitude_z
        return self._ground_z + self.config.mapping_altitude_m

    def in_contact(self, t: float) -> list[int]:
        """Ids of the other aircraft heard from within ``contact_timeout_s``."""
        return self.team.in_contact(t, timeout_s=self.config.contact_timeout_s)

    def others(self, t: float) -> dict[int, OtherAircraft]:
        """The other aircraft as the sequencing rule sees them (every located one: the
        rule itself lets a stale report's claim lapse, so ``t`` filters nothing)."""
        return self.team.sequencing_view()

    @property
    def detected_buildings(self) -> list[bh.DetectedBuilding] | None:
        """The buildings as detected (what the result scores and the figure draws): the
        own detection before any large place was cut (``search.max_place_m2``), else
        the hiding places themselves (a received list); None before FIND_BLDGS ends."""
        m = self.mission
        return m.detections if m.detections is not None else m.buildings

    # The MAP handler's plan, and the flat names of the mission and the counters.
    aimpoint = _reads("_map_area", "aimpoint")
    viewpoint = _reads("_map_area", "viewpoint")
    last_plan = _reads("_map_area", "last_plan")
    buildings = _reads("mission", "buildings")
    detected_at = _reads("mission", "detected_at")
    detected_self = _reads("mission", "detected_self")
    searched = _reads("mission", "searched")
    search_order = _reads("mission", "search_order")
    claim = _reads("mission", "claim")
    sighting = _reads("mission", "sighting")
    found_by_other = _reads("mission", "found_by_other")
    scans_inserted = _reads("counters", "scans_inserted")
    frames_inserted = _reads("counters", "frames_inserted")
    messages_received = _reads("counters", "messages_received")
    terrain_cells_received = _reads("counters", "terrain_cells_received")
    terrain_cells_rejected = _reads("counters", "terrain_cells_rejected")
    places_found_unviewable = _reads("counters", "places_found_unviewable")
    waypoints_skipped = _reads("counters", "waypoints_skipped")

    # -- the five calls ----------------------------------------------------------------
    def sense(
        self, t: float, estimate: State, *readings: LaserScan | CameraFrame | Sighting
    ) -> None:
        """Take the navigation estimate and the sensor readings that arrived this tick."""
        self.estimate = estimate
        for reading in readings:
            if isinstance(reading, LaserScan):
                self._insert_scan(reading, estimate)
            elif isinstance(reading, CameraFrame):
                self._insert_frame(reading, estimate)
            elif isinstance(reading, Sighting):
                if self.mission.sighting is None:
                    self.mission.sighting = reading
                    # Finding him ends the search at once, not at the next plan tick.
                    self._next_plan_t = -math.inf
                elif self.mission.belief is not None and reading.t >= self.mission.sighting.t:
                    # A fugitive who moves is seen again as he runs: CORRAL follows
                    # the latest sighting (the paper's is sighted once).
                    self.mission.previous_sighting = self.mission.sighting
                    self.mission.sighting = reading
            else:
                raise TypeError(f"Agent.sense: unknown reading type {type(reading).__name__}")

    def receive(self, t: float, frames: Sequence[bytes]) -> None:
        """Frames the network delivered: decoded, bad ones counted and dropped, then used."""
        for m in self.link.decode(list(frames)):
            self._handle(t, m)

    def refused(self, frames: Sequence[bytes]) -> None:
        """Frames the network could not queue (their terrain is marked changed again)."""
        self.link.refused(list(frames))

    def plan(self, t: float) -> bool:
        """Run the state machine if a plan update is due; returns whether it ran."""
        if t < self._next_plan_t or self.estimate is None:
            return False
        self._next_plan_t = t + 1.0 / self.config.plan_rate_hz
        for m in self.link.flush():
            self._handle(t, m)
        # A mode may finish at once (FIND_BLDGS is a computation, not a flight), so
        # the machine steps until it settles; no cycle of instant changes is longer
        # than the number of modes.
        for _ in range(2 * len(Mode)):
            if self.mode is not Mode.CORRAL and self.mission.sighting is not None:
                change = self._corral.interrupt(t)
            else:
                change = self.handlers[self.mode].plan(t, self.estimate)
            if change is None:
                break
            self.transitions.append(Transition(t, self.mode, change.target, change.reason))
            self.mode = change.target
        return True

    def command(self, t: float) -> Command:
        """Guidance for the mode, then the separation rule, with the terrain climb applied.

        Separation (:mod:`swarmsearch.planning.avoidance`): every other aircraft of the
        team is a region that grows with the age of its last state report
        (:func:`~swarmsearch.planning.avoidance.report_region`); the rule keeps the
        commanded separation plus the region's radius plus the own stopping distance
        from its centre. A teammate silent for ``separation.stale_after_s`` (or never
        heard) may send the own aircraft to an altitude layer (:func:`~swarmsearch.
        planning.avoidance.layer_index`: the heard majority keeps mapping); while it
        climbs there, or
        while a never-heard teammate may still be on its way to its own, it holds its
        horizontal position; once both are layered the silent one is left out of the
        horizontal rule.
        """
        est = self.estimate
        if est is None:
            raise RuntimeError("Agent.command called before the first sense()")
        if self._start_t is None:
            self._start_t = t
        base_z = self.base_altitude_z
        altitude = max(base_z, self._clearance_z)
        c = self.handlers[self.mode].command(t, est, altitude)
        ids = [i for i in range(self.config.team_size) if i != self.id]
        if not ids and not self.team.located:
            return c
        sp = self.config.separation
        ages = dict(
            zip(ids, self.team.report_ages(t, ids, since=self._start_t).tolist(), strict=True)
        )
        silent = self._update_silent(ages)
        z = float(est.position[2])
        layer = layer_index(self.id, self.config.team_size, {i: ages[i] for i in silent}, params=sp)
        own_layer = layer_altitude(layer, base_z=base_z, spacing_m=sp.layer_spacing_m)
        if silent:
            c = Command(c.velocity_xy, max(c.altitude, own_layer), c.yaw)
        apart = {i for i in silent if vertically_separated(own_layer, z, ages[i], params=sp)}
        located = [s for s in self.team.located if s.aircraft_id not in apart]
        heard = {s.aircraft_id for s in self.team.located}
        unlocated = [i for i in ids if i not in apart and i not in heard]
        in_transit = bool(silent - apart) and abs(z - own_layer) > sp.layer_tolerance_m
        if unlocated or in_transit:
            # Nowhere known to keep clear of, or on the way to the own layer: hold
            # (the others keep clear of the last report, which holding stays inside).
            return Command(np.zeros(2), c.altitude, c.yaw)
        if not located:
            return c
        p, w = est.position[:2], est.velocity[:2]
        g = self.config.guidance
        max_speed = sp.neighbour_speed_mps or self.config.speed_mps
        margin = sp.closing_margin_mps(g.response_time_s)
        # Only the aircraft the rule could act on go through it (the others cannot
        # change the command, and the numpy path costs per call, not per aircraft).
        near = may_be_close(
            (float(p[0]), float(p[1])),
            math.hypot(float(w[0]), float(w[1])),
            [s.kinematics for s in located],
            t,
            max_speed_mps=max_speed,
            max_accel_mps2=sp.neighbour_accel_mps2,
            separation_m=self.config.separation_m,
            response_time_s=g.response_time_s,
            braking_accel_mps2=g.braking_accel_mps2,
            closing_margin_mps=margin,
        )
        located = [s for s, keep in zip(located, near, strict=True) if keep]
        if not located:
            return c
        positions = np.array([s.position[:2] for s in located])
        velocities = np.array([s.velocity[:2] for s in located])
        report_t = np.array([s.state_t for s in located], dtype=float)
        centres, radii = report_region(
            positions,
            velocities,
            report_t,
            t,
            max_speed_mps=max_speed,
            max_accel_mps2=sp.neighbour_accel_mps2,
        )
        clearance = radii + stopping_clearance(
            p,
            w,
            centres,
            velocities,
            separation_m=self.config.separation_m,
            response_time_s=g.response_time_s,
            braking_accel_mps2=g.braking_accel_mps2,
            closing_margin_mps=margin,
        )
        v = separation_velocity(p, c.velocity_xy, centres, separation_m=clearance,
                                own_velocity_xy=w, region_radius_m=radii)  # fmt: skip
        return Command(v, c.altitude, c.yaw)

    def _update_silent(self, ages: dict[int, float]) -> set[int]:
        """The teammates silent now, from their report ages (s; :class:`SeparationParams`:
        with hysteresis)."""
        sp = self.config.separation
        for i, age in ages.items():
            if age > sp.stale_after_s:
                self._silent.add(i)
            elif age <= sp.rejoin_after_s:
                self._silent.discard(i)
        return set(self._silent)

    def outbox(self, t: float) -> list[bytes]:
        """The frames to send now (the schedule is in :mod:`swarmsearch.agent.link`)."""
        est = self.estimate
        if est is None or self.config.team_size < 2:
            return []  # alone on the mission: nobody to tell (saves the encoding)
        aimpoint = self._map_area.aimpoint
        aim = None if aimpoint is None else (float(aimpoint[0]), float(aimpoint[1]))
        return self.link.frames(
            t,
            # The arrays: the link reads them only when a state report is due (5 Hz).
            position=est.position,
            velocity=est.velocity,
            heading=float(est.yaw),
            mode=self.mode.value,
            aimpoint=aim,
            claim=self.mission.claim,
        )

    # -- messages ----------------------------------------------------------------------
    def _handle(self, t: float, m: Message) -> None:
        self.counters.messages_received += 1
        # Someone who missed our terrain (a healed partition, a restarted brain with an
        # empty map) gets all of it again.
        gap = self.team.silence(m.sender, t)
        restarted = self.team.restarted(m)
        self.team.hear(t, m)
        if restarted or (gap is not None and gap > self.config.contact_timeout_s):
            self._resync()
        if isinstance(m, TerrainUpdate):
            self._merge_terrain(t, m)
        elif isinstance(m, SearchResult):
            mission = self.mission
            self.link.relay(t, m)  # (with LinkSchedule.relay_results; once a result)
            if self.early is None or not self.early.heard(t, m):
                mission.note_searched(m.building_id, m.t)
            if m.found and mission.sighting is None and m.fugitive_xyz is not None:
                mission.sighting = Sighting(m.t, np.array(m.fugitive_xyz, dtype=float))
                mission.found_by_other = m.sender
                self._next_plan_t = -math.inf
        elif isinstance(m, BuildingList):
            self._find.offer(m)

    def _resync(self) -> None:
        """Queue every cell the own sensors observed for sending again.

        An aircraft heard again after a long silence (a partition that healed, a brain
        that restarted with an empty map) missed the terrain sent meanwhile: the
        outbox only sends what changed, so without this the maps would not merge.
        """
        self.link.terrain.mark(np.flatnonzero(np.isfinite(self.own_time)))
        self.counters.terrain_resyncs += 1

    def _merge_terrain(self, t: float, m: TerrainUpdate) -> None:
        hm = self.height_map
        heights = m.height
        if self.config.mapping.nav_aware and self.config.mapping.align_received:
            heights = heights - self._received_offset(m)
        accept = accept_other_cells(
            m.flat_idx,
            heights,
            m.variance,
            own_height=hm.height,
            own_variance=hm.variance,
            own_time=self.own_time,
            now=t,
            params=self.config.sharing,
        )
        self.counters.terrain_cells_received += len(accept)
        self.counters.terrain_cells_rejected += int((~accept).sum())
        if accept.any():
            hm.merge_cells(m.flat_idx[accept], heights[accept], m.variance[accept], m.time[accept])

    def _received_offset(self, m: TerrainUpdate) -> float:
        """The sender's vertical offset against the own map, m (0 until known).

        The median of ``other - own`` over the last 2,000 overlapping cells the own
        sensors saw (a message's few cells are too few alone), bounded by 3 sigma of
        the difference of two vertical errors.
        """
        p = self.config.mapping
        hm = self.height_map
        d = received_offset(m.flat_idx, m.height, hm.height, hm.variance, self.own_time, params=p)
        samples = self._received_dz.setdefault(m.sender, [])
        samples.extend(d.tolist())
        del samples[:-2000]
        if len(samples) < p.received_min_cells:
            return 0.0
        bound = p.max_correction_sigmas * self.config.nav_accuracy.offset_sigma()[1]
        return float(np.clip(np.median(samples), -bound, bound))
