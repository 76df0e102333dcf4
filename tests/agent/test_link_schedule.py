"""AgentLink's send schedule: how often results go out."""

from __future__ import annotations

import pytest

from swarmsearch.agent.link import AgentLink, LinkSchedule
from swarmsearch.comms.decoder import Decoder
from swarmsearch.comms.messages import SearchResult
from swarmsearch.comms.terrain_cells import grid_id
from swarmsearch.mapping.height_map import HeightMap


def _results_sent(link: AgentLink, until_s: float, dt: float = 0.1) -> list[float]:
    """Times (s) at which ``link`` sent a SearchResult, stepping it every ``dt``."""
    hm = HeightMap.covering((0.0, 0.0), (30.0, 30.0))
    rx = Decoder(own_id=9, grid_id=grid_id(hm.grid))
    times = []
    for k in range(round(until_s / dt) + 1):
        t = k * dt
        frames = link.frames(
            t, position=(1.0, 2.0, 22.9), velocity=(0.0, 0.0, 0.0), heading=0.0,
            mode="CORRAL", aimpoint=None, claim=None,
        )  # fmt: skip
        times += [round(t, 6) for m in rx.feed_frames(frames) if isinstance(m, SearchResult)]
    return times


def _link() -> AgentLink:
    hm = HeightMap.covering((0.0, 0.0), (30.0, 30.0))
    return AgentLink(0, hm, LinkSchedule(repeat_s=1.0, result_repeats=3, found_period_s=5.0))


def test_a_search_result_is_sent_result_repeats_times():
    link = _link()
    link.queue_result(0.0, SearchResult(0, 0, 0.0, 4, False, None))
    assert _results_sent(link, 30.0) == [0.0, 1.0, 2.0]


def test_the_own_sighting_is_sent_for_as_long_as_the_aircraft_holds_over_him():
    # Three sends a second apart, then one every found_period_s: at 90 % loss three
    # sends all fail one time in four, and the sighting is what ends the others' search.
    link = _link()
    link.announce_found(0.0, SearchResult(0, 0, 0.0, 4, True, (1.0, 2.0, 0.0)))
    assert _results_sent(link, 30.0) == [0.0, 1.0, 2.0, 7.0, 12.0, 17.0, 22.0, 27.0]


def test_found_period_must_be_positive():
    with pytest.raises(ValueError, match="found_period_s"):
        LinkSchedule(found_period_s=0.0)
