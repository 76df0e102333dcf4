"""Rerun's web viewer, served from the installed ``rerun-sdk`` wheel, on this machine only.

The viewer (a wasm app) is inside the wheel: nothing is fetched from the internet, and
every server here listens on 127.0.0.1 only. Two uses:

:func:`open_recording`
    Serve a finished ``.rrd`` file. A child process (:mod:`swarmsearch.viz.rrd_server`)
    serves the viewer over HTTP and the file beside it; the viewer's URL names the file
    (``?url=http://127.0.0.1:<data port>/<name>.rrd``), so the browser loads it
    directly. The handle's :meth:`ViewerProcess.close` (or its ``with`` block) reaps the
    child. (The wheel's own ``rerun --serve-web FILE.rrd`` would do too, but in 0.47 its
    relay spins a core at ~70 % for as long as it serves a file, idle or not: measured.)
:class:`LiveViewer`
    A mission being flown: a Rerun relay (gRPC) that a ``rerun.RecordingStream`` logs
    into and the web viewer connected to it, both in this process.

>>> viewer_url(9090, "rerun+http://127.0.0.1:9876/relay")
'http://127.0.0.1:9090/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A9876%2Frelay'
"""

from __future__ import annotations

import os
import queue
import socket
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request
import webbrowser
from pathlib import Path
from typing import TYPE_CHECKING, Any
from urllib.parse import quote

from swarmsearch.errors import InputError

# The OS's pick of a free port, as fly picks its Zenoh port (another process may take it).
from swarmsearch.flight.supervisor import free_tcp_port as free_port

if TYPE_CHECKING:
    import rerun as rr

__all__ = [
    "LOCALHOST",
    "RRD_MAGIC",
    "LiveViewer",
    "ViewerProcess",
    "check_recording",
    "free_port",
    "open_recording",
    "require_rerun",
    "viewer_url",
    "wait_for_http",
]

LOCALHOST = "127.0.0.1"
# Every .rrd file of Rerun 0.47 starts with these four bytes (checked on a file written
# by rr.RecordingStream.save). Older files start b"RRF0"/b"RRF1": another format.
RRD_MAGIC = b"RRF2"
INSTALL_HINT = "pip install 'swarmsearch[view]'"


def require_rerun() -> Any:
    """The ``rerun`` module, or an :class:`InputError` naming the extra to install."""
    from swarmsearch.viz.rerun_setup import require_rerun as _require

    return _require("view")


def check_recording(path: str | Path) -> Path:
    """``path`` if it is a Rerun recording this viewer can open, else :class:`InputError`.

    Parameters
    ----------
    path : str or Path
        The ``.rrd`` file.

    Returns
    -------
    Path
        The same path, resolved (absolute).
    """
    p = Path(path)
    if not p.exists():
        raise InputError(p.name, "", "no such file")
    if not p.is_file():
        raise InputError(p.name, "", "not a file (expected a Rerun .rrd recording)")
    with p.open("rb") as f:
        head = f.read(len(RRD_MAGIC))
    if head != RRD_MAGIC:
        if head.startswith(b"RRF"):
            detail = "a Rerun recording of another version (convert it: rerun rrd migrate)"
        else:
            detail = "not a Rerun .rrd recording (it does not start with RRF2)"
        raise InputError(p.name, "", detail)
    return p.resolve()


def _check_port(port: int, option: str) -> int:
    """``port`` if it can be bound on 127.0.0.1, else :class:`InputError` for ``option``."""
    if not 1 <= port <= 65535:
        raise InputError("", option, f"expected a port in 1..65535, got {port}")
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((LOCALHOST, port))
        except OSError:
            raise InputError("", option, f"port {port} is in use on {LOCALHOST}") from None
    return port


def viewer_url(web_port: int, source: str) -> str:
    """The web viewer's address with ``source`` (a file URL or a relay URI) to open."""
    return f"http://{LOCALHOST}:{web_port}/?url={quote(source, safe='')}"


