"""``run --view`` and ``fly --view``: the live viewer serves while the mission flies and
after it, until Ctrl-C; with ``--record`` the same stream goes to the file. Each command
runs in a subprocess that the test reaps; network on 127.0.0.1 only."""

from __future__ import annotations

import collections
import importlib.util
import os
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("rerun") is None, reason="needs the view extra (rerun-sdk)"
)
SRC = Path(__file__).resolve().parents[2] / "src"
ENV = dict(os.environ, PYTHONPATH=os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")]))


def _live(argv: list[str], out: Path, timeout_s: float = 240.0) -> tuple[str, dict]:
    """Start ``swarmsearch <argv> --view``, wait for the mission to end, fetch the page,
    interrupt it; returns (the page, the recording's rows per entity)."""
    from swarmsearch.viz.viewer import free_port

    port = free_port()
    cmd = [sys.executable, "-m", "swarmsearch", *argv, "--view", "--view-port", str(port)]
    cmd += ["--record", "--no-figures", "--out", str(out)]
    proc = subprocess.Popen(cmd, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, start_new_session=True)  # fmt: skip
    lines: list[str] = []
    try:
        deadline = time.monotonic() + timeout_s
        assert proc.stdout is not None
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            lines.append(line)
            if "the mission is over" in line:
                break
        assert any("the mission is over" in x for x in lines), "".join(lines[-20:])
        assert any(f"http://127.0.0.1:{port}/" in x for x in lines)
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=10) as r:
            page = r.read().decode()
        assert proc.poll() is None  # it serves on after the mission
        proc.send_signal(signal.SIGINT)
        # Closing the stream and merging the agents' parts (a fresh interpreter running
        # `rerun rrd merge`) took over 60 s once beside the rest of the suite on 2 cores.
        code = proc.wait(timeout=150)
        assert code == 0, f"exit {code}: " + proc.stdout.read()[-3000:]
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    import rerun as rr

    reader = rr.chunk.RrdReader(str(out / "mission.rrd"))
    rows: collections.Counter = collections.Counter()
    for c in reader.store().stream().to_chunks():
        rows[c.entity_path] += c.num_rows
    return page, rows


def test_run_view_serves_the_mission_live_and_records_the_same_stream(tmp_path):
    page, rows = _live(["run", "--scenario", "tiny", "--aircraft", "2"], tmp_path / "run")
    assert "<title>Rerun Viewer</title>" in page
    assert rows["/world/aircraft/1"] > 0 and rows["/maps/0/height"] > 0
    assert rows["/log/mission"] == 1  # the stream reached the end before the file closed


def test_fly_view_streams_every_process_into_one_viewer(tmp_path):
    """In fly the maps are in the agent processes: each logs its own part into the live
    viewer and into a part file, merged into the recording once the viewer stops (this
    is also the test of ``fly --record``)."""
    out = tmp_path / "fly"
    page, rows = _live(["fly", "--scenario", "tiny", "--aircraft", "2", "--timeout", "20"], out)
    assert "<title>Rerun Viewer</title>" in page
    assert rows["/world/aircraft/0"] > 0
    for i in range(2):
        assert rows[f"/maps/{i}/height"] > 0  # agent i's part
        assert rows[f"/modes/{i}"] >= 2  # the world's
    assert not list(out.glob("mission.rrd.agent-*"))
