"""Allocated search: the open hiding places shared out among the team, each with an order.

Beside the paper's greedy-with-exceptions rule (:mod:`swarmsearch.planning.sequencing`),
an aircraft in SELECT_NEXT may take the first place of its own route in an
*allocation*: every open place (unsearched, not legitimately claimed by another
aircraft) given to exactly one aircraft of the team, each aircraft's places in the
order it should search them. The allocation is a multi-vehicle open-path routing
problem solved with OR-Tools' routing solver:

- **vehicles**: the own aircraft at its estimated position, and every other aircraft
  of the search phase (mode SELECT_NEXT or SEARCH) whose last state report is younger
  than :attr:`AllocationParams.presume_lost_s`. One that holds a legitimate claim
  starts at its claimed place when it is expected to finish that loop (its distance
  to the place plus half the loop, at the loop speed: how far round it is is not
  reported). An aircraft silent for longer is presumed lost and left out, so the
  places it would have searched are shared among the rest (its claim lapses after
  ``SearchParams.claim_timeout_s``, the same 30 s by default).
  An aircraft heard in FIND_BLDGS (about to choose from the same building list) counts
  too, at its reported position (:attr:`AllocationParams.count_detecting`).
- **cost of a leg** to place ``j``: the straight-line distance from the previous
  place's centre (or the start) to ``j``'s, plus ``j``'s perimeter loop, at the loop
  speed (every SEARCH leg is flown at ``min(speed, SearchParams.loop_speed_mps)``).
  Paths are open: an aircraft ends where its last loop ends.
- **objective** (:attr:`AllocationParams.objective`): ``"latency"`` (default), the sum
  over places of the time its loop is done (the fugitive is equally likely in any
  place, and the mission ends when he is found, so the mean of these times, less half
  a loop each, is the expected time to find him), plus the total flight time of the
  routes (a small tie-breaker that prefers the shorter of two equally early plans);
  the latency term is the time dimension's soft upper bound 0 at each place,
  coefficient 1. It puts long loops last (for one aircraft the best order of places
  at one spot is shortest loop first, Smith's rule), which is right for the expected
  find and wrong for the time the *last* place is done. ``"makespan"``: that last
  time first (the time dimension's global span, weighted by the number of places, so
  a tenth of a second off the makespan is worth a tenth off every place's done time),
  then the latency as above: the team's worst case, every place searched, which a
  city's large blocks set when they are started late (docs/city.md).

**Deterministic.** Each aircraft computes the allocation alone from what it knows,
and the team agrees because all run the same computation on (nearly) the same
inputs: so the solve must not depend on the clock. The first solution is a fixed
construction (:attr:`AllocationParams.first_solution`: OR-Tools' ``PATH_CHEAPEST_ARC``
by default, or the greedy rule's own schedule), improved by ``GREEDY_DESCENT`` local
search, which stops at the first local optimum or after
:attr:`AllocationParams.max_solutions` solutions, whichever comes first (no
metaheuristic runs on until a time limit); the large-neighbourhood operators, whose
sub-searches are bounded by ``lns_time_limit``, are switched off; vehicles are
ordered by aircraft id and places by id; costs are whole tenths of a second, and the
solver reads them from a matrix (no Python callback). The ``time_limit_s`` is a
safety bound only (15 places and 4 aircraft solve in a few milliseconds); a solve
that reaches it gives no routes (status :data:`TIME_LIMIT`) and the caller falls back
to the greedy rule (a partial solution would depend on the machine's speed). Where
inputs differ between aircraft (a report a second old), two may choose the same place:
the paper's claim messages resolve it as in the greedy rule (nearer wins).

OR-Tools is the optional ``alloc`` extra (``pip install 'swarmsearch[alloc]'``); it is
imported only when an allocation is solved.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from time import perf_counter

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsearch.errors import InputError
from swarmsearch.planning.search_path import path_length_m, perimeter_waypoints
from swarmsearch.planning.sequencing import OtherAircraft, free_in_s, legitimate_claims
from swarmsearch.validate import one_of, positive, whole

__all__ = [
    "FIRST_SOLUTIONS",
    "OBJECTIVES",
    "SEARCH_RULES",
    "TIME_LIMIT",
    "Allocation",
    "AllocationParams",
    "Vehicle",
    "allocate",
    "ensure_solver",
    "loop_time_s",
    "open_places",
    "route_time_s",
    "select_allocated",
    "team_vehicles",
]

SEARCH_RULES = ("greedy", "allocated")
"""How an aircraft picks its next hiding place: the paper's rule or the allocation."""

