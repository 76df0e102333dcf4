"""The lost-link failsafe: its phases, their timing, their commands and their events."""

from __future__ import annotations

import json

import numpy as np
import pytest

from swarmsearch.errors import ParameterError
from swarmsearch.vehicles.failsafe import Failsafe, FailsafeParams, FailsafePhase
from swarmsearch.vehicles.rotorcraft import RotorcraftParams, hover_state, step
from swarmsearch.vehicles.state import Command, State

DT = 0.04  # the simulator's tick
N, H, L, D = (FailsafePhase.NOMINAL, FailsafePhase.HOLD, FailsafePhase.LAND, FailsafePhase.LANDED)


def _at(z: float, vx: float = 0.0) -> State:
    return State(position=np.array([10.0, 20.0, z]), velocity=np.array([vx, 0.0, 0.0]))


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("link_timeout_s", 0.0),
        ("link_timeout_s", float("nan")),
        ("hold_s", -1.0),
        ("descent_rate_mps", 0.0),
        ("landed_height_m", -0.5),
        ("hold_s", True),
    ],
)
def test_impossible_parameters_are_refused_in_one_line(field, value):
    with pytest.raises(ParameterError, match=rf"^FailsafeParams\.{field}: expected"):
        FailsafeParams(**{field: value})


def test_defaults_are_the_issues_one_second_and_a_five_second_hold():
    p = FailsafeParams()
    assert (p.link_timeout_s, p.hold_s, p.descent_rate_mps, p.landed_height_m) == (
        1.0,
        5.0,
        1.0,
        0.5,
    )
    assert FailsafeParams(hold_s=0).hold_s == 0.0  # no hold at all is allowed


def test_nominal_flies_the_setpoint_and_holds_before_the_first_one():
    fs = Failsafe()
    sp = Command(velocity_xy=np.array([3.0, -1.0]), altitude=40.0, yaw=0.5)
    phase, cmd = fs.update(0.0, 0.0, _at(30.0), 0.0, setpoint=sp)
    assert phase is N and cmd is sp
    # No setpoint ever: the link was never established, so it cannot be lost.
    fs = Failsafe()
    for k in range(500):
        phase, cmd = fs.update(k * DT, None, _at(30.0, vx=2.0), 0.0)
        assert phase is N
    assert cmd.velocity_xy.tolist() == [0.0, 0.0] and cmd.altitude == 30.0
    assert fs.events == []


def test_hold_after_exactly_one_second_then_land_after_the_hold():
    fs = Failsafe()
    last = 2.0  # the last setpoint came at tick 50
    phases = {}
    for k in range(50, 50 + 25 + 125 + 2):
        t = k * DT
        phases[k], _ = fs.update(t, last, _at(30.0), 0.0)
    assert phases[50 + 24] is N  # 0.96 s of silence
    assert phases[50 + 25] is H  # 25 ticks of 0.04 s = 1 s, whatever the float rounding
    assert phases[50 + 25 + 124] is H
    assert phases[50 + 25 + 125] is L  # 5 s later
    assert [(e.phase, round(e.t_s, 6)) for e in fs.events] == [(H, 3.0), (L, 8.0)]
    assert "link lost" in fs.events[0].reason and "landing" in fs.events[1].reason


def test_hold_stops_and_keeps_the_higher_altitude():
    climbing = Command(velocity_xy=np.array([5.0, 0.0]), altitude=45.0)
    fs = Failsafe()
    fs.update(0.0, 0.0, _at(30.0, vx=5.0), 0.0, setpoint=climbing)
    phase, cmd = fs.update(1.0, 0.0, _at(33.0, vx=5.0), 0.0, setpoint=climbing)
    assert phase is H
    assert cmd.velocity_xy.tolist() == [0.0, 0.0] and cmd.altitude == 45.0 and cmd.yaw is None
    descending = Command(velocity_xy=np.array([5.0, 0.0]), altitude=10.0)
    fs = Failsafe()
    _, cmd = fs.update(1.0, 0.0, _at(33.0), 0.0, setpoint=descending)
    assert cmd.altitude == 33.0
    # The hold altitude is the one when the link was lost, not the drifting current one.
    _, cmd = fs.update(2.0, 0.0, _at(31.0), 0.0, setpoint=descending)
    assert cmd.altitude == 33.0


