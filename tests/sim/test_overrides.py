"""Parameters by dotted name, as experiment specs give them."""

import pytest

from swarmsearch.sim.build import build_simulation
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
