"""``search.tail_first``: the search that would be the team's tail is started first."""

from __future__ import annotations

import pytest

from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec

from .flat_town import SEARCH_OPTIONS, flat_town

# A 70 m x 36 m block in the east, six houses in the west, two aircraft: nearest first,
# the block is left for last (seed 1) and searched by one aircraft while the other,
# done with the houses, waits.
TOWN = flat_town(
    "tail",
    (240.0, 100.0),
    [((195.0, 50.0), (70.0, 36.0), 8.0)]
    + [((x, y), (10.0, 10.0), 7.0) for x in (25.0, 65.0, 105.0) for y in (25.0, 75.0)],
    [(-20.0, -20.0), (-20.0, 5.0)],
)
OPTIONS = SEARCH_OPTIONS


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[bool, dict]:
    path = tmp_path_factory.mktemp("tail") / "tail.toml"
    path.write_text(TOWN)
    spec = RunSpec(scenario=str(path), seed=1, fugitive="none", max_time_s=600)
    return {
        on: build_simulation(spec.with_overrides({**OPTIONS, "search.tail_first": on}))
        .run()
        .to_dict()
        for on in (False, True)
    }


def _block(doc: dict) -> int:
    return max(doc["buildings"]["detected"], key=lambda b: b["area_m2"])["id"]


def test_the_block_is_started_first_and_every_place_is_searched_sooner(runs):
    paper, tail = runs[False], runs[True]
    assert paper["outcome"] == tail["outcome"] == "LOITER"
    assert paper["mapping_time_s"] == tail["mapping_time_s"]  # the same map and list
    block = _block(tail)
    # Nearest first, the block is the last search of the aircraft that flies it ...
    assert any(order and order[-1] == block for order in paper["search_order"])
    assert not any(order and order[0] == block for order in paper["search_order"])
    # ... with the tail first it is an aircraft's first, and the mission ends sooner.
    assert any(order and order[0] == block for order in tail["search_order"])
    for doc in (paper, tail):
        searched = sorted(p for order in doc["search_order"] for p in order)
        assert searched == sorted(b["id"] for b in doc["buildings"]["detected"])
    assert tail["mission_time_s"] < paper["mission_time_s"] - 10.0
    assert tail["separation"]["min_m"] >= 22.86 - 0.5


def test_the_option_is_echoed_and_off_by_default(runs):
    assert runs[False]["parameters"]["agent"]["search"]["tail_first"] is False
    assert runs[True]["parameters"]["agent"]["search"]["tail_first"] is True
