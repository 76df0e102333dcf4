"""What the mode handlers share: the :class:`Mission` record, the :class:`Context` of the
agent's parts, and the :class:`Change` a handler decides.

Moved out of :mod:`swarmsearch.agent.behaviours` (which re-exports them) so that the
handlers can live in several small modules.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from swarmsearch.agent.belief import BeliefParams
from swarmsearch.agent.config import AgentConfig
from swarmsearch.agent.counters import AgentCounters
from swarmsearch.agent.link import AgentLink
from swarmsearch.agent.modes import Mode
from swarmsearch.agent.search_loop import SearchLoop
from swarmsearch.agent.team import Team
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.mapping.echo_counts import EchoCounts
from swarmsearch.mapping.height_map import HeightMap
from swarmsearch.planning.buildings import DetectedBuilding
from swarmsearch.planning.guidance import give_way_velocity
from swarmsearch.sensors.readings import Sighting
from swarmsearch.vehicles.state import Command, State

__all__ = ["Change", "Context", "Mission"]


@dataclass(frozen=True)
class Change:
    """A mode change a handler decided: to what, and why (the transition's reason)."""

    target: Mode
    reason: str


@dataclass
class Mission:
    """What the aircraft has found and done in the search so far (shared by the modes).

    Attributes
    ----------
    buildings : list of DetectedBuilding or None
        The hiding places (own detection or a received list, large ones in pieces with
        ``search.max_place_m2``); None before FIND_BLDGS ends.
    detections : list of DetectedBuilding or None
        The own detection's buildings as detected, before any were cut into places
        (what the result scores against the truth); None when the list was received.
    detected_at : float or None
        When they became known, s.
    detected_self : bool
        Whether this aircraft ran the detection itself.
    searched : set of int
        Places searched, by anyone as far as is known.
    search_order : list of int
        Places this aircraft chose, in order.
    claim : int or None
        The place claimed now (SEARCH).
    loop : SearchLoop or None
        The perimeter loop being flown (SEARCH).
    sighting : Sighting or None
        Where the fugitive was seen, by the own sensors or another aircraft.
    found_by_other : int or None
        The aircraft that found him, when it was not this one.
    by_method : dict of str to list of DetectedBuilding
        The own detection by every method (``SearchParams.detection`` chooses the
        hiding places among them; the result compares the others); empty when the
        list was received.
    belief : BeliefParams or None
        With a moving fugitive (``--fugitive-moves``): the team's assumptions about
        him, and searched places are opened again by the belief; None: the paper's
        fugitive, a searched place stays searched.
    searched_at : dict of int to float
        When each place was last searched by anyone, as far as is known, s.
    reopened_at : dict of int to float
        When each place was last opened again (a moving fugitive), s: a result heard
        from before then does not close it.
    reopens : int
        How many places were opened again.
    previous_sighting : Sighting or None
        The sighting before ``sighting`` (a moving fugitive is seen again as he runs:
        CORRAL follows him by the two).
    map_frame_z : float
        How far the own map's vertical frame sits above the navigation estimate's, m:
        the vertical mapping correction (0 unless ``mapping.nav_aware``;
        :mod:`swarmsearch.mapping.registration`). A height of the map minus this is a
        height in the estimate's frame, the frame the aircraft flies in.
    """

    buildings: list[DetectedBuilding] | None = None
    detections: list[DetectedBuilding] | None = None
    detected_at: float | None = None
    detected_self: bool = False
    searched: set[int] = field(default_factory=set)
    search_order: list[int] = field(default_factory=list)
    claim: int | None = None
    loop: SearchLoop | None = None
    sighting: Sighting | None = None
    found_by_other: int | None = None
    by_method: dict[str, list[DetectedBuilding]] = field(default_factory=dict)
    belief: BeliefParams | None = None
    searched_at: dict[int, float] = field(default_factory=dict)
    reopened_at: dict[int, float] = field(default_factory=dict)
    reopens: int = 0
    previous_sighting: Sighting | None = None
    map_frame_z: float = 0.0

    def note_searched(self, building: int, t: float) -> None:
        """Place ``building`` searched at ``t`` (s), by this aircraft or another.

        With a moving fugitive a result from before the place was opened again (a
        repeat still on its way) leaves it open.
        """
        self.searched_at[building] = max(t, self.searched_at.get(building, -math.inf))
        if self.belief is None or t > self.reopened_at.get(building, -math.inf):
            self.searched.add(building)


@dataclass(frozen=True)
class Context:
    """The agent's parts a mode handler works with."""

    config: AgentConfig
    map_grid: GridSpec
    area: tuple[slice, slice]
    """The search area's block of the map's cells."""
    height_map: HeightMap
    team: Team
    link: AgentLink
    counters: AgentCounters
    mission: Mission
    echoes: EchoCounts | None = None
    """The own laser's first and second echoes per map cell (the ``-foliage`` methods)."""

    @property
    def own_id(self) -> int:
        return self.config.aircraft_id

    def hover(self, altitude_z: float) -> Command:
        """Hold position at ``altitude_z`` (the modes that compute rather than fly)."""
        return Command(np.zeros(2), altitude_z, None)

    def wait(self, t: float, est: State, altitude_z: float) -> Command:
        """Wait at ``altitude_z`` with nothing to fly: hold position, or, with
        ``guidance.give_way_m`` set, move out of the way of the teammates mapping or
        searching within it (:meth:`give_way`)."""
        v = self.give_way(t, est)
        return self.hover(altitude_z) if v is None else Command(v, altitude_z, None)

    def give_way(self, t: float, est: State) -> NDArray[np.float64] | None:
        """With ``guidance.give_way_m`` set, the velocity (2,) m/s out of the way of the
        teammates mapping or searching within it, off the track of those it is ahead
        of (:func:`~swarmsearch.planning.guidance.give_way_velocity`; zero when none
        is that near); None when the option is off or no busy teammate is heard."""
        cfg = self.config
        g = cfg.guidance
        if g.give_way_m <= 0:
            return None
        busy = self.team.busy_kinematics(t, timeout_s=cfg.contact_timeout_s)
        if not busy:
            return None
        speed = min(cfg.speed_mps, g.give_way_speed_mps)
        k = np.array(busy)
        return give_way_velocity(est.position[:2], k[:, :2], g.give_way_m, speed, k[:, 2:])
