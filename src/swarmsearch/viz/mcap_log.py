"""A mission as an MCAP file in Foxglove's well-known schemas (opens in Foxglove as is).

:class:`McapLogger` is an observer (:mod:`swarmsearch.sim.observers`): attach it to
``Simulation.observers`` before ``run()`` and the file is there when the run returns.
It only reads (through :mod:`swarmsearch.viz.snapshot`), so the result is the same with
or without it.

Channels (``N`` = aircraft index; times are simulated time, ``log_time`` in ns from 0,
so a mission's file is the same byte for byte each time it is written)::

    /tf                      foxglove.FrameTransforms  world -> aircraft_N, truth pose,
                                                       at SimConfig.record_rate_hz
    /aircraft/N/pose         foxglove.PoseInFrame      the same pose, frame "world"
                                                       (the rows of trajectory.csv)
    /aircraft/N/height_map   foxglove.Grid             own 2.5D map, fields "height"
                                                       float32 m (nan unknown) and
                                                       "observed" uint8, every
                                                       ``map_period_s``
    /aircraft/N/scan         foxglove.PointCloud       laser returns, world frame,
                                                       every ``scan_every``-th scan,
                                                       every ``beam_every``-th beam
    /aircraft/N/mode         JSON (swarmsearch.ModeTransition)  each mode change:
                                                       {"t", "mode", "from", "reason"}
    /log                     foxglove.Log              the same changes as log lines
    /buildings               foxglove.SceneUpdate      the team's detected buildings
                                                       (a box each), when they change
    /fugitive                foxglove.SceneUpdate      a sphere where he was found

Frames: ``world`` is local ENU (x east, y north, z up), metres; ``aircraft_N`` is the
body FLU frame of aircraft ``N`` (x forward, y left, z up). Grids: Foxglove's Grid is
row-major from its pose's origin with columns along +x and rows along +y, which is
:class:`~swarmsearch.geometry.grid.GridSpec`'s ``array[row, col]`` with row 0 south:
the grid's pose is the south-west corner of cell (0, 0), unrotated.

The file is written under a temporary name beside ``path`` and renamed in
:meth:`McapLogger.finish`, so a crashed run leaves no half file under the final name.
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from swarmsearch.viz.snapshot import (
    agent_map,
    building_boxes,
    laser_scans,
    quaternion_xyzw,
    scan_returns,
    yaw_quaternion,
)

if TYPE_CHECKING:
    from swarmsearch.sim.result import RunResult
    from swarmsearch.sim.simulation import Simulation
    from swarmsearch.vehicles.state import State

__all__ = ["INSTALL_HINT", "McapLogger", "import_foxglove", "quaternion_xyzw"]

INSTALL_HINT = "MCAP export needs foxglove-sdk: pip install 'swarmsearch[view]'"

MODE_SCHEMA: dict[str, Any] = {
    "title": "swarmsearch.ModeTransition",
    "type": "object",
    "properties": {
        "t": {"type": "number", "description": "simulated time, s"},
        "mode": {"type": "string", "description": "the mode entered"},
        "from": {"type": ["string", "null"], "description": "the mode left"},
        "reason": {"type": "string"},
    },
}
"""JSON schema of ``/aircraft/N/mode`` (Foxglove's State Transitions panel plots ``.mode``)."""

_HEIGHT_OBSERVED = np.dtype([("height", "<f4"), ("observed", "u1")])  # packed: 5 bytes
_BUILDING_RGBA = (0.95, 0.55, 0.15, 0.6)
_FUGITIVE_RGBA = (0.9, 0.1, 0.1, 1.0)
_FUGITIVE_DIAMETER_M = 2.0
_IDENTITY = (0.0, 0.0, 0.0, 1.0)  # quaternion x, y, z, w
_WHITE = (1.0, 1.0, 1.0, 1.0)
_LABEL_RED = (1.0, 0.3, 0.3, 1.0)


def import_foxglove() -> Any:
    """The ``foxglove`` package (foxglove-sdk), or ImportError with the install hint."""
    try:
        import foxglove
        import foxglove.channels
        import foxglove.mcap
        import foxglove.messages
    except ImportError as exc:
        raise ImportError(INSTALL_HINT) from exc
    return foxglove


def _ns(t: float) -> int:
    """Simulated time, s -> nanoseconds from the start (MCAP's log_time)."""
    return round(t * 1e9)


class McapLogger:
    """Record a mission into ``path`` (an MCAP file) as it flies.

    Parameters
    ----------
    path : str or Path
        The file to write (replaced if it exists, only when the run finishes).
    scan_every : int
        Keep one laser scan in ``scan_every`` of each aircraft (>= 1; default 5: 2.5 Hz
        of the 12.5 Hz scanner).
    beam_every : int
        Keep one beam in ``beam_every`` of each kept scan (>= 1; default 8).
    map_period_s : float
        Simulated seconds between two height maps of an aircraft (> 0; default 1 s,
        the agents' planning rate); the final map is always written.
    compress : bool
        Zstandard chunks (default) or none.

    Attributes
    ----------
    path : Path
        The final file.
    messages : int
        Messages written so far.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        scan_every: int = 5,
        beam_every: int = 8,
        map_period_s: float = 1.0,
        compress: bool = True,
    ) -> None:
        for name, value in (("scan_every", scan_every), ("beam_every", beam_every)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name}: expected an integer >= 1, got {value!r}")
        if not (map_period_s > 0 and math.isfinite(map_period_s)):
            raise ValueError(f"map_period_s: expected a positive number, got {map_period_s!r}")
        self.fg = import_foxglove()  # fail at construction, before a mission is flown
        self.path = Path(path)
        self.scan_every = scan_every
        self.beam_every = beam_every
        self.map_period_s = float(map_period_s)
        self.compress = compress
        self.messages = 0
        self._tmp: Path | None = None
        self._writer: Any = None

    # -- the observer protocol -----------------------------------------------------------
    def start(self, sim: Simulation) -> None:
        """Open the file, make the channels and write t = 0."""
        fg = self.fg
        ch = fg.channels
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(
            prefix=f".{self.path.name}.", suffix=".tmp", dir=self.path.parent
        )
        os.close(fd)
        self._tmp = Path(tmp)
        options = fg.mcap.MCAPWriteOptions(
            compression=fg.mcap.MCAPCompression.Zstd if self.compress else None,
            compression_threads=0,  # one thread: the same bytes on every machine
        )
        # A context of its own: two loggers in one process never share a channel.
        self._ctx = ctx = fg.Context()
        self._writer = fg.open_mcap(
            self._tmp, allow_overwrite=True, context=ctx, writer_options=options
        )
        n = len(sim.agents)
        self._tf = ch.FrameTransformsChannel("/tf", context=ctx)
        self._pose = [ch.PoseInFrameChannel(f"/aircraft/{i}/pose", context=ctx) for i in range(n)]
        self._map = [
            None
            if agent_map(a) is None
            else ch.GridChannel(f"/aircraft/{i}/height_map", context=ctx)
            for i, a in enumerate(sim.agents)
        ]
        self._scan = [ch.PointCloudChannel(f"/aircraft/{i}/scan", context=ctx) for i in range(n)]
        self._mode = [
            fg.Channel(f"/aircraft/{i}/mode", schema=MODE_SCHEMA, context=ctx) for i in range(n)
        ]
        self._log = ch.LogChannel("/log", context=ctx)
        self._buildings = ch.SceneUpdateChannel("/buildings", context=ctx)
        self._fugitive = ch.SceneUpdateChannel("/fugitive", context=ctx)
        dt = sim.config.dt_s
        # The recorder's trajectory rate (Simulation: the same rounding), so the poses
        # are the rows of trajectory.csv.
        self._record_every = max(1, round(1.0 / (sim.config.record_rate_hz * dt)))
        self._scans_seen = [0] * n
        self._transitions_sent = [0] * n
        self._next_map_t = [0.0] * n
        self._last_map_t: list[float | None] = [None] * n
        self._buildings_obj: Any = None
        self._buildings_key: tuple | None = None
        self._fugitive_sent = False
        self._poses(sim)
        self._step_extras(sim)

    def step(self, sim: Simulation, planned: bool) -> None:
        """Poses at the recording rate; scans, maps, modes, buildings and the fugitive."""
        if self._writer is None:
            return
        if sim.step_index % self._record_every == 0:
            self._poses(sim)
        for i, readings in enumerate(sim.step_readings):
            for scan in laser_scans(readings):
                if self._scans_seen[i] % self.scan_every == 0:
                    self._scan_cloud(i, scan, sim.states[i])
                self._scans_seen[i] += 1
        self._step_extras(sim)

    def finish(self, sim: Simulation, result: RunResult) -> None:
        """The final poses and maps, then close the file and give it its name."""
        if self._writer is None:
            return
        self._poses(sim)  # the recorder's last row (written after the loop)
        self._step_extras(sim, final=True)
        self._writer.close()
        self._writer = None
        tmp, self._tmp = self._tmp, None
        assert tmp is not None
        with open(tmp, "rb") as f:  # durable before it takes the final name
            os.fsync(f.fileno())
        os.replace(tmp, self.path)

    def abort(self) -> None:
        """Drop a recording that will not finish (the temporary file is removed)."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None
        if self._tmp is not None:
            self._tmp.unlink(missing_ok=True)
            self._tmp = None

    # -- what is written ------------------------------------------------------------------
    def _timestamp(self, t: float) -> Any:
        ns = _ns(t)
        return self.fg.messages.Timestamp(ns // 1_000_000_000, ns % 1_000_000_000)

    def _pose_msg(self, position: Any, quat: tuple[float, float, float, float]) -> Any:
        m = self.fg.messages
        return m.Pose(position=self._vec3(position), orientation=self._quat(quat))

    def _vec3(self, xyz: Any) -> Any:
        x, y, z = (float(v) for v in xyz)
        return self.fg.messages.Vector3(x=x, y=y, z=z)

    def _quat(self, xyzw: tuple[float, float, float, float]) -> Any:
        x, y, z, w = xyzw
        return self.fg.messages.Quaternion(x=x, y=y, z=z, w=w)

    def _color(self, rgba: tuple[float, float, float, float]) -> Any:
        r, g, b, a = rgba
        return self.fg.messages.Color(r=r, g=g, b=b, a=a)

    def _poses(self, sim: Simulation) -> None:
        m = self.fg.messages
        t = sim.t
        ns, stamp = _ns(t), self._timestamp(t)
        transforms = []
        for i, s in enumerate(sim.states):
            q = quaternion_xyzw(s)
            pose = m.PoseInFrame(
                timestamp=stamp, frame_id="world", pose=self._pose_msg(s.position, q)
            )
            self._pose[i].log(pose, log_time=ns)
            transforms.append(
                m.FrameTransform(
                    timestamp=stamp,
                    parent_frame_id="world",
                    child_frame_id=f"aircraft_{i}",
                    translation=self._vec3(s.position),
                    rotation=self._quat(q),
                )
            )
        self._tf.log(m.FrameTransforms(transforms=transforms), log_time=ns)
        self.messages += 1 + len(transforms)

    def _scan_cloud(self, i: int, scan: Any, state: State) -> None:
        m = self.fg.messages
        pts = scan_returns(scan, state, every=self.beam_every).astype("<f4")
        f32 = m.PackedElementFieldNumericType.Float32
        fields = [m.PackedElementField(name=k, offset=4 * j, type=f32) for j, k in enumerate("xyz")]
        cloud = m.PointCloud(
            timestamp=self._timestamp(scan.t),
            frame_id="world",
            pose=self._pose_msg((0.0, 0.0, 0.0), _IDENTITY),
            point_stride=12,
            fields=fields,
            data=pts.tobytes(),
        )
        self._scan[i].log(cloud, log_time=_ns(scan.t))
        self.messages += 1

    def _step_extras(self, sim: Simulation, *, final: bool = False) -> None:
        """What changes at its own pace: modes, maps, buildings, the fugitive."""
        for i, agent in enumerate(sim.agents):
            self._transitions(i, agent)
            due = sim.t >= self._next_map_t[i] - 1e-9
            if final and self._last_map_t[i] != sim.t:
                due = True
            if due and self._map[i] is not None:
                self._height_map(i, agent, sim.t, float(sim.world.ground_m))
        self._team_buildings(sim)
        self._found(sim)

    def _transitions(self, i: int, agent: Any) -> None:
        m = self.fg.messages
        # A flight's stand-in for an agent process keeps the changes its turns reported.
        done = getattr(agent, "transitions", None)
        if done is None:
            done = getattr(agent, "reported", ())
        new = done[self._transitions_sent[i] :]
        for tr in new:
            source = None if tr.source is None else tr.source.value
            ns = _ns(tr.t)
            self._mode[i].log(
                {"t": tr.t, "mode": tr.target.value, "from": source, "reason": tr.reason},
                log_time=ns,
            )
            text = f"{source or 'start'} -> {tr.target.value}: {tr.reason}"
            self._log.log(
                m.Log(
                    timestamp=self._timestamp(tr.t),
                    level=m.LogLevel.Info,
                    message=text,
                    name=f"aircraft_{i}",
                ),
                log_time=ns,
            )
            self.messages += 2
        self._transitions_sent[i] += len(new)

    def _height_map(self, i: int, agent: Any, t: float, ground: float) -> None:
        layers = agent_map(agent)
        if layers is None:
            return
        m = self.fg.messages
        g = layers.grid
        rows, cols = g.shape
        cells = np.empty((rows, cols), dtype=_HEIGHT_OBSERVED)
        cells["height"] = layers.height
        cells["observed"] = layers.observed
        fields = [
            m.PackedElementField(
                name="height", offset=0, type=m.PackedElementFieldNumericType.Float32
            ),
            m.PackedElementField(
                name="observed", offset=4, type=m.PackedElementFieldNumericType.Uint8
            ),
        ]
        grid = m.Grid(
            timestamp=self._timestamp(t),
            frame_id="world",
            pose=self._pose_msg((g.origin[0], g.origin[1], ground), _IDENTITY),
            column_count=cols,
            cell_size=m.Vector2(x=g.resolution, y=g.resolution),
            row_stride=cols * _HEIGHT_OBSERVED.itemsize,
            cell_stride=_HEIGHT_OBSERVED.itemsize,
            fields=fields,
            data=cells.tobytes(),  # row-major, row 0 (south) first
        )
        self._map[i].log(grid, log_time=_ns(t))
        self.messages += 1
        self._last_map_t[i] = t
        while self._next_map_t[i] <= t + 1e-9:
            self._next_map_t[i] += self.map_period_s

    def _team_buildings(self, sim: Simulation) -> None:
        held = next(
            (b for a in sim.agents if (b := getattr(a, "buildings", None)) is not None), None
        )
        if held is None or held is self._buildings_obj:
            return  # agents replace the list when it changes: same object, same list
        self._buildings_obj = held
        boxes = building_boxes(held)
        key = tuple((b.id, b.corners.round(6).tobytes(), round(b.height_m, 6)) for b in boxes)
        if key == self._buildings_key:
            return
        self._buildings_key = key
        m = self.fg.messages
        cubes, texts = [], []
        for b in boxes:
            cx, cy = b.center_xy
            height = b.height_m
            ground = float(sim.world.ground_height(np.array([[cx, cy]]))[0])
            q = yaw_quaternion(b.heading_rad)
            cubes.append(
                m.CubePrimitive(
                    pose=self._pose_msg((cx, cy, ground + 0.5 * height), q),
                    size=m.Vector3(x=b.length_m, y=b.width_m, z=height),
                    color=self._color(_BUILDING_RGBA),
                )
            )
            texts.append(self._label((cx, cy, ground + height + 2.0), f"building {b.id}",
                                     _WHITE, 14.0))  # fmt: skip
        entity = m.SceneEntity(
            timestamp=self._timestamp(sim.t),
            frame_id="world",
            id="buildings",
            cubes=cubes,
            texts=texts,
        )
        # The entity replaces the previous one of the same id: dropped buildings go too.
        self._buildings.log(m.SceneUpdate(entities=[entity]), log_time=_ns(sim.t))
        self.messages += 1

    def _label(self, xyz: tuple[float, float, float], text: str, rgba: Any, size: float) -> Any:
        """A billboard text of ``size`` points at ``xyz`` (world m), facing the viewer."""
        return self.fg.messages.TextPrimitive(
            pose=self._pose_msg(xyz, _IDENTITY),
            billboard=True,
            font_size=size,
            scale_invariant=True,
            color=self._color(rgba),
            text=text,
        )

    def _found(self, sim: Simulation) -> None:
        fugitive = sim.fugitive
        if self._fugitive_sent or fugitive.found_by is None or fugitive.xy is None:
            return
        self._fugitive_sent = True
        m = self.fg.messages
        x, y = (float(v) for v in fugitive.xy)
        ground = float(sim.world.ground_height(np.array([[x, y]]))[0])
        t = fugitive.found_time_s if fugitive.found_time_s is not None else sim.t
        d = _FUGITIVE_DIAMETER_M
        entity = m.SceneEntity(
            timestamp=self._timestamp(t),
            frame_id="world",
            id="fugitive",
            spheres=[
                m.SpherePrimitive(
                    pose=self._pose_msg((x, y, ground + 0.5 * d), _IDENTITY),
                    size=m.Vector3(x=d, y=d, z=d),
                    color=self._color(_FUGITIVE_RGBA),
                )
            ],
            texts=[
                self._label(
                    (x, y, ground + d + 2.0),
                    f"fugitive (found by aircraft {fugitive.found_by})",
                    _LABEL_RED,
                    16.0,
                )
            ],
        )
        self._fugitive.log(m.SceneUpdate(entities=[entity]), log_time=_ns(sim.t))
        self.messages += 1
