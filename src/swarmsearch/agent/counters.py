"""What an aircraft counts while it flies: one record the run's result reads.

The agent, its link and its mode handlers add to one :class:`AgentCounters`; nothing
in the agent reads it back to decide anything (a reporter, in Mesa's sense), so a
recorder may copy it at any time.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

__all__ = ["AgentCounters"]


@dataclass
class AgentCounters:
    """Running totals of one aircraft's sensing, talking and deciding.

    Attributes
    ----------
    scans_inserted, frames_inserted : int
        Laser scans and camera frames put into the own maps.
    messages_received : int
        Messages decoded from what the network delivered (a multi-frame message once).
    decode_errors : int
        Delivered frames the decoder refused (``Decoder.error_count``).
    refused_unsigned, refused_bad_signature, refused_replay : int
        Delivered frames the signature check refused before the decoder
        (:class:`swarmsearch.comms.signing.Verifier`); always 0 on a team that does not
        sign.
    terrain_cells_received, terrain_cells_rejected : int
        Terrain cells other aircraft sent, and those the trust rule
        (:func:`swarmsearch.mapping.sharing.accept_other_cells`) turned down.
    messages_sent, frames_sent, bytes_offered : int
        Messages, frames and bytes handed to the network.
    terrain_log : list of (float, int, int)
        One ``(t s, cells, bytes)`` per terrain update sent.
    places_found_unviewable : int
        Mapping places given up at once: no stand-off can see them.
    terrain_resyncs : int
        Times another aircraft was heard again after a silence longer than the contact
        timeout, and every cell of the own sensors was queued for sending again.
    waypoints_skipped : int
        Perimeter-loop waypoints skipped because they could not be reached in time.
    allocation_solves, allocation_time_limited : int
        With the allocated search rule: allocations solved, and those the solver's
        time limit stopped (their choice was the greedy rule's;
        :class:`~swarmsearch.planning.allocation.AllocationParams`).
    """

    scans_inserted: int = 0
    frames_inserted: int = 0
    terrain_resyncs: int = 0
    messages_received: int = 0
    decode_errors: int = 0
    refused_unsigned: int = 0
    refused_bad_signature: int = 0
    refused_replay: int = 0
    terrain_cells_received: int = 0
    terrain_cells_rejected: int = 0
    messages_sent: int = 0
    frames_sent: int = 0
    bytes_offered: int = 0
    terrain_log: list[tuple[float, int, int]] = field(default_factory=list)
    places_found_unviewable: int = 0
    waypoints_skipped: int = 0
    allocation_solves: int = 0
    allocation_time_limited: int = 0

    def to_dict(self) -> dict[str, Any]:
        """The totals as plain values (the terrain log as lists)."""
        out = asdict(self)
        out["terrain_log"] = [list(e) for e in self.terrain_log]
        return out
