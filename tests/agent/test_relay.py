"""``LinkSchedule.relay_results``: a search result passed on once, beyond the radio's range."""

from __future__ import annotations

import pytest

from swarmsearch.agent.link import AgentLink, LinkSchedule
from swarmsearch.comms.encoding import encode
from swarmsearch.comms.messages import SearchResult
from swarmsearch.errors import ParameterError
from swarmsearch.mapping.height_map import HeightMap
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec


def link(i: int, **schedule) -> AgentLink:
    hm = HeightMap.covering((0.0, 0.0), (30.0, 30.0))
    return AgentLink(i, hm, LinkSchedule(**schedule))


def results(sender: AgentLink, t: float) -> list[SearchResult]:
    """The search results ``sender`` sends at ``t``, as a teammate decodes them."""
    frames = sender.frames(
        t, position=(1.0, 2.0, 22.9), velocity=(0.0, 0.0, 0.0), heading=0.0, mode="SEARCH",
        aimpoint=None, claim=None,
    )  # fmt: skip
    return [m for m in link(99).decode(frames) if isinstance(m, SearchResult)]


def test_a_result_goes_on_under_the_own_id_with_its_own_time():
    b = link(1, relay_results=True)
    heard = SearchResult(0, 17, 40.0, 7, False, None)  # aircraft 0 searched building 7
    assert b.relay(41.0, heard)
    sent = [results(b, t) for t in (41.0, 42.0, 43.0, 44.0)]
    assert [len(s) for s in sent] == [1, 1, 1, 0]  # result_repeats = 3 sends, 1 s apart
    m = sent[0][0]
    assert (m.sender, m.building_id, m.found, m.t) == (1, 7, False, 40.0)


def test_each_result_once_its_repeats_and_echoes_not_again():
    b = link(1, relay_results=True)
    assert b.relay(41.0, SearchResult(0, 17, 40.0, 7, False, None))
    assert not b.relay(42.0, SearchResult(0, 18, 41.0, 7, False, None))  # its repeat
    assert not b.relay(42.5, SearchResult(2, 5, 40.0, 7, False, None))  # another's relay
    assert b.relay(42.5, SearchResult(0, 19, 42.0, 8, False, None))  # another building
    # A new search of the same building (a moving fugitive's re-search) goes on again.
    assert b.relay(200.0, SearchResult(3, 4, 199.0, 7, False, None))
    # The own result, echoed back by a teammate's relay, is not passed on.
    b.queue_result(300.0, SearchResult(1, 0, 300.0, 9, False, None))
    assert not b.relay(301.0, SearchResult(2, 6, 300.0, 9, False, None))


def test_off_by_default_nothing_is_relayed():
    a = link(1)
    assert not a.relay(41.0, SearchResult(0, 17, 40.0, 7, False, None))
    assert results(a, 41.0) == []


def test_a_relay_flag_that_is_not_a_bool_is_one_line():
    with pytest.raises(ParameterError, match="relay_results"):
        LinkSchedule(relay_results="yes")


@pytest.mark.parametrize("relay", [False, True])
def test_an_agent_that_hears_a_result_notes_it_and_relays_it_when_asked(relay):
    spec = RunSpec(scenario="tiny", aircraft=2, seed=0, max_time_s=60)
    sim = build_simulation(spec.with_overrides({"link.relay_results": relay}))
    for _ in range(25):
        sim.step()
    a, t = sim.agents[0], sim.t
    a.receive(t, encode(SearchResult(5, 3, t - 0.5, 2, False, None)))  # from afar
    assert 2 in a.mission.searched
    sent = [m for m in link(99).decode(a.link.frames(
        t, position=(1.0, 2.0, 22.9), velocity=(0.0, 0.0, 0.0), heading=0.0, mode="MAP",
        aimpoint=None, claim=None,
    )) if isinstance(m, SearchResult)]  # fmt: skip
    assert [(m.sender, m.building_id, m.t) for m in sent] == ([(0, 2, t - 0.5)] if relay else [])
