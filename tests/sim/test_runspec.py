"""RunSpec: one description of a mission, checked when it is made."""

from __future__ import annotations

import pytest

from swarmsearch.errors import InputError
from swarmsearch.paper import DEFAULT_SPEED_MPS, FT_M
from swarmsearch.sim.runspec import RunSpec, speed_mps


def test_speed_in_either_unit_and_the_default():
    assert speed_mps() == DEFAULT_SPEED_MPS
    assert speed_mps(fts=10.0) == 10.0 * FT_M
    assert speed_mps(mps=4.0) == 4.0
    with pytest.raises(InputError, match="not both"):
        speed_mps(mps=4.0, fts=10.0)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"scenario": ""}, "scenario"),
        ({"aircraft": 0}, "aircraft"),
        ({"aircraft": True}, "aircraft"),
        ({"aircraft": 255}, "aircraft"),  # MAVLink system ids 1-254
        ({"sensors": ("sonar",)}, "sensors"),
        ({"sensors": ()}, "sensors"),
        ({"speed_mps": float("nan")}, "speed"),
        ({"speed_mps": -1.0}, "speed"),
        ({"seed": -1}, "seed"),
        ({"loss": 1.5}, "loss"),
        ({"latency_s": -0.1}, "latency"),
        ({"bandwidth_bps": 0.0}, "bandwidth"),
        ({"nav": "rtk"}, "nav"),
        ({"strategy": "spiral"}, "strategy"),
        ({"fugitive": 1.5}, "fugitive"),
        ({"fugitive_emerges": "never"}, "fugitive_emerges"),
        ({"max_time_s": 0.0}, "max_time"),
        ({"overrides": (("standoff_m", 7.0),)}, "overrides"),
    ],
)
def test_each_impossible_field_is_named(kwargs, field):
    with pytest.raises(InputError) as info:
        RunSpec(**kwargs)
    assert info.value.field == field
    assert "\n" not in str(info.value)


def test_the_spec_is_frozen_and_its_overrides_sorted():
    spec = RunSpec(overrides={"search.standoff_m": 7.0, "aimpoint.view_range_m": 50.0})
    assert spec.overrides == (("aimpoint.view_range_m", 50.0), ("search.standoff_m", 7.0))
    with pytest.raises(AttributeError):
        spec.seed = 3  # type: ignore[misc]
    later = spec.with_overrides({"search.standoff_m": 9.0})
    assert (
        later.override_map["search.standoff_m"] == 9.0
        and spec.override_map["search.standoff_m"] == 7.0
    )


def test_a_sweep_point_becomes_the_same_spec_as_the_flags_would():
    point = {
        "scenario": "tiny",
        "seed": 4,
        "speed_fts": 15,
        "aircraft": 2,
        "sensors": "laser,camera",
        "network": "serial-900mhz",
        "loss": 0.1,
        "latency": 0.2,
        "bandwidth": 9600.0,
        "nav": "gps",
        "strategy": "frontier",
        "fugitive": 1,
        "fugitive_emerges": "any",
        "max_time": 300,
        "search.standoff_m": 7.0,
    }
    spec = RunSpec.from_point(point)
    assert spec == RunSpec(
        scenario="tiny",
        seed=4,
        speed_mps=15 * FT_M,
        aircraft=2,
        sensors=("laser", "camera"),
        network="serial-900mhz",
        loss=0.1,
        latency_s=0.2,
        bandwidth_bps=9600.0,
        nav="gps",
        strategy="frontier",
        fugitive=1,
        fugitive_emerges="any",
        max_time_s=300.0,
        overrides=(("search.standoff_m", 7.0),),
    )
    doc = spec.to_dict()
    assert doc["sensors"] == ["laser", "camera"] and doc["overrides"] == {"search.standoff_m": 7.0}
    assert RunSpec.from_point({"scenario": "tiny", "seed": 0}) == RunSpec(scenario="tiny")


def test_a_key_file_implies_signing_and_only_its_path_is_held():
    assert RunSpec().sign is False and RunSpec().to_dict()["sign"] is False
    spec = RunSpec(key_file="keys/team.key")
    assert spec.sign is True and spec.to_dict()["key_file"] == "keys/team.key"
    with pytest.raises(InputError, match="key: expected the path of a key file"):
        RunSpec(key_file="  ")
    with pytest.raises(InputError, match="sign: expected true or false"):
        RunSpec(sign="yes")


def test_the_largest_team_is_the_radios_id_space():
    # 254 aircraft are ids 0-253, MAVLink system ids 1-254 (0 is the broadcast id, 255
    # the ground station's). A spec refuses one more; so does a scenario that lists more.
    from dataclasses import replace

    from swarmsearch.sim.build import build_simulation, load_world
    from swarmsearch.sim.runspec import MAX_TEAM
    from swarmsearch.world.variants import with_aircraft_count

    assert MAX_TEAM == 254 and RunSpec(aircraft=254).aircraft == 254
    with pytest.raises(InputError, match="from 1 to 254"):
        RunSpec(aircraft=255)
    world = load_world("tiny")
    crowded = replace(world, scenario=with_aircraft_count(world.scenario, 255))
    with pytest.raises(InputError, match=r"at most 254 aircraft .* got 255 in the scenario"):
        build_simulation(RunSpec(scenario="tiny", max_time_s=1.0), world=crowded)
