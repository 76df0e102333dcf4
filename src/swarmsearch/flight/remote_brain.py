"""The world's side of a flight: each aircraft's brain is a process it talks to.

:class:`RemoteBrain` stands in the simulation loop where the in-process
:class:`~swarmsearch.agent.Agent` stands (the :class:`~swarmsearch.sim.aircraft.Brain`
protocol), so the world runs the very loop ``swarmsearch run`` runs. In its turn
(lockstep: one aircraft at a time, in index order, as in-process):

- ``sense``: the readings go out on ``sensor/<id>/<kind>``, the navigation estimate on
  the aircraft's autopilot endpoint (LOCAL_POSITION_NED + ATTITUDE, HEARTBEAT at 1 Hz),
  and the turn message on ``clock/<id>``: the tick, how many readings, the positions
  for the emulated radio's range, and every other aircraft's send since this one's
  last turn (:class:`~swarmsearch.flight.radio.TurnRecord`);
- ``plan``: waits for the agent's reply (its mode, whether it planned, its frames);
- ``command``: the SET_POSITION_TARGET_LOCAL_NED stamped with this tick;
- ``observed_area``, ``last_plan``: asked of the agent between turns, for the
  recorder; at the end :meth:`Coordinator.collect` fetches each agent's whole state
  for the result.

The radio itself does not pass through the world: the agents publish to each other.
"""

from __future__ import annotations

import json
import pickle
import queue
import struct
import time
from typing import Any

import numpy as np

from swarmsearch.agent import AgentConfig, Mode, map_grids
from swarmsearch.agent.modes import Transition
from swarmsearch.errors import FlightError
from swarmsearch.flight import safe_pickle
from swarmsearch.flight.autopilot import AutopilotEndpoint
from swarmsearch.flight.radio import TurnRecord
from swarmsearch.flight.readings_wire import ReadingEncoder, kind_of
from swarmsearch.flight.session import Topics, declare_publisher
from swarmsearch.vehicles.autopilot_link import time_boot_ms
from swarmsearch.vehicles.failsafe import Failsafe, FailsafePhase
from swarmsearch.vehicles.state import Command, State

__all__ = ["Coordinator", "FlightError", "NullNetwork", "RemoteBrain"]

_READING = struct.Struct("<IH")


class NullNetwork:
    """The loop's network while the radio is between the processes: nothing passes."""

    def deliver(self, t: float, receiver: int) -> list[bytes]:
        return []

    def send(self, t: float, sender: int, frames: Any, positions: Any = None) -> list[bytes]:
        return []


class Coordinator:
    """The turn bookkeeping shared by the world's remote brains."""

    def __init__(
        self, session, topics: Topics, n: int, *, timeout_s: float, check_alive=None,
        lockstep: bool = True,
    ) -> None:  # fmt: skip
        self.check_alive = check_alive  # check_alive(i) raises FlightError if i has died
        self.lockstep = lockstep  # then no sample may be lost (session.declare_publisher)
        self.session = session
        self.topics = topics
        self.n = n
        self.timeout_s = timeout_s
        self.pending: list[list[TurnRecord]] = [[] for _ in range(n)]
        self.replies: list[queue.Queue] = [queue.Queue() for _ in range(n)]
        self.pids: list[int | None] = [None] * n
        self._decl = [
            session.declare_subscriber(topics.reply(i), self._reply_cb(i)) for i in range(n)
        ]
        self.clock = [declare_publisher(session, topics.clock(i), lossless=True) for i in range(n)]
        self._sensor: dict[tuple[int, str], Any] = {}

    def _reply_cb(self, i: int):
        def cb(sample) -> None:
            self.replies[i].put(json.loads(bytes(sample.payload.to_bytes())))

        return cb

    def sensor_publisher(self, i: int, kind: str):
        pub = self._sensor.get((i, kind))
        if pub is None:
            pub = declare_publisher(
                self.session, self.topics.sensor(i, kind), lossless=self.lockstep
            )
            self._sensor[(i, kind)] = pub
        return pub

    def reply(self, i: int, what: str, *, timeout_s: float | None = None) -> dict[str, Any]:
        """The next reply of aircraft ``i`` (``what`` names the wait in an error)."""
        timeout_s = self.timeout_s if timeout_s is None else timeout_s
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                return self.replies[i].get(timeout=0.2)
            except queue.Empty:
                if self.check_alive is not None:
                    self.check_alive(i)
                if time.monotonic() > deadline:
                    raise FlightError(
                        f"aircraft {i} did not answer {what} within {timeout_s:g} s"
                    ) from None

    def wait_hello(self, i: int) -> None:
        # Starting a process (Python, numpy, numba's cache, Zenoh) takes seconds, and
        # several at once on a small machine take longer: a start gets 10 s per
        # aircraft more than a turn.
        msg = self.reply(i, "the start of the flight", timeout_s=self.timeout_s + 10.0 * self.n)
        if not msg.get("hello"):
            raise FlightError(f"aircraft {i}: expected its hello, got {msg}")
        self.pids[i] = msg.get("pid")

    def ask(self, i: int, what: str) -> bytes:
        """Query agent ``i``'s ``what`` (between turns)."""
        for r in self.session.get(self.topics.agent(i, what), timeout=self.timeout_s):
            ok = getattr(r, "ok", None)
            if ok is not None:
                return bytes(ok.payload.to_bytes())
        if self.check_alive is not None:
            # A killed agent answers no query, at once: say that it died (check_alive
            # raises), not that it kept quiet; its exit may take a moment to show.
            end = time.monotonic() + 1.0
            while True:
                self.check_alive(i)
                if time.monotonic() > end:
                    break
                time.sleep(0.05)
        raise FlightError(f"aircraft {i} did not answer the query {what!r}")

    def stop(self) -> None:
        """Tell every agent the flight is over."""
        import zenoh

        self.session.put(
            self.topics.control,
            json.dumps({"stop": True}).encode(),
            congestion_control=zenoh.CongestionControl.BLOCK,
        )

    def close(self) -> None:
        for d in [*self._decl, *self.clock, *self._sensor.values()]:
            try:
                d.undeclare()
            except Exception:
                pass


