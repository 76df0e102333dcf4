"""The agent's vehicle link against the endpoint (and against a bare fake autopilot).

Loopback only; every socket closed by a fixture; every wait bounded.
"""

from __future__ import annotations

import math
import socket
import time

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from swarmsearch.flight.autopilot import AutopilotEndpoint
from swarmsearch.flight.vehicle_link import VehicleLink
from swarmsearch.vehicles.autopilot_link import (
    estimate_messages,
    roundtrip_command,
    roundtrip_estimate,
)
from swarmsearch.vehicles.state import Command, State

WAIT_S = 2.0


@pytest.fixture
def endpoint():
    ep = AutopilotEndpoint(4)
    try:
        yield ep
    finally:
        ep.close()


@pytest.fixture
def link(endpoint):
    vl = VehicleLink("127.0.0.1", endpoint.port, aircraft_id=4)
    try:
        assert endpoint.wait_peer(WAIT_S)
        yield vl
    finally:
        vl.close()


@pytest.fixture
def fake_autopilot():
    """A bare UDP socket standing in for an autopilot, to send exactly what a test wants."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        s.bind(("127.0.0.1", 0))
        s.settimeout(WAIT_S)
        yield s
    finally:
        s.close()


def _states():
    rng = np.random.default_rng(11)
    for _ in range(20):
        yield State(
            position=rng.uniform(-500, 500, 3) + np.array([0, 0, 520.0]),
            velocity=rng.uniform(-9, 9, 3),
            roll=rng.uniform(-0.3, 0.3),
            pitch=rng.uniform(-0.3, 0.3),
            yaw=rng.uniform(-math.pi, math.pi),
            yaw_rate=rng.uniform(-0.5, 0.5),
        )


def _assert_same_state(a: State, b: State) -> None:
    assert np.array_equal(a.position, b.position) and np.array_equal(a.velocity, b.velocity)
    assert (a.roll, a.pitch, a.yaw, a.yaw_rate) == (b.roll, b.pitch, b.yaw, b.yaw_rate)


def test_estimate_round_trip_equals_the_float32_roundtrip_exactly(endpoint, link):
    for k, state in enumerate(_states()):
        t = k * 0.04
        assert endpoint.send_estimate(state, t) == 1
        got = link.wait_estimate(round(t * 1000), WAIT_S)
        assert got is not None
        _assert_same_state(got, roundtrip_estimate(state))
        assert link.latest_estimate().time_boot_ms == round(t * 1000)


@pytest.mark.parametrize("yaw", [None, 0.0, 2.5, -3.0])
def test_setpoint_round_trip_equals_the_float32_roundtrip_exactly(endpoint, link, yaw):
    rng = np.random.default_rng(5)
    for k in range(10):
        cmd = Command(velocity_xy=rng.uniform(-9, 9, 2), altitude=rng.uniform(10, 90), yaw=yaw)
        assert link.send_setpoint(cmd, 10.0 + k * 0.04)
        got = endpoint.wait_setpoint(10_000 + 40 * k, WAIT_S)
        want = roundtrip_command(cmd)
        assert np.array_equal(got.velocity_xy, want.velocity_xy)
        assert got.altitude == want.altitude and got.yaw == want.yaw
    assert endpoint.counters.rejected == 0 and endpoint.counters.bad_datagrams == 0


def _send(sock, addr, *msgs, system=5, component=1):
    mav = mavlink.MAVLink(None, srcSystem=system, srcComponent=component)
    for m in msgs:
        sock.sendto(m.pack(mav), addr)
        mav.seq = (mav.seq + 1) % 256


def test_an_estimate_needs_both_halves_of_the_same_tick(fake_autopilot):
    fake_autopilot.settimeout(WAIT_S)
    vl = VehicleLink("127.0.0.1", fake_autopilot.getsockname()[1], aircraft_id=4)
    try:
        hello, addr = fake_autopilot.recvfrom(65535)  # the link announces itself
        assert mavlink.MAVLink(None).parse_buffer(hello)[0].get_type() == "HEARTBEAT"
        s1 = State(position=np.array([1.0, 2.0, 30.0]))
        s2 = State(position=np.array([3.0, 4.0, 31.0]))
        lpn1, att1 = estimate_messages(s1, 0.04)
        lpn2, att2 = estimate_messages(s2, 0.08)
        _send(fake_autopilot, addr, lpn1, att2)  # halves of two different ticks
        assert vl.wait_estimate(40, 0.1) is None and vl.wait_estimate(80, 0.1) is None
        assert vl.latest_estimate() is None
        _send(fake_autopilot, addr, lpn2)  # separate datagrams are fine too
        _assert_same_state(vl.wait_estimate(80, WAIT_S), roundtrip_estimate(s2))
        assert vl.wait_estimate(40, 0.05) is None  # an older tick's answer does not count
        _send(fake_autopilot, addr, att1)
        _assert_same_state(vl.wait_estimate(40, WAIT_S), roundtrip_estimate(s1))
        # Another vehicle's telemetry (system 9) is not this aircraft's estimate.
        lpn3, att3 = estimate_messages(s1, 0.12)
        _send(fake_autopilot, addr, lpn3, att3, system=9)
        assert vl.wait_estimate(120, 0.1) is None
        assert vl.counters.ignored == 2
        fake_autopilot.sendto(b"\xfe\x09garbage", addr)
        vl.poll()
        time.sleep(0.05)
        vl.poll()
        assert vl.counters.bad_datagrams == 1
    finally:
        vl.close()


def test_the_link_keeps_its_heartbeat_while_it_waits(fake_autopilot):
    vl = VehicleLink("127.0.0.1", fake_autopilot.getsockname()[1], aircraft_id=0, keepalive_s=0.1)
    try:
        t0 = time.monotonic()
        assert vl.wait_estimate(0, 0.45) is None
        assert 0.44 <= time.monotonic() - t0 < 1.5
        fake_autopilot.settimeout(0.2)
        beats = []
        while True:
            try:
                data = fake_autopilot.recv(65535)
            except TimeoutError:
                break
            beats.extend(mavlink.MAVLink(None).parse_buffer(data))
        assert len(beats) >= 4  # one at open, then one per 0.1 s
        hb = beats[0]
        assert hb.get_type() == "HEARTBEAT" and hb.type == mavlink.MAV_TYPE_ONBOARD_CONTROLLER
        assert hb.autopilot == mavlink.MAV_AUTOPILOT_INVALID
        assert (hb.get_srcSystem(), hb.get_srcComponent()) == (
            1,
            mavlink.MAV_COMP_ID_ONBOARD_COMPUTER,
        )
    finally:
        vl.close()


def test_nobody_listening_is_counted_not_raised():
    # A port nobody has bound: the kernel answers with ICMP port unreachable.
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()
    vl = VehicleLink("127.0.0.1", port, aircraft_id=2)
    try:
        for k in range(3):
            vl.send_setpoint(Command(np.zeros(2), 30.0), k * 0.04)
            vl.poll()
        assert vl.wait_estimate(0, 0.05) is None
        assert vl.counters.send_errors >= 1
    finally:
        vl.close()
    assert vl.closed
