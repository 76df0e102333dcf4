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

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from swarmsearch.comms.network import NodeCounters
from swarmsearch.errors import FlightError, InputError
from swarmsearch.flight import safe_pickle
from swarmsearch.flight.autopilot import AutopilotEndpoint
from swarmsearch.flight.lost_agent import LostAgent
from swarmsearch.flight.mission import Mission, Partition
from swarmsearch.flight.remote_brain import Coordinator, NullNetwork, RemoteBrain
from swarmsearch.flight.session import SessionOptions, Topics, open_session
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.result import RunResult
from swarmsearch.sim.runspec import RunSpec

__all__ = ["Fault", "FlightSetup", "World", "fly_world"]


@dataclass(frozen=True)
class Fault:
    """A fault injected for real at simulated time ``t_s``.

    ``kind``: ``"kill"`` (SIGKILL to the aircraft's agent process) or ``"restart"``
    (a new agent process for it, with empty memory).
    """

    kind: str
    aircraft: int
    t_s: float

    def __post_init__(self) -> None:
        if self.kind not in ("kill", "restart"):
            raise ValueError(f"fault: expected kill or restart, got {self.kind!r}")


def _record_extra(record: dict[str, Any] | None, ground_m: float) -> dict[str, Any]:
    """The mission's ``extra`` for the agents' recording (display height included)."""
    return {} if record is None else {"record": {**record, "ground_m": float(ground_m)}}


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
    faults : tuple of Fault
    """

    session: SessionOptions = field(default_factory=SessionOptions)
    team: str = "team"
    timeout_s: float = 30.0
    partitions: tuple[Partition, ...] = ()
    faults: tuple[Fault, ...] = ()
    realtime: float | None = None
    """None: lockstep. A factor: simulated seconds per wall second (1: as in flight)."""
    autopilot_host: str = "127.0.0.1"
    """Where the autopilot ports listen, and the address the agents are told (give the
    world's reachable address when agents fly from other machines)."""
    record: dict[str, Any] | None = None
    """What the agents log into the mission's Rerun recording (``--record``/``--view``):
    ``recording_id``, and ``path`` (a file per agent, ``{id}`` in it) and/or ``grpc``
    (a live viewer's URL). None: nothing."""

    def __post_init__(self) -> None:
        if self.realtime is not None and not (self.realtime > 0 and math.isfinite(self.realtime)):
            raise InputError("", "realtime", f"expected a factor > 0, got {self.realtime!r}")


class World:
    """The world process's state for one flight (see :func:`fly_world`)."""

    def __init__(
        self,
        spec: RunSpec,
        setup: FlightSetup,
        *,
        check_alive: Callable | None = None,
        kill: Callable[[int], None] | None = None,
        start: Callable[[int], None] | None = None,
    ) -> None:
        self.spec = spec
        self.setup = setup
        self._kill, self._start = kill, start
        self._check_alive = check_alive
        self.fault_log: list[dict[str, Any]] = []
        self._due = sorted(setup.faults, key=lambda f: (f.t_s, f.aircraft))
        self.sim = build_simulation(spec)
        sim = self.sim
        n = len(sim.team)
        self.topics = Topics(setup.team)
        self.session = open_session(setup.session)
        self.endpoints: list[AutopilotEndpoint] = []
        self._decl: list[Any] = []
        try:
            self.endpoints = [AutopilotEndpoint(i, host=setup.autopilot_host) for i in range(n)]
            self.coord = Coordinator(
                self.session, self.topics, n, timeout_s=setup.timeout_s,
                check_alive=check_alive, lockstep=setup.realtime is None,
            )  # fmt: skip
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
                    sign=spec.sign,
                    lockstep=setup.realtime is None,
                    extra=_record_extra(setup.record, sim.world.ground_m),
                    belief=a.agent.mission.belief,
                )
                for a, ep in zip(sim.team, self.endpoints, strict=True)
            ]
            for i in range(n):
                self._decl.append(
                    self.session.declare_queryable(self.topics.mission(i), self._mission_cb(i))
                )
            ranged = network.params.range_m is not None
            self.brains = [
                RemoteBrain(
                    i,
                    self.coord,
                    ep,
                    sim,
                    ranged=ranged,
                    config=m.config,
                    lockstep=setup.realtime is None,
                )
                for i, (ep, m) in enumerate(zip(self.endpoints, self.missions, strict=True))
            ]
            for b in self.brains:
                b.on_turn = self._on_turn
            sim.airborne = [True] * n
            # The flight ends when every aircraft still flying and thinking is done, and
            # the fugitive lets it (Simulation.hold_over, as in-process).
            sim.done = lambda: all(b.finished() for b in self.brains) and sim.hold_over()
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

    def _on_turn(self, brain: RemoteBrain, t: float) -> None:
        """Apply the faults due for ``brain``'s aircraft by ``t`` (before its turn)."""
        due = [f for f in self._due if f.aircraft == brain.id and f.t_s <= t + 1e-9]
        for f in due:
            self._due.remove(f)
            self._apply(f, brain, t)

    def _apply(self, f: Fault, brain: RemoteBrain, t: float) -> None:
        entry: dict[str, Any] = {"fault": f.kind, "aircraft": f.aircraft, "t_s": t}
        if f.kind == "kill":
            if not brain.alive or self._kill is None:
                entry["skipped"] = (
                    "no live process to kill"
                    if brain.alive is False
                    else ("this world did not start the agents")
                )
            else:
                self._kill(f.aircraft)
                brain.lose()
                entry["mode"] = brain.mode.value
        elif f.kind == "restart":
            if brain.alive or self._start is None:
                entry["skipped"] = (
                    "the process is running"
                    if brain.alive
                    else ("this world did not start the agents")
                )
            elif not brain.airborne:
                entry["skipped"] = "its vehicle has landed (the failsafe's landing is final)"
            else:
                self._start(f.aircraft)
                self.coord.wait_hello(f.aircraft)
                brain.rejoin(t)
                entry["failsafe_phase"] = brain.failsafe.phase.value
        self.fault_log.append(entry)

    def wait_agents(self) -> None:
        """Block until every agent has its mission and its autopilot link."""
        for i, ep in enumerate(self.endpoints):
            self.coord.wait_hello(i)
            if not ep.wait_peer(self.setup.timeout_s):
                raise FlightError(f"aircraft {i} never connected to its autopilot port {ep.port}")

    def fly(self, progress: Callable[[float], None] | None = None) -> RunResult:
        """Fly the mission to its end; the result, as ``run`` makes it."""
        sim = self.sim
        if self.setup.realtime is not None:
            self._pace(self.setup.realtime)
        stop, wall = sim.fly(progress)
        agents: list[Any] = []
        counters = []
        for b in self.brains:
            if not b.alive:
                agents.append(LostAgent(b.config, b.mode, list(b.reported)))
                counters.append(NodeCounters())
                continue
            f = b.final()
            b.turn_counts = f.get("turns")
            agent = f["agent"]
            if b.restarted_at is not None:
                # Its history: what the world heard before the kill, the restart, then
                # the new process's own (whose memory starts at the restart).
                agent.transitions = [
                    tr for tr in b.reported if tr.t <= b.restarted_at + 1e-9
                ] + agent.transitions[1:]
            agents.append(agent)
            counters.append(f["counters"])
        self.coord.stop()
        for aircraft, agent in zip(sim.team, agents, strict=True):
            aircraft.agent = agent
        sim.agents = agents
        self.network.counters = counters
        sim.network = self.network
        result = sim.result(stop, wall)
        result.flight = self.flight_dict()
        sim.finish_observers(result)
        return result

    def _pace(self, factor: float) -> None:
        """Real time: each step waits for its moment on the wall clock (t / factor)."""
        sim = self.sim
        step = sim.step
        wall0 = time.monotonic()
        self.late_steps = 0

        def paced() -> None:
            due = wall0 + (sim.step_index + 1) * sim.config.dt_s / factor
            now = time.monotonic()
            if now < due:
                time.sleep(due - now)
            else:
                self.late_steps += 1  # the world itself could not keep up
            if self._check_alive is not None:
                for b in self.brains:
                    if b.alive:
                        self._check_alive(b.id)
            step()

        sim.step = paced

    def flight_dict(self) -> dict[str, Any]:
        """The ``flight`` block: the faults injected and what each vehicle did."""
        agents = self.sim.agents
        rt = self.setup.realtime
        return {
            "clock": "lockstep" if rt is None else "realtime",
            "realtime_factor": rt,
            "world_late_steps": getattr(self, "late_steps", 0) if rt is not None else None,
            "faults": self.fault_log,
            "partitions": [
                {"groups": [list(g) for g in p.groups], "t0_s": p.t0_s, "t1_s": p.t1_s}
                for p in self.setup.partitions
            ],
            "aircraft": [
                {
                    "id": b.id,
                    "process_alive_at_end": b.alive,
                    "restarted_at_s": b.restarted_at,
                    "airborne_at_end": b.airborne,
                    "failsafe": b.failsafe.events_as_dicts(),
                    # its whole map sent again to someone who had missed it
                    "terrain_resyncs": None if not b.alive else a.counters.terrain_resyncs,
                    # real time: turns its process was too late for (it flew the newest
                    # waiting), and turns it gave up with readings or estimate missing
                    "turns_skipped": _turns(b, "skipped", rt),
                    "turns_incomplete": _turns(b, "incomplete", rt),
                }
                for b, a in zip(self.brains, agents, strict=True)
            ],
        }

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


def _turns(brain: RemoteBrain, what: str, realtime: float | None) -> int | None:
    """A real-time flight's count of ``what`` turns of ``brain``'s process (None in
    lockstep, where every turn is flown, or if its process was not there at the end)."""
    counts = brain.turn_counts
    if realtime is None or counts is None:
        return None
    return int(counts[what])


def fly_world(
    spec: RunSpec,
    setup: FlightSetup,
    *,
    progress: Callable[[float], None] | None = None,
    on_ready: Callable[[World], None] | None = None,
    check_alive: Callable | None = None,
    kill: Callable[[int], None] | None = None,
    start: Callable[[int], None] | None = None,
) -> RunResult:
    """Build the world of ``spec``, wait for its agents, fly, and return the result.

    ``on_ready(world)`` is called once the world listens and serves the missions
    (``fly`` starts the agent processes there).
    """
    world = World(spec, setup, check_alive=check_alive, kill=kill, start=start)
    try:
        if on_ready is not None:
            on_ready(world)
        world.wait_agents()
        return world.fly(progress)
    finally:
        world.close()
