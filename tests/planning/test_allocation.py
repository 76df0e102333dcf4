"""Allocated search: the open places shared among the team with each one's order."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

pytest.importorskip("ortools")

from swarmsearch.agent import Agent, AgentConfig, Mode
from swarmsearch.agent import behaviours as bh
from swarmsearch.cli.main import main
from swarmsearch.comms.codec import encode
from swarmsearch.comms.messages import BuildingList, BuildingRecord, ModeReport, StateReport
from swarmsearch.errors import InputError, ParameterError
from swarmsearch.experiments.spec import SpecError, load_spec, parse_spec
from swarmsearch.planning.allocation import (
    TIME_LIMIT,
    AllocationParams,
    Vehicle,
    allocate,
    route_time_s,
    select_allocated,
    team_vehicles,
)
from swarmsearch.planning.sequencing import OtherAircraft
from swarmsearch.sim.runspec import RunSpec
from swarmsearch.vehicles.state import State


def town(n: int = 12, seed: int = 4) -> tuple[dict, dict]:
    rng = np.random.default_rng(seed)
    places = {int(k): tuple(rng.uniform(0.0, 150.0, 2)) for k in range(n)}
    service = {k: float(rng.uniform(8.0, 30.0)) for k in places}
    return places, service


def test_every_open_place_is_in_exactly_one_route():
    places, service = town()
    fleet = [Vehicle(0, (0.0, 0.0)), Vehicle(1, (150.0, 150.0)), Vehicle(2, (0.0, 150.0), 20.0)]
    a = allocate(fleet, places, service, speed_mps=4.0)
    assert a is not None and a.status == "ROUTING_SUCCESS"
    visited = [p for r in a.routes.values() for p in r]
    assert sorted(visited) == sorted(places) and len(set(visited)) == len(visited)
    assert set(a.routes) == {0, 1, 2}
    # The reported done times are the cost model's, route by route.
    for v in fleet:
        times = route_time_s(v.start_xy, a.routes[v.aircraft_id], places, service, speed_mps=4.0)
        for p, t_done in zip(a.routes[v.aircraft_id], times, strict=True):
            assert a.done_s[p] == pytest.approx(t_done + v.ready_s, abs=0.1 * (len(places) + 1))


def test_the_makespan_objective_starts_a_long_far_loop_first():
    # Two aircraft at the origin, four short loops round them and one long one 200 m
    # off. The latency objective leaves the long loop for after two short ones (they
    # are done sooner that way); the makespan objective starts it at once and has the
    # other aircraft fly the four short loops: the last loop is done 10 s sooner.
    fleet = [Vehicle(0, (0.0, 0.0)), Vehicle(1, (0.0, 0.0))]
    places = {0: (0.0, 200.0), 1: (1.0, 0.0), 2: (-1.0, 0.0), 3: (0.0, 1.0), 4: (0.0, -1.0)}
    service = {0: 200.0, 1: 10.0, 2: 10.0, 3: 10.0, 4: 10.0}
    by = {
        o: allocate(fleet, places, service, speed_mps=4.0, params=AllocationParams(objective=o))
        for o in ("latency", "makespan")
    }
    assert by["makespan"].makespan_s == pytest.approx(250.0, abs=0.2)
    assert by["latency"].makespan_s == pytest.approx(260.0, abs=0.5)
    assert by["latency"].latency_s < by["makespan"].latency_s
    long_route = next(r for r in by["makespan"].routes.values() if 0 in r)
    assert long_route == (0,)


def test_the_makespan_objective_is_no_worse_on_its_own_measure():
    places, service = town(14, seed=7)
    fleet = [Vehicle(0, (0.0, 0.0)), Vehicle(1, (150.0, 0.0)), Vehicle(2, (75.0, 150.0))]
    spans = {
        o: allocate(
            fleet, places, service, speed_mps=4.0, params=AllocationParams(objective=o)
        ).makespan_s
        for o in ("latency", "makespan")
    }
    assert spans["makespan"] <= spans["latency"]
    assert allocate(fleet, {}, {}, speed_mps=4.0).makespan_s == 0.0


def test_the_greedy_start_is_the_greedy_rules_schedule():
    # The aircraft free first (ties: the lower id) takes the nearest open place.
    fleet = [Vehicle(0, (0.0, 0.0)), Vehicle(1, (100.0, 0.0))]
    places = {5: (10.0, 0.0), 6: (90.0, 0.0), 7: (95.0, 10.0), 8: (20.0, 0.0)}
    first = allocate(
        fleet, places, {}, speed_mps=4.0,
        params=AllocationParams(first_solution="greedy", max_solutions=1),
    )  # fmt: skip
    assert first.routes == {0: (5, 8), 1: (6, 7)}
    assert first.status == "ROUTING_PARTIAL_SUCCESS_LOCAL_OPTIMUM_NOT_REACHED"


def test_a_budget_of_solutions_stops_the_search_the_same_way_on_every_run():
    places, service = town(60, seed=3)
    fleet = [Vehicle(k, (37.5 * k, 0.0)) for k in range(5)]
    for first in ("cheapest-arc", "greedy"):
        params = AllocationParams(first_solution=first, max_solutions=8, time_limit_s=60.0)
        a, b = (allocate(fleet, places, service, speed_mps=4.0, params=params) for _ in "ab")
        assert a.status == "ROUTING_PARTIAL_SUCCESS_LOCAL_OPTIMUM_NOT_REACHED"
        assert a.routes == b.routes and a.done_s == b.done_s
        visited = sorted(p for r in a.routes.values() for p in r)
        assert visited == sorted(places)
    # On a town of the paper's size the default budget does not bind: the search
    # reaches its local optimum.
    small, small_service = town()
    assert allocate(fleet[:3], small, small_service, speed_mps=4.0).status == "ROUTING_SUCCESS"


def test_a_solve_stopped_by_its_clock_gives_no_routes():
    places, service = town(120, seed=5)
    fleet = [Vehicle(k, (10.0 * k, 0.0)) for k in range(8)]
    params = AllocationParams(time_limit_s=1e-4)
    a = allocate(fleet, places, service, speed_mps=4.0, params=params)
    assert a.status == TIME_LIMIT and a.done_s == {}
    assert a.routes == {k: () for k in range(8)}
    choice, b = select_allocated(
        0, (0.0, 0.0), places, set(), {}, service, t=0.0, claim_timeout_s=30.0,
        speed_mps=4.0, params=params,
    )  # fmt: skip
    assert choice is None and b.status == TIME_LIMIT


def test_searched_and_claimed_places_are_left_out():
    places, service = town(8)
    other = OtherAircraft(1, (140.0, 140.0), report_t=9.0, claim=3)
    _, a = select_allocated(
        0, (0.0, 0.0), places, {0, 5}, {1: other}, service,
        t=10.0, claim_timeout_s=30.0, speed_mps=4.0,
    )  # fmt: skip
    visited = sorted(p for r in a.routes.values() for p in r)
    assert visited == [1, 2, 4, 6, 7]  # not 0, 5 (searched) nor 3 (claimed by 1)
    # Aircraft 1 takes part from its claimed place, once that loop is expected done.
    v1 = next(v for v in team_vehicles(0, (0, 0), {1: other}, places, {3: 1}, service,
                                       t=10.0, speed_mps=4.0, presume_lost_s=30.0)
              if v.aircraft_id == 1)  # fmt: skip
    assert v1.start_xy == pytest.approx(places[3]) and v1.ready_s > 0.5 * service[3]


def test_the_allocation_is_deterministic():
    places, service = town(15, seed=9)
    fleet = [Vehicle(k, (40.0 * k, 10.0)) for k in range(4)]
    first = allocate(fleet, places, service, speed_mps=4.0)
    for _ in range(3):
        again = allocate(list(reversed(fleet)), dict(reversed(places.items())), service,
                         speed_mps=4.0)  # fmt: skip
        assert again.routes == first.routes and again.done_s == first.done_s


def test_a_silent_aircraft_gets_nothing_and_its_places_go_to_the_rest():
    places, service = town(10)
    near = {p for p, xy in places.items() if xy[0] > 75.0}
    heard = OtherAircraft(1, (150.0, 75.0), report_t=99.0)
    silent = OtherAircraft(1, (150.0, 75.0), report_t=50.0)  # 50 s before t = 100
    _, with_it = select_allocated(0, (0.0, 75.0), places, set(), {1: heard}, service, t=100.0,
                                  claim_timeout_s=30.0, speed_mps=4.0)  # fmt: skip
    assert set(with_it.routes[1]) & near  # heard: it takes the places on its side
    _, without = select_allocated(0, (0.0, 75.0), places, set(), {1: silent}, service, t=100.0,
                                  claim_timeout_s=30.0, speed_mps=4.0,
                                  params=AllocationParams(presume_lost_s=30.0))  # fmt: skip
    assert set(without.routes) == {0} and sorted(without.routes[0]) == sorted(places)


def _latency(start, route, places, service) -> float:
    return sum(route_time_s(start, route, places, service, speed_mps=4.0))


def test_alone_it_is_a_tour_at_least_as_good_as_nearest_neighbour():
    for seed in range(3):
        places, service = town(8, seed=seed)
        start = (0.0, 0.0)
        a = allocate([Vehicle(0, start)], places, service, speed_mps=4.0)
        route = a.routes[0]
        assert sorted(route) == sorted(places)
        nn, here, left = [], start, dict(places)
        while left:
            p = min(left, key=lambda k: (np.hypot(*np.subtract(left[k], here)), k))
            nn.append(p)
            here = left.pop(p)
        # The objective is the sum of done times (plus the route's length, a tie-breaker).
        assert _latency(start, route, places, service) <= _latency(start, nn, places, service) + 1
        if seed == 0:  # and on a small case, within 2 % of the best of every order
            best = min(
                _latency(start, perm, places, service)
                for perm in itertools.permutations(list(places)[:6])
            )
            small = {k: places[k] for k in list(places)[:6]}
            r6 = allocate([Vehicle(0, start)], small, service, speed_mps=4.0).routes[0]
            assert _latency(start, r6, small, service) <= 1.02 * best


def _agent(rule: str) -> Agent:
    cfg = AgentConfig(
        aircraft_id=0, team_size=2, area_min=(0.0, 0.0), area_max=(200.0, 60.0),
        speed_mps=5.0, search_rule=rule,
    )  # fmt: skip
    a = Agent(cfg)
    a.sense(0.0, State(position=[5.0, 30.0, 22.86]))
    # Five houses in a row; aircraft 1 (searching too) sits at the far end.
    recs = [BuildingRecord(k, (20.0 + 40 * k, 30.0), 8.0, 6.0, 0.0, 5.0) for k in range(5)]
    a.mission.buildings = [bh.from_record(r, a.map_grid.cell_area) for r in recs]
    a.mode = Mode.SELECT_NEXT
    a.receive(0.5, encode(StateReport(1, 0, 0.5, (190.0, 30.0, 22.86), (0, 0, 0), 0.0)))
    a.receive(0.5, encode(ModeReport(1, 1, 0.5, "SELECT_NEXT")))
    return a


def test_select_next_with_the_allocated_rule_takes_the_first_place_of_its_own_route():
    a = _agent("allocated")
    a.plan(1.0)
    select = a.handlers[Mode.SELECT_NEXT]
    own = select.allocation.routes[0]
    assert own and a.mode is Mode.SEARCH and a.claim == own[0] == a.search_order[0]
    assert set(own) | set(select.allocation.routes[1]) == set(range(5))
    assert own[0] == 0  # the near end of the row; aircraft 1 starts from the far end
    g = _agent("greedy")
    g.plan(1.0)
    assert g.handlers[Mode.SELECT_NEXT].allocation is None and g.claim == 0


def test_bad_values_are_one_line_errors():
    with pytest.raises(InputError, match=r"^search: expected one of greedy, allocated, got 'x'$"):
        RunSpec(search="x")
    assert RunSpec.from_point({"search": "allocated"}).search == "allocated"
    assert RunSpec.from_dict(RunSpec(search="allocated").to_dict()).search == "allocated"
    with pytest.raises(ParameterError, match="search_rule"):
        AgentConfig(aircraft_id=0, area_min=(0, 0), area_max=(1, 1), speed_mps=1.0,
                    search_rule="auction")  # fmt: skip
    with pytest.raises(ParameterError, match="presume_lost_s"):
        AllocationParams(presume_lost_s=0.0)
    with pytest.raises(ParameterError, match=r"objective: expected one of 'latency', 'make"):
        AllocationParams(objective="worst")
    with pytest.raises(ParameterError, match=r"first_solution: expected one of 'cheapest-arc'"):
        AllocationParams(first_solution="savings")
    with pytest.raises(ParameterError, match="max_solutions"):
        AllocationParams(max_solutions=0)
    with pytest.raises(SpecError, match=r"grid\.search\[1\]"):
        parse_spec(
            'scenario = "tiny"\nseeds = 1\n[grid]\nsearch = ["greedy", "best"]\n'
            "[fixed]\nspeed_fts = 20\n"
        )
    # A search.* parameter block still parses beside the key.
    spec = parse_spec(
        'scenario = "tiny"\nseeds = 1\n[fixed]\nspeed_fts = 20\nsearch = "allocated"\n'
        '"search.standoff_m" = 6.0\n'
    )
    assert spec.points()[0]["search"] == "allocated"
    assert load_spec("allocated-search").size == 180


def test_cli_refuses_a_bad_rule_on_one_line(capsys):
    assert main(["run", "--scenario", "tiny", "--search", "nearest", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--search" in err and "allocated" in err


def test_a_tiny_mission_completes_with_the_allocated_rule(tmp_path):
    out = tmp_path / "run"
    argv = ["run", "--scenario", "tiny", "--aircraft", "2", "--search", "allocated",
            "--no-figures", "--quiet", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    doc = json.loads((out / "result.json").read_text())
    assert doc["outcome"] == "CORRAL" and doc["run_spec"]["search"] == "allocated"
    assert doc["parameters"]["agent"]["search_rule"] == "allocated"
    order = [p for per in doc["search_order"] for p in per]
    assert order and len(order) == len(set(order))
    solves = doc["allocation"]["solves"]
    assert len(solves) == 2 and sum(solves) >= len(order)  # a solve per choice at least
    assert doc["allocation"]["time_limited"] == [0, 0]
    assert not any("time_limit_s" in note for note in doc["notes"])


def test_solves_stopped_by_the_clock_leave_the_choice_to_the_greedy_rule(tmp_path):
    out = tmp_path / "run"
    argv = ["run", "--scenario", "tiny", "--aircraft", "2", "--search", "allocated",
            "--set", "allocation.time_limit_s=1e-6", "--fugitive", "none",
            "--no-figures", "--quiet", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    doc = json.loads((out / "result.json").read_text())
    assert doc["outcome"] == "LOITER"  # every building searched all the same
    block = doc["allocation"]
    assert block["time_limited"] == block["solves"] and sum(block["solves"]) > 0
    assert any("allocation.time_limit_s" in note for note in doc["notes"])
    # The greedy rule's choices: the same search as a greedy run's.
    greedy = tmp_path / "greedy"
    argv = ["run", "--scenario", "tiny", "--aircraft", "2", "--fugitive", "none",
            "--no-figures", "--quiet", "--out", str(greedy)]  # fmt: skip
    assert main(argv) == 0
    other = json.loads((greedy / "result.json").read_text())
    assert "allocation" not in other
    assert doc["search_order"] == other["search_order"]


def test_an_unquoted_search_block_in_a_spec_is_still_the_parameter_block():
    spec = parse_spec(
        'scenario = "tiny"\nseeds = 1\n[fixed]\nspeed_fts = 20\nsearch.standoff_m = 6.0\n'
    )
    assert spec.points()[0]["search.standoff_m"] == 6.0 and "search" not in spec.points()[0]


def test_an_aircraft_with_an_empty_route_waits_for_the_one_that_is_nearer():
    a = _agent("allocated")
    a.mission.searched.update({0, 1, 2, 3})  # only building 4 is open, next to aircraft 1
    a.plan(1.0)
    select = a.handlers[Mode.SELECT_NEXT]
    assert select.allocation.routes == {0: (), 1: (4,)}
    assert a.mode is Mode.SELECT_NEXT and a.claim is None  # waiting, not doubling up


def _one_of_three(own_id: int, allocation: AllocationParams) -> Agent:
    """Aircraft ``own_id`` of a team of three with the allocated rule, over a 200 x 60 m
    area (the third aircraft only sends the building list)."""
    cfg = AgentConfig(
        aircraft_id=own_id, team_size=3, area_min=(0.0, 0.0), area_max=(200.0, 60.0),
        speed_mps=5.0, search_rule="allocated", allocation=allocation,
    )  # fmt: skip
    return Agent(cfg)


def _leaving_find_buildings(own_id: int, *, count_detecting: bool) -> Agent:
    """Aircraft ``own_id`` of two side by side at the west end of a row of five houses,
    in FIND_BLDGS with the other heard in FIND_BLDGS too, and the list just arrived."""
    xy = {0: (5.0, 30.0), 1: (5.0, 40.0)}
    a = _one_of_three(own_id, AllocationParams(count_detecting=count_detecting))
    a.sense(0.0, State(position=[*xy[own_id], 22.86]))
    a.mode = Mode.FIND_BLDGS
    other = 1 - own_id
    a.receive(0.5, encode(StateReport(other, 0, 0.5, (*xy[other], 22.86), (0, 0, 0), 0.0)))
    a.receive(0.5, encode(ModeReport(other, 1, 0.5, "FIND_BLDGS")))
    recs = tuple(BuildingRecord(k, (20.0 + 40 * k, 30.0), 8.0, 6.0, 0.0, 5.0) for k in range(5))
    a.receive(1.0, encode(BuildingList(2, 0, 1.0, recs)))  # (from a third aircraft)
    return a


def test_aircraft_leaving_find_buildings_together_take_different_places_when_counted():
    # The list reaches both in the same update: each still hears the other in
    # FIND_BLDGS. Left out of each other's allocation, both take the nearest house.
    alone = [_leaving_find_buildings(i, count_detecting=False) for i in (0, 1)]
    for a in alone:
        a.plan(1.5)
    assert [a.mode for a in alone] == [Mode.SEARCH, Mode.SEARCH]
    assert alone[0].claim == alone[1].claim == 0
    counted = [_leaving_find_buildings(i, count_detecting=True) for i in (0, 1)]
    for a in counted:
        a.plan(1.5)
    routes = [a.handlers[Mode.SELECT_NEXT].allocation.routes for a in counted]
    assert routes[0] == routes[1] and set(routes[0]) == {0, 1}  # one allocation, both in it
    claims = [a.claim for a in counted if a.mode is Mode.SEARCH]
    assert claims and len(set(claims)) == len(claims)  # no place taken twice
    assert set(claims) == {r[0] for r in routes[0].values() if r}


def test_a_teammate_in_find_buildings_is_a_vehicle_only_when_counted():
    others = {1: OtherAircraft(1, (50.0, 0.0), report_t=0.0, choosing=False, detecting=True),
              2: OtherAircraft(2, (0.0, 50.0), report_t=0.0, choosing=False)}  # fmt: skip

    def ids(count: bool) -> list[int]:
        fleet = team_vehicles(0, (0, 0), others, {}, {}, {}, t=0.0, speed_mps=4.0,
                              presume_lost_s=30.0, count_detecting=count)  # fmt: skip
        return [v.aircraft_id for v in fleet]

    assert [ids(False), ids(True)] == [[0], [0, 1]]  # aircraft 2 (mapping) counts neither way


def _choosing_as_heard(own_id: int, *, as_reported: bool) -> Agent:
    """Aircraft ``own_id`` of two flying east side by side between two houses, 50 m
    either way, the building list just in: each one's last state report (what the
    other holds of it) is 1 m behind where it is now."""
    reported = {0: (99.5, 30.0), 1: (99.0, 30.0)}
    a = _one_of_three(own_id, AllocationParams(own_as_reported=as_reported))
    a.sense(0.0, State(position=[*reported[own_id], 22.86], velocity=[5.0, 0.0, 0.0]))
    a.outbox(0.0)  # its state report goes out from here
    now = (reported[own_id][0] + 1.0, 30.0, 22.86)
    a.sense(0.2, State(position=list(now), velocity=[5.0, 0.0, 0.0]))
    other = 1 - own_id
    a.receive(0.1, encode(StateReport(other, 0, 0.0, (*reported[other], 22.86), (5, 0, 0), 0.0)))
    a.receive(0.1, encode(ModeReport(other, 1, 0.0, "FIND_BLDGS")))
    a.mode = Mode.FIND_BLDGS
    recs = tuple(BuildingRecord(k, (50.0 + 100 * k, 30.0), 8.0, 6.0, 0.0, 5.0) for k in range(2))
    a.receive(0.1, encode(BuildingList(2, 0, 0.1, recs)))
    return a


def test_aircraft_that_allocate_from_their_reported_positions_agree_who_takes_what():
    # Each from its own position now: each is the eastern one in its own picture, and
    # both take the east house.
    now = [_choosing_as_heard(i, as_reported=False) for i in (0, 1)]
    for a in now:
        a.plan(0.2)
    assert [a.claim for a in now] == [1, 1]
    # Each from the position the other heard: one picture, one house each.
    heard = [_choosing_as_heard(i, as_reported=True) for i in (0, 1)]
    for a in heard:
        a.plan(0.2)
    routes = [a.handlers[Mode.SELECT_NEXT].allocation.routes for a in heard]
    assert routes[0] == routes[1] == {0: (1,), 1: (0,)}
    assert [a.claim for a in heard] == [1, 0]
