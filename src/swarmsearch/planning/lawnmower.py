"""A boustrophedon (lawnmower) sweep split between aircraft, a mapping baseline.

The obvious way to map a rectangle with ``N`` aircraft: cut it into ``N`` strips,
give each aircraft one, and sweep each strip in parallel lanes one swath apart,
turning at the ends (Choset's boustrophedon decomposition reduces to this on an
obstacle-free rectangle; at the mapping altitude the aircraft flies over the
buildings). The strips and lanes are
:mod:`~swarmsearch.planning.strips`; this module drives them with aimpoints, as the
paper's planner does:

- :class:`LawnmowerPlanner`: the stateful sweep. The aimpoint is the next point of
  the current lane ahead of its *front* (how far the lane has been swept), so the
  forward sensor views it; when the lane ends, the next lane starts from its end
  nearer the aircraft (the boustrophedon turn). When the strip is swept, the
  aircraft helps elsewhere: the paper's planner, tuned to go to the nearest
  unobserved region, takes over for good, with its bounded retries and end rule.

The sensor looks ``view_range_m`` ahead, so an aircraft that has just finished a
lane is beside, not behind, the next lane's start. It does not fly a loop outside
the area to come round behind it; it turns towards the start and views it from
where it is, which swings it round behind the front as the front moves on. What a
turn misses at a lane's end is left to the help phase.

Nothing here reads the world or the simulator.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.paper import MAP_RESOLUTION_M, PLAN_RATE_HZ, SEPARATION_M
from swarmsearch.planning.aimpoint import AimpointParams
from swarmsearch.planning.base import (
    EndCheck,
    MappingPlan,
    PlanInputs,
    Planner,
    as_floats,
    check_shared,
    make_plan,
    shared_fields,
    team_position,
)
from swarmsearch.planning.strips import strip_cells, strip_lanes
from swarmsearch.planning.voronoi_planner import MappingPlanner
from swarmsearch.validate import nonnegative, positive

__all__ = ["LawnmowerParams", "LawnmowerPlanner"]


@dataclass(frozen=True)
class LawnmowerParams:
    """Tuning of the lawnmower sweep and of its help phase.

    Attributes
    ----------
    lane_spacing_m : float
        Largest distance between neighbouring lanes' centre lines, m (> 0). No
        default: it is the sensor's effective swath, which only the caller knows
        (:func:`~swarmsearch.planning.strategies.make_mapping_planner` passes its
        ``swath_m``).
    view_range_m : float
        Horizontal distance ahead at which the sensor sees the ground, m (>= 0), as
        :attr:`AimpointParams.view_range_m`.
    lookahead_m : float
        How far beyond a lane's front the aimpoint leads, m (>= 0). The aircraft
        flies to a stand-off ``view_range_m`` short of the aimpoint, so this is
        how far ahead of the aircraft its goal stays. Default 40 m: guidance
        brakes for a goal at 0.8 x 1.524 m/s^2 (Table 1), from the paper's top
        speed 30 ft/s = 9.144 m/s over 34.3 m, so a goal farther than that keeps
        the aircraft at speed along a lane between 1 Hz plans.
    give_up_s : float
        A lane on which the aircraft made no progress for this long is left to the
        help phase, s (> 0). Progress is the front moving on by a cell, one more
        cell of the lane observed, or the aircraft a cell closer to its stand-off
        than ever. Default 45 s, as the paper planner.
    help_distance_weight : float
        ``distance_weight`` of the help phase's planner (>= 0): metres of node value
        one metre of flight costs. Default 2.0, strongly "nearest region first".
    heading_weight_m_per_rad, set_aside_s, set_aside_radius_m, max_attempts, early_return,
    avoid_radius_m
        The help phase's planner's, as in :class:`AimpointParams` (defaults the same).
    min_node_value_m : float
        The end rule's depth, m (> 0), as :attr:`AimpointParams.min_node_value_m`.
    coverage_goal : float
        Mapping ends once this fraction of the area is observed, in (0, 1].
    replan_interval_s : float
        Shortest interval between plans, s (> 0). Default 1 s (Table 1: <= 1 Hz).
    """

    lane_spacing_m: float
    view_range_m: float = 45.0
    lookahead_m: float = 40.0
    give_up_s: float = 45.0
    help_distance_weight: float = 2.0
    heading_weight_m_per_rad: float = 2.0
    set_aside_s: float = 120.0
    set_aside_radius_m: float = 4 * MAP_RESOLUTION_M
    max_attempts: int = 3
    early_return: bool = True
    avoid_radius_m: float = SEPARATION_M
    min_node_value_m: float = 2 * MAP_RESOLUTION_M
    coverage_goal: float = 1.0
    replan_interval_s: float = 1.0 / PLAN_RATE_HZ

    def __post_init__(self) -> None:
        positive(self, "lane_spacing_m")
        check_shared(self)
        own = ("lookahead_m", "help_distance_weight", "heading_weight_m_per_rad")
        nonnegative(self, *own)
        as_floats(self, "lane_spacing_m", *own)

    @classmethod
    def from_aimpoint(
        cls, params: AimpointParams, *, lane_spacing_m: float, **overrides: float
    ) -> LawnmowerParams:
        """The fields every strategy shares taken from the paper planner's parameters.

        >>> p = LawnmowerParams.from_aimpoint(AimpointParams(give_up_s=20.0), lane_spacing_m=30.0)
        >>> p.lane_spacing_m, p.give_up_s
        (30.0, 20.0)
        """
        shared = shared_fields(params, "heading_weight_m_per_rad")
        return cls(lane_spacing_m=lane_spacing_m, **{**shared, **overrides})

    def help_params(self) -> AimpointParams:
        """The help phase's :class:`AimpointParams`."""
        return AimpointParams(
            **shared_fields(self, "heading_weight_m_per_rad"),
            distance_weight=self.help_distance_weight,
        )


