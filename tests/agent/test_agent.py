"""Agent.command's separation: the growing region and the altitude-layer fallback."""

from __future__ import annotations

import numpy as np
import pytest

from swarmsearch.agent import Agent, AgentConfig
from swarmsearch.comms.messages import StateReport
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec
from swarmsearch.vehicles.state import State

BASE = 22.86


def agent(aircraft_id: int, xyz=(5.0, 5.0, BASE)) -> Agent:
    cfg = AgentConfig(aircraft_id=aircraft_id, team_size=2, area_min=(0.0, 0.0),
                      area_max=(60.0, 60.0), speed_mps=5.0)  # fmt: skip
    a = Agent(cfg)
    a.sense(0.0, State(position=list(xyz), velocity=[1.0, 0.0, 0.0]))
    return a


def test_a_teammate_never_heard_sends_the_aircraft_to_its_layer_holding_position():
    a = agent(1)
    sp = a.config.separation
    spacing = sp.layer_spacing_m
    c = a.command(0.0)  # nowhere known to keep clear of: hold
    assert c.altitude == pytest.approx(BASE) and np.all(c.velocity_xy == 0.0)
    t = sp.stale_after_s + 0.1
    a.sense(t, State(position=[5.0, 5.0, BASE], velocity=[0.0, 0.0, 0.0]))
    c = a.command(t)
    assert c.altitude == pytest.approx(BASE + spacing)
    assert np.all(c.velocity_xy == 0.0)  # holds while it climbs
    # In its layer and after the other had time to reach its own: free to fly.
    a.sense(30.0, State(position=[5.0, 5.0, BASE + spacing], velocity=[1.0, 0.0, 0.0]))
    free = a.command(30.0)
    assert free.altitude == pytest.approx(BASE + spacing)
    assert (
        free.velocity_xy.tolist()
        == a.handlers[a.mode].command(30.0, a.estimate, BASE).velocity_xy.tolist()
    )


def test_a_stale_neighbour_is_kept_clear_of_then_left_to_its_layer_and_heard_again():
    a = agent(0)
    sp = a.config.separation
    # The neighbour hovers 10 m east: well inside the clearance.
    a.team.hear(0.0, StateReport(1, 0, 0.0, (15.0, 5.0, BASE), (0.0, 0.0, 0.0), 0.0))
    assert a.command(1.0).velocity_xy[0] <= 1e-9  # never toward it
    # Silent for stale_after_s: aircraft 0's layer is the mapping altitude itself...
    t = sp.stale_after_s + 0.5
    a.sense(t, State(position=[5.0, 5.0, BASE], velocity=[1.0, 0.0, 0.0]))
    c = a.command(t)
    assert c.altitude == pytest.approx(BASE) and c.velocity_xy[0] <= 1e-9
    assert a._silent == {1}
    # ...and once the other has had time to climb, it is left out of the horizontal rule.
    t = sp.stale_after_s + sp.layer_transit_s + 0.5
    a.sense(t, State(position=[5.0, 5.0, BASE], velocity=[1.0, 0.0, 0.0]))
    a.command(t)
    assert a._silent == {1}
    # A report fresher than rejoin_after_s brings it back.
    a.team.hear(t, StateReport(1, 1, t - 1.0, (50.0, 50.0, BASE), (0.0, 0.0, 0.0), 0.0))
    a.command(t)
    assert a._silent == set()


def test_one_lucky_frame_does_not_end_the_silence():
    a = agent(1)
    sp = a.config.separation
    a.command(0.0)
    a.command(sp.stale_after_s + 1.0)
    t = sp.stale_after_s + 5.0
    # Arrives late: older than rejoin_after_s, younger than stale_after_s.
    a.team.hear(t, StateReport(0, 0, t - 0.5 * (sp.rejoin_after_s + sp.stale_after_s),
                               (50.0, 50.0, BASE), (0.0, 0.0, 0.0), 0.0))  # fmt: skip
    a.sense(t, State(position=[5.0, 5.0, BASE], velocity=[0.0, 0.0, 0.0]))
    assert a.command(t).altitude == pytest.approx(BASE + sp.layer_spacing_m)


def test_two_aircraft_at_90_percent_loss_keep_at_least_half_the_separation():
    # A short mission (bounded: 150 s of simulated time on the tiny scenario).
    spec = RunSpec(scenario="tiny", aircraft=2, seed=1, max_time_s=150.0,
                   network="serial-900mhz", loss=0.9, latency_s=2.0)  # fmt: skip
    sep = build_simulation(spec).run().to_dict()["separation"]
    assert sep["min_3d_m"] >= 0.5 * sep["commanded_m"]
    assert sep["min_3d_m"] >= sep["min_m"] - 1e-9  # 3D is never below the horizontal
