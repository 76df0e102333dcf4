"""Headless Chromium for the browser tests: find it, install it, drive it (stdlib only).

The Rerun web viewer is a wasm app drawing with WebGL: ``chromium --screenshot`` fires
at the page's load event, seconds before the viewer has compiled its wasm and drawn a
frame (``--virtual-time-budget`` does not wait for wasm compilation either). So the test
drives Chromium through the DevTools protocol instead: a websocket on 127.0.0.1 to the
page, ``Runtime.evaluate`` to ask the page how far the viewer got,
``Page.captureScreenshot`` once it has drawn. The websocket client below is the few
lines of RFC 6455 the protocol needs (text frames, no extensions).

Flags (:data:`FLAGS`): headless with no GPU, WebGL drawn by SwiftShader (software) via
ANGLE, allowed explicitly (``--enable-unsafe-swiftshader``: Chromium no longer falls
back to it silently), no sandbox (the tests run as root), no network but 127.0.0.1
(``--host-resolver-rules``: the viewer's page links Google Fonts; nothing leaves the
machine), no first-run or background requests.
"""

from __future__ import annotations

import base64
import fcntl
import json
import os
import shutil
import signal
import socket
import struct
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path
from typing import Any

__all__ = ["FLAGS", "DevTools", "HeadlessChromium", "find_chromium", "install_chromium"]

NAMES = ("chromium", "chromium-headless-shell", "chromium-browser", "google-chrome")
FLAGS = (
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--window-size=1280,800",
    "--no-first-run",
    "--no-default-browser-check",
    "--disable-dev-shm-usage",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--mute-audio",
    "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
)
LOCK = Path(tempfile.gettempdir()) / "swarmsearch-chromium-install.lock"


def find_chromium() -> str | None:
    """The headless Chromium to use: ``$SWARMSEARCH_CHROMIUM`` or one on the PATH."""
    named = os.environ.get("SWARMSEARCH_CHROMIUM")
    if named:
        return shutil.which(named)
    for name in NAMES:
        path = shutil.which(name)
        if path:
            return path
    return None


