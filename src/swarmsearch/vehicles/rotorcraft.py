"""Point-mass dynamics of a GTMax (Yamaha RMAX) under its trajectory-following controller.

The paper's aircraft fly under an adaptive neural-network trajectory-following
controller (Johnson et al. 2013, "GTMax"); the mapping and search study only sees
what that closed loop does with a velocity / altitude / heading command. This module
models that closed loop at the level the study needs:

* horizontal velocity follows the command with a first-order lag, the acceleration
  capped at the paper's 5 ft/s^2 (Table 1) and the speed at the commanded search speed;
* altitude is held by a rate-limited P loop that climbs faster than it descends (the
  "high-performance climb" used for obstacle clearance, Ref. 14 of the paper);
* the heading follows the commanded yaw in hover but the flight direction (course) in
  forward flight, with a limited yaw rate;
* roll and pitch are those that tilt the rotor thrust toward the applied acceleration,
  lagged first-order.

The heading rule is what makes pointing a body-fixed sensor (the nose-mounted laser of
the paper's Fig. 9) harder at speed: above ``forward_flight_speed_mps`` the aircraft
cannot look where it likes, only where it goes, and each acceleration tilts the sensor
by up to ``atan(a / g)``. The paper reports this loss of pointing authority at high
search speeds (Fig. 11 discussion).

Everything here is deterministic and runs on Python floats (one step is a few
microseconds), since the simulator calls it at 25 Hz for every aircraft
(``SimConfig.dt_s`` = 0.04 s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from numpy.typing import ArrayLike

from swarmsearch import paper
from swarmsearch.errors import ParameterError
from swarmsearch.validate import positive
from swarmsearch.vehicles.state import Command, State

__all__ = ["RotorcraftParams", "hover_state", "step"]

_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class RotorcraftParams:
    """Closed-loop performance of one rotorcraft, SI units.

    Validated at construction: every field must be a finite positive number,
    ``max_speed_mps`` at most ``airframe_max_speed_mps``, and ``max_tilt_rad`` must lie
    below 90 deg yet allow the tilt that ``max_accel_mps2`` needs
    (``atan(max_accel / g)``); otherwise :class:`~swarmsearch.errors.ParameterError`.

    Attributes
    ----------
    max_speed_mps : float
        Horizontal speed limit, m/s: the commanded search speed. Default the paper's
        Fig. 10 speed, 20 ft/s = 6.096 m/s (``paper.DEFAULT_SPEED_MPS``; Table 1 studies
        5..30 ft/s).
    max_accel_mps2 : float
        Horizontal acceleration limit, m/s^2: 5 ft/s^2 = 1.524 m/s^2 (Table 1).
    velocity_time_constant_s : float
        Time constant of the first-order response of horizontal velocity to a velocity
        command, before the acceleration limit, s. Estimate: 1.0 s.
    climb_rate_max_mps : float
        Maximum climb rate, m/s (the "high-performance climb" the paper's obstacle
        avoidance commands). Estimate: 4.0 m/s.
    descent_rate_max_mps : float
        Maximum descent rate, m/s; a helicopter descends more cautiously than it climbs
        (vortex ring state). Estimate: 1.5 m/s.
    max_vertical_accel_mps2 : float
        Vertical acceleration limit, m/s^2. Estimate: 3.0 m/s^2.
    altitude_gain_per_s : float
        Proportional gain from altitude error (m) to commanded vertical rate (m/s),
        1/s. Estimate: 1.0 /s. (Any gain is stable: a braking curve caps the rate.)
    yaw_rate_max_rad_s : float
        Heading rate limit, rad/s. Estimate: 30 deg/s (not published for the GTMax).
    attitude_time_constant_s : float
        First-order lag of roll and pitch to their targets, s. Estimate: 0.5 s.
    forward_flight_speed_mps : float
        Horizontal speed above which the heading follows the course, m/s; below half of
        it the commanded yaw is followed, with a linear blend in between. Estimate:
        3.0 m/s (about 10 ft/s). This is what makes pointing the body-fixed sensor
        harder at speed, the effect the paper reports.
    max_tilt_rad : float
        Cap on |roll| and |pitch|, rad. Default 20 deg.
    airframe_max_speed_mps : float
        The fastest the airframe flies, m/s: no search speed may exceed it. ESTIMATE:
        20 m/s (about 45 mph, 39 kt). The GTMax's own limit is not in the paper or our
        references; 45 mph is the speed cap the FAA set on the same Yamaha RMAX
        airframe's commercial flights (Section 333 exemption, May 2015), well below
        the RMAX's reported top speed, so it errs on the safe side.

    Examples
    --------
    >>> p = RotorcraftParams()
    >>> round(p.max_accel_mps2 / paper.FT_M, 6)   # 5 ft/s^2
    5.0
    >>> p.with_speed(paper.SEARCH_SPEEDS_MPS[-1]).max_speed_mps == 30 * paper.FT_M
    True
    """

    max_speed_mps: float = paper.DEFAULT_SPEED_MPS
    max_accel_mps2: float = paper.MAX_ACCEL_MPS2
    velocity_time_constant_s: float = 1.0
    climb_rate_max_mps: float = 4.0
    descent_rate_max_mps: float = 1.5
    max_vertical_accel_mps2: float = 3.0
    altitude_gain_per_s: float = 1.0
    yaw_rate_max_rad_s: float = math.radians(30.0)
    attitude_time_constant_s: float = 0.5
    forward_flight_speed_mps: float = 3.0
    max_tilt_rad: float = math.radians(20.0)
    airframe_max_speed_mps: float = 20.0

    def __post_init__(self) -> None:
        for f in fields(self):
            positive(self, f.name)
            # Plain floats keep step() on the fast scalar path.
            object.__setattr__(self, f.name, float(getattr(self, f.name)))
        if self.max_speed_mps > self.airframe_max_speed_mps:
            raise ParameterError(
                f"speed {self.max_speed_mps:g} m/s ({self.max_speed_mps / paper.FT_M:.4g} ft/s) "
                f"is above the airframe's limit, RotorcraftParams.airframe_max_speed_mps = "
                f"{self.airframe_max_speed_mps:g} m/s "
                f"({self.airframe_max_speed_mps / paper.FT_M:.4g} ft/s)"
            )
        if self.max_tilt_rad >= 0.5 * math.pi:
            raise ParameterError(
                f"RotorcraftParams.max_tilt_rad must be below pi/2 (90 deg), "
                f"got {self.max_tilt_rad}"
            )
        needed = math.atan(self.max_accel_mps2 / paper.GRAVITY_MPS2)
        if self.max_tilt_rad < needed:
            raise ParameterError(
                f"RotorcraftParams.max_tilt_rad must be at least atan(max_accel_mps2 / g) = "
                f"{needed:.4f} rad so the attitude can produce the acceleration, "
                f"got {self.max_tilt_rad}"
            )

    def with_speed(self, max_speed_mps: float) -> RotorcraftParams:
        """The same aircraft commanded to a different search speed (validated).

        >>> RotorcraftParams().with_speed(1.524).max_speed_mps
        1.524
        """
        return replace(self, max_speed_mps=max_speed_mps)


def hover_state(position: ArrayLike, yaw: float = 0.0) -> State:
    """A level, motionless aircraft at ``position`` (world ENU, m, shape (3,)) heading ``yaw``.

    >>> s = hover_state((0.0, 0.0, 22.86), yaw=1.0)
    >>> s.velocity.tolist(), s.roll, s.pitch, s.yaw, s.yaw_rate
    ([0.0, 0.0, 0.0], 0.0, 0.0, 1.0, 0.0)
    """
    return State(position=position, velocity=(0.0, 0.0, 0.0), yaw=float(yaw))


def _wrap(angle: float) -> float:
    # Scalar twin of geometry.frames.wrap_angle (same [-pi, pi) convention), kept local
    # because the generic version costs more than this whole step on a float.
    w = (angle + math.pi) % _TWO_PI - math.pi
    # A tiny negative (angle + pi) makes the modulo round up to exactly 2 pi, giving pi:
    # fold that one value back so the result really is in [-pi, pi).
    return w - _TWO_PI if w >= math.pi else w


def _stop_speed(e: float, u: float, a: float, dt: float) -> float:
    """The fastest end-of-step speed toward a target ``e`` metres away (now moving at
    ``u`` toward it) from which braking at ``a`` in steps of ``dt`` stops without passing it.

    With the trapezoidal position update, braking from ``v = A (m + rho)`` (``A = a dt``,
    ``m`` whole steps, ``0 <= rho < 1``) takes ``(v^2 - r^2) / 2a + r dt / 2`` metres
    (``r = A rho``), and this step itself covers ``(u + v) dt / 2``. Their sum is
    ``(A dt / 2) (m + 1) (m + 2 rho)``; setting it to ``e`` gives ``m`` and ``rho`` in
    closed form. Following this curve reproduces itself step after step (and ends
    exactly on the target), which is why the continuous ``sqrt(2 a e)`` is not used:
    discretised, it overshoots by up to ``a dt^2 / 8``.
    """
    room = e - 0.5 * u * dt
    if room <= 0.0:
        # Exactly on the curve's last step, round-off can leave a negative nanometre:
        # that means "stop now". Genuinely too fast: brake as hard as allowed.
        return 0.0 if room > -1e-9 else -math.inf
    a_dt = a * dt
    lam = 2.0 * room / (a_dt * dt)
    m = math.floor(0.5 * (math.sqrt(1.0 + 4.0 * lam) - 1.0))
    rho = 0.5 * (lam / (m + 1) - m)
    return a_dt * (m + min(max(rho, 0.0), 1.0))


def step(state: State, command: Command, params: RotorcraftParams, dt: float) -> State:
    """Advance one aircraft by ``dt`` seconds under ``command``; pure and deterministic.

    Parameters
    ----------
    state : State
        Current state (world ENU position m, velocity m/s; attitude rad).
    command : Command
        Desired horizontal velocity (m/s, clipped to ``params.max_speed_mps``),
        altitude (m) and, for low speed, heading (rad; ``None`` keeps the current one).
    params : RotorcraftParams
        Closed-loop performance.
    dt : float
        Time step, s, > 0. Designed for the simulator's 0.02 s; accurate and stable up
        to about 0.1 s (the horizontal and attitude lags are discretised exactly and
        the altitude loop brakes along a curve solved for the step, so none of them
        overshoots at any ``dt``).

    Returns
    -------
    State
        The state after ``dt``. ``yaw`` is wrapped to [-pi, pi); ``yaw_rate`` is the
        heading rate applied during the step (rad/s).

    Notes
    -----
    Each axis applies a constant acceleration over the step, so position is integrated
    exactly for it (``p + v dt + a dt^2 / 2``). Horizontal: the exact first-order step
    toward the commanded velocity, its change capped at ``max_accel * dt``; the new
    velocity lies on the segment from the old velocity to the (speed-clipped) command,
    so it never overshoots the command and never exceeds ``max_speed_mps`` when the old
    velocity did not. Vertical: the commanded rate is ``altitude_gain * error``, also
    capped by the braking curve ``v^2 = 2 a_max e`` (solved exactly for the discrete
    step, see ``_stop_speed``) so that the rate and acceleration limits never carry the
    aircraft past the commanded altitude, then clipped to the climb / descent limits
    and reached within the vertical acceleration limit.

    Attitude: the rotor thrust must point along ``(a_f, a_l, g)`` in the heading frame
    (forward, left, up), which with ``R = Rz Ry Rx`` (body FLU, positive pitch nose
    down) gives ``pitch = atan(a_f / g)`` and ``roll = atan(-a_l / hypot(a_f, g))``;
    the latter is ``atan(-a_l / g)`` for a pure lateral acceleration and keeps the body
    z axis exactly along the thrust when both are present. Vertical acceleration is
    left out of the tilt (it changes collective, not the disc angle, to first order).

    Examples
    --------
    Accelerating east at the 5 ft/s^2 limit pitches the nose down toward 8.8 deg:

    >>> p = RotorcraftParams(max_speed_mps=30 * paper.FT_M)
    >>> s = hover_state((0.0, 0.0, 22.86))
    >>> c = Command(velocity_xy=(30 * paper.FT_M, 0.0), altitude=22.86, yaw=0.0)
    >>> for _ in range(200):            # 4 s at 50 Hz
    ...     s = step(s, c, p, 0.02)
    >>> round(s.ground_speed, 3), round(math.degrees(s.pitch), 1)
    (6.096, 8.8)
    """
    if not (dt > 0.0 and math.isfinite(dt)):
        raise ValueError(f"dt must be a finite positive number of seconds, got {dt}")

    px, py, pz = state.position.tolist()
    vx, vy, vz = state.velocity.tolist()
    cvx, cvy = command.velocity_xy.tolist()

    # --- horizontal: first-order lag toward the speed-clipped command, accel-limited.
    vmax = params.max_speed_mps
    cmd_speed = math.hypot(cvx, cvy)
    if cmd_speed > vmax:
        scale = vmax / cmd_speed
        cvx *= scale
        cvy *= scale
    ex, ey = cvx - vx, cvy - vy
    # The exact discretisation of dv/dt = (v_cmd - v) / tau: never overshoots at any dt.
    gain = -math.expm1(-dt / params.velocity_time_constant_s)
    dvx, dvy = gain * ex, gain * ey
    dv = math.hypot(dvx, dvy)
    dv_max = params.max_accel_mps2 * dt
    if dv > dv_max:
        scale = dv_max / dv
        dvx *= scale
        dvy *= scale
    ax, ay = dvx / dt, dvy / dt
    nvx, nvy = vx + dvx, vy + dvy
    half_dt2 = 0.5 * dt * dt
    npx = px + vx * dt + ax * half_dt2
    npy = py + vy * dt + ay * half_dt2

    # --- vertical: rate-limited P loop on altitude with a braking curve, accel-limited.
    # Worked in "toward the target" terms: u is the vertical speed toward it.
    err = command.altitude - pz
    az_max = params.max_vertical_accel_mps2
    dvz_max = az_max * dt
    if err >= 0.0:
        sgn, toward_max, away_max = 1.0, params.climb_rate_max_mps, params.descent_rate_max_mps
    else:
        sgn, toward_max, away_max = -1.0, params.descent_rate_max_mps, params.climb_rate_max_mps
    e = sgn * err
    u = sgn * vz
    # Caps on the speed toward the target at the end of this step: the P law, the rate
    # limit and the discrete braking curve, so that the rate and acceleration limits
    # can never carry the aircraft past the commanded altitude.
    u_cmd = min(params.altitude_gain_per_s * e, toward_max, _stop_speed(e, u, az_max, dt))
    if u_cmd < -away_max:
        u_cmd = -away_max
    du = u_cmd - u
    if du > dvz_max:
        du = dvz_max
    elif du < -dvz_max:
        du = -dvz_max
    dvz = sgn * du
    az = dvz / dt
    nvz = vz + dvz
    npz = pz + vz * dt + az * half_dt2

    # --- heading: commanded yaw in hover, course in forward flight, rate-limited.
    yaw = state.yaw
    yaw_cmd = yaw if command.yaw is None else command.yaw
    speed = math.hypot(nvx, nvy)
    v_ff = params.forward_flight_speed_mps
    # Blend weight 0 below v_ff / 2 (hover), 1 above v_ff (forward flight).
    w = (speed - 0.5 * v_ff) / (0.5 * v_ff)
    if w <= 0.0:
        yaw_target = yaw_cmd
    else:
        course = math.atan2(nvy, nvx)
        yaw_target = yaw_cmd + min(w, 1.0) * _wrap(course - yaw_cmd)
    yaw_err = _wrap(yaw_target - yaw)  # the short way round
    r_max = params.yaw_rate_max_rad_s
    yaw_rate = yaw_err / dt
    if yaw_rate > r_max:
        yaw_rate = r_max
    elif yaw_rate < -r_max:
        yaw_rate = -r_max
    new_yaw = yaw + yaw_rate * dt
    if not -math.pi <= new_yaw < math.pi:
        # Wrap only when needed: re-wrapping an in-range angle would jitter its last bit.
        new_yaw = _wrap(new_yaw)

    # --- attitude: tilt the thrust toward the applied acceleration, lagged.
    c, s = math.cos(new_yaw), math.sin(new_yaw)
    a_fwd = c * ax + s * ay
    a_left = -s * ax + c * ay
    g = paper.GRAVITY_MPS2
    tilt = params.max_tilt_rad
    pitch_target = math.atan(a_fwd / g)
    roll_target = math.atan(-a_left / math.hypot(a_fwd, g))
    pitch_target = max(-tilt, min(tilt, pitch_target))
    roll_target = max(-tilt, min(tilt, roll_target))
    k_att = -math.expm1(-dt / params.attitude_time_constant_s)
    new_pitch = state.pitch + k_att * (pitch_target - state.pitch)
    new_roll = state.roll + k_att * (roll_target - state.roll)

    return State(
        position=(npx, npy, npz),
        velocity=(nvx, nvy, nvz),
        roll=new_roll,
        pitch=new_pitch,
        yaw=new_yaw,
        yaw_rate=yaw_rate,
    )
