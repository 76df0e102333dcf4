"""Trees above the threshold, end to end: the foliage method reports no tree, the
paper's reports them all, and the buildings' detections are those of the bare town.

One aircraft over tests/data/trees-town.toml (six porous trees 5-9 m tall) and
tests/data/trees-town-bare.toml (the same five buildings, no trees), flown to the end of
building detection: some 15 s of wall time each.
"""

from pathlib import Path

import pytest

from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec
from swarmsearch.sim.scoring import score_detections
from swarmsearch.sim.shape_overlaps import vegetation_detections

DATA = Path(__file__).resolve().parents[1] / "data"
TREES = str(DATA / "trees-town.toml")
BARE = str(DATA / "trees-town-bare.toml")


def _detect(scenario: str, seed: int = 0):
    spec = RunSpec(scenario=scenario, seed=seed, aircraft=1,
                   overrides={"search.detection": "rectangle-foliage"})  # fmt: skip
    sim = build_simulation(spec)
    agent = sim.agents[0]
    while agent.buildings is None and not sim.done():
        sim.step()
    assert agent.buildings is not None, "the run ended before building detection"
    return sim, agent


@pytest.fixture(scope="module")
def treed():
    return _detect(TREES)


def _score(sim, found):
    s = sim.world.scenario
    score = score_detections(found, s.buildings, map_resolution_m=3.048)
    return score, vegetation_detections(found, s.buildings, s.vegetation)


def test_the_foliage_method_reports_no_tree_and_every_building(treed):
    sim, agent = treed
    assert sim.world.canopy is not None
    assert agent.echo_counts.multi.sum() > 1000  # the crowns gave second echoes
    score, trees = _score(sim, agent.mission.by_method["rectangle-foliage"])
    assert trees == 0
    assert score.recall == 1.0 and score.precision == 1.0
    split_score, split_trees = _score(sim, agent.mission.by_method["split-foliage"])
    assert split_trees == 0 and split_score.recall == 1.0 and split_score.precision == 1.0
    assert agent.buildings == agent.mission.by_method["rectangle-foliage"]


def test_the_papers_method_takes_the_trees_for_buildings(treed):
    sim, agent = treed
    score, trees = _score(sim, agent.mission.by_method["rectangle"])
    assert trees == len(sim.world.scenario.vegetation) == 6
    assert score.recall == 1.0 and score.precision < 0.5


def test_the_buildings_are_detected_as_in_the_town_without_trees(treed):
    sim, agent = treed
    bare_sim, bare = _detect(BARE)
    assert bare_sim.world.canopy is None and not bare.echo_counts.any
    with_trees, _ = _score(sim, agent.mission.by_method["rectangle-foliage"])
    without, _ = _score(bare_sim, bare.mission.by_method["rectangle"])
    assert (with_trees.recall, with_trees.precision) == (without.recall, without.precision)
    assert with_trees.mean_iou == pytest.approx(without.mean_iou, abs=0.05)


def test_a_tree_against_a_building_is_cut_off_it():
    # trees-touch: the 8 m crown stands against the hall's corner, one blob with it.
    sim, agent = _detect(str(DATA / "trees-touch.toml"))
    _, paper_trees = _score(sim, agent.mission.by_method["rectangle"])
    assert paper_trees == 5  # the sixth, against the hall, is inside the hall's blob
    score, trees = _score(sim, agent.mission.by_method["rectangle-foliage"])
    assert trees == 0 and score.recall == 1.0 and score.precision == 1.0
    hall = next(m for m in score.matches if m.truth == 2)
    assert hall.iou > 0.6