def install_chromium(timeout_s: float) -> tuple[str | None, str]:
    """Install Debian's ``chromium`` with apt-get; ``(path, "")`` or ``(None, why not)``.

    Bounded by ``timeout_s`` (apt-get update included). Parallel test workers take a
    file lock, so one installs and the others find it installed.
    """
    if shutil.which("apt-get") is None:
        return None, "no apt-get on this machine"
    if os.geteuid() != 0:
        return None, "not root: cannot apt-get install chromium"
    deadline = time.monotonic() + timeout_s
    with LOCK.open("w") as lock:
        while True:  # the lock, bounded
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() > deadline:
                    return None, "another worker's chromium install did not finish"
                time.sleep(1.0)
        found = find_chromium()
        if found:
            return found, ""
        env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
        script = "apt-get update -q && apt-get install -y -q -o DPkg::Lock::Timeout=120 chromium"
        proc = subprocess.Popen(
            ["sh", "-c", script],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=env,
            start_new_session=True,
        )
        try:
            out, _ = proc.communicate(timeout=max(1.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
            return None, f"apt-get install chromium did not finish within {timeout_s:.0f} s"
        if proc.returncode != 0:
            tail = " | ".join(out.strip().splitlines()[-3:])
            return None, f"apt-get install chromium failed ({proc.returncode}): {tail}"
    found = find_chromium()
    return (found, "") if found else (None, "chromium installed but not on the PATH")


class WebSocket:
    """A minimal websocket client (RFC 6455): text frames out, text/binary frames in."""

    def __init__(self, host: str, port: int, path: str, timeout_s: float) -> None:
        self.sock = socket.create_connection((host, port), timeout=timeout_s)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall(
            (
                f"GET {path} HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\n"
                f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                "Sec-WebSocket-Version: 13\r\n\r\n"
            ).encode()
        )
        self.buf = bytearray()
        while b"\r\n\r\n" not in self.buf:
            self._fill()
        end = self.buf.index(b"\r\n\r\n")
        head = bytes(self.buf[:end])
        del self.buf[: end + 4]
        status = head.split(b"\r\n", 1)[0]
        if b" 101 " not in status:
            raise ConnectionError(f"websocket handshake refused: {status!r}")

    def _fill(self) -> None:
        chunk = self.sock.recv(1 << 16)
        if not chunk:
            raise ConnectionError("the browser closed the DevTools connection")
        self.buf += chunk

    def _read(self, n: int) -> bytes:
        while len(self.buf) < n:
            self._fill()
        out = bytes(self.buf[:n])
        del self.buf[:n]
        return out

    def send(self, text: str) -> None:
        data = text.encode()
        n = len(data)
        if n < 126:
            head = struct.pack(">BB", 0x81, 0x80 | n)
        elif n < 1 << 16:
            head = struct.pack(">BBH", 0x81, 0x80 | 126, n)
        else:
            head = struct.pack(">BBQ", 0x81, 0x80 | 127, n)
        mask = os.urandom(4)  # a client must mask its frames
        masked = bytes(b ^ mask[i % 4] for i, b in enumerate(data))
        self.sock.sendall(head + mask + masked)

    def recv(self) -> str:
        parts = []
        while True:
            b0, b1 = self._read(2)
            opcode, n = b0 & 0x0F, b1 & 0x7F
            if n == 126:
                (n,) = struct.unpack(">H", self._read(2))
            elif n == 127:
                (n,) = struct.unpack(">Q", self._read(8))
            payload = self._read(n)  # a server does not mask
            if opcode == 0x8:
                raise ConnectionError("the browser closed the DevTools connection")
            if opcode in (0x9, 0xA):
                continue  # ping/pong: the browser does not expect an answer here
            parts.append(payload)
            if b0 & 0x80:  # FIN
                return b"".join(parts).decode()

    def settimeout(self, seconds: float) -> None:
        self.sock.settimeout(max(0.1, seconds))

    def close(self) -> None:
        self.sock.close()


class DevTools:
    """Commands to one page over the DevTools protocol; events are kept in :attr:`events`."""

    def __init__(self, ws: WebSocket) -> None:
        self.ws = ws
        self.next_id = 0
        self.events: list[dict[str, Any]] = []

    def call(self, method: str, timeout_s: float = 30.0, **params: Any) -> dict[str, Any]:
        """Send ``method`` and wait (at most ``timeout_s``) for its result."""
        self.next_id += 1
        self.ws.settimeout(timeout_s)
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == self.next_id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg["result"]
            if "method" in msg and len(self.events) < 2000:
                self.events.append(msg)

    def evaluate(self, expression: str, timeout_s: float = 30.0) -> Any:
        """The value of a JavaScript expression in the page (JSON-serialisable)."""
        res = self.call("Runtime.evaluate", timeout_s, expression=expression, returnByValue=True)
        if "exceptionDetails" in res:
            raise RuntimeError(f"page script failed: {res['exceptionDetails'].get('text')}")
        return res["result"].get("value")

    def console(self) -> list[str]:
        """The page's console messages and exceptions so far (debug output left out)."""
        lines = []
        for e in self.events:
            p = e.get("params", {})
            if e.get("method") == "Runtime.consoleAPICalled" and p.get("type") != "debug":
                args = [str(a.get("value", a.get("description", ""))) for a in p.get("args", [])]
                lines.append(f"{p.get('type')}: {' '.join(args)[:500]}")
            elif e.get("method") == "Runtime.exceptionThrown":
                lines.append(f"exception: {p.get('exceptionDetails', {}).get('text')}")
        return lines


def _signal_group(pgid: int, sig: int) -> None:
    try:
        os.killpg(pgid, sig)
    except ProcessLookupError:
        pass


class HeadlessChromium:
    """Headless Chromium with one blank page under DevTools control; ``with`` reaps it.

    Parameters
    ----------
    binary : str
        The Chromium executable.
    profile : Path
        An empty folder for its profile (and its ``DevToolsActivePort`` file).
    log : Path
        Where its stderr goes.
    timeout_s : float
        Longest wait for it to start, s.
    """

    def __init__(self, binary: str, profile: Path, log: Path, timeout_s: float = 30.0) -> None:
        self.binary, self.profile, self.log_path = binary, profile, log
        self.timeout_s = timeout_s
        self.proc: subprocess.Popen | None = None
        self.page: DevTools | None = None

    def __enter__(self) -> HeadlessChromium:
        headless = [] if "headless-shell" in Path(self.binary).name else ["--headless=new"]
        argv = [
            self.binary,
            *headless,
            *FLAGS,
            "--remote-debugging-address=127.0.0.1",
            "--remote-debugging-port=0",  # the port it took is in DevToolsActivePort
            f"--user-data-dir={self.profile}",
            "about:blank",
        ]
        self._log = self.log_path.open("w")
        # Its own process group: the browser's renderer and GPU processes go with it.
        self.proc = subprocess.Popen(
            argv, stdout=subprocess.DEVNULL, stderr=self._log, start_new_session=True
        )
        try:
            self.page = self._connect()
        except BaseException:
            self.close()
            raise
        return self

    def _connect(self) -> DevTools:
        port_file = self.profile / "DevToolsActivePort"
        deadline = time.monotonic() + self.timeout_s
        while True:
            lines = port_file.read_text().split() if port_file.exists() else []
            if lines:
                port = int(lines[0])
                try:
                    with urllib.request.urlopen(
                        f"http://127.0.0.1:{port}/json/list", timeout=5
                    ) as r:
                        targets = json.load(r)
                    page = next(t for t in targets if t.get("type") == "page")
                    break
                except (OSError, StopIteration, ValueError):
                    pass
            if self.proc is not None and self.proc.poll() is not None:
                raise RuntimeError(f"chromium exited ({self.proc.returncode}): see {self.log_path}")
            if time.monotonic() > deadline:
                raise RuntimeError(f"chromium's DevTools did not answer in {self.timeout_s} s")
            time.sleep(0.1)
        path = page["webSocketDebuggerUrl"].split(f":{port}", 1)[1]
        devtools = DevTools(WebSocket("127.0.0.1", port, path, self.timeout_s))
        devtools.call("Runtime.enable")
        devtools.call("Page.enable")
        return devtools

    def close(self) -> None:
        """Stop the browser's process group: SIGTERM, SIGKILL after 10 s, then reap."""
        if self.page is not None:
            self.page.ws.close()
            self.page = None
        if self.proc is None:
            return
        proc, self.proc = self.proc, None
        pid = proc.pid
        _signal_group(pid, signal.SIGTERM)
        deadline = time.monotonic() + 10.0
        # Wait for the browser's exit without reaping it: while it is a zombie its
        # process-group id cannot be reused, so the SIGKILL below hits only its group.
        while time.monotonic() < deadline:
            if os.waitid(os.P_PID, pid, os.WEXITED | os.WNOHANG | os.WNOWAIT) is not None:
                break
            time.sleep(0.1)
        _signal_group(pid, signal.SIGKILL)  # what is left of it (renderers, GPU process)
        proc.wait()
        self._log.close()

    def __exit__(self, *exc: object) -> None:
        self.close()
