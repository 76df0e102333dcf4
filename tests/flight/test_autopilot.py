"""The autopilot endpoint over real loopback UDP: peers, setpoints, garbage, heartbeats.

Every socket is closed by a fixture or a ``finally``; every wait is bounded.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from swarmsearch.flight.autopilot import AutopilotEndpoint, heartbeat_fields, system_id_of
from swarmsearch.flight.vehicle_link import VehicleLink
from swarmsearch.vehicles.autopilot_link import (
    estimate_messages,
    roundtrip_command,
    setpoint_message,
)
from swarmsearch.vehicles.failsafe import FailsafePhase
from swarmsearch.vehicles.state import Command, State

WAIT_S = 2.0  # bound on every wait that should succeed (it takes < 10 ms)


@pytest.fixture
def endpoint():
    ep = AutopilotEndpoint(1)
    try:
        yield ep
    finally:
        ep.close()


@pytest.fixture
def link(endpoint):
    vl = VehicleLink("127.0.0.1", endpoint.port, aircraft_id=1)
    try:
        assert endpoint.wait_peer(WAIT_S)
        yield vl
    finally:
        vl.close()


@pytest.fixture
def raw():
    """A bare UDP socket on loopback: a ground station or an attacker."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        s.bind(("127.0.0.1", 0))
        s.settimeout(WAIT_S)
        yield s
    finally:
        s.close()


def _pack(msg, system=255, component=190) -> bytes:
    return msg.pack(mavlink.MAVLink(None, srcSystem=system, srcComponent=component))


def _gcs_heartbeat() -> bytes:
    return _pack(
        mavlink.MAVLink_heartbeat_message(
            mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE, 3
        )
    )


def _recv_all(sock, n_datagrams):
    parser = mavlink.MAVLink(None)
    out = []
    for _ in range(n_datagrams):
        out.extend(parser.parse_buffer(sock.recv(65535)) or [])
    return out


def _state(k: int) -> State:
    return State(
        position=np.array([1.5 * k, -2.0, 30.0]), velocity=np.array([1.5, 0.0, 0.1]), yaw=0.2
    )


def test_binds_a_free_port_and_closes(endpoint):
    assert endpoint.port > 0 and endpoint.host == "127.0.0.1"
    assert endpoint.address == f"127.0.0.1:{endpoint.port}"
    assert endpoint.system_id == 2 and endpoint.component_id == mavlink.MAV_COMP_ID_AUTOPILOT1
    with AutopilotEndpoint(0) as other:
        assert other.port != endpoint.port
    assert other.closed
    other.close()  # idempotent


def test_system_ids_are_aircraft_id_plus_one():
    assert [system_id_of(i) for i in (0, 1, 253)] == [1, 2, 254]
    for bad in (-1, 254, 1.0):
        with pytest.raises(ValueError):
            system_id_of(bad)


def test_nothing_is_sent_before_a_peer_is_heard(endpoint):
    assert endpoint.send_estimate(_state(0), 0.0) == 0
    assert endpoint.send_heartbeat(0.0) == 0
    assert endpoint.counters.datagrams_out == 0
    t0 = time.monotonic()
    assert endpoint.wait_peer(0.1) is False
    assert 0.09 <= time.monotonic() - t0 < 1.0


def test_the_agent_is_learned_from_its_heartbeat(endpoint, link):
    (peer,) = endpoint.peers
    assert peer.address == link.local_address
    assert (peer.system_id, peer.component_id, peer.mav_type) == (
        2,
        mavlink.MAV_COMP_ID_ONBOARD_COMPUTER,
        mavlink.MAV_TYPE_ONBOARD_CONTROLLER,
    )
    assert endpoint.wait_peer(0.1, mav_type=mavlink.MAV_TYPE_ONBOARD_CONTROLLER)
    assert not endpoint.wait_peer(0.05, mav_type=mavlink.MAV_TYPE_GCS)


def test_wait_setpoint_ignores_an_older_ticks_setpoint(endpoint, link):
    cmd = Command(velocity_xy=np.array([2.0, -1.0]), altitude=30.0, yaw=1.0)
    link.send_setpoint(cmd, 0.04)
    t0 = time.monotonic()
    assert endpoint.wait_setpoint(80, 0.2) is None  # tick 2 asked, tick 1 answered
    assert 0.19 <= time.monotonic() - t0 < 1.0
    assert endpoint.latest_setpoint.time_boot_ms == 40  # kept all the same
    later = Command(velocity_xy=np.array([0.5, 0.5]), altitude=31.0)
    link.send_setpoint(later, 0.08)
    got = endpoint.wait_setpoint(80, WAIT_S)
    want = roundtrip_command(later)
    assert np.array_equal(got.velocity_xy, want.velocity_xy)
    assert got.altitude == want.altitude and got.yaw is None
    # The older one is still there for whoever asks (a late answer in real time).
    assert endpoint.setpoint_at(40).yaw == roundtrip_command(cmd).yaw
    assert endpoint.wait_setpoint(40, 0.0) is not None


