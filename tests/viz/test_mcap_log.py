"""The MCAP recording: a mission in Foxglove's schemas, read back with the mcap reader.

Foxglove's schemas are protobuf; the messages are decoded here with the schema's own
FileDescriptorSet (what a viewer does) by a small wire-format reader, so the test needs
no protobuf runtime.
"""

from __future__ import annotations

import json
import math
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("foxglove")
mcap_reader = pytest.importorskip("mcap.reader")

from swarmsearch.cli.main import main  # noqa: E402
from swarmsearch.sim.build import build_simulation  # noqa: E402
from swarmsearch.sim.runspec import RunSpec  # noqa: E402
from swarmsearch.vehicles.state import State  # noqa: E402
from swarmsearch.viz.mcap_log import McapLogger, quaternion_xyzw  # noqa: E402
from swarmsearch.viz.snapshot import laser_scans  # noqa: E402

# The tiny village, two aircraft: maps, finds its buildings, corrals the fugitive at
# ~35 s (every channel has something), in a few seconds of wall time.
SPEC = RunSpec(scenario="tiny", aircraft=2, max_time_s=40.0)


# -- a protobuf reader driven by the schema's FileDescriptorSet ---------------------------
def _varint(buf: bytes, i: int) -> tuple[int, int]:
    out = shift = 0
    while True:
        b = buf[i]
        i += 1
        out |= (b & 0x7F) << shift
        shift += 7
        if not b & 0x80:
            return out, i


def _wire(buf: bytes):
    """``(field number, wire type, raw value)`` of each field of one message."""
    i = 0
    while i < len(buf):
        key, i = _varint(buf, i)
        number, kind = key >> 3, key & 7
        if kind == 0:
            value, i = _varint(buf, i)
        elif kind == 1:
            value, i = buf[i : i + 8], i + 8
        elif kind == 2:
            n, i = _varint(buf, i)
            value, i = buf[i : i + n], i + n
        elif kind == 5:
            value, i = buf[i : i + 4], i + 4
        else:
            raise ValueError(f"wire type {kind}")
        yield number, kind, value


def _descriptors(fds: bytes) -> dict[str, dict[int, tuple[str, int, int, str]]]:
    """Each message type of a FileDescriptorSet: ``{number: (name, label, type, type_name)}``."""
    out: dict[str, dict[int, tuple[str, int, int, str]]] = {}

    def message(buf: bytes, scope: str) -> None:
        name, fields, nested = "", {}, []
        for number, _, value in _wire(buf):
            if number == 1:
                name = value.decode()
            elif number == 2:
                f = {n: v for n, _, v in _wire(value)}
                fields[f[3]] = (f[1].decode(), f.get(4, 1), f[5], f.get(6, b"").decode())
            elif number == 3:
                nested.append(value)
        out[f"{scope}.{name}"] = fields
        for n in nested:
            message(n, f"{scope}.{name}")

    for number, _, file in _wire(fds):
        if number == 1:
            parts = {n: v for n, _, v in _wire(file) if n != 4}
            package = parts.get(2, b"").decode()
            for n, _, m in _wire(file):
                if n == 4:
                    message(m, "" if not package else f".{package}")
    return out


def _decode(types, type_name: str, buf: bytes) -> dict:
    """One message as a dict (proto3: a field left out is its type's zero)."""
    fields = types[type_name]
    out: dict = {}
    for number, _, raw in _wire(buf):
        if number not in fields:
            continue
        name, label, kind, sub = fields[number]
        if kind == 1:
            value = struct.unpack("<d", raw)[0]
        elif kind == 2:
            value = struct.unpack("<f", raw)[0]
        elif kind == 7:
            value = struct.unpack("<I", raw)[0]
        elif kind == 9:
            value = raw.decode()
        elif kind == 11:
            value = _decode(types, sub, raw)
        elif kind == 12:
            value = bytes(raw)
        else:  # varint kinds: ints, bools, enums
            value = raw
        if label == 3:
            out.setdefault(name, []).append(value)
        else:
            out[name] = value
    return out


