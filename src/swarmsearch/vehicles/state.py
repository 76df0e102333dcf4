"""The rotorcraft's state and the command its flight controller follows.

Both are plain frozen records; :func:`swarmsearch.vehicles.rotorcraft.step` maps
``(State, Command, dt)`` to a new ``State``. The navigation estimate an agent
receives has the same type as the state (what a DGPS/INS filter reports).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsearch.geometry.frames import rotation_world_body


@dataclass(frozen=True)
class State:
    """Rigid-body state of one aircraft.

    Attributes
    ----------
    position : ndarray of shape (3,)
        World ENU position, metres.
    velocity : ndarray of shape (3,)
        World ENU velocity, m/s.
    roll, pitch, yaw : float
        Attitude, radians, body FLU, R_world_body = Rz(yaw) Ry(pitch) Rx(roll);
        positive pitch is nose down; yaw counterclockwise from east.
    yaw_rate : float
        Heading rate, rad/s.
    """

    position: NDArray[np.float64]
    velocity: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0
    yaw_rate: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _frozen_vector(self.position, 3))
        object.__setattr__(self, "velocity", _frozen_vector(self.velocity, 3))

    @property
    def R_world_body(self) -> NDArray[np.float64]:
        """Rotation body -> world, shape (3, 3)."""
        return rotation_world_body(self.roll, self.pitch, self.yaw)

    @property
    def ground_speed(self) -> float:
        """Horizontal speed, m/s."""
        return float(np.hypot(self.velocity[0], self.velocity[1]))


@dataclass(frozen=True)
class Command:
    """What the guidance asks of the flight controller.

    Attributes
    ----------
    velocity_xy : ndarray of shape (2,)
        Desired horizontal world velocity, m/s (the vehicle clips it to its speed limit).
    altitude : float
        Desired altitude (world z), metres; the vehicle holds it within its climb and
        descent rate limits.
    yaw : float or None
        Desired heading, radians, used at low speed; in forward flight the heading
        follows the flight direction regardless. ``None`` keeps the current heading.
    """

    velocity_xy: NDArray[np.float64]
    altitude: float
    yaw: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "velocity_xy", _frozen_vector(self.velocity_xy, 2))


def _frozen_vector(values: ArrayLike, n: int) -> NDArray[np.float64]:
    """A read-only float64 copy of ``values`` as shape (n,) (ValueError if not n values).

    Every State and Command makes two or three of these, several times an aircraft and
    tick: the reshape is skipped when the copy already has the shape.
    """
    a = np.array(values, dtype=np.float64)
    if a.shape != (n,):
        a = a.reshape(n)
    a.setflags(write=False)
    return a
