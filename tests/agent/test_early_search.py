"""Searching while mapping (agent/early_search.py): the rule, the claims, the matching."""

from __future__ import annotations

import numpy as np
import pytest

from swarmsearch.agent import Agent, AgentConfig
from swarmsearch.agent.early_search import (
    EARLY_ID_BASE,
    complete_blobs,
    early_centre,
    early_id,
    matches,
)
from swarmsearch.agent.modes import Mode
from swarmsearch.agent.search import EarlySearchParams
from swarmsearch.comms.messages import (
    BuildingList,
    BuildingRecord,
    ModeReport,
    SearchClaim,
    SearchResult,
    StateReport,
)
from swarmsearch.errors import ParameterError
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning.buildings import DetectedBuilding

Z = 22.86
# The synthetic map: flat ground at 0 m, one 6 m roof over area cells rows 3-5, cols
# 3-6 (x 9.1-21.3 m, y 9.1-18.3 m), the south half of the area (and the margin south
# of it) observed, the north half unknown.
ROOF = (slice(3, 6), slice(3, 7))
CENTRE = (15.24, 13.716)


def make_agent(aircraft_id: int = 0, *, on: bool = True, **params) -> Agent:
    early = EarlySearchParams(enabled=on, max_share=1e6, min_coverage=0.0, **params)
    cfg = AgentConfig(aircraft_id=aircraft_id, team_size=2, area_min=(0.0, 0.0),
                      area_max=(60.0, 60.0), speed_mps=6.0, early_search=early)  # fmt: skip
    a = Agent(cfg)
    hm = a.height_map
    height = np.zeros(hm.grid.shape)
    rows, cols = a._area
    roof = (slice(rows.start + ROOF[0].start, rows.start + ROOF[0].stop),
            slice(cols.start + ROOF[1].start, cols.start + ROOF[1].stop))  # fmt: skip
    height[roof] = 6.0
    seen = np.zeros(hm.grid.shape, bool)
    seen[: rows.start + 10, :] = True  # the area's south half and everything south of it
    idx = np.flatnonzero(seen)
    hm.merge_cells(idx, height.ravel()[idx], np.full(idx.size, 0.01), np.zeros(idx.size))
    a.sense(10.0, est(20.0, 30.0))
    return a


def est(x: float, y: float):
    from swarmsearch.vehicles.state import State

    return State(position=np.array([x, y, Z]), velocity=np.zeros(3))


def record(b: int = 0) -> BuildingRecord:
    return BuildingRecord(b, CENTRE, 12.2, 9.1, 0.0, 6.0)


def test_ids_name_the_centre_cell_of_the_area_grid():
    area = GridSpec((0.0, 0.0), 3.048, (20, 20))
    eid = early_id(area, np.array(CENTRE))
    assert eid == EARLY_ID_BASE + 4 * 20 + 5
    assert np.allclose(early_centre(area, eid), [16.764, 13.716])
    assert early_centre(area, 3) is None  # a list id
    assert early_id(area, np.array([-1.0, 5.0])) is None  # outside the area


def test_a_blob_touching_unknown_ground_is_not_complete():
    h = np.zeros((8, 8))
    h[1:3, 1:3] = 6.0  # complete
    h[5:7, 5:7] = 6.0  # an unknown cell next to it
    seen = np.ones((8, 8), bool)
    seen[4, 7] = False
    done = complete_blobs(h, seen, np.zeros((8, 8)), threshold_m=3.0, margin_cells=1)
    assert done[1:3, 1:3].all() and not done[5:7, 5:7].any()
    # and a blob at the map's edge never is (the map may end inside a building)
    h[0, 0] = 6.0
    assert not complete_blobs(h, seen, np.zeros((8, 8)), threshold_m=3.0, margin_cells=1)[0, 0]


def test_matching_needs_the_centre_inside_the_rectangle_and_near_its_centre():
    b = DetectedBuilding(7, np.array(CENTRE), 12.2, 9.1, 0.0, 6.0, 111.0, 12, 6.0)
    assert matches([b], np.array([16.764, 13.716]), match_m=6.096, cell_m=3.048) == 7
    assert matches([b], np.array([30.0, 13.716]), match_m=6.096, cell_m=3.048) is None


def test_the_option_is_off_by_default_and_checked():
    assert AgentConfig(0, (0.0, 0.0), (10.0, 10.0), 5.0).early_search.enabled is False
    with pytest.raises(ParameterError):
        EarlySearchParams(margin_cells=0)


def test_a_complete_building_is_searched_before_the_area_is_mapped_only_when_on():
    off = make_agent(on=False)
    off.plan(10.0)
    assert off.mode is Mode.MAP and off.early is None
    on = make_agent()
    on.plan(10.0)
    assert on.mode is Mode.SEARCH
    assert on.transitions[-1].reason.startswith("searching early at (15.2, 13.7) m")
    assert on.mission.claim == early_id(on.area_grid, np.array(CENTRE))
    assert on.mission.buildings is None  # no list yet: the phase order changed


