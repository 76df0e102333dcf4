"""Mode handlers: each decides its mode's changes; the agent dispatches and applies them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarmsearch.agent import Agent, AgentConfig, Mode
from swarmsearch.agent import behaviours as bh
from swarmsearch.agent.search import SearchParams
from swarmsearch.comms.codec import Decoder, encode
from swarmsearch.comms.messages import (
    BuildingList,
    BuildingRecord,
    ModeReport,
    SearchClaim,
    SearchResult,
    StateReport,
)
from swarmsearch.planning.guidance import GuidanceParams
from swarmsearch.sensors.readings import Sighting
from swarmsearch.vehicles.state import State


def agent(aircraft_id: int = 0, team_size: int = 2) -> Agent:
    cfg = AgentConfig(
        aircraft_id=aircraft_id,
        team_size=team_size,
        area_min=(0.0, 0.0),
        area_max=(60.0, 60.0),
        speed_mps=5.0,
    )
    a = Agent(cfg)
    a.sense(0.0, State(position=[5.0, 5.0, 22.86]))
    return a


def records(n: int) -> tuple[BuildingRecord, ...]:
    return tuple(BuildingRecord(k, (15.0 + 20 * k, 30.0), 8.0, 6.0, 0.0, 5.0) for k in range(n))


def sent(a: Agent, t: float) -> list:
    return Decoder().feed_frames(a.outbox(t))


def test_every_mode_has_a_handler_with_both_calls():
    a = agent()
    assert set(a.handlers) == set(Mode)
    for h in a.handlers.values():
        assert callable(h.plan) and callable(h.command)


def test_a_received_building_list_ends_find_buildings_and_search_begins():
    a = agent(aircraft_id=1)
    a.mode = Mode.FIND_BLDGS
    m = BuildingList(0, 5, 1.0, records(2))
    a.receive(1.0, encode(m))
    a.receive(1.0, encode(BuildingList(0, 6, 1.0, records(1))))  # the first list counts
    assert a.plan(1.5)
    reasons = [tr.reason for tr in a.transitions[1:]]
    assert reasons == ["2 hiding places received from aircraft 0", "searching building 0"]
    assert a.mode is Mode.SEARCH and a.claim == 0 and a.search_order == [0]
    assert a.detected_at == 1.5 and not a.detected_self
    assert a.search_path is not None and a.search_path.shape[1] == 2
    b = a.buildings[1]
    assert (b.id, b.length_m, b.cell_count) == (1, 8.0, round(48.0 / a.map_grid.cell_area))


def test_select_next_goes_to_loiter_once_everything_is_searched():
    a = agent()
    a.mode = Mode.SELECT_NEXT
    a.mission.buildings = [bh.from_record(r, a.map_grid.cell_area) for r in records(2)]
    a.receive(
        0.5, encode(SearchResult(1, 0, 0.5, 0, False)) + encode(SearchResult(1, 1, 0.5, 1, False))
    )
    a.plan(1.0)
    assert a.mode is Mode.LOITER
    assert a.transitions[-1].reason == "all 2 hiding places searched, fugitive not found"


def test_an_own_sighting_interrupts_any_mode_and_is_told_to_the_team():
    a = agent()
    assert a.mode is Mode.MAP
    a.sense(2.0, a.estimate, Sighting(2.0, np.array([30.0, 40.0, 0.0])))
    a.plan(2.0)
    assert (
        a.mode is Mode.CORRAL and a.transitions[-1].reason == "fugitive sighted at (30.0, 40.0) m"
    )
    results = [m for m in sent(a, 2.0) if isinstance(m, SearchResult)]
    assert len(results) == 1 and results[0].found and results[0].fugitive_xyz == (30.0, 40.0, 0.0)
    # (the teammate heard, far off: a never-heard one would hold it for the layer rule)
    a.team.hear(2.0, StateReport(1, 0, 2.0, (500.0, 500.0, 22.86), (0.0, 0.0, 0.0), 0.0))
    c = a.command(2.1)  # holds over him
    assert c.velocity_xy[0] > 0 and c.velocity_xy[1] > 0
    assert a.plan(3.0) and a.mode is Mode.CORRAL  # terminal


def test_a_sighting_by_another_aircraft_sends_this_one_to_support():
    a = agent()
    a.receive(1.0, encode(SearchResult(1, 0, 1.0, 3, True, (40.0, 5.0, 0.0))))
    a.plan(1.0)
    assert a.mode is Mode.CORRAL and a.found_by_other == 1
    assert a.transitions[-1].reason == "aircraft 1 found the fugitive at (40.0, 5.0) m"
    assert 3 in a.searched
    assert not any(isinstance(m, SearchResult) for m in sent(a, 1.0))  # not repeated back
    # Support: it holds 1.5 separations out on its own side, not over him.
    handler = a.handlers[Mode.CORRAL]
    stand = np.array([40.0 - 1.5 * a.config.separation_m, 5.0])
    c = handler.command(1.0, State(position=[*stand, 22.86]), 22.86)
    np.testing.assert_allclose(c.velocity_xy, [0.0, 0.0], atol=1e-9)


def test_loiter_orbits_the_area_centre_counterclockwise():
    a = agent(team_size=1)
    a.mode = Mode.LOITER
    g = a.config.guidance
    on = np.array([30.0 + g.loiter_radius_m, 30.0])
    c = a.handlers[Mode.LOITER].command(0.0, State(position=[*on, 22.86]), 25.0)
    assert c.altitude == 25.0
    assert c.velocity_xy[1] > 0 and abs(c.velocity_xy[0]) < 0.1 * c.velocity_xy[1]
    assert math.hypot(*c.velocity_xy) <= min(a.config.speed_mps, g.loiter_speed_mps) + 1e-9


def test_loiter_gives_way_to_a_teammate_still_searching_when_give_way_is_set():
    # On the orbit, with a teammate searching 10 m west of it (heard to be hovering).
    cfg = AgentConfig(
        aircraft_id=0, team_size=2, area_min=(0.0, 0.0), area_max=(60.0, 60.0),
        speed_mps=5.0, guidance=GuidanceParams(give_way_m=45.72),
    )  # fmt: skip
    a = Agent(cfg)
    on = np.array([30.0 + cfg.guidance.loiter_radius_m, 30.0])
    a.sense(0.0, State(position=[*on, 22.86]))
    a.mode = Mode.LOITER
    loiter = a.handlers[Mode.LOITER]
    orbit = loiter.command(0.5, a.estimate, 25.0).velocity_xy
    assert orbit[1] > 0  # nobody busy heard: the orbit
    a.receive(0.5, encode(StateReport(1, 0, 0.5, (on[0] - 10.0, 30.0, 22.86), (0, 0, 0), 0.0)))
    a.receive(0.5, encode(ModeReport(1, 1, 0.5, "SEARCH")))
    v = loiter.command(1.0, a.estimate, 25.0).velocity_xy
    assert v[0] > 0 and abs(v[1]) < 1e-9  # straight away from it, off the orbit
    a.receive(1.5, encode(ModeReport(1, 2, 1.5, "LOITER")))
    np.testing.assert_allclose(loiter.command(2.0, a.estimate, 25.0).velocity_xy, orbit)


def test_modes_that_compute_hover_at_the_commanded_altitude():
    a = agent()
    for mode in (Mode.FIND_BLDGS, Mode.SELECT_NEXT):
        c = a.handlers[mode].command(0.0, a.estimate, 30.0)
        np.testing.assert_array_equal(c.velocity_xy, [0.0, 0.0])
        assert (c.altitude, c.yaw) == (30.0, None)


def _searching_with_a_rival(rival_xy, *, yield_claims: bool, own_id: int = 1) -> Agent:
    """Aircraft ``own_id`` at (5, 5) searching building 0 (centre (15, 30)) when the
    other aircraft's report arrives: it claims building 0 too, from ``rival_xy``."""
    cfg = AgentConfig(
        aircraft_id=own_id, team_size=2, area_min=(0.0, 0.0), area_max=(60.0, 60.0),
        speed_mps=5.0, search=SearchParams(yield_claims=yield_claims),
    )  # fmt: skip
    a = Agent(cfg)
    a.sense(0.0, State(position=[5.0, 5.0, 22.86]))
    a.mode = Mode.FIND_BLDGS
    leader = 1 - own_id
    a.receive(1.0, encode(BuildingList(leader, 5, 1.0, records(2))))
    assert a.plan(1.5) and a.mode is Mode.SEARCH and a.claim == 0
    x, y = rival_xy
    a.receive(2.0, encode(StateReport(leader, 6, 2.0, (x, y, 22.86), (0.0, 0.0, 0.0), 0.0)))
    a.receive(2.0, encode(SearchClaim(leader, 7, 2.0, 0)))
    a.sense(2.5, State(position=[5.0, 5.0, 22.86]))
    a.plan(2.5)
    return a


