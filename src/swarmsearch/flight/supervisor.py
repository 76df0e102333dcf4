"""``swarmsearch fly``: the world in this process, one agent process per aircraft.

The supervisor starts each agent as ``python -m swarmsearch agent --id N`` connected
to the world's Zenoh endpoint (loopback, a free port), with its death tied to ours
(``PR_SET_PDEATHSIG`` on Linux: a ``fly`` killed by SIGKILL takes its agents along),
and reaps every child on the way out, also on an interrupt or an error. A child
that exits before the flight is over stops the flight with one line naming it.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import re
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

from swarmsearch.errors import FlightError

__all__ = ["AgentProcesses", "free_tcp_port"]

_OWN_ERROR = "swarmsearch: flight stopped: "
# A traceback's last line: ``zenoh.ZError: ...``, ``KeyError: 3``, ``SystemExit``.
_EXCEPTION = re.compile(r"^[A-Za-z_][\w.]*(Error|Exception|Exit|Interrupt)\b")


def free_tcp_port(host: str = "127.0.0.1") -> int:
    """A TCP port nobody listens on now (bound and released)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def die_with(parent_pid: int) -> None:
    """Tie this process's life to ``parent_pid``'s (called first thing in an agent).

    Linux's ``PR_SET_PDEATHSIG``: the kernel sends SIGKILL when the parent dies, even
    by SIGKILL. Set here rather than in a ``preexec_fn`` (unsafe in a parent that has
    threads, as ``fly`` has Zenoh's); if the parent is already gone, exit now.
    """
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except OSError:  # not Linux: the supervisor's finally still reaps its children
        pass
    if os.getppid() != parent_pid:
        os._exit(1)


@dataclass
class AgentProcesses:
    """The agent children of one flight.

    Attributes
    ----------
    connect : str
        The world's Zenoh endpoint.
    team : str
    extra_args : sequence of str
        More options for every ``swarmsearch agent`` (e.g. ``--key FILE``).
    """

    connect: str
    team: str
    extra_args: Sequence[str] = ()
    log_dir: str | None = None
    procs: dict[int, subprocess.Popen] = field(default_factory=dict)
    history: list[dict] = field(default_factory=list)
    expected_dead: set[int] = field(default_factory=set)

    def start(self, i: int) -> subprocess.Popen:
        argv = [
            sys.executable, "-m", "swarmsearch", "agent", "--id", str(i),
            "--connect", self.connect, "--team", self.team, "--die-with", str(os.getpid()),
            *self.extra_args,
        ]  # fmt: skip
        log = None
        if self.log_dir is not None:
            log = open(os.path.join(self.log_dir, f"agent{i}.log"), "ab")
        try:
            p = subprocess.Popen(
                argv,
                stdin=subprocess.DEVNULL,
                stdout=log or subprocess.DEVNULL,
                stderr=log or subprocess.DEVNULL,
            )
        finally:
            if log is not None:
                log.close()
        self.procs[i] = p
        self.expected_dead.discard(i)
        self.history.append({"role": "agent", "id": i, "pid": p.pid, "exit": None})
        return p

    def kill(self, i: int) -> None:
        """SIGKILL agent ``i`` and wait for it (a fault, on purpose)."""
        p = self.procs[i]
        self.expected_dead.add(i)
        p.kill()
        p.wait(timeout=10)
        self._record(p)

    def check_alive(self, i: int) -> None:
        """Raise FlightError if agent ``i`` died when nobody meant it to."""
        p = self.procs.get(i)
        if p is None or i in self.expected_dead:
            return
        code = p.poll()
        if code is not None:
            self._record(p)
            if code < 0:
                how = f"was killed by {signal.Signals(-code).name}"
            else:
                why = self.last_words(i)
                how = f"exited with {code}" + (f": {why}" if why else "")
            raise FlightError(f"aircraft {i}'s agent process (pid {p.pid}) {how}")

    def last_words(self, i: int, limit: int = 300) -> str:
        """Agent ``i``'s error as its log ends, or '' if the log does not end in one.

        So a flight stopped by a dead agent says why it died, not only that it did:
        the agent's own one-line error (``swarmsearch: ...``) or a traceback's last
        line (its exception). At most ``limit`` characters.
        """
        if self.log_dir is None:
            return ""
        path = os.path.join(self.log_dir, f"agent{i}.log")
        try:
            with open(path, "rb") as f:
                f.seek(0, os.SEEK_END)
                f.seek(max(0, f.tell() - 4096))
                tail = f.read().decode("utf-8", "replace")
        except OSError:
            return ""
        lines = [ln.strip() for ln in tail.splitlines() if ln.strip()]
        if not lines:
            return ""
        last = lines[-1]
        if last.startswith(_OWN_ERROR):
            last = last.removeprefix(_OWN_ERROR)
        elif not _EXCEPTION.match(last):
            return ""  # a warning or a log line: not why it ended
        return last if len(last) <= limit else last[: limit - 3] + "..."

    def _record(self, p: subprocess.Popen) -> None:
        for h in self.history:
            if h["pid"] == p.pid:
                h["exit"] = p.returncode

    def wait_all(self, timeout_s: float = 10.0) -> None:
        """Wait for the children to end by themselves, then kill what is left."""
        deadline = time.monotonic() + timeout_s
        for p in self.procs.values():
            with contextlib.suppress(subprocess.TimeoutExpired):
                p.wait(timeout=max(0.0, deadline - time.monotonic()))
        self.reap()

    def reap(self) -> None:
        """Kill and wait for every child still running (idempotent)."""
        for p in self.procs.values():
            if p.poll() is None:
                p.kill()
            with contextlib.suppress(subprocess.TimeoutExpired):
                p.wait(timeout=10)
            self._record(p)


def terminate_as_interrupt() -> None:
    """Turn SIGTERM into KeyboardInterrupt, so ``finally`` blocks reap the children."""

    def _raise(signum, frame):  # pragma: no cover - signal path
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, _raise)
