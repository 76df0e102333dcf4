"""End-to-end runs of the simulation on the tiny built-in scenario."""

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from swarmsearch.agent import Mode
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.outputs import write_data
from swarmsearch.sim.runspec import RunSpec
from swarmsearch.sim.stop import Outcome, StopReason
from swarmsearch.world import FugitiveSpec, build_world, load_scenario


@pytest.fixture(scope="module")
def tiny_world():
    return build_world(load_scenario("tiny"))


@pytest.fixture(scope="module")
def tiny_result(tiny_world):
    sim = build_simulation(RunSpec(speed_mps=6.096, seed=0, max_time_s=600), world=tiny_world)
    return sim.run()


def test_tiny_run_goes_from_map_to_corral(tiny_result):
    r = tiny_result
    assert r.stop_reason is StopReason.MISSION_COMPLETE
    assert r.outcome is Outcome.CORRAL
    assert r.mapping_time_s is not None and 0 < r.mapping_time_s < 600
    assert r.observed_fraction is not None and r.observed_fraction > 0.8
    modes = [tr.target for tr in r.agents[0].transitions]
    assert modes[:4] == [Mode.MAP, Mode.FIND_BLDGS, Mode.SELECT_NEXT, Mode.SEARCH]
    assert modes[-1] is Mode.CORRAL
    # every transition says why
    assert all(tr.reason for tr in r.agents[0].transitions)
    # he was found by the aircraft, after mapping, while it searched his building
    assert r.found_by == 0 and r.found_time_s > r.mapping_time_s
    assert r.agents[0].search_order[-1] is not None
    d = r.buildings_dict()
    assert d["recall"] == 1.0 and d["precision"] == 1.0


def test_nobody_hiding_ends_in_loiter_with_every_place_searched(tiny_world):
    scenario = replace(tiny_world.scenario, fugitive=FugitiveSpec(building="none"))
    world = replace(tiny_world, scenario=scenario)
    r = build_simulation(RunSpec(speed_mps=6.096, seed=0, max_time_s=900), world=world).run()
    assert r.outcome is Outcome.LOITER and r.fugitive_building is None
    a = r.agents[0]
    assert a.buildings and sorted(a.search_order) == sorted(b.id for b in a.buildings)
    assert a.searched == {b.id for b in a.buildings}
    assert "all 3 hiding places searched" in a.transitions[-1].reason
    assert a.transitions[-1].target is Mode.LOITER


def test_coverage_curve_is_monotone_and_ends_high(tiny_result):
    curve = np.array(tiny_result.recorder.coverage_curve)
    assert len(curve) > 5
    assert np.all(np.diff(curve[:, 0]) > 0)
    assert np.all(np.diff(curve[:, 1]) >= -1e-12)  # the own map never forgets (no decay yet)
    assert curve[-1, 1] == pytest.approx(tiny_result.observed_fraction, abs=0.05)


def test_flight_respects_vehicle_limits(tiny_result):
    traj = tiny_result.recorder.trajectory_array()
    speed = np.hypot(traj[:, 5], traj[:, 6])
    assert speed.max() <= 6.096 + 1e-6
    # the aircraft flew: distance is consistent with the sampled path
    sampled = np.sum(np.linalg.norm(np.diff(traj[:, 2:5], axis=0), axis=1))
    assert tiny_result.recorder.distance_flown_m[0] >= sampled - 1e-6
    assert tiny_result.recorder.distance_flown_m[0] > 50


def test_result_document_has_the_contract_keys(tiny_result, tmp_path):
    paths = write_data(tiny_result, tmp_path)
    doc = json.loads(paths["result"].read_text())
    for key in (
        "scenario",
        "seed",
        "aircraft",
        "speed_mps",
        "outcome",
        "mapping_time_s",
        "mission_time_s",
        "sim_time_s",
        "wall_time_s",
        "observed_fraction",
        "coverage_curve",
        "distance_flown_m",
        "modes",
    ):
        assert key in doc, key
    assert doc["scenario"] == "tiny" and doc["aircraft"] == 1 and doc["outcome"] == "CORRAL"
    assert doc["fugitive"]["building"] == 0 and doc["fugitive"]["found_by"] == 0
    assert len(doc["buildings"]["detected"]) == 3 and len(doc["buildings"]["truth"]) == 3
    for b in doc["buildings"]["detected"]:
        assert {"center_m", "length_m", "width_m", "heading_deg", "height_m"} <= set(b)
    assert doc["search_order"][0] and doc["search_order"][0][-1] is not None
    assert doc["modes"][0][0] == [0.0, "MAP"]
    lines = paths["trajectory"].read_text().splitlines()
    assert lines[0] == "t,aircraft,x,y,z,vx,vy,vz,yaw,mode"
    assert len(lines) > 10


def test_same_seed_same_result(tiny_world):
    def run(seed):
        sim = build_simulation(
            RunSpec(speed_mps=6.096, seed=seed, max_time_s=120), world=tiny_world
        )
        d = sim.run().to_dict()
        d.pop("wall_time_s")
        return d

    a, b = run(3), run(3)
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def test_time_limit_gives_timeout(tiny_world):
    sim = build_simulation(RunSpec(speed_mps=6.096, seed=0, max_time_s=5), world=tiny_world)
    r = sim.run()
    assert r.outcome is Outcome.TIMEOUT and r.stop_reason is StopReason.TIME_LIMIT
    assert r.mapping_time_s is None and math.isclose(r.sim_time_s, 5.0)


def test_sensor_period_must_divide_into_steps(tiny_world):
    with pytest.raises(ValueError, match="whole number of dynamics steps"):
        build_simulation(RunSpec(speed_mps=5.0, overrides={"sim.dt_s": 0.03}), world=tiny_world)


def test_impossible_speed_is_refused(tiny_world):
    with pytest.raises(ValueError, match="speed"):
        build_simulation(RunSpec(speed_mps=-1.0), world=tiny_world)


def test_a_town_without_buildings_ends_in_loiter(tiny_world):
    scenario = replace(tiny_world.scenario, buildings=(), fugitive=FugitiveSpec(building="none"))
    r = build_simulation(
        RunSpec(speed_mps=6.096, seed=0, max_time_s=600), world=build_world(scenario)
    ).run()
    assert r.outcome is Outcome.LOITER
    assert r.agents[0].buildings == []
    assert r.agents[0].transitions[-1].reason.startswith("no hiding places")
    d = r.to_dict()["buildings"]
    assert d["detected"] == [] and d["truth"] == []


def test_the_fugitive_is_found_on_the_first_pass(tiny_result):
    # He surrenders during the first loop that comes within his radius: no building is
    # searched twice, and his own building's loop never had to be completed.
    r = tiny_result
    a = r.agents[0]
    assert len(a.search_order) == len(set(a.search_order))
    nearest = min(a.buildings, key=lambda b: math.dist(b.center_xy, r.fugitive_xy))
    assert not any(tr.reason == f"building {nearest.id} searched" for tr in a.transitions)
    assert r.found_time_s is not None


def test_geojson_footprints_fly_the_same_mission():
    world = build_world(load_scenario("geojson-demo"))
    r = build_simulation(RunSpec(speed_mps=6.096, seed=0, max_time_s=1200), world=world).run()
    assert r.outcome in (Outcome.CORRAL, Outcome.LOITER)
    assert r.mapping_time_s is not None
    d = r.buildings_dict()
    assert d["recall"] is not None and d["recall"] >= 0.5
