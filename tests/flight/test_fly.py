"""``swarmsearch fly``: separate processes give what ``run`` gives, and leave nothing behind.

Every flight here is on loopback (the world listens on 127.0.0.1, multicast scouting
off), bounded by ``--timeout`` and the test's own timeout, and ``fly`` reaps its
children in a ``finally``; the tests check that no agent process outlives it.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from swarmsearch.cli.main import main


def _doc(path: Path) -> dict:
    doc = json.loads((path / "result.json").read_text())
    doc.pop("wall_time_s")
    return doc


def _agents_of(pid: int) -> list[int]:
    """Live processes whose command line says they are an agent of ``fly`` ``pid``."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            cmd = (d / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if b"agent" in cmd and f"fly{pid}".encode() in cmd:
            out.append(int(d.name))
    return out


@pytest.mark.parametrize(
    "argv",
    [
        ["--aircraft", "1", "--seed", "0", "--max-time", "40"],
        ["--aircraft", "2", "--seed", "1", "--max-time", "40"],
        ["--aircraft", "2", "--seed", "4", "--network", "serial-900mhz", "--loss", "0.1",
         "--max-time", "30"],
        # A moving fugitive: the agents' belief travels in the mission, and the flight
        # holds him in sight before it ends, as the in-process run does.
        ["--scenario", "tiny", "--aircraft", "2", "--seed", "3", "--fugitive-moves",
         "--max-time", "60"],
        # The best combination of docs/strategies.md, every place searched: its early
        # searches, allocation, cover and give-way travel in the mission too (an early
        # search's bound method once made every such flight die at its last step).
        ["--scenario", "tiny", "--aircraft", "2", "--seed", "1", "--fugitive", "none",
         "--strategy", "partition", "--search", "allocated", "--search-while-mapping",
         "--set", "search.loop=cover", "--set", "guidance.give_way_m=45.72",
         "--set", "search.approach=mapping", "--max-time", "60"],
    ],
    ids=["one", "pair", "pair-serial-lossy", "pair-moving-fugitive", "pair-best-combination"],
)  # fmt: skip
def test_lockstep_flight_equals_the_in_process_run(tmp_path, argv):
    assert main(["run", *argv, "--no-figures", "--quiet", "--out", str(tmp_path / "run")]) == 0
    assert main(["fly", *argv, "--no-figures", "--quiet", "--out", str(tmp_path / "fly")]) == 0
    run, fly = _doc(tmp_path / "run"), _doc(tmp_path / "fly")
    processes = fly.pop("processes")
    flight = fly.pop("flight")
    assert run == fly
    assert flight["faults"] == [] and flight["clock"] == "lockstep"
    ran = (tmp_path / "run" / "trajectory.csv").read_bytes()
    assert ran == (tmp_path / "fly" / "trajectory.csv").read_bytes()
    # One world and one agent per aircraft, each with its pid and a clean exit.
    n = run["aircraft"]
    assert [p["role"] for p in processes] == ["world"] + ["agent"] * n
    assert all(p["exit"] == 0 and p["pid"] > 0 for p in processes)
    assert len({p["pid"] for p in processes}) == n + 1
    assert not _agents_of(os.getpid())


