"""What the world knows of a brain whose process was killed and never came back.

Its memory (maps, counters, the buildings it found) died with it; the world still
has its mission, every mode change it reported in its turns, and its last mode. The
result shows ``null`` for everything else, and ``lost: true`` (see
:class:`~swarmsearch.sim.result.RunResult`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace

from swarmsearch.agent import AgentConfig, Mode
from swarmsearch.agent.modes import Transition

__all__ = ["LostAgent"]


@dataclass
class LostAgent:
    """A brain lost in flight, as the result reads an agent (unknowns are None)."""

    config: AgentConfig
    mode: Mode
    transitions: list[Transition]
    lost: bool = True
    searched: None = None
    search_order: None = None
    buildings: None = None
    detected_at: None = None
    detected_self: None = None
    scans_inserted: None = None
    frames_inserted: None = None
    places_found_unviewable: None = None
    messages_received: None = None
    terrain_cells_rejected: None = None
    camera_mapper: None = None
    link: SimpleNamespace = field(
        default_factory=lambda: SimpleNamespace(
            terrain_log=[], messages_sent=None, decoder=SimpleNamespace(error_count=None)
        )
    )

    @property
    def id(self) -> int:
        return self.config.aircraft_id

    def coverage(self) -> None:
        return None
