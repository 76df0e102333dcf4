"""build_simulation: the one path from a RunSpec to a wired Simulation."""

from __future__ import annotations

import json

import pytest

from swarmsearch.cli.main import main
from swarmsearch.errors import InputError, ParameterError
from swarmsearch.experiments.sweep import run_point
from swarmsearch.sensors.camera import Camera
from swarmsearch.sensors.laser import LaserScanner
from swarmsearch.sim.aircraft import CameraSlot, LaserSlot
from swarmsearch.sim.build import Streams, build_simulation, load_world, team_sensors
from swarmsearch.sim.runspec import RunSpec


def test_the_world_is_built_once_per_scenario():
    assert load_world("tiny") is load_world("tiny")


def test_each_aircraft_gets_the_slots_of_what_it_carries():
    spec = RunSpec(scenario="tiny", aircraft=3, sensors=("laser", "camera", "laser+camera"))
    sim = build_simulation(spec)
    kinds = [[type(s) for s in a.slots] for a in sim.team]
    assert kinds == [[LaserSlot], [CameraSlot], [CameraSlot, LaserSlot]]
    assert sim.sensors == [("laser",), ("camera",), ("laser", "camera")]
    # the laser's swath spaces the lanes of a laser aircraft, the camera's of the other
    laser_swath = LaserScanner(sim.laser_params).swath_m(22.86)
    camera_swath = Camera(sim.camera_params).swath_m(22.86)
    swaths = [a.agent.config.swath_m for a in sim.team]
    assert swaths == [laser_swath, camera_swath, laser_swath]
    assert laser_swath != camera_swath


def test_the_team_sensors_are_known_before_the_run_is_built():
    mixed = RunSpec(scenario="tiny", aircraft=3, sensors=("laser", "camera", "laser+camera"))
    for spec in (mixed, RunSpec(scenario="tiny", aircraft=2), RunSpec(scenario="mckenna")):
        assert team_sensors(spec) == ["+".join(k) for k in build_simulation(spec).sensors]
    assert team_sensors(RunSpec(scenario="tiny", aircraft=2, sensors=("camera",))) == [
        "camera",
        "camera",
    ]
    with pytest.raises(InputError, match="sensors"):
        team_sensors(RunSpec(scenario="tiny", sensors=("sonar",)))


def test_streams_keep_their_order_when_cameras_are_added():
    a = Streams.spawn(3, 2, cameras=False)
    b = Streams.spawn(3, 2, cameras=True)
    assert a.cameras is None and len(b.cameras) == 4
    for x, y in zip(a.laser, b.laser, strict=True):
        assert x.random() == y.random()
    assert a.fugitive.random() == b.fugitive.random()
    assert a.network.random() == b.network.random()
    assert [s.entropy for s in a.navigation] == [s.entropy for s in b.navigation]
    assert [s.spawn_key for s in a.navigation] == [s.spawn_key for s in b.navigation]


@pytest.mark.parametrize(
    "spec, error, fragment",
    [
        (RunSpec(scenario="no-such-town"), InputError, "no-such-town"),
        (RunSpec(scenario="tiny", fugitive=9), InputError, "building index"),
        (RunSpec(scenario="tiny", network="carrier-pigeon"), InputError, "network"),
        (RunSpec(scenario="tiny", speed_mps=1000.0), ParameterError, "airframe"),
        (RunSpec(scenario="tiny", overrides={"sim.dt_s": 0.03}), ParameterError, "whole number"),
        (RunSpec(scenario="tiny", overrides={"laser.rate": 1.0}), InputError, "laser.rate"),
    ],
)
def test_mistakes_are_one_line_errors(spec, error, fragment):
    with pytest.raises(error) as info:
        build_simulation(spec)
    assert fragment in str(info.value) and "\n" not in str(info.value)


def test_a_sweep_point_flies_the_same_mission_as_the_command_line(tmp_path):
    argv = ["--scenario", "tiny", "--aircraft", "2", "--sensors", "laser,camera",
            "--speed-fts", "15", "--seed", "3", "--network", "serial-900mhz", "--loss", "0.1",
            "--max-time", "60"]  # fmt: skip
    assert main(["run", *argv, "--quiet", "--no-figures", "--out", str(tmp_path)]) == 0
    cli = json.loads((tmp_path / "result.json").read_text())
    point = {"scenario": "tiny", "aircraft": 2, "sensors": "laser,camera", "speed_fts": 15,
             "seed": 3, "network": "serial-900mhz", "loss": 0.1, "max_time": 60}  # fmt: skip
    row = run_point(point, full=True)
    assert row["error"] == ""
    swept = row["result"]
    for doc in (cli, swept):
        doc.pop("wall_time_s")
    assert swept == cli


def test_a_signed_team_shares_one_key_and_each_agent_has_its_own_signer(tmp_path):
    from swarmsearch.comms.signing import SigningKey

    sim = build_simulation(RunSpec(scenario="tiny", aircraft=3, sign=True))
    signings = [a.link.signing for a in sim.agents]
    assert all(s is not None for s in signings)
    assert all(s.key == sim.setup.signing_key for s in signings)
    assert (
        len({id(s.signer) for s in signings}) == 3 and len({id(s.verifier) for s in signings}) == 3
    )
    assert (
        build_simulation(RunSpec(scenario="tiny", sign=True)).setup.signing_key != signings[0].key
    )
    key = SigningKey.generate()
    path = key.write(tmp_path / "k")
    sim = build_simulation(RunSpec(scenario="tiny", aircraft=2, key_file=str(path)))
    assert sim.setup.signing_key == key and sim.agents[1].link.signing.key == key
    unsigned = build_simulation(RunSpec(scenario="tiny", aircraft=2))
    assert unsigned.setup.signing_key is None and unsigned.agents[0].link.signing is None
    with pytest.raises(InputError, match="nope"):
        build_simulation(RunSpec(scenario="tiny", key_file=str(tmp_path / "nope")))
