"""AgentConfig: the evidence grid follows the height map's resolution; the plan intervals agree."""

from __future__ import annotations

import pytest

from swarmsearch.agent import Agent, AgentConfig
from swarmsearch.errors import ParameterError
from swarmsearch.mapping.evidence_grid import EvidenceGridParams
from swarmsearch.mapping.height_layers import HeightMapParams
from swarmsearch.planning.aimpoint import AimpointParams

AREA = {"area_min": (0.0, 0.0), "area_max": (60.0, 60.0), "speed_mps": 5.0, "aircraft_id": 0}


def test_a_map_resolution_set_alone_takes_the_evidence_grid_with_it():
    cfg = AgentConfig(height_map=HeightMapParams(resolution_m=1.524), **AREA)
    assert cfg.evidence_grid.xy_resolution_m == 1.524
    # The default's proportions: voxels half a cell tall.
    assert cfg.evidence_grid.z_resolution_m == pytest.approx(0.762)
    a = Agent(cfg)
    assert a.map_grid.resolution == a.evidence_grid.grid.resolution == 1.524
    # The paper's 10 ft map keeps the paper's grid.
    assert AgentConfig(**AREA).evidence_grid == EvidenceGridParams()


def test_an_evidence_grid_at_another_resolution_than_the_map_is_refused():
    with pytest.raises(ParameterError, match=r"evidence_grid.xy_resolution_m.*1\.524"):
        AgentConfig(
            height_map=HeightMapParams(resolution_m=1.524),
            evidence_grid=EvidenceGridParams(xy_resolution_m=2.0, z_resolution_m=1.0),
            **AREA,
        )
    # Both set to the same resolution: accepted as given.
    g = EvidenceGridParams(xy_resolution_m=1.524, z_resolution_m=0.5)
    cfg = AgentConfig(height_map=HeightMapParams(resolution_m=1.524), evidence_grid=g, **AREA)
    assert cfg.evidence_grid is g


def test_a_planner_interval_shorter_than_the_agents_plan_period_is_refused():
    # The FSM plans once per 1 / plan_rate_hz; a shorter strategy interval would
    # silently be the FSM's, so it is refused, naming both knobs.
    with pytest.raises(ParameterError, match=r"aimpoint.replan_interval_s.*plan_rate_hz.*0\.25"):
        AgentConfig(aimpoint=AimpointParams(replan_interval_s=0.25), **AREA)
    # Planning the FSM faster makes room for it; a longer interval is always fine.
    AgentConfig(aimpoint=AimpointParams(replan_interval_s=0.25), plan_rate_hz=4.0, **AREA)
    AgentConfig(aimpoint=AimpointParams(replan_interval_s=2.0), **AREA)
