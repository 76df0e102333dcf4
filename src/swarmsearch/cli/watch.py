"""The watching options of ``run`` and ``fly``: ``--record``, ``--view``, ``--mcap``.

They attach observers (:mod:`swarmsearch.sim.observers`) to the mission: a Rerun
recording, a live Rerun web viewer on localhost, an MCAP log for Foxglove. All need the
``view`` extra; without it each says in one line what to install. None changes the
mission's result.
"""

from __future__ import annotations

import argparse
import signal
import threading
import time
import uuid
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from swarmsearch.errors import InputError

__all__ = ["Watch", "add_watch_options"]

_AUTO = "<out>/mission.rrd"


def add_watch_options(p: argparse.ArgumentParser) -> None:
    """The ``watching`` option group (on ``run`` and ``fly``)."""
    g = p.add_argument_group(
        "watching the mission (needs the view extra: pip install 'swarmsearch[view]')"
    )
    g.add_argument(
        "--record",
        nargs="?",
        const=_AUTO,
        default=None,
        metavar="FILE.rrd",
        help="write a Rerun recording (default file: mission.rrd in the output directory); "
        "open it with `swarmsearch view FILE.rrd`",
    )
    g.add_argument(
        "--view",
        action="store_true",
        help="serve Rerun's web viewer on localhost and stream the mission into it live",
    )
    g.add_argument(
        "--view-port",
        type=int,
        default=None,
        metavar="PORT",
        help="the web viewer's HTTP port with --view (default: a free one)",
    )
    g.add_argument(
        "--mcap",
        default=None,
        metavar="FILE.mcap",
        help="write an MCAP log with Foxglove's schemas (opens in Foxglove as is)",
    )


def _rrd_path(value: str, out: Path) -> Path:
    path = out / "mission.rrd" if value == _AUTO else Path(value)
    if path.suffix != ".rrd":
        raise InputError("", "record", f"expected a file name ending in .rrd, got {str(path)!r}")
    return path


@contextmanager
def _signals_to(flags: list[int]):
    """Inside the block SIGINT and SIGTERM append their number to ``flags`` instead of
    interrupting (main thread only); the former handlers are restored after."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def note(signum: int, _frame: object) -> None:
        flags.append(signum)

    saved = {sig: signal.signal(sig, note) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, handler in saved.items():
            signal.signal(sig, handler)


class Watch:
    """The observers the options asked for, opened; a context manager that closes them.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed ``run``/``fly`` options (``record``, ``view``, ``view_port``, ``mcap``).
    out : Path
        The run's output directory (the default recording goes there).
    """

    def __init__(self, args: argparse.Namespace, out: Path) -> None:
        self.observers: list[Any] = []
        self.paths: dict[str, Path] = {}
        self.viewer: Any = None
        self.recording_id: str | None = None
        self.rrd: Path | None = None
        self._merge_after_hold: int | None = None
        record = getattr(args, "record", None)
        view = bool(getattr(args, "view", False))
        mcap = getattr(args, "mcap", None)
        if mcap is not None and Path(mcap).suffix != ".mcap":
            raise InputError("", "mcap", f"expected a file name ending in .mcap, got {mcap!r}")
        if record is None and not view and mcap is None:
            return
        if record is not None or view:
            from swarmsearch.viz.rerun_log import RerunRecorder
            from swarmsearch.viz.rerun_setup import require_rerun

            rr = require_rerun()
            self.rrd = None if record is None else _rrd_path(record, out)
            if self.rrd is not None:
                self.rrd.parent.mkdir(parents=True, exist_ok=True)
            stream = None
            path = self.rrd
            if view:
                from swarmsearch.viz.viewer import LiveViewer

                self.recording_id = str(uuid.uuid4())
                stream = rr.RecordingStream("swarmsearch", recording_id=self.recording_id)
                # The viewer's relay and the file are the stream's two sinks, set
                # together (a later save() would replace the relay).
                self.viewer = LiveViewer(
                    stream, web_port=getattr(args, "view_port", None), save_to=self.rrd
                )
                path = None
                print(f"swarmsearch: live view at {self.viewer.url}", flush=True)
            recorder = RerunRecorder(path, stream=stream, recording_id=self.recording_id)
            self.recording_id = recorder.recording_id
            self.observers.append(recorder)
            if self.rrd is not None:
                self.paths["recording"] = self.rrd
        if mcap is not None:
            from swarmsearch.viz.mcap_log import McapLogger, import_foxglove

            try:
                import_foxglove()  # the module imports without it; the logger needs it
            except ImportError as exc:
                raise InputError("", "mcap", str(exc)) from None
            path = Path(mcap)
            path.parent.mkdir(parents=True, exist_ok=True)
            self.observers.append(McapLogger(path))
            self.paths["mcap"] = path

    def agent_record(self) -> dict[str, Any] | None:
        """What each agent process of a ``fly`` logs into the recording (its own map and
        plan): a part file beside the recording (merged at the end) and/or the live
        viewer. None when nothing is recorded."""
        if self.recording_id is None:
            return None
        return {
            "recording_id": self.recording_id,
            "path": None if self.rrd is None else f"{self.rrd}.agent-{{id}}.rrd",
            "grpc": None if self.viewer is None else self.viewer.grpc_url,
        }

    def merge_agent_parts(self, n_aircraft: int) -> None:
        """After a ``fly``: merge the agents' part files into the recording (Rerun's own
        ``rrd merge``), then remove them. A part a killed agent left unfinished is read
        as far as it goes."""
        if self.rrd is None:
            return
        if self.viewer is not None:
            # The live stream writes the world's part until the viewer stops (hold).
            self._merge_after_hold = n_aircraft
            return
        parts = [Path(f"{self.rrd}.agent-{i}.rrd") for i in range(n_aircraft)]
        parts = [p for p in parts if p.exists()]
        if not parts:
            return
        from swarmsearch.viz.rerun_setup import merge_recordings

        merge_recordings([self.rrd, *parts], self.rrd)
        for p in parts:
            p.unlink()

    def __enter__(self) -> Watch:
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        if exc_type is not None:
            self.abort()
        self.close()

    def abort(self) -> None:
        """The mission failed: drop the half-written files that can be dropped (the
        MCAP log's temporary file; a Rerun recording keeps what it has, readable)."""
        for observer in self.observers:
            drop = getattr(observer, "abort", None)
            if drop is not None:
                drop()

    def hold(self) -> None:
        """With ``--view``: keep serving the viewer after the mission until Ctrl-C."""
        if self.viewer is None:
            return
        # Ctrl-C (or SIGTERM) only sets a flag from here on, so no interrupt can land in
        # the middle of closing the stream and merging the agents' parts (a library's
        # own handler may deliver it twice: exit 130 and lost parts, seen under load).
        stop: list[int] = []
        with _signals_to(stop):
            print(
                f"swarmsearch: the mission is over; the live view stays at {self.viewer.url} "
                "(Ctrl-C to stop)",
                flush=True,
            )
            alive = getattr(self.viewer, "alive", None)
            while not stop and (alive is None or alive()):
                time.sleep(0.1)
            self.close()
            n, self._merge_after_hold = self._merge_after_hold, None
            if n is not None:
                self.merge_agent_parts(n)

    def close(self) -> None:
        """Stop the live viewer (the files are closed by the observers' ``finish``)."""
        if self.viewer is not None:
            self.viewer.close()
            self.viewer = None
