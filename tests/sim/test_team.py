"""Teams: hand-off, a silent network, four aircraft, a lossy slow link."""

import math

import numpy as np
import pytest

from swarmsearch.agent import Agent, AgentConfig, Mode
from swarmsearch.agent.search_loop import SearchLoop
from swarmsearch.comms.codec import encode
from swarmsearch.comms.messages import StateReport
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec
from swarmsearch.sim.stop import Outcome
from swarmsearch.vehicles.state import State
from swarmsearch.world import build_world, load_scenario, with_aircraft_count


@pytest.fixture(scope="module")
def tiny_world():
    return build_world(load_scenario("tiny"))


def test_hand_off_when_the_detecting_aircraft_is_silent():
    cfg = AgentConfig(
        aircraft_id=1,
        team_size=2,
        area_min=(0.0, 0.0),
        area_max=(30.0, 30.0),
        speed_mps=5.0,
        building_list_timeout_s=20.0,
    )
    a = Agent(cfg)
    a.sense(0.0, State(position=[0.0, 0.0, 22.86]))
    a.mode = Mode.FIND_BLDGS  # its own mapping has ended

    # aircraft 0 (the lowest id, so the detecting one) is in contact but sends no list
    def hear(t):
        a.receive(t, encode(StateReport(0, int(t), t, (100.0, 0.0, 22.86), (0.0, 0.0, 0.0), 0.0)))

    hear(1.0)
    a.plan(1.0)
    assert a.mode is Mode.FIND_BLDGS and a.buildings is None  # waiting for the list
    for t in range(2, 21):
        hear(float(t))
        a.plan(float(t))
    assert a.mode is Mode.FIND_BLDGS
    hear(21.5)
    a.plan(21.5)
    assert a.buildings is not None and a.detected_self
    assert "no list from aircraft 0 within 20 s" in a.transitions[-1].reason


def test_a_network_that_delivers_nothing_leaves_each_aircraft_alone(tiny_world):
    # 200 s: aircraft 0 is in CORRAL at 93 s; aircraft 1 would map on to any limit.
    spec = RunSpec(speed_mps=6.096, seed=0, aircraft=2, max_time_s=200, network="none")
    sim = build_simulation(spec, world=tiny_world)
    r = sim.run()
    assert all(a.messages_received == 0 for a in r.agents)
    # The separation rule's fallback (docs/separation.md): aircraft 1 never hears 0 and
    # flies its altitude layer, a separation above; aircraft 0 keeps the mapping
    # altitude, maps, detects on its own and finds him. (From 45.7 m the laser sees too
    # little ground for aircraft 1 to finish mapping this small area within the limit.)
    a0, a1 = r.agents
    assert a0.detected_self and a0.mode is Mode.CORRAL
    spacing = a1.config.separation.layer_spacing_m
    assert a1.estimate.position[2] == pytest.approx(a1.config.mapping_altitude_z + spacing, abs=2)
    assert r.to_dict()["separation"]["min_3d_m"] >= r.to_dict()["separation"]["commanded_m"] - 1.0


def test_four_aircraft_finish_the_mission_and_keep_apart(tiny_world):
    r = build_simulation(
        RunSpec(speed_mps=6.096, seed=1, aircraft=4, max_time_s=900), world=tiny_world
    ).run()
    assert r.outcome is Outcome.CORRAL
    assert all(a.mode.terminal for a in r.agents)
    d = r.to_dict()
    # documented tolerance: 1 m below the commanded 75 ft
    assert d["separation"]["min_m"] >= d["separation"]["commanded_m"] - 1.0
    assert d["comms"]["decode_errors"] == 0 and d["comms"]["messages"] > 0
    # only one aircraft ran detection; the others received its list
    assert sum(a.detected_self for a in r.agents) == 1


def test_two_aircraft_share_terrain_and_map_faster_than_one(tiny_world):
    one = build_simulation(RunSpec(speed_mps=6.096, seed=0, max_time_s=600), world=tiny_world).run()
    two = build_simulation(
        RunSpec(speed_mps=6.096, seed=0, aircraft=2, max_time_s=600), world=tiny_world
    ).run()
    assert two.mapping_time_s < one.mapping_time_s
    assert all(a.terrain_cells_received > 0 for a in two.agents)


