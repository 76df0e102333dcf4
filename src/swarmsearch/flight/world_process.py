"""The world of a flight: the simulation loop with every brain in its own process.

:func:`fly_world` builds the mission exactly as ``swarmsearch run`` does
(:func:`~swarmsearch.sim.build.build_simulation`), then puts a
:class:`~swarmsearch.flight.remote_brain.RemoteBrain` in each aircraft's place, plays
each aircraft's autopilot on its own UDP port, uploads each agent's mission (its
:class:`~swarmsearch.agent.AgentConfig`, the radio preset and the emulator's seed
state), and flies the one loop in lockstep. At the end it collects every agent's
state and radio counters and makes the same result as ``run``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from swarmsearch.errors import FlightError
from swarmsearch.flight import safe_pickle
from swarmsearch.flight.autopilot import AutopilotEndpoint
from swarmsearch.flight.mission import Mission, Partition
from swarmsearch.flight.remote_brain import Coordinator, NullNetwork, RemoteBrain
from swarmsearch.flight.session import SessionOptions, Topics, open_session
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.result import RunResult
from swarmsearch.sim.runspec import RunSpec

__all__ = ["FlightSetup", "World", "fly_world"]


def _identity(x: Any) -> Any:
    return x


@dataclass(frozen=True)
class FlightSetup:
    """How the world flies (beyond the mission itself).

    Attributes
    ----------
    session : SessionOptions
        The world's Zenoh endpoints (agents connect to its ``listen``).
    team : str
        The team's name in every key expression.
    timeout_s : float
        The longest wait for an agent's answer, wall s.
    partitions : tuple of Partition
    sign : bool
    """

    session: SessionOptions = field(default_factory=SessionOptions)
    team: str = "team"
    timeout_s: float = 30.0
    partitions: tuple[Partition, ...] = ()
    sign: bool = False


class World:
    """The world process's state for one flight (see :func:`fly_world`)."""

    def __init__(
        self, spec: RunSpec, setup: FlightSetup, *, check_alive: Callable | None = None
    ) -> None:
        self.spec = spec
        self.setup = setup
        self.sim = build_simulation(spec)
        sim = self.sim
        n = len(sim.team)
        self.topics = Topics(setup.team)
        self.session = open_session(setup.session)
        self.endpoints: list[AutopilotEndpoint] = []
        self._decl: list[Any] = []
        try:
            self.endpoints = [AutopilotEndpoint(i) for i in range(n)]
            self.coord = Coordinator(
                self.session, self.topics, n, timeout_s=setup.timeout_s, check_alive=check_alive
            )
            network = sim.network
            self.network = network
            self.missions = [
                Mission(
                    config=a.agent.config,
                    n_aircraft=n,
                    dt_s=sim.config.dt_s,
                    link=network.params,
                    rng_state=network.generator_state(),
                    autopilot=(ep.host, ep.port),
                    partitions=setup.partitions,
                    sign=setup.sign,
                )
                for a, ep in zip(sim.team, self.endpoints, strict=True)
            ]
            for i in range(n):
                self._decl.append(
                    self.session.declare_queryable(self.topics.mission(i), self._mission_cb(i))
                )
            ranged = network.params.range_m is not None
            self.brains = [
                RemoteBrain(i, self.coord, ep, sim, ranged=ranged)
                for i, ep in enumerate(self.endpoints)
            ]
            for aircraft, brain in zip(sim.team, self.brains, strict=True):
                aircraft.agent = brain
            sim.agents = list(self.brains)
            sim.network = NullNetwork()
            sim.estimate_link = _identity  # the real link rounds: MAVLink float32 fields
            sim.command_link = _identity
        except BaseException:
            self.close()
            raise

    def _mission_cb(self, i: int):
        data = safe_pickle.dumps(self.missions[i])

        def cb(query) -> None:
            query.reply(query.key_expr, data)

        return cb

    def wait_agents(self) -> None:
        """Block until every agent has its mission and its autopilot link."""
        for i, ep in enumerate(self.endpoints):
            self.coord.wait_hello(i)
            if not ep.wait_peer(self.setup.timeout_s):
                raise FlightError(f"aircraft {i} never connected to its autopilot port {ep.port}")

    def fly(self, progress: Callable[[float], None] | None = None) -> RunResult:
        """Fly the mission to its end; the result, as ``run`` makes it."""
        sim = self.sim
        stop, wall = sim.fly(progress)
        finals = [b.final() for b in self.brains]
        self.coord.stop()
        agents = [f["agent"] for f in finals]
        for aircraft, agent in zip(sim.team, agents, strict=True):
            aircraft.agent = agent
        sim.agents = agents
        self.network.counters = [f["counters"] for f in finals]
        sim.network = self.network
        return sim.result(stop, wall)

    def close(self) -> None:
        coord = getattr(self, "coord", None)
        if coord is not None:
            try:
                coord.stop()
            except Exception:
                pass
            coord.close()
        for d in self._decl:
            try:
                d.undeclare()
            except Exception:
                pass
        for ep in self.endpoints:
            ep.close()
        self.session.close()


def fly_world(
    spec: RunSpec,
    setup: FlightSetup,
    *,
    progress: Callable[[float], None] | None = None,
    on_ready: Callable[[World], None] | None = None,
    check_alive: Callable | None = None,
) -> RunResult:
    """Build the world of ``spec``, wait for its agents, fly, and return the result.

    ``on_ready(world)`` is called once the world listens and serves the missions
    (``fly`` starts the agent processes there).
    """
    world = World(spec, setup, check_alive=check_alive)
    try:
        if on_ready is not None:
            on_ready(world)
        world.wait_agents()
        return world.fly(progress)
    finally:
        world.close()
