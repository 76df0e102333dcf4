"""The autopilot's lost-link failsafe: hold, then land and leave the airspace.

When the agent (the companion computer) stops sending setpoints, the autopilot cannot
know whether the brain is dead or merely late. It does what PX4 and ArduPilot do on a
lost offboard / GCS link, in four phases:

``NOMINAL``
    Setpoints arrive; the autopilot follows the latest one.
``HOLD``
    No setpoint for ``link_timeout_s`` (the issue's "lost link for 1 s"): stop
    (zero horizontal velocity) and hold altitude, waiting ``hold_s`` for the link to
    come back. A setpoint arriving in this phase returns to ``NOMINAL``.
``LAND``
    Still nothing after ``hold_s``: descend at ``descent_rate_mps`` to the ground
    below. A landing is final: a setpoint arriving now is ignored, because an
    aircraft that has started to come down in front of everyone else (whose
    separation rule may already treat it as gone) must not climb back into the
    traffic on the word of a brain that vanished for seconds.
``LANDED``
    Within ``landed_height_m`` of the ground: the aircraft has left the airspace
    (the world stops flying it, the team no longer counts on it). Terminal.

:class:`Failsafe` is a pure state machine driven by the caller's clock (simulated
seconds), so lockstep runs stay deterministic; each phase change is recorded as a
:class:`FailsafeEvent` for ``result.json``.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from swarmsearch.validate import nonnegative, positive
from swarmsearch.vehicles.state import Command, State

__all__ = ["Failsafe", "FailsafeEvent", "FailsafeParams", "FailsafePhase"]

# Two times closer than this count as equal: "1 s without a setpoint" must mean 25
# ticks of 0.04 s even though 25 * 0.04 is not exactly 1.0 in binary.
_TIME_EPS_S = 1e-9


class FailsafePhase(enum.StrEnum):
    """Phase of the lost-link failsafe; the value is what ``result.json`` records."""

    NOMINAL = "nominal"
    HOLD = "hold"
    LAND = "land"
    LANDED = "landed"

    @property
    def code(self) -> int:
        """A small integer for the phase (0..3): the HEARTBEAT's ``custom_mode``."""
        return _PHASE_CODES[self]


_PHASE_CODES = {p: i for i, p in enumerate(FailsafePhase)}


@dataclass(frozen=True)
class FailsafeParams:
    """Timings and rates of the lost-link failsafe, SI units.

    Attributes
    ----------
    link_timeout_s : float
        Time without a setpoint after which the link counts as lost, s: the issue's
        1 s (PX4's counterpart is ``COM_OF_LOSS_T``, its offboard loss timeout).
    hold_s : float
        How long the aircraft hovers in ``HOLD`` before it lands, s (>= 0). 5 s: long
        enough to brake from the fastest search speed (30 ft/s = 9.1 m/s at 5 ft/s^2
        takes 6 s; from the default 20 ft/s, 4 s) so that the descent starts from a
        hover near where the link was lost, and to ride out a brain that stalled
        (a slow start, a pause of the machine) without losing the aircraft; short
        enough that a dead aircraft is out of the airspace within a minute. It is also
        the default of ArduPilot's GCS failsafe timeout (``FS_GCS_TIMEOUT``, 5 s).
    descent_rate_mps : float
        Rate of the landing descent, m/s. 1.0 m/s: below the rotorcraft's 1.5 m/s
        descent limit (so the vehicle follows the ramp, with margin) and below
        ArduPilot's default maximum descent speed (``WPNAV_SPEED_DN``, 1.5 m/s).
    landed_height_m : float
        Height above the ground below which the aircraft counts as landed, m. 0.5 m:
        the vehicle model has no ground contact, so touchdown is "close enough"; the
        landing ramp itself ends at the ground.
    """

    link_timeout_s: float = 1.0
    hold_s: float = 5.0
    descent_rate_mps: float = 1.0
    landed_height_m: float = 0.5

    def __post_init__(self) -> None:
        positive(self, "link_timeout_s", "descent_rate_mps", "landed_height_m")
        nonnegative(self, "hold_s")
        for name in ("link_timeout_s", "hold_s", "descent_rate_mps", "landed_height_m"):
            object.__setattr__(self, name, float(getattr(self, name)))


@dataclass(frozen=True)
class FailsafeEvent:
    """One phase change: when (simulated s), into which phase, and why."""

    t_s: float
    phase: FailsafePhase
    reason: str

    def as_dict(self) -> dict[str, object]:
        """The event as ``result.json`` records it: ``{"t_s", "phase", "reason"}``."""
        return {"t_s": self.t_s, "phase": self.phase.value, "reason": self.reason}


