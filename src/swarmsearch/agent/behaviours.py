"""One handler per mode of the paper's Fig. 1: what the mode does at a plan tick, and how
it steers.

Every handler has the same two calls::

    change = handler.plan(t, estimate)                  # a Change (target, reason) or None
    command = handler.command(t, estimate, altitude_z)  # guidance for this mode

and works on the agent's parts (:class:`Context`): the configuration, the own map, the
picture of the other aircraft, the link, the counters and the :class:`Mission` record
that the search modes share. The agent owns the mode and applies the changes; the
handlers decide them. The transitions and their reasons (``result.json`` records them)::

    MAP         --"mapping complete: <planner's reason>"--> FIND_BLDGS
    FIND_BLDGS  --"<n> hiding places received from aircraft <j>"--> SELECT_NEXT
                --"<n> hiding places detected[ (no list from aircraft <j> within <s> s)]"-->
                  SELECT_NEXT, or LOITER with "no hiding places ..."
    SELECT_NEXT --"searching building <b>"--> SEARCH
                --"all <n> hiding places searched, fugitive not found"--> LOITER
                (with a moving fugitive: the likeliest places are opened again instead,
                :mod:`swarmsearch.agent.belief`, and the choice goes on)
    SEARCH      --"building <b> searched"--> SELECT_NEXT
    any mode    --"fugitive sighted at (x, y) m" or
                  "aircraft <j> found the fugitive at (x, y) m"--> CORRAL   (Corral.interrupt)
    CORRAL, LOITER: terminal
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from swarmsearch.agent.belief import BeliefParams, places_to_reopen
from swarmsearch.agent.mission import Change, Context, Mission
from swarmsearch.agent.modes import Mode
from swarmsearch.agent.search import search_path
from swarmsearch.agent.search_loop import SearchLoop
from swarmsearch.comms.messages import BuildingList, BuildingRecord, SearchResult
from swarmsearch.planning.aimpoint import MappingPlan
from swarmsearch.planning.allocation import (
    TIME_LIMIT,
    Allocation,
    loop_time_s,
    select_allocated,
)
from swarmsearch.planning.buildings import (
    DETECTION_METHODS,
    DetectedBuilding,
    adopt_outlines,
    detect_buildings,
)
from swarmsearch.planning.ground import estimate_ground
from swarmsearch.planning.guidance import PassThrough, approach_velocity, orbit_velocity
from swarmsearch.planning.place_pieces import split_places
from swarmsearch.planning.search_path import cover_band_m, path_length_m
from swarmsearch.planning.sequencing import claim_lost, legitimate_claims, select_next
from swarmsearch.planning.strategies import MappingStrategy, TeamAwareStrategy
from swarmsearch.planning.viewpoint import Viewpoint, choose_viewpoint
from swarmsearch.vehicles.state import Command, State

__all__ = [
    "BeliefParams",
    "Change",
    "Context",
    "Corral",
    "FindBuildings",
    "Loiter",
    "MapArea",
    "Mission",
    "Search",
    "SelectNext",
    "from_record",
]


class MapArea:
    """MAP: fly to the mapping planner's aimpoints until the planner says done.

    Attributes
    ----------
    aimpoint : ndarray of shape (2,) or None
        The place to look at, m (announced to the others).
    viewpoint : Viewpoint or None
        Where to stand to see it over the own map.
    last_plan : MappingPlan or None
        The planner's latest answer (the recorder draws it).
    """

    def __init__(self, ctx: Context, planner: MappingStrategy) -> None:
        self.ctx = ctx
        self.planner = planner
        self.aimpoint: NDArray[np.float64] | None = None
        self.viewpoint: Viewpoint | None = None
        self.last_plan: MappingPlan | None = None
        g = ctx.config.guidance
        # The pass guidance keeps its phase per goal; the paper's needs no state.
        self.passing = (
            PassThrough(g, ctx.config.aimpoint.set_aside_radius_m) if g.mapping == "pass" else None
        )

    def plan(self, t: float, est: State) -> Change | None:
        # The strategy's own rate limit (its ``due``: ``aimpoint.replan_interval_s`` for
        # the built-ins, 1 s by default, the same as the FSM's period): not due, the
        # aircraft keeps flying to the aimpoint it has.
        if not self.planner.due(t):
            return None
        ctx, cfg = self.ctx, self.ctx.config
        # Aimpoints announced by aircraft still mapping are avoided (see MappingPlanner).
        avoid = ctx.team.mapping_aimpoints(t, timeout_s=cfg.contact_timeout_s)
        # A place set aside whose aimpoint no stand-off can see, even taken as bare
        # ground, would only come back to fail again: it is given up at once (a
        # courtyard inside a block, a yard between tall walls), not after every attempt.
        ctx.counters.places_found_unviewable += self.planner.abandon_set_aside(
            lambda aim: not self.view(aim, est, cfg.ground_reference_m).clear
        )
        if isinstance(self.planner, TeamAwareStrategy):
            self.planner.see_team(ctx.team.mapping_positions(t, timeout_s=cfg.contact_timeout_s))
        observed = ctx.height_map.observed[ctx.area]
        plan = self.planner.plan(t, observed, est.position[:2], est.yaw, avoid_xy=avoid)
        self.last_plan = plan
        if plan.done:
            self.aimpoint = self.viewpoint = None
            return Change(Mode.FIND_BLDGS, f"mapping complete: {plan.reason}")
        self.aimpoint = plan.aimpoint_xy
        self.viewpoint = None
        if self.aimpoint is not None:
            # Where to stand: the nearest stand-off with a clear line of sight over the
            # own map (recomputed with each plan, at <= 1 Hz). A place that failed once
            # is aimed at as bare ground: a hole in a roof, first taken for roof, may
            # be a courtyard.
            retry = self.planner.current_attempts > 0
            self.viewpoint = self.view(
                self.aimpoint,
                est,
                cfg.ground_reference_m if retry else None,
                pocket=cfg.guidance.viewpoint == "coverage",
            )
        return None

    def view(
        self, aim: NDArray[np.float64], est: State, target_z: float | None, *, pocket: bool = False
    ) -> Viewpoint:
        """The stand-off from which ``aim`` (2,) m is seen over the own map (``pocket``:
        the one that sees nearly the most of the unobserved cells round it)."""
        cfg = self.ctx.config
        return choose_viewpoint(
            aim,
            est.position[:2],
            est.yaw,
            grid=self.ctx.map_grid,
            surface=self.ctx.height_map.height,
            # In the map's frame (the same as the estimate's unless nav-aware).
            sensor_z_m=cfg.mapping_altitude_z + self.ctx.mission.map_frame_z,
            ground_m=cfg.ground_reference_m + self.ctx.mission.map_frame_z,
            view_range_m=cfg.aimpoint.view_range_m,
            target_z_m=target_z,
            observed=self.ctx.height_map.observed if pocket else None,
            pocket_radius_m=cfg.guidance.pocket_radius_m,
        )

    def command(self, t: float, est: State, altitude_z: float) -> Command:
        if self.viewpoint is None:
            return self.ctx.hover(altitude_z)
        g = self.ctx.config.guidance
        if self.passing is not None and self.aimpoint is not None:
            v = self.passing.velocity(
                t,
                est.position[:2],
                est.velocity[:2],
                self.viewpoint.xy,
                self.aimpoint,
                self.ctx.config.speed_mps,
            )
        else:
            v = approach_velocity(
                est.position[:2],
                self.viewpoint.xy,
                self.ctx.config.speed_mps,
                braking_accel_mps2=g.braking_accel_mps2,
                arrive_radius_m=g.arrive_radius_m,
            )
        return Command(v, altitude_z, self.viewpoint.yaw_rad)


class FindBuildings:
    """FIND_BLDGS: take the lowest-id aircraft's building list, or detect them here.

    The lowest-id aircraft in contact runs the detection and sends the list; the others
    wait for it, up to ``building_list_timeout_s``, then detect themselves (a lost
    aircraft does not stall the team).
    """

    def __init__(self, ctx: Context) -> None:
        self.ctx = ctx
        self.received: BuildingList | None = None
        self.since: float | None = None

    def offer(self, m: BuildingList) -> None:
        """A building list heard from another aircraft (the first one counts)."""
        if self.received is None:
            self.received = m

    def plan(self, t: float, est: State) -> Change | None:
        ctx, cfg, mission = self.ctx, self.ctx.config, self.ctx.mission
        if self.since is None:
            self.since = t
        if self.received is not None:
            m = self.received
            mission.buildings = [from_record(r, ctx.map_grid.cell_area) for r in m.buildings]
            if cfg.search.loop == "outline":
                # The radio carries rectangles: the outlines come from the own map (cut
                # into the same places, so a piece takes its own piece's outline).
                own = self.places(self.detect())
                mission.by_method = {}
                mission.buildings = adopt_outlines(mission.buildings, own)
            mission.detected_at = t
            return self._after(f"received from aircraft {m.sender}")
        contact = ctx.team.in_contact(t, timeout_s=cfg.contact_timeout_s)
        leader = min([ctx.own_id, *contact])
        waited = t - self.since
        if leader != ctx.own_id and waited < cfg.building_list_timeout_s:
            return None  # the detecting aircraft's list is on its way
        mission.detections = self.detect()
        mission.buildings = self.places(mission.detections)
        mission.detected_at = t
        mission.detected_self = True
        records = tuple(
            BuildingRecord(
                b.id,
                (float(b.center_xy[0]), float(b.center_xy[1])),
                b.length_m,
                b.width_m,
                b.heading_rad,
                b.height_m,
            )
            for b in mission.buildings
        )
        if contact:
            link = ctx.link
            link.queue_result(t, BuildingList(ctx.own_id, link.seq(), t, records))
        timeout = cfg.building_list_timeout_s
        why = (
            ""
            if leader == ctx.own_id
            else f" (no list from aircraft {leader} within {timeout:g} s)"
        )
        return self._after("detected", why)

    def detect(self) -> list[DetectedBuilding]:
        """Hiding places in the own map whose centre lies in the search area."""
        ctx, s = self.ctx, self.ctx.config.search
        hm = ctx.height_map
        ground = estimate_ground(hm.height, hm.observed, ctx.map_grid)
        lo, hi = np.asarray(ctx.config.area_min), np.asarray(ctx.config.area_max)
        # Every method on the same map (a few ms each): the chosen one gives the hiding
        # places, the others are kept for the result's comparison.
        e = ctx.echoes
        echoes = None if e is None or not e.any else (e.first, e.multi)
        outlines: dict = {}  # the methods mostly find the same blobs: draw each once
        for method in DETECTION_METHODS:
            found = detect_buildings(
                hm.height,
                ctx.map_grid,
                ground=ground,
                observed=hm.observed,
                threshold_m=s.threshold_m,
                min_cells=s.min_cells,
                wall_offset_cells=s.wall_offset_cells,
                method=method,
                step_m=s.split_step_m,
                neck_cells=s.split_neck_cells,
                min_part_cells=s.split_min_part_cells,
                echoes=echoes,
                outline=s.outline,
                outline_memo=outlines,
            )
            # Only blobs whose centre lies in the search area are hiding places of this
            # mission; the map reaches beyond the area.
            ctx.mission.by_method[method] = [
                b for b in found if np.all(b.center_xy >= lo) and np.all(b.center_xy <= hi)
            ]
        return ctx.mission.by_method[s.detection]

    def places(self, detected: list[DetectedBuilding]) -> list[DetectedBuilding]:
        """The hiding places of a detection: large ones cut into pieces when
        ``search.max_place_m2`` is set (:func:`~swarmsearch.planning.place_pieces.
        split_places`), else the detection itself."""
        s = self.ctx.config.search
        if s.max_place_m2 <= 0:
            return detected
        # A cover's strips are whole numbers of its passes, so cutting adds none.
        band = cover_band_m(s.cover_radius_m) if s.loop == "cover" else None
        return split_places(detected, max_area_m2=s.max_place_m2, band_m=band)

    def _after(self, how: str, why: str = "") -> Change:
        n = len(self.ctx.mission.buildings or ())
        if n == 0:
            return Change(Mode.LOITER, f"no hiding places {how}{why}")
        return Change(Mode.SELECT_NEXT, f"{n} hiding places {how}{why}")

    def command(self, t: float, est: State, altitude_z: float) -> Command:
        return self.ctx.wait(t, est, altitude_z)


SearchChooser = Callable[[float, list[DetectedBuilding], set[int]], int | None]
"""A choice of the next place from outside: ``(t, hiding places, searched) -> id``."""


class ClaimNamer(Protocol):
    """What renames a team view's claims into list ids
    (:class:`~swarmsearch.agent.early_search.EarlySearch`)."""

    def listed_claims(self, view: dict) -> dict: ...


class SelectNext:
    """SELECT_NEXT: the paper's greedy-with-exceptions choice of the next place.

    Attributes
    ----------
    chooser : SearchChooser or None
        A choice from outside (a harness's: the RL environment's): ``chooser(t,
        buildings, searched)`` names a place id, or None for the own rule. A place
        that is unknown, searched, or legitimately claimed by another aircraft is not
        taken: the own rule chooses instead (the claim rule still holds).
    allocation : Allocation or None
        With ``config.search_rule == "allocated"``: the team's allocation of the open
        places computed at the last plan (the own choice is the first of its own
        route); None with the greedy rule.
    claim_namer : ClaimNamer or None
        Renames the team view's claims into list ids before the choice (searching
        while mapping: the :class:`~swarmsearch.agent.early_search.EarlySearch`, whose
        ``listed_claims`` names an early claim by the listed building it is of); None:
        as heard. An object, not its bound method: the agent is pickled whole at the
        end of a flight (``swarmsearch fly``), and the world's unpickler refuses the
        ``getattr`` a bound method pickles as.
    """

    def __init__(self, ctx: Context) -> None:
        self.ctx = ctx
        self.claim_namer: ClaimNamer | None = None
        self.chooser: SearchChooser | None = None
        self.allocation: Allocation | None = None
        self._loops: tuple[object, dict[int, float]] | None = None  # (buildings, loop s)
        self._empty_since: float | None = None  # own route empty while places are open
        self._deferred_since: float | None = None  # waiting with an unclaimed place open

    def plan(self, t: float, est: State) -> Change | None:
        ctx, mission, s = self.ctx, self.ctx.mission, self.ctx.config.search
        assert mission.buildings is not None
        places = {b.id: b.center_xy for b in mission.buildings}
        if mission.searched >= set(places) and mission.belief is not None:
            # He may have moved into a searched place since: open the likeliest again.
            again = places_to_reopen(t, places, mission.searched_at, mission.belief)
            for b in again:
                mission.reopened_at[b] = t
            mission.searched -= again
            mission.reopens += len(again)
        if mission.searched >= set(places):
            return Change(
                Mode.LOITER, f"all {len(places)} hiding places searched, fugitive not found"
            )
        view = ctx.team.sequencing_view()
        if self.claim_namer is not None:
            view = self.claim_namer.listed_claims(view)
        choice = None
        if self.chooser is not None:
            wanted = self.chooser(t, list(mission.buildings), set(mission.searched))
            held = legitimate_claims(
                ctx.own_id, est.position[:2], places, view, t=t, claim_timeout_s=s.claim_timeout_s
            )
            if wanted in places and wanted not in mission.searched and wanted not in held:
                choice = wanted
        if choice is None and ctx.config.search_rule == "allocated":
            choice = self._allocated(t, est, places, view)
        if choice is None:
            choice = self._greedy(t, est, places, view)
        if (choice is None or choice == _WAIT) and self._deferred_long(t, est, places, view):
            choice = self._greedy(t, est, places, view, defer_to_free=False)
        if choice is None or choice == _WAIT:
            return None  # every open place is someone else's for now: wait and re-check
        self._empty_since = None  # (a stall ends with a choice, whichever rule made it)
        self._deferred_since = None
        b = next(b for b in mission.buildings if b.id == choice)
        path = search_path(b, s, est.position[:2])
        mission.loop = SearchLoop(path, t, s, ctx.counters)
        mission.claim = choice
        mission.search_order.append(choice)
        return Change(Mode.SEARCH, f"searching building {choice}")

    def _greedy(
        self, t: float, est: State, places: dict, view: dict, *, defer_to_free: bool = True
    ) -> int | None:
        """The paper's greedy-with-exceptions choice (:func:`select_next`)."""
        ctx, s = self.ctx, self.ctx.config.search
        speed = min(ctx.config.speed_mps, s.loop_speed_mps)
        return select_next(
            ctx.own_id,
            est.position[:2],
            places,
            ctx.mission.searched,
            view,
            t=t,
            claim_timeout_s=s.claim_timeout_s,
            service_s=self._loop_times(speed) if s.tail_first else None,
            speed_mps=ctx.config.speed_mps if s.approach == "mapping" else speed,
            defer_to_free=defer_to_free,
        )

    def _deferred_long(self, t: float, est: State, places: dict, view: dict) -> bool:
        """Whether the own-ship has waited ``search.claim_timeout_s`` while an open place
        no claim holds was left to others (a free teammate by exception 2, or the
        allocation's wait before its own stall): the deferral lapses.

        Left to itself, the rule's exception 2 waits for a teammate it predicts will
        take the place; when the two pictures differ (the place's result reached the
        teammate but not the own-ship: at 50 % frame loss, one receiver in eight misses
        all three sends) the teammate never does, and the team waits for ever. A
        deferral is then treated as the claim it stands for, and lapses as a silent
        claim does. With the pictures agreeing, the teammate claims within a plan
        update or two, far inside the timeout: the paper's rule is unchanged there.
        """
        s, mission = self.ctx.config.search, self.ctx.mission
        held = legitimate_claims(
            self.ctx.own_id, est.position[:2], places, view, t=t, claim_timeout_s=s.claim_timeout_s
        )
        if not set(places) - mission.searched - set(held):
            self._deferred_since = None  # every open place is claimed: a real wait
            return False
        if self._deferred_since is None:
            self._deferred_since = t
        return t - self._deferred_since >= s.claim_timeout_s

    def _allocated(self, t: float, est: State, places: dict, view: dict) -> int | None:
        """The allocated rule's choice; None to fall back to the greedy rule below.

        Falls back when the solver gave no answer, or when the own route has stayed
        empty for ``allocation.stall_s`` while places are open (the team's inputs
        disagree and no one takes them). Otherwise an empty own route means waiting:
        a sentinel -1 that :meth:`plan` reads as "no place now".
        """
        ctx, mission, cfg = self.ctx, self.ctx.mission, self.ctx.config
        speed = min(cfg.speed_mps, cfg.search.loop_speed_mps)
        own_xy = est.position[:2]
        last = ctx.link.last_state
        if cfg.allocation.own_as_reported and last is not None:
            own_xy = np.asarray(last.position[:2], dtype=float)
        choice, self.allocation = select_allocated(
            ctx.own_id,
            own_xy,
            places,
            mission.searched,
            view,
            self._loop_times(speed),
            t=t,
            claim_timeout_s=cfg.search.claim_timeout_s,
            speed_mps=speed,
            params=cfg.allocation,
        )
        if self.allocation is not None:
            ctx.counters.allocation_solves += 1
            if self.allocation.status == TIME_LIMIT:
                ctx.counters.allocation_time_limited += 1
                self.allocation = None
                return None  # no routes: the greedy rule decides
        if choice is not None or self.allocation is None:
            self._empty_since = None
            return choice
        if self._empty_since is None:
            self._empty_since = t
        if t - self._empty_since >= cfg.allocation.stall_s:
            return None  # stalled: the greedy rule decides
        return _WAIT

    def _loop_times(self, speed_mps: float) -> dict[int, float]:
        """Each known place's search time (its loop or cover at ``speed_mps``), s
        (computed once per building list)."""
        buildings = self.ctx.mission.buildings
        if (
            self._loops is None
            or self._loops[0] is not buildings
            or len(self._loops[1]) != len(buildings or ())
        ):
            s = self.ctx.config.search
            if s.loop == "rectangle":
                times = {
                    b.id: loop_time_s(
                        b.center_xy,
                        b.length_m,
                        b.width_m,
                        b.heading_rad,
                        speed_mps=speed_mps,
                        standoff_m=s.standoff_m,
                        spacing_m=s.waypoint_spacing_m,
                        coverage_radius_m=s.surrender_radius_m,
                    )
                    for b in buildings or ()
                }
            else:
                # The path flown, from afar (the approach is the leg's distance; a
                # cover's length depends on the side it starts from, a loop's not).
                times = {
                    b.id: path_length_m(search_path(b, s, b.center_xy + _AFAR)) / speed_mps
                    for b in buildings or ()
                }
            self._loops = (buildings, times)
        return self._loops[1]

    def command(self, t: float, est: State, altitude_z: float) -> Command:
        return self.ctx.wait(t, est, altitude_z)


