"""The one way to build a run: :func:`build_simulation` turns a :class:`RunSpec` into a
ready :class:`~swarmsearch.sim.simulation.Simulation`.

The command line, the sweep, the benchmarks and the tests all come through here, so a
spec means the same mission wherever it is flown. The build path:

1. the truth: the scenario loaded and rasterised (:func:`load_world`, cached per
   process), then the spec's team size, sensors and fugitive applied to it;
2. the parameter records: the simulation settings, the vehicle at the spec's speed
   (checked against the airframe's limit), the laser, the camera, the navigation
   error and the network, each with its dotted overrides, each validated by its
   dataclass;
3. the random streams, spawned from the seed in a fixed order (:class:`Streams`);
4. the sensors, the fugitive, the network and the team (:func:`~swarmsearch.sim.
   aircraft.make_team`), with the team's signing key when the spec signs (read from
   its key file, else a fresh one: the key decides nothing, so a run stays
   deterministic; the timestamps come from simulated time).

A mistake in the spec is an :class:`~swarmsearch.errors.InputError` naming the spec's
field or a :class:`~swarmsearch.errors.ParameterError` naming the parameter.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from swarmsearch.agent.belief import BeliefParams
from swarmsearch.comms.network import SimulatedNetwork
from swarmsearch.comms.presets import DEFAULT_PRESET, network_params
from swarmsearch.comms.signing import SigningKey
from swarmsearch.errors import InputError, ParameterError
from swarmsearch.paper import SEPARATION_M
from swarmsearch.sensors.camera import Camera, CameraParams
from swarmsearch.sensors.features import FeatureDetector
from swarmsearch.sensors.laser import LaserParams, LaserScanner
from swarmsearch.sim.aircraft import make_team
from swarmsearch.sim.fugitive import Fugitive
from swarmsearch.sim.fugitive_motion import FugitiveMotion
from swarmsearch.sim.navigation import NAVIGATION_PRESETS, NavigationEstimator
from swarmsearch.sim.overrides import group_overrides, replace_fields
from swarmsearch.sim.runspec import MAX_TEAM, RunSpec
from swarmsearch.sim.simulation import RunSetup, SimConfig, Simulation, steps_per
from swarmsearch.vehicles.rotorcraft import RotorcraftParams
from swarmsearch.world import (
    World,
    build_world,
    load_scenario,
    with_aircraft_count,
    with_fugitive,
    with_sensors,
)
from swarmsearch.world.landmarks import generate_landmarks

__all__ = ["Streams", "build_simulation", "load_world", "team_sensors"]

T = TypeVar("T")

_WORLDS: OrderedDict[tuple, World] = OrderedDict()
_WORLD_CACHE_SIZE = 8


def _world_key(scenario: str) -> tuple:
    path = Path(scenario)
    if path.is_file():  # a file: rebuilt when it changes
        st = path.stat()
        return ("file", str(path.resolve()), st.st_mtime_ns, st.st_size)
    return ("name", scenario)


def load_world(scenario: str) -> World:
    """The truth of a scenario (built-in name or file path), built once per process.

    Rasterising a town takes a noticeable part of a short run, and a sweep flies the
    same town hundreds of times in one worker; a file is built again when its
    modification time or size changes. The :class:`World` is read-only.
    """
    key = _world_key(scenario)
    world = _WORLDS.get(key)
    if world is None:
        world = build_world(load_scenario(scenario))
        _WORLDS[key] = world
        while len(_WORLDS) > _WORLD_CACHE_SIZE:
            _WORLDS.popitem(last=False)
    else:
        _WORLDS.move_to_end(key)
    return world


def _as_input_error(field: str, fn: Callable[[], T]) -> T:
    """``fn()``, with an error about the spec's own ``field`` re-raised naming it.

    A scenario helper refuses the team size, the sensors or the fugitive with a
    ``ParameterError`` whose message starts with the field's name ("fugitive: ..."):
    that is the spec's field, an :class:`InputError` (the CLI shows it as the option).
    A parameter record's refusal ("SearchParams.standoff_m: ...") stays what it is,
    and any other exception is a bug and surfaces as one.
    """
    try:
        return fn()
    except ParameterError as exc:
        head, sep, rest = str(exc).partition(": ")
        if sep and head.replace(" ", "_") in (field, "aircraft_count"):
            raise InputError("", field, rest) from None
        raise


@dataclass(frozen=True)
class Streams:
    """The run's random streams, spawned from its seed in a fixed order.

    ``SeedSequence(seed).spawn(n + 3)``: one child per aircraft's laser, then the
    fugitive, the network and the cameras (the cameras' child spawns the landmarks,
    the detector, then one per aircraft); then child ``n + 3`` spawns one navigation
    stream per aircraft; child ``n + 4`` is the moving fugitive's (``--fugitive-moves``:
    when he decides to run and where to). Children of a ``SeedSequence`` do not depend
    on how many are spawned, so each addition left the earlier streams unchanged, draw
    for draw.
    """

    laser: tuple[np.random.Generator, ...]
    fugitive: np.random.Generator
    network: np.random.Generator
    cameras: tuple[np.random.SeedSequence, ...] | None
    navigation: tuple[np.random.SeedSequence, ...]
    motion: np.random.SeedSequence | None = None

    @classmethod
    def spawn(cls, seed: int, n: int, *, cameras: bool) -> Streams:
        root = np.random.SeedSequence(seed)
        seeds = root.spawn(n + 3)
        return cls(
            laser=tuple(np.random.default_rng(s) for s in seeds[:n]),
            fugitive=np.random.default_rng(seeds[n]),
            network=np.random.default_rng(seeds[n + 1]),
            cameras=tuple(seeds[n + 2].spawn(n + 2)) if cameras else None,
            navigation=tuple(root.spawn(1)[0].spawn(n)),
            motion=root.spawn(1)[0],
        )


def _scenario_for(spec: RunSpec, world: World) -> World:
    scenario = world.scenario
    if spec.aircraft is not None:
        scenario = _as_input_error("aircraft", lambda: with_aircraft_count(scenario, spec.aircraft))
    if spec.sensors is not None:
        s0 = scenario
        scenario = _as_input_error("sensors", lambda: with_sensors(s0, list(spec.sensors)))
    if spec.fugitive is not None:
        s1 = scenario
        where = spec.fugitive
        if isinstance(where, str) and where.strip().isdigit():
            where = int(where.strip())
        scenario = _as_input_error("fugitive", lambda: with_fugitive(s1, where))
    motion = {
        k: v
        for k, v in (
            ("speed_mps", spec.fugitive_speed_mps),
            ("move_rate_per_s", spec.fugitive_rate_per_s),
        )
        if v is not None
    }
    if motion:  # a moving fugitive's speed or rate, in place of the scenario's
        s2 = scenario
        fugitive = _as_input_error("fugitive", lambda: replace(s2.fugitive, **motion))
        scenario = replace(scenario, fugitive=fugitive)
    return replace(world, scenario=scenario)


def team_sensors(spec: RunSpec) -> list[str]:
    """The sensor kind each aircraft of ``spec``'s team carries (``"laser"``,
    ``"camera"`` or ``"laser+camera"``), as :func:`build_simulation` will fit them,
    without building the run (for a warm-up that compiles only their kernels).

    Raises
    ------
    InputError
        The spec's team size or sensors do not fit its scenario, one line.
    """
    world = _scenario_for(spec, load_world(spec.scenario))
    return [a.sensor for a in world.scenario.aircraft]


def build_simulation(spec: RunSpec, *, world: World | None = None) -> Simulation:
    """The :class:`Simulation` of ``spec``, wired and ready to :meth:`~Simulation.run`.

    Parameters
    ----------
    spec : RunSpec
        The mission.
    world : World, optional
        A truth already built (e.g. from a scenario made in code); default: the
        spec's scenario through :func:`load_world`.

    Raises
    ------
    InputError, ParameterError
        A value the spec names is impossible, one line naming it.
    """
    base = world if world is not None else load_world(spec.scenario)
    world = _scenario_for(spec, base)
    scenario = world.scenario
    groups = _as_input_error("overrides", lambda: group_overrides(spec.override_map))

    def record(obj: T, where: str) -> T:
        return _as_input_error(where, lambda: replace_fields(obj, groups.get(where, {}),
                                                             where=where))  # fmt: skip

    config = record(
        SimConfig(
            max_time_s=spec.max_time_s, fugitive_emerges=spec.fugitive_emerges, until=spec.until
        ),
        "sim",
    )
    # The spec's speed first, then the dotted overrides (a "vehicle.max_speed_mps"
    # override wins over the speed, as a later key wins everywhere).
    speed = spec.speed_mps
    vehicle_keys = dict(groups.get("vehicle", {}))
    own_speed = {k: vehicle_keys.pop(k) for k in ("max_speed_mps",) if k in vehicle_keys}
    airframe = _as_input_error(
        "vehicle", lambda: replace_fields(RotorcraftParams(), vehicle_keys, where="vehicle")
    )
    vehicle = _as_input_error("speed", lambda: airframe.with_speed(speed))
    vehicle = _as_input_error(
        "vehicle", lambda: replace_fields(vehicle, own_speed, where="vehicle")
    )
    laser_params = record(LaserParams(), "laser")
    camera_params = record(CameraParams(), "camera")
    navigation = record(NAVIGATION_PRESETS[spec.nav], "navigation")
    table = dict(scenario.network)
    if spec.network is not None:
        table["preset"] = spec.network
    link = _as_input_error(
        "network",
        lambda: network_params(
            table, loss=spec.loss, latency=spec.latency_s, bandwidth=spec.bandwidth_bps
        ),
    )

    n = len(scenario.aircraft)
    if n > MAX_TEAM:  # a scenario file listing more aircraft than ids (RunSpec checks its own)
        raise InputError("", "aircraft", f"expected at most {MAX_TEAM} aircraft (MAVLink "
                         f"system ids 1-{MAX_TEAM}), got {n} in the scenario")  # fmt: skip
    kinds = [tuple(a.sensor.split("+")) for a in scenario.aircraft]
    any_camera = any("camera" in k for k in kinds)
    streams = Streams.spawn(spec.seed, n, cameras=any_camera)
    network = SimulatedNetwork(link, n, streams.network)
    fugitive = Fugitive(world, streams.fugitive, emerges=config.fugitive_emerges)
    if spec.fugitive_moves:
        fugitive.motion = FugitiveMotion(
            fugitive,
            np.random.default_rng(streams.motion),
            sensor_range_m=laser_params.max_range_m,
        )

    scanner = LaserScanner(laser_params)
    scan_every = steps_per(1.0 / laser_params.scan_rate_hz, config.dt_s, "laser scan")
    camera = Camera(camera_params)
    sensors: dict[str, Any] = {"laser": scanner}
    camera_rngs: list[np.random.Generator | None] = [None] * n
    landmarks = None
    if streams.cameras is not None:
        # One set of physical landmarks on the truth surfaces and one detector (the
        # landmarks' appearance is the scene's), a detection stream per camera aircraft.
        cam = streams.cameras
        landmarks = generate_landmarks(world, rng=np.random.default_rng(cam[0]))
        sensors["camera"] = FeatureDetector(
            landmarks.positions, camera, rng=np.random.default_rng(cam[1])
        )
        for i, k in enumerate(kinds):
            if "camera" in k:
                camera_rngs[i] = np.random.default_rng(cam[2 + i])
    navigators = [
        NavigationEstimator(navigation, np.random.default_rng(s)) for s in streams.navigation
    ]
    key = None
    if spec.sign:
        key = SigningKey.load(spec.key_file) if spec.key_file else SigningKey.generate()
    # (an agent block's override is checked by its dataclass as the team is made)
    team = _as_input_error("overrides", lambda: make_team(
        world,
        kinds=kinds,
        sensors=sensors,
        rngs={"laser": streams.laser, "camera": camera_rngs},
        navigators=navigators,
        speed_mps=speed,
        strategy=spec.strategy,
        overrides=groups,
        scan_every=scan_every,
        frame_period_s=camera_params.frame_period_s,
        signing_key=key,
        search_rule=spec.search,
        search_while_mapping=spec.search_while_mapping,
    ))  # fmt: skip
    setup = RunSetup(
        spec=spec,
        config=config,
        vehicle=vehicle,
        laser=laser_params,
        camera=camera_params,
        navigation=navigation,
        landmarks=landmarks,
        separation_m=team[0].agent.config.separation_m if team else SEPARATION_M,
        network_preset=table.get("preset", DEFAULT_PRESET),
        signing_key=key,
    )
    if spec.fugitive_moves:
        # The team's belief over where he can be: the scenario's rate is the mission's
        # assumption about him, as the surrender radius is (docs/fugitive.md).
        belief = BeliefParams(move_rate_per_s=scenario.fugitive.move_rate_per_s)
        for aircraft in team:
            aircraft.agent.expect_moving_fugitive(belief)
    return Simulation(world, team, network=network, fugitive=fugitive, setup=setup)