def read_mcap(path: Path) -> dict:
    """Every message of the file by topic: ``(log_time ns, schema name, decoded)``."""
    by_topic: dict[str, list] = {}
    types: dict[int, dict] = {}
    with open(path, "rb") as f:
        reader = mcap_reader.make_reader(f)
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if channel.message_encoding == "json":
                msg = json.loads(message.data)
            else:
                assert schema.encoding == "protobuf"
                if schema.id not in types:
                    types[schema.id] = _descriptors(schema.data)
                msg = _decode(types[schema.id], "." + schema.name, message.data)
            by_topic.setdefault(channel.topic, []).append((message.log_time, schema.name, msg))
    return by_topic


class ScanCounter:
    """An observer that counts each aircraft's laser scans (what the logger decimates)."""

    def __init__(self, n: int) -> None:
        self.scans = [0] * n

    def start(self, sim) -> None:
        pass

    def step(self, sim, planned) -> None:
        for i, readings in enumerate(sim.step_readings):
            self.scans[i] += len(laser_scans(readings))

    def finish(self, sim, result) -> None:
        pass


class FinalNameWatch:
    """An observer that notes whether the final file ever existed during the run."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.seen = False

    def start(self, sim) -> None:
        self.seen |= self.path.exists()

    def step(self, sim, planned) -> None:
        self.seen |= self.path.exists()

    def finish(self, sim, result) -> None:
        pass


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """The mission flown with the logger (and the counters), its file read back."""
    out = tmp_path_factory.mktemp("mcap")
    path = out / "tiny.mcap"
    sim = build_simulation(SPEC)
    watch = FinalNameWatch(path)
    counter = ScanCounter(len(sim.agents))
    sim.observers += [watch, McapLogger(path), counter]
    result = sim.run()
    return {"sim": sim, "result": result, "path": path, "topics": read_mcap(path),
            "watch": watch, "scans": counter.scans}  # fmt: skip


def test_the_channels_are_foxglove_schemas(flown):
    n = len(flown["sim"].agents)
    scene = "foxglove.SceneUpdate"
    expected = {"/tf": "foxglove.FrameTransforms", "/log": "foxglove.Log",
                "/buildings": scene, "/fugitive": scene}  # fmt: skip
    for i in range(n):
        expected |= {
            f"/aircraft/{i}/pose": "foxglove.PoseInFrame",
            f"/aircraft/{i}/height_map": "foxglove.Grid",
            f"/aircraft/{i}/scan": "foxglove.PointCloud",
            f"/aircraft/{i}/mode": "swarmsearch.ModeTransition",
        }
    topics = flown["topics"]
    assert set(topics) == set(expected)
    for topic, schema in expected.items():
        assert {s for _, s, _ in topics[topic]} == {schema}, topic


def test_each_channel_has_the_messages_its_rate_gives(flown):
    sim, topics = flown["sim"], flown["topics"]
    rows = sim.recorder.rows
    t_end = sim.t
    maps = math.floor(t_end + 1e-9) + 1 + (0 if math.isclose(t_end, round(t_end)) else 1)
    for i, agent in enumerate(sim.agents):
        assert len(topics[f"/aircraft/{i}/pose"]) == sum(1 for r in rows if r[1] == i)
        assert len(topics[f"/aircraft/{i}/scan"]) == math.ceil(flown["scans"][i] / 5)
        assert len(topics[f"/aircraft/{i}/height_map"]) == maps
        modes = [m for _, _, m in topics[f"/aircraft/{i}/mode"]]
        assert [m["mode"] for m in modes] == [tr.target.value for tr in agent.transitions]
        assert [m["reason"] for m in modes] == [tr.reason for tr in agent.transitions]
    assert len(topics["/tf"]) == len(rows) // len(sim.agents)
    assert len(topics["/log"]) == sum(len(a.transitions) for a in sim.agents)
    assert flown["result"].found_by is not None
    assert len(topics["/fugitive"]) == 1
    assert 1 <= len(topics["/buildings"]) <= 5


def test_log_times_are_the_simulation_clock(flown):
    t_end_ns = round(flown["sim"].t * 1e9)
    for topic, msgs in flown["topics"].items():
        times = [t for t, _, _ in msgs]
        assert times == sorted(times), topic
        assert 0 <= times[0] and times[-1] <= t_end_ns, topic
    poses = flown["topics"]["/aircraft/0/pose"]
    assert poses[0][0] == 0 and poses[-1][0] == t_end_ns
    stamp = poses[-1][2]["timestamp"]
    assert stamp.get("seconds", 0) * 10**9 + stamp.get("nanos", 0) == t_end_ns


def _xyz(v: dict) -> np.ndarray:
    return np.array([v.get("x", 0.0), v.get("y", 0.0), v.get("z", 0.0)])


def test_poses_are_the_trajectory_rows(flown):
    sim, topics = flown["sim"], flown["topics"]
    for i in range(len(sim.agents)):
        rows = [r for r in sim.recorder.rows if r[1] == i]
        for (log_time, _, msg), row in zip(topics[f"/aircraft/{i}/pose"], rows, strict=True):
            assert log_time == round(row[0] * 1e9)
            assert msg["frame_id"] == "world"
            np.testing.assert_allclose(_xyz(msg["pose"]["position"]), row[2:5], atol=1e-3)
            q = msg["pose"]["orientation"]
            x, y, z, w = (q.get(k, 0.0) for k in "xyzw")
            yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))  # ZYX: the yaw
            assert abs(math.remainder(yaw - row[8], 2 * math.pi)) < 1e-6
    # /tf carries the same poses as world -> aircraft_N
    last = topics["/tf"][-1][2]["transforms"]
    assert [tf["child_frame_id"] for tf in last] == [f"aircraft_{i}" for i in range(len(last))]
    assert {tf["parent_frame_id"] for tf in last} == {"world"}
    for i, tf in enumerate(last):
        np.testing.assert_allclose(_xyz(tf["translation"]), sim.states[i].position, atol=1e-9)


def test_the_last_height_map_is_the_agents_map(flown):
    sim, topics = flown["sim"], flown["topics"]
    for i, agent in enumerate(sim.agents):
        grid = topics[f"/aircraft/{i}/height_map"][-1][2]
        spec = agent.height_map.grid
        rows, cols = spec.shape
        assert grid["column_count"] == cols
        assert grid["cell_size"] == {"x": spec.resolution, "y": spec.resolution}
        np.testing.assert_allclose(_xyz(grid["pose"]["position"])[:2], spec.origin)
        assert [f["name"] for f in grid["fields"]] == ["height", "observed"]
        assert grid["cell_stride"] == 5 and grid["row_stride"] == 5 * cols
        cells = np.frombuffer(grid["data"], dtype=[("height", "<f4"), ("observed", "u1")])
        cells = cells.reshape(rows, cols)  # row 0 first: the south row, as GridSpec
        np.testing.assert_array_equal(cells["height"], agent.height_map.height.astype("<f4"))
        np.testing.assert_array_equal(cells["observed"].astype(bool), agent.height_map.observed)
        assert cells["observed"].any() and np.isnan(cells["height"]).any()


def test_scans_are_world_points_near_the_ground_and_roofs(flown):
    sim, topics = flown["sim"], flown["topics"]
    top = float(np.nanmax(sim.world.dsm))
    for i in range(len(sim.agents)):
        cloud = topics[f"/aircraft/{i}/scan"][-1][2]
        assert cloud["frame_id"] == "world"
        assert [f["name"] for f in cloud["fields"]] == ["x", "y", "z"]
        pts = np.frombuffer(cloud["data"], dtype="<f4").reshape(-1, 3)
        assert len(pts) > 0 and np.isfinite(pts).all()
        assert pts[:, 2].max() < top + 1.0  # returns from surfaces, not the air


def test_buildings_and_the_fugitive_are_scene_entities(flown):
    sim, topics = flown["sim"], flown["topics"]
    entity = topics["/buildings"][-1][2]["entities"][0]
    assert entity["id"] == "buildings" and entity["frame_id"] == "world"
    held = next(a.buildings for a in sim.agents if a.buildings is not None)
    assert len(entity["cubes"]) == len(held)
    for cube, b in zip(entity["cubes"], held, strict=True):
        np.testing.assert_allclose(_xyz(cube["pose"]["position"])[:2], b.center_xy, atol=1e-6)
        size = _xyz(cube["size"])
        np.testing.assert_allclose(size, [b.length_m, b.width_m, b.height_m], atol=1e-6)
    log_time, _, update = topics["/fugitive"][0]
    sphere = update["entities"][0]["spheres"][0]
    np.testing.assert_allclose(_xyz(sphere["pose"]["position"])[:2], sim.fugitive.xy)
    assert log_time >= round(flown["result"].found_time_s * 1e9)


def test_the_file_appears_only_when_the_run_finishes(flown):
    assert not flown["watch"].seen
    assert [p.name for p in flown["path"].parent.iterdir()] == [flown["path"].name]


def test_the_logger_changes_nothing_and_writes_the_same_bytes(flown, tmp_path):
    bare = build_simulation(SPEC).run().to_dict()
    again = build_simulation(SPEC)
    again.observers.append(McapLogger(tmp_path / "again.mcap"))
    logged = again.run().to_dict()
    with_logger = flown["result"].to_dict()
    for doc in (bare, logged, with_logger):
        doc.pop("wall_time_s")
    assert with_logger == bare == logged
    assert (tmp_path / "again.mcap").read_bytes() == flown["path"].read_bytes()


def test_abort_leaves_no_file(tmp_path):
    sim = build_simulation(RunSpec(scenario="tiny", aircraft=1, max_time_s=1.0))
    logger = McapLogger(tmp_path / "x.mcap")
    logger.start(sim)
    sim.step()
    logger.step(sim, False)
    logger.abort()
    assert list(tmp_path.iterdir()) == []


def test_quaternion_is_the_states_rotation():
    rng = np.random.default_rng(0)
    for roll, pitch, yaw in rng.uniform(-math.pi / 2, math.pi / 2, size=(20, 3)):
        s = State(position=np.zeros(3), roll=roll, pitch=pitch, yaw=2 * yaw)
        x, y, z, w = quaternion_xyzw(s)
        r = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
        )
        np.testing.assert_allclose(r, s.R_world_body, atol=1e-12)


@pytest.mark.parametrize(
    ("kw", "fragment"), [({"scan_every": 0}, "scan_every"), ({"beam_every": 1.5}, "beam_every"),
                         ({"map_period_s": 0.0}, "map_period_s")],
)  # fmt: skip
def test_bad_decimation_is_refused(tmp_path, kw, fragment):
    with pytest.raises(ValueError, match=fragment):
        McapLogger(tmp_path / "x.mcap", **kw)


# -- swarmsearch export --------------------------------------------------------------------
def test_export_flies_the_run_again_into_an_mcap(tmp_path, capsys):
    run_dir, out = tmp_path / "run", tmp_path / "f.mcap"
    argv = ["run", "--aircraft", "1", "--max-time", "30", "--no-figures", "--quiet"]
    assert main([*argv, "--out", str(run_dir)]) == 0
    assert main(["export", str(run_dir), "--mcap", str(out), "--quiet"]) == 0
    assert capsys.readouterr().err == ""  # reproduced: no warning
    topics = read_mcap(out)
    assert {"/tf", "/aircraft/0/pose", "/aircraft/0/height_map"} <= set(topics)
    csv = np.loadtxt(run_dir / "trajectory.csv", delimiter=",", skiprows=1, usecols=(0, 2, 3, 4))
    poses = topics["/aircraft/0/pose"]
    assert len(poses) == len(csv)
    np.testing.assert_allclose(_xyz(poses[-1][2]["pose"]["position"]), csv[-1, 1:], atol=1e-3)

    # A result the replay does not reproduce: the file is still written, with a warning.
    doc = json.loads((run_dir / "result.json").read_text())
    doc["mission_time_s"] += 5.0
    (run_dir / "result.json").write_text(json.dumps(doc))
    out.unlink()
    assert main(["export", str(run_dir), "--mcap", str(out), "--quiet"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not reproduced" in err[0] and "mission_time_s" in err[0]
    assert out.stat().st_size > 0


def _bad_dir(tmp_path: Path, content: str | None) -> Path:
    d = tmp_path / "bad"
    d.mkdir()
    if content is not None:
        (d / "result.json").write_text(content)
    return d


@pytest.mark.parametrize(
    ("content", "fragment"),
    [
        ("missing-dir", "no such folder"),
        (None, "result.json: not found"),
        ("{not json", "not valid JSON"),
        ("[1, 2]", "expected a JSON object"),
        ('{"outcome": "CORRAL"}', "run_spec: missing"),
        ('{"run_spec": {"scenario": "tiny", "wings": 3}}', "unknown field 'wings'"),
        ('{"run_spec": {"scenario": "tiny", "max_time_s": -1}}', "run_spec.max_time"),
    ],
)
def test_export_of_a_bad_run_dir_is_one_line_and_exit_2(tmp_path, content, fragment, capsys):
    run_dir = tmp_path / "nowhere" if content == "missing-dir" else _bad_dir(tmp_path, content)
    assert main(["export", str(run_dir), "--mcap", str(tmp_path / "f.mcap")]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("swarmsearch: error: ") and fragment in lines[0]
    assert not (tmp_path / "f.mcap").exists()


def test_export_mistake_from_the_shell_has_no_traceback(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "swarmsearch", "export", str(tmp_path / "nowhere"), "--mcap",
         str(tmp_path / "f.mcap")],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        f"swarmsearch: error: {tmp_path / 'nowhere'}: no such folder "
        "(expected a run's output folder)"
    ]


def test_export_without_foxglove_says_how_to_install(tmp_path, monkeypatch, capsys):
    run_dir = _bad_dir(tmp_path, json.dumps({"run_spec": SPEC.to_dict()}))
    monkeypatch.setitem(sys.modules, "foxglove", None)  # import foxglove -> ImportError
    assert main(["export", str(run_dir), "--mcap", str(tmp_path / "f.mcap")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install 'swarmsearch[view]'" in err[0]


def test_a_flights_stand_in_agents_get_poses_and_modes_but_no_map(tmp_path):
    # `swarmsearch fly`: the world's loop holds a stand-in per agent process (no map,
    # no buildings; the mode changes its turns reported as `reported`).
    from types import SimpleNamespace

    from swarmsearch.agent.modes import Mode, Transition

    sim = build_simulation(RunSpec(scenario="tiny", aircraft=1, max_time_s=1.0))
    start = Transition(0.0, None, Mode.MAP, "mission start")
    brain = SimpleNamespace(id=0, mode=Mode.MAP, reported=[start])
    stub = SimpleNamespace(agents=[brain], states=sim.states, config=sim.config, t=0.0,
                           step_index=0, step_readings=[[]], world=sim.world,
                           fugitive=sim.fugitive)  # fmt: skip
    path = tmp_path / "fly.mcap"
    logger = McapLogger(path)
    logger.start(stub)
    for k in range(1, 11):
        stub.step_index, stub.t = k, k * sim.config.dt_s
        logger.step(stub, False)
    brain.reported.append(Transition(stub.t, Mode.MAP, Mode.LOITER, "test"))
    logger.finish(stub, None)
    topics = read_mcap(path)
    assert "/aircraft/0/height_map" not in topics
    assert len(topics["/aircraft/0/pose"]) == 1 + 10 // logger._record_every + 1
    assert [m["mode"] for _, _, m in topics["/aircraft/0/mode"]] == ["MAP", "LOITER"]
