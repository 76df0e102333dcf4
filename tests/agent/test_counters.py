"""AgentCounters: one record of an aircraft's totals, filled by the agent and its link."""

from __future__ import annotations

import numpy as np
import pytest

from swarmsearch.agent import Agent, AgentConfig
from swarmsearch.agent.counters import AgentCounters
from swarmsearch.comms.codec import encode
from swarmsearch.comms.messages import ModeReport, StateReport, TerrainUpdate
from swarmsearch.sensors.readings import LaserScan
from swarmsearch.vehicles.state import State


def agent(team_size: int = 2) -> Agent:
    cfg = AgentConfig(
        aircraft_id=0,
        team_size=team_size,
        area_min=(0.0, 0.0),
        area_max=(30.0, 30.0),
        speed_mps=5.0,
    )
    return Agent(cfg)


def test_a_fresh_record_is_all_zero_and_plain_as_a_dict():
    c = AgentCounters()
    d = c.to_dict()
    assert d.pop("terrain_log") == []
    assert set(d.values()) == {0}
    c.terrain_log.append((1.5, 26, 260))
    assert c.to_dict()["terrain_log"] == [[1.5, 26, 260]]
    assert AgentCounters().terrain_log == []  # not shared between records


def test_received_messages_terrain_cells_and_decode_errors_are_counted():
    a = agent()
    a.sense(0.0, State(position=[0.0, 0.0, 22.86]))
    hm = a.height_map
    own = hm.insert_points([[10.0, 10.0, 7.0]], [0.01], t=0.5)
    a.own_time.ravel()[own] = 0.5  # a roof the own sensors just saw
    idx = np.array([int(own[0]), int(own[0]) + 1, int(own[0]) + 2])
    update = TerrainUpdate(
        1,
        2,
        1.0,
        idx,
        np.zeros(3),
        np.full(3, 0.01),
        np.full(3, 1.0),
        grid_id=a.link.terrain.grid_id,
    )
    frames = [
        *encode(StateReport(1, 0, 1.0, (50.0, 0.0, 22.86), (0.0, 0.0, 0.0), 0.0)),
        *encode(ModeReport(1, 1, 1.0, "MAP")),
        *encode(update),
        b"\xfd junk",
    ]
    a.receive(1.0, frames)
    c = a.counters
    assert c.messages_received == 3
    assert (c.terrain_cells_received, c.terrain_cells_rejected) == (3, 1)
    assert c.decode_errors == a.link.decoder.error_count >= 1
    # The flat names the simulation reads are the record's values.
    assert a.messages_received == 3 and a.terrain_cells_rejected == 1
    with pytest.raises(AttributeError):
        a.messages_received = 0  # read-only: the record is the one place they live


def test_what_the_link_sends_is_counted_in_the_same_record():
    a = agent()
    a.sense(0.0, State(position=[0.0, 0.0, 22.86]))
    a.link.terrain.mark(a.height_map.insert_points([[10.0, 10.0, 7.0]], [0.01], t=0.0))
    frames = a.outbox(0.0)
    c = a.counters
    assert a.link.counters is c
    assert c.frames_sent == len(frames) and c.bytes_offered == sum(map(len, frames))
    assert c.messages_sent == a.link.messages_sent >= 2  # state, mode, terrain
    assert a.link.terrain_log is c.terrain_log and len(c.terrain_log) == 1
    t, cells, nbytes = c.terrain_log[0]
    assert (t, cells) == (0.0, 1) and 0 < nbytes <= c.bytes_offered


def test_alone_nothing_is_sent_or_counted():
    a = agent(team_size=1)
    a.sense(0.0, State(position=[0.0, 0.0, 22.86]))
    assert a.outbox(0.0) == []
    assert a.counters.messages_sent == a.counters.frames_sent == 0


@pytest.mark.parametrize("team_size", [1, 2])
def test_scans_are_counted(team_size):
    a = agent(team_size=team_size)
    est = State(position=[15.0, 15.0, 22.86])
    n = 8
    down = np.tile([0.0, 0.0, -1.0], (n, 1))  # straight down onto flat ground
    scan = LaserScan(0.1, np.full(n, 22.86), down, np.zeros(3), 60.0, 0.05)
    a.sense(0.1, est, scan)
    assert a.scans_inserted == a.counters.scans_inserted == 1
    assert a.frames_inserted == 0
    # In a team the changed cells wait for the next terrain update; alone nothing is
    # ever sent, so nothing is queued.
    assert (len(a.link.terrain) > 0) == (team_size > 1)