@dataclass
class Failsafe:
    """The lost-link failsafe of one aircraft's autopilot (a state machine).

    Call :meth:`update` once per tick of the vehicle's control loop with the time of
    the last setpoint received; use the command it returns.

    Parameters
    ----------
    params : FailsafeParams
        Timings and rates.

    Examples
    --------
    >>> import numpy as np
    >>> fs = Failsafe()
    >>> s = State(position=np.array([0.0, 0.0, 30.0]))
    >>> fs.update(0.5, 0.0, s, ground_z=0.0)[0].value
    'nominal'
    >>> fs.update(1.0, 0.0, s, ground_z=0.0)[0].value
    'hold'
    >>> fs.update(6.0, 0.0, s, ground_z=0.0)[0].value
    'land'
    """

    params: FailsafeParams = field(default_factory=FailsafeParams)
    phase: FailsafePhase = field(default=FailsafePhase.NOMINAL, init=False)
    events: list[FailsafeEvent] = field(default_factory=list, init=False)
    _hold_since_s: float = field(default=0.0, init=False, repr=False)
    _hold_altitude_m: float = field(default=0.0, init=False, repr=False)
    _land_since_s: float = field(default=0.0, init=False, repr=False)
    _land_from_m: float = field(default=0.0, init=False, repr=False)

    @property
    def in_failsafe(self) -> bool:
        """True once the link has been lost and not regained (any phase but NOMINAL)."""
        return self.phase is not FailsafePhase.NOMINAL

    @property
    def left_airspace(self) -> bool:
        """True once the aircraft has landed: the world stops flying it."""
        return self.phase is FailsafePhase.LANDED

    def update(
        self,
        t_s: float,
        last_setpoint_t_s: float | None,
        state: State,
        ground_z: float,
        *,
        setpoint: Command | None = None,
    ) -> tuple[FailsafePhase, Command]:
        """Advance the state machine to ``t_s``; the phase and the command to fly.

        Parameters
        ----------
        t_s : float
            Now, simulated seconds; non-decreasing from call to call.
        last_setpoint_t_s : float or None
            When the last setpoint arrived (simulated s), or ``None`` if none ever did.
            Before the first setpoint the link has not been established and cannot be
            lost: the aircraft stays ``NOMINAL`` and holds (a brain that never starts
            is the supervisor's business, not the failsafe's).
        state : State
            The vehicle's state (the autopilot's own estimate), world ENU.
        ground_z : float
            World z of the ground (or roof) below the aircraft, m.
        setpoint : Command or None, keyword-only
            The latest setpoint, flown in ``NOMINAL``; without one the aircraft holds
            where it is. In ``HOLD`` its altitude, if higher, is kept (see below).

        Returns
        -------
        phase : FailsafePhase
            The phase after this update.
        command : Command
            What the flight controller follows: the setpoint in ``NOMINAL``; in
            ``HOLD`` zero horizontal velocity at the higher of the altitude when the
            link was lost and the last setpoint's (a climb the brain asked for, e.g.
            to clear a roof, is finished; a descent is not); in ``LAND`` zero
            horizontal velocity and an altitude ramp down at ``descent_rate_mps``
            from where the descent began to ``ground_z``; in ``LANDED``, ``ground_z``.
        """
        p = self.params
        z = float(state.position[2])
        silent = None if last_setpoint_t_s is None else t_s - last_setpoint_t_s
        # Several phases can pass in one call (a caller that polls seldom): loop until
        # the phase is stable, each change an event at this t_s.
        while True:
            if self.phase is FailsafePhase.NOMINAL:
                if silent is not None and silent >= p.link_timeout_s - _TIME_EPS_S:
                    self._hold_since_s = t_s
                    self._hold_altitude_m = (
                        z if setpoint is None else max(z, float(setpoint.altitude))
                    )
                    self._enter(
                        t_s,
                        FailsafePhase.HOLD,
                        f"no setpoint for {silent:.2f} s (link lost): holding",
                    )
                    continue
            elif self.phase is FailsafePhase.HOLD:
                if silent is not None and silent < p.link_timeout_s - _TIME_EPS_S:
                    self._enter(t_s, FailsafePhase.NOMINAL, "setpoint received: link regained")
                    continue
                if t_s - self._hold_since_s >= p.hold_s - _TIME_EPS_S:
                    self._land_since_s = t_s
                    self._land_from_m = z
                    self._enter(
                        t_s,
                        FailsafePhase.LAND,
                        f"link lost for {silent:.2f} s: landing at {p.descent_rate_mps:g} m/s",
                    )
                    continue
            elif self.phase is FailsafePhase.LAND:
                if z - ground_z <= p.landed_height_m:
                    self._enter(
                        t_s,
                        FailsafePhase.LANDED,
                        f"on the ground ({z - ground_z:.2f} m above it): left the airspace",
                    )
                    continue
            break
        return self.phase, self._command(t_s, state, ground_z, setpoint)

    def _enter(self, t_s: float, phase: FailsafePhase, reason: str) -> None:
        self.phase = phase
        self.events.append(FailsafeEvent(float(t_s), phase, reason))

    def _command(
        self, t_s: float, state: State, ground_z: float, setpoint: Command | None
    ) -> Command:
        stop = np.zeros(2)
        if self.phase is FailsafePhase.NOMINAL:
            if setpoint is not None:
                return setpoint
            return Command(velocity_xy=stop, altitude=float(state.position[2]))
        if self.phase is FailsafePhase.HOLD:
            return Command(velocity_xy=stop, altitude=self._hold_altitude_m)
        if self.phase is FailsafePhase.LAND:
            # A ramp in time, not "current altitude minus a step": the descent rate then
            # does not depend on the vehicle's altitude gain.
            ramp = self._land_from_m - self.params.descent_rate_mps * (t_s - self._land_since_s)
            return Command(velocity_xy=stop, altitude=max(float(ground_z), ramp))
        return Command(velocity_xy=stop, altitude=float(ground_z))

    def events_as_dicts(self) -> list[dict[str, object]]:
        """Every phase change so far, oldest first, as ``result.json`` records them."""
        return [e.as_dict() for e in self.events]