OBJECTIVES = ("latency", "makespan")
"""What an allocation minimises (:attr:`AllocationParams.objective`)."""

TIME_LIMIT = "TIME_LIMIT"
""":attr:`Allocation.status` of a solve stopped by its time limit (no routes given)."""

FIRST_SOLUTIONS = ("cheapest-arc", "greedy")
"""Where its local search starts (:attr:`AllocationParams.first_solution`)."""

_TICK_S = 0.1
"""Costs are whole multiples of this, s (the solver works in integers)."""


def ensure_solver(field_name: str = "search") -> None:
    """Raise a one-line :class:`InputError` when OR-Tools is not installed.

    >>> ensure_solver()  # installed here
    """
    if importlib.util.find_spec("ortools") is None:
        raise InputError(
            "",
            field_name,
            "'allocated' needs OR-Tools, the alloc extra: pip install 'swarmsearch[alloc]'",
        )


@dataclass(frozen=True)
class AllocationParams:
    """How the allocated search rule solves and whom it counts.

    Attributes
    ----------
    presume_lost_s : float
        Another aircraft whose last state report is older than this is left out of
        the allocation (presumed lost), s. The default matches the claim timeout.
    stall_s : float
        An aircraft whose own route stays empty this long while open places remain
        (the team's inputs disagree, say) takes the greedy rule's choice, s.
    time_limit_s : float
        Safety bound on one solve's wall time, s: a solve that reaches it gives no
        routes (status :data:`TIME_LIMIT`; the caller takes the greedy rule), since
        where a clock stopped the search differs from run to run. Not reached on the
        paper's town.
    objective : {"latency", "makespan"}
        What the allocation minimises (module docstring): ``"latency"`` (default), the
        sum of the places' done times, the expected time to find him; ``"makespan"``,
        the last place's done time first, the time to have searched them all.
    first_solution : {"cheapest-arc", "greedy"}
        Where the local search starts: ``"cheapest-arc"`` (default), OR-Tools'
        ``PATH_CHEAPEST_ARC``, which extends one route at a time and so hands nearly
        every place to the first aircraft; the search repairs that within a few dozen
        moves on the paper's town (15 places, up to 4 aircraft: at most 48 solutions
        in 30 random cases of that size), not at a city's size (a random 1 km town
        of 216 places and 16 aircraft, ``benchmarks/bench_allocation.py``: a makespan
        of 20,800 s at the start, about 10,000 s after 2 s of search, 3,200-3,600 s
        after 1,000 moves). ``"greedy"``: the greedy rule's own schedule
        (:func:`_list_schedule`: the aircraft free first takes the nearest open
        place), which the search can only improve (on that town: 1,450 s before any
        move). Use it above a few dozen places.
    max_solutions : int
        The local search's budget: it stops after this many solutions (each one an
        improvement on the last), a count no clock moves, so a solve cut short by it is
        the same on every run and every aircraft. At least 1 (the first solution only).
    count_detecting : bool
        Whether a teammate heard in FIND_BLDGS counts as a vehicle (at its reported
        position, free now) beside those of the search phase. A building list reaches
        the team at once, so several aircraft leave FIND_BLDGS in the same plan
        update; each still hears the others in FIND_BLDGS, so without this each
        allocates the places among the aircraft it heard choosing, and two can take
        the same place in the same second and hold each other off it (8 aircraft,
        10 ft/s, seed 0: two on one house for 115 s). Counting them, every aircraft
        of that update solves the same allocation and takes a different place.
        On by default since 2026-12-25; ``False`` gives the allocation of the results
        measured before (docs/strategies.md, "Allocated search").
    own_as_reported : bool
        Whether the own aircraft enters the allocation at the position of its last
        state report (what its teammates hold of it) instead of its current estimate.
        Teammates choosing in the same plan update then solve from the same positions,
        so two near each other do not each put themselves first on the same place by
        a fraction of a second's motion (8 aircraft, 30 ft/s, seed 3: two on one house
        from the list's arrival). On by default since 2026-12-25 (before: False).
    """

    presume_lost_s: float = 30.0
    stall_s: float = 20.0
    time_limit_s: float = 2.0
    objective: str = "latency"
    first_solution: str = "cheapest-arc"
    max_solutions: int = 1000
    count_detecting: bool = True
    own_as_reported: bool = True

    def __post_init__(self) -> None:
        positive(self, "presume_lost_s", "stall_s", "time_limit_s")
        one_of(self, "objective", OBJECTIVES)
        one_of(self, "first_solution", FIRST_SOLUTIONS)
        whole(self, "max_solutions", minimum=1)


