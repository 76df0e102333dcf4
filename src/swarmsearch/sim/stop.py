"""Why a simulation stopped, and what the mission's outcome was."""

from __future__ import annotations

from enum import StrEnum


class StopReason(StrEnum):
    """Exit condition of the simulation loop."""

    MISSION_COMPLETE = "mission_complete"
    """Every aircraft reached a terminal mode (CORRAL or LOITER)."""
    TIME_LIMIT = "time_limit"
    """The simulated time reached ``max_time_s`` first."""


class Outcome(StrEnum):
    """The mission's outcome as reported in ``result.json``."""

    CORRAL = "CORRAL"
    LOITER = "LOITER"
    TIMEOUT = "TIMEOUT"