_WAIT = -1
"""The allocated rule's "the others take every open place sooner: wait" (not a place id)."""
_AFAR = np.array([1e3, 0.0])
"""Where a search path's length is measured from, relative to the building, m."""


class Search:
    """SEARCH: fly the claimed place's perimeter loop; report it searched at the end."""

    def __init__(self, ctx: Context) -> None:
        self.ctx = ctx

    def plan(self, t: float, est: State) -> Change | None:
        ctx, mission = self.ctx, self.ctx.mission
        if ctx.config.search.yield_claims and mission.claim is not None:
            lost = self._lost(t, est)
            if lost is not None:
                return lost
        if mission.loop is None or not mission.loop.done(est.position[:2], t):
            return None
        done = mission.claim
        assert done is not None
        mission.note_searched(done, t)
        ctx.link.queue_result(t, SearchResult(ctx.own_id, 0, t, done, False, None))
        mission.claim, mission.loop = None, None
        return Change(Mode.SELECT_NEXT, f"building {done} searched")

    def _lost(self, t: float, est: State) -> Change | None:
        """Give the claimed place up to a teammate that wins it (``search.yield_claims``)."""
        ctx, mission = self.ctx, self.ctx.mission
        assert mission.buildings is not None and mission.claim is not None
        winner = claim_lost(
            ctx.own_id,
            est.position[:2],
            mission.claim,
            {b.id: b.center_xy for b in mission.buildings},
            ctx.team.sequencing_view(),
            t=t,
            claim_timeout_s=ctx.config.search.claim_timeout_s,
        )
        if winner is None:
            return None
        place = mission.claim
        mission.claim, mission.loop = None, None
        return Change(Mode.SELECT_NEXT, f"building {place} left to aircraft {winner}")

    def command(self, t: float, est: State, altitude_z: float) -> Command:
        loop = self.ctx.mission.loop
        if loop is None:
            return self.ctx.hover(altitude_z)
        cfg = self.ctx.config
        speed = min(cfg.speed_mps, cfg.search.loop_speed_mps)
        if cfg.search.approach == "mapping" and loop.waypoint == 0:
            speed = cfg.speed_mps  # the straight flight to the path: no corner to slow for
        v = loop.velocity(
            t,
            est.position[:2],
            speed,
            braking_accel_mps2=cfg.guidance.braking_accel_mps2,
            straight_mps=cfg.speed_mps if cfg.search.straights == "mapping" else None,
            response_time_s=cfg.guidance.response_time_s,
        )
        return Command(v, altitude_z, None)


