"""The agent's search-phase parameters (hiding places, sequencing, perimeter loops)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from swarmsearch.paper import MAP_RESOLUTION_M, THRESHOLD_HEIGHT_M
from swarmsearch.planning.blob_split import (
    DEFAULT_MIN_PART_CELLS,
    DEFAULT_NECK_CELLS,
    DEFAULT_STEP_M,
)
from swarmsearch.planning.buildings import DETECTION_METHODS
from swarmsearch.planning.outlines import DEFAULT_OUTLINE, OUTLINE_METHODS
from swarmsearch.planning.search_path import LOOP_SHAPES, loop_waypoints
from swarmsearch.validate import fail, flag, nonnegative, one_of, positive, share, whole

APPROACH_SPEEDS = ("loop", "mapping")
"""How fast SEARCH flies to its path's first waypoint (:attr:`SearchParams.approach`)."""
STRAIGHT_SPEEDS = ("loop", "mapping")
"""How fast SEARCH flies between its path's corners (:attr:`SearchParams.straights`)."""


@dataclass(frozen=True)
class SearchParams:
    """How an aircraft finds and searches hiding places.

    Attributes
    ----------
    threshold_m : float
        Height above the estimated ground at which a map cell counts as a possible
        hiding place (Table 1: 10 ft).
    min_cells : int
        Smallest blob kept, map cells (the paper drops single-pixel blobs).
    wall_offset_cells : float
        How far each fitted rectangle's walls are moved in, in map cells. The 2.5D map
        keeps the top surface of each cell, so a cell that a wall crosses reads as roof
        and every blob is on average half a cell too wide beyond each wall (the wall
        falls uniformly within its edge cell). 0.5 removes that expected bias; 0 is the
        paper's plain moment fit. See docs/building-detection.md for both figures.
    standoff_m : float
        How far outside a detected rectangle the perimeter loop flies, metres.
    waypoint_spacing_m : float
        Maximum spacing of the loop's waypoints, metres.
    waypoint_radius_m : float
        A waypoint counts as reached within this distance, metres.
    waypoint_timeout_s : float
        A waypoint not reached within this long is skipped (another aircraft may be
        holding over it): every retry is bounded, so a loop always ends, seconds. On
        a cover path the time runs beyond the straight flight to the waypoint (at the
        loop speed, from where the aircraft was when it became the target).
    loop_speed_mps : float
        Speed cap on a perimeter loop, m/s (the mapping speed applies if lower). A
        loop round a house has 90-degree corners some 10 m apart; at the 5 ft/s^2
        limit an aircraft turns on a radius v^2 / a, so about sqrt(1.5 * 10) ~ 4 m/s
        keeps it near the loop instead of orbiting wide of it at 30 ft/s.
    surrender_radius_m : float
        The mission's assumption that the fugitive gives himself up to an aircraft this
        close (horizontally); used to add inner passes over buildings too wide for a
        perimeter loop to come that close to every point. A mission input, the same
        number the simulator's fugitive uses by default (15 m).
    claim_timeout_s : float
        Another aircraft's claim lapses when its report is older than this, seconds.
    detection : {"split-foliage", "split", "rectangle", "rectangle-foliage"}
        How blobs become buildings: ``"rectangle"``, the paper's, every blob one
        building (the baseline of every table); ``"split"``, blobs split between roofs
        of different heights and at narrow necks first (:mod:`swarmsearch.planning.
        outlines`, docs/buildings.md); ``"rectangle-foliage"``, ``"split-foliage"``
        (default): the same, with the blobs the laser saw through (several echoes a
        beam: tree crowns) dropped (docs/vegetation.md). The default since issue 14:
        never worse than the paper's on recall, far better where buildings stand close
        (docs/real-towns.md); on McKenna with exact navigation both give the same
        buildings in 119 of the 120 paper-table1 runs (docs/buildings.md).
    loop : {"rectangle", "outline", "cover"}
        What a search flies: ``"rectangle"`` (default), the paper's loop round the
        fitted rectangle; ``"outline"``, the building's outline grown by the stand-off,
        with inner passes where it is wide (a building received over the radio carries
        no outline: its rectangle is flown); ``"cover"``, the shortest path found that
        comes within :attr:`cover_radius_m` of every point of the building (rectangle
        and outline), often one point beside or over it
        (:func:`~swarmsearch.planning.search_path.cover_waypoints`; docs/strategies.md
        "A search that covers").
    cover_margin_m : float
        What a cover keeps in hand against the detection's error (a wall a cell out,
        a navigation offset), metres: one of the paper's 10 ft cells by default.
    approach : {"loop", "mapping"}
        How fast SEARCH flies to the first waypoint of its path: ``"loop"`` (default,
        the paper's), at the loop speed like the rest; ``"mapping"``, at the mapping
        speed (the cap is for the loop's corners, and the flight to the path has none;
        the last waypoint is braked into either way).
    straights : {"loop", "mapping"}
        How fast the path is flown between its corners: ``"loop"`` (default, the
        paper's), at the loop speed all round; ``"mapping"``, up to the mapping speed
        on the straights, braked to the loop speed before each right-angle corner (a
        gentler turn allows more, a reversal the loop speed) at the guidance's braking
        deceleration (:mod:`swarmsearch.planning.loop_speed`). A city block's 100 m
        sides are then flown at the mapping speed; a house's 20 m sides barely gain.
    outline : {"regular", "cells"}
        How each detection's outline is drawn (:func:`~swarmsearch.planning.outlines.
        blob_outline`): ``"regular"`` (default), fitted to the blob's wall direction;
        ``"cells"``, the moved-in cells' polygon simplified at half a cell.
    split_step_m : float
        The split method's roof step: neighbouring cells further apart in height are
        on different roofs, metres.
    split_neck_cells : int
        The split method's neck test depth: bridges up to twice this many cells wide
        are cut (0: no neck test).
    split_min_part_cells : int
        The split method's smallest part, cells; smaller parts rejoin a neighbour.
    max_place_m2 : float
        Largest hiding place, m^2: a detection whose search area is larger is searched
        as strips along its length of about this area, each a place of its own that
        another aircraft may claim (:func:`~swarmsearch.planning.place_pieces.
        split_places`; a city block of touching buildings is otherwise one aircraft's
        search while the team waits). 0 (default): off, the paper's one place a
        building. Else at least the square of :attr:`surrender_radius_m`. It pays with
        the cover (``loop = "cover"``, whose strips are whole numbers of its passes);
        round strips the paper's loop flies a perimeter each (two aircraft, a 110 m x
        36 m block in three strips: the mission ends at 281 s against 255 s whole). A
        building searched early (``--search-while-mapping``) is matched to the list by
        its centre, so its strips are searched again. Measured: docs/city.md, "Claims
        given up, and large places in strips".
    yield_claims : bool
        Whether an aircraft in SEARCH gives its place up to a teammate that claimed the
        same place and wins it (:func:`~swarmsearch.planning.sequencing.claim_lost`:
        nearer its centre by more than 10 m, else the lower id), and chooses again.
        The paper's rule checks claims only when choosing, so two aircraft that chose
        the same place in the same moment (the building list arriving at once) both
        search all of it; on the real kilometre that was up to 1000 aircraft-s of a
        mission's search (docs/city.md, the same section). False (default): the
        paper's.
    tail_first : bool
        Whether the greedy rule starts the team's tail first: while an open place's
        search would take at least the team's share of the search time left, the
        nearest such place is chosen before any nearer one, unless a busy teammate
        would start it sooner (:func:`~swarmsearch.planning.sequencing.tail_places`,
        :func:`~swarmsearch.planning.sequencing.select_next`; longest processing
        time first where it matters). The paper's nearest-first order starts a city's
        largest block late, and one aircraft then searches it while the rest loiter
        (docs/city.md, "The largest block first"). False (default): the paper's.
        The allocated rule ignores it (its objective weighs loop times itself). Use it
        with ``guidance.give_way_m``: a changed order can leave an aircraft waiting in
        the paper's hover in a searcher's path.
    """

    threshold_m: float = THRESHOLD_HEIGHT_M
    min_cells: int = 2
    wall_offset_cells: float = 0.5
    standoff_m: float = 5.0
    waypoint_spacing_m: float = 10.0
    waypoint_radius_m: float = 4.0
    loop_speed_mps: float = 4.0
    waypoint_timeout_s: float = 30.0
    surrender_radius_m: float = 15.0
    claim_timeout_s: float = 30.0
    detection: str = "split-foliage"
    loop: str = "rectangle"
    cover_margin_m: float = MAP_RESOLUTION_M
    approach: str = "loop"
    straights: str = "loop"
    outline: str = DEFAULT_OUTLINE
    split_step_m: float = DEFAULT_STEP_M
    split_neck_cells: int = DEFAULT_NECK_CELLS
    split_min_part_cells: int = DEFAULT_MIN_PART_CELLS
    max_place_m2: float = 0.0
    yield_claims: bool = False
    tail_first: bool = False

    def __post_init__(self) -> None:
        positive(self, "threshold_m", "waypoint_spacing_m", "waypoint_radius_m",
                 "surrender_radius_m", "claim_timeout_s")  # fmt: skip
        nonnegative(self, "standoff_m", "cover_margin_m")
        v = self.wall_offset_cells
        if not (isinstance(v, int | float) and math.isfinite(v) and 0 <= v < 2):
            fail(self, "wall_offset_cells", "a number in [0, 2)", v)
        whole(self, "min_cells", minimum=1)
        one_of(self, "detection", DETECTION_METHODS)
        one_of(self, "loop", LOOP_SHAPES)
        one_of(self, "approach", APPROACH_SPEEDS)
        one_of(self, "straights", STRAIGHT_SPEEDS)
        one_of(self, "outline", OUTLINE_METHODS)
        positive(self, "split_step_m")
        whole(self, "split_neck_cells")
        whole(self, "split_min_part_cells", minimum=1)
        nonnegative(self, "max_place_m2")
        flag(self, "yield_claims", "tail_first")
        if 0 < self.max_place_m2 < self.surrender_radius_m**2:
            fail(
                self,
                "max_place_m2",
                f"0 (off) or at least surrender_radius_m^2 = {self.surrender_radius_m**2:g} m^2",
                self.max_place_m2,
            )
        if self.loop == "cover" and not self.cover_radius_m > 1.0:
            fail(
                self,
                "cover_margin_m",
                f"at most surrender_radius_m - waypoint_radius_m - 1 = "
                f"{self.surrender_radius_m - self.waypoint_radius_m - 1.0:g} m for a cover",
                self.cover_margin_m,
            )

    @property
    def cover_radius_m(self) -> float:
        """How close a cover path comes to every point of a building, m: the surrender
        radius, less the waypoint radius (a waypoint counts as reached that far off)
        and :attr:`cover_margin_m`."""
        return self.surrender_radius_m - self.waypoint_radius_m - self.cover_margin_m