def test_garbage_is_counted_and_dropped_never_fatal(endpoint, link, raw):
    good = _pack(setpoint_message(Command(np.array([1.0, 0.0]), 30.0), 0.12, target_system=2))
    bad_crc = bytearray(good)
    bad_crc[-1] ^= 0xFF
    garbage = [
        b"hello, autopilot",
        b"",
        good[:-3],  # truncated
        bytes(bad_crc),
        good + b"\x00\x01",  # a valid message followed by junk: the whole datagram goes
        b"\xfd" + bytes(range(40)),
    ]
    for g in garbage:
        raw.sendto(g, ("127.0.0.1", endpoint.port))
    raw.sendto(good, ("127.0.0.1", endpoint.port))
    assert endpoint.wait_setpoint(120, WAIT_S) is not None  # the good one after the junk
    assert endpoint.counters.bad_datagrams == len(garbage)
    # Garbage does not make its sender a peer; the good datagram from it does.
    assert len(endpoint.peers) == 2


def test_setpoints_for_another_system_or_in_another_frame_are_not_used(endpoint, link, raw):
    cmd = Command(np.array([1.0, 2.0]), 30.0)
    other = setpoint_message(cmd, 0.2, target_system=3)
    body_frame = setpoint_message(cmd, 0.24, target_system=2)
    body_frame.coordinate_frame = mavlink.MAV_FRAME_BODY_NED
    other_component = setpoint_message(cmd, 0.28, target_system=2, target_component=50)
    for m in (other, body_frame, other_component):
        raw.sendto(_pack(m), ("127.0.0.1", endpoint.port))
    assert endpoint.wait_setpoint(200, 0.2) is None
    assert endpoint.setpoint_at(240) is None and endpoint.setpoint_at(280) is None
    assert endpoint.counters.rejected == 1
    assert endpoint.counters.ignored >= 2
    assert endpoint.latest_setpoint is None


def test_two_peers_both_receive_telemetry(endpoint, link, raw):
    raw.sendto(_gcs_heartbeat(), ("127.0.0.1", endpoint.port))
    assert endpoint.wait_peer(WAIT_S, mav_type=mavlink.MAV_TYPE_GCS)
    assert endpoint.send_heartbeat(1.0) == 2
    assert endpoint.send_estimate(_state(3), 0.12) == 2
    assert endpoint.counters.peers == 2 and endpoint.counters.datagrams_out == 4
    gcs = _recv_all(raw, 2)
    assert [m.get_type() for m in gcs] == [
        "HEARTBEAT",
        "SYSTEM_TIME",
        "LOCAL_POSITION_NED",
        "ATTITUDE",
    ]
    assert all(m.get_srcSystem() == 2 and m.get_srcComponent() == 1 for m in gcs)
    assert gcs[1].time_boot_ms == 1000 and gcs[2].time_boot_ms == 120
    assert link.wait_estimate(120, WAIT_S) is not None
    assert (
        link.vehicle_status is not None
        and link.vehicle_status.mav_type == mavlink.MAV_TYPE_HELICOPTER
    )


def test_a_silent_peer_is_dropped_and_taken_back(raw):
    ep = AutopilotEndpoint(0, peer_timeout_s=0.2)
    try:
        raw.sendto(_gcs_heartbeat(), ("127.0.0.1", ep.port))
        assert ep.wait_peer(WAIT_S)
        assert ep.send_estimate(_state(0), 0.0) == 1
        time.sleep(0.3)
        assert ep.peers == [] and ep.send_estimate(_state(1), 0.04) == 0
        raw.sendto(_gcs_heartbeat(), ("127.0.0.1", ep.port))
        assert ep.wait_peer(WAIT_S) and ep.send_estimate(_state(2), 0.08) == 1
        assert ep.counters.peers_seen == 1
    finally:
        ep.close()


@pytest.mark.parametrize(
    ("phase", "armed", "guided", "status"),
    [
        (FailsafePhase.NOMINAL, True, True, mavlink.MAV_STATE_ACTIVE),
        (FailsafePhase.HOLD, True, True, mavlink.MAV_STATE_CRITICAL),
        (FailsafePhase.LAND, True, False, mavlink.MAV_STATE_EMERGENCY),
        (FailsafePhase.LANDED, False, False, mavlink.MAV_STATE_STANDBY),
    ],
)
def test_the_heartbeat_tells_the_failsafe_phase(endpoint, link, phase, armed, guided, status):
    base_mode, custom_mode, system_status = heartbeat_fields(phase)
    assert custom_mode == phase.code and system_status == status
    endpoint.send_heartbeat(2.0, phase=phase)
    deadline = time.monotonic() + WAIT_S
    while link.vehicle_status is None and time.monotonic() < deadline:
        link.poll()
        time.sleep(0.005)
    st = link.vehicle_status
    assert (st.armed, st.guided, st.custom_mode, st.system_status) == (
        armed,
        guided,
        phase.code,
        status,
    )
    assert st.base_mode == base_mode
    assert heartbeat_fields(phase, armed=False)[0] & mavlink.MAV_MODE_FLAG_SAFETY_ARMED == 0


