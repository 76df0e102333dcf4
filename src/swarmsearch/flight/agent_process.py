"""One aircraft's brain as its own process: ``swarmsearch agent --id N``.

The process joins the team's Zenoh network, asks the world for its mission, connects
to its autopilot endpoint (MAVLink common over UDP) and then, turn by turn::

    wait for the world's turn message (clock/<id>)          the tick, the others' sends
    wait for this turn's readings (sensor/<id>/*) and the estimate (LOCAL_POSITION_NED,
        ATTITUDE stamped with the tick's time_boot_ms)
    replay the others' sends into the emulated channel, take what it delivers
    agent.sense / receive / plan / command                the same Agent as in-process
    SET_POSITION_TARGET_LOCAL_NED to the autopilot
    agent.outbox -> the emulated channel and the air (radio/<id>); refusals back
    reply (reply/<id>): its mode, whether it planned, the digests of its frames

The world asks it, between turns, for its observed mask (the operator's coverage
figure), its last mapping plan (the Voronoi snapshot) and, at the end, its whole state
for the result (queryables ``agent/<id>/...``).
"""

from __future__ import annotations

import json
import os
import queue
import struct
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from swarmsearch.agent import Agent
from swarmsearch.errors import FlightError
from swarmsearch.flight import safe_pickle
from swarmsearch.flight.mission import Mission
from swarmsearch.flight.radio import RadioBus, TurnRecord
from swarmsearch.flight.readings_wire import ReadingDecoder, ReadingError
from swarmsearch.flight.session import SessionOptions, Topics, declare_publisher, open_session
from swarmsearch.flight.vehicle_link import VehicleLink
from swarmsearch.vehicles.autopilot_link import time_boot_ms

__all__ = ["AgentProcessError", "fetch_mission", "run_agent"]

_READING = struct.Struct("<IH")  # tick, index of the reading in the turn


def _map_log(mission: Mission, aircraft_id: int) -> Any:
    """This aircraft's own map and plan into the mission's Rerun recording, when the
    flight records (``mission.extra["record"]``); else None."""
    record = mission.extra.get("record")
    if not record:
        return None
    from swarmsearch.viz.rerun_maps import AircraftMapLog

    return AircraftMapLog.open(
        aircraft_id,
        recording_id=record["recording_id"],
        path=None if record.get("path") is None else record["path"].format(id=aircraft_id),
        grpc=record.get("grpc"),
        ground_m=float(record.get("ground_m", 0.0)),
    )


class AgentProcessError(FlightError):
    """The agent cannot go on (no mission, a turn's data never came): one line."""


