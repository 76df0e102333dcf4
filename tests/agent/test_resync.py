"""An aircraft heard again after a long silence, or restarted, gets the whole own map again."""

from __future__ import annotations

import numpy as np
import pytest

from swarmsearch.comms.encoding import encode
from swarmsearch.comms.messages import ModeReport
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec


@pytest.fixture
def pair():
    """Two aircraft of the tiny town after 6 s of mapping, their outboxes drained."""
    sim = build_simulation(RunSpec(scenario="tiny", aircraft=2, seed=0, max_time_s=60))
    for _ in range(150):
        sim.step()
    return sim


def _drain(agent, t: float) -> None:
    while len(agent.link.terrain):
        agent.link.terrain.build(t, 0)


def test_a_silent_aircraft_heard_again_gets_every_own_cell(pair):
    a = pair.agents[0]
    own = int(np.isfinite(a.own_time).sum())
    assert own > 100
    _drain(a, pair.t)
    t = pair.t
    # Heard within the contact timeout: nothing more to send.
    a.receive(t, encode(ModeReport(1, 9000, t, "MAP")))
    assert len(a.link.terrain) == 0 and a.counters.terrain_resyncs == 0
    # Heard again after 6 s of silence (> contact_timeout_s = 5 s): all of it, once.
    later = t + 6.0
    a.receive(later, encode(ModeReport(1, 9001, later, "MAP")))
    assert len(a.link.terrain) == own and a.counters.terrain_resyncs == 1


def test_a_restarted_aircraft_is_recognised_by_its_sequence_numbers(pair):
    a = pair.agents[0]
    _drain(a, pair.t)
    t = pair.t
    a.receive(t, encode(ModeReport(1, 500, t, "SEARCH")))
    a.receive(t, encode(ModeReport(1, 470, t, "SEARCH")))  # overtaken: not a restart
    assert a.counters.terrain_resyncs == 0
    a.receive(t + 0.04, encode(ModeReport(1, 0, t + 0.04, "MAP")))  # numbered from 0 again
    assert a.counters.terrain_resyncs == 1
    assert len(a.link.terrain) == int(np.isfinite(a.own_time).sum())