@dataclass(frozen=True)
class Vehicle:
    """One aircraft as the allocation sees it.

    Attributes
    ----------
    aircraft_id : int
    start_xy : tuple of float
        Where its route starts, m.
    ready_s : float
        When it is free to start it, s from now (0: now; the rest of its current loop).
    """

    aircraft_id: int
    start_xy: tuple[float, float]
    ready_s: float = 0.0


@dataclass(frozen=True)
class Allocation:
    """The open places shared among the vehicles.

    Attributes
    ----------
    routes : dict of int to tuple of int
        Each vehicle's places in visiting order, by aircraft id (possibly empty).
    done_s : dict of int to float
        When each place's loop is expected to be done, s from now.
    status : str
        The solver's status name (``ROUTING_SUCCESS`` when it reached its local
        optimum), ``"empty"`` when there was nothing to allocate, or
        :data:`TIME_LIMIT` (every route empty) when the time limit stopped it.
    """

    routes: dict[int, tuple[int, ...]]
    done_s: dict[int, float] = field(default_factory=dict)
    status: str = "empty"

    @property
    def latency_s(self) -> float:
        """Sum of the places' done times, s (the latency objective's main term)."""
        return float(sum(self.done_s.values()))

    @property
    def makespan_s(self) -> float:
        """The last place's done time, s (0 with nothing allocated)."""
        return max(self.done_s.values(), default=0.0)

    def first(self, aircraft_id: int) -> int | None:
        """The first place of ``aircraft_id``'s route, or None."""
        route = self.routes.get(aircraft_id, ())
        return route[0] if route else None


def _dist(a: ArrayLike, b: ArrayLike) -> float:
    return math.hypot(float(a[0]) - float(b[0]), float(a[1]) - float(b[1]))


def open_places(
    places: Mapping[int, ArrayLike], searched: set[int] | frozenset[int], held: Mapping[int, int]
) -> dict[int, tuple[float, float]]:
    """The places to allocate: neither searched nor legitimately held by another, by id.

    >>> open_places({0: (0, 0), 1: (5, 0), 2: (9, 9)}, {0}, {2: 1})
    {1: (5.0, 0.0)}
    """
    return {
        p: (float(xy[0]), float(xy[1]))
        for p, xy in sorted(places.items())
        if p not in searched and p not in held
    }


