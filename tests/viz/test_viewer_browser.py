"""``swarmsearch view`` in a real browser: headless Chromium loads the viewer and draws.

Setup (module fixtures): find headless Chromium, or install Debian's (apt-get, bounded;
skipped with the reason when it cannot be installed); write a recording
(:func:`recording_path`: the start of a real tiny mission, ``run --record``); serve it with
``swarmsearch view FILE --no-browser --port P`` in a subprocess. Then the page over HTTP
is Rerun's viewer, the viewer in Chromium holds the recording (its entities read back
with Rerun's own reader) and its screenshot is not blank. The screenshot, the page's
state and the browser's log go to ``$SWARMSEARCH_ARTIFACTS`` (else the test's tmp dir).
Every process is reaped, also on failure; the browser part is bounded (BROWSER_S).
"""

from __future__ import annotations

import base64
import importlib.util
import json
import os
import queue
import signal
import subprocess
import sys
import threading
import time
import urllib.parse
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from .chromium import FLAGS, HeadlessChromium, find_chromium, install_chromium

pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("rerun") is None, reason="needs the view extra (rerun-sdk)"
)

INSTALL_S = 600.0  # apt-get update + install chromium: 85 s measured
SERVE_S = 60.0  # `swarmsearch view` up and answering
# Chromium started, viewer drawn, its recording read back: ~30 s measured with the tiny
# mission's start on 2 busy cores (bounded with room for a loaded CI); a 5.5 MB mission
# recording takes longer to draw in software.
BROWSER_S = 200.0 if "SWARMSEARCH_VIEWER_RECORDING" not in os.environ else 300.0
SATURATED_PIXELS = 5000  # drawn data; the viewer's empty UI has ~600, its loading screen 0
SRC = Path(__file__).resolve().parents[2] / "src"


@pytest.fixture(scope="module")
def chromium() -> str:
    """A headless Chromium executable, installed with apt-get if there is none."""
    found = find_chromium()
    if found:
        return found
    found, why = install_chromium(INSTALL_S)
    if found is None:
        pytest.skip(f"headless Chromium is not installed and cannot be: {why}")
    return found


@pytest.fixture(scope="module")
def recording_path(tmp_path_factory) -> Path:
    """The recording the browser opens: ``$SWARMSEARCH_VIEWER_RECORDING`` (e.g. a whole
    mission's ``run --record`` file), else the start of a tiny mission recorded here."""
    named = os.environ.get("SWARMSEARCH_VIEWER_RECORDING")
    if named:
        return Path(named)
    return write_mission_recording(tmp_path_factory.mktemp("rrd"))


def write_mission_recording(out: Path) -> Path:
    """A real recording: the tiny town's pair, the first 12 s of its mission
    (``swarmsearch run --record``), small enough for the software renderer."""
    from swarmsearch.cli.main import main

    argv = ["run", "--scenario", "tiny", "--aircraft", "2", "--max-time", "12", "--record"]
    assert main([*argv, "--no-figures", "--quiet", "--out", str(out)]) == 0
    return out / "mission.rrd"


def _free_port() -> int:
    from swarmsearch.viz.viewer import free_port

    return free_port()


@pytest.fixture(scope="module")
def served(recording_path):
    """``swarmsearch view FILE --no-browser --port P`` running; yields its URL."""
    port = _free_port()
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.Popen(
        [sys.executable, "-m", "swarmsearch", "view", str(recording_path), "--no-browser",
         "--port", str(port)],
        stdout=subprocess.PIPE, text=True, env=env,
    )  # fmt: skip
    try:
        lines: queue.Queue[str] = queue.Queue()
        threading.Thread(target=lambda: lines.put(proc.stdout.readline()), daemon=True).start()
        try:
            line = lines.get(timeout=SERVE_S)
        except queue.Empty:
            pytest.fail(f"swarmsearch view printed no URL within {SERVE_S:.0f} s")
        assert line.startswith("Rerun web viewer: "), (line, proc.poll())
        url = line.split(": ", 1)[1].strip()
        assert url.startswith(f"http://127.0.0.1:{port}/?url=")
        yield url
        # Ctrl-C ends the view cleanly: exit 0, its server child reaped.
        proc.send_signal(signal.SIGINT)
        assert proc.wait(15) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()


@pytest.fixture
def artifacts(tmp_path) -> Path:
    """Where the screenshot and the browser's log go: $SWARMSEARCH_ARTIFACTS or tmp."""
    named = os.environ.get("SWARMSEARCH_ARTIFACTS")
    out = Path(named) if named else tmp_path
    out.mkdir(parents=True, exist_ok=True)
    return out


def test_the_page_is_rerun_s_viewer_and_the_file_is_served(served, recording_path):
    with urllib.request.urlopen(served, timeout=10) as r:
        html = r.read().decode()
    assert "<title>Rerun Viewer</title>" in html
    file_url = urllib.parse.parse_qs(urllib.parse.urlsplit(served).query)["url"][0]
    origin = served.split("/?", 1)[0]
    req = urllib.request.Request(file_url, headers={"Origin": origin})
    with urllib.request.urlopen(req, timeout=10) as r:
        assert r.headers["Access-Control-Allow-Origin"] == origin
        assert r.read() == recording_path.read_bytes()


