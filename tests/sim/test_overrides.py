"""Parameters by dotted name, as experiment specs give them."""

import math

import pytest

from swarmsearch.agent.search import SearchParams
from swarmsearch.errors import InputError, ParameterError
from swarmsearch.experiments.spec import check_overrides
from swarmsearch.sensors.laser import LaserParams
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.overrides import replace_fields
from swarmsearch.sim.runspec import RunSpec
from swarmsearch.world import build_world, load_scenario


@pytest.fixture(scope="module")
def world():
    return build_world(load_scenario("tiny"))


def test_overrides_reach_every_block(world):
    sim = build_simulation(
        RunSpec(
            speed_mps=5.0,
            seed=0,
            max_time_s=1,
            overrides={
                "search.standoff_m": 7.0,
                "aimpoint.distance_weight": 0.8,
                "agent.separation_m": 30.0,
                "vehicle.yaw_rate_max_rad_s": 0.4,
                "laser.mount_pitch_deg": 28.0,
                "sim.record_rate_hz": 2.0,
                "sharing.own_trust_age_s": 10.0,
            },
        ),
        world=world,
    )
    cfg = sim.agents[0].config
    assert cfg.search.standoff_m == 7.0 and cfg.aimpoint.distance_weight == 0.8
    assert cfg.separation_m == 30.0 and cfg.sharing.own_trust_age_s == 10.0
    assert sim.vehicle_params.yaw_rate_max_rad_s == 0.4
    assert sim.laser_params.mount_pitch_deg == 28.0 and sim.config.record_rate_hz == 2.0
    # the view range the simulation derived is kept where not overridden
    assert cfg.aimpoint.view_range_m > 30.0


@pytest.mark.parametrize(
    "key, match",
    [
        ("search.no_such_field", "search.no_such_field: unknown"),
        ("warp.factor", "unknown block"),
        ("standoff_m", "expected 'block.field'"),
    ],
)
def test_unknown_parameters_are_named(world, key, match):
    with pytest.raises(ValueError, match=match):
        build_simulation(RunSpec(speed_mps=5.0, overrides={key: 1.0}), world=world)


def test_values_are_validated_by_their_dataclass(world):
    with pytest.raises(ValueError, match="standoff_m"):
        build_simulation(RunSpec(speed_mps=5.0, overrides={"search.standoff_m": -1.0}), world=world)


# -- one-line errors naming the dotted key, without building a simulation -----------------


@pytest.mark.parametrize(
    "key, value, message",
    [
        (
            "search.stand_off",
            7.0,
            "search.stand_off: unknown parameter (did you mean 'standoff_m'? expected one of",
        ),
        ("search.standoff_m", "far", 'search.standoff_m: expected a finite number, got "far"'),
        ("search.standoff_m", [7.0], "search.standoff_m: expected a finite number, got [7.0]"),
        ("search.standoff_m", True, "search.standoff_m: expected a finite number, got true"),
        ("search.standoff_m", math.nan, "search.standoff_m: expected a finite number, got nan"),
        ("search.min_cells", 2.5, "search.min_cells: expected a whole number, got 2.5"),
        ("sim.fugitive_emerges", 1, "sim.fugitive_emerges: expected a string, got 1"),
        (
            "laser.mount_offset_m",
            [1.0, 0.0],
            "laser.mount_offset_m: expected a list of 3 finite numbers, got [1.0, 0.0]",
        ),
        (
            "laser.layers_deg",
            [0.0, "up"],
            'laser.layers_deg: expected a list of finite numbers, got [0.0, "up"]',
        ),
        ("agent.aimpoint", 3, "agent.aimpoint: expected a value (a parameter block's fields"),
        ("warp.factor", 9, "warp.factor: unknown block 'warp' (expected one of: agent, aimpoint"),
        ("standoff_m", 1.0, "standoff_m: expected 'block.field'"),
    ],
)
def test_a_bad_dotted_parameter_is_an_input_error_naming_it(key, value, message):
    with pytest.raises(InputError) as err:
        check_overrides({key: value})
    assert str(err.value).startswith(message), str(err.value)
    assert err.value.field == key and "\n" not in str(err.value)


def test_a_refused_value_is_the_records_parameter_error():
    with pytest.raises(ParameterError, match=r"^SearchParams\.standoff_m: expected"):
        replace_fields(SearchParams(), {"standoff_m": -1.0}, where="search")


def test_lists_become_tuples_and_ints_stay_as_written():
    laser = replace_fields(LaserParams(), {"mount_offset_m": [1, 0, 0]}, where="laser")
    assert laser.mount_offset_m == (1, 0, 0) and isinstance(laser.mount_offset_m, tuple)
    assert replace_fields(SearchParams(), {}, where="search") == SearchParams()


def test_a_finer_map_flies_a_whole_mission(world):
    # 5 ft cells (half the paper's 10 ft): the evidence grid follows the map, the
    # terrain crosses the radio at the new resolution, and the pair finds him.
    spec = RunSpec(scenario="tiny", aircraft=2, seed=0, speed_mps=20 * 0.3048,
                   overrides={"height_map.resolution_m": 1.524})  # fmt: skip
    sim = build_simulation(spec, world=world)
    assert all(a.evidence_grid.grid.resolution == 1.524 for a in sim.agents)
    d = sim.run().to_dict()
    assert d["outcome"] == "CORRAL"
    assert d["comms"]["decode_errors"] == 0
    b = d["buildings"]
    assert b["recall"] == 1.0 and b["precision"] == 1.0
    # A cell of 1.524 m, not 3.048 m: the detections' cells are a quarter the area.
    assert {round(x["area_m2"] / x["cells"], 6) for x in b["detected"]} == {round(1.524**2, 6)}