def team_vehicles(
    own_id: int,
    own_xy: ArrayLike,
    others: Mapping[int, OtherAircraft],
    places: Mapping[int, ArrayLike],
    held: Mapping[int, int],
    service_s: Mapping[int, float],
    *,
    t: float,
    speed_mps: float,
    presume_lost_s: float,
    count_detecting: bool = True,
) -> list[Vehicle]:
    """The aircraft that share the open places, ordered by id.

    Parameters
    ----------
    own_id : int
    own_xy : array_like of shape (2,)
        Own estimated position, m.
    others : mapping of int to OtherAircraft
        The other aircraft as last heard (:meth:`swarmsearch.agent.team.Team.sequencing_view`).
    places : mapping of int to array_like of shape (2,)
        Every known place's centre, m.
    held : mapping of int to int
        Legitimate claims of the others, {place: aircraft id}
        (:func:`~swarmsearch.planning.sequencing.legitimate_claims`).
    service_s : mapping of int to float
        Each place's perimeter loop time, s.
    t : float
        Now, s.
    speed_mps : float
        The search-leg speed, m/s.
    presume_lost_s : float
        An aircraft whose report is older than this is left out, s.
    count_detecting : bool
        Count the aircraft heard in FIND_BLDGS too (:attr:`AllocationParams.count_detecting`).

    Returns
    -------
    list of Vehicle
        The own aircraft (at ``own_xy``, ready now) and every other aircraft of the
        search phase heard within ``presume_lost_s``; one holding a claim starts at
        its claimed place once that loop is expected done.

    >>> others = {1: OtherAircraft(1, (50.0, 0.0), report_t=0.0),
    ...           2: OtherAircraft(2, (0.0, 50.0), report_t=-60.0),
    ...           3: OtherAircraft(3, (9.0, 9.0), report_t=0.0, choosing=False)}
    >>> [v.aircraft_id for v in team_vehicles(0, (0, 0), others, {}, {}, {}, t=0.0,
    ...                                        speed_mps=4.0, presume_lost_s=30.0)]
    [0, 1]
    """
    out = [Vehicle(own_id, (float(own_xy[0]), float(own_xy[1])), 0.0)]
    claim_of = {a: p for p, a in held.items()}
    for o in sorted(others.values(), key=lambda o: o.aircraft_id):
        counted = o.choosing or (count_detecting and o.detecting)
        if o.aircraft_id == own_id or not counted or t - o.report_t > presume_lost_s:
            continue  # mapping, corralling, loitering, or silent: presumed lost
        c = claim_of.get(o.aircraft_id)
        if c is not None and c in places:
            xy = (float(places[c][0]), float(places[c][1]))
            ready = free_in_s(o.position_xy, xy, service_s.get(c, 0.0), speed_mps)
            out.append(Vehicle(o.aircraft_id, xy, ready))
        else:
            out.append(Vehicle(o.aircraft_id, tuple(map(float, o.position_xy)), 0.0))
    return out


def route_time_s(
    start_xy: ArrayLike,
    route: Sequence[int],
    places: Mapping[int, ArrayLike],
    service_s: Mapping[int, float],
    *,
    speed_mps: float,
) -> list[float]:
    """When each place of ``route`` is done, flown from ``start_xy``, s (the cost model).

    >>> route_time_s((0, 0), [1, 2], {1: (8, 0), 2: (8, 4)}, {1: 2.0, 2: 3.0}, speed_mps=4.0)
    [4.0, 8.0]
    """
    times, t, here = [], 0.0, start_xy
    for p in route:
        t += _dist(here, places[p]) / speed_mps + float(service_s.get(p, 0.0))
        times.append(t)
        here = places[p]
    return times


