"""Progress of long runs on stderr: a bar on a terminal, a line every few seconds otherwise.

A mission of many aircraft can take minutes of wall time, and a sweep hours. On a
terminal a ``tqdm`` bar redraws in place; anywhere else (a CI log, ``nohup``, a pipe)
a redrawn bar is either invisible or thousands of carriage returns, so the same
progress is written as plain lines, at most one every ``every_s`` wall seconds
(:class:`Ticker`), plus one at the end. Nothing here changes a result: the callbacks
read the simulation, never write it.

:class:`RunProgress` is the callback :meth:`swarmsearch.sim.simulation.Simulation.run`
takes (it is called once per simulated second); the sweep uses :class:`Ticker` for
its run counts.
"""

from __future__ import annotations

import sys
import time
from collections import Counter
from collections.abc import Callable
from typing import TextIO

__all__ = ["DEFAULT_EVERY_S", "RunProgress", "Ticker", "is_terminal"]

DEFAULT_EVERY_S = 5.0
"""Wall seconds between progress lines when stderr is not a terminal."""


class Ticker:
    """Writes a line to ``stream`` at most every ``every_s`` wall seconds.

    Parameters
    ----------
    stream : text file
        Where the lines go (stderr by default).
    every_s : float
        Least wall time between two lines, s; 0 writes every call.
    clock : callable
        Wall clock, s (``time.monotonic``; a test passes its own).

    Examples
    --------
    >>> import io
    >>> out, now = io.StringIO(), [0.0]
    >>> tick = Ticker(out, every_s=5.0, clock=lambda: now[0])
    >>> tick("a"), tick("b"), now.__setitem__(0, 6.0), tick("c")
    (True, False, None, True)
    >>> out.getvalue()
    'a\\nc\\n'
    """

    def __init__(
        self,
        stream: TextIO | None = None,
        *,
        every_s: float = DEFAULT_EVERY_S,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.every_s = float(every_s)
        self.clock = clock
        self._last = -float("inf")

    def __call__(self, line: str, *, force: bool = False) -> bool:
        """Write ``line`` if ``every_s`` has passed since the last one (or ``force``)."""
        now = self.clock()
        if not force and now - self._last < self.every_s:
            return False
        self._last = now
        print(line, file=self.stream, flush=True)
        return True


def is_terminal(stream: TextIO) -> bool:
    """Whether ``stream`` is a terminal (a redrawn bar makes sense there)."""
    try:
        return stream.isatty()
    except (AttributeError, ValueError):  # no isatty, or closed
        return False


class RunProgress:
    """The per-simulated-second callback of one run: a bar or lines, on stderr.

    Each update shows the simulated time against the limit, the team's coverage (the
    first aircraft's map, which merges what the team shares), the aircraft per mode and
    the real-time factor so far (simulated s / wall s).

    Parameters
    ----------
    sim : Simulation
        The run being watched (read only).
    max_time_s : float
        Its time limit, s (the bar's length).
    name : str
        What to call it (scenario name).
    stream : text file, optional
        Default stderr.
    every_s : float
        Least wall time between lines when ``stream`` is not a terminal, s.
    terminal : bool, optional
        Force the bar (True) or the lines (False); default: whether ``stream`` is a
        terminal.
    clock : callable
        Wall clock, s.
    """

    def __init__(
        self,
        sim,
        max_time_s: float,
        name: str,
        *,
        stream: TextIO | None = None,
        every_s: float = DEFAULT_EVERY_S,
        terminal: bool | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.sim = sim
        self.max_time_s = float(max_time_s)
        self.name = name
        self.stream = stream if stream is not None else sys.stderr
        self.clock = clock
        self._t0 = clock()
        self._t = 0.0
        self._bar = None
        self._ticker = None
        if is_terminal(self.stream) if terminal is None else terminal:
            from tqdm import tqdm

            self._bar = tqdm(
                total=round(self.max_time_s),
                unit="sim s",
                desc=f"{name} ({len(sim.agents)} ac)",
                leave=False,
                mininterval=0.5,
                file=self.stream,
            )
            self._shown = 0
        else:
            self._ticker = Ticker(self.stream, every_s=every_s, clock=clock)

    def status(self) -> str:
        """``"45% mapped, MAP 6 SEARCH 2, real-time factor 3.1"``: the state now."""
        agents = self.sim.agents
        parts = []
        # In fly the agents are proxies of other processes (their maps are there): show
        # what they answer.
        if agents and hasattr(agents[0], "coverage"):
            parts.append(f"{100 * agents[0].coverage():.0f}% mapped")
        modes = Counter(a.mode.value for a in agents if getattr(a, "mode", None) is not None)
        if modes:
            parts.append(" ".join(f"{m} {n}" for m, n in modes.items()))
        wall = self.clock() - self._t0
        if wall > 0 and self._t > 0:
            parts.append(f"real-time factor {self._t / wall:.3g}")
        return ", ".join(parts)

    def __call__(self, t: float) -> None:
        """Simulated time ``t`` s has been reached."""
        self._t = float(t)
        if self._bar is not None:
            self._bar.update(round(t) - self._shown)
            self._shown = round(t)
            self._bar.set_postfix_str(self.status(), refresh=False)
            return
        self._line(force=False)

    def _line(self, *, force: bool) -> None:
        wall = self.clock() - self._t0
        n = len(self.sim.agents)
        self._ticker(
            f"{self.name} ({n} ac): {self._t:.0f} of {self.max_time_s:.0f} sim s, "
            f"{self.status()}, {wall:.0f} s elapsed",
            force=force,
        )

    def close(self) -> None:
        """End the bar, or write the last line (always, so a log shows where it stopped)."""
        if self._bar is not None:
            self._bar.close()
        elif self._t > 0:
            self._line(force=True)