@dataclass
class _LaneState:
    # The sweep of one lane once started: its direction and front, and the
    # low-water marks behind the give-up rule (each restart lowers one by a cell).
    start_xy: NDArray[np.float64]
    unit: NDArray[np.float64]  # along the lane, in the sweep direction
    length_m: float
    cells_progress_m: NDArray[np.float64]  # along-track cell centres, sweep order
    front_m: float = 0.0
    best_front_m: float = 0.0
    low_unobserved: int = 0
    best_travel_m: float = math.inf
    stalled_s: float = 0.0
    aim: NDArray[np.float64] | None = None


class LawnmowerPlanner(Planner):
    """The own-ship lawnmower: sweep the own strip lane by lane, then help elsewhere.

    Rules, in the order :meth:`plan` applies them:

    1. *End.* Done when no unobserved region holds a Voronoi node of value >=
       ``min_node_value_m`` ("complete") or the observed fraction reaches
       ``coverage_goal`` ("coverage"): the paper planner's rule.
    2. *Lane order.* At the first plan the aircraft starts at the corner of its
       strip nearest to it: the outer lane nearer to it first, then lane by lane
       across the strip. Each lane, when it starts, is swept from its end nearer
       the aircraft, which alternates the direction (the boustrophedon). A lane
       whose cells are all observed already (shared by another aircraft) is
       skipped.
    3. *Front and aimpoint.* A lane's front is how far along it has been swept: it
       moves on past observed cells (the first along-track position with an
       unobserved cell in the band's cross-section is the front), and with the
       point ``view_range_m`` ahead of the nose while that point is in the band
       near the front (so a blind spot the sensor passes over does not stop the
       sweep), and by a cell whenever that point is on the front (it has looked
       there: what is still unobserved there this pass cannot see, such as the
       edges of a band wider than the sensor's footprint). An aircraft behind the
       front (by at least half a view range, and within a view range of the
       band) aims ``lookahead_m`` beyond the front, so it flies along the lane at
       speed with its sensor on the front; any other aircraft aims at the front
       itself and views it from where it is (after a turn, or on the way in),
       which drags it round behind the front as the front moves on.
    4. *Give-up.* A lane without progress (its front a cell further, one more of
       its cells observed, or the aircraft a cell closer to its stand-off than
       ever) for ``give_up_s`` is left for the help phase. Each restart lowers a
       bounded low-water mark by a cell, so every lane ends in bounded time.
    5. *Help.* When no lane of the strip is left, a
       :class:`~swarmsearch.planning.voronoi_planner.MappingPlanner` with
       :meth:`LawnmowerParams.help_params` plans from then on: nearest unobserved
       region first, other aircraft's announced aimpoints avoided, bounded
       set-aside and abandon, the same end rule. Announced aimpoints are not
       needed in the strip phase: strips are disjoint.

    Parameters
    ----------
    area_grid : GridSpec
        The search area's grid; the ``observed`` masks passed to :meth:`plan` cover it.
    params : LawnmowerParams
    aircraft_index, n_aircraft : int, keyword-only
        This aircraft's strip, ``0 <= aircraft_index < n_aircraft``.

    Examples
    --------
    Two aircraft over the paper's area with a 30 m swath: aircraft 1 starts on the
    southern lane of the northern strip, at its end nearer to it (the east end).

    >>> grid = GridSpec((0.0, 0.0), 3.048, (53, 48))
    >>> planner = LawnmowerPlanner(grid, LawnmowerParams(lane_spacing_m=30.0),
    ...                            aircraft_index=1, n_aircraft=2)
    >>> planner.strip
    (slice(27, 53, None), slice(0, 48, None))
    >>> plan = planner.plan(0.0, np.zeros(grid.shape, bool), (200.0, 60.0), 0.0)
    >>> plan.reason, plan.aimpoint_xy.round(1).tolist()
    ('mapping: lane 1 of 3 in strip 2 of 2', [104.8, 96.0])
    """

    def __init__(
        self,
        area_grid: GridSpec,
        params: LawnmowerParams,
        *,
        aircraft_index: int,
        n_aircraft: int,
    ) -> None:
        super().__init__(area_grid, params, LawnmowerParams)
        self.aircraft_index, self.n_aircraft = team_position(aircraft_index, n_aircraft)
        self.strip = strip_cells(area_grid, n_strips=self.n_aircraft, index=self.aircraft_index)
        self.lanes = strip_lanes(area_grid, self.strip, lane_spacing_m=params.lane_spacing_m)
        self._status = ["todo"] * len(self.lanes)
        self._order: list[int] | None = None
        self._active: int | None = None
        self._state: dict[int, _LaneState] = {}
        self._helper = self._help_planner(area_grid, params)
        self._helping = False

    def _help_planner(self, area_grid: GridSpec, params: LawnmowerParams) -> MappingPlanner:
        """The planner of the help phase, built once at construction (after the strip).

        The lawnmower's is the aimpoint planner with :meth:`LawnmowerParams.help_params`;
        a subclass returns another (the sweep's partition planner)."""
        return MappingPlanner(area_grid, params.help_params())

    # -- read-only views -------------------------------------------------------
    @property
    def phase(self) -> str:
        """The phase: "lanes" while sweeping the own strip, "help" afterwards."""
        return "help" if self._helping else "lanes"

    @property
    def current_attempts(self) -> int:
        """Set-asides of the current target's place before (0 while sweeping lanes)."""
        return self._helper.current_attempts if self._helping else 0

    def abandon_set_aside(self, unviewable: Callable[[NDArray[np.float64]], bool]) -> int:
        """:meth:`MappingPlanner.abandon_set_aside` in the help phase; lanes are not
        places (a lane that cannot be flown is left for the help phase)."""
        return self._helper.abandon_set_aside(unviewable) if self._helping else 0

    @property
    def lane_status(self) -> tuple[str, ...]:
        """Per lane: "todo", "active", "swept", "skipped" (observed already) or "left"."""
        return tuple(self._status)

    @property
    def lane_order(self) -> tuple[int, ...]:
        """The order the lanes are swept in (empty before the first plan)."""
        return () if self._order is None else tuple(self._order)

    # -- helpers ---------------------------------------------------------------
    def _unobserved_profile(self, lane: int, mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
        """Per along-track cell (grid order): whether its cross-section has an unobserved cell."""
        block = ~mask[self.lanes[lane].cells]
        return block.any(axis=0) if self.lanes[lane].along == "x" else block.any(axis=1)

    def _order_from(self, position: NDArray[np.float64]) -> list[int]:
        n = len(self.lanes)
        if n == 0:
            return []

        def nearest_end(i: int) -> float:
            return float(np.min(np.hypot(*(self.lanes[i].endpoints_xy(self.grid) - position).T)))

        ascending = nearest_end(0) <= nearest_end(n - 1)
        return list(range(n)) if ascending else list(range(n - 1, -1, -1))

    def _start_lane(self, lane: int, position: NDArray[np.float64]) -> _LaneState:
        ends = self.lanes[lane].endpoints_xy(self.grid)
        d = np.hypot(*(ends - position).T)
        first, last = (ends[0], ends[1]) if d[0] <= d[1] else (ends[1], ends[0])
        length = float(np.hypot(*(last - first)))
        unit = (last - first) / length if length > 0 else np.array([1.0, 0.0])
        lane_obj = self.lanes[lane]
        idx = np.arange(*lane_obj.span)
        mid = np.full(idx.shape, 0.5 * (lane_obj.band[0] + lane_obj.band[1] - 1))
        centres = (
            self.grid.cell_to_world(mid, idx)
            if lane_obj.along == "x"
            else self.grid.cell_to_world(idx, mid)
        )
        progress = (centres - first) @ unit
        return _LaneState(start_xy=first, unit=unit, length_m=length, cells_progress_m=progress)

    def _next_lane(self, mask: NDArray[np.bool_], position: NDArray[np.float64]) -> int | None:
        assert self._order is not None
        for i in self._order:
            if self._status[i] != "todo":
                continue
            if not self._unobserved_profile(i, mask).any():
                self._status[i] = "skipped"
                continue
            self._status[i] = "active"
            self._state[i] = self._start_lane(i, position)
            return i
        return None

    def _sweep(
        self,
        lane: int,
        mask: NDArray[np.bool_],
        position: NDArray[np.float64],
        heading: float,
        dt: float,
        fresh: bool,
    ) -> NDArray[np.float64] | None:
        """Rules 3-4 on the active lane: its aimpoint, or None when it is swept or left."""
        prm = self.params
        st = self._state[lane]
        res = self.grid.resolution
        half_width = 0.5 * self.lanes[lane].width_m(self.grid)
        normal = np.array([-st.unit[1], st.unit[0]])
        open_ = self._unobserved_profile(lane, mask)  # grid order; progress is in st order
        # The front moves with the sensor's point while it is in the band near the front.
        nose = position + prm.view_range_m * np.array([math.cos(heading), math.sin(heading)])
        nose_along = float((nose - st.start_xy) @ st.unit)
        nose_cross = abs(float((nose - st.start_xy) @ normal))
        front = self._front(st, open_)
        if front is not None and nose_cross <= half_width + res:
            if front - 0.5 * prm.view_range_m <= nose_along <= front + prm.lookahead_m:
                st.front_m = max(st.front_m, nose_along)
            if abs(nose_along - front) <= res:
                # The sensor is on the front: what is still unobserved there is as
                # seen as this pass can see it, so the front moves on by a cell.
                st.front_m = max(st.front_m, front + res)
            front = self._front(st, open_)
        if front is None:
            return None
        front_xy = st.start_xy + front * st.unit
        along = float((position - st.start_xy) @ st.unit)
        cross = abs(float((position - st.start_xy) @ normal))
        behind = along <= front - 0.5 * prm.view_range_m and cross <= half_width + prm.view_range_m
        if behind:
            aim = st.start_xy + min(front + prm.lookahead_m, st.length_m) * st.unit
        else:
            aim = front_xy
        # Give-up: progress is a new low-water mark of a bounded quantity, by a cell.
        unobserved = int(np.count_nonzero(open_))
        travel = abs(float(np.hypot(*(aim - position))) - prm.view_range_m)
        if fresh:
            st.best_front_m, st.low_unobserved, st.best_travel_m = front, unobserved, travel
        else:
            progressed = False
            if front >= st.best_front_m + res:
                st.best_front_m, progressed = front, True
            if unobserved < st.low_unobserved:
                st.low_unobserved, progressed = unobserved, True
            if travel <= st.best_travel_m - res:
                st.best_travel_m, progressed = travel, True
            st.stalled_s = 0.0 if progressed else st.stalled_s + dt
            if st.stalled_s >= prm.give_up_s:
                self._status[lane] = "left"
                return None
        st.aim = aim
        return aim

    @staticmethod
    def _front(st: _LaneState, open_: NDArray[np.bool_]) -> float | None:
        # The first along-track cell, in sweep order, at or past the front with an
        # unobserved cell in its cross-section; None when there is none.
        ahead = open_ & (st.cells_progress_m >= st.front_m - 1e-9)
        if not ahead.any():
            return None
        return float(np.min(st.cells_progress_m[ahead]))

    # -- the choice -----------------------------------------------------------------
    def _choose(self, query: PlanInputs, dt: float, end: EndCheck) -> MappingPlan:
        """Rules 1-5 (the class docstring) on one checked call, ``dt`` s after the last.

        In the strip phase the plan's ``nodes_xy`` are the current aimpoint followed by
        the near ends of the lanes still to sweep, in order; ``node_values_m`` the
        length of each lane still unobserved, m; ``scores`` 0, -1, -2, ... (the
        order); ``set_aside_xy`` the last aimpoints of lanes left to the help phase.
        In the help phase the plan is the help planner's.
        """
        if self._helping:
            return self._help(query, end)
        if self._order is None:
            self._order = self._order_from(query.position)
        aim = None
        if end.reason is None:
            aim = self._lane_aim(query, dt)
            if aim is None:
                self._helping = True
                return self._help(query, end)
        return self._strip_plan(query.mask, query.position, end, aim)

    def _lane_aim(self, query: PlanInputs, dt: float) -> NDArray[np.float64] | None:
        """Rules 2-4: the active lane's aimpoint, starting lanes as they end; None when
        no lane of the strip is left."""
        fresh = False
        while True:
            if self._active is None:
                self._active = self._next_lane(query.mask, query.position)
                fresh = True
                if self._active is None:
                    return None
            aim = self._sweep(self._active, query.mask, query.position, query.heading, dt, fresh)
            if aim is not None:
                return aim
            if self._status[self._active] == "active":
                self._status[self._active] = "swept"
            self._active = None

    def _strip_plan(
        self,
        mask: NDArray[np.bool_],
        position: NDArray[np.float64],
        end: EndCheck,
        aim: NDArray[np.float64] | None,
    ) -> MappingPlan:
        """The strip phase's record: the current aimpoint, then where the remaining
        lanes begin (see :meth:`_choose`)."""
        assert self._order is not None
        rest = [i for i in self._order if self._status[i] == "todo"]
        nodes = [] if aim is None else [aim]
        values = []
        if self._active is not None and aim is not None:
            values.append(np.count_nonzero(self._unobserved_profile(self._active, mask)))
        for i in rest:
            ends = self.lanes[i].endpoints_xy(self.grid)
            nodes.append(ends[np.argmin(np.hypot(*(ends - position).T))])
            values.append(np.count_nonzero(self._unobserved_profile(i, mask)))
        nodes_xy = np.array(nodes, dtype=float).reshape(-1, 2)
        values_m = np.array(values, dtype=float) * self.grid.resolution
        left = [
            self._state[i].aim
            for i in self._order
            if self._status[i] == "left" and self._state[i].aim is not None
        ]
        if end.reason is not None:
            reason, done, scores = end.reason, True, np.full(nodes_xy.shape[0], -np.inf)
        else:
            assert self._active is not None
            pos = self._order.index(self._active) + 1
            reason = (
                f"mapping: lane {pos} of {len(self.lanes)} in strip "
                f"{self.aircraft_index + 1} of {self.n_aircraft}"
            )
            done, scores = False, -np.arange(nodes_xy.shape[0], dtype=float)
        return make_plan(
            aim,
            done,
            reason,
            distance=end.distance,
            nodes_xy=nodes_xy,
            node_values_m=values_m,
            scores=scores,
            set_aside_xy=np.array(left, dtype=float).reshape(-1, 2),
            abandoned_xy=np.zeros((0, 2)),
            coverage=end.coverage,
        )

    def _help(self, query: PlanInputs, end: EndCheck) -> MappingPlan:
        """Rule 5: the help planner's plan (on its own clock), its "mapping" relabelled."""
        plan = self._helper.plan_checked(query, end)
        if plan.reason == "mapping":
            return dataclasses.replace(
                plan, reason="mapping: strip swept; helping at the nearest unobserved region"
            )
        return plan
