"""The world's side of the vehicle link: one aircraft's autopilot on a UDP port.

The world process plays what a SITL simulator plays, and for each aircraft that
includes the autopilot a companion computer talks to. :class:`AutopilotEndpoint` is
that autopilot's MAVLink port: MAVLink 2, common dialect, one UDP socket per aircraft,
system id ``aircraft id + 1``, component ``MAV_COMP_ID_AUTOPILOT1``, ``MAV_TYPE_HELICOPTER``.

- It talks to every *peer* heard within ``peer_timeout_s``: the agent and, at the same
  time, a ground station such as MAVProxy, as a SITL with several outputs does. A peer
  is any address a valid MAVLink message came from; nothing is routed between peers.
- Telemetry out: :meth:`AutopilotEndpoint.send_estimate` (LOCAL_POSITION_NED and
  ATTITUDE of the navigation estimate, in one datagram so that a tick's estimate
  arrives whole or not at all) and :meth:`AutopilotEndpoint.send_heartbeat`
  (HEARTBEAT telling armed / guided / failsafe, and SYSTEM_TIME with the boot clock).
- Commands in: SET_POSITION_TARGET_LOCAL_NED addressed to this system, kept by their
  ``time_boot_ms`` so that the lockstep clock can wait for one tick's answer
  (:meth:`AutopilotEndpoint.wait_setpoint`) and the real-time clock take the latest.
- Whatever arrives that is not MAVLink is counted and dropped: nothing a peer sends
  can raise here.

The message contents (frames, float32, type_mask) are
:mod:`swarmsearch.vehicles.autopilot_link`; :class:`LinkCounters` and the datagram
parser are shared with the agent's side, :mod:`swarmsearch.flight.vehicle_link`.
An endpoint is used from one thread.
"""

from __future__ import annotations

import collections
import select
import socket
import time
from dataclasses import asdict, dataclass
from typing import Any, NamedTuple, Self

from pymavlink.dialects.v20 import common as mavlink

from swarmsearch.vehicles.autopilot_link import (
    MAX_AIRCRAFT_ID,
    command_from_setpoint,
    estimate_messages,
    time_boot_ms,
)
from swarmsearch.vehicles.failsafe import FailsafePhase
from swarmsearch.vehicles.state import Command, State

__all__ = [
    "AutopilotEndpoint",
    "DatagramParser",
    "LinkCounters",
    "MavlinkUdpPort",
    "Peer",
    "Setpoint",
    "heartbeat_fields",
    "system_id_of",
]

_MAX_DATAGRAM = 65535
_F = mavlink  # the flag and enum constants


def system_id_of(aircraft_id: int) -> int:
    """MAVLink system id of aircraft ``aircraft_id`` (0-based): ``aircraft_id + 1``.

    System id 0 is MAVLink's broadcast address, hence the offset; 255 is the usual
    ground station id, so aircraft ids run 0..253.
    """
    if not (isinstance(aircraft_id, int) and 0 <= aircraft_id <= MAX_AIRCRAFT_ID):
        raise ValueError(f"aircraft id must be an int in 0..{MAX_AIRCRAFT_ID}, got {aircraft_id!r}")
    return aircraft_id + 1


@dataclass
class LinkCounters:
    """What one end of a vehicle link has seen and sent (all counts since it opened).

    Attributes
    ----------
    datagrams_in, datagrams_out : int
        UDP datagrams received and sent (one datagram per peer per send).
    messages_in : int
        MAVLink messages decoded from the datagrams received.
    bad_datagrams : int
        Datagrams that were not whole, valid MAVLink (garbage, truncated, bad CRC):
        dropped, and nothing in them used.
    ignored : int
        Valid messages this end does not act on (other types, other targets, an
        unknown message id).
    rejected : int
        Messages of the right type that cannot be used (a setpoint in another frame
        or type_mask).
    send_errors : int
        Sends the operating system refused (e.g. nobody listening yet).
    peers : int
        Peers heard within the peer timeout, now (the endpoint; 1 or 0 for the link).
    peers_seen : int
        Distinct peer addresses ever heard.
    """

    datagrams_in: int = 0
    datagrams_out: int = 0
    messages_in: int = 0
    bad_datagrams: int = 0
    ignored: int = 0
    rejected: int = 0
    send_errors: int = 0
    peers: int = 0
    peers_seen: int = 0

    def as_dict(self) -> dict[str, int]:
        """The counters as a plain dict (for ``result.json``)."""
        return asdict(self)


