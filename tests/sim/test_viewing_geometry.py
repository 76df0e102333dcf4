"""The viewing geometry: a courtyard the paper's fan cannot see, seen from above.

The paper's 30-degree fan at 75 ft meets the ground 40 m ahead; a wall of height h
hides h / tan 30 = 1.7 h of ground behind it, so a courtyard inside a 20 m block
(34 m of shadow behind each wall) stays unseen however the aircraft flies round it.
Flown higher with the fan steeper (``agent.mapping_altitude_m``,
``laser.mount_pitch_deg``), the same aircraft sees into it (docs/city.md, "Another
viewing geometry").
"""

from __future__ import annotations

import numpy as np
import pytest

from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec

from .flat_town import flat_town

# A 60 m x 60 m perimeter block 20 m tall round a 36 m x 36 m courtyard: four wings.
BLOCK = flat_town(
    "courtyard",
    (100.0, 100.0),
    [
        ((50.0, 26.0), (60.0, 12.0), 20.0),
        ((50.0, 74.0), (60.0, 12.0), 20.0),
        ((26.0, 50.0), (12.0, 36.0), 20.0),
        ((74.0, 50.0), (12.0, 36.0), 20.0),
    ],
)

COURTYARD = ((36.0, 64.0), (36.0, 64.0))  # x and y bounds of the open ground inside, m


def courtyard_seen(sim) -> float:
    """Share of the courtyard's map cells the aircraft observed (its own map)."""
    agent = sim.agents[0]
    grid, seen = agent.map_grid, agent.height_map.observed
    (x0, x1), (y0, y1) = COURTYARD
    rows, cols = np.indices(seen.shape)
    centre = grid.cell_to_world(rows.ravel(), cols.ravel())
    inside = (centre[:, 0] > x0) & (centre[:, 0] < x1) & (centre[:, 1] > y0) & (centre[:, 1] < y1)
    return float(seen.ravel()[inside].mean())


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    path = tmp_path_factory.mktemp("courtyard") / "courtyard.toml"
    path.write_text(BLOCK)
    return str(path)


def fly(scenario: str, **settings):
    spec = RunSpec(scenario=scenario, seed=0, fugitive="none", max_time_s=400, until="mapped")
    sim = build_simulation(spec.with_overrides(settings))
    return sim, sim.run().to_dict()


def test_the_papers_fan_leaves_the_courtyard_unseen_and_a_steep_one_sees_it(scenario):
    paper, r_paper = fly(scenario)
    steep, r_steep = fly(scenario, **{"agent.mapping_altitude_m": 50.0,
                                      "laser.mount_pitch_deg": 75.0})  # fmt: skip
    assert r_steep["parameters"]["laser"]["mount_pitch_deg"] == 75.0
    # Measured: 14 % of the courtyard's cells against all of them; mapping ends at
    # 220 s (the paper's rule gives the pocket up) against 61 s.
    assert courtyard_seen(paper) < 0.5
    assert courtyard_seen(steep) > 0.9
    assert r_paper["outcome"] == r_steep["outcome"] == "MAPPED"
    assert r_steep["mapping_time_s"] < r_paper["mapping_time_s"]
