"""The paper's flight modes (Fig. 1) and the record of a mode change."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum


class Mode(StrEnum):
    """Finite-state machine modes of one aircraft (paper, State Machine Architecture)."""

    MAP = "MAP"
    """Scan the search area and build the terrain model."""
    FIND_BLDGS = "FIND_BLDGS"
    """Analyse the terrain model for likely hiding places."""
    SELECT_NEXT = "SELECT_NEXT"
    """Choose the next hiding place to search."""
    SEARCH = "SEARCH"
    """Fly around the chosen hiding place."""
    CORRAL = "CORRAL"
    """The fugitive is found: hold over him."""
    LOITER = "LOITER"
    """Everything is done (or nothing is left to do): orbit."""

    @property
    def terminal(self) -> bool:
        """Whether the mission is over for this aircraft once in this mode."""
        return self in (Mode.CORRAL, Mode.LOITER)


@dataclass(frozen=True)
class Transition:
    """One mode change: when, from what, to what, and why (for logs and result.json)."""

    t: float
    source: Mode | None
    target: Mode
    reason: str