class DatagramParser:
    """Decode one UDP datagram into MAVLink messages, or say it was bad.

    MAVLink over UDP never splits a message across datagrams, so each datagram is
    parsed on its own: bytes left over from a bad datagram cannot corrupt the next
    one, and peers' sequence numbers do not mix.
    """

    def __init__(self) -> None:
        self._mav = mavlink.MAVLink(None)
        self._mav.robust_parsing = True

    def parse(self, data: bytes) -> list[mavlink.MAVLink_message] | None:
        """The messages of ``data``, or ``None`` if any part of it is not valid MAVLink."""
        mav = self._mav
        mav.buf = bytearray()
        mav.buf_index = 0
        mav.expected_length = mavlink.HEADER_LEN_V1 + 2
        mav.have_prefix_error = False
        try:
            msgs = mav.parse_buffer(data)
        except Exception:  # whatever a peer sends must not raise here
            return None
        if not msgs or mav.buf_len() != 0:
            return None
        if any(isinstance(m, mavlink.MAVLink_bad_data) for m in msgs):
            return None
        return msgs


class Peer(NamedTuple):
    """One address the endpoint talks to.

    ``system_id``, ``component_id`` and ``mav_type`` come from the peer's HEARTBEAT
    (``None`` until one arrived); ``heard_s`` is when it last sent anything
    (``time.monotonic()``, wall clock).
    """

    address: tuple[str, int]
    system_id: int | None
    component_id: int | None
    mav_type: int | None
    heard_s: float


class Setpoint(NamedTuple):
    """A setpoint the endpoint received: its ``time_boot_ms`` and the command (ENU)."""

    time_boot_ms: int
    command: Command


def heartbeat_fields(phase: FailsafePhase, armed: bool | None = None) -> tuple[int, int, int]:
    """``(base_mode, custom_mode, system_status)`` of the autopilot's HEARTBEAT.

    ============  =====================================  ===========  ======================
    phase         base_mode flags (+ CUSTOM_MODE_ENABLED) custom_mode  system_status
    ============  =====================================  ===========  ======================
    NOMINAL       SAFETY_ARMED, GUIDED, STABILIZE         0            MAV_STATE_ACTIVE
    HOLD          SAFETY_ARMED, GUIDED, STABILIZE         1            MAV_STATE_CRITICAL
    LAND          SAFETY_ARMED, AUTO, STABILIZE           2            MAV_STATE_EMERGENCY
    LANDED        STABILIZE (disarmed)                    3            MAV_STATE_STANDBY
    ============  =====================================  ===========  ======================

    HOLD keeps GUIDED because a setpoint still brings it back; in LAND the autopilot
    flies on its own (AUTO) and no longer takes setpoints. ``armed`` overrides the
    phase's armed flag.
    """
    flags = _F.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | _F.MAV_MODE_FLAG_STABILIZE_ENABLED
    if phase in (FailsafePhase.NOMINAL, FailsafePhase.HOLD):
        flags |= _F.MAV_MODE_FLAG_GUIDED_ENABLED
    elif phase is FailsafePhase.LAND:
        flags |= _F.MAV_MODE_FLAG_AUTO_ENABLED
    if armed is None:
        armed = phase is not FailsafePhase.LANDED
    if armed:
        flags |= _F.MAV_MODE_FLAG_SAFETY_ARMED
    status = {
        FailsafePhase.NOMINAL: _F.MAV_STATE_ACTIVE,
        FailsafePhase.HOLD: _F.MAV_STATE_CRITICAL,
        FailsafePhase.LAND: _F.MAV_STATE_EMERGENCY,
        FailsafePhase.LANDED: _F.MAV_STATE_STANDBY,
    }[phase]
    return flags, phase.code, status


