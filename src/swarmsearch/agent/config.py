"""What an agent is told before take-off: its identity, the mission and its parameters.

Nothing here is truth about the world: the search area and the mapping altitude are
mission inputs an operator would give a real aircraft.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from swarmsearch.agent.link import LinkSchedule
from swarmsearch.agent.search import EarlySearchParams, SearchParams
from swarmsearch.mapping.evidence_grid import EvidenceGridParams
from swarmsearch.mapping.height_layers import HeightMapParams
from swarmsearch.mapping.registration import NavAccuracy, NavMappingParams
from swarmsearch.mapping.sharing import SharingParams
from swarmsearch.paper import MAPPING_ALTITUDE_M, PLAN_RATE_HZ, SENSOR_RANGE_M, SEPARATION_M
from swarmsearch.planning.aimpoint import AimpointParams
from swarmsearch.planning.allocation import SEARCH_RULES, AllocationParams
from swarmsearch.planning.avoidance import SeparationParams, TerrainAvoidanceParams
from swarmsearch.planning.guidance import GuidanceParams
from swarmsearch.validate import nonnegative, one_of, positive, refuse, whole

MISSION_FIELDS: dict[str, str] = {
    "aircraft_id": "each aircraft's place in the team",
    "team_size": "--aircraft (a spec's aircraft)",
    "area_min": "the scenario's [area]",
    "area_max": "the scenario's [area]",
    "ground_reference_m": "the scenario's ground",
    "speed_mps": "--speed or --speed-fts (a spec's speed_mps or speed_fts)",
    "sensors": "--sensors (a spec's sensors)",
    "strategy": "--strategy (a spec's strategy)",
    "search_rule": "--search (a spec's search)",
}
"""The :class:`AgentConfig` fields a run sets from its mission, each with what sets it.
A parameter override (``--set agent.speed_mps=...``) may not: the same value for every
aircraft would give the team one id, or an area, speed or sensor the run, its scoring
and its figures do not know of."""


@dataclass(frozen=True)
class AgentConfig:
    """Mission and tuning of one aircraft's brain.

    Attributes
    ----------
    aircraft_id : int
        This aircraft's index in the team (0-based).
    area_min, area_max : tuple of float
        The search area's south-west and north-east corners, world ENU metres.
    ground_reference_m : float
        Ground height the mapping altitude is measured from (the take-off field's
        elevation), metres.
    mapping_altitude_m : float
        Mapping altitude above ``ground_reference_m`` (Table 1: 75 ft).
    speed_mps : float
        Commanded search speed, m/s.
    map_margin_m : float
        How far beyond the search area the own-ship map reaches, metres (the sensor
        sees outside the area; Table 1's ~200 ft range by default).
    plan_rate_hz : float
        Maximum plan update rate (Table 1: 1 Hz).
    strategy : str
        Mapping strategy: ``"voronoi"`` (the paper's) or a baseline
        (:data:`swarmsearch.planning.strategies.STRATEGIES`).
    search_rule : str
        How the next hiding place is chosen in SELECT_NEXT: ``"greedy"`` (the paper's
        greedy-with-exceptions, the default) or ``"allocated"`` (the first place of the
        own route in the team's allocation, :mod:`swarmsearch.planning.allocation`).
    allocation : AllocationParams
        Who counts in the allocation and how it is solved (``search_rule="allocated"``).
    early_search : EarlySearchParams
        Searching while mapping (off by default: the paper's strict phase order;
        :mod:`swarmsearch.agent.early_search`).
    team_size : int
        How many aircraft fly the mission (a mission input; the lawnmower baseline
        splits the area by it).
    swath_m : float
        Flat-ground swath width of the own sensor, metres (the lawnmower's lane
        spacing).
    sensors : tuple of str
        The own sensors: ``"laser"`` and/or ``"camera"`` (the camera's converged
        feature points map through :class:`~swarmsearch.mapping.camera_mapping.CameraMapper`).
    separation_m : float
        Commanded separation from other aircraft (Table 1: 75 ft), metres.
    separation : SeparationParams
        How the separation rule treats old reports and silent neighbours (the growing
        region, the altitude layers; :mod:`swarmsearch.planning.avoidance`).
    contact_timeout_s : float
        Another aircraft is "in contact" while its last report is younger than this, s.
    building_list_timeout_s : float
        How long an aircraft that finished mapping waits for the detecting aircraft's
        building list before it runs detection itself, seconds.
    evidence_beam_stride : int
        Every how many laser beams one goes into the 3D evidence grid (the height map
        takes every return). Default 4: LD-MRS beams 0.25 deg apart are 0.27 m apart
        at 61 m, so every 4th beam still puts ~3 beams across each 3.05 m voxel, at a
        quarter of the cost (the evidence grid walk is the largest per-scan cost).
        0: none (the grid keeps its prior, camera points aside). No rule of a mission
        reads the grid (detection reads the height map, the foliage rule the echo
        counts), so results are the same without it; what is lost is the 3D model a
        caller may read from ``Agent.evidence_grid`` afterwards. In a 16-aircraft
        city run it is a sixth of the CPU and half the peak memory (docs/scaling.md,
        "The evidence grid in a city").
    mapping : NavMappingParams
        Navigation-aware mapping (off by default; :mod:`swarmsearch.mapping.registration`).
    nav_accuracy : NavAccuracy
        What the own navigation system reports about its accuracy (zeros: exact); the
        simulator fills it from the error model's parameters, never from the error.
    """

    aircraft_id: int
    area_min: tuple[float, float]
    area_max: tuple[float, float]
    speed_mps: float
    ground_reference_m: float = 0.0
    mapping_altitude_m: float = MAPPING_ALTITUDE_M
    map_margin_m: float = SENSOR_RANGE_M
    plan_rate_hz: float = PLAN_RATE_HZ
    sensors: tuple[str, ...] = ("laser",)
    strategy: str = "voronoi"
    search_rule: str = "greedy"
    team_size: int = 1
    swath_m: float = 80.0
    evidence_beam_stride: int = 4
    height_map: HeightMapParams = field(default_factory=HeightMapParams)
    evidence_grid: EvidenceGridParams = field(default_factory=EvidenceGridParams)
    aimpoint: AimpointParams = field(default_factory=AimpointParams)
    guidance: GuidanceParams = field(default_factory=GuidanceParams)
    avoidance: TerrainAvoidanceParams = field(default_factory=TerrainAvoidanceParams)
    separation: SeparationParams = field(default_factory=SeparationParams)
    search: SearchParams = field(default_factory=SearchParams)
    allocation: AllocationParams = field(default_factory=AllocationParams)
    early_search: EarlySearchParams = field(default_factory=EarlySearchParams)
    sharing: SharingParams = field(default_factory=SharingParams)
    link: LinkSchedule = field(default_factory=LinkSchedule)
    mapping: NavMappingParams = field(default_factory=NavMappingParams)
    nav_accuracy: NavAccuracy = field(default_factory=NavAccuracy)
    separation_m: float = SEPARATION_M
    contact_timeout_s: float = 5.0
    building_list_timeout_s: float = 20.0

    def __post_init__(self) -> None:
        lo = np.asarray(self.area_min, dtype=float)
        hi = np.asarray(self.area_max, dtype=float)
        if lo.shape != (2,) or hi.shape != (2,) or not np.all(hi > lo):
            refuse(self, "area", f"expected min < max in x and y, got {self.area_min}, "
                   f"{self.area_max}")  # fmt: skip
        object.__setattr__(self, "area_min", (float(lo[0]), float(lo[1])))
        object.__setattr__(self, "area_max", (float(hi[0]), float(hi[1])))
        positive(self, "speed_mps", "mapping_altitude_m", "plan_rate_hz", "separation_m")
        whole(self, "team_size", minimum=1)
        whole(self, "aircraft_id")
        if self.aircraft_id >= self.team_size:
            refuse(self, "aircraft_id", f"expected 0 <= aircraft_id < team_size, got "
                   f"{self.aircraft_id} and {self.team_size}")  # fmt: skip
        if not self.sensors or any(x not in ("laser", "camera") for x in self.sensors):
            refuse(self, "sensors", f"expected 'laser' and/or 'camera', got {self.sensors}")
        one_of(self, "search_rule", SEARCH_RULES)
        whole(self, "evidence_beam_stride", minimum=0)
        # The MAP behaviour asks the strategy (its ``due``) only when the FSM plans, once
        # per 1 / plan_rate_hz: a shorter planner interval would be silently the FSM's.
        period = 1.0 / self.plan_rate_hz
        if self.aimpoint.replan_interval_s < period - 1e-9:
            refuse(self, "aimpoint.replan_interval_s", f"expected at least the agent's plan "
                   f"period 1 / agent.plan_rate_hz = {period:g} s (raise agent.plan_rate_hz "
                   f"to plan more often), got {self.aimpoint.replan_interval_s:g}")  # fmt: skip
        nonnegative(self, "map_margin_m")
        # The evidence grid's columns are the height map's cells. A map resolution set
        # alone (``--set height_map.resolution_m=1.524``) takes the grid with it, at
        # the default's proportions (voxels half a cell tall); a grid set to another
        # resolution than the map's is refused.
        res = self.height_map.resolution_m
        eg = self.evidence_grid
        if not math.isclose(eg.xy_resolution_m, res, rel_tol=1e-9):
            if eg == EvidenceGridParams():
                object.__setattr__(
                    self,
                    "evidence_grid",
                    replace(eg, xy_resolution_m=res, z_resolution_m=0.5 * res),
                )
            else:
                refuse(self, "evidence_grid.xy_resolution_m", f"expected the height map's "
                       f"resolution ({res} m, height_map.resolution_m), got "
                       f"{eg.xy_resolution_m}")  # fmt: skip

    @property
    def mapping_altitude_z(self) -> float:
        """World z of the mapping altitude, metres."""
        return self.ground_reference_m + self.mapping_altitude_m