def test_an_early_search_done_counts_as_searched_once_the_list_is_known():
    a = make_agent()
    a.plan(10.0)
    a.mission.loop.waypoint = len(a.mission.loop.path)  # (flown: every waypoint passed)
    a.plan(40.0)
    assert a.mode is Mode.MAP and a.transitions[-1].reason.endswith("m done")
    assert a.mission.claim is None and a.mission.searched == set()
    # The list arrives (here: the own detection, as the lowest id in contact).
    change = a.handlers[Mode.FIND_BLDGS].plan(41.0, a.estimate)
    assert change.target is Mode.SELECT_NEXT and len(a.mission.buildings) == 1
    assert a.mission.searched == {0}
    assert a.early.log[0]["matched"] == 0


@pytest.mark.parametrize("list_first", [False, True])
def test_a_heard_early_result_marks_the_listed_building(list_first):
    a = make_agent(1)
    eid = early_id(a.area_grid, np.array(CENTRE))
    result = SearchResult(0, 5, 30.0, eid, False, None)
    listed = BuildingList(0, 6, 31.0, (record(0), BuildingRecord(1, (45.0, 45.0), 9, 9, 0, 5)))
    if not list_first:
        a._handle(30.0, result)
        assert a.mission.searched == set()  # not a list id
    a._find.offer(listed)
    a.handlers[Mode.FIND_BLDGS].plan(31.0, a.estimate)
    if list_first:
        a._handle(32.0, result)
    assert a.mission.searched == {0}


def hear_claim(a: Agent, sender: int, eid: int, t: float) -> None:
    a.team.hear(t, StateReport(sender, 0, t, (40.0, 20.0, Z), (0.0, 0.0, 0.0), 0.0))
    a.team.hear(t, ModeReport(sender, 1, t, "SEARCH"))
    a.team.hear(t, SearchClaim(sender, 2, t, eid))


def test_a_building_claimed_early_by_another_aircraft_is_left_to_it():
    a = make_agent(1)
    hear_claim(a, 0, early_id(a.area_grid, np.array(CENTRE)), 9.5)
    a.plan(10.0)
    assert a.mode is Mode.MAP


def test_of_two_early_claims_on_one_building_the_lower_id_keeps_it():
    hi, lo = make_agent(1), make_agent(0)
    hi.plan(10.0)
    lo.plan(10.0)
    assert hi.mode is Mode.SEARCH and lo.mode is Mode.SEARCH  # before hearing each other
    hear_claim(hi, 0, lo.mission.claim, 10.2)
    hear_claim(lo, 1, hi.mission.claim, 10.2)
    hi.plan(11.0)
    lo.plan(11.0)
    assert hi.mode is Mode.MAP and hi.transitions[-1].reason.endswith("left to aircraft 0")
    assert lo.mode is Mode.SEARCH


def test_the_lowest_id_ends_its_early_loop_when_a_teammate_waits_for_the_list():
    a = make_agent(0)
    a.plan(10.0)
    a.team.hear(10.5, ModeReport(1, 0, 10.5, "FIND_BLDGS"))
    a.plan(11.0)
    assert a.mode is Mode.MAP
    assert a.transitions[-1].reason.endswith("aircraft 1 waits for the building list")


def test_a_building_searched_early_by_another_is_left_to_it_once_the_list_is_known():
    a = make_agent(1)
    eid = early_id(a.area_grid, np.array(CENTRE))
    hear_claim(a, 0, eid, 30.0)  # aircraft 0 flies building 0's loop early
    listed = BuildingList(0, 6, 31.0, (record(0), BuildingRecord(1, (45.0, 45.0), 9, 9, 0, 5)))
    a._find.offer(listed)
    a.handlers[Mode.FIND_BLDGS].plan(31.0, a.estimate)
    view = a.handlers[Mode.SELECT_NEXT].claim_namer.listed_claims(a.team.sequencing_view())
    assert view[0].claim == 0  # the early claim, by the list's id
    assert a.team.sequencing_view()[0].claim == eid  # (the team's own record unchanged)
    # Own-ship stands at building 0 (nearer than aircraft 0), yet leaves it to the
    # aircraft searching it early and takes building 1.
    change = a.handlers[Mode.SELECT_NEXT].plan(31.5, est(*CENTRE))
    assert change is not None and change.target is Mode.SEARCH
    assert a.mission.claim == 1


def test_an_early_claim_matching_no_listed_building_is_no_claim():
    a = make_agent(1)
    hear_claim(a, 0, early_id(a.area_grid, np.array([40.0, 10.0])), 30.0)
    a._find.offer(BuildingList(0, 6, 31.0, (record(0),)))
    a.handlers[Mode.FIND_BLDGS].plan(31.0, a.estimate)
    view = a.handlers[Mode.SELECT_NEXT].claim_namer.listed_claims(a.team.sequencing_view())
    assert view[0].claim is None