def test_a_child_that_dies_stops_the_flight_with_one_line(tmp_path):
    """Kill an agent from outside: fly exits non-zero, names it, and leaves no process."""
    argv = [
        sys.executable, "-m", "swarmsearch", "fly", "--aircraft", "2", "--max-time", "300",
        "--no-figures", "--quiet", "--timeout", "20", "--out", str(tmp_path),
    ]  # fmt: skip
    fly = subprocess.Popen(argv, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        victims: list[int] = []
        while time.monotonic() < deadline and len(victims) < 2:
            victims = _agents_of(fly.pid)
            time.sleep(0.2)
        assert len(victims) == 2, "the agents never started"
        time.sleep(2.0)  # let the flight get going
        os.kill(victims[1], signal.SIGKILL)
        _, err = fly.communicate(timeout=60)
    finally:
        if fly.poll() is None:
            os.killpg(fly.pid, signal.SIGKILL)
            fly.wait(10)
    assert fly.returncode != 0
    lines = [ln for ln in err.strip().splitlines() if ln]
    assert len(lines) == 1, err
    assert "aircraft" in lines[0] and "was killed by SIGKILL" in lines[0], lines[0]
    assert "Traceback" not in err
    time.sleep(0.5)
    assert not _agents_of(fly.pid)


def test_a_real_time_flight_is_paced_by_the_wall_clock(tmp_path):
    """Paced at 4x: the world waits for the wall clock, agents answer when they can."""
    argv = ["--aircraft", "2", "--seed", "0", "--max-time", "20", "--realtime", "4"]
    t0 = time.monotonic()
    assert main(["fly", *argv, "--no-figures", "--quiet", "--out", str(tmp_path)]) == 0
    wall = time.monotonic() - t0
    doc = json.loads((tmp_path / "result.json").read_text())
    assert doc["flight"]["clock"] == "realtime" and doc["flight"]["realtime_factor"] == 4.0
    assert doc["wall_time_s"] >= 20 / 4 - 0.1  # never faster than the pace
    assert wall < 120
    # The agents flew: they mapped (coverage grows) and the vehicles moved.
    assert doc["coverage_curve"][-1][1] > 0.05
    assert all(d > 20 for d in doc["distance_flown_m"])
    assert all(p["exit"] == 0 for p in doc["processes"])
    # Each process counts the turns it was too late for or lost, out of the world's
    # 20 s x 25 Hz = 500. How many depends on the CPU it got (a starved machine skips
    # more than half: 268 of 500 beside three busy loops on 2 cores), so the bound is
    # only that some turns were flown; the flight itself is checked above.
    for a in doc["flight"]["aircraft"]:
        assert a["turns_skipped"] >= 0 and a["turns_incomplete"] >= 0
        assert a["turns_skipped"] + a["turns_incomplete"] < 500, a


def test_world_and_agents_started_apart_fly_the_same_mission(tmp_path):
    """`swarmsearch world` and two `swarmsearch agent` started by hand, as on two
    machines: the same result as `run`."""
    from swarmsearch.flight.supervisor import free_tcp_port

    argv = ["--aircraft", "2", "--seed", "1", "--max-time", "20", "--no-figures", "--quiet"]
    assert main(["run", *argv, "--out", str(tmp_path / "run")]) == 0
    endpoint = f"tcp/127.0.0.1:{free_tcp_port()}"
    team = f"apart{os.getpid()}"
    py = [sys.executable, "-m", "swarmsearch"]
    world = subprocess.Popen(
        [*py, "world", *argv, "--listen", endpoint, "--team", team,
         "--out", str(tmp_path / "world")],
        stderr=subprocess.PIPE, text=True, start_new_session=True,
    )  # fmt: skip
    agents = [
        subprocess.Popen(
            [*py, "agent", "--id", str(i), "--connect", endpoint, "--team", team],
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        for i in range(2)
    ]
    try:
        assert world.wait(timeout=240) == 0, world.stderr.read()
        for a in agents:
            assert a.wait(timeout=30) == 0, a.stderr.read()
    finally:
        for p in (world, *agents):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(10)
    doc = _doc(tmp_path / "world")
    processes = doc.pop("processes")
    doc.pop("flight")
    assert [p["role"] for p in processes] == ["world"]  # the agents are not its children
    assert doc == _doc(tmp_path / "run")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupted_flight_leaves_no_process(tmp_path, sig):
    argv = [
        sys.executable, "-m", "swarmsearch", "fly", "--aircraft", "2", "--max-time", "300",
        "--no-figures", "--quiet", "--out", str(tmp_path),
    ]  # fmt: skip
    fly = subprocess.Popen(argv, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and len(_agents_of(fly.pid)) < 2:
            time.sleep(0.2)
        assert len(_agents_of(fly.pid)) == 2, "the agents never started"
        time.sleep(1.0)
        fly.send_signal(sig)
        _, err = fly.communicate(timeout=60)
    finally:
        if fly.poll() is None:
            os.killpg(fly.pid, signal.SIGKILL)
            fly.wait(10)
    assert fly.returncode == 130, err
    assert err.strip().splitlines() == ["swarmsearch: interrupted"]
    time.sleep(0.5)
    assert not _agents_of(fly.pid)


def test_agents_die_with_a_fly_killed_outright(tmp_path):
    """SIGKILL leaves fly no finally: the kernel ends its agents (PR_SET_PDEATHSIG)."""
    argv = [
        sys.executable, "-m", "swarmsearch", "fly", "--aircraft", "2", "--max-time", "300",
        "--no-figures", "--quiet", "--out", str(tmp_path),
    ]  # fmt: skip
    fly = subprocess.Popen(argv, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and len(_agents_of(fly.pid)) < 2:
            time.sleep(0.2)
        agents = _agents_of(fly.pid)
        assert len(agents) == 2, "the agents never started"
        time.sleep(1.0)
        fly.kill()
        fly.wait(10)
        deadline = time.monotonic() + 10
        while _agents_of(fly.pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not _agents_of(fly.pid)
    finally:
        for pid in _agents_of(fly.pid):
            os.kill(pid, signal.SIGKILL)


def test_fly_warms_up_only_the_kernels_of_the_sensors_its_team_carries(tmp_path, monkeypatch):
    from swarmsearch.sim import warmup

    asked: list = []

    class Stop(Exception):
        pass

    def fake_warm_up(*, notice=None, sensors=None, force=False):
        asked.append(sensors)
        raise Stop  # before any process starts: only the warm-up's arguments matter

    monkeypatch.setattr(warmup, "warm_up", fake_warm_up)
    argv = ["fly", "--scenario", "tiny", "--aircraft", "2", "--sensors", "laser,camera"]
    with pytest.raises(Stop):
        main([*argv, "--quiet", "--no-figures", "--out", str(tmp_path)])
    assert asked == [["laser", "camera"]]