def test_a_search_claimed_by_a_nearer_teammate_is_left_to_it():
    a = _searching_with_a_rival((15.0, 40.0), yield_claims=True)  # 10 m from the centre
    assert a.mode is Mode.SELECT_NEXT or a.claim == 1  # gave 0 up (and may take 1)
    assert "building 0 left to aircraft 0" in [tr.reason for tr in a.transitions]
    assert a.claim != 0 and 0 not in a.searched
    # The paper's rule keeps searching what it claimed.
    b = _searching_with_a_rival((15.0, 40.0), yield_claims=False)
    assert b.mode is Mode.SEARCH and b.claim == 0


def test_a_search_is_kept_against_a_farther_claimant_and_within_the_margin_by_id():
    far = _searching_with_a_rival((60.0, 60.0), yield_claims=True)  # 52 m off, own 27 m
    assert far.mode is Mode.SEARCH and far.claim == 0
    # Within 10 m of each other's distance: the lower id keeps it, whoever is nearer.
    level = _searching_with_a_rival((15.0, 3.0), yield_claims=True)  # 27 m, own 26.9 m
    assert level.claim != 0
    low = _searching_with_a_rival((15.0, 3.0), yield_claims=True, own_id=0)
    assert low.mode is Mode.SEARCH and low.claim == 0