def allocate(
    vehicles: Sequence[Vehicle],
    places: Mapping[int, ArrayLike],
    service_s: Mapping[int, float],
    *,
    speed_mps: float,
    params: AllocationParams | None = None,
) -> Allocation | None:
    """Share ``places`` among ``vehicles`` with each one's order (OR-Tools routing).

    Parameters
    ----------
    vehicles : sequence of Vehicle
        The aircraft (at least one); their order does not matter (sorted by id here).
    places : mapping of int to array_like of shape (2,)
        The places to visit, each exactly once: centres, m.
    service_s : mapping of int to float
        Each place's loop time, s.
    speed_mps : float
        Speed between places, m/s.
    params : AllocationParams, optional

    Returns
    -------
    Allocation or None
        None when the solver found no solution; every route empty and the status
        :data:`TIME_LIMIT` when ``params.time_limit_s`` stopped the search (what a clock
        stopped is not the same from run to run: the caller takes the greedy rule).

    >>> a = allocate([Vehicle(0, (0.0, 0.0)), Vehicle(1, (100.0, 0.0))],
    ...              {5: (10.0, 0.0), 6: (90.0, 0.0), 7: (95.0, 10.0)}, {}, speed_mps=4.0)
    >>> a.routes
    {0: (5,), 1: (6, 7)}
    """
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2
    from ortools.util.optional_boolean_pb2 import BOOL_FALSE

    params = params or AllocationParams()
    if not vehicles:
        raise ValueError("allocate needs at least one vehicle")
    fleet = sorted(vehicles, key=lambda v: v.aircraft_id)
    ids = sorted(places)
    routes: dict[int, tuple[int, ...]] = {v.aircraft_id: () for v in fleet}
    if not ids:
        return Allocation(routes)
    nv, n = len(fleet), len(ids)
    # Nodes: a start per vehicle, one shared end (open paths: arriving costs nothing),
    # then the places.
    end = nv
    xy = np.array([v.start_xy for v in fleet] + [(0.0, 0.0)] + [places[p] for p in ids], float)
    service = np.array([0.0] * (nv + 1) + [float(service_s.get(p, 0.0)) for p in ids])
    d = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    leg = np.rint((d / speed_mps + service[None, :]) / _TICK_S).astype(np.int64)
    leg[:, end] = 0
    leg[:, :nv] = 0  # never entered (a start has no predecessor)
    legs = leg.tolist()

    manager = pywrapcp.RoutingIndexManager(nv + 1 + n, nv, list(range(nv)), [end] * nv)
    routing = pywrapcp.RoutingModel(manager)

    # The matrix itself, not a Python callback: the solver then reads its arc costs
    # without calling back into Python (the same costs, so the same search).
    cb = routing.RegisterTransitMatrix(legs)
    routing.SetArcCostEvaluatorOfAllVehicles(cb)
    ready = [round(v.ready_s / _TICK_S) for v in fleet]
    horizon = int(max(ready) + leg.max() * (n + 1) + 1)
    routing.AddDimension(cb, 0, horizon, False, "time")
    time = routing.GetDimensionOrDie("time")
    for k, r in enumerate(ready):
        time.CumulVar(routing.Start(k)).SetRange(r, r)
    for node in range(nv + 1, nv + 1 + n):
        time.SetCumulVarSoftUpperBound(manager.NodeToIndex(node), 0, 1)
    if params.objective == "makespan":
        # The span runs from the earliest start (fixed) to the latest end, whose cumul
        # is its route's last done time (arriving at the shared end costs nothing).
        time.SetGlobalSpanCostCoefficient(n)

    sp = pywrapcp.DefaultRoutingSearchParameters()
    sp.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    sp.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GREEDY_DESCENT
    ops = sp.local_search_operators
    for f in ops.DESCRIPTOR.fields:
        if "lns" in f.name:  # sub-searches bounded by lns_time_limit: clock-dependent
            setattr(ops, f.name, BOOL_FALSE)
    sp.use_cp_sat = BOOL_FALSE
    sp.time_limit.FromMilliseconds(max(1, round(params.time_limit_s * 1000)))
    sp.solution_limit = params.max_solutions  # the budget a clock does not move
    wall0 = perf_counter()
    if params.first_solution == "greedy":
        routing.CloseModelWithParameters(sp)
        start = _list_schedule(d, leg, ready, nv, n)
        initial = routing.ReadAssignmentFromRoutes(
            [[manager.NodeToIndex(j) for j in r] for r in start], True
        )
        solution = routing.SolveFromAssignmentWithParameters(initial, sp)
    else:
        solution = routing.SolveWithParameters(sp)
    status = routing_enums_pb2.RoutingSearchStatus.Value.Name(routing.status())
    if perf_counter() - wall0 >= params.time_limit_s:
        # The safety bound's clock stopped the search (before or after a first
        # solution) where another run might not have: no route, and the caller takes
        # the greedy rule instead.
        return Allocation(routes, {}, TIME_LIMIT)
    if solution is None:
        return None
    done: dict[int, float] = {}
    for k, v in enumerate(fleet):
        route = []
        index = solution.Value(routing.NextVar(routing.Start(k)))
        while not routing.IsEnd(index):
            p = ids[manager.IndexToNode(index) - nv - 1]
            route.append(p)
            done[p] = solution.Value(time.CumulVar(index)) * _TICK_S
            index = solution.Value(routing.NextVar(index))
        routes[v.aircraft_id] = tuple(route)
    return Allocation(routes, done, status)