def fetch_mission(session, topics: Topics, aircraft_id: int, timeout_s: float) -> Mission:
    """Ask the world for this aircraft's mission, retrying until ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for reply in session.get(topics.mission(aircraft_id), timeout=2.0):
            ok = getattr(reply, "ok", None)
            if ok is not None:
                mission = safe_pickle.loads(bytes(ok.payload.to_bytes()))
                if not isinstance(mission, Mission):
                    raise AgentProcessError("mission: the world sent something else")
                return mission
        time.sleep(0.1)
    raise AgentProcessError(
        f"aircraft {aircraft_id}: no mission from the world within {timeout_s:g} s"
    )


class _Inbox:
    """Thread-safe buckets of samples keyed by tick, filled by Zenoh callbacks."""

    def __init__(self) -> None:
        self._cond = threading.Condition()
        self._items: dict[int, list[tuple[int, bytes]]] = {}

    def put(self, tick: int, index: int, data: bytes) -> None:
        with self._cond:
            self._items.setdefault(tick, []).append((index, data))
            self._cond.notify_all()

    def take(
        self, tick: int, count: int, timeout_s: float, give_up: Callable[[], bool] | None = None
    ) -> list[bytes] | None:
        """The ``count`` readings of ``tick``, in their order in the turn.

        Raises AgentProcessError after ``timeout_s`` wall seconds; returns ``None`` as
        soon as ``give_up()`` is true while some are still missing (real time: a newer
        turn is waiting, so these readings were lost on the way).
        """
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while len(self._items.get(tick, ())) < count:
                if give_up is not None and give_up():
                    self._items.pop(tick, None)
                    return None
                left = deadline - time.monotonic()
                if left <= 0:
                    raise AgentProcessError(
                        f"readings of tick {tick}: {len(self._items.get(tick, ()))} of "
                        f"{count} arrived"
                    )
                self._cond.wait(min(left, 0.5 if give_up is None else 0.02))
            items = sorted(self._items.pop(tick, []))
            for old in [k for k in self._items if k < tick]:  # a restarted turn's leftovers
                del self._items[old]
        return [d for _, d in items]


class AgentProcess:
    """The agent of one aircraft and its links (see the module docstring)."""

    def __init__(
        self,
        aircraft_id: int,
        options: SessionOptions,
        topics: Topics,
        *,
        signing: Any = None,
        timeout_s: float = 30.0,
    ) -> None:
        self.id = aircraft_id
        self.topics = topics
        self.timeout_s = timeout_s
        self.session = open_session(options, retry_s=timeout_s)
        self._lock = threading.Lock()  # held during a turn: queries wait for it
        self._clock: queue.Queue = queue.Queue()
        self._readings = _Inbox()
        self._decoder = ReadingDecoder()
        self._decl: list[Any] = []
        self._told = 1  # transitions reported to the world (the first is the start)
        self.turns_skipped = 0  # real time: turns it was too late for
        # Real time: turns given up with readings or the estimate still missing when a
        # newer turn was waiting (late, or dropped by a congested link).
        self.turns_incomplete = 0
        try:
            self.mission = fetch_mission(self.session, topics, aircraft_id, timeout_s)
            m = self.mission
            if m.sign and signing is None:
                raise AgentProcessError(
                    f"aircraft {aircraft_id}: the mission signs its radio: give --key FILE"
                )
            self.agent = Agent(m.config, signing=signing if m.sign else None)
            if m.belief is not None:
                self.agent.expect_moving_fugitive(m.belief)
            rng = np.random.default_rng()
            rng.bit_generator.state = m.rng_state
            self.radio = RadioBus(
                self.session,
                topics.radio,
                own_id=aircraft_id,
                n_nodes=m.n_aircraft,
                link=m.link,
                rng=rng,
                cut=m.cut,
                lossless=m.lockstep,
            )
            host, port = m.autopilot
            self.vehicle = VehicleLink(host, port, aircraft_id=aircraft_id)
            s = self.session
            self._decl += [
                s.declare_subscriber(topics.clock(aircraft_id), self._on_clock),
                s.declare_subscriber(topics.sensor(aircraft_id, "*"), self._on_reading),
                s.declare_queryable(topics.agent(aircraft_id, "*"), self._on_query),
                s.declare_subscriber(topics.control, self._on_control),
            ]
            self._reply = declare_publisher(s, topics.reply(aircraft_id), lossless=True)
            self.map_log = _map_log(m, aircraft_id)
        except BaseException:
            self.close()
            raise

    # -- callbacks (Zenoh threads) ---------------------------------------------------
    def _on_clock(self, sample) -> None:
        self._clock.put(json.loads(bytes(sample.payload.to_bytes())))

    def _on_control(self, sample) -> None:
        msg = json.loads(bytes(sample.payload.to_bytes()))
        if msg.get("stop"):
            self._clock.put({"stop": True})

    def _on_reading(self, sample) -> None:
        att = sample.attachment
        if att is None or len(att.to_bytes()) != _READING.size:
            return  # not from the world: a sensor speaks only through it
        tick, index = _READING.unpack(bytes(att.to_bytes()))
        self._readings.put(tick, index, bytes(sample.payload.to_bytes()))

    def _on_query(self, query) -> None:
        what = str(query.key_expr).rsplit("/", 1)[-1]
        with self._lock:
            a = self.agent
            if what == "observed":
                mask = a.observed_area()
                payload = struct.pack("<II", *mask.shape) + np.packbits(mask).tobytes()
            elif what == "plan":
                est = None if a.estimate is None else a.estimate.position[:2].copy()
                payload = safe_pickle.dumps((a.mode, a.last_plan, est))
            elif what == "final":
                node = self.radio.model.counters[self.id]
                turns = {"skipped": self.turns_skipped, "incomplete": self.turns_incomplete}
                payload = safe_pickle.dumps(
                    {"agent": a, "counters": node, "pid": os.getpid(), "turns": turns}
                )
            else:
                return
        query.reply(query.key_expr, payload)

    # -- the turn ----------------------------------------------------------------------
    def hello(self) -> None:
        """Tell the world this agent is ready for its first turn."""
        self._reply.put(json.dumps({"hello": True, "pid": os.getpid()}).encode())

    def turn(self, msg: dict[str, Any]) -> None:
        tick, t = int(msg["tick"]), float(msg["t"])
        to = self.timeout_s
        lockstep = self.mission.lockstep
        if not lockstep:
            # Real time: a late agent is late. Only the newest turn waiting is flown;
            # the readings of the turns it skipped are lost, as a busy computer's are.
            while True:
                try:
                    newer = self._clock.get_nowait()
                except queue.Empty:
                    break
                if newer.get("stop") or newer.get("flush"):
                    self._clock.put(newer)
                    break
                msg, tick, t = newer, int(newer["tick"]), float(newer["t"])
                self.turns_skipped += 1
        # Real time: what was lost on the way (a sample dropped by a congested link, a
        # datagram by a full socket) loses its turn, not the flight: once a newer turn
        # is waiting, this one is given up. Lockstep loses nothing, so it waits.
        give_up = None if lockstep else (lambda: not self._clock.empty())
        raw = self._readings.take(tick, int(msg["readings"]), to, give_up)
        if raw is None:
            self.turns_incomplete += 1
            return
        try:
            readings = [self._decoder.decode(r) for r in raw]
        except ReadingError as exc:
            raise AgentProcessError(f"aircraft {self.id}, tick {tick}: {exc}") from None
        estimate = self._estimate(tick, t, give_up)
        if estimate is None:
            self.turns_incomplete += 1
            return
        positions = msg.get("positions")
        pos = None if positions is None else np.array(positions, dtype=np.float64)
        with self._lock:
            if lockstep:
                records = [TurnRecord.from_json(r) for r in msg["turns"]]
                self.radio.replay(records, timeout_s=to)
            else:
                self.radio.catch_up(t, self.mission.dt_s, pos)
            frames = self.radio.deliver(t)
            a = self.agent
            a.sense(t, estimate, *readings)
            a.receive(t, frames)
            planned = a.plan(t)
            if planned and self.map_log is not None:  # reads the agent, changes nothing
                self.map_log.plan(t, a, float(estimate.position[2]))
            self.vehicle.send_setpoint(a.command(t), t)
            refused, digests = self.radio.send(t, tick, a.outbox(t), pos)
            a.refused(refused)
            mode = a.mode
            new = a.transitions[self._told :]
            self._told = len(a.transitions)
        reply = {
            "tick": tick,
            "planned": bool(planned),
            "mode": mode.value,
            "digests": digests,
            # Its mode changes, so the world knows its history even if it dies.
            "transitions": [
                [tr.t, None if tr.source is None else tr.source.value, tr.target.value, tr.reason]
                for tr in new
            ],
        }
        self._reply.put(json.dumps(reply).encode())

    def _estimate(self, tick: int, t: float, give_up: Callable[[], bool] | None) -> Any:
        """The autopilot's estimate stamped with this turn's time, or ``None`` if it was
        given up (see :meth:`turn`); AgentProcessError after the timeout."""
        stamp, to = time_boot_ms(t), self.timeout_s
        if give_up is None:
            estimate = self.vehicle.wait_estimate(stamp, to)
        else:
            deadline = time.monotonic() + to
            while (estimate := self.vehicle.wait_estimate(stamp, 0.02)) is None:
                if give_up():
                    return None
                if time.monotonic() > deadline:
                    break
        if estimate is None:
            raise AgentProcessError(f"tick {tick}: no estimate from the autopilot within {to:g} s")
        return estimate

    def flush(self, msg: dict[str, Any]) -> None:
        """The flight is over: replay the others' last sends (the channel's counters
        then equal the in-process network's) and say so."""
        with self._lock:
            self.radio.replay([TurnRecord.from_json(r) for r in msg["turns"]],
                              timeout_s=self.timeout_s)  # fmt: skip
        self._reply.put(json.dumps({"flushed": True}).encode())

    def run(self) -> None:
        """Turns until the world says stop (or stops talking)."""
        self.hello()
        # The first turn waits for the whole team to start (see Coordinator.wait_hello).
        first = self.timeout_s + 10.0 * self.mission.n_aircraft
        while True:
            deadline = time.monotonic() + first
            first = self.timeout_s
            while True:
                try:
                    msg = self._clock.get(timeout=0.5)
                    break
                except queue.Empty:
                    # A companion computer keeps its link alive while it waits (the
                    # world may be slow: starting another aircraft's process).
                    self.vehicle.send_heartbeat()
                    if time.monotonic() > deadline:
                        raise AgentProcessError(
                            f"aircraft {self.id}: no turn from the world within "
                            f"{self.timeout_s:g} s"
                        ) from None
            if msg.get("stop"):
                return
            if msg.get("flush"):
                self.flush(msg)
            else:
                self.turn(msg)

    def close(self) -> None:
        log = getattr(self, "map_log", None)
        if log is not None:
            log.close()
            self.map_log = None
        for d in self._decl:
            try:
                d.undeclare()
            except Exception:
                pass
        for name in ("radio", "vehicle"):
            obj = getattr(self, name, None)
            if obj is not None:
                obj.close()
        self.session.close()


def run_agent(
    aircraft_id: int,
    options: SessionOptions,
    topics: Topics,
    *,
    signing: Any = None,
    timeout_s: float = 30.0,
) -> int:
    """The agent process's main: 0 when the world ended the flight."""
    proc = AgentProcess(aircraft_id, options, topics, signing=signing, timeout_s=timeout_s)
    try:
        proc.run()
    finally:
        proc.close()
    return 0
