"""The child process of :func:`swarmsearch.viz.viewer.open_recording`: one recording, served.

::

    python -m swarmsearch.viz.rrd_server FILE.rrd --web-port P --data-port Q

Serves Rerun's web viewer (from the rerun-sdk wheel) on ``127.0.0.1:P`` and the file on
``127.0.0.1:Q`` (only that file, at ``/<its name>``), prints the viewer's URL on one
line of stdout once both are bound, and serves until SIGTERM or SIGINT (exit 0). It also
stops when its parent dies, so a killed ``swarmsearch view`` leaves no server behind.

The viewer page (port P) fetches the file from port Q: another origin, so the file's
answers carry ``Access-Control-Allow-Origin`` for the viewer's origin (and no other).
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import sys
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import quote, unquote, urlsplit

from swarmsearch.viz.viewer import LOCALHOST, viewer_url

__all__ = ["main", "make_file_server"]

CHUNK_BYTES = 1 << 20


def make_file_server(path: Path, port: int, origins: set[str]) -> ThreadingHTTPServer:
    """An HTTP server on 127.0.0.1:``port`` that serves the one file ``path``.

    Parameters
    ----------
    path : Path
        The file; served at ``/<name>`` (GET and HEAD), everything else is 404.
    port : int
        The port to bind.
    origins : set of str
        Origins (``"http://127.0.0.1:9090"``) whose pages may read the file (CORS).
    """

    class Handler(BaseHTTPRequestHandler):
        def _head(self) -> bool:
            if unquote(urlsplit(self.path).path) != "/" + path.name:
                self.send_error(404)
                return False
            self.send_response(200)
            self.send_header("Content-Type", "application/octet-stream")
            self.send_header("Content-Length", str(path.stat().st_size))
            # The file may be rewritten between two views on the same port.
            self.send_header("Cache-Control", "no-store")
            origin = self.headers.get("Origin")
            if origin in origins:
                self.send_header("Access-Control-Allow-Origin", origin)
                self.send_header("Vary", "Origin")
            self.end_headers()
            return True

        def do_HEAD(self) -> None:
            self._head()

        def do_GET(self) -> None:
            if self._head():
                with path.open("rb") as f:
                    try:
                        shutil.copyfileobj(f, self.wfile, CHUNK_BYTES)
                    except (BrokenPipeError, ConnectionResetError):
                        pass  # the browser went away mid-file

        def log_message(self, format: str, *args: object) -> None:
            pass  # one line per request would bury the URL the user needs

    server = ThreadingHTTPServer((LOCALHOST, port), Handler)
    server.daemon_threads = True
    return server


def main(argv: list[str] | None = None) -> int:
    """Serve until SIGTERM/SIGINT or the parent's death; the exit status (0)."""
    p = argparse.ArgumentParser(prog="python -m swarmsearch.viz.rrd_server")
    p.add_argument("path", type=Path)
    p.add_argument("--web-port", type=int, required=True)
    p.add_argument("--data-port", type=int, required=True)
    args = p.parse_args(argv)

    import rerun as rr

    stop = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: stop.set())
    parent = os.getppid()

    path = args.path.resolve()
    origins = {f"http://{host}:{args.web_port}" for host in (LOCALHOST, "localhost")}
    files = make_file_server(path, args.data_port, origins)
    threading.Thread(target=files.serve_forever, daemon=True).start()
    rr.serve_web_viewer(bind_ip=LOCALHOST, web_port=args.web_port, open_browser=False)

    print(viewer_url(args.web_port, f"http://{LOCALHOST}:{args.data_port}/{quote(path.name)}"))
    sys.stdout.flush()
    # Nothing else goes to stdout: nobody reads the pipe after the URL.
    with open(os.devnull, "w") as devnull:
        os.dup2(devnull.fileno(), sys.stdout.fileno())

    while not stop.wait(1.0):
        if os.getppid() != parent:
            break  # the parent died (killed): no orphan server
    files.shutdown()
    files.server_close()
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