class RemoteBrain:
    """An agent process, seen from the world's loop (see the module docstring).

    Parameters
    ----------
    index : int
    coordinator : Coordinator
    endpoint : AutopilotEndpoint
        This aircraft's autopilot port.
    sim : Simulation
        The world's loop (for the tick and the true positions the radio emulator needs).
    ranged : bool
        Whether the network has a range limit (then the positions travel with turns).
    config : AgentConfig
        The mission it was given.
    lockstep : bool
        Wait for its answer every turn (True), or take what has come (real time).
    """

    def __init__(
        self, index: int, coordinator: Coordinator, endpoint: AutopilotEndpoint, sim, *,
        ranged: bool, config: AgentConfig, lockstep: bool = True,
    ) -> None:  # fmt: skip
        self.id = index
        self.lockstep = lockstep
        self.config = config
        self.coord = coordinator
        self.endpoint = endpoint
        self.sim = sim
        self.ranged = ranged
        self.mode = Mode.MAP
        self.estimate: State | None = None
        self.encoder = ReadingEncoder(refer=lockstep)
        self._tick = -1
        self._t = 0.0
        self._positions: np.ndarray | None = None
        self._planned = False
        self._observed: tuple[int, np.ndarray] | None = None
        self._plan_cache: tuple[int, Any] | None = None
        self._per_second = max(1, round(1.0 / sim.config.dt_s))
        # Faults: whether its process is there, what the world heard of its modes,
        # and the autopilot's lost-link failsafe (NOMINAL while setpoints come).
        self.alive = True
        self.on_turn: Any = None  # on_turn(brain, t): the world's fault schedule
        self.reported: list[Transition] = [Transition(0.0, None, Mode.MAP, "mission start")]
        self.failsafe = Failsafe()
        self.last_setpoint_t: float | None = None
        self._setpoint: Command | None = None
        self.restarted_at: float | None = None
        # Its process's own count of turns skipped and lost (real time), from ``final``.
        self.turn_counts: dict[str, int] | None = None

    @property
    def airborne(self) -> bool:
        """Whether its vehicle is still in the airspace (not landed by the failsafe)."""
        return not self.failsafe.left_airspace

    def finished(self) -> bool:
        """Whether the flight may end as far as this aircraft goes."""
        return (not self.alive) or self.mode.terminal or not self.airborne

    def lose(self) -> None:
        """Its process is gone: it answers nothing until restarted."""
        self.alive = False
        self.coord.pending[self.id] = []

    def rejoin(self, t: float) -> None:
        """A new process (empty memory) flies it from ``t``."""
        self.alive = True
        self.coord.pending[self.id] = []
        self.encoder.reset()
        self.reported.append(Transition(t, self.mode, Mode.MAP, "restarted with empty memory"))
        self.mode = Mode.MAP
        self.restarted_at = t

    # -- the Brain protocol ----------------------------------------------------------
    def sense(self, t: float, estimate: State, *readings: Any) -> None:
        tick = self.sim.step_index
        self._tick, self._t = tick, t
        self.estimate = estimate
        if self.on_turn is not None:
            self.on_turn(self, t)
        if not self.alive:
            return
        for k, r in enumerate(readings):
            pub = self.coord.sensor_publisher(self.id, kind_of(r))
            pub.put(self.encoder.encode(r), attachment=_READING.pack(tick, k))
        ep = self.endpoint
        ep.poll()
        if tick % self._per_second == 1 or self._per_second == 1:
            ep.send_heartbeat(t)
        ep.send_estimate(estimate, t)
        positions = np.array([s.position for s in self.sim.states])
        self._positions = positions if self.ranged else None
        turns = self.coord.pending[self.id]
        self.coord.pending[self.id] = []
        msg = {
            "tick": tick,
            "t": t,
            "readings": len(readings),
            "positions": None if self._positions is None else positions.tolist(),
            "turns": [r.to_json() for r in turns],
        }
        self.coord.clock[self.id].put(json.dumps(msg).encode())

    def receive(self, t: float, frames: Any) -> None:
        return None  # the radio goes between the agents, not through the world

    def _take(self, reply: dict[str, Any]) -> None:
        self.mode = Mode(reply["mode"])
        for tt, src, dst, why in reply.get("transitions", []):
            self.reported.append(
                Transition(float(tt), None if src is None else Mode(src), Mode(dst), str(why))
            )

    def plan(self, t: float) -> bool:
        if not self.alive:
            return False
        if not self.lockstep:
            # Real time: whatever answers have come by now (the agent may be late).
            planned = False
            while True:
                try:
                    reply = self.coord.replies[self.id].get_nowait()
                except queue.Empty:
                    return planned
                if "tick" in reply:
                    self._take(reply)
                    planned |= bool(reply["planned"])
        reply = self.coord.reply(self.id, f"tick {self._tick}")
        if reply.get("tick") != self._tick:
            raise FlightError(f"aircraft {self.id}: answered tick {reply.get('tick')} "
                              f"for tick {self._tick}")  # fmt: skip
        self._take(reply)
        record = TurnRecord(self._tick, t, self.id, tuple(reply["digests"]), self._positions)
        for j in range(self.coord.n):
            if j != self.id:
                self.coord.pending[j].append(record)
        self._planned = bool(reply["planned"])
        return self._planned

    def command(self, t: float) -> Command:
        if self.alive and not self.lockstep:
            self.endpoint.poll()
            sp = self.endpoint.latest_setpoint
            if sp is not None:
                self._setpoint, self.last_setpoint_t = sp.command, sp.time_boot_ms / 1000.0
        elif self.alive:
            cmd = self.endpoint.wait_setpoint(time_boot_ms(t), self.coord.timeout_s)
            if cmd is None:
                raise FlightError(f"aircraft {self.id}: no setpoint for tick {self._tick}")
            self._setpoint, self.last_setpoint_t = cmd, t
        # The autopilot flies the setpoint while they come (NOMINAL returns it as it
        # is), else its lost-link failsafe: hold, then land (vehicles/failsafe.py).
        assert self.estimate is not None
        ground = float(self.sim.world.surface_height(self.estimate.position[:2]))
        phase, out = self.failsafe.update(
            t, self.last_setpoint_t, self.estimate, ground, setpoint=self._setpoint
        )
        if phase is not FailsafePhase.NOMINAL and self.sim.airborne is not None:
            self.sim.airborne[self.id] = self.airborne
        return out

    def outbox(self, t: float) -> list[bytes]:
        return []

    def refused(self, frames: Any) -> None:
        return None

    def observed_area(self) -> np.ndarray:
        if not self.alive:  # its memory is gone: the last mask the world had
            if self._observed is None:
                return np.zeros(map_grids(self.config)[1].shape, dtype=bool)
            return self._observed[1]
        if self._observed is None or self._observed[0] != self._tick:
            data = self.coord.ask(self.id, "observed")
            rows, cols = struct.unpack_from("<II", data, 0)
            bits = np.frombuffer(data, dtype=np.uint8, offset=8)
            mask = np.unpackbits(bits, count=rows * cols).astype(bool).reshape(rows, cols)
            self._observed = (self._tick, mask)
        return self._observed[1]

    @property
    def last_plan(self) -> Any:
        if not self.alive:
            return None
        if self._plan_cache is None or self._plan_cache[0] != self._tick:
            _, plan, xy = self._unpickle("plan")
            if xy is not None:
                self.estimate = State(position=np.array([xy[0], xy[1], 0.0]))
            self._plan_cache = (self._tick, plan)
        return self._plan_cache[1]

    def final(self) -> dict[str, Any]:
        """The agent's whole state and its radio counters, for the result.

        First the others' sends after its last turn go to its channel emulator (as the
        in-process network sees them before the run ends).
        """
        turns = self.coord.pending[self.id]
        self.coord.pending[self.id] = []
        msg = {"flush": True, "turns": [r.to_json() for r in turns]}
        self.coord.clock[self.id].put(json.dumps(msg).encode())
        while not self.coord.reply(self.id, "the end of the flight").get("flushed"):
            pass  # a real-time turn's late answer
        return self._unpickle("final")

    def _unpickle(self, what: str) -> Any:
        """The agent's answer to the query ``what``, unpickled with the allowlist; a
        :class:`FlightError` naming the aircraft when it cannot be read (a state that
        holds something the allowlist refuses, corrupt bytes), not a traceback."""
        data = self.coord.ask(self.id, what)
        try:
            return safe_pickle.loads(data)
        except pickle.UnpicklingError as exc:
            raise FlightError(
                f"aircraft {self.id}: its {what} state could not be read: {exc}"
            ) from None
