"""The web viewer's serving side without a browser: ``swarmsearch view``, the child server,
:class:`LiveViewer`. Every server runs in a subprocess that the test reaps (the rerun-sdk
cannot stop its web server in-process). Network on 127.0.0.1 only."""

from __future__ import annotations

import importlib.util
import os
import signal
import socket
import subprocess
import sys
import textwrap
import time
import urllib.error
import urllib.parse
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from swarmsearch.cli.main import main
from swarmsearch.errors import InputError
from swarmsearch.viz.viewer import RRD_MAGIC, check_recording, viewer_url

HAS_RERUN = importlib.util.find_spec("rerun") is not None
needs_rerun = pytest.mark.skipif(not HAS_RERUN, reason="needs the view extra (rerun-sdk)")
SRC = Path(__file__).resolve().parents[2] / "src"
ENV = dict(os.environ, PYTHONPATH=os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")]))
TITLE = "<title>Rerun Viewer</title>"


@pytest.fixture(scope="module")
def rrd(tmp_path_factory) -> Path:
    """A few points on the sim_time timeline, written by the rerun-sdk."""
    if not HAS_RERUN:
        pytest.skip("needs the view extra (rerun-sdk)")
    import rerun as rr

    path = tmp_path_factory.mktemp("rrd") / "points.rrd"
    rec = rr.RecordingStream("swarmsearch", recording_id="viewer-test")
    rec.save(str(path))
    for k in range(3):
        rec.set_time("sim_time", duration=0.5 * k)
        rec.log("world/points", rr.Points3D(np.full((4, 3), float(k))))
    rec.flush()
    rec.disconnect()
    return path


def _port_open(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


def _get(url: str, **headers: str) -> tuple[bytes, dict[str, str]]:
    with urllib.request.urlopen(urllib.request.Request(url, headers=headers), timeout=10) as r:
        return r.read(), dict(r.headers)


def test_viewer_url_quotes_the_source():
    url = viewer_url(9090, "http://127.0.0.1:9000/a b.rrd")
    assert url == "http://127.0.0.1:9090/?url=http%3A%2F%2F127.0.0.1%3A9000%2Fa%20b.rrd"


@needs_rerun
def test_a_real_recording_starts_with_the_magic(rrd):
    assert rrd.read_bytes()[:4] == RRD_MAGIC
    assert check_recording(rrd) == rrd.resolve()


@pytest.mark.parametrize(
    "content, fragment",
    [
        (None, "no such file"),
        (b"name,value\n1,2\n", "not a Rerun .rrd recording"),
        (b"RRF1" + bytes(12), "another version"),
        (b"", "not a Rerun .rrd recording"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, content, fragment):
    path = tmp_path / "mission.rrd"
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(InputError, match=fragment):
        check_recording(path)
    assert main(["view", str(path), "--no-browser"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and fragment in err[0] and err[0].startswith("swarmsearch: error:")


def test_a_folder_is_not_a_recording(tmp_path, capsys):
    assert main(["view", str(tmp_path), "--no-browser"]) == 2
    assert "not a file" in capsys.readouterr().err


@needs_rerun
def test_a_port_in_use_is_the_user_s_mistake(rrd, capsys):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        assert main(["view", str(rrd), "--no-browser", "--port", str(port)]) == 2
    assert f"--port: port {port} is in use" in capsys.readouterr().err


def test_without_rerun_sdk_one_line_names_the_extra(tmp_path):
    path = tmp_path / "m.rrd"
    path.write_bytes(RRD_MAGIC + bytes(12))
    code = textwrap.dedent(
        f"""
        import sys
        sys.modules["rerun"] = None  # as if rerun-sdk were not installed
        from swarmsearch.cli.main import main
        sys.exit(main(["view", {str(path)!r}, "--no-browser"]))
        """
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, env=ENV
    )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "pip install 'swarmsearch[view]'" in lines[0]


def _start_view(rrd: Path, *extra: str) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "swarmsearch", "view", str(rrd), "--no-browser", *extra],
        stdout=subprocess.PIPE, text=True, env=ENV,
    )  # fmt: skip
    line = proc.stdout.readline()  # bounded: open_recording gives up after 30 s
    assert line.startswith("Rerun web viewer: "), (line, proc.poll())
    return proc, line.split(": ", 1)[1].strip()


@needs_rerun
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_view_serves_the_page_and_the_file_until_a_signal(rrd, sig):
    proc, url = _start_view(rrd)
    try:
        web_port = urllib.parse.urlsplit(url).port
        file_url = urllib.parse.parse_qs(urllib.parse.urlsplit(url).query)["url"][0]
        data_port = urllib.parse.urlsplit(file_url).port
        assert file_url == f"http://127.0.0.1:{data_port}/points.rrd"
        page, _ = _get(url)
        assert TITLE in page.decode()
        origin = f"http://127.0.0.1:{web_port}"
        body, headers = _get(file_url, Origin=origin)
        assert body == rrd.read_bytes()
        assert headers["Access-Control-Allow-Origin"] == origin
        _, headers = _get(file_url, Origin="http://example.com")
        assert "Access-Control-Allow-Origin" not in headers  # only the viewer's page
        with pytest.raises(urllib.error.HTTPError, match="404"):
            _get(f"http://127.0.0.1:{data_port}/etc/passwd")
        proc.send_signal(sig)
        assert proc.wait(15) == 0
        # its child server is gone with it: both ports closed
        deadline = time.monotonic() + 5
        while (_port_open(web_port) or _port_open(data_port)) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not _port_open(web_port) and not _port_open(data_port)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()


@needs_rerun
def test_the_server_stops_when_view_is_killed(rrd):
    proc, url = _start_view(rrd)
    web_port = urllib.parse.urlsplit(url).port
    try:
        assert _port_open(web_port)
        proc.kill()  # no chance to clean up: the child notices its parent is gone
        proc.wait()
        deadline = time.monotonic() + 10
        while _port_open(web_port) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not _port_open(web_port)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()


@needs_rerun
def test_open_recording_handle_reaps_its_child(rrd):
    from swarmsearch.viz.viewer import open_recording

    with open_recording(rrd) as viewer:
        assert viewer.running()
        page, _ = _get(viewer.url)
        assert TITLE in page.decode()
    assert viewer.process.returncode == 0 and not _port_open(viewer.web_port)


LIVE = """
import sys, urllib.request
import numpy as np
import rerun as rr
from swarmsearch.viz.viewer import LiveViewer

rec = rr.RecordingStream("swarmsearch", recording_id="live-test")
with LiveViewer(rec, save_to=sys.argv[1]) as viewer:
    for k in range(5):
        rec.set_time("sim_time", duration=0.5 * k)
        rec.log("world/points", rr.Points3D(np.random.default_rng(k).uniform(0, 9, (8, 3))))
    rec.flush()
    page = urllib.request.urlopen(viewer.url, timeout=10).read().decode()
    print(viewer.url, viewer.grpc_url, page.count("<title>Rerun Viewer</title>"), flush=True)
"""


@needs_rerun
def test_live_viewer_serves_a_recording_stream(tmp_path):
    from rerun.chunk import RrdReader

    saved = tmp_path / "live.rrd"
    proc = subprocess.run(
        [sys.executable, "-c", LIVE, str(saved)],
        capture_output=True, text=True, timeout=120, env=ENV,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    url, grpc_url, titles = proc.stdout.split()
    assert titles == "1"
    port = urllib.parse.urlsplit(grpc_url.replace("rerun+http", "http")).port
    assert grpc_url == f"rerun+http://127.0.0.1:{port}/relay"
    assert url.startswith("http://127.0.0.1:") and url.endswith(
        urllib.parse.quote(grpc_url, safe="")
    )
    # the stream went to the relay and to the file at once
    reader = RrdReader(saved)
    assert [s.recording_id for s in reader.recordings()] == ["live-test"]
    chunks = [c for c in reader.stream() if str(c.entity_path) == "/world/points"]
    assert sum(c.num_rows for c in chunks) == 5
