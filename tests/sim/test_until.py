"""Runs that stop once mapped (``until = "mapped"``): the mapping study's runs."""

from __future__ import annotations

import pytest

from swarmsearch.errors import InputError
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec

MAPPING_KEYS = ("mapping_time_s", "observed_fraction", "buildings", "transitions")


def fly(**kw) -> dict:
    return build_simulation(RunSpec(scenario="tiny", seed=3, max_time_s=900, **kw)).run().to_dict()


def test_a_mapped_run_stops_after_the_building_list_with_the_missions_figures():
    whole = fly()
    mapped = fly(until="mapped")
    assert whole["outcome"] in ("CORRAL", "LOITER")
    assert mapped["outcome"] == "MAPPED" and mapped["stop_reason"] == "mapped"
    # It stopped right after the building list, long before the mission ended ...
    end = max(tr["t"] for per in mapped["transitions"] for tr in per if tr["from"] == "FIND_BLDGS")
    assert mapped["sim_time_s"] == pytest.approx(end, abs=0.05)
    assert mapped["sim_time_s"] < whole["mission_time_s"]
    assert mapped["fugitive"]["found_time_s"] is None
    # ... and what it measured is the whole mission's, bit for bit.
    assert mapped["mapping_time_s"] == whole["mapping_time_s"]
    b_whole, b_mapped = whole["buildings"], mapped["buildings"]
    for key in ("detected", "recall", "precision", "mean_iou"):
        assert b_mapped[key] == b_whole[key], key
    for per_whole, per_mapped in zip(whole["transitions"], mapped["transitions"], strict=True):
        assert per_mapped == per_whole[: len(per_mapped)]


def test_a_team_stops_when_the_last_aircraft_has_its_list():
    d = (
        build_simulation(
            RunSpec(scenario="tiny", aircraft=2, seed=1, max_time_s=900, until="mapped")
        )
        .run()
        .to_dict()
    )
    assert d["outcome"] == "MAPPED"
    lists = [next(tr["t"] for tr in per if tr["from"] == "FIND_BLDGS") for per in d["transitions"]]
    assert d["sim_time_s"] == pytest.approx(max(lists), abs=0.05)


def test_the_field_its_document_and_its_spec_key():
    assert "until" not in RunSpec().to_dict()  # a whole mission's document is unchanged
    spec = RunSpec.from_point({"until": "mapped"})
    assert spec.until == "mapped" and spec.to_dict()["until"] == "mapped"
    assert RunSpec.from_dict(spec.to_dict()) == spec
    with pytest.raises(InputError, match="until: expected one of mission, mapped, got 'done'"):
        RunSpec(until="done")


def test_the_command_line_option():
    from swarmsearch.cli.main import build_parser
    from swarmsearch.cli.mission import run_spec_from_args

    parser = build_parser()
    assert run_spec_from_args(parser.parse_args(["run", "--until", "mapped"])).until == "mapped"
    assert run_spec_from_args(parser.parse_args(["run"])).until == "mission"
