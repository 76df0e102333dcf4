"""One aircraft as the simulator holds it, and the factory that wires a team.

An :class:`Aircraft` is what the loop steps for one airframe: its brain (the
:class:`~swarmsearch.agent.Agent`, which sees only the estimate and its readings),
its navigation error model, and the truth side of its devices (one
:class:`SensorSlot` per sensor, with the sensor's own random stream and schedule).
:func:`make_team` builds every aircraft of a scenario from the sensors each carries:
the agent's stand-off and swath come from that aircraft's sensor model
(:class:`~swarmsearch.sensors.base.Sensor`), so planning and the lower bounds use
one formula.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from swarmsearch.agent import Agent, AgentConfig, Mode
from swarmsearch.agent.search import EarlySearchParams
from swarmsearch.comms.signing import LinkSigning, SigningKey
from swarmsearch.paper import MAPPING_ALTITUDE_M
from swarmsearch.planning.aimpoint import AimpointParams
from swarmsearch.sensors.base import Sensor
from swarmsearch.sensors.dsm_bounds import SurfaceBounds
from swarmsearch.sim.navigation import NavigationEstimator
from swarmsearch.sim.overrides import apply_agent_overrides
from swarmsearch.vehicles.state import Command, State
from swarmsearch.world import World

__all__ = ["Aircraft", "Brain", "CameraSlot", "LaserSlot", "SensorSlot", "make_team"]


@dataclass
class SensorSlot:
    """One device on one aircraft, truth side: the model, its stream, its schedule.

    Attributes
    ----------
    sensor : Sensor
        The model (shared between aircraft carrying the same kind).
    rng : numpy.random.Generator
        This device's own stream (noise, misses).
    """

    sensor: Sensor
    rng: np.random.Generator

    def due(self, step_index: int, t: float) -> bool:
        """Whether a reading is taken at this step (index ``step_index``, time ``t`` s)."""
        raise NotImplementedError

    def read(self, world: World, state: State, t: float, bounds: SurfaceBounds) -> Any:
        """The reading the agent gets, from the true ``state`` over the truth."""
        return self.sensor.read(
            world.dsm, world.grid, state, t, self.rng, outside_height=world.ground_m, bounds=bounds
        )


@dataclass
class LaserSlot(SensorSlot):
    """The scanner: a scan every ``every`` dynamics steps (12.5 Hz at 25 Hz steps)."""

    every: int = 1

    def due(self, step_index: int, t: float) -> bool:
        return step_index % self.every == 0

    def read(self, world: World, state: State, t: float, bounds: SurfaceBounds) -> Any:
        if world.canopy is None:
            return super().read(world, state, t, bounds)
        # Porous crowns: the scanner casts against the solid surface and the crowns
        # (its own cached bounds of that surface; ``bounds`` are the full DSM's).
        return self.sensor.read(
            world.dsm,
            world.grid,
            state,
            t,
            self.rng,
            outside_height=world.ground_m,
            canopy=world.canopy,
        )


@dataclass
class CameraSlot(SensorSlot):
    """The camera: a frame at the first dynamics step at or after each nominal frame time.

    The frame rate is exact on average and the timing jitter under one step; each
    frame carries the time it was taken. The truth landmark of every detection is
    kept (``landmarks``, one array per frame) for the accuracy figures.
    """

    period_s: float = 0.05
    next_frame_s: float = 0.0
    landmarks: list[np.ndarray] = field(default_factory=list)

    def due(self, step_index: int, t: float) -> bool:
        return t >= self.next_frame_s - 1e-9

    def read(self, world: World, state: State, t: float, bounds: SurfaceBounds) -> Any:
        det = super().read(world, state, t, bounds)
        self.landmarks.append(det.landmark)  # truth, for the accuracy figures
        while self.next_frame_s <= t + 1e-9:
            self.next_frame_s += self.period_s
        return det.frame


@runtime_checkable
class Brain(Protocol):
    """What the loop asks of an aircraft's brain each dynamics step, in this order.

    :class:`~swarmsearch.agent.Agent` (the mission's FSM) is the brain of every
    mission; a study may fly another (the vision demo's oval pilot). A brain sees only
    its navigation estimate, its own readings and the frames its radio delivered.
    """

    mode: Mode
    """Its current mode (the recorder logs it; the loop ends when all are terminal)."""

    def sense(self, t: float, estimate: State, *readings: Any) -> None:
        """The navigation estimate at ``t`` (s) and this step's readings."""
        ...

    def receive(self, t: float, frames: Sequence[bytes]) -> None:
        """The radio frames delivered to it at ``t``."""
        ...

    def plan(self, t: float) -> bool:
        """Decide (at its own rate); True when it made a new mapping plan this step."""
        ...

    def command(self, t: float) -> Command:
        """The guidance command for the flight controller."""
        ...

    def outbox(self, t: float) -> list[bytes]:
        """The frames it sends now."""
        ...

    def refused(self, frames: Sequence[bytes]) -> None:
        """The frames the radio did not take (the channel was full)."""
        ...

    def observed_area(self) -> NDArray[np.bool_]:
        """Its map's observed mask over the area (the recorder's coverage)."""
        ...


@dataclass
class Aircraft:
    """One airframe in the loop.

    Attributes
    ----------
    index : int
        Its id (0-based), the order the loop steps the team in.
    kinds : tuple of str
        What it carries: ``("laser",)``, ``("camera",)`` or ``("laser", "camera")``.
    agent : Brain
        Its brain (an :class:`~swarmsearch.agent.Agent` in a mission).
    navigator : NavigationEstimator
        Its navigation error (the estimate the agent is handed).
    slots : list of SensorSlot
        Its devices, in the order their readings reach the agent within a step
        (camera frames before laser scans).
    """

    index: int
    kinds: tuple[str, ...]
    agent: Brain
    navigator: NavigationEstimator
    slots: list[SensorSlot]

    @property
    def camera(self) -> CameraSlot | None:
        """Its camera slot, if it carries one."""
        return next((s for s in self.slots if isinstance(s, CameraSlot)), None)

    @property
    def laser(self) -> LaserSlot | None:
        """Its laser slot, if it carries one."""
        return next((s for s in self.slots if isinstance(s, LaserSlot)), None)


def make_team(
    world: World,
    *,
    kinds: Sequence[tuple[str, ...]],
    sensors: dict[str, Sensor],
    rngs: dict[str, Sequence[np.random.Generator | None]],
    navigators: Sequence[NavigationEstimator],
    speed_mps: float,
    strategy: str,
    overrides: dict[str, dict[str, Any]],
    scan_every: int,
    frame_period_s: float,
    signing_key: SigningKey | None = None,
    search_rule: str = "greedy",
    search_while_mapping: bool = False,
) -> list[Aircraft]:
    """Every aircraft of ``world.scenario``, wired.

    Parameters
    ----------
    world : World
        The truth (its scenario's area, starts and ground height).
    kinds : sequence of tuple of str
        What aircraft ``i`` carries.
    sensors : dict
        The sensor model of each kind carried by anyone (``"laser"``, ``"camera"``).
    rngs : dict
        Each kind's stream per aircraft (None where the aircraft lacks the kind).
    navigators : sequence of NavigationEstimator
        Aircraft ``i``'s navigation error.
    speed_mps : float
        Commanded search speed, m/s.
    strategy : str
        Mapping strategy of every aircraft.
    overrides : dict
        Dotted overrides grouped by block (:func:`~swarmsearch.sim.overrides.group_overrides`).
    scan_every : int
        Dynamics steps per laser scan.
    frame_period_s : float
        Camera frame period, s.
    signing_key : SigningKey, optional
        The team key: every agent signs its frames and verifies what it hears (its own
        :class:`~swarmsearch.comms.signing.LinkSigning` on simulated time). None:
        unsigned.
    search_rule : str
        How every aircraft picks its next hiding place (``AgentConfig.search_rule``).
    search_while_mapping : bool
        Whether every aircraft may search while mapping (``AgentConfig.early_search``).
    """
    scenario = world.scenario
    n = len(scenario.aircraft)
    team = []
    for i in range(n):
        carried = kinds[i]
        # The aircraft views aimpoints and spaces lanes by its laser when it has one
        # (the fan reaches farther than the camera's axis), else by its camera.
        primary = sensors["laser" if "laser" in carried else "camera"]
        cfg = AgentConfig(
            aircraft_id=i,
            area_min=tuple(scenario.area_min),
            area_max=tuple(scenario.area_max),
            speed_mps=speed_mps,
            ground_reference_m=world.ground_m,
            sensors=carried,
            aimpoint=AimpointParams(view_range_m=primary.view_range_m(MAPPING_ALTITUDE_M)),
            strategy=strategy,
            search_rule=search_rule,
            early_search=EarlySearchParams(enabled=search_while_mapping),
            team_size=n,
            swath_m=primary.swath_m(MAPPING_ALTITUDE_M),
            nav_accuracy=navigators[i].accuracy,
        )
        slots: list[SensorSlot] = []
        if "camera" in carried:
            slots.append(CameraSlot(sensors["camera"], rngs["camera"][i], period_s=frame_period_s))
        if "laser" in carried:
            slots.append(LaserSlot(sensors["laser"], rngs["laser"][i], every=scan_every))
        team.append(
            Aircraft(
                index=i,
                kinds=carried,
                agent=Agent(
                    apply_agent_overrides(cfg, overrides),
                    signing=None if signing_key is None else LinkSigning.for_team(signing_key),
                ),
                navigator=navigators[i],
                slots=slots,
            )
        )
    return team
