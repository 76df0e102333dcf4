"""The agent's side of the vehicle link: a companion computer talking to its autopilot.

:class:`VehicleLink` is what runs on the aircraft's onboard computer in the agent
process: it connects to the aircraft's :class:`~swarmsearch.flight.autopilot.AutopilotEndpoint`
(or to a real PX4 / ArduPilot SITL, see ``docs/autopilot.md``) over UDP and

- announces itself with HEARTBEAT as ``MAV_TYPE_ONBOARD_CONTROLLER`` /
  ``MAV_AUTOPILOT_INVALID``, with the *vehicle's* system id and component
  ``MAV_COMP_ID_ONBOARD_COMPUTER`` (191): a companion computer is a component of the
  vehicle it sits on, so MAVLink routing and ground stations group it with its
  autopilot, and aircraft ids need only one system id each. It sends one when it
  opens and then one every ``keepalive_s`` of wall time, also while it blocks in a
  wait, so that the autopilot keeps it as a peer however slow a lockstep tick is;
- reads the navigation estimate: LOCAL_POSITION_NED and ATTITUDE with the same
  ``time_boot_ms`` make one :class:`~swarmsearch.vehicles.state.State` (world ENU,
  :func:`~swarmsearch.vehicles.autopilot_link.state_from_messages`);
- sends SET_POSITION_TARGET_LOCAL_NED
  (:func:`~swarmsearch.vehicles.autopilot_link.setpoint_message`) to its autopilot;
- remembers the autopilot's last HEARTBEAT (its mode and failsafe state).

Messages from any other system id are ignored. Used from one thread.
"""

from __future__ import annotations

import collections
import socket
import time
from typing import NamedTuple

from pymavlink.dialects.v20 import common as mavlink

from swarmsearch.flight.autopilot import MavlinkUdpPort
from swarmsearch.vehicles.autopilot_link import setpoint_message, state_from_messages
from swarmsearch.vehicles.state import Command, State

__all__ = ["Estimate", "VehicleLink", "VehicleStatus"]

_MAX_DATAGRAM = 65535
_F = mavlink


class Estimate(NamedTuple):
    """An estimate the link received: its ``time_boot_ms`` and the state (world ENU)."""

    time_boot_ms: int
    state: State


class VehicleStatus(NamedTuple):
    """The autopilot's last HEARTBEAT: its mode, failsafe state and when it came.

    ``custom_mode`` is the failsafe phase's code for our endpoint
    (:attr:`swarmsearch.vehicles.failsafe.FailsafePhase.code`); ``heard_s`` is
    ``time.monotonic()`` (wall clock).
    """

    mav_type: int
    base_mode: int
    custom_mode: int
    system_status: int
    heard_s: float

    @property
    def armed(self) -> bool:
        """The autopilot reports itself armed."""
        return bool(self.base_mode & _F.MAV_MODE_FLAG_SAFETY_ARMED)

    @property
    def guided(self) -> bool:
        """The autopilot takes setpoints (guided / offboard)."""
        return bool(self.base_mode & _F.MAV_MODE_FLAG_GUIDED_ENABLED)


