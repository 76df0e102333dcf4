"""The simulation loop: one owner of the tick order (RotorPy's pattern).

Each dynamics step (``SimConfig.dt_s``), for every aircraft in index order::

    state  = vehicles.step(state, command, dt)          pure dynamics
    scan   = laser.scan(truth DSM, state, t, rng)       at the scanner's rate
    agent.sense(t, link(nav.estimate(t, state)), scan)  own map update, on the estimate
    agent.receive(t, network.deliver(t, i))             frames the simulated radio delivered
    agent.plan(t)                                       FSM, <= 1 Hz inside the agent
    command = nav.command_for_vehicle(link(agent.command(t)))  guidance + climb rule
    agent.refused(network.send(t, i, agent.outbox(t), truth positions))

``link`` is the vehicle link (:mod:`swarmsearch.vehicles.autopilot_link`): the
estimate and the command cross it as MAVLink common messages would, local NED in
float32, so the agent sees exactly what it sees flying as its own process against an
autopilot endpoint (``swarmsearch fly``). Then the truth-side events: the fugitive's
surrender check (an aircraft within his surrender radius, horizontally, flushes him
out; the sighting reaches that aircraft's agent as a sensor reading on the next step)
and the recorder. Sensor and plan rates
are independent of the dynamics step; the sensor period must be a whole number of
steps (checked at construction).

The navigation estimate (:mod:`swarmsearch.sim.navigation`) is by default the true
state itself (the ``truth`` preset: the GTMax's DGPS/INS, paper, GTMax section, is
accurate to centimetres, far below the 3 m map cell); with ``navigation=`` each aircraft
gets its own stateful GPS/INS error. The agent sees only the estimate, and its flight
controller closes its loops on it (``command_for_vehicle``), so the true aircraft flies
off by the error; the sensors, the dynamics, the radio's range, the surrender check,
the recorder and the scoring stay on the truth. A sighting is placed with the finding
aircraft's estimate, as its own sensor would place it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from swarmsearch.agent import Agent, Mode
from swarmsearch.comms.network import SimulatedNetwork
from swarmsearch.comms.presets import DEFAULT_PRESET
from swarmsearch.comms.signing import SigningKey
from swarmsearch.fileio import plain_json
from swarmsearch.paper import SEPARATION_M
from swarmsearch.sensors.camera import CameraParams
from swarmsearch.sensors.dsm_bounds import surface_bounds
from swarmsearch.sensors.laser import LaserParams
from swarmsearch.sensors.readings import Sighting
from swarmsearch.sim.aircraft import Aircraft
from swarmsearch.sim.config import SimConfig, steps_per
from swarmsearch.sim.fugitive import Fugitive
from swarmsearch.sim.navigation import NavigationParams, preset_name
from swarmsearch.sim.observers import Observer
from swarmsearch.sim.recorder import Recorder
from swarmsearch.sim.result import RunResult
from swarmsearch.sim.runspec import RunSpec
from swarmsearch.sim.stop import Outcome, StopReason
from swarmsearch.vehicles.autopilot_link import roundtrip_command, roundtrip_estimate
from swarmsearch.vehicles.rotorcraft import RotorcraftParams, step
from swarmsearch.vehicles.state import Command, State
from swarmsearch.world import World
from swarmsearch.world.landmarks import Landmarks

__all__ = ["RunResult", "RunSetup", "SimConfig", "Simulation", "steps_per"]


@dataclass(frozen=True)
class RunSetup:
    """The resolved parameters of a run, as the builder made them (what the result echoes).

    Attributes
    ----------
    spec : RunSpec
        The mission as described.
    config : SimConfig
        Step, time limit, recording rate, when the fugitive emerges.
    vehicle, laser, camera, navigation : parameter records
        The airframe at the spec's speed, the scanner, the camera and the navigation
        error, overrides applied.
    landmarks : Landmarks or None
        The truth landmarks the camera aircraft see (None when nobody has a camera).
    separation_m : float
        The commanded separation the recorder measures the team against, m.
    network_preset : str
        The network preset the run's link was built from (before per-key overrides).
    signing_key : SigningKey or None
        The team's radio signing key when the run signs (``RunSpec.sign``); its repr
        never shows the bytes.
    """

    spec: RunSpec
    config: SimConfig
    vehicle: RotorcraftParams
    laser: LaserParams
    camera: CameraParams
    navigation: NavigationParams
    landmarks: Landmarks | None = None
    separation_m: float = SEPARATION_M
    network_preset: str = DEFAULT_PRESET
    signing_key: SigningKey | None = None


class Simulation:
    """A deterministic, fixed-step simulation of one mission: the one loop.

    Build one with :func:`swarmsearch.sim.build.build_simulation` from a
    :class:`~swarmsearch.sim.runspec.RunSpec`; this class only owns the tick order.

    Parameters
    ----------
    world : World
        The truth (only the simulator and the sensors read it).
    team : list of Aircraft
        The aircraft, wired (:func:`~swarmsearch.sim.aircraft.make_team`).
    network : SimulatedNetwork
        The radio between them.
    fugitive : Fugitive
        Where he hides.
    setup : RunSetup
        The resolved parameters.
    initial_states : list of State, optional
        Each aircraft's true state at t = 0; default: at rest at the scenario's starts.
    """

    def __init__(
        self,
        world: World,
        team: list[Aircraft],
        *,
        network: SimulatedNetwork,
        fugitive: Fugitive,
        setup: RunSetup,
        initial_states: list[State] | None = None,
    ) -> None:
        self.world = world
        self.team = team
        self.network = network
        # Whether the network reads positions: a range limit, and someone to hear (a
        # lone aircraft's frames reach nobody); unknown kinds get them.
        params = getattr(network, "params", None)
        self._ranged = params is None or (
            getattr(params, "range_m", 0.0) is not None and len(team) > 1
        )
        self.fugitive = fugitive
        self.setup = setup
        self.config = setup.config
        self.vehicle_params = setup.vehicle
        self.laser_params = setup.laser
        self.camera_params = setup.camera
        self.navigation_params = setup.navigation
        self.landmarks = setup.landmarks
        self.seed = setup.spec.seed
        self.speed_mps = setup.spec.speed_mps
        self.strategy = setup.spec.strategy
        self.overrides = setup.spec.override_map
        self.agents: list[Agent] = [a.agent for a in team]
        self.navigators = [a.navigator for a in team]
        self.sensors = [a.kinds for a in team]
        if initial_states is None:
            initial_states = [
                State(position=start.position, yaw=start.heading_rad)
                for start in world.scenario.aircraft
            ]
        if len(initial_states) != len(team):
            raise ValueError(f"{len(initial_states)} initial states for {len(team)} aircraft")
        self.states: list[State] = list(initial_states)
        self.commands = [Command(np.zeros(2), s.position[2], s.yaw) for s in self.states]
        self._pending: list[list[Sighting]] = [[] for _ in team]
        # The truth DSM's height pyramid, built once: the ray caster skips empty space.
        self._dsm_bounds = surface_bounds(world.dsm)
        self._record_every = max(1, round(1.0 / (self.config.record_rate_hz * self.config.dt_s)))
        n = len(team)
        self.recorder = Recorder(n, separation_m=setup.separation_m)
        self.t = 0.0
        self.step_index = 0
        # The vehicle link both ways (what crosses MAVLink common); a flight of
        # separate processes sets them to the identity: its real link does the rounding.
        self.estimate_link: Callable[[State], State] = roundtrip_estimate
        self.command_link: Callable[[Command], Command] = roundtrip_command
        # Which aircraft are still in the airspace (a flight's failsafe lands the
        # vehicle of a dead brain); None: all of them, always (in-process).
        self.airborne: list[bool] | None = None
        # Watchers of the mission (recordings, exports; :mod:`swarmsearch.sim.observers`):
        # they read, never write. The readings of the step are kept only for them.
        self.observers: list[Observer] = []
        self.step_readings: list[list] = [[] for _ in team]

    @property
    def fugitive_building(self) -> int | None:
        """The fugitive's building index (None: nobody hides)."""
        return self.fugitive.building

    @property
    def fugitive_xy(self) -> tuple[float, float] | None:
        """The fugitive's position, world ENU metres."""
        return self.fugitive.xy

    @property
    def found_by(self) -> int | None:
        """The aircraft that found him, once found."""
        return self.fugitive.found_by

    def vision_stats(self, i: int) -> dict[str, Any] | None:
        """The camera aircraft's vision figures (the vision demo's), from the truth."""
        mapper = self.agents[i].camera_mapper
        if mapper is None:
            return None
        conv = mapper.converged_points()
        st = mapper.stats()
        out: dict[str, Any] = {
            "frames": st["frames"],
            "features_initialised": st["features_initialised"],
            "features_converged": st["features_converged"],
            "outliers_rejected": st["outliers_rejected"],
            "ekf_updates": st["ekf_updates"],
            "position_error_m_median": None,
            "position_error_m_p95": None,
            "nees_mean": None,
        }
        if len(conv):
            camera = self.team[i].camera
            assert camera is not None and self.landmarks is not None
            frames = camera.landmarks
            idx = np.array([frames[f][d] for f, d in conv.source], dtype=np.int64)
            err = conv.position - self.landmarks.positions[idx]
            dist = np.linalg.norm(err, axis=1)
            nees = np.einsum(
                "ki,ki->k", err, np.linalg.solve(conv.covariance, err[..., None])[..., 0]
            )
            out["position_error_m_median"] = float(np.median(dist))
            out["position_error_m_p95"] = float(np.percentile(dist, 95))
            out["nees_mean"] = float(np.mean(nees))
        return out

    def _positions(self) -> np.ndarray:
        """Truth positions (n, 3) for the radio's range limit (the network is the sim's)."""
        return np.array([s.position for s in self.states])

    # -- the loop ------------------------------------------------------------------
    def step(self) -> None:
        """Advance one dynamics step."""
        dt = self.config.dt_s
        self.step_index += 1
        t = self.step_index * dt
        world = self.world
        planned = False
        for i, aircraft in enumerate(self.team):
            agent = aircraft.agent
            state = step(self.states[i], self.commands[i], self.vehicle_params, dt)
            self.states[i] = state
            readings: list = self._pending[i]
            self._pending[i] = []
            for slot in aircraft.slots:
                if slot.due(self.step_index, t):
                    readings.append(slot.read(world, state, t, self._dsm_bounds))
            if self.observers:
                self.step_readings[i] = readings
            nav = aircraft.navigator
            agent.sense(t, self.estimate_link(nav.estimate(t, state)), *readings)
            agent.receive(t, self.network.deliver(t, i))
            planned |= agent.plan(t)
            self.commands[i] = nav.command_for_vehicle(self.command_link(agent.command(t)))
            # Positions matter to the channel only with a range limit (an array of all
            # of them per sender and tick otherwise costs N^2 for nothing).
            where = self._positions() if self._ranged else None
            agent.refused(self.network.send(t, i, agent.outbox(t), where))
        self.t = t
        found = self.fugitive.surrender_check(t, self.states, self.agents, self.navigators)
        if found is not None:
            self._pending[found[0]].append(found[1])
        motion = self.fugitive.motion
        if motion is not None:  # --fugitive-moves: he may run; seen in the open
            for i, sighting in motion.step(t, dt, self.states, self.agents, self.navigators):
                self._pending[i].append(sighting)
        self.recorder.record_motion(self.states)
        self.recorder.record_separation(t, self.states, dt, self.airborne)
        if self.step_index % self._record_every == 0:
            self.recorder.record_states(t, self.states, self.agents)
        if planned:
            self.recorder.record_plan(t, self.agents)
        for observer in self.observers:
            observer.step(self, planned)

    def done(self) -> bool:
        """Whether every aircraft has reached a terminal mode (and, with a moving
        fugitive, the hold after his find is over: :meth:`hold_over`), or, with
        ``until = "mapped"``, whether the team has mapped (:meth:`mapped`)."""
        return self.finished() or (self.config.until == "mapped" and self.mapped())

    def finished(self) -> bool:
        """Whether the mission itself is over: every aircraft in a terminal mode and the
        fugitive's hold over (:meth:`hold_over`)."""
        return all(a.mode.terminal for a in self.agents) and self.hold_over()

    def mapped(self) -> bool:
        """Whether every aircraft has made its building list (left FIND_BLDGS) or
        reached a terminal mode: where a run with ``until = "mapped"`` stops."""
        return all(
            a.mode.terminal or any(tr.source is Mode.FIND_BLDGS for tr in a.transitions)
            for a in self.agents
        )

    def hold_over(self) -> bool:
        """Whether the fugitive lets the run end now: always for the paper's; a moving
        one only once CORRAL has kept him in sight for his hold after the find."""
        motion = self.fugitive.motion
        return motion is None or motion.hold_over(self.t)

    def run(self, progress: Callable[[float], None] | None = None) -> RunResult:
        """Run until the mission completes or the time limit; returns the result.

        ``progress`` (optional) is called with the simulated time every simulated second.
        """
        stop, wall = self.fly(progress)
        result = self.result(stop, wall)
        self.finish_observers(result)
        return result

    def finish_observers(self, result: RunResult) -> None:
        """Hand the result to every observer (the end of the mission for them)."""
        for observer in self.observers:
            observer.finish(self, result)

    def fly(self, progress: Callable[[float], None] | None = None) -> tuple[StopReason, float]:
        """The loop of :meth:`run` without the result: ``(why it stopped, wall s)``."""
        wall0 = time.perf_counter()
        max_steps = round(self.config.max_time_s / self.config.dt_s)
        per_second = max(1, round(1.0 / self.config.dt_s))
        self.recorder.record_states(0.0, self.states, self.agents)
        for observer in self.observers:
            observer.start(self)
        stop = StopReason.TIME_LIMIT
        while self.step_index < max_steps:
            self.step()
            if progress is not None and self.step_index % per_second == 0:
                progress(self.t)
            if self.done():
                # (``done`` may be the flight world's, which counts a lost brain as
                # finished: only a run told to stop once mapped stops MAPPED)
                mapped_only = self.config.until == "mapped" and not self.finished()
                stop = StopReason.MAPPED if mapped_only else StopReason.MISSION_COMPLETE
                break
        self.recorder.record_states(self.t, self.states, self.agents)
        return stop, time.perf_counter() - wall0

    def result(self, stop: StopReason, wall_s: float) -> RunResult:
        """The run's result from the agents and the recorder as they are now."""
        agents = self.agents
        # A brain lost in flight (its process killed, never restarted) has no say in
        # the team's times: the team's mapping ended when the others' did.
        kept = [a for a in agents if not getattr(a, "lost", False)] or agents
        # (an early search, ``--search-while-mapping``, leaves MAP for SEARCH and comes
        # back: mapping ends when MAP is left for anything else)
        map_ends = [
            next(
                (tr.t for tr in a.transitions
                 if tr.source is Mode.MAP and tr.target is not Mode.SEARCH),
                None,
            )
            for a in kept
        ]  # fmt: skip
        mapping_time = None if any(m is None for m in map_ends) else max(map_ends)
        observed_fraction = None
        if mapping_time is not None:
            # The team's coverage at the moment the last aircraft finished mapping.
            observed_fraction = next(
                (f for t, f in self.recorder.coverage_curve if t >= mapping_time - 1e-9), None
            )
        if stop is StopReason.MISSION_COMPLETE:
            outcome = (
                Outcome.CORRAL if any(a.mode is Mode.CORRAL for a in agents) else Outcome.LOITER
            )
            ends = [next((tr.t for tr in a.transitions if tr.target.terminal), None) for a in kept]
            mission_time = max((e for e in ends if e is not None), default=self.t)
        else:
            outcome = Outcome.MAPPED if stop is StopReason.MAPPED else Outcome.TIMEOUT
            mission_time = self.t
        return RunResult(
            world=self.world,
            seed=self.seed,
            speed_mps=self.speed_mps,
            outcome=outcome,
            stop_reason=stop,
            sim_time_s=self.t,
            wall_time_s=wall_s,
            mapping_time_s=mapping_time,
            mission_time_s=mission_time,
            observed_fraction=observed_fraction,
            recorder=self.recorder,
            agents=agents,
            config=self.config,
            strategy=self.strategy,
            overrides=self.overrides,
            laser=self.laser_params,
            vehicle=self.vehicle_params,
            network=self.network,
            sensors=["+".join(x) for x in self.sensors],
            vision=[self.vision_stats(i) for i in range(len(self.agents))],
            fugitive_building=self.fugitive.building,
            fugitive_xy=self.fugitive.xy,
            found_time_s=self.fugitive.found_time_s,
            found_by=self.fugitive.found_by,
            notes=[f"fugitive emerges: {self.config.fugitive_emerges} (see SimConfig)"]
            + (
                []
                if self.fugitive.motion is None
                else ["fugitive moves: he runs between buildings unseen (docs/fugitive.md)"]
            ),
            fugitive_motion=self._motion_dict(),
            early_searches=self._early_list(),
            navigation=self.navigation_dict(),
            spec=self.setup.spec,
        )

    def _early_list(self) -> list[list[dict[str, Any]]] | None:
        """Each agent's early searches (``--search-while-mapping``; None when off)."""
        early = [getattr(a, "early", None) for a in self.agents]
        if all(e is None for e in early):
            return None
        return [[] if e is None else [dict(x) for x in e.log] for e in early]

    def _motion_dict(self) -> dict[str, Any] | None:
        """The ``fugitive.moving`` block (None: he stays put): his running, and how many
        places each agent opened again by its belief (``reopened_places``)."""
        motion = self.fugitive.motion
        if motion is None:
            return None
        mission = [getattr(a, "mission", None) for a in self.agents]
        return {
            **motion.to_dict(),
            "reopened_places": [getattr(m, "reopens", None) for m in mission],
        }

    def navigation_dict(self) -> dict[str, Any]:
        """The ``navigation`` block: the error model and each aircraft's measured error."""
        p = self.navigation_params
        return {
            "preset": preset_name(p),
            "params": plain_json(p),
            "expected_rms_horizontal_m": p.expected_rms_horizontal_m,
            "expected_rms_vertical_m": p.expected_rms_vertical_m,
            "per_aircraft": [{"id": i, **nav.stats()} for i, nav in enumerate(self.navigators)],
        }
