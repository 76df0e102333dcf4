"""Whole single-aircraft runs that once went wrong, kept as regressions.

Each is one run of a built-in study (one aircraft, the Voronoi rule, the laser), flown
up to the end of building detection: a few seconds of wall time each.
"""

import pytest

from swarmsearch.agent import Mode
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec
from swarmsearch.sim.scoring import score_detections
from swarmsearch.world import build_world, load_scenario

FT = 0.3048


@pytest.fixture(scope="module")
def mckenna():
    return build_world(load_scenario("mckenna"))


@pytest.fixture(scope="module")
def geojson_demo():
    return build_world(load_scenario("geojson-demo"))


def _map_and_detect(world, speed_fts: float, seed: int):
    sim = build_simulation(RunSpec(speed_mps=speed_fts * FT, seed=seed, aircraft=1), world=world)
    agent = sim.agents[0]
    while agent.buildings is None and not sim.done():
        sim.step()
    assert agent.buildings is not None, "the run ended before building detection"
    score = score_detections(
        agent.buildings, world.scenario.buildings, map_resolution_m=agent.map_grid.resolution
    )
    return agent, score


def test_roof_edges_stay_with_their_building_when_watched_from_the_street(mckenna):
    # At 5 ft/s the aircraft watched the shop's north-west corner from the west for
    # minutes; the map used to hand the roof-edge cells to the street, one scan at a
    # time (later lower returns inflating the roof), which cut a 2-cell roof fragment
    # off the shop: a 16th, phantom "building".
    agent, score = _map_and_detect(mckenna, 5.0, 2)
    assert len(agent.buildings) == 15
    assert score.recall == 1.0 and score.precision == 1.0
    assert score.mean_iou >= 0.7


def test_tall_roofs_are_mapped_without_the_give_up_cycle(mckenna):
    # At 30 ft/s the church's and the town hall's roofs kept holes no beam had hit.
    # Aimed at as ground, from the ground's 45 m stand-off, no beam could reach them,
    # and mapping ended only when the planner gave up (3 x (45 + 120) s): 454 s.
    agent, score = _map_and_detect(mckenna, 30.0, 0)
    map_end = next(tr.t for tr in agent.transitions if tr.source is Mode.MAP)
    assert map_end < 300.0
    assert score.recall == 1.0 and score.precision == 1.0


def test_a_courtyard_no_stand_off_can_see_is_given_up_at_once(geojson_demo):
    # geojson-demo's courtyard (a hole in a building's footprint) is first aimed at as
    # roof, fails, and is set aside; taken as ground, no stand-off sees it, so it is
    # abandoned there and then. Before, the planner retried it until its bounded
    # give-up cycle ran out: mapping took 513 s instead of about 200 s.
    agent, score = _map_and_detect(geojson_demo, 20.0, 0)
    map_end = next(tr.t for tr in agent.transitions if tr.source is Mode.MAP)
    assert map_end < 300.0
    assert agent.places_found_unviewable >= 1
    assert score.recall == 1.0 and score.precision == 1.0


def test_a_pair_does_not_stand_by_for_a_set_aside_place(mckenna):
    # mckenna, lawnmower pair, 30 ft/s, seed 2: one aircraft's last pocket was set aside
    # while nothing else was open, and it stood by for the 120 s of the set-aside (206
    # plans) before its retry, as bare ground, mapped it. With early returns it retries
    # at once (docs/strategies.md, "Standing by for a set-aside place").
    times = {}
    for early in (False, True):
        spec = RunSpec(
            speed_mps=30 * FT,
            seed=2,
            aircraft=2,
            strategy="lawnmower",
            until="mapped",
            overrides={"aimpoint.early_return": early},
        )
        result = build_simulation(spec, world=mckenna).run()
        times[early] = result.mapping_time_s
    assert times[False] == pytest.approx(244.08) and times[True] == pytest.approx(126.04)