def test_a_setpoint_in_hold_regains_the_link():
    fs = Failsafe()
    fs.update(1.5, 0.0, _at(30.0), 0.0)
    sp = Command(velocity_xy=np.array([1.0, 1.0]), altitude=30.0)
    phase, cmd = fs.update(1.54, 1.54, _at(30.0), 0.0, setpoint=sp)
    assert phase is N and cmd is sp
    assert [e.phase for e in fs.events] == [H, N]
    assert "regained" in fs.events[-1].reason
    # And it can be lost again, with a fresh hold.
    assert fs.update(2.54, 1.54, _at(30.0), 0.0)[0] is H
    assert fs.update(7.50, 1.54, _at(30.0), 0.0)[0] is H
    assert fs.update(7.54, 1.54, _at(30.0), 0.0)[0] is L


def test_land_ramps_down_and_a_late_setpoint_does_not_bring_it_back():
    fs = Failsafe()
    fs.update(1.0, 0.0, _at(30.0), 5.0)
    phase, cmd = fs.update(6.0, 0.0, _at(30.0), 5.0)
    assert phase is L and cmd.altitude == 30.0
    assert fs.update(10.0, 0.0, _at(28.0), 5.0)[1].altitude == pytest.approx(26.0)  # 1 m/s
    assert fs.update(40.0, 0.0, _at(20.0), 5.0)[1].altitude == 5.0  # never below the ground
    sp = Command(velocity_xy=np.array([4.0, 0.0]), altitude=30.0)
    phase, cmd = fs.update(40.04, 40.04, _at(20.0), 5.0, setpoint=sp)
    assert phase is L and cmd is not sp and cmd.velocity_xy.tolist() == [0.0, 0.0]
    phase, cmd = fs.update(41.0, 41.0, _at(5.4), 5.0, setpoint=sp)
    assert phase is D and fs.left_airspace and cmd.altitude == 5.0
    assert fs.update(99.0, 99.0, _at(5.4), 5.0, setpoint=sp)[0] is D  # terminal
    assert [e.phase for e in fs.events] == [H, L, D]


def test_a_long_gap_passes_several_phases_in_one_update():
    fs = Failsafe(FailsafeParams(hold_s=0.0))
    phase, _ = fs.update(3.0, 0.0, _at(0.2), 0.0)
    assert phase is D
    assert [(e.t_s, e.phase) for e in fs.events] == [(3.0, H), (3.0, L), (3.0, D)]


def test_events_serialise_for_result_json():
    fs = Failsafe()
    fs.update(1.0, 0.0, _at(30.0), 0.0)
    rows = fs.events_as_dicts()
    assert rows == [{"t_s": 1.0, "phase": "hold", "reason": rows[0]["reason"]}]
    assert json.loads(json.dumps(rows)) == rows
    assert [p.code for p in FailsafePhase] == [0, 1, 2, 3]


def test_closed_loop_a_fast_aircraft_stops_near_where_it_lost_the_link_and_lands():
    params = RotorcraftParams()
    fs = Failsafe()
    state = hover_state([0.0, 0.0, 30.0])
    sp = Command(velocity_xy=np.array([params.max_speed_mps, 0.0]), altitude=30.0)
    k, last = 0, 0.0
    lost_at = None
    while not fs.left_airspace and k < 3000:
        t = k * DT
        linked = k < 500  # the brain dies at 20 s: its last setpoint is tick 499
        if linked:
            last = t
        _, cmd = fs.update(t, last, state, 0.0, setpoint=sp if linked else None)
        if fs.phase is L and lost_at is None:
            lost_at = state.position.copy()
            # Braking at 5 ft/s^2 from 20 ft/s stops it within the 5 s hold.
            assert state.ground_speed < 0.1
        state = step(state, cmd, params, DT)
        k += 1
    assert fs.left_airspace
    hold_t, land_t, landed_t = (e.t_s for e in fs.events)
    assert hold_t == pytest.approx(19.96 + 1.0)  # last setpoint at 19.96 s, 1 s silence
    assert land_t - hold_t == pytest.approx(5.0, abs=DT)
    # 30 m at 1 m/s, less the 0.5 m touchdown height, plus the altitude loop's lag.
    assert 29.5 <= landed_t - land_t <= 32.0
    assert state.position[2] <= 0.5
    # Braking distance from 6.1 m/s at 1.52 m/s^2 is about 12 m (plus the lag); no drift after.
    drift = state.position[:2] - lost_at[:2]
    assert np.hypot(*drift) < 1.0