@dataclass(frozen=True)
class EarlySearchParams:
    """Searching while mapping (``--search-while-mapping``; issue 15 item 3).

    Off by default: the paper's strict phase order, MAP for the whole area, then the
    building list, then SEARCH. On, an aircraft still mapping may fly the perimeter loop
    of a building it has already mapped completely (the rule:
    :mod:`swarmsearch.agent.early_search`, docs/strategies.md "Searching while mapping").

    Attributes
    ----------
    enabled : bool
        Whether an aircraft may search before the building list exists.
    margin_cells : int
        A blob is complete when every cell within this many cells of it (8-neighbour,
        the blob included) is observed in the own map: no unknown cell can still grow
        it, so its detection now is its detection in the final map (>= 1).
    max_detour_m : float
        The loop's first waypoint must be within this distance of the aircraft, m.
    max_share : float
        The trip's time (to the loop at the mapping speed, round it at the loop speed)
        must be at most this share of the remaining mapping time the aircraft expects
        (:meth:`~swarmsearch.agent.early_search.EarlySearch.consider`): near the end
        of mapping the list, and the team's own ordered search, are close; a long
        loop then only delays them. 1 is the break-even when the loop delays the end
        of mapping by all of its time; 2 (default) because the estimate promises the
        end too soon (its tail is slower: measured on mckenna, 15 s predicted at 93 %
        where 27 s were left) and a teammate keeps mapping meanwhile.
    match_m : float
        An early search and a building of the final list are the same building when
        the early centre lies in the listed rectangle (grown by half a cell) and the
        two centres are within this distance, m (default two 10 ft cells; an early
        centre heard over the radio is the centre of its cell, within 0.71 cell).
    check_period_s : float
        How often the own map is checked for complete blobs while mapping, s.
    rate_window_s : float
        The remaining mapping time is the unobserved share over the rate the observed
        share grew at in this last window, s (the mapping slows down at its end: a
        rate over the whole mapping would promise the end too soon).
    min_coverage : float
        No early search before this share of the area is observed (the remaining-time
        estimate needs a mapping rate to go by).
    """

    enabled: bool = False
    margin_cells: int = 1
    max_detour_m: float = 40.0
    max_share: float = 2.0
    match_m: float = 6.096
    check_period_s: float = 2.0
    rate_window_s: float = 20.0
    min_coverage: float = 0.05

    def __post_init__(self) -> None:
        flag(self, "enabled")
        whole(self, "margin_cells", minimum=1)
        positive(self, "max_detour_m", "max_share", "match_m", "check_period_s",
                 "rate_window_s")  # fmt: skip
        share(self, "min_coverage")


def search_path(building, params: SearchParams, start_xy) -> NDArray[np.float64]:
    """The waypoints (K, 2), metres, that SEARCH flies for ``building`` (a
    :class:`~swarmsearch.planning.buildings.DetectedBuilding`) from ``start_xy`` (2,),
    by ``params.loop``: the perimeter loop, the outline's, or a cover."""
    return loop_waypoints(
        building,
        shape=params.loop,
        start_xy=start_xy,
        standoff_m=params.standoff_m,
        spacing_m=params.waypoint_spacing_m,
        coverage_radius_m=params.surrender_radius_m,
        cover_radius_m=params.cover_radius_m,
    )
