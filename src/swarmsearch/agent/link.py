"""The agent's radio endpoint: what it sends when, and what it makes of what it hears.

The agent speaks bytes (MAVLink 2 frames from :mod:`swarmsearch.comms.codec`), so the
same code can later run as its own process over a real transport. :class:`AgentLink`
owns the decoder, the terrain outbox and the send schedule; the agent owns the
decisions. The schedule (all :class:`LinkSchedule` fields):

- ``StateReport`` at ``state_rate_hz`` (collision avoidance and sequencing use it);
- ``ModeReport`` at every mode change and again every ``repeat_s`` (loss is silent);
- ``TerrainUpdate`` every ``terrain_period_s``: the cells changed since the last send,
  up to ``terrain_budget_bytes``; cells the network refused are marked changed again;
- ``MappingAimpoint`` while mapping, when it changes and every ``repeat_s``;
- ``SearchClaim`` while it holds a claim (and once with ``None`` when it drops it),
  every ``repeat_s``: the sequencing rule lets a silent aircraft's claim lapse;
- ``SearchResult`` for each searched building, sent ``result_repeats`` times
  ``repeat_s`` apart; the own sighting of the fugitive is sent the same way and then
  again every ``found_period_s`` for as long as the aircraft holds over him (CORRAL
  is terminal): it is the one message that ends everyone's search, and on a link
  that loses 90 % of frames three sends all fail one time in four;
- ``BuildingList`` (by the aircraft that ran detection), ``result_repeats`` times with
  the same sequence number, so a receiver fills the frames it missed;
- with ``relay_results`` (off by default: the paper's one hop), each ``SearchResult``
  heard from another aircraft that is new to this one, once, ``result_repeats`` times:
  the result as it was made (building, found, position, its time ``t``) under the own
  id. Beyond the radio's range (1000 m for the presets) a result otherwise never
  reaches an aircraft that was far away when it was sent, and that aircraft searches
  the building again when the searcher's claim lapses (16 aircraft over a square
  kilometre: 27 of 243 searches were such repeats). Each aircraft relays each result
  once (its repeats, each with its own send time, count as one), so a result crosses
  the team in at most N - 1 hops.

Signing (optional, :class:`~swarmsearch.comms.signing.LinkSigning`): every outgoing
frame is signed after encoding, and every incoming frame goes through the
:class:`~swarmsearch.comms.signing.Verifier` first; a refused one (unsigned, bad
signature, replay) never reaches the decoder and is counted in the
:class:`~swarmsearch.agent.counters.AgentCounters` (``refused_*``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from numpy.typing import ArrayLike

from swarmsearch.agent.counters import AgentCounters
from swarmsearch.agent.terrain_outbox import TerrainOutbox
from swarmsearch.comms import messages as msg
from swarmsearch.comms.decoder import Decoder
from swarmsearch.comms.encoding import encode
from swarmsearch.comms.signing import LinkSigning, strip_signature
from swarmsearch.comms.terrain_cells import grid_id
from swarmsearch.mapping.height_map import HeightMap
from swarmsearch.validate import flag, positive, whole


@dataclass(frozen=True)
class LinkSchedule:
    """When an agent sends what (see the module docstring).

    Attributes
    ----------
    state_rate_hz : float
        ``StateReport`` rate, Hz (> 0). Default 5 Hz.
    terrain_period_s : float
        Interval between ``TerrainUpdate`` sends of the cells changed since the last,
        s (> 0). Default 0.5 s.
    terrain_budget_bytes : int
        Most bytes of terrain cells one update carries (>= 64); the rest wait for the
        next. Default 4000.
    repeat_s : float
        Interval at which mode, mapping aimpoint, claim and each result are sent again
        (loss is silent), s (> 0). Default 1 s.
    result_repeats : int
        How often each search result and the building list are sent (>= 1).
        Default 3.
    found_period_s : float
        Interval at which the own sighting of the fugitive is sent again while the
        aircraft holds over him, s (> 0). Default 5 s.
    relay_results : bool
        Relay each search result heard from another aircraft, once (off by default:
        the paper's one hop; docs/comms.md, "Relayed results").
    """

    state_rate_hz: float = 5.0
    terrain_period_s: float = 0.5
    terrain_budget_bytes: int = 4000
    repeat_s: float = 1.0
    result_repeats: int = 3
    found_period_s: float = 5.0
    relay_results: bool = False

    def __post_init__(self) -> None:
        positive(self, "state_rate_hz", "terrain_period_s", "repeat_s", "found_period_s")
        whole(self, "terrain_budget_bytes", minimum=64)
        whole(self, "result_repeats", minimum=1)
        flag(self, "relay_results")


class AgentLink:
    """Encoder, decoder and send schedule of one aircraft.

    Parameters
    ----------
    aircraft_id : int
        The own id (the messages' ``sender``).
    height_map : HeightMap
        The own map, whose changed cells the terrain outbox sends.
    schedule : LinkSchedule
    counters : AgentCounters, optional
        Where the link counts what it sent and received (a fresh record by default).
    signing : LinkSigning, optional, keyword-only
        Sign what it sends and verify what it receives with the team key; None
        (default): frames go unsigned and every frame is handed to the decoder.
    """

    def __init__(
        self,
        aircraft_id: int,
        height_map: HeightMap,
        schedule: LinkSchedule,
        counters: AgentCounters | None = None,
        *,
        signing: LinkSigning | None = None,
    ) -> None:
        self.id = aircraft_id
        self.signing = signing
        self.schedule = schedule
        self.counters = AgentCounters() if counters is None else counters
        self.decoder = Decoder(own_id=aircraft_id, grid_id=grid_id(height_map.grid))
        self.terrain = TerrainOutbox(height_map, aircraft_id)
        self._seq = 0
        self._next_state = -math.inf
        # The last state report queued: what the others hold of this aircraft.
        self.last_state: msg.StateReport | None = None
        self._next_terrain = -math.inf
        self._next_mode = -math.inf
        self._next_aim = -math.inf
        self._next_claim = -math.inf
        self._last_mode: str | None = None
        self._last_aim: tuple[float, float] | None = None
        self._last_claim: int | None = None
        self._claim_announced = False
        # [message, sends left, next time, then every s, keep the message's t]; results
        # and building lists are repeated, the own sighting for ever (sends left = inf)
        self._repeats: list[list] = []
        # (building, found) -> time of the last result relayed or made here
        # (relay_results): the repeats of one result fall within `_same_result_s`.
        self._relayed: dict[tuple[int, bool], float] = {}

    def seq(self) -> int:
        s = self._seq
        self._seq = (self._seq + 1) % 65536
        return s

    @property
    def terrain_log(self) -> list[tuple[float, int, int]]:
        """``(t s, cells, bytes)`` per terrain update sent (in :attr:`counters`)."""
        return self.counters.terrain_log

    @property
    def messages_sent(self) -> int:
        """Messages handed to the network (in :attr:`counters`)."""
        return self.counters.messages_sent

    # -- receiving ---------------------------------------------------------------------
    def decode(self, frames: list[bytes]) -> list[msg.Message]:
        """Messages in the frames; bad frames are counted in ``decoder.errors`` and dropped.

        With signing, the verifier sees them first: a refused frame is counted in
        ``counters.refused_*`` and never decoded.
        """
        if frames and self.signing is not None:
            v = self.signing.verifier
            frames = v.filter(frames)
            c = self.counters
            c.refused_unsigned = v.refused["unsigned"]
            c.refused_bad_signature = v.refused["bad_signature"]
            c.refused_replay = v.refused["replay"]
        out = self.decoder.feed_frames(frames) if frames else []
        self.counters.decode_errors = self.decoder.error_count
        return out

    def flush(self) -> list[msg.Message]:
        """Partial multi-frame messages whose missing frames were lost in the air."""
        out = self.decoder.flush()
        self.counters.decode_errors = self.decoder.error_count
        return out

    def refused(self, frames: list[bytes]) -> None:
        """Frames the network would not queue: their terrain cells are marked changed again."""
        if frames:
            if self.signing is not None:  # the outbox knows the frames as encoded
                frames = [strip_signature(f) for f in frames]
            self.terrain.requeue(frames)

    # -- sending -----------------------------------------------------------------------
    def queue_result(self, t: float, message: msg.Message) -> None:
        """Send ``message`` now and repeat it ``result_repeats - 1`` more times."""
        self._own_result(t, message)
        self._repeats.append([message, self.schedule.result_repeats, t, None, False])

    def announce_found(self, t: float, message: msg.SearchResult) -> None:
        """The own sighting: ``result_repeats`` sends, then one every ``found_period_s``."""
        s = self.schedule
        self._own_result(t, message)
        self._repeats.append([message, s.result_repeats, t, None, False])
        after = t + (s.result_repeats - 1) * s.repeat_s + s.found_period_s
        self._repeats.append([message, math.inf, after, s.found_period_s, False])

    def relay(self, t: float, message: msg.SearchResult) -> bool:
        """Pass on a result heard from another aircraft (``relay_results``), once.

        Sent ``result_repeats`` times from ``t`` under the own id, with the result's
        own time; a result already relayed (or heard again, relayed by another) is
        not. Returns whether it was queued.
        """
        if not self.schedule.relay_results:
            return False
        key = (message.building_id, message.found)
        last = self._relayed.get(key)
        if last is not None and message.t <= last + self._same_result_s:
            return False  # that result (one of its repeats, or its relay) went on already
        self._relayed[key] = message.t
        self._repeats.append([message, self.schedule.result_repeats, t, None, True])
        return True

    @property
    def _same_result_s(self) -> float:
        """Results of one building this close in time are the repeats of one, s: the
        repeats' span (each carries its own send time) and a second for latency."""
        s = self.schedule
        return (s.result_repeats - 1) * s.repeat_s + 1.0

    def _own_result(self, t: float, message: msg.Message) -> None:
        # Its echo, relayed back by a teammate, is not passed on again.
        if self.schedule.relay_results and isinstance(message, msg.SearchResult):
            self._relayed[(message.building_id, message.found)] = t

    def frames(
        self,
        t: float,
        *,
        position: ArrayLike,
        velocity: ArrayLike,
        heading: float,
        mode: str,
        aimpoint: tuple[float, float] | None,
        claim: int | None,
    ) -> list[bytes]:
        """The frames due at time ``t``, highest priority first.

        Parameters
        ----------
        t : float
            Now, s.
        position, velocity : array_like of 3 float
            Own-ship ENU position (m) and velocity (m/s); a tuple or the estimate's
            arrays as they are: they are read (into floats) only when a state report
            is due, at ``state_rate_hz``, not every call.
        heading : float
            Yaw, rad.
        mode : str
            The current mode's name.
        aimpoint : (float, float) or None
            The mapping aimpoint, m, if any.
        claim : int or None
            The claimed building id, if any.
        """
        s = self.schedule
        out: list[msg.Message] = []
        if t >= self._next_state:
            self._next_state = t + 1.0 / s.state_rate_hz
            self.last_state = msg.StateReport(self.id, self.seq(), t, position, velocity, heading)
            out.append(self.last_state)
        if mode != self._last_mode or t >= self._next_mode:
            self._last_mode, self._next_mode = mode, t + s.repeat_s
            out.append(msg.ModeReport(self.id, self.seq(), t, mode))
        if mode == "MAP" and aimpoint is not None:
            if aimpoint != self._last_aim or t >= self._next_aim:
                self._last_aim, self._next_aim = aimpoint, t + s.repeat_s
                out.append(msg.MappingAimpoint(self.id, self.seq(), t, aimpoint))
        if claim != self._last_claim or (claim is not None and t >= self._next_claim):
            if claim is not None or self._claim_announced:
                out.append(msg.SearchClaim(self.id, self.seq(), t, claim))
                self._claim_announced = claim is not None
            self._last_claim, self._next_claim = claim, t + s.repeat_s
        for entry in self._repeats:
            message, left, when, period, relayed = entry
            if t >= when and left > 0:
                if isinstance(message, msg.BuildingList):
                    out.append(message)  # same seq on every repeat: fills gaps
                elif relayed:  # under the own id and sequence, at the result's time
                    out.append(_with_seq(message, self.seq(), message.t, sender=self.id))
                else:
                    out.append(_with_seq(message, self.seq(), t))
                entry[1], entry[2] = left - 1, t + (s.repeat_s if period is None else period)
        if self._repeats:
            self._repeats = [e for e in self._repeats if e[1] > 0]
        if t >= self._next_terrain:
            self._next_terrain = t + s.terrain_period_s
            update = self.terrain.build(t, self.seq(), max_bytes=s.terrain_budget_bytes)
            if update is not None:
                out.append(update)
        c = self.counters
        frames: list[bytes] = []
        for m in out:
            terrain = isinstance(m, msg.TerrainUpdate)
            # The outbox encodes its own updates, keeping each frame's cells.
            f = self.terrain.encode(m) if terrain else encode(m)
            if self.signing is not None:
                f = self.signing.signer.sign_frames(f, t)
            frames.extend(f)
            nbytes = sum(map(len, f))
            if terrain:
                c.terrain_log.append((t, len(m.flat_idx), nbytes))
            c.messages_sent += 1
            c.frames_sent += len(f)
            c.bytes_offered += nbytes
        return frames


def _with_seq(
    message: msg.Message, seq: int, t: float, *, sender: int | None = None
) -> msg.Message:
    if isinstance(message, msg.SearchResult):
        return msg.SearchResult(
            message.sender if sender is None else sender,
            seq,
            t,
            message.building_id,
            message.found,
            message.fugitive_xyz,
        )
    return message