class VehicleLink(MavlinkUdpPort):
    """The onboard computer's MAVLink link to one aircraft's autopilot over UDP.

    Parameters
    ----------
    host, port : str, int
        The autopilot endpoint's address.
    aircraft_id : int
        The aircraft (0-based): the link's system id and its target are both
        ``aircraft_id + 1``.
    keepalive_s : float
        HEARTBEAT period, wall seconds (MAVLink's 1 Hz).
    history : int
        How many estimates (by ``time_boot_ms``) are kept for :meth:`wait_estimate`.
    """

    component_id = _F.MAV_COMP_ID_ONBOARD_COMPUTER
    mav_type = _F.MAV_TYPE_ONBOARD_CONTROLLER

    def __init__(
        self,
        host: str,
        port: int,
        *,
        aircraft_id: int,
        keepalive_s: float = 1.0,
        history: int = 64,
    ) -> None:
        self._open(aircraft_id, history)
        self.target_system = self.system_id
        self.target_component = _F.MAV_COMP_ID_AUTOPILOT1
        self.keepalive_s = float(keepalive_s)
        # Halves of an estimate waiting for the other half, and whole estimates, by ms.
        self._lpn: collections.OrderedDict[int, object] = collections.OrderedDict()
        self._att: collections.OrderedDict[int, object] = collections.OrderedDict()
        self._estimates: collections.OrderedDict[int, State] = collections.OrderedDict()
        self._latest: Estimate | None = None
        self._status: VehicleStatus | None = None
        self._last_heartbeat_s = -float("inf")
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            # A connected socket: only the autopilot's datagrams come in.
            self._sock.connect((host, int(port)))
            self._sock.setblocking(False)
        except OSError:
            self._sock.close()
            raise
        self.host, self.port = host, int(port)
        self.send_heartbeat()

    @property
    def local_address(self) -> tuple[str, int]:
        """The link's own (host, port), as the autopilot sees it."""
        return self._sock.getsockname()[:2]

    # -- out ----------------------------------------------------------------------------
    def _send(self, msg: mavlink.MAVLink_message) -> bool:
        data = msg.pack(self._mav)
        self._mav.seq = (self._mav.seq + 1) % 256
        try:
            self._sock.send(data)
        except OSError:
            # ECONNREFUSED: nobody on the port (yet); UDP, so the next send may work.
            self.counters.send_errors += 1
            return False
        self.counters.datagrams_out += 1
        return True

    def send_heartbeat(self) -> bool:
        """Send the onboard computer's HEARTBEAT now; False if the OS refused it."""
        self._last_heartbeat_s = time.monotonic()
        return self._send(
            mavlink.MAVLink_heartbeat_message(
                self.mav_type, _F.MAV_AUTOPILOT_INVALID, 0, 0, _F.MAV_STATE_ACTIVE, 3
            )
        )

    def _keepalive(self) -> None:
        if time.monotonic() - self._last_heartbeat_s >= self.keepalive_s:
            self.send_heartbeat()

    def send_setpoint(self, command: Command, t_s: float) -> bool:
        """Send ``command`` (world ENU) stamped ``t_s`` as SET_POSITION_TARGET_LOCAL_NED.

        Returns False if the OS refused the datagram (counted in ``send_errors``).
        """
        self._keepalive()
        return self._send(
            setpoint_message(
                command,
                t_s,
                target_system=self.target_system,
                target_component=self.target_component,
            )
        )

    # -- in -----------------------------------------------------------------------------
    def poll(self) -> int:
        """Read every datagram waiting (never blocks); the number of messages decoded.

        Sends the HEARTBEAT first when it is due.
        """
        self._keepalive()
        return super().poll()

    def _recv(self) -> tuple[bytes, tuple[str, int]]:
        # The socket is connected: every datagram is the autopilot's.
        return self._sock.recv(_MAX_DATAGRAM), (self.host, self.port)

    def _heard(self, addr: tuple[str, int], msgs: list[mavlink.MAVLink_message]) -> None:
        self.counters.peers = 1
        self.counters.peers_seen = 1

    def _handle(self, m: mavlink.MAVLink_message) -> None:
        self.counters.messages_in += 1
        if m.get_srcSystem() != self.target_system:
            self.counters.ignored += 1
            return
        mid = m.get_msgId()
        if mid == _F.MAVLINK_MSG_ID_HEARTBEAT:
            if m.get_srcComponent() == self.target_component:
                self._status = VehicleStatus(
                    m.type, m.base_mode, m.custom_mode, m.system_status, time.monotonic()
                )
            else:
                self.counters.ignored += 1
            return
        if mid == _F.MAVLINK_MSG_ID_LOCAL_POSITION_NED:
            mine, other = self._lpn, self._att
        elif mid == _F.MAVLINK_MSG_ID_ATTITUDE:
            mine, other = self._att, self._lpn
        else:
            self.counters.ignored += 1
            return
        ms = int(m.time_boot_ms)
        half = other.pop(ms, None)
        if half is None:
            self._keep(mine, ms, m)
            return
        lpn, att = (m, half) if mid == _F.MAVLINK_MSG_ID_LOCAL_POSITION_NED else (half, m)
        state = state_from_messages(lpn, att)
        self._keep(self._estimates, ms, state)
        self._latest = Estimate(ms, state)

    def latest_estimate(self) -> Estimate | None:
        """The whole estimate received last (as of the last :meth:`poll`), or ``None``."""
        return self._latest

    def estimate_at(self, time_boot_ms: int) -> State | None:
        """The estimate stamped ``time_boot_ms`` if both its messages have arrived."""
        return self._estimates.get(int(time_boot_ms))

    @property
    def vehicle_status(self) -> VehicleStatus | None:
        """The autopilot's last HEARTBEAT, or ``None`` before the first."""
        return self._status

    def wait_estimate(self, time_boot_ms: int, timeout_s: float) -> State | None:
        """Block until the estimate stamped exactly ``time_boot_ms`` has arrived whole.

        Both LOCAL_POSITION_NED and ATTITUDE with that ``time_boot_ms``; estimates of
        other ticks are kept but do not end the wait. Heartbeats go on while it
        waits. ``None`` after ``timeout_s`` wall seconds.
        """
        return self._wait_stamped(self._estimates, time_boot_ms, timeout_s)

    def _wake_s(self, deadline: float) -> float:
        # Wake for the next heartbeat too.
        return min(deadline, self._last_heartbeat_s + self.keepalive_s)
