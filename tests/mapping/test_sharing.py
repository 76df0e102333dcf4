"""The paper's trust rule for other-ship terrain: its four cases, and never-seen cells."""

import numpy as np
import pytest

from swarmsearch.errors import ParameterError
from swarmsearch.mapping.sharing import SharingParams, accept_other_cells

PARAMS = SharingParams(own_trust_age_s=60.0, conflict_sigmas=2.5)


def _own(h, t):
    return dict(
        own_height=np.array([[h]]),
        own_variance=np.array([[0.01]]),
        own_time=np.array([[t]]),
    )


@pytest.mark.parametrize(
    "own_age_s, other_height, accepted",
    [
        (10.0, 5.05, True),  # own young, agreeing: fuse
        (10.0, 9.00, False),  # own young, conflicting: own wins, the cell is rejected
        (300.0, 5.05, True),  # own old, agreeing: fuse
        (300.0, 9.00, True),  # own old, conflicting: the newer other-ship data is taken
    ],
)
def test_the_four_cases(own_age_s, other_height, accepted):
    now = 1000.0
    out = accept_other_cells(
        [0], [other_height], [0.01], now=now, params=PARAMS, **_own(5.0, now - own_age_s)
    )
    assert out.tolist() == [accepted]


def test_a_cell_the_own_sensors_never_saw_is_always_accepted():
    out = accept_other_cells(
        [0],
        [9.0],
        [0.01],
        now=10.0,
        params=PARAMS,
        own_height=np.array([[5.0]]),
        own_variance=np.array([[0.01]]),
        own_time=np.array([[np.nan]]),
    )
    assert out.tolist() == [True]
    unknown = accept_other_cells(
        [0],
        [9.0],
        [0.01],
        now=10.0,
        params=PARAMS,
        own_height=np.array([[np.nan]]),
        own_variance=np.array([[np.inf]]),
        own_time=np.array([[np.nan]]),
    )
    assert unknown.tolist() == [True]


def test_the_agent_applies_the_rule_and_keeps_its_own_young_roof():
    # End to end through the agent's receive(): a conflicting cell from another ship
    # does not overwrite a roof the own sensors saw a moment ago.
    from swarmsearch.agent import Agent, AgentConfig
    from swarmsearch.comms.codec import encode
    from swarmsearch.comms.messages import TerrainUpdate

    a = Agent(AgentConfig(aircraft_id=0, area_min=(0.0, 0.0), area_max=(30.0, 30.0), speed_mps=5.0))
    hm = a.height_map
    changed = hm.insert_points([[10.0, 10.0, 7.0]], [0.01], t=99.0)
    a.own_time.ravel()[changed] = 99.0
    idx = int(changed[0])
    frames = encode(
        TerrainUpdate(
            1,
            0,
            100.0,
            np.array([idx]),
            np.array([0.0]),
            np.array([0.01]),
            np.array([100.0]),
            grid_id=a.link.terrain.grid_id,
        )
    )
    a.receive(100.0, frames)
    assert hm.height.ravel()[idx] == pytest.approx(7.0)
    assert a.terrain_cells_rejected == 1
    # a cell the own sensors never saw is taken
    other = idx + 1
    frames = encode(
        TerrainUpdate(
            1,
            1,
            100.5,
            np.array([other]),
            np.array([3.0]),
            np.array([0.01]),
            np.array([100.5]),
            grid_id=a.link.terrain.grid_id,
        )
    )
    a.receive(100.5, frames)
    assert hm.height.ravel()[other] == pytest.approx(3.0, abs=0.02)


def test_params_validated():
    with pytest.raises(ParameterError, match=r"^SharingParams\.own_trust_age_s: expected"):
        SharingParams(own_trust_age_s=-1.0)
