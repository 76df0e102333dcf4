"""Whole missions with searching while mapping (``--search-while-mapping``)."""

from __future__ import annotations

import math

import pytest

from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec


def fly(**kw) -> tuple[object, dict]:
    spec = RunSpec(scenario="mckenna", aircraft=2, seed=0, search_while_mapping=True, **kw)
    sim = build_simulation(spec)
    return sim, sim.run().to_dict()


def test_the_command_line_flag():
    from swarmsearch.cli.main import build_parser
    from swarmsearch.cli.mission import run_spec_from_args

    parser = build_parser()
    on = run_spec_from_args(parser.parse_args(["run", "--search-while-mapping"]))
    off = run_spec_from_args(parser.parse_args(["run"]))
    assert on.search_while_mapping and not off.search_while_mapping


def test_the_spec_key_and_its_document():
    assert "search_while_mapping" not in RunSpec().to_dict()  # the paper's run: unchanged
    spec = RunSpec.from_point({"search_while_mapping": True})
    assert spec.search_while_mapping and spec.to_dict()["search_while_mapping"] is True
    assert RunSpec.from_dict(spec.to_dict()) == spec


def test_early_searches_are_not_repeated_and_count_once_the_list_is_known():
    sim, d = fly(fugitive="none")
    assert d["outcome"] == "LOITER"
    # The mapping ends when MAP is left for FIND_BLDGS, not for an early search.
    ends = [next(tr["t"] for tr in per if tr["to"] == "FIND_BLDGS") for per in d["transitions"]]
    assert d["mapping_time_s"] == max(ends)
    early = [e for per in d["early_searches"] for e in per]
    assert len(early) >= 2 and all(len(per) >= 1 for per in d["early_searches"])
    # No building was searched early by both (the messages got through).
    for i, a in enumerate(early):
        for b in early[i + 1 :]:
            assert math.dist(a["center_xy"], b["center_xy"]) > 6.096
    # Each matched one listed building, which everyone counts as searched and nobody
    # searched again after the list.
    matched = [e["matched"] for e in early]
    assert len(set(matched)) == len(matched) and all(m >= 0 for m in matched)
    for agent, order in zip(sim.agents, d["search_order"], strict=True):
        assert set(matched) <= agent.mission.searched
        assert not set(matched) & set(order)
    sep = d["separation"]
    assert sep["min_m"] >= 0.95 * sep["commanded_m"]


def test_the_fugitive_found_in_an_early_search_sends_the_team_to_corral():
    # Building 12 (54, 30) is searched early by aircraft 1 in the run above.
    _, d = fly(fugitive=12, max_time_s=400.0)
    assert d["outcome"] == "CORRAL" and d["fugitive"]["found_by"] == 1
    modes = [[tr["to"] for tr in per] for per in d["transitions"]]
    assert all(m[-1] == "CORRAL" for m in modes)
    assert "FIND_BLDGS" not in modes[1]  # found before its mapping ended


@pytest.mark.parametrize("loss", [1.0])
def test_with_every_message_lost_the_mission_still_completes(loss):
    sim, d = fly(fugitive=12, loss=loss, max_time_s=600.0)
    assert d["outcome"] == "CORRAL"
    assert d["comms"] is not None
    assert all(a.team.in_contact(d["mission_time_s"], timeout_s=5.0) == [] for a in sim.agents)