def _list_schedule(
    dist: NDArray[np.float64], leg: NDArray[np.int64], ready: list[int], nv: int, n: int
) -> list[list[int]]:
    """The greedy rule's schedule as routes of nodes: the aircraft free first (ties to
    the lower index) takes the nearest open place (ties to the lower node), until none
    is left. ``dist`` (nodes x nodes, m) and ``leg`` (ticks, with the service) are the
    model's matrices; vehicles are nodes ``0..nv-1``, places ``nv+1..nv+n``."""
    free = list(ready)
    here = list(range(nv))
    routes: list[list[int]] = [[] for _ in range(nv)]
    open_nodes = np.arange(nv + 1, nv + 1 + n)
    taken = np.zeros(open_nodes.size, dtype=bool)
    for _ in range(n):
        k = min(range(nv), key=lambda v: (free[v], v))
        row = np.where(taken, np.inf, dist[here[k], open_nodes])
        j = int(np.argmin(row))  # the first of equal minima: the lower node
        taken[j] = True
        node = int(open_nodes[j])
        free[k] += int(leg[here[k], node])
        here[k] = node
        routes[k].append(node)
    return routes


def loop_time_s(
    center_xy: ArrayLike,
    length_m: float,
    width_m: float,
    heading_rad: float,
    *,
    speed_mps: float,
    standoff_m: float,
    spacing_m: float,
    coverage_radius_m: float | None,
) -> float:
    """Time to fly one place's perimeter loop (with its inner passes) at ``speed_mps``, s.

    The loop the aircraft will fly (:func:`~swarmsearch.planning.search_path.perimeter_waypoints`);
    where it starts changes only which corner comes first, not its length.

    >>> round(loop_time_s((0, 0), 20.0, 10.0, 0.0, speed_mps=4.0, standoff_m=5.0,
    ...                   spacing_m=10.0, coverage_radius_m=None), 2)
    25.0
    """
    c = np.asarray(center_xy, dtype=float)
    path = perimeter_waypoints(
        c,
        length_m,
        width_m,
        heading_rad,
        start_xy=c + np.array([length_m + width_m + 1.0, 0.0]),
        standoff_m=standoff_m,
        spacing_m=spacing_m,
        coverage_radius_m=coverage_radius_m,
    )
    return path_length_m(path) / speed_mps


def select_allocated(
    own_id: int,
    own_xy: ArrayLike,
    places: Mapping[int, ArrayLike],
    searched: set[int] | frozenset[int],
    others: Mapping[int, OtherAircraft] | None,
    service_s: Mapping[int, float],
    *,
    t: float,
    claim_timeout_s: float,
    speed_mps: float,
    params: AllocationParams | None = None,
) -> tuple[int | None, Allocation | None]:
    """The first place of the own route in the team's allocation, and the allocation.

    The open places are those neither searched nor legitimately claimed by another
    aircraft (the claim rule of :func:`~swarmsearch.planning.sequencing.legitimate_claims`,
    as in the greedy rule); the vehicles are :func:`team_vehicles`'.

    Returns
    -------
    choice : int or None
        None when nothing is open, when the own route is empty (the others are
        expected to search every open place sooner), or when the solver failed
        (``allocation`` is then None too) or reached its time limit (``allocation``'s
        status is then :data:`TIME_LIMIT`).
    allocation : Allocation or None

    >>> places = {0: (0.0, 0.0), 1: (100.0, 0.0), 2: (110.0, 10.0)}
    >>> other = OtherAircraft(1, (105.0, 0.0), report_t=0.0)
    >>> select_allocated(0, (5.0, 0.0), places, set(), {1: other}, {}, t=0.0,
    ...                  claim_timeout_s=30.0, speed_mps=4.0)[0]
    0
    >>> lost = OtherAircraft(1, (105.0, 0.0), report_t=-100.0)   # silent: left out
    >>> select_allocated(0, (5.0, 0.0), places, {0}, {1: lost}, {}, t=0.0,
    ...                  claim_timeout_s=30.0, speed_mps=4.0)[0]
    1
    """
    params = params or AllocationParams()
    others = dict(others or {})
    held = legitimate_claims(own_id, own_xy, places, others, t=t, claim_timeout_s=claim_timeout_s)
    todo = open_places(places, searched, held)
    if not todo:
        return None, None
    fleet = team_vehicles(
        own_id,
        own_xy,
        others,
        places,
        held,
        service_s,
        t=t,
        speed_mps=speed_mps,
        presume_lost_s=params.presume_lost_s,
        count_detecting=params.count_detecting,
    )
    allocation = allocate(fleet, todo, service_s, speed_mps=speed_mps, params=params)
    if allocation is None:
        return None, None
    return allocation.first(own_id), allocation
