"""Zenoh sessions and key expressions of a team: where every topic of a flight lives.

Topics (``<team>`` is the team's name, default ``swarmsearch``'s ``team``)::

    swarmsearch/<team>/radio/<id>           MAVLink 2 frames of our dialect, one per sample
    swarmsearch/<team>/sensor/<id>/<kind>   a reading (laser, camera, sighting) for aircraft id
    swarmsearch/<team>/clock/<id>           the world's turn message for aircraft id (lockstep)
    swarmsearch/<team>/reply/<id>           the agent's answer to a turn
    swarmsearch/<team>/agent/<id>/<query>   the agent's queryable (its mask, plan, final state)
    swarmsearch/<team>/mission/<id>         the world's queryable: the mission of aircraft id
    swarmsearch/<team>/control              supervisor -> everyone: stop

Sessions are peer-to-peer by default, on explicit endpoints and with multicast
scouting off, so nothing leaves the machine unless asked; ``mode="client"`` with a
router's endpoint in ``connect`` spans several machines (a ``zenohd`` router).
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

from swarmsearch.errors import FlightError

__all__ = ["SessionOptions", "Topics", "declare_publisher", "open_session"]


@dataclass(frozen=True)
class Topics:
    """The key expressions of one team."""

    team: str = "team"

    def __post_init__(self) -> None:
        if not self.team or any(c in self.team for c in "/*$#?"):
            raise ValueError(
                f"team: expected a name without '/', '*', '$', '#', '?': {self.team!r}"
            )

    @property
    def root(self) -> str:
        return f"swarmsearch/{self.team}"

    def radio(self, aircraft: int | str) -> str:
        return f"{self.root}/radio/{aircraft}"

    def sensor(self, aircraft: int | str, kind: str = "*") -> str:
        return f"{self.root}/sensor/{aircraft}/{kind}"

    def clock(self, aircraft: int | str) -> str:
        return f"{self.root}/clock/{aircraft}"

    def reply(self, aircraft: int | str) -> str:
        return f"{self.root}/reply/{aircraft}"

    def agent(self, aircraft: int | str, query: str) -> str:
        return f"{self.root}/agent/{aircraft}/{query}"

    def mission(self, aircraft: int | str) -> str:
        return f"{self.root}/mission/{aircraft}"

    @property
    def control(self) -> str:
        return f"{self.root}/control"


@dataclass(frozen=True)
class SessionOptions:
    """How a process joins the team's Zenoh network.

    Attributes
    ----------
    listen : sequence of str
        Zenoh endpoints to listen on (e.g. ``tcp/127.0.0.1:7447``; port 0: any free one).
    connect : sequence of str
        Endpoints to connect to (the world's, or a router's).
    mode : {"peer", "client"}
        Peer-to-peer (default) or a client of a router.
    multicast_scouting : bool
        Off by default: peers find each other through the endpoints given and gossip.
    """

    listen: Sequence[str] = field(default_factory=lambda: ["tcp/127.0.0.1:0"])
    connect: Sequence[str] = ()
    mode: str = "peer"
    multicast_scouting: bool = False

    def config_json(self) -> dict[str, str]:
        """The Zenoh configuration entries (JSON5 values) these options set."""
        if self.mode not in ("peer", "client"):
            raise ValueError(f"mode: expected 'peer' or 'client', got {self.mode!r}")
        out = {
            "mode": json.dumps(self.mode),
            "scouting/multicast/enabled": json.dumps(bool(self.multicast_scouting)),
            "connect/endpoints": json.dumps(list(self.connect)),
        }
        if self.mode == "peer":
            out["listen/endpoints"] = json.dumps(list(self.listen))
        return out


def open_session(options: SessionOptions, *, retry_s: float = 0.0):
    """A Zenoh session with ``options`` (imported here: only flight needs zenoh).

    A client whose router (or world) is not up yet is refused at once by Zenoh; the
    opening is tried again for ``retry_s`` wall seconds, then the failure is a
    :class:`~swarmsearch.errors.FlightError` naming the endpoints.
    """
    import zenoh

    deadline = time.monotonic() + retry_s
    while True:
        try:
            # (the configuration too: Zenoh parses each endpoint as it is inserted)
            config = zenoh.Config()
            for key, value in options.config_json().items():
                config.insert_json5(key, value)
            return zenoh.open(config)
        except zenoh.ZError as exc:
            if time.monotonic() >= deadline:
                where = ", ".join([*options.listen, *options.connect]) or "no endpoint"
                detail = str(exc).split(" at ", 1)[0]
                raise FlightError(f"zenoh ({options.mode}, {where}): {detail}") from None
            time.sleep(0.5)


def declare_publisher(session, key: str, *, lossless: bool):
    """A publisher on ``key`` that blocks (``lossless``) or drops when congested.

    Zenoh's default drops a sample when its transmission queue stays full for a
    moment (a busy or starved process), which a lockstep turn, waiting for every
    sample, would only notice as a timeout. So the turn's own messages (clock,
    replies, stop) and everything of a lockstep flight block the sender instead; a
    real-time flight's sensor samples and radio frames may be dropped, as a
    congested link drops them, and the agent gives up the turn they belonged to.
    """
    import zenoh

    cc = zenoh.CongestionControl.BLOCK if lossless else zenoh.CongestionControl.DROP
    return session.declare_publisher(key, congestion_control=cc)
