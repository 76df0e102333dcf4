"""One aircraft's own map and plan in the Rerun recording, under ``maps/<i>``.

The ``maps/<i>/...`` entities of the recording (the table in
:mod:`swarmsearch.viz.rerun_log`): the height map, the distance transform, the
candidate aimpoints, the aimpoint and stand-off, the search loop, the threshold image
and the detections.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from swarmsearch.viz import snapshot as sn
from swarmsearch.viz.rerun_drawing import aircraft_rgb, distance_rgba, grid_map, height_rgba
from swarmsearch.viz.rerun_setup import APPLICATION_ID, TIMELINE, require_rerun

__all__ = ["AircraftMapLog"]


class AircraftMapLog:
    """One aircraft's own map and plan, logged under ``maps/<i>`` at its plans.

    It reads only what that aircraft's agent holds (its height map, its last mapping
    plan, its stand-off, its search loop, its detections), so the same code logs from
    the one loop of ``run`` and from the agent's own process in ``fly``.

    Parameters
    ----------
    stream : rerun.RecordingStream
    aircraft : int
    ground_m : float
        Height the map rasters are drawn at, m (display only).
    map_period_s : float
        Least time between two logged maps, s.
    """

    def __init__(
        self, stream: Any, aircraft: int, *, ground_m: float = 0.0, map_period_s: float = 1.0
    ) -> None:
        self.rr = require_rerun()
        self.stream = stream
        self.i = aircraft
        self.ground_m = ground_m
        self.map_period_s = map_period_s
        self._map_t = -math.inf
        self._detections_logged = False
        self._owns_stream = False
        self.messages = 0

    @classmethod
    def open(
        cls,
        aircraft: int,
        *,
        recording_id: str,
        path: str | None = None,
        grpc: str | None = None,
        ground_m: float = 0.0,
    ) -> AircraftMapLog:
        """A log with its own stream into the recording ``recording_id``: to the file
        ``path`` and/or the live viewer at ``grpc`` (an agent process's, in ``fly``)."""
        rr = require_rerun()
        stream = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id)
        sinks = ([] if grpc is None else [rr.GrpcSink(grpc)]) + (
            [] if path is None else [rr.FileSink(path)]
        )
        stream.set_sinks(*sinks)
        log = cls(stream, aircraft, ground_m=ground_m)
        log._owns_stream = True
        return log

    def close(self) -> None:
        """Flush; close the stream if this log opened it."""
        self.stream.flush()
        if self._owns_stream:
            self.stream.disconnect()

    def _log(self, path: str, *archetypes: Any) -> None:
        self.stream.log(path, *archetypes)
        self.messages += 1

    def plan(self, t: float, agent: Any, altitude_m: float) -> int:
        """Log the aircraft's map and plan at ``t`` (s) if its period has passed;
        returns how many messages went."""
        if t - self._map_t < self.map_period_s - 1e-9:
            return 0
        layers = sn.agent_map(agent)
        if layers is None:
            return 0
        before = self.messages
        self._map_t = t
        rr, i = self.rr, self.i
        z_lo = self.ground_m
        self.stream.set_time(TIMELINE, duration=float(t))
        base = f"maps/{i}"
        self._log(
            f"{base}/height",
            grid_map(rr, height_rgba(layers, z_lo, z_lo + 15.0), layers.grid, z_lo),
        )
        self._log(f"plots/coverage/{i}", rr.Scalars(float(agent.coverage())))
        plan = getattr(agent, "last_plan", None)
        mapping = agent.mode.value == "MAP"
        if plan is not None and mapping:
            # The distance transform is of the search area's cells (area_grid).
            grid = getattr(agent, "area_grid", layers.grid)
            distance = np.asarray(plan.distance)
            if distance.shape == (grid.rows, grid.cols):
                self._log(
                    f"{base}/distance", grid_map(rr, distance_rgba(distance), grid, z_lo + 0.3)
                )
            nodes = np.asarray(plan.nodes_xy, dtype=np.float64).reshape(-1, 2)
            if len(nodes):
                vals = np.asarray(plan.node_values_m, dtype=np.float64)
                zc = np.full((len(nodes), 1), z_lo + 1.0)
                self._log(
                    f"{base}/candidates",
                    rr.Points3D(
                        np.hstack([nodes, zc]),
                        radii=np.clip(0.05 * vals, 0.4, 3.0),
                        colors=[(255, 255, 255)],
                    ),
                )
            else:
                self._log(f"{base}/candidates", rr.Clear(recursive=False))
            if plan.aimpoint_xy is not None:
                a = np.asarray(plan.aimpoint_xy, dtype=np.float64)
                self._log(
                    f"{base}/aimpoint",
                    rr.Points3D(
                        [[a[0], a[1], z_lo + 1.5]],
                        radii=2.0,
                        colors=[(230, 30, 30)],
                        labels=[plan.reason.split(" ", 1)[0]],
                    ),
                )
            view = getattr(agent, "viewpoint", None)
            if view is not None:
                v = np.asarray(view.xy, dtype=np.float64)
                self._log(
                    f"{base}/standoff",
                    rr.Points3D(
                        [[v[0], v[1], altitude_m]],
                        radii=1.2,
                        colors=[aircraft_rgb(i)],
                        labels=["stand-off"],
                    ),
                )
        elif not mapping:
            for name in ("distance", "candidates", "aimpoint", "standoff"):
                self._log(f"{base}/{name}", rr.Clear(recursive=False))
        path = getattr(agent, "search_path", None)
        if path is not None:
            xy = np.asarray(path, dtype=np.float64).reshape(-1, 2)
            zz = np.full((len(xy), 1), altitude_m)
            self._log(
                f"{base}/search_path",
                rr.LineStrips3D([np.hstack([xy, zz])], colors=[aircraft_rgb(i)], radii=0.3),
            )
        buildings = getattr(agent, "buildings", None)
        if buildings is not None and not self._detections_logged:
            self._detections_logged = True
            self._log_detections(agent, layers, buildings)
        return self.messages - before

    def _log_detections(self, agent: Any, layers: sn.MapLayers, buildings: Any) -> None:
        """The threshold image and the fitted rectangles, once the aircraft has them."""
        from swarmsearch.planning.buildings import threshold_mask
        from swarmsearch.planning.ground import estimate_ground

        rr, i, z_lo = self.rr, self.i, self.ground_m
        grid = getattr(agent, "map_grid", layers.grid)
        ground = estimate_ground(layers.height, layers.observed, grid)
        mask = threshold_mask(layers.height, ground, observed=layers.observed)
        rgba = np.zeros((*mask.shape, 4), dtype=np.uint8)
        rgba[mask] = (255, 255, 255, 160)
        self._log(f"maps/{i}/threshold", grid_map(rr, rgba, layers.grid, z_lo + 0.6))
        boxes = sn.building_boxes(buildings)
        strips = [
            np.column_stack([np.vstack([b.corners, b.corners[:1]]), np.full(5, z_lo + b.height_m)])
            for b in boxes
        ]
        self._log(
            f"maps/{i}/detections",
            rr.LineStrips3D(
                strips, colors=[(255, 255, 0)], radii=0.3, labels=[f"B{b.id}" for b in boxes]
            ),
        )
        self._log(f"log/{i}", rr.TextLog(f"has {len(boxes)} buildings"))
