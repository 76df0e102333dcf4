"""A real ground station attached to a real flight: MAVProxy on one aircraft's autopilot.

``swarmsearch fly`` runs as a subprocess in its own process group; once it has written
``flight.json`` the test starts MAVProxy headless (no shell, no console, no state
files, a private ``HOME``) against aircraft 1's autopilot UDP port and reads what
MAVProxy forwards to a socket of the test with pymavlink. What MAVProxy saw must be the
flight itself: aircraft 1's HEARTBEAT (a helicopter, system id 2) and
LOCAL_POSITION_NED estimates equal, after NED -> ENU, to aircraft 1's rows of the
flight's own ``trajectory.csv`` (the default nav preset: the estimate is the truth).

Loopback only; every wait is bounded; MAVProxy's and fly's process groups are killed
in a ``finally``, and the test checks that no process of the flight's team outlives it.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from swarmsearch.geometry.frames import ned_to_enu

MAVPROXY = Path(sys.executable).with_name("mavproxy.py")
if not MAVPROXY.exists() and shutil.which("mavproxy.py"):
    MAVPROXY = Path(shutil.which("mavproxy.py"))

AIRCRAFT = 1  # the aircraft MAVProxy watches: system id AIRCRAFT + 1
# Simulated seconds: long enough for MAVProxy to start (~1 s of wall time) and see
# many records, short enough that fly ends on its own well inside the bound below
# on a loaded 2-core machine (fly of two aircraft runs at ~0.3-1x real time there).
MAX_TIME_S = 20.0
FLY_BOUND_S = 75.0  # wall seconds for the whole flight, start-up included
# float32 on the wire (~4e-6 m at these magnitudes) + the CSV's 3 decimals (5e-4).
TOL_M = 6e-4


def _team_processes(team: str) -> list[tuple[int, str]]:
    """Live processes whose command line names ``team`` (fly's agents carry --team)."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit() or int(d.name) == os.getpid():
            continue
        try:
            cmd = (d / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if team.encode() in cmd:
            out.append((int(d.name), b" ".join(cmd).decode(errors="replace")))
    return out


def _kill_group(proc: subprocess.Popen | None) -> None:
    """SIGTERM a child's process group, SIGKILL it if it lingers; reap the child."""
    if proc is None:
        return
    for sig, wait_s in ((signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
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


def _trajectory_rows(path: Path, aircraft: int) -> dict[str, np.ndarray]:
    """Aircraft's rows of trajectory.csv: t as written (3 decimals) -> x, y, z, vx, vy, vz."""
    rows = {}
    with path.open(newline="") as f:
        for row in csv.DictReader(f):
            if int(row["aircraft"]) == aircraft:
                rows[row["t"]] = np.array(
                    [float(row[k]) for k in ("x", "y", "z", "vx", "vy", "vz")]
                )
    return rows


@pytest.fixture
def gcs_socket():
    """The test's UDP socket on loopback: where MAVProxy forwards what it hears."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        s.bind(("127.0.0.1", 0))
        s.settimeout(0.5)
        yield s
    finally:
        s.close()


def test_mavproxy_attached_during_a_fly_sees_the_flight(tmp_path, gcs_socket):
    if not MAVPROXY.exists():
        pytest.skip(f"MAVProxy is not installed beside {sys.executable} (pip install MAVProxy)")
    out = tmp_path / "fly"
    argv = [
        sys.executable, "-m", "swarmsearch", "fly", "--aircraft", "2",
        "--max-time", f"{MAX_TIME_S:g}", "--no-figures", "--quiet", "--timeout", "20",
        "--out", str(out),
    ]  # fmt: skip
    fly = mavproxy = None
    team = None
    heartbeats, positions = [], []
    try:
        fly = subprocess.Popen(
            argv,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=(tmp_path / "fly.err").open("w"),
            start_new_session=True,  # its own process group: killed whole below
        )
        deadline = time.monotonic() + FLY_BOUND_S
        flight_json = out / "flight.json"
        while not flight_json.exists():
            assert fly.poll() is None, (tmp_path / "fly.err").read_text()[-2000:]
            assert time.monotonic() < deadline, "fly wrote no flight.json"
            time.sleep(0.05)
        time.sleep(0.05)  # written whole by write_json; one more look if it is mid-write
        flight = json.loads(flight_json.read_text())
        team = flight["team"]
        (port,) = [a["port"] for a in flight["autopilot"] if a["id"] == AIRCRAFT]
        host = next(a["host"] for a in flight["autopilot"] if a["id"] == AIRCRAFT)
        assert host == "127.0.0.1"
        # MAVProxy headless, as tests/flight/test_autopilot.py found it works: udpout
        # makes it send first (its 1 Hz heartbeats make it a peer of the endpoint).
        mavproxy = subprocess.Popen(
            [
                str(MAVPROXY),
                f"--master=udpout:127.0.0.1:{port}",
                f"--out=udpout:127.0.0.1:{gcs_socket.getsockname()[1]}",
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
            start_new_session=True,
        )
        parser = mavlink.MAVLink(None)
        # Read until the flight ends (it writes its outputs then) or the bound.
        while fly.poll() is None and time.monotonic() < deadline:
            assert mavproxy.poll() is None, (tmp_path / "mavproxy.txt").read_text()[-2000:]
            try:
                data = gcs_socket.recv(65535)
            except TimeoutError:
                continue
            for m in parser.parse_buffer(data) or []:
                if m.get_srcSystem() != AIRCRAFT + 1:
                    continue
                if m.get_type() == "HEARTBEAT":
                    heartbeats.append(m)
                elif m.get_type() == "LOCAL_POSITION_NED":
                    positions.append(m)
        assert fly.poll() is not None, f"fly did not finish within {FLY_BOUND_S:g} s"
        assert fly.returncode == 0, (tmp_path / "fly.err").read_text()[-2000:]
    finally:
        _kill_group(mavproxy)
        _kill_group(fly)
    if team is not None:
        assert not _team_processes(team)
    log = (tmp_path / "mavproxy.txt").read_text()
    assert f"Detected vehicle {AIRCRAFT + 1}:1" in log, log[-2000:]

    # Aircraft 1's autopilot: a helicopter, our generic autopilot, armed, component 1.
    assert heartbeats, log[-2000:]
    hb = heartbeats[0]
    assert hb.type == mavlink.MAV_TYPE_HELICOPTER
    assert hb.autopilot == mavlink.MAV_AUTOPILOT_GENERIC
    assert hb.get_srcComponent() == mavlink.MAV_COMP_ID_AUTOPILOT1
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED

    # Every LOCAL_POSITION_NED whose time has a trajectory row (recorded at the record
    # rate, not every tick) is that row, NED -> ENU, within float32 and 3 decimals.
    rows = _trajectory_rows(out / "trajectory.csv", AIRCRAFT)
    matched = 0
    for m in positions:
        row = rows.get(f"{m.time_boot_ms / 1000:.3f}")
        if row is None:
            continue
        got = np.concatenate(
            [ned_to_enu(np.array([m.x, m.y, m.z])), ned_to_enu(np.array([m.vx, m.vy, m.vz]))]
        )
        np.testing.assert_allclose(got, row, rtol=0, atol=TOL_M, err_msg=f"t={m.time_boot_ms} ms")
        matched += 1
    # MAVProxy attaches about a second of wall time after flight.json: most of the
    # flight's records are still ahead of it.
    assert matched >= 10, (matched, len(positions))
    # The aircraft moved while MAVProxy watched, so the match is not of a hover.
    seen = np.array([[m.x, m.y] for m in positions])
    assert np.ptp(seen, axis=0).max() > 1.0
