"""The own-ship's picture of the other aircraft, from their messages only.

One :class:`OtherShip` per aircraft heard from holds what its messages said last: its
broadcast state, its mode, the mapping aimpoint it announced and the hiding place it
claims. :class:`Team` keeps them and answers the questions the agent asks of the team:
who is in contact, which aimpoints to leave to others, the others' last broadcast states (for
the separation rule), and what the sequencing rule needs to know of them.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from swarmsearch.comms import messages as msg
from swarmsearch.planning.sequencing import OtherAircraft

__all__ = ["SEARCH_MODES", "OtherShip", "Team"]

SEARCH_MODES = ("SELECT_NEXT", "SEARCH")
"""Modes in which an aircraft takes part in the sequencing (a claim is only held there)."""


@dataclass
class OtherShip:
    """What the own-ship last heard from one other aircraft.

    Attributes
    ----------
    aircraft_id : int
    heard_t : float
        Own time of the latest message from it (any kind), s.
    position, velocity : ndarray of shape (3,) or None
        Its last broadcast state (m, m/s), None until a ``StateReport`` arrived.
    state_t : float or None
        That report's time, s.
    mode : str or None
        Its last reported mode (a :class:`~swarmsearch.agent.modes.Mode` value).
    claim : int or None
        The hiding place it claims; dropped when it reports a mode outside the search,
        or SELECT_NEXT at or after the claim's time (an aircraft choosing holds no
        claim: its one release, ``SearchClaim`` with no place, may have been lost,
        while its mode is repeated every second).
    claim_t : float or None
        The time of the ``SearchClaim`` that set ``claim``, s (its sender's).
    aimpoint_xy : ndarray of shape (2,) or None
        The mapping aimpoint it announced last, m.
    aimpoint_t : float or None
        That announcement's time, s.
    seq : int or None
        The message sequence number of its latest message.
    kinematics : tuple of 5 float or None
        The last state as plain floats ``(x, y, vx, vy, state_t)`` (m, m/s, s): what the
        separation filter reads at 25 Hz without unpacking arrays.
    """

    aircraft_id: int
    heard_t: float = -math.inf
    position: NDArray[np.float64] | None = None
    velocity: NDArray[np.float64] | None = None
    state_t: float | None = None
    mode: str | None = None
    claim: int | None = None
    claim_t: float | None = None
    aimpoint_xy: NDArray[np.float64] | None = None
    aimpoint_t: float | None = None
    seq: int | None = None
    kinematics: tuple[float, float, float, float, float] | None = None

    @property
    def mapping(self) -> bool:
        """Whether it is (as far as is known) still mapping: no other mode reported."""
        return self.mode is None or self.mode == "MAP"


class Team:
    """The other aircraft as the own-ship knows them.

    >>> team = Team()
    >>> team.hear(3.0, msg.StateReport(1, 0, 2.5, (10.0, 0.0, 22.0), (2.0, 0.0, 0.0), 0.0))
    >>> team.hear(3.2, msg.ModeReport(1, 1, 3.1, "SEARCH"))
    >>> team.hear(3.3, msg.SearchClaim(1, 2, 3.2, 4))
    >>> team[1].claim, team.in_contact(6.0, timeout_s=5.0), team.in_contact(9.0, timeout_s=5.0)
    (4, [1], [])
    >>> team.broadcast_states()
    (array([[10.,  0.]]), array([[2., 0.]]), array([2.5]))
    """

    def __init__(self) -> None:
        self._ships: dict[int, OtherShip] = {}
        # The located ones (a state heard) in the order their first state came: the
        # order the separation rule sees them in.
        self._located: dict[int, OtherShip] = {}

    def __len__(self) -> int:
        return len(self._ships)

    def __getitem__(self, aircraft_id: int) -> OtherShip:
        return self._ships[aircraft_id]

    def __iter__(self) -> Iterator[OtherShip]:
        """Every aircraft heard from, in the order first heard."""
        return iter(self._ships.values())

    @property
    def located(self) -> list[OtherShip]:
        """The aircraft whose position has been heard, in the order first located."""
        return list(self._located.values())

    def hear(self, t: float, m: msg.Message) -> None:
        """Take one received message into the picture (any kind: each counts as contact).

        Parameters
        ----------
        t : float
            Own time of reception, s.
        m : Message
            A decoded message from another aircraft.
        """
        sender = m.sender
        ship = self._ships.get(sender)
        if ship is None:
            ship = self._ships[sender] = OtherShip(sender)
        ship.heard_t = max(ship.heard_t, t)
        ship.seq = m.seq
        if isinstance(m, msg.StateReport):
            ship.position, ship.velocity, ship.state_t = (
                np.array(m.position),
                np.array(m.velocity),
                m.t,
            )
            (x, y, _), (vx, vy, _) = m.position, m.velocity
            ship.kinematics = (float(x), float(y), float(vx), float(vy), float(m.t))
            self._located.setdefault(sender, ship)
        elif isinstance(m, msg.ModeReport):
            ship.mode = m.mode
            if m.mode not in SEARCH_MODES or (
                m.mode == "SELECT_NEXT" and (ship.claim_t is None or m.t >= ship.claim_t)
            ):
                # Choosing means holding nothing; a report from before the claim (late
                # on the air) does not undo it.
                ship.claim = None
        elif isinstance(m, msg.MappingAimpoint):
            ship.aimpoint_xy, ship.aimpoint_t = np.array(m.xy, dtype=float), m.t
        elif isinstance(m, msg.SearchClaim):
            ship.claim, ship.claim_t = m.building_id, m.t

    def restarted(self, m: msg.Message) -> bool:
        """Whether ``m`` looks like the first words of a restarted sender (before hearing it).

        A new process numbers its messages from 0 again: a sequence number under 32
        from a sender last heard well past it is a restart, not a reordering (frames
        overtake each other by far fewer messages). The one false alarm is the
        counter's wrap at 65536, about once an hour: one extra resync.
        """
        ship = self._ships.get(m.sender)
        return ship is not None and ship.seq is not None and m.seq < 32 and ship.seq > m.seq + 64

    def silence(self, aircraft_id: int, t: float) -> float | None:
        """Seconds since ``aircraft_id`` was last heard at ``t``; None if never heard."""
        ship = self._ships.get(aircraft_id)
        if ship is None or ship.heard_t == -math.inf:
            return None
        return t - ship.heard_t

    def in_contact(self, t: float, *, timeout_s: float) -> list[int]:
        """Ids of the aircraft heard from within ``timeout_s`` before ``t``, ascending."""
        return sorted(s.aircraft_id for s in self._ships.values() if t - s.heard_t <= timeout_s)

    def mapping_aimpoints(self, t: float, *, timeout_s: float) -> list[NDArray[np.float64]]:
        """Aimpoints (2,) announced within ``timeout_s`` by aircraft still mapping, m."""
        return [
            s.aimpoint_xy
            for s in self._ships.values()
            if s.aimpoint_xy is not None and t - s.aimpoint_t <= timeout_s and s.mapping
        ]

    def mapping_positions(self, t: float, *, timeout_s: float) -> dict[int, tuple[float, float]]:
        """Last reported (x, y), m, of the located aircraft still mapping and heard within
        ``timeout_s`` before ``t``, by id (what a coordinated mapping planner shares
        the area with)."""
        return {
            s.aircraft_id: s.kinematics[:2]
            for s in self._located.values()
            if s.kinematics is not None and s.mapping and t - s.heard_t <= timeout_s
        }

    def busy_kinematics(self, t: float, *, timeout_s: float) -> list[tuple[float, ...]]:
        """Last reported (x, y, vx, vy), m and m/s, of the located aircraft heard within
        ``timeout_s`` before ``t`` that are mapping or searching (what a waiting one
        gives way to)."""
        return [
            s.kinematics[:4]
            for s in self._located.values()
            if s.kinematics is not None
            and t - s.heard_t <= timeout_s
            and (s.mapping or s.mode == "SEARCH")
        ]

    def broadcast_states(
        self,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The located aircraft's last reports: positions (M, 2) m, velocities (M, 2) m/s
        and report times (M,) s, in the order first located."""
        ships = self.located
        return (
            np.array([s.position[:2] for s in ships]).reshape(-1, 2),
            np.array([s.velocity[:2] for s in ships]).reshape(-1, 2),
            np.array([s.state_t for s in ships], dtype=float),
        )

    def report_ages(self, t: float, ids: Sequence[int], *, since: float) -> NDArray[np.float64]:
        """Age of each listed aircraft's last state report at ``t``, s, shape (len(ids),).

        An aircraft never located counts from ``since`` (the mission's start): the
        separation rule treats a teammate it never heard as silent since then.

        >>> team = Team()
        >>> team.hear(3.0, msg.StateReport(1, 0, 2.5, (0.0, 0.0, 22.0), (0.0, 0.0, 0.0), 0.0))
        >>> team.report_ages(4.0, [1, 2], since=0.0).tolist()
        [1.5, 4.0]
        """
        out = np.empty(len(ids))
        for k, i in enumerate(ids):
            ship = self._located.get(i)
            out[k] = t - (since if ship is None or ship.state_t is None else ship.state_t)
        return out

    def sequencing_view(self) -> dict[int, OtherAircraft]:
        """The located aircraft as the sequencing rule sees them."""
        return {
            s.aircraft_id: OtherAircraft(
                s.aircraft_id,
                (float(s.position[0]), float(s.position[1])),
                report_t=s.state_t,
                claim=s.claim,
                choosing=s.mode in SEARCH_MODES,
                detecting=s.mode == "FIND_BLDGS",
            )
            for s in self.located
        }