# -- a real ground station: MAVProxy attached headless ------------------------------------
MAVPROXY = Path(sys.executable).with_name("mavproxy.py")
if not MAVPROXY.exists() and shutil.which("mavproxy.py"):
    MAVPROXY = Path(shutil.which("mavproxy.py"))


def _fed_state(k: int) -> State:
    """The fake vehicle's estimate at tick k (25 Hz): flying north-east at 30 m, turning."""
    t = k * 0.04
    return State(
        position=np.array([100.0 + 2.0 * t, -50.0 + 3.0 * t, 30.0 + 0.1 * t]),
        velocity=np.array([2.0, 3.0, 0.1]),
        roll=0.05,
        pitch=-0.02,
        yaw=0.3 + 0.1 * t,
        yaw_rate=0.1,
    )


def test_mavproxy_sees_the_heartbeat_and_the_estimate(tmp_path, raw):
    if not MAVPROXY.exists():
        pytest.skip(f"MAVProxy is not installed beside {sys.executable} (pip install MAVProxy)")
    ep = AutopilotEndpoint(2)  # system id 3
    stop = threading.Event()

    def vehicle() -> None:
        # The world's loop for one aircraft at 25 Hz: heartbeat at 1 Hz, estimate each tick.
        k = 0
        while not stop.is_set() and k < 25 * 15:
            ep.poll()
            if k % 25 == 0:
                ep.send_heartbeat(k * 0.04)
            ep.send_estimate(_fed_state(k), k * 0.04)
            k += 1
            stop.wait(0.04)

    thread = threading.Thread(target=vehicle, daemon=True)
    proc = None
    try:
        thread.start()
        # MAVProxy headless: no shell (--daemon, --non-interactive), no state or logs
        # written (--no-state), its home in tmp_path; its master connects out to our
        # port (so its heartbeats make it a peer) and it forwards all it gets to `raw`.
        proc = subprocess.Popen(
            [
                str(MAVPROXY),
                f"--master=udpout:127.0.0.1:{ep.port}",
                f"--out=udpout:127.0.0.1:{raw.getsockname()[1]}",
                "--daemon",
                "--non-interactive",
                "--no-state",
                f"--state-basedir={tmp_path}",
            ],
            cwd=tmp_path,
            env={**os.environ, "HOME": str(tmp_path)},
            stdin=subprocess.DEVNULL,
            stdout=(tmp_path / "mavproxy.txt").open("w"),
            stderr=subprocess.STDOUT,
            start_new_session=True,  # its own process group, killed whole below
        )
        parser = mavlink.MAVLink(None)
        heartbeat = lpn = None
        raw.settimeout(0.5)
        deadline = time.monotonic() + 15.0
        while (heartbeat is None or lpn is None) and time.monotonic() < deadline:
            assert proc.poll() is None, (tmp_path / "mavproxy.txt").read_text()[-2000:]
            try:
                data = raw.recv(65535)
            except TimeoutError:
                continue
            for m in parser.parse_buffer(data) or []:
                if m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 3:
                    heartbeat = m
                elif m.get_type() == "LOCAL_POSITION_NED" and m.get_srcSystem() == 3:
                    lpn = m
        log = (tmp_path / "mavproxy.txt").read_text()
        assert heartbeat is not None and lpn is not None, log[-2000:]
        assert heartbeat.type == mavlink.MAV_TYPE_HELICOPTER
        assert heartbeat.get_srcComponent() == mavlink.MAV_COMP_ID_AUTOPILOT1
        assert heartbeat.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        # The LOCAL_POSITION_NED is the fed state's, in NED, to the float32 bit.
        k, rest = divmod(lpn.time_boot_ms, 40)
        assert rest == 0
        state = _fed_state(k)
        want, _ = estimate_messages(state, k * 0.04)
        got = [lpn.x, lpn.y, lpn.z, lpn.vx, lpn.vy, lpn.vz]
        assert got == [want.x, want.y, want.z, want.vx, want.vy, want.vz]
        assert got[:3] == pytest.approx(
            [state.position[1], state.position[0], -state.position[2]], abs=1e-4
        )
        assert "Detected vehicle 3:1" in log
    finally:
        if proc is not None:
            _kill_group(proc)
        stop.set()
        thread.join(timeout=5.0)
        # MAVProxy was a peer: a ground station (255) that announced itself as one.
        gcs = [p for p in ep.peers if p.mav_type == mavlink.MAV_TYPE_GCS]
        ep.close()
    assert not thread.is_alive()
    assert gcs and gcs[0].system_id == 255


def _kill_group(proc: subprocess.Popen) -> None:
    """SIGTERM MAVProxy's process group, SIGKILL it if it lingers; reap it."""
    for sig, wait_s in ((signal.SIGTERM, 3.0), (signal.SIGKILL, 5.0)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        try:
            proc.wait(timeout=wait_s)
            break
        except subprocess.TimeoutExpired:
            continue
    proc.wait(timeout=5.0)