# What the page tells about the viewer: started, crashed, an error shown, the loading text.
STATE_JS = """JSON.stringify((() => {
  const h = window._handle, c = document.getElementById("the_canvas_id");
  const t = document.getElementById("center_text");
  return {title: document.title, started: !!h, panicked: h ? h.has_panicked() : false,
          canvas: c ? c.className : null,
          error: t && t.classList.contains("visible") ? t.innerText : null,
          status: (document.getElementById("loading_status") || {}).textContent || null};
})())"""
# The viewer's active recording as .rrd bytes (base64), or null while it has none.
RECORDING_JS = """(() => {
  let b; try { b = window._handle.save_recording(); } catch (e) { return null; }
  let s = ""; for (let i = 0; i < b.length; i += 0x8000)
    s += String.fromCharCode.apply(null, b.subarray(i, i + 0x8000));
  return btoa(s);
})()"""


def _entities(path: Path) -> tuple[list[str], set[str]]:
    """The recording ids and entity paths of an .rrd file (Rerun's own reader)."""
    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    return [s.recording_id for s in reader.recordings()], {
        str(c.entity_path) for c in reader.stream() if not str(c.entity_path).startswith("/__")
    }


def _pixels(png: bytes) -> tuple[int, int]:
    """Distinct colours and saturated pixels (max - min channel > 80) of a PNG."""
    import io

    from PIL import Image

    rgb = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(np.int32)
    colours = len(np.unique(rgb.reshape(-1, 3) @ np.array([1 << 16, 1 << 8, 1])))
    return colours, int((rgb.max(axis=-1) - rgb.min(axis=-1) > 80).sum())


def test_chromium_draws_the_recording(chromium, served, recording_path, artifacts, tmp_path):
    want_ids, want_entities = _entities(recording_path)
    deadline = time.monotonic() + BROWSER_S
    state: dict = {"started": False, "error": None, "panicked": False}
    held: set[str] = set()
    png, colours, saturated = b"", 0, 0
    timeline: list[str] = []

    def left() -> float:
        return max(0.5, deadline - time.monotonic())

    def note(what: str) -> None:
        timeline.append(f"{BROWSER_S - (deadline - time.monotonic()):6.1f} s  {what}")

    browser = HeadlessChromium(chromium, tmp_path / "profile", artifacts / "chromium.log")
    page = None
    try:
        with browser:
            page = browser.page
            # The viewport before the page loads: a resize later makes the viewer redo
            # its render targets (measured: a 40 s stall in software rendering).
            page.call("Emulation.setDeviceMetricsOverride", width=1280, height=800,
                      deviceScaleFactor=1, mobile=False)  # fmt: skip
            page.call("Page.navigate", url=served)
            note("navigated")
            while time.monotonic() < deadline:  # the viewer starts
                state = json.loads(page.evaluate(STATE_JS, left()))
                if state["started"] or state["error"] or state["panicked"]:
                    break
                time.sleep(0.5)
            note(f"viewer started: {state['started']}")
            while state["started"] and time.monotonic() < deadline:  # it draws (slowly)
                shot = page.call("Page.captureScreenshot", left(), format="png")
                png = base64.b64decode(shot["data"])
                colours, saturated = _pixels(png)
                note(f"screenshot: {colours} colours, {saturated} saturated pixels")
                if saturated >= SATURATED_PIXELS:
                    break
                time.sleep(1.0)
            # What it holds, read back once it has drawn: encoding the recording in the
            # page is not free, polled often it slows a large file's loading down.
            while state["started"] and time.monotonic() < deadline:
                data = page.evaluate(RECORDING_JS, left())
                if data:
                    got = tmp_path / "held.rrd"
                    got.write_bytes(base64.b64decode(data))
                    ids, held = _entities(got)
                    note(f"viewer holds {len(held)} entities ({got.stat().st_size} bytes)")
                    if ids == want_ids and held >= want_entities:
                        break
                time.sleep(3.0)
            state = json.loads(page.evaluate(STATE_JS, left()))
            if saturated >= SATURATED_PIXELS and time.monotonic() < deadline:
                # The one kept: the viewer with all of the recording loaded.
                shot = page.call("Page.captureScreenshot", left(), format="png")
                last = base64.b64decode(shot["data"])
                if _pixels(last)[1] >= SATURATED_PIXELS:
                    png = last
                    colours, saturated = _pixels(png)
                    note(f"final screenshot: {colours} colours, {saturated} saturated pixels")
    finally:
        (artifacts / "viewer.png").write_bytes(png)
        report = {"url": served, "state": state, "timeline": timeline, "flags": FLAGS,
                  "console": page.console() if page else []}  # fmt: skip
        (artifacts / "viewer-page.json").write_text(json.dumps(report, indent=1))

    assert state.get("title") == "Rerun Viewer"
    assert not state.get("error") and not state.get("panicked"), state
    assert state.get("started"), f"the viewer did not start in {BROWSER_S:.0f} s: {state}"
    assert held >= want_entities, f"the viewer holds {sorted(held)}, not {sorted(want_entities)}"
    assert colours >= 256 and saturated >= SATURATED_PIXELS, (
        f"blank screenshot ({colours} colours, {saturated} saturated pixels): "
        f"see {artifacts / 'viewer.png'}"
    )
