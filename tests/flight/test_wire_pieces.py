"""The pieces of a flight that need no process: readings on the wire, pickles, turns,
partitions."""

from __future__ import annotations

import os
import pickle

import numpy as np
import pytest

from swarmsearch.cli.main import main
from swarmsearch.flight import safe_pickle
from swarmsearch.flight.mission import Partition
from swarmsearch.flight.radio import TurnRecord, frame_digest, tag, untag
from swarmsearch.flight.readings_wire import ReadingDecoder, ReadingEncoder, ReadingError
from swarmsearch.sensors.readings import CameraFrame, LaserScan, Sighting


def _scan(t: float, rng) -> LaserScan:
    directions = np.array([[1.0, 0.0, -0.5], [0.8, 0.1, -0.6]])
    ranges = rng.uniform(10, 50, 2)
    ranges[1] = np.nan
    return LaserScan(t, ranges, directions, np.array([0.1, 0.0, -0.2]), 200.0, 0.1)


def test_readings_travel_bit_for_bit():
    rng = np.random.default_rng(0)
    enc, dec = ReadingEncoder(), ReadingDecoder()
    first = enc.encode(_scan(0.08, rng))
    second = enc.encode(_scan(0.16, rng))
    assert len(second) < len(first)  # the repeated beam directions travel once
    a, b = dec.decode(first), dec.decode(second)
    assert b.t == 0.16 and np.array_equal(a.directions_body, b.directions_body)
    assert np.isnan(b.ranges[1]) and b.range_sigma == 0.1
    frame = CameraFrame(
        0.05, rng.normal(size=(3, 2)), np.array([1, 2, 3]), 800.0, 800.0, 640.0, 480.0,
        1280, 960, np.eye(3), np.zeros(3), 0.5,
    )  # fmt: skip
    got = dec.decode(enc.encode(frame))
    assert np.array_equal(got.pixels, frame.pixels) and got.pixels.dtype == np.float64
    assert got.descriptors.dtype == np.int64 and got.width_px == 1280
    s = dec.decode(enc.encode(Sighting(3.0, np.array([1.0, 2.0, 3.0]))))
    assert isinstance(s, Sighting) and s.position.tolist() == [1.0, 2.0, 3.0]


def test_a_corrupt_or_dangling_reading_is_a_clear_error():
    rng = np.random.default_rng(1)
    enc = ReadingEncoder()
    enc.encode(_scan(0.0, rng))
    dangling = enc.encode(_scan(0.08, rng))  # refers to directions this decoder never got
    with pytest.raises(ReadingError, match="never received"):
        ReadingDecoder().decode(dangling)
    with pytest.raises(ReadingError, match="corrupt"):
        ReadingDecoder().decode(b"\x05\x00\x00\x00{nope")


def test_the_pickle_allowlist_refuses_anything_but_our_records():
    assert safe_pickle.loads(safe_pickle.dumps(Partition(((0,), (1,)), 1.0, 2.0))).t1_s == 2.0
    with pytest.raises(pickle.UnpicklingError, match="refused"):
        safe_pickle.loads(pickle.dumps(os.system))
    with pytest.raises(pickle.UnpicklingError, match=r"corrupt|truncated"):
        safe_pickle.loads(b"\x80\x05garbage")


@pytest.mark.parametrize(
    ("answer", "why"),
    [(pickle.dumps(os.system), "refused"), (b"\x80\x05garbage", "truncated")],
)
def test_an_agent_state_the_world_cannot_read_is_a_flight_error(answer, why):
    # The world's side of a query: what the agent sent is refused in one line naming
    # the aircraft (fly prints it as "flight stopped: ..."), never a traceback.
    from swarmsearch.errors import FlightError
    from swarmsearch.flight.remote_brain import RemoteBrain

    class Coordinator:
        def ask(self, i, what):
            return answer

    brain = RemoteBrain.__new__(RemoteBrain)
    brain.id, brain.coord = 3, Coordinator()
    with pytest.raises(FlightError, match=rf"aircraft 3: its final state could not be read.*{why}"):
        brain._unpickle("final")


def test_turn_records_and_tags_round_trip():
    rec = TurnRecord(7, 0.28, 1, (frame_digest(b"abc"),), np.array([[0.0, 1.0, 2.0]]))
    back = TurnRecord.from_json(rec.to_json())
    assert back.digests == rec.digests and np.array_equal(back.positions, rec.positions)
    assert untag(tag(7, 1, 3)) == (7, 1, 3)
    assert untag(b"short") is None and untag(None) is None


def test_a_partition_cuts_only_between_its_groups_and_only_in_its_window():
    p = Partition(((0, 1), (2, 3)), 10.0, 20.0)
    assert p.cuts(15.0, 0, 2) and p.cuts(15.0, 3, 1)
    assert not p.cuts(15.0, 0, 1) and not p.cuts(15.0, 2, 3)
    assert not p.cuts(9.99, 0, 2) and not p.cuts(20.0, 0, 2)
    assert not p.cuts(15.0, 0, 4)  # aircraft 4 is in no group: it hears everyone


