"""Team: one record per other aircraft, built from its messages only."""

from __future__ import annotations

import numpy as np

from swarmsearch.agent.team import OtherShip, Team
from swarmsearch.comms.messages import (
    MappingAimpoint,
    ModeReport,
    SearchClaim,
    StateReport,
    TerrainUpdate,
)


def state(sender: int, t: float, xy: tuple[float, float], v: tuple[float, float] = (0, 0)):
    return StateReport(sender, 0, t, (xy[0], xy[1], 22.0), (v[0], v[1], 0.0), 0.0)


def terrain(sender: int, t: float) -> TerrainUpdate:
    return TerrainUpdate(
        sender, 0, t, np.array([3]), np.array([4.0]), np.array([0.01]), np.array([t])
    )


def test_every_message_counts_as_contact_but_only_a_state_locates():
    team = Team()
    team.hear(1.0, terrain(2, 0.9))
    assert len(team) == 1 and team[2].heard_t == 1.0
    assert team.in_contact(3.0, timeout_s=5.0) == [2]
    assert team.located == [] and team.sequencing_view() == {}
    assert team[2].position is None and team[2].mapping  # nothing said: still mapping
    # A late delivery of an older message does not move the last contact back.
    team.hear(4.0, state(2, 3.9, (5.0, 6.0)))
    team.hear(2.0, ModeReport(2, 1, 1.5, "MAP"))
    assert team[2].heard_t == 4.0
    assert team.in_contact(9.0, timeout_s=5.0) == [2]
    assert team.in_contact(9.1, timeout_s=5.0) == []


def test_broadcast_states_in_the_order_first_located_not_by_id():
    team = Team()
    team.hear(0.5, ModeReport(1, 0, 0.4, "MAP"))  # heard first, located last
    team.hear(1.0, state(3, 0.9, (30.0, 0.0), (1.0, 2.0)))
    team.hear(1.1, state(1, 1.0, (10.0, 0.0)))
    team.hear(2.0, state(3, 1.9, (31.0, 2.0), (1.0, 2.0)))  # a newer state keeps the place
    p, v, rt = team.broadcast_states()
    np.testing.assert_array_equal(p, [[31.0, 2.0], [10.0, 0.0]])
    np.testing.assert_array_equal(v, [[1.0, 2.0], [0.0, 0.0]])
    np.testing.assert_array_equal(rt, [1.9, 1.0])
    assert [s.aircraft_id for s in team.located] == [3, 1]
    assert [s.aircraft_id for s in team] == [1, 3]  # every ship, in the order first heard


def test_empty_team_has_empty_state_arrays():
    p, v, rt = Team().broadcast_states()
    assert p.shape == (0, 2) and v.shape == (0, 2) and rt.shape == (0,)


def test_a_claim_is_dropped_when_the_aircraft_leaves_the_search():
    team = Team()
    team.hear(1.0, state(1, 1.0, (0.0, 0.0)))
    team.hear(1.0, ModeReport(1, 1, 1.0, "SELECT_NEXT"))
    team.hear(1.2, SearchClaim(1, 2, 1.2, 7))
    team.hear(1.4, ModeReport(1, 3, 1.4, "SEARCH"))  # still searching: the claim holds
    assert team[1].claim == 7
    view = team.sequencing_view()[1]
    assert (view.claim, view.choosing, view.report_t, view.position_xy) == (
        7,
        True,
        1.0,
        (0.0, 0.0),
    )
    team.hear(2.0, ModeReport(1, 4, 2.0, "CORRAL"))
    assert team[1].claim is None and not team.sequencing_view()[1].choosing
    team.hear(2.5, SearchClaim(1, 5, 2.5, None))  # a released claim
    assert team[1].claim is None


def test_mapping_aimpoints_of_fresh_announcements_by_aircraft_still_mapping():
    team = Team()
    team.hear(1.0, MappingAimpoint(1, 0, 1.0, (10.0, 20.0)))  # no mode heard: mapping
    team.hear(1.0, MappingAimpoint(2, 0, 1.0, (30.0, 40.0)))
    team.hear(1.0, ModeReport(2, 1, 1.0, "MAP"))
    team.hear(1.0, MappingAimpoint(3, 0, 1.0, (50.0, 60.0)))
    team.hear(1.0, ModeReport(3, 1, 1.0, "FIND_BLDGS"))  # mapping over: its aim is free
    got = team.mapping_aimpoints(4.0, timeout_s=5.0)
    assert [a.tolist() for a in got] == [[10.0, 20.0], [30.0, 40.0]]
    team.hear(5.0, MappingAimpoint(2, 2, 5.0, (31.0, 41.0)))
    got = team.mapping_aimpoints(7.0, timeout_s=5.0)  # aircraft 1's announcement is stale
    assert [a.tolist() for a in got] == [[31.0, 41.0]]


def test_mapping_positions_of_located_aircraft_still_mapping_and_in_contact():
    team = Team()
    team.hear(1.0, state(1, 0.9, (10.0, 20.0)))  # no mode heard: mapping
    team.hear(1.0, state(2, 0.9, (30.0, 40.0)))
    team.hear(1.0, ModeReport(2, 1, 1.0, "SEARCH"))  # mapping over: left out
    team.hear(1.0, MappingAimpoint(3, 0, 1.0, (5.0, 5.0)))  # heard but never located
    team.hear(4.0, state(4, 3.9, (50.0, 60.0)))
    assert team.mapping_positions(5.0, timeout_s=5.0) == {1: (10.0, 20.0), 4: (50.0, 60.0)}
    assert team.mapping_positions(7.0, timeout_s=5.0) == {4: (50.0, 60.0)}  # 1 is silent


def test_other_ship_record():
    ship = OtherShip(4)
    assert ship.heard_t == -np.inf and ship.mapping
    ship.mode = "SEARCH"
    assert not ship.mapping


def test_a_claim_is_dropped_when_its_holder_reports_choosing_again():
    # The release (a claim of no place) is sent once and may be lost; the holder's
    # mode is repeated every second, and an aircraft choosing holds no claim.
    team = Team()
    team.hear(1.0, state(1, 1.0, (0.0, 0.0)))
    team.hear(1.2, SearchClaim(1, 2, 1.2, 7))
    team.hear(1.3, ModeReport(1, 1, 1.0, "SELECT_NEXT"))  # from before the claim, late
    assert team[1].claim == 7 and team[1].claim_t == 1.2
    team.hear(9.0, ModeReport(1, 3, 9.0, "SEARCH"))  # searching: it holds
    assert team[1].claim == 7
    team.hear(12.0, ModeReport(1, 4, 12.0, "SELECT_NEXT"))  # its release was lost
    assert team[1].claim is None and team.sequencing_view()[1].claim is None
    team.hear(13.0, SearchClaim(1, 5, 13.0, 8))
    team.hear(13.0, ModeReport(1, 6, 13.0, "SEARCH"))
    assert team[1].claim == 8
