"""What the world uploads to each agent before the flight (its mission), and the turn
messages of the lockstep clock.

The mission is the agent's :class:`~swarmsearch.agent.AgentConfig` (as the in-process
factory builds it), the radio's preset and the emulator's seed state, where its
autopilot listens, the partitions to emulate and the clock. It travels as an
allowlisted pickle (:mod:`swarmsearch.flight.safe_pickle`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from swarmsearch.agent.belief import BeliefParams
from swarmsearch.agent.config import AgentConfig
from swarmsearch.comms.network import LinkParams

__all__ = ["Mission", "Partition"]


@dataclass(frozen=True)
class Partition:
    """The radio cut between groups of aircraft from ``t0_s`` to ``t1_s`` (s).

    Aircraft in different groups do not hear each other; an aircraft in no group
    hears everyone.
    """

    groups: tuple[tuple[int, ...], ...]
    t0_s: float
    t1_s: float

    def cuts(self, t: float, a: int, b: int) -> bool:
        """Whether the radio between aircraft ``a`` and ``b`` is cut at ``t``."""
        if not (self.t0_s <= t < self.t1_s):
            return False
        ga = next((k for k, g in enumerate(self.groups) if a in g), None)
        gb = next((k for k, g in enumerate(self.groups) if b in g), None)
        return ga is not None and gb is not None and ga != gb


@dataclass(frozen=True)
class Mission:
    """One aircraft's mission, as the world uploads it.

    Attributes
    ----------
    config : AgentConfig
    n_aircraft : int
    dt_s : float
        The dynamics step, s.
    link : LinkParams
        The network preset the receiver emulates.
    rng_state : dict
        The in-process network generator's state (``bit_generator.state``).
    autopilot : tuple of (str, int)
        Host and UDP port of this aircraft's autopilot endpoint.
    partitions : tuple of Partition
    lockstep : bool
        Lockstep clock (True) or paced to the wall clock.
    sign : bool
        Whether radio frames are signed (the key comes from the agent's own key file).
    belief : BeliefParams or None
        With a moving fugitive (``--fugitive-moves``): the team's assumptions about
        him (:meth:`~swarmsearch.agent.Agent.expect_moving_fugitive`), which are not
        part of the agent's config; None: the paper's fugitive.
    """

    config: AgentConfig
    n_aircraft: int
    dt_s: float
    link: LinkParams
    rng_state: dict[str, Any]
    autopilot: tuple[str, int]
    partitions: tuple[Partition, ...] = ()
    lockstep: bool = True
    sign: bool = False
    extra: dict[str, Any] = field(default_factory=dict)
    belief: BeliefParams | None = None

    def cut(self, t: float, a: int, b: int) -> bool:
        """Whether any partition cuts ``a`` from ``b`` at ``t``."""
        return any(p.cuts(t, a, b) for p in self.partitions)