class MavlinkUdpPort:
    """What both ends of the vehicle link share: one UDP socket, MAVLink 2 in and out.

    A subclass opens ``self._sock`` (non-blocking) and sets ``aircraft_id``,
    ``system_id``, ``component_id`` and ``mav_type``; :meth:`_open` sets up the
    counters, the packer, the datagram parser and the history bound. :meth:`poll`
    reads every waiting datagram through the subclass's ``_recv`` (the datagram and
    its sender), ``_heard`` (who sent it) and ``_handle`` (one decoded message).
    """

    component_id: int
    mav_type: int

    def _open(self, aircraft_id: int, history: int) -> None:
        self.aircraft_id = aircraft_id
        self.system_id = system_id_of(aircraft_id)
        self.counters = LinkCounters()
        self._mav = mavlink.MAVLink(None, srcSystem=self.system_id, srcComponent=self.component_id)
        self._parser = DatagramParser()
        self._history = max(1, int(history))

    # -- lifetime -----------------------------------------------------------------------
    def close(self) -> None:
        """Close the socket (idempotent)."""
        self._sock.close()

    @property
    def closed(self) -> bool:
        """True once :meth:`close` ran."""
        return self._sock.fileno() < 0

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def fileno(self) -> int:
        """The socket's file descriptor (for a caller's own ``select``)."""
        return self._sock.fileno()

    # -- in -----------------------------------------------------------------------------
    def poll(self) -> int:
        """Read every datagram waiting (never blocks); the number of messages decoded."""
        n = 0
        while True:
            try:
                data, addr = self._recv()
            except (BlockingIOError, InterruptedError):
                return n
            except OSError:
                # An ICMP error reported on the socket (ECONNREFUSED from an earlier
                # send to a port nobody had bound yet): not a datagram, go on.
                self.counters.send_errors += 1
                continue
            self.counters.datagrams_in += 1
            msgs = self._parser.parse(data)
            if msgs is None:
                self.counters.bad_datagrams += 1
                continue
            self._heard(addr, msgs)
            for m in msgs:
                self._handle(m)
            n += len(msgs)

    def _recv(self) -> tuple[bytes, tuple[str, int]]:
        raise NotImplementedError

    def _heard(self, addr: tuple[str, int], msgs: list[mavlink.MAVLink_message]) -> None:
        raise NotImplementedError

    def _handle(self, m: mavlink.MAVLink_message) -> None:
        raise NotImplementedError

    def _keep(self, store: collections.OrderedDict, ms: int, value: object) -> None:
        """Keep ``value`` under ``ms`` in ``store``, the oldest dropped past the history."""
        store[ms] = value
        store.move_to_end(ms)
        while len(store) > self._history:
            store.popitem(last=False)

    def _wait_stamped(
        self, store: collections.OrderedDict, time_boot_ms: int, timeout_s: float
    ) -> Any:
        """Poll until ``store`` holds ``time_boot_ms``; its value, or ``None`` after
        ``timeout_s`` wall seconds. Values of other stamps are kept but do not end it."""
        deadline = time.monotonic() + timeout_s
        while True:
            self.poll()
            value = store.get(int(time_boot_ms))
            if value is not None:
                return value
            if not self._wait_readable(deadline):
                return None

    def _wait_readable(self, deadline: float) -> bool:
        """Wait for a datagram until ``deadline`` (or :meth:`_wake_s`); False when the
        time is up."""
        now = time.monotonic()
        if now >= deadline:
            return False
        select.select([self._sock], [], [], max(0.0, self._wake_s(deadline) - now))
        return True

    def _wake_s(self, deadline: float) -> float:
        """When a wait for a datagram wakes at the latest (``time.monotonic()``)."""
        return deadline


