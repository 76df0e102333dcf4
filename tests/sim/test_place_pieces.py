"""``search.max_place_m2``: a large hiding place searched in strips by several aircraft."""

from __future__ import annotations

import pytest

from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec

from .flat_town import SEARCH_OPTIONS, flat_town

# One block 110 m x 36 m (narrower than the ground estimate's 45 m window), two
# aircraft: the whole block is one aircraft's search while the other waits.
BLOCK = flat_town(
    "block", (160.0, 100.0), [((80.0, 50.0), (110.0, 36.0), 8.0)], [(-20.0, -20.0), (-20.0, 5.0)]
)

OPTIONS = SEARCH_OPTIONS


@pytest.fixture(scope="module")
def block(tmp_path_factory) -> str:
    path = tmp_path_factory.mktemp("block") / "block.toml"
    path.write_text(BLOCK)
    return str(path)


def _run(block: str, fugitive: str | None, **extra) -> dict:
    spec = RunSpec(scenario=block, seed=0, fugitive=fugitive, max_time_s=600)
    return build_simulation(spec.with_overrides({**OPTIONS, **extra})).run().to_dict()


@pytest.fixture(scope="module")
def searched(block) -> dict:
    return {m: _run(block, "none", **{"search.max_place_m2": m}) for m in (0.0, 1400.0)}


def test_both_aircraft_search_the_block_and_finish_sooner(searched):
    whole, strips = searched[0.0], searched[1400.0]
    assert whole["outcome"] == strips["outcome"] == "LOITER"
    assert whole["mapping_time_s"] == strips["mapping_time_s"]
    # Whole: one aircraft searches the one place, the other has nothing to do.
    assert sorted(len(o) for o in whole["search_order"]) == [0, 1]
    # In strips (about 4400 m^2 of search area, so three): both search, every strip is
    # searched once, and the mission ends sooner.
    orders = strips["search_order"]
    assert all(orders) and sorted(p for o in orders for p in o) == [0, 1, 2]
    assert strips["mission_time_s"] < whole["mission_time_s"] - 5.0
    assert strips["separation"]["min_m"] >= 22.86 - 0.5


def test_the_detection_is_scored_whole_and_the_places_listed(searched):
    whole, strips = searched[0.0]["buildings"], searched[1400.0]["buildings"]
    assert "places" not in whole  # off: the paper's result, no new key
    assert strips["n_detected"] == whole["n_detected"] == 1
    assert strips["mean_iou"] == whole["mean_iou"]
    assert strips["detected"] == whole["detected"]
    assert [p["id"] for p in strips["places"]] == [0, 1, 2]
    assert sum(p["area_m2"] for p in strips["places"]) == pytest.approx(
        whole["detected"][0]["area_m2"]
    )


def test_the_fugitive_in_a_strip_is_found(block):
    r = _run(block, None, **{"search.max_place_m2": 1400.0})
    assert r["outcome"] == "CORRAL"
    assert r["fugitive"]["found_time_s"] is not None