def _waiting_behind_a_free_teammate(claim: int | None) -> tuple[Agent, list[float]]:
    """Aircraft 1 at (5, 5) in SELECT_NEXT with building 0 (centre (15, 30)) open; aircraft
    0, nearer it at (15, 28), reports itself choosing every second (claiming ``claim``)
    and never takes the place (its picture has it searched). Returns the agent and the
    times it planned while still waiting."""
    cfg = AgentConfig(
        aircraft_id=1, team_size=2, area_min=(0.0, 0.0), area_max=(60.0, 60.0), speed_mps=5.0
    )
    a = Agent(cfg)
    a.sense(0.0, State(position=[5.0, 5.0, 22.86]))
    a.mode = Mode.SELECT_NEXT
    a.mission.buildings = [bh.from_record(r, a.map_grid.cell_area) for r in records(1)]
    waited = []
    for k in range(1, 60):
        t = float(k)
        mode = "SELECT_NEXT" if claim is None else "SEARCH"
        frames = encode(StateReport(0, 3 * k, t, (15.0, 28.0, 22.86), (0.0, 0.0, 0.0), 0.0))
        frames += encode(ModeReport(0, 3 * k + 1, t, mode))
        if claim is not None:
            frames += encode(SearchClaim(0, 3 * k + 2, t, claim))
        a.receive(t, frames)
        a.sense(t + 0.5, State(position=[5.0, 5.0, 22.86]))
        a.plan(t + 0.5)
        if a.mode is not Mode.SELECT_NEXT:
            break
        waited.append(t + 0.5)
    return a, waited


def test_a_place_left_to_a_free_teammate_that_never_takes_it_is_taken_after_the_timeout():
    a, waited = _waiting_behind_a_free_teammate(claim=None)
    timeout = a.config.search.claim_timeout_s
    # Exception 2 holds for the claim timeout from the first wait, then lapses.
    assert waited[0] == 1.5 and waited[-1] == pytest.approx(1.5 + timeout - 1.0)
    assert a.mode is Mode.SEARCH and a.claim == 0
    # A place the teammate claims stays its own, however long the wait.
    b, waited = _waiting_behind_a_free_teammate(claim=0)
    assert b.mode is Mode.SELECT_NEXT and len(waited) == 59