class AutopilotEndpoint(MavlinkUdpPort):
    """One aircraft's autopilot port: MAVLink common over UDP (the world's side).

    Parameters
    ----------
    aircraft_id : int
        The aircraft (0-based); its system id is ``aircraft_id + 1``.
    host : str
        Address to bind, default loopback.
    port : int
        UDP port to bind; 0 picks a free one (read :attr:`port`).
    peer_timeout_s : float or None
        A peer silent for longer than this (wall seconds) is no longer sent to; it is
        taken back as soon as it sends again. ``None`` keeps every peer for good. The
        agent's :class:`~swarmsearch.flight.vehicle_link.VehicleLink` sends a HEARTBEAT
        every second of wall time even while it waits, so a slow lockstep tick does not
        drop it; MAVProxy does the same.
    history : int
        How many setpoints (by ``time_boot_ms``) are kept for :meth:`wait_setpoint`.

    Examples
    --------
    >>> with AutopilotEndpoint(0) as ep:
    ...     (ep.system_id, ep.port > 0, ep.peers)
    (1, True, [])
    """

    component_id = _F.MAV_COMP_ID_AUTOPILOT1
    mav_type = _F.MAV_TYPE_HELICOPTER

    def __init__(
        self,
        aircraft_id: int,
        *,
        host: str = "127.0.0.1",
        port: int = 0,
        peer_timeout_s: float | None = 5.0,
        history: int = 64,
    ) -> None:
        self._open(aircraft_id, history)
        self.peer_timeout_s = peer_timeout_s
        self._peers: dict[tuple[str, int], Peer] = {}
        self._setpoints: collections.OrderedDict[int, Command] = collections.OrderedDict()
        self._latest: Setpoint | None = None
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._sock.bind((host, port))
            self._sock.setblocking(False)
        except OSError:
            self._sock.close()
            raise
        self.host, self.port = self._sock.getsockname()[:2]

    @property
    def address(self) -> str:
        """``"host:port"`` the agent connects to."""
        return f"{self.host}:{self.port}"

    # -- peers --------------------------------------------------------------------------
    @property
    def peers(self) -> list[Peer]:
        """Peers heard within the peer timeout, in the order first heard."""
        now = time.monotonic()
        return [p for p in self._peers.values() if self._alive(p, now)]

    def _alive(self, peer: Peer, now: float) -> bool:
        return self.peer_timeout_s is None or now - peer.heard_s <= self.peer_timeout_s

    def wait_peer(self, timeout_s: float, *, mav_type: int | None = None) -> bool:
        """Block until a peer (of ``mav_type`` per its HEARTBEAT, if given) is heard.

        The world calls this before its first estimate: the endpoint sends only to
        peers it has heard. False after ``timeout_s`` (wall seconds).
        """
        deadline = time.monotonic() + timeout_s
        while True:
            self.poll()
            if any(mav_type is None or p.mav_type == mav_type for p in self.peers):
                return True
            if not self._wait_readable(deadline):
                return False

    # -- telemetry out ------------------------------------------------------------------
    def _pack(self, *msgs: mavlink.MAVLink_message) -> bytes:
        out = bytearray()
        for m in msgs:
            out += m.pack(self._mav)
            self._mav.seq = (self._mav.seq + 1) % 256
        return bytes(out)

    def _send(self, data: bytes) -> int:
        now = time.monotonic()
        sent = 0
        for peer in list(self._peers.values()):
            if not self._alive(peer, now):
                continue
            try:
                self._sock.sendto(data, peer.address)
            except OSError:
                self.counters.send_errors += 1
                continue
            self.counters.datagrams_out += 1
            sent += 1
        self.counters.peers = sum(1 for p in self._peers.values() if self._alive(p, now))
        return sent

    def send_estimate(self, state: State, t_s: float) -> int:
        """Send the navigation estimate ``state`` (world ENU) stamped ``t_s`` to every peer.

        One datagram: LOCAL_POSITION_NED then ATTITUDE, both with
        ``time_boot_ms(t_s)``. Returns the number of peers it went to.
        """
        return self._send(self._pack(*estimate_messages(state, t_s)))

    def send_heartbeat(
        self,
        t_s: float,
        *,
        phase: FailsafePhase = FailsafePhase.NOMINAL,
        armed: bool | None = None,
    ) -> int:
        """Send HEARTBEAT (mode and state from ``phase``) and SYSTEM_TIME to every peer.

        Call at 1 Hz. The HEARTBEAT's fields are :func:`heartbeat_fields`; SYSTEM_TIME
        carries ``time_boot_ms(t_s)`` (and ``time_unix_usec`` 0: the simulation has no
        UTC). Returns the number of peers it went to.
        """
        base_mode, custom_mode, status = heartbeat_fields(phase, armed)
        hb = mavlink.MAVLink_heartbeat_message(
            self.mav_type, _F.MAV_AUTOPILOT_GENERIC, base_mode, custom_mode, status, 3
        )
        st = mavlink.MAVLink_system_time_message(0, time_boot_ms(t_s))
        return self._send(self._pack(hb, st))

    # -- commands in --------------------------------------------------------------------
    def _recv(self) -> tuple[bytes, tuple[str, int]]:
        data, addr = self._sock.recvfrom(_MAX_DATAGRAM)
        return data, addr[:2]

    def _heard(self, addr: tuple[str, int], msgs: list[mavlink.MAVLink_message]) -> None:
        old = self._peers.get(addr)
        if old is None:
            self.counters.peers_seen += 1
            old = Peer(addr, None, None, None, 0.0)
        hb = next((m for m in reversed(msgs) if m.get_msgId() == _F.MAVLINK_MSG_ID_HEARTBEAT), None)
        if hb is not None:
            old = old._replace(
                system_id=hb.get_srcSystem(), component_id=hb.get_srcComponent(), mav_type=hb.type
            )
        now = time.monotonic()
        self._peers[addr] = old._replace(heard_s=now)
        self.counters.peers = sum(1 for p in self._peers.values() if self._alive(p, now))

    def _handle(self, m: mavlink.MAVLink_message) -> None:
        self.counters.messages_in += 1
        mid = m.get_msgId()
        if mid == _F.MAVLINK_MSG_ID_HEARTBEAT:
            return
        if (
            mid != _F.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED
            or m.target_system != self.system_id
        ):
            self.counters.ignored += 1
            return
        if m.target_component not in (0, self.component_id):
            self.counters.ignored += 1
            return
        try:
            command = command_from_setpoint(m)
        except ValueError:
            self.counters.rejected += 1
            return
        ms = int(m.time_boot_ms)
        self._keep(self._setpoints, ms, command)
        self._latest = Setpoint(ms, command)

    @property
    def latest_setpoint(self) -> Setpoint | None:
        """The setpoint received last (as of the last :meth:`poll`), or ``None``."""
        return self._latest

    def setpoint_at(self, time_boot_ms: int) -> Command | None:
        """The setpoint stamped ``time_boot_ms`` if it has arrived (no polling)."""
        return self._setpoints.get(int(time_boot_ms))

    def wait_setpoint(self, time_boot_ms: int, timeout_s: float) -> Command | None:
        """Block until the setpoint stamped exactly ``time_boot_ms`` arrives.

        The lockstep clock's wait for one tick's answer: setpoints of other ticks
        (an older tick's late answer) are kept but do not end the wait. ``None``
        after ``timeout_s`` wall seconds.
        """
        return self._wait_stamped(self._setpoints, time_boot_ms, timeout_s)
