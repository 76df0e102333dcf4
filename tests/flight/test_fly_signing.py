"""A signed flight: forged, unsigned and replayed frames put on the radio topic by someone
outside the team are refused before the decoder, counted, and change nothing."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from swarmsearch.comms.encoding import encode
from swarmsearch.comms.messages import BuildingList, SearchResult, StateReport
from swarmsearch.comms.signing import SigningKey, sign_frame
from swarmsearch.flight.session import SessionOptions, Topics, open_session

ARGV = ["--aircraft", "2", "--seed", "1", "--max-time", "60", "--no-figures", "--quiet"]


def _fly(out: Path, key: Path) -> subprocess.Popen:
    argv = [sys.executable, "-m", "swarmsearch", "fly", *ARGV, "--key", str(key), "--out",
            str(out)]  # fmt: skip
    return subprocess.Popen(argv, start_new_session=True, stderr=subprocess.PIPE, text=True)


def _wait_for(path: Path, proc: subprocess.Popen, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while not path.exists():
        assert proc.poll() is None, proc.stderr.read() if proc.stderr else "fly died"
        assert time.monotonic() < deadline, f"{path} never appeared"
        time.sleep(0.1)
    time.sleep(0.2)  # written atomically, but give the agents a moment to join


def _forgeries(genuine: list[bytes]) -> dict[str, list[bytes]]:
    """Unsigned messages that would matter, frames with a wrong tag, and replays."""
    unsigned = [
        *encode(BuildingList(0, 60000, 1.0, [])),  # "no hiding places": would end search
        *encode(SearchResult(0, 60001, 1.0, 3, True, (10.0, 10.0, 0.0))),  # "found him"
        *encode(StateReport(1, 60002, 1.0, (0.0, 0.0, 30.0), (0.0, 0.0, 0.0), 0.0)),
    ]
    wrong = SigningKey.generate()
    far_future = 2**47  # a timestamp centuries ahead: must not lock the sender out
    bad = [sign_frame(f, wrong, link_id=0, timestamp=far_future) for f in unsigned]
    tampered = []
    for f in genuine[:5]:
        b = bytearray(f)
        b[12] ^= 0xFF  # a payload byte: the tag no longer matches
        tampered.append(bytes(b))
    return {"unsigned": unsigned, "bad_signature": bad + tampered, "replay": genuine[:5]}


@pytest.fixture
def key(tmp_path) -> Path:
    return SigningKey.generate().write(tmp_path / "team.key")


def test_forged_unsigned_and_replayed_frames_are_refused_and_change_nothing(tmp_path, key):
    clean, attacked = tmp_path / "clean", tmp_path / "attacked"
    proc = _fly(clean, key)
    try:
        assert proc.wait(timeout=240) == 0, proc.stderr.read()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    proc = _fly(attacked, key)
    session = None
    try:
        _wait_for(attacked / "flight.json", proc, 60)
        info = json.loads((attacked / "flight.json").read_text())
        topics = Topics(info["team"])
        session = open_session(SessionOptions(connect=[info["zenoh"]]))
        heard: list[bytes] = []
        lock = threading.Lock()

        def listen(sample) -> None:
            with lock:
                heard.append(bytes(sample.payload.to_bytes()))

        sub = session.declare_subscriber(topics.radio("*"), listen)
        deadline = time.monotonic() + 30
        while len(heard) < 20 and time.monotonic() < deadline:
            time.sleep(0.1)
        with lock:
            genuine = [f for f in heard if f[2] & 0x01][:5]  # signed frames of the team
        assert len(genuine) == 5, "heard no team traffic"
        forged = _forgeries(genuine)
        pub = session.declare_publisher(topics.radio(0))  # as if from aircraft 0
        for frames in forged.values():
            for f in frames:
                pub.put(f)
        time.sleep(1.0)
        for f in forged["unsigned"]:  # and again, later in the flight
            pub.put(f)
        sub.undeclare()
        pub.undeclare()
        assert proc.wait(timeout=240) == 0, proc.stderr.read()
    finally:
        if session is not None:
            session.close()
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(10)
    a = json.loads((attacked / "result.json").read_text())
    c = json.loads((clean / "result.json").read_text())
    for p in a["comms"]["per_aircraft"]:
        # Every agent heard every forgery (both are subscribed to radio/*).
        assert p["refused_unsigned"] >= 6
        assert p["refused_bad_signature"] >= 8
        assert p["refused_replay"] >= 1
    for p in c["comms"]["per_aircraft"]:
        assert p["refused_unsigned"] == p["refused_bad_signature"] == p["refused_replay"] == 0
    # The outcome and everything the agents did are the clean flight's.
    for k in ("outcome", "mapping_time_s", "mission_time_s", "transitions", "search_order"):
        assert a[k] == c[k], k
    assert (attacked / "trajectory.csv").read_bytes() == (clean / "trajectory.csv").read_bytes()