@pytest.mark.parametrize("bad", ["0,1@5-9", "0,1|2@9-5", "0|x@1-2", "0|1", "0|99@1-2"])
def test_a_malformed_partition_is_one_line(bad, capsys):
    assert main(["fly", "--partition", bad, "--out", "/nonexistent/never"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "partition" in err[0]


@pytest.mark.parametrize(
    ("option", "bad"),
    [("--kill", "1"), ("--kill", "x@5"), ("--restart", "1@-3"), ("--realtime", "0"),
     ("--kill", "99@5"), ("--restart", "99@5")],  # (no aircraft 99: once dropped unsaid)
)  # fmt: skip
def test_a_malformed_fault_or_clock_is_one_line(option, bad, capsys):
    assert main(["fly", option, bad, "--out", "/nonexistent/never"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and option.strip("-") in err[0], err


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["agent", "--id", "-1", "--connect", "tcp/127.0.0.1:7447"], "--id: expected an aircraft"),
        (["agent", "--id", "254"], "--id: expected an aircraft id from 0 to 253"),
        (["agent", "--id", "0", "--connect", "nonsense"], "--connect: expected a Zenoh endpoint"),
        (["agent", "--id", "0", "--connect", "127.0.0.1:7447"], "--connect: expected a Zenoh"),
        (["agent", "--id", "0", "--listen", "tcp/"], "--listen: expected a Zenoh endpoint"),
        (["agent", "--id", "0", "--timeout", "0"], "--timeout: expected a positive number"),
        (["world", "--listen", "localhost:7447"], "--listen: expected a Zenoh endpoint"),
        (["world", "--connect", "x"], "--connect: expected a Zenoh endpoint"),
        (["fly", "--timeout", "-1"], "--timeout: expected a positive number"),
        (["fly", "--team", "a/b"], "--team: expected a name without '/'"),
        (["world", "--team", "a#"], "--team: expected a name without '/'"),
        (["agent", "--id", "0", "--team", "a*b"], "--team: expected a name without '/'"),
    ],
)
def test_a_bad_endpoint_id_or_timeout_is_one_line_before_anything_starts(argv, fragment, capsys):
    # Refused by the parser (exit 2), not after a 30 s wait for a world or deep in
    # Zenoh's configuration with its traceback.
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--out", "/nonexistent/never"] if argv[0] != "agent" else argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert fragment in err[-1] and not any("Traceback" in line for line in err), err


@pytest.mark.parametrize("command", ["world", "fly", "run"])
def test_a_team_beyond_the_autopilot_ids_is_one_line(command, capsys):
    # 255 aircraft would need system id 255, the ground station's: the world's autopilot
    # endpoint refused it with a traceback. Every command takes the same teams.
    assert main([command, "--aircraft", "255", "--out", "/nonexistent/never"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "from 1 to 254" in err[0], err


def test_a_zenoh_endpoint_it_cannot_parse_is_a_flight_error():
    # The form passes the parser's check but Zenoh refuses the rest: one line still.
    from swarmsearch.errors import FlightError
    from swarmsearch.flight.session import SessionOptions, open_session

    with pytest.raises(FlightError, match=r"zenoh \(peer, foo/bar\): "):
        open_session(SessionOptions(listen=["foo/bar"]))


@pytest.mark.parametrize(
    "script, words",
    [
        # The agent's own one-line error: said without its prefix.
        ("import sys; print('swarmsearch: flight stopped: tick 7: no estimate', "
         "file=sys.stderr); sys.exit(1)", ": tick 7: no estimate"),
        # A bug: the traceback's last line, the exception.
        ("raise KeyError(3)", ": KeyError: 3"),
        # A log line that is not an error: nothing invented from it.
        ("import sys; print('numba: cache loaded'); sys.exit(1)", ""),
    ],
)  # fmt: skip
def test_a_dead_agent_is_named_with_its_last_words(tmp_path, script, words):
    import subprocess
    import sys

    from swarmsearch.errors import FlightError
    from swarmsearch.flight.supervisor import AgentProcesses

    children = AgentProcesses(connect="tcp/127.0.0.1:1", team="t", log_dir=str(tmp_path))
    with open(tmp_path / "agent0.log", "wb") as log:
        p = subprocess.Popen([sys.executable, "-c", script], stdout=log, stderr=log)
    try:
        p.wait(timeout=30)
        children.procs[0] = p
        with pytest.raises(FlightError) as info:
            children.check_alive(0)
    finally:
        children.reap()
    assert str(info.value) == f"aircraft 0's agent process (pid {p.pid}) exited with 1{words}"


def test_an_agent_killed_by_a_signal_is_named_so(tmp_path):
    import subprocess
    import sys

    from swarmsearch.errors import FlightError
    from swarmsearch.flight.supervisor import AgentProcesses

    children = AgentProcesses(connect="tcp/127.0.0.1:1", team="t", log_dir=str(tmp_path))
    p = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    children.procs[0] = p
    try:
        p.kill()
        p.wait(timeout=30)
        with pytest.raises(FlightError, match=r"\(pid \d+\) was killed by SIGKILL$"):
            children.check_alive(0)
    finally:
        children.reap()


def test_a_real_time_turn_gives_up_lost_readings_when_a_newer_turn_waits():
    from swarmsearch.flight.agent_process import AgentProcessError, _Inbox

    inbox = _Inbox()
    inbox.put(5, 1, b"second")
    inbox.put(5, 0, b"first")
    inbox.put(6, 0, b"next turn's")
    assert inbox.take(5, 2, timeout_s=1.0) == [b"first", b"second"]  # in the turn's order
    inbox.put(7, 0, b"one of two")
    # One of its two readings never comes: given up once a newer turn waits ...
    waiting = iter([False, False, True])
    assert inbox.take(7, 2, timeout_s=5.0, give_up=lambda: next(waiting)) is None
    # ... and without a newer turn, after the timeout, one line naming what came.
    inbox.put(8, 0, b"one of three")
    with pytest.raises(AgentProcessError, match=r"^readings of tick 8: 1 of 3 arrived$"):
        inbox.take(8, 3, timeout_s=0.05)
    # The leftovers of the turns before the one taken are dropped with it.
    inbox.put(9, 0, b"x")
    assert inbox.take(9, 1, timeout_s=1.0) == [b"x"] and not inbox._items
