"""Progress lines of long runs (sim.progress): throttled, informative, read-only."""

from __future__ import annotations

import io
from types import SimpleNamespace

from swarmsearch.agent import Mode
from swarmsearch.sim.progress import RunProgress, Ticker


class _Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def _agent(mode: Mode, coverage: float) -> SimpleNamespace:
    return SimpleNamespace(mode=mode, coverage=lambda: coverage)


def test_ticker_writes_at_most_one_line_per_interval_unless_forced():
    out, clock = io.StringIO(), _Clock()
    tick = Ticker(out, every_s=5.0, clock=clock)
    written = []
    for k in range(20):  # 20 calls over 9.5 s of wall time
        written.append(tick(f"line {k}"))
        clock.now += 0.5
    assert written.count(True) == 2 and out.getvalue() == "line 0\nline 10\n"
    assert tick("last", force=True) and out.getvalue().endswith("last\n")


def test_run_progress_lines_say_time_coverage_modes_and_speed():
    out, clock = io.StringIO(), _Clock()
    sim = SimpleNamespace(agents=[_agent(Mode.MAP, 0.42), _agent(Mode.SEARCH, 0.1)] * 2)
    prog = RunProgress(sim, 1800.0, "mckenna", stream=out, every_s=5.0, terminal=False, clock=clock)
    for t in range(1, 31):  # 30 simulated seconds in 15 wall seconds
        clock.now += 0.5
        prog(float(t))
    prog.close()
    lines = out.getvalue().splitlines()
    assert len(lines) == 4  # t = 1, 11, 21 (every 5 wall s) and the closing line
    assert lines[-1] == (
        "mckenna (4 ac): 30 of 1800 sim s, 42% mapped, MAP 2 SEARCH 2, "
        "real-time factor 2, 15 s elapsed"
    )


def test_a_run_that_never_started_writes_nothing_at_close():
    out = io.StringIO()
    prog = RunProgress(SimpleNamespace(agents=[]), 10.0, "tiny", stream=out, terminal=False)
    prog.close()
    assert out.getvalue() == ""


def test_proxies_of_agent_processes_show_their_modes_only():
    # In fly the world holds proxies (flight.remote_brain.RemoteBrain): modes, no maps.
    out, clock = io.StringIO(), _Clock()
    sim = SimpleNamespace(agents=[SimpleNamespace(mode=Mode.MAP), SimpleNamespace(mode=Mode.MAP)])
    prog = RunProgress(sim, 60.0, "tiny", stream=out, terminal=False, clock=clock)
    clock.now += 2.0
    prog(4.0)
    prog.close()
    assert out.getvalue().splitlines()[-1].startswith("tiny (2 ac): 4 of 60 sim s, MAP 2, ")
