"""Searching while mapping (``--search-while-mapping``; issue 15 item 3).

The paper's order is strict: the whole area is mapped, one aircraft detects the
buildings and sends the list, then the team searches. With this option an aircraft
still mapping may leave MAP for SEARCH to fly the perimeter loop of a building it has
already mapped completely, and come back to MAP when the loop is done (or to CORRAL
if the fugitive gives himself up). Each aircraft decides alone, from its own map and
the messages it heard.

The rule (checked every ``check_period_s`` while mapping, before the list exists)
-------------------------------------------------------------------------------
A blob of the own map's threshold image is searched early when

1. **complete**: every cell within ``margin_cells`` of it is observed (no unknown
   cell adjacent, none at the map's edge), so no later observation can grow it and
   its rectangle now is its rectangle in the final list;
2. **its centre lies in the search area**, and it is **not already searched early**
   (by this aircraft or one heard from) nor **claimed early** by another aircraft
   (a fresh claim, younger than ``claim_timeout_s``): both within ``match_m``;
3. **near**: the loop's first waypoint within ``max_detour_m``; and
4. **short against the mapping left**: the trip, ``T = d / v + L`` (``d`` to the
   loop at the mapping speed ``v``, ``L`` the loop's length at the loop speed),
   is at most ``max_share`` times the remaining mapping time the aircraft expects,
   ``R = (1 - c) / (dc/dt)``: ``c`` the observed share of the area in its merged
   map (at least ``min_coverage``), ``dc/dt`` its growth over the last
   ``rate_window_s`` of the own mapping clock (the time in early searches left out).

Among the blobs that pass, the shortest trip goes first. Why this lowers the
expected find time: every one of the ``N`` places is equally likely (the paper's
prior). Searched now, place ``b`` is found at ``T`` instead of ``R + W_b`` (``W_b``
its wait in the search phase, about ``k_b`` loops of mean ``T_avg`` for the ``k_b``
places this aircraft would search before it); the loop is flown once either way, so
only the ``k_b`` places before it are delayed, by at most ``T`` (the end of mapping
moves by at most the trip). The expected find time changes by at most
``(T - R - k_b * (T_avg - T)) / N``: it falls when ``T < R`` for a loop no longer
than the mean, which is rule 4 with ``max_share = 1``; the default 2 allows for the
estimate's optimism at the mapping's slow end and for teammates that keep mapping
(the end moves by less than ``T``). Smith's rule says the same: a job with a
positive chance of finding him per second (a searchable place) goes before one with
none (more mapping) unless it delays the jobs that need the mapping by more than it
gains; rule 3 keeps the detour small.

Identity across aircraft
------------------------
Building ids are agreed only when the list exists, so an early search is named by
the search area's grid (a mission input every aircraft shares): ``EARLY_ID_BASE +``
the area-grid flat index of the blob's centre cell. Claims (``SearchClaim``) and
results (``SearchResult``) carry that id in the building field: no new message
type. Two aircraft claiming the same building early before hearing each other: the
lower id keeps it, the other goes back to MAP at the next plan after hearing it.
When the list arrives (received or detected), each early search is matched to the
listed building whose rectangle (grown by half a cell) holds its centre, nearest
centre first within ``match_m``: that building counts as searched, and the aircraft
that flew it repeats the result under the list's id (for those who missed the
early one). A result heard after the list is matched at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from swarmsearch.agent.mission import Change, Context
from swarmsearch.agent.modes import Mode
from swarmsearch.agent.search import search_path
from swarmsearch.agent.search_loop import SearchLoop
from swarmsearch.comms.messages import SearchResult
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning.buildings import DetectedBuilding, detect_buildings, threshold_mask
from swarmsearch.planning.ground import estimate_ground
from swarmsearch.planning.search_path import path_length_m
from swarmsearch.planning.sequencing import OtherAircraft
from swarmsearch.vehicles.state import Command, State

__all__ = [
    "EARLY_ID_BASE",
    "EarlyRecord",
    "EarlySearch",
    "complete_blobs",
    "early_centre",
    "early_id",
    "matches",
]

EARLY_ID_BASE = 32768
"""Building ids from here on name an early search by its centre cell (list ids are
0, 1, ...; the wire's building id is a uint16 whose 65535 means none)."""

_MAX_EARLY = 65534 - EARLY_ID_BASE


def early_id(area: GridSpec, xy: NDArray[np.float64]) -> int | None:
    """The early id of a building centred at ``xy`` (2,) m; None outside the area or
    when the area grid has more cells than the id range holds."""
    r, c = area.world_to_cell(np.asarray(xy, dtype=float))
    r, c = int(r), int(c)
    if not (0 <= r < area.rows and 0 <= c < area.cols):
        return None
    k = r * area.cols + c
    return EARLY_ID_BASE + k if k <= _MAX_EARLY else None


def early_centre(area: GridSpec, building_id: int) -> NDArray[np.float64] | None:
    """The centre (2,) m of an early id's cell; None for a list id."""
    k = building_id - EARLY_ID_BASE
    if k < 0:
        return None
    return area.cell_to_world(k // area.cols, k % area.cols)


def complete_blobs(
    height: NDArray[np.float64],
    observed: NDArray[np.bool_],
    ground: NDArray[np.float64],
    *,
    threshold_m: float,
    margin_cells: int,
) -> NDArray[np.bool_]:
    """The cells of the threshold image's blobs that are complete, shape (R, C).

    A blob (8-neighbour) is complete when no cell within ``margin_cells`` of it is
    unobserved; cells beyond the map's edge count as unobserved.

    >>> h = np.zeros((6, 8)); h[2:4, 1:3] = 9.0; h[2:4, 5:7] = 9.0
    >>> seen = np.ones((6, 8), bool); seen[1, 7] = False  # next to the east blob
    >>> int(complete_blobs(h, seen, np.zeros((6, 8)), threshold_m=3.0, margin_cells=1).sum())
    4
    """
    blobs = threshold_mask(height, ground, threshold_m=threshold_m, observed=observed)
    labels, n = ndimage.label(blobs, structure=np.ones((3, 3), dtype=bool))
    if n == 0:
        return blobs
    unknown = np.pad(~observed, margin_cells, constant_values=True)
    near = ndimage.binary_dilation(unknown, np.ones((3, 3), bool), iterations=margin_cells)
    near = near[margin_cells:-margin_cells, margin_cells:-margin_cells]
    touched = np.zeros(n + 1, dtype=bool)
    touched[np.unique(labels[near & blobs])] = True
    return blobs & ~touched[labels]


def _inside(b: DetectedBuilding, xy: NDArray[np.float64], grow_m: float) -> bool:
    d = np.asarray(xy, dtype=float) - b.center_xy
    ch, sh = math.cos(b.heading_rad), math.sin(b.heading_rad)
    u, w = d[0] * ch + d[1] * sh, -d[0] * sh + d[1] * ch
    return abs(u) <= 0.5 * b.length_m + grow_m and abs(w) <= 0.5 * b.width_m + grow_m


def matches(
    buildings: list[DetectedBuilding], xy: NDArray[np.float64], *, match_m: float, cell_m: float
) -> int | None:
    """The id of the listed building an early search centred at ``xy`` (2,) m was of:
    its rectangle grown by half a cell holds ``xy``, centres within ``match_m``, the
    nearest such; None if none."""
    best, best_d = None, math.inf
    for b in buildings:
        d = math.dist(b.center_xy, xy)
        if d <= match_m and d < best_d and _inside(b, xy, 0.5 * cell_m):
            best, best_d = b.id, d
    return best


@dataclass
class EarlyRecord:
    """One early search, own or heard of.

    Attributes
    ----------
    early_id : int
    center_xy : ndarray of shape (2,)
        The building's centre, m (own: the detection's; heard: the id's cell centre).
    t : float
        When it was searched, s.
    by : int
        The aircraft that searched it.
    matched : int or None
        The listed building it was matched to, once the list is known.
    """

    early_id: int
    center_xy: NDArray[np.float64]
    t: float
    by: int
    matched: int | None = None


class EarlySearch:
    """The early-search rule, its claims, and the matching of its records to the list.

    Parameters
    ----------
    ctx : Context
        The agent's parts.
    area_grid : GridSpec
        The search area's grid (the early ids' frame).

    Attributes
    ----------
    records : dict of int to EarlyRecord
        Every early search known, own and heard of, by early id.
    active : EarlyRecord or None
        The own early search being flown (SEARCH), not yet in ``records``.
    log : list of dict
        The own early searches as the result reports them.
    """

    def __init__(self, ctx: Context, area_grid: GridSpec) -> None:
        self.ctx = ctx
        self.area = area_grid
        self.params = ctx.config.early_search
        self.records: dict[int, EarlyRecord] = {}
        self.active: EarlyRecord | None = None
        self.log: list[dict] = []
        self._next_check = -math.inf
        self._coverage: list[tuple[float, float]] = [(0.0, 0.0)]  # (mapping clock s, share)
        self._searching_s = 0.0  # time spent in early searches so far, s

    # -- the rule ----------------------------------------------------------------------
    def consider(self, t: float, est: State) -> Change | None:
        """Leave MAP for an early search now? (at most every ``check_period_s``)."""
        ctx, p = self.ctx, self.params
        if ctx.mission.buildings is not None or t < self._next_check:
            return None
        self._next_check = t + p.check_period_s
        c = float(ctx.height_map.observed[ctx.area].mean())
        remaining_s = self._remaining(t, c)
        if c < p.min_coverage or c >= 1.0:
            return None
        best = None
        for b, path, trip_s in self._candidates(t, est):
            if trip_s <= p.max_share * remaining_s and (best is None or trip_s < best[2]):
                best = (b, path, trip_s)
        if best is None:
            return None
        b, path, trip_s = best
        eid = early_id(self.area, b.center_xy)
        assert eid is not None
        s = ctx.config.search
        ctx.mission.loop = SearchLoop(path, t, s, ctx.counters)
        ctx.mission.claim = eid
        self.active = EarlyRecord(eid, np.array(b.center_xy, dtype=float), t, ctx.own_id)
        x, y = b.center_xy
        return Change(
            Mode.SEARCH,
            f"searching early at ({x:.1f}, {y:.1f}) m: mapped completely, trip {trip_s:.0f} s "
            f"against {remaining_s:.0f} s of mapping left",
        )

    def _remaining(self, t: float, c: float) -> float:
        """The mapping time left the aircraft expects at ``t``, s: the unobserved share
        ``1 - c`` over the rate the observed share grew at in the last
        ``rate_window_s`` of the own mapping (the time in early searches left out;
        the whole mapping so far until that long has passed; inf when it did not
        grow)."""
        w = self.params.rate_window_s
        t = t - self._searching_s  # the own mapping clock
        hist = self._coverage
        hist.append((t, c))
        while len(hist) > 2 and hist[1][0] <= t - w:
            hist.pop(0)
        t0, c0 = hist[0]
        if t <= t0 or c <= c0:
            return math.inf if t > t0 else 0.0
        return (1.0 - c) * (t - t0) / (c - c0)

    def _candidates(self, t: float, est: State):
        """(building, loop path (K, 2), trip s) of every complete, free blob near enough."""
        ctx, p, s = self.ctx, self.params, self.ctx.config.search
        hm = ctx.height_map
        ground = estimate_ground(hm.height, hm.observed, ctx.map_grid)
        done = complete_blobs(
            hm.height, hm.observed, ground, threshold_m=s.threshold_m, margin_cells=p.margin_cells
        )
        if not done.any():
            return
        # Only the complete blobs (and their observed margins) are detected: the
        # detection of each is then what the final map's will be.
        keep = ndimage.binary_dilation(done, np.ones((3, 3), bool), iterations=p.margin_cells)
        found = detect_buildings(
            hm.height,
            ctx.map_grid,
            ground=ground,
            observed=hm.observed & keep,
            threshold_m=s.threshold_m,
            min_cells=s.min_cells,
            wall_offset_cells=s.wall_offset_cells,
            method=s.detection.removesuffix("-foliage"),
            step_m=s.split_step_m,
            neck_cells=s.split_neck_cells,
            min_part_cells=s.split_min_part_cells,
            # (only a loop that follows the outline needs the fitted one: a few ms a
            # building, at every check)
            outline=s.outline if s.loop == "outline" else "cells",
        )
        taken = [r.center_xy for r in self.records.values()] + self._claimed(t)
        v = ctx.config.speed_mps
        loop_v = min(v, s.loop_speed_mps)
        xy = est.position[:2]
        for b in found:
            if early_id(self.area, b.center_xy) is None:
                continue  # centre outside the search area: not a hiding place
            if any(math.dist(b.center_xy, o) <= p.match_m for o in taken):
                continue
            path = search_path(b, s, xy)
            d = math.dist(xy, path[0])
            if d > p.max_detour_m:
                continue
            loop_m = path_length_m(path)
            yield b, path, d / v + loop_m / loop_v

    def _claimed(self, t: float) -> list[NDArray[np.float64]]:
        """Centres (2,) m of the early claims other aircraft hold at ``t`` (fresh reports)."""
        out = []
        timeout = self.ctx.config.search.claim_timeout_s
        for o in self.ctx.team.sequencing_view().values():
            if o.claim is None or o.claim < EARLY_ID_BASE or t - o.report_t > timeout:
                continue
            centre = early_centre(self.area, o.claim)
            if centre is not None:
                out.append(centre)
        return out

    # -- flying it ---------------------------------------------------------------------
    def plan_search(self, t: float, est: State) -> Change | None:
        """SEARCH on an early loop: back to MAP when it is done, or when a lower-id
        aircraft claims the same building."""
        ctx, mission, rec = self.ctx, self.ctx.mission, self.active
        assert rec is not None
        x, y = rec.center_xy
        contact = ctx.team.in_contact(t, timeout_s=ctx.config.contact_timeout_s)
        if all(j > ctx.own_id for j in contact):
            # The list comes first: a teammate waiting for it from this aircraft (the
            # lowest id in contact detects) ends the early loop.
            waiting = [s.aircraft_id for s in ctx.team if s.mode == "FIND_BLDGS"]
            if any(j in contact for j in waiting):
                self._end(t)
                return Change(
                    Mode.MAP, f"early search at ({x:.1f}, {y:.1f}) m ended: aircraft "
                    f"{min(waiting)} waits for the building list"
                )  # fmt: skip
        for o in ctx.team.sequencing_view().values():
            if o.aircraft_id > ctx.own_id or o.claim is None or o.claim < EARLY_ID_BASE:
                continue
            if t - o.report_t > ctx.config.search.claim_timeout_s:
                continue
            centre = early_centre(self.area, o.claim)
            if centre is not None and math.dist(centre, rec.center_xy) <= self.params.match_m:
                self._end(t)
                return Change(
                    Mode.MAP, f"early search at ({x:.1f}, {y:.1f}) m left to aircraft "
                    f"{o.aircraft_id}"
                )  # fmt: skip
        if mission.loop is None or not mission.loop.done(est.position[:2], t):
            return None
        started = rec.t
        self._end(t)
        rec.t = t
        self.records[rec.early_id] = rec
        self.log.append(
            {"start_t": started, "t": t, "center_xy": [float(x), float(y)], "id": rec.early_id}
        )
        ctx.link.queue_result(t, SearchResult(ctx.own_id, 0, t, rec.early_id, False, None))
        return Change(Mode.MAP, f"early search at ({x:.1f}, {y:.1f}) m done")

    def _end(self, t: float) -> None:
        """The own early loop is over (done or given up): back to mapping."""
        assert self.active is not None
        self._searching_s += t - self.active.t
        self.active = None
        self.ctx.mission.claim = self.ctx.mission.loop = None

    # -- matching to the list ----------------------------------------------------------
    def heard(self, t: float, m: SearchResult) -> bool:
        """Take an early result another aircraft sent; False for a list id's result."""
        centre = early_centre(self.area, m.building_id)
        if centre is None:
            return False
        if m.building_id not in self.records:
            self.records[m.building_id] = EarlyRecord(m.building_id, centre, m.t, m.sender)
            self.match(t)
        return True

    def _listed(self, xy: NDArray[np.float64]) -> int | None:
        """The id of the listed building an early search centred at ``xy`` was of
        (:func:`matches`); the list must be known."""
        return matches(
            self.ctx.mission.buildings, xy, match_m=self.params.match_m,
            cell_m=self.ctx.map_grid.resolution,
        )  # fmt: skip

    def listed_claims(self, view: dict[int, OtherAircraft]) -> dict[int, OtherAircraft]:
        """The team ``view`` with each early claim named by the list: the listed building
        its centre matches (as :meth:`match` matches results), or no claim when none
        does. So an aircraft choosing from the list leaves a building another is
        searching early to it, as it does a building claimed under its list id."""
        buildings = self.ctx.mission.buildings
        if buildings is None:
            return view
        out = {}
        for i, o in view.items():
            centre = None if o.claim is None else early_centre(self.area, o.claim)
            if centre is not None:
                o = replace(o, claim=self._listed(centre))
            out[i] = o
        return out

    def match(self, t: float) -> None:
        """Mark the listed buildings searched early as searched (once the list is known)."""
        ctx, mission = self.ctx, self.ctx.mission
        if mission.buildings is None:
            return
        for rec in self.records.values():
            if rec.matched is not None:
                continue
            b = self._listed(rec.center_xy)
            if b is None:
                rec.matched = -1  # no listed building: nothing to mark
                continue
            rec.matched = b
            mission.note_searched(b, rec.t)
            if rec.by == ctx.own_id:
                ctx.link.queue_result(t, SearchResult(ctx.own_id, 0, t, b, False, None))
                for entry in self.log:
                    if entry["id"] == rec.early_id:
                        entry["matched"] = b


class _EarlyWrapper:
    """A mode's behaviour with the early-search rule beside it: the subclass's
    :meth:`plan` weaves the two; the commands are the inner behaviour's."""

    def __init__(self, inner, early: EarlySearch) -> None:
        self.inner, self.early = inner, early

    def command(self, t: float, est: State, altitude_z: float) -> Command:
        return self.inner.command(t, est, altitude_z)


class EarlyMap(_EarlyWrapper):
    """MAP with searching while mapping: the mapping planner first (its end wins),
    then the early-search rule."""

    def plan(self, t: float, est: State) -> Change | None:
        change = self.inner.plan(t, est)
        if change is not None:
            return change
        return self.early.consider(t, est)


class EarlySearchMode(_EarlyWrapper):
    """SEARCH that flies an early loop when one is active, else the paper's SEARCH."""

    def plan(self, t: float, est: State) -> Change | None:
        if self.early.active is not None:
            return self.early.plan_search(t, est)
        return self.inner.plan(t, est)


class EarlyFind(_EarlyWrapper):
    """FIND_BLDGS that matches the early searches to the list once it is known."""

    def plan(self, t: float, est: State) -> Change | None:
        change = self.inner.plan(t, est)
        self.early.match(t)
        return change