def test_lossy_slow_link_still_ends_in_corral_with_every_building(tiny_world):
    spec = RunSpec(
        speed_mps=6.096, seed=2, aircraft=2, max_time_s=900,
        network="serial-900mhz", loss=0.1, latency_s=0.2,
    )  # fmt: skip
    r = build_simulation(spec, world=tiny_world).run()
    assert r.outcome is Outcome.CORRAL
    assert r.buildings_dict()["recall"] == 1.0
    lost = sum(c.lost_frames for c in r.network.counters)
    assert lost > 0 and math.isfinite(r.mission_time_s)
    assert np.isfinite(r.to_dict()["comms"]["bytes_per_s_mean"])


def test_camera_only_aircraft_flies_the_whole_mission(tiny_world):
    from dataclasses import replace

    scenario = tiny_world.scenario
    cam = replace(scenario, aircraft=(replace(scenario.aircraft[0], sensor="camera"),))
    r = build_simulation(
        RunSpec(speed_mps=6.096, seed=0, max_time_s=900), world=build_world(cam)
    ).run()
    assert r.outcome is Outcome.CORRAL and r.sensors == ["camera"]
    a = r.agents[0]
    assert a.scans_inserted == 0 and a.frames_inserted > 100
    v = r.vision[0]
    assert v["features_converged"] > 0 and v["position_error_m_median"] < 3.048
    assert r.buildings_dict()["recall"] == 1.0


def test_mixed_pair_shares_one_map(tiny_world):
    from dataclasses import replace

    s = tiny_world.scenario
    two = with_aircraft_count(s, 2)
    mixed = replace(two, aircraft=(replace(two.aircraft[0], sensor="camera"), two.aircraft[1]))
    r = build_simulation(
        RunSpec(speed_mps=6.096, seed=0, max_time_s=900), world=build_world(mixed)
    ).run()
    assert r.outcome is Outcome.CORRAL and r.sensors == ["camera", "laser"]
    cam, laser = r.agents
    # each merged the other's terrain under the trust rule
    assert cam.terrain_cells_received > 0 and laser.terrain_cells_received > 0
    assert r.vision[0] is not None and r.vision[1] is None


@pytest.mark.parametrize("strategy", ["lawnmower", "frontier"])
def test_baseline_strategies_fly_the_whole_mission(tiny_world, strategy):
    r = build_simulation(
        RunSpec(speed_mps=6.096, seed=0, aircraft=2, strategy=strategy, max_time_s=900),
        world=tiny_world,
    ).run()
    assert r.outcome is Outcome.CORRAL and r.mapping_time_s is not None
    assert r.to_dict()["strategy"] == strategy


def test_unknown_strategy_is_refused(tiny_world):
    with pytest.raises(ValueError, match="strategy"):
        build_simulation(RunSpec(speed_mps=6.096, strategy="spiral"), world=tiny_world)


def test_a_blocked_last_waypoint_is_skipped_and_the_loop_ends():
    # Regression: a skipped last waypoint left the index past the end of the path.
    cfg = AgentConfig(aircraft_id=0, area_min=(0.0, 0.0), area_max=(30.0, 30.0), speed_mps=5.0)
    a = Agent(cfg)
    a.sense(0.0, State(position=[0.0, 0.0, 22.86]))
    a.mode, a.mission.claim, a.mission.buildings = Mode.SEARCH, 3, []
    loop = SearchLoop(np.array([[50.0, 0.0], [60.0, 0.0]]), 0.0, cfg.search, a.counters)
    loop.waypoint = 1
    a.mission.loop = loop
    timeout = cfg.search.waypoint_timeout_s
    for t in (timeout + 1.0, timeout + 1.04, timeout + 2.0):
        c = a.command(t)  # never reached (the aircraft does not move here)
    np.testing.assert_array_equal(c.velocity_xy, [0.0, 0.0])
    assert a.waypoints_skipped == 1
    a.plan(timeout + 2.0)
    assert 3 in a.searched and a.mode is not Mode.SEARCH