class Corral:
    """CORRAL: hold over the fugitive; entered from any mode once he is sighted.

    With a moving fugitive (``mission.belief`` set) it follows the latest sighting and,
    once he is out of sight, holds over the building he was heading for (:meth:`follow`).
    """

    def __init__(self, ctx: Context) -> None:
        self.ctx = ctx

    def interrupt(self, t: float) -> Change | None:
        """The change to CORRAL once a sighting is known (the own one is told to the team)."""
        ctx, mission = self.ctx, self.ctx.mission
        if mission.sighting is None:
            return None
        x, y = mission.sighting.position[:2]
        if mission.found_by_other is None:
            # Tell the team; the result names the building being searched (the
            # sighting may come near another one: he is where the sighting says).
            b = (
                mission.claim
                if mission.claim is not None
                else next(iter(mission.search_order[-1:]), 0)
            )
            pos = tuple(float(v) for v in mission.sighting.position)
            ctx.link.announce_found(t, SearchResult(ctx.own_id, 0, t, b, True, pos))
            why = f"fugitive sighted at ({x:.1f}, {y:.1f}) m"
        else:
            why = f"aircraft {mission.found_by_other} found the fugitive at ({x:.1f}, {y:.1f}) m"
        mission.claim = None
        return Change(Mode.CORRAL, why)

    def plan(self, t: float, est: State) -> Change | None:
        return None  # terminal

    def command(self, t: float, est: State, altitude_z: float) -> Command:
        mission, cfg = self.ctx.mission, self.ctx.config
        if mission.sighting is None:
            return self.ctx.hover(altitude_z)
        p = est.position[:2]
        goal = mission.sighting.position[:2]
        if mission.belief is not None:
            goal = self.follow(t, goal)
        if mission.found_by_other is not None:
            # Support: hold on the own side of him, 1.5 separations out, so the
            # team surrounds him instead of queueing for the same spot.
            d = p - goal
            n = math.hypot(d[0], d[1])
            if n > 1e-6:
                goal = goal + d * (1.5 * cfg.separation_m / n)
        g = cfg.guidance
        v = approach_velocity(
            p,
            goal,
            cfg.speed_mps,
            braking_accel_mps2=g.braking_accel_mps2,
            arrive_radius_m=g.arrive_radius_m,
        )
        return Command(v, altitude_z, None)

    def follow(self, t: float, last_xy: NDArray[np.float64]) -> NDArray[np.float64]:
        """Where to hold over a fugitive who moves (``mission.belief`` set), m.

        While the sightings keep coming (the latest younger than ``LOST_AFTER_S``) over
        the latest; once they stop he has gone under a roof: over the centre of the
        known hiding place nearest to where he was heading (the latest sighting moved
        on by his speed from the two latest, for the time since, at most
        ``AHEAD_MAX_M``), if one is within ``AHEAD_MAX_M`` of that point.
        """
        mission = self.ctx.mission
        last, prev = mission.sighting, mission.previous_sighting
        assert last is not None
        age = t - last.t
        if age <= LOST_AFTER_S or not mission.buildings:
            return last_xy
        ahead = np.array(last_xy, dtype=float)
        if prev is not None and last.t > prev.t:
            v = (last.position[:2] - prev.position[:2]) / (last.t - prev.t)
            step = v * age
            n = math.hypot(step[0], step[1])
            if n > AHEAD_MAX_M:
                step *= AHEAD_MAX_M / n
            ahead = ahead + step
        centres = np.array([b.center_xy for b in mission.buildings])
        d = np.hypot(*(centres - ahead).T)
        k = int(np.argmin(d))
        return centres[k] if d[k] <= AHEAD_MAX_M else last_xy


