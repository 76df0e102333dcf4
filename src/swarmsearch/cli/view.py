"""``swarmsearch view``: open a Rerun recording in the web viewer, served on localhost.

::

    swarmsearch view FILE.rrd [--port N] [--no-browser]

Serves Rerun's web viewer from the installed rerun-sdk wheel (no internet needed) on
127.0.0.1, prints its URL, opens it in the default browser (unless ``--no-browser``) and
serves until Ctrl-C or SIGTERM (exit 0). A missing file, a file that is not a Rerun
recording, a port in use or a missing ``view`` extra get one line and exit status 2.

This module exposes :func:`add_parser` and :func:`run`; the main command line
dispatches to it.
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

__all__ = ["COMMAND", "add_parser", "run"]

COMMAND = "view"


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``view`` on the main parser's subparsers; returns its parser."""
    p = subparsers.add_parser(
        COMMAND,
        help="open a Rerun recording (.rrd) in the web viewer on localhost",
        description="Serve Rerun's web viewer from the installed rerun-sdk wheel on "
        "127.0.0.1 with the recording loaded, until Ctrl-C. Needs the view extra "
        "(pip install 'swarmsearch[view]').",
    )
    p.add_argument("path", type=Path, metavar="FILE.rrd", help="the recording")
    p.add_argument(
        "--port", type=int, default=None, metavar="N",
        help="the viewer's HTTP port on 127.0.0.1 (default: a free one)",
    )  # fmt: skip
    p.add_argument("--no-browser", action="store_true", help="only print the URL")
    return p


def _stop(signum: int, frame: object) -> None:
    raise KeyboardInterrupt  # SIGTERM ends the view as Ctrl-C does: the child reaped


def run(args: argparse.Namespace) -> int:
    """Serve the recording until interrupted; returns the exit status (0).

    Raises
    ------
    InputError
        Bad file, port in use, or rerun-sdk missing (the main command line prints it
        on one line, exit status 2).
    """
    from swarmsearch.viz.viewer import open_recording

    previous = signal.signal(signal.SIGTERM, _stop)
    try:
        with open_recording(
            args.path, web_port=args.port, open_browser=not args.no_browser
        ) as viewer:
            print(f"Rerun web viewer: {viewer.url}", flush=True)
            print("serving on 127.0.0.1 only; Ctrl-C to stop", file=sys.stderr, flush=True)
            try:
                status = viewer.wait()
            except KeyboardInterrupt:
                return 0
        print(f"swarmsearch: the viewer's server stopped (status {status})", file=sys.stderr)
        return 1
    finally:
        signal.signal(signal.SIGTERM, previous)
