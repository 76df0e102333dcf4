"""Why a simulation stopped, and what the mission's outcome was."""

from __future__ import annotations

from enum import StrEnum


class StopReason(StrEnum):
    """Exit condition of the simulation loop."""

    MISSION_COMPLETE = "mission_complete"
    """Every aircraft reached a terminal mode (CORRAL or LOITER)."""
    TIME_LIMIT = "time_limit"
    """The simulated time reached ``max_time_s`` first."""
    MAPPED = "mapped"
    """Run with ``until = "mapped"``: every aircraft had mapped and made its building
    list (left FIND_BLDGS), and the run stopped there."""


class Outcome(StrEnum):
    """The mission's outcome as reported in ``result.json``."""

    CORRAL = "CORRAL"
    LOITER = "LOITER"
    TIMEOUT = "TIMEOUT"
    MAPPED = "MAPPED"
    """Stopped once mapped (``until = "mapped"``): no search was flown."""