LOST_AFTER_S = 2.5
"""A moving fugitive not seen for this long (s; sightings come once a second while he
is seen) has gone under a roof: CORRAL holds over the building he was heading for."""

AHEAD_MAX_M = 20.0
"""How far ahead of his last sighting CORRAL looks for the building he went into, m."""


class Loiter:
    """LOITER: orbit the search area's centre counterclockwise (nothing left to do),
    giving way first to a busy teammate nearby when ``guidance.give_way_m`` is set."""

    def __init__(self, ctx: Context) -> None:
        self.ctx = ctx
        cfg = ctx.config
        self.center = 0.5 * (np.asarray(cfg.area_min) + np.asarray(cfg.area_max))

    def plan(self, t: float, est: State) -> Change | None:
        return None  # terminal

    def command(self, t: float, est: State, altitude_z: float) -> Command:
        cfg = self.ctx.config
        g = cfg.guidance
        # With give-way on, a teammate still searching nearby comes first: at heavy
        # frame loss an aircraft can reach LOITER while another searches (8 aircraft,
        # 50 % loss, seed 6: one held 280 s on one place by the orbiting team).
        away = self.ctx.give_way(t, est)
        if away is not None and away.any():
            return Command(away, altitude_z, None)
        v = orbit_velocity(
            est.position[:2], self.center, g.loiter_radius_m, min(cfg.speed_mps, g.loiter_speed_mps)
        )
        return Command(v, altitude_z, None)


def from_record(r: BuildingRecord, cell_area_m2: float) -> DetectedBuilding:
    """A received building as a :class:`DetectedBuilding`.

    The radio carries the rectangle, not the blob, so ``area_m2`` and ``cell_count``
    are the rectangle's (moved in by the wall offset, hence smaller than the sender's
    blob area); nothing decides by them, they are reported."""
    area = r.length_m * r.width_m
    return DetectedBuilding(
        id=r.building_id,
        center_xy=np.array(r.center_xy, dtype=float),
        length_m=r.length_m,
        width_m=r.width_m,
        heading_rad=r.heading_rad,
        height_m=r.height_m,
        area_m2=area,
        cell_count=max(1, round(area / cell_area_m2)),
        max_height_m=r.height_m,
    )
