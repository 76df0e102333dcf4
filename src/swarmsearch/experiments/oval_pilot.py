"""The vision demo's brain: an aircraft that flies a fixed route and maps with its camera.

:class:`OvalPilot` is a :class:`~swarmsearch.sim.aircraft.Brain`: the simulation loop
steps it in place of the mission's :class:`~swarmsearch.agent.Agent`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from swarmsearch.agent import Mode
from swarmsearch.experiments.vision_scene import VisionDemoConfig, oval_path
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.mapping.camera_mapping import CameraMapper
from swarmsearch.mapping.evidence_grid import EvidenceGrid
from swarmsearch.mapping.height_map import HeightMap
from swarmsearch.planning.avoidance import required_altitude
from swarmsearch.sensors.camera import Camera
from swarmsearch.sensors.readings import CameraFrame
from swarmsearch.vehicles.state import Command, State

__all__ = ["OvalPilot"]


class OvalPilot:
    """The demo's brain: pure pursuit around the oval, camera mapping, the climb rule.

    A :class:`~swarmsearch.sim.aircraft.Brain` the simulation loop steps like an
    :class:`~swarmsearch.agent.Agent`: it sees only its navigation estimate and its
    camera frames, maps them into its own height map and evidence grid with a
    :class:`~swarmsearch.mapping.camera_mapping.CameraMapper`, and commands the speed
    towards a point ``lookahead_m`` ahead on the oval at
    ``max(mapping altitude, required altitude)`` over its own map. It never plans a
    mission (its mode stays MAP) and sends nothing.

    Attributes
    ----------
    frames : list of tuple
        Per camera frame: t (s), the estimate's x, y, z (m), the commanded altitude,
        the required altitude (nan: none), detections, tracked features.
    camera_centres : list of ndarray of shape (3,)
        The camera's position at each frame, world ENU m.
    history : list of tuple of ndarray
        Per frame, :meth:`CameraMapper.inverse_depths` (when recording depths).
    """

    mode = Mode.MAP

    def __init__(
        self,
        cfg: VisionDemoConfig,
        map_grid: GridSpec,
        *,
        ground_m: float,
        start_index: int,
        camera: Camera,
        record_depths: bool,
    ) -> None:
        self.cfg = cfg
        self.oval = oval_path(cfg, spacing_m=0.5)
        self.map_grid = map_grid
        self.height_map = HeightMap(map_grid)
        self.evidence = EvidenceGrid(map_grid, z_min=ground_m)
        self.mapper = CameraMapper(self.height_map, self.evidence, cfg.mapping)
        self.camera = camera
        self.record_depths = record_depths
        self.z_map = ground_m + cfg.mapping_altitude_m
        spacing = cfg.perimeter_m / len(self.oval)
        self._look = max(1, int(round(cfg.lookahead_m / spacing)))
        self._window = max(self._look, int(round(20.0 / spacing)))
        self._progress = start_index  # index along the oval, unwrapped
        self.estimate: State | None = None
        self._new_frame: tuple[int, int] | None = None
        self.detections_total = 0
        self.frames: list[tuple[float, ...]] = []
        self.camera_centres: list[NDArray[np.float64]] = []
        self.history: list[tuple[NDArray, NDArray, NDArray]] = []

    # -- the Brain interface ------------------------------------------------------------
    def sense(self, t: float, estimate: State, *readings: Any) -> None:
        self.estimate = estimate
        for r in readings:
            if isinstance(r, CameraFrame):
                self.camera_centres.append(self.camera.pose(estimate)[1])
                self.mapper.insert_frame(r, estimate)
                self.detections_total += r.n_detections
                self._new_frame = (r.n_detections, self.mapper.n_tracked)
                if self.record_depths:
                    self.history.append(self.mapper.inverse_depths())

    def receive(self, t: float, frames: Sequence[bytes]) -> None:
        pass  # alone in the sky

    def plan(self, t: float) -> bool:
        return False  # the route is fixed: the oval

    def command(self, t: float) -> Command:
        est = self.estimate
        assert est is not None, "sense() comes first"
        oval, n = self.oval, len(self.oval)
        ahead = (self._progress + np.arange(self._window)) % n
        d = np.sum((oval[ahead] - est.position[:2]) ** 2, axis=1)
        self._progress += int(np.argmin(d))
        target = oval[(self._progress + self._look) % n]
        to = target - est.position[:2]
        v_cmd = self.cfg.speed_mps * to / max(float(np.hypot(*to)), 1e-9)
        req = required_altitude(
            self.map_grid, self.height_map.height, est.position[:2], est.velocity[:2],
            params=self.cfg.avoidance,
        )  # fmt: skip
        alt = max(self.z_map, req)
        if self._new_frame is not None:
            n_det, n_tracked = self._new_frame
            self.frames.append((t, *est.position, alt, req if math.isfinite(req) else np.nan,
                                n_det, n_tracked))  # fmt: skip
            self._new_frame = None
        return Command(v_cmd, alt, None)

    def outbox(self, t: float) -> list[bytes]:
        return []

    def refused(self, frames: Sequence[bytes]) -> None:
        pass

    def observed_area(self) -> NDArray[np.bool_]:
        return self.height_map.observed