def wait_for_http(url: str, timeout_s: float, alive: Any = None) -> None:
    """Return once ``url`` answers 200, polling every 0.1 s for at most ``timeout_s``.

    ``alive`` (optional) is called between polls; when it returns False the wait
    stops with :class:`RuntimeError` (the server died).
    """
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            with urllib.request.urlopen(url, timeout=2.0) as r:
                if r.status == 200:
                    return
        except (urllib.error.URLError, OSError):
            pass
        if alive is not None and not alive():
            raise RuntimeError(f"the viewer's server stopped before {url} answered")
        if time.monotonic() > deadline:
            raise RuntimeError(f"{url} did not answer within {timeout_s:.0f} s")
        time.sleep(0.1)


class ViewerProcess:
    """A child process serving the web viewer and one recording (see :func:`open_recording`).

    Attributes
    ----------
    url : str
        The address to open in a browser.
    web_port, data_port : int
        The viewer's HTTP port and the recording file's.
    process : subprocess.Popen
        The child.
    """

    def __init__(self, process: subprocess.Popen, url: str, web_port: int, data_port: int):
        self.process = process
        self.url = url
        self.web_port = web_port
        self.data_port = data_port

    def running(self) -> bool:
        """Whether the child still runs."""
        return self.process.poll() is None

    def wait(self, timeout: float | None = None) -> int:
        """Block until the child exits (or ``timeout`` s); its exit status."""
        return self.process.wait(timeout)

    def close(self, timeout_s: float = 5.0) -> int:
        """Stop the child: SIGTERM, then SIGKILL after ``timeout_s``; its exit status."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout_s)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        if self.process.stdout is not None:
            self.process.stdout.close()
        return self.process.returncode

    def __enter__(self) -> ViewerProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _child_env() -> dict[str, str]:
    """The environment of the child: this process's, with this swarmsearch importable."""
    import swarmsearch

    env = dict(os.environ)
    src = str(Path(swarmsearch.__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (src, env.get("PYTHONPATH")) if p)
    return env


def open_recording(
    path: str | Path,
    *,
    web_port: int | None = None,
    data_port: int | None = None,
    open_browser: bool = False,
    timeout_s: float = 30.0,
) -> ViewerProcess:
    """Serve the recording ``path`` in Rerun's web viewer, from a child process.

    Parameters
    ----------
    path : str or Path
        A Rerun ``.rrd`` file (checked: :func:`check_recording`).
    web_port : int, optional
        The viewer's HTTP port on 127.0.0.1 (default: a free one).
    data_port : int, optional
        The port the file is served on (default: a free one).
    open_browser : bool
        Open the URL in the default browser once the viewer answers.
    timeout_s : float
        Longest wait for the child to answer, s.

    Returns
    -------
    ViewerProcess
        The running child with the viewer's ``url``; close it (or use ``with``).

    Raises
    ------
    InputError
        No such file, not a recording, a port in use, or rerun-sdk not installed.
    RuntimeError
        The child did not come up within ``timeout_s``.
    """
    rrd = check_recording(path)
    require_rerun()
    web_port = free_port() if web_port is None else _check_port(web_port, "--port")
    data_port = free_port() if data_port is None else _check_port(data_port, "--data-port")
    argv = [sys.executable, "-m", "swarmsearch.viz.rrd_server", str(rrd)]
    argv += ["--web-port", str(web_port), "--data-port", str(data_port)]
    # Its own session: a Ctrl-C in the terminal reaches only us, and we stop the child.
    # stderr is inherited: the child's errors (a port taken meanwhile) are the user's to see.
    proc = subprocess.Popen(
        argv, stdout=subprocess.PIPE, text=True, env=_child_env(), start_new_session=True
    )
    viewer = ViewerProcess(proc, "", web_port, data_port)
    try:
        # The child prints one line, the viewer's URL, once both servers are bound.
        lines: queue.Queue[str] = queue.Queue()
        threading.Thread(target=lambda: lines.put(proc.stdout.readline()), daemon=True).start()
        try:
            viewer.url = lines.get(timeout=timeout_s).strip()
        except queue.Empty:
            raise RuntimeError(f"the viewer did not start within {timeout_s:.0f} s") from None
        if not viewer.url:
            raise RuntimeError(f"the viewer's server exited with status {proc.wait()}")
        wait_for_http(f"http://{LOCALHOST}:{web_port}/", timeout_s, alive=viewer.running)
    except BaseException:
        viewer.close()
        raise
    if open_browser:
        webbrowser.open(viewer.url)
    return viewer


class LiveViewer:
    """The web viewer of a mission being flown: a relay and the viewer, in this process.

    From construction on, everything logged into ``recording`` goes to a Rerun relay
    (gRPC) on 127.0.0.1, which keeps it in memory for viewers that connect late; the web
    viewer is served over HTTP and opens that relay (:attr:`url`).

    Parameters
    ----------
    recording : rerun.RecordingStream
        The mission's stream, e.g. ``rr.RecordingStream("swarmsearch", recording_id=...)``.
        Its sinks are replaced (``set_sinks``): log into it only after this.
    web_port, grpc_port : int, optional
        The viewer's HTTP port and the relay's gRPC port (default: free ones).
    save_to : str or Path, optional
        Also write the stream to this ``.rrd`` file. It must be given here: a later
        ``recording.save(...)`` replaces the sinks and shuts the relay down.
    open_browser : bool
        Open :attr:`url` in the default browser.
    server_memory_limit : str
        How much the relay keeps for late viewers (Rerun's default ``"1GiB"``); past
        it the oldest data is dropped.
    timeout_s : float
        Longest wait for the viewer's HTTP server to answer, s.

    Attributes
    ----------
    url : str
        The address to open in a browser.
    grpc_url : str
        The relay's URI (``rerun+http://127.0.0.1:<port>/relay``): other processes'
        streams (``rr.GrpcSink(grpc_url)``) log into the same viewer.

    Notes
    -----
    The rerun-sdk has no call that stops its web server: it serves until this process
    exits. :meth:`close` ends the stream, which shuts the relay down (and closes the file
    of ``save_to``).
    """

    def __init__(
        self,
        recording: rr.RecordingStream,
        *,
        web_port: int | None = None,
        grpc_port: int | None = None,
        save_to: str | Path | None = None,
        open_browser: bool = False,
        server_memory_limit: str = "1GiB",
        timeout_s: float = 30.0,
    ) -> None:
        rerun = require_rerun()
        self.recording = recording
        self.web_port = free_port() if web_port is None else _check_port(web_port, "--view-port")
        # The relay's URI reports the port it was given (0 stays 0): pick one ourselves.
        self.grpc_port = free_port() if grpc_port is None else _check_port(grpc_port, "grpc_port")
        relay = rerun.RelayServerSink(
            bind_ip=LOCALHOST, port=self.grpc_port, server_memory_limit=server_memory_limit
        )
        sinks: list[Any] = [relay]
        if save_to is not None:
            sinks.append(rerun.FileSink(str(save_to)))
        recording.set_sinks(*sinks)
        self.grpc_url: str = relay.uri
        rerun.serve_web_viewer(
            bind_ip=LOCALHOST, web_port=self.web_port, open_browser=False, connect_to=self.grpc_url
        )
        self.url = viewer_url(self.web_port, self.grpc_url)
        wait_for_http(f"http://{LOCALHOST}:{self.web_port}/", timeout_s)
        self._closed = False
        if open_browser:
            webbrowser.open(self.url)

    def wait(self) -> None:
        """Block until interrupted (Ctrl-C raises KeyboardInterrupt): the viewer serves on."""
        while True:
            time.sleep(3600.0)

    def close(self) -> None:
        """Flush and end the stream: the relay shuts down, ``save_to`` is complete."""
        if self._closed:
            return
        self._closed = True
        self.recording.flush()
        self.recording.disconnect()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
