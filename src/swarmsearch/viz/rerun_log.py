"""A mission as a Rerun recording: the maps growing, the choices, the team (issue 12).

:class:`RerunRecorder` is an :class:`~swarmsearch.sim.observers.Observer`: it reads the
simulation and the agents and logs, on the ``sim_time`` timeline (a duration, s):

================================  ==================================================
entity                            what
================================  ==================================================
``truth/surface``                 the truth DSM as a mesh (static; the operator would
                                  not have it: hide it in the viewer)
``world/aircraft/<i>``            pose (Transform3D, true state) and a body box
``world/trails/<i>``              one path segment per recorded state (the view shows
                                  all up to the cursor)
``world/scans/<i>``               laser returns, world frame, decimated
``world/commands/<i>``            commanded velocity, an arrow at the aircraft
``world/buildings``               the team's detections (boxes, ids), coloured by
                                  status: unsearched, claimed, searched
``world/fugitive``                where he is, once sighted
``maps/<i>/height``               the aircraft's own height map (GridMap, 1 Hz at its
                                  plans), unobserved cells faint, unknown clear
``maps/<i>/distance``             the Voronoi-like distance transform of its
                                  unobserved area (while mapping)
``maps/<i>/candidates``           candidate aimpoints (size = node value)
``maps/<i>/aimpoint``             the chosen aimpoint; ``maps/<i>/standoff`` the
                                  stand-off it is viewed from
``maps/<i>/search_path``          the perimeter loop being flown (SEARCH)
``maps/<i>/threshold``            the threshold image at detection; the rectangles in
                                  ``maps/<i>/detections``
``modes/<i>``                     the mode (StateChange: the state timeline view)
``log/<i>``                       each transition with its reason; claims, results
``plots/...``                     closest pair (horizontal, 3D, commanded), coverage
                                  per aircraft and team, radio bytes sent, terrain
                                  cells received, dropped and refused frames
================================  ==================================================

with a blueprint (:func:`~swarmsearch.viz.rerun_setup.mission_blueprint`): the world in
3D, one map panel per aircraft, the plots and the mode timeline. Frames: world ENU
metres, z up. The ``maps/<i>`` entities are each aircraft's
:class:`~swarmsearch.viz.rerun_maps.AircraftMapLog`; colours, rasters and the surface
mesh come from :mod:`swarmsearch.viz.rerun_drawing`.

The recorder reads and never writes (a test runs a mission with and without it and
compares ``result.json``). The ``.rrd`` format changes between Rerun's minor versions:
``pyproject.toml`` pins the minor version the view extra installs.
"""

from __future__ import annotations

import math
import uuid
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from swarmsearch.viz import snapshot as sn
from swarmsearch.viz.rerun_drawing import aircraft_rgb, surface_mesh
from swarmsearch.viz.rerun_maps import AircraftMapLog
from swarmsearch.viz.rerun_setup import APPLICATION_ID, TIMELINE, mission_blueprint, require_rerun

if TYPE_CHECKING:
    import rerun as rr

    from swarmsearch.sim.result import RunResult
    from swarmsearch.sim.simulation import Simulation

__all__ = ["RerunRecorder"]


_STATUS_RGB = {
    "unsearched": (150, 150, 150),
    "claimed": (255, 165, 0),
    "searched": (60, 180, 75),
}
# Up to this many aircraft every pair's horizontal distance is plotted (8: 28 series).
_MAX_PAIR_PLOTS = 8


class _Columns:
    """Rows buffered per entity and sent as columns (``send_columns``): one Python call
    per entity and flush instead of one per row (logging row by row cost as much as
    the mission itself)."""

    def __init__(self) -> None:
        self.rows: dict[str, tuple[str, list[float], dict[str, list]]] = {}

    def add(self, entity: str, kind: str, t: float, **fields: Any) -> None:
        _, times, cols = self.rows.setdefault(entity, (kind, [], {}))
        times.append(t)
        for k, v in fields.items():
            cols.setdefault(k, []).append(v)

    def flush(self, rr: Any, stream: Any) -> int:
        """Send every buffered column; returns how many rows went."""
        sent = 0
        for entity, (kind, times, cols) in self.rows.items():
            if not times:
                continue
            index = [rr.TimeColumn(TIMELINE, duration=np.asarray(times, dtype=np.float64))]
            if kind == "transform":
                columns = rr.Transform3D.columns(
                    translation=np.asarray(cols["translation"], dtype=np.float64),
                    quaternion=np.asarray(cols["quaternion"], dtype=np.float64),
                )
            elif kind == "scalar":
                columns = rr.Scalars.columns(scalars=np.asarray(cols["value"], dtype=np.float64))
            elif kind == "segment":
                columns = rr.LineStrips3D.columns(
                    strips=[np.asarray(x, dtype=np.float32) for x in cols["strip"]]
                ).partition(np.ones(len(times), dtype=np.int64))
            elif kind == "arrow":
                columns = rr.Arrows3D.columns(
                    origins=np.asarray(cols["origin"], dtype=np.float32),
                    vectors=np.asarray(cols["vector"], dtype=np.float32),
                )
            else:  # pragma: no cover - a programming error
                raise AssertionError(kind)
            stream.send_columns(entity, indexes=index, columns=columns)
            sent += len(times)
            times.clear()
            cols.clear()
        return sent


class RerunRecorder:
    """Log a mission into a Rerun recording stream (see the module docstring).

    Parameters
    ----------
    path : str or Path, optional
        Write the recording to this ``.rrd`` file (written as the mission flies; a
        crash leaves what was logged so far, readable).
    stream : rerun.RecordingStream, optional
        Log into this stream instead (a live viewer's, whose owner set its sinks: a
        file beside the relay is ``LiveViewer(save_to=...)``). One of the two.
    scan_every : int
        Log one laser scan in this many of each aircraft's (default 5: 2.5 Hz at the
        LD-MRS's 12.5 Hz).
    beam_every : int
        Keep one beam in this many of a logged scan (default 8).
    map_period_s : float
        Least time between two logged maps of one aircraft, s (default 1: the plan
        rate).
    flush_period_s : float
        Poses, trails, commands and the closest pair are buffered and sent as columns
        every this many simulated seconds (default 2; a live viewer lags by as much).
    recording_id : str, optional
        The recording's id (default: a fresh UUID). Processes that log one mission
        (``fly``) share it, so the viewer shows them as one recording.
    """

    def __init__(
        self,
        path: str | Path | None = None,
        *,
        stream: rr.RecordingStream | None = None,
        scan_every: int = 5,
        beam_every: int = 8,
        map_period_s: float = 1.0,
        flush_period_s: float = 2.0,
        recording_id: str | None = None,
    ) -> None:
        self.rr = require_rerun()
        for name, v in (("scan_every", scan_every), ("beam_every", beam_every)):
            if not (isinstance(v, int) and v >= 1):
                raise ValueError(f"{name}: expected an integer >= 1, got {v!r}")
        if not (map_period_s >= 0 and math.isfinite(map_period_s)):
            raise ValueError(f"map_period_s: expected a number >= 0, got {map_period_s!r}")
        if not (flush_period_s >= 0 and math.isfinite(flush_period_s)):
            raise ValueError(f"flush_period_s: expected a number >= 0, got {flush_period_s!r}")
        self.scan_every, self.beam_every, self.map_period_s = scan_every, beam_every, map_period_s
        self.flush_period_s = flush_period_s
        self.recording_id = recording_id or str(uuid.uuid4())
        self.path = None if path is None else Path(path)
        if (stream is None) == (self.path is None):
            raise ValueError("RerunRecorder: give a path or a stream, not both")
        if stream is None:
            stream = self.rr.RecordingStream(APPLICATION_ID, recording_id=self.recording_id)
            stream.save(str(self.path))
        self.stream = stream
        self._scan_count: list[int] = []
        self._transitions: list[int] = []
        self._last_xyz: list[NDArray[np.float64] | None] = []
        self._buildings_key: Any = None
        self._searched: set[int] = set()
        self._claims: dict[int, int | None] = {}
        self._record_every = 1
        self._columns = _Columns()
        self._terrain_seen: dict[int, int] = {}
        self._next_flush_t = 0.0
        self.messages = 0

    # -- helpers ---------------------------------------------------------------------
    def _log(self, path: str, *archetypes: Any, static: bool = False) -> None:
        self.stream.log(path, *archetypes, static=static)
        self.messages += 1

    def _time(self, t: float) -> None:
        self.stream.set_time(TIMELINE, duration=float(t))

    # -- the observer calls ----------------------------------------------------------
    def start(self, sim: Simulation) -> None:
        rr = self.rr
        n = len(sim.states)
        self._scan_count = [0] * n
        self._transitions = [0] * n
        self._last_xyz = [None] * n
        self._maps: list[AircraftMapLog | None] = [None] * n
        self._record_every = sim._record_every
        self.stream.send_blueprint(mission_blueprint(n))
        self._log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        verts, tris, colours = surface_mesh(sim.world)
        self._log(
            "truth/surface",
            rr.Mesh3D(vertex_positions=verts, triangle_indices=tris, vertex_colors=colours),
            static=True,
        )
        scenario = sim.world.scenario
        lo, hi = np.asarray(scenario.area_min), np.asarray(scenario.area_max)
        z = float(sim.world.ground_m) + 0.2
        ring = [[lo[0], lo[1], z], [hi[0], lo[1], z], [hi[0], hi[1], z], [lo[0], hi[1], z]]
        self._log(
            "world/search_area",
            rr.LineStrips3D([[*ring, ring[0]]], colors=[(255, 255, 255)], radii=0.3),
            static=True,
        )
        for i in range(n):
            self._log(
                f"world/aircraft/{i}/body",
                rr.Boxes3D(
                    half_sizes=[[1.8, 0.5, 0.4]],
                    colors=[aircraft_rgb(i)],
                    labels=[f"aircraft {i}"],
                    fill_mode="solid",
                ),
                static=True,
            )
            self._log(f"plots/coverage/{i}", rr.SeriesLines(colors=[aircraft_rgb(i)]), static=True)
            self._log(
                f"world/trails/{i}",
                rr.LineStrips3D.from_fields(colors=[aircraft_rgb(i)], radii=[0.25]),
                static=True,
            )
            self._log(
                f"world/commands/{i}",
                rr.Arrows3D.from_fields(colors=[aircraft_rgb(i)]),
                static=True,
            )
            self._log(
                f"world/scans/{i}",
                rr.Points3D.from_fields(colors=[aircraft_rgb(i)], radii=[0.15]),
                static=True,
            )
        self._log(
            "plots/separation/commanded",
            rr.SeriesLines(colors=[(200, 60, 60)], names=["commanded"]),
            static=True,
        )
        self._time(0.0)
        self._log_states(sim, 0.0)
        self._log_modes(sim, 0.0)

    def step(self, sim: Simulation, planned: bool) -> None:
        t = sim.t
        timed = False  # the stream's clock is set only when something is logged
        for i, readings in enumerate(sim.step_readings):
            if readings:
                if not timed:
                    self._time(t)
                    timed = True
                self._log_readings(sim, i, readings)
        if sim.step_index % self._record_every == 0:
            self._log_states(sim, t)
        if planned:
            if not timed:
                self._time(t)
            self._log_modes(sim, t)
            self._log_plans(sim, t)
            self._log_team(sim, t)

    def finish(self, sim: Simulation, result: RunResult) -> None:
        self._time(sim.t)
        self._log_states(sim, sim.t)
        self._log_modes(sim, sim.t)
        self._log_team(sim, sim.t)
        self._flush(sim.t)
        self._log(
            "log/mission",
            self.rr.TextLog(
                f"{result.outcome.value} at {result.mission_time_s:.1f} s "
                f"(mapping {result.mapping_time_s} s)",
                level="INFO",
            ),
        )
        self.stream.flush()
        if self.path is not None:
            # Closing the stream ends the file (its footer); a live viewer's stream is
            # its owner's to close.
            self.stream.disconnect()

    # -- what is logged --------------------------------------------------------------
    def _log_states(self, sim: Simulation, t: float) -> None:
        """Pose, trail segment, commanded velocity and closest pair (buffered columns)."""
        cols = self._columns
        for i, s in enumerate(sim.states):
            p = np.asarray(s.position, dtype=np.float64)
            cols.add(
                f"world/aircraft/{i}",
                "transform",
                t,
                translation=p,
                quaternion=sn.quaternion_xyzw(s),
            )
            last = self._last_xyz[i]
            if last is not None and not np.array_equal(last, p):
                cols.add(f"world/trails/{i}", "segment", t, strip=[last, p])
            self._last_xyz[i] = p.copy()
            v = sim.commands[i].velocity_xy
            cols.add(
                f"world/commands/{i}",
                "arrow",
                t,
                origin=p,
                vector=[2.0 * v[0], 2.0 * v[1], 0.0],
            )
        pairs, horiz, full = sn.pair_distances(sim.states)
        if len(sim.states) <= _MAX_PAIR_PLOTS:
            for (a, b), d in zip(pairs, horiz.tolist(), strict=True):
                cols.add(f"plots/separation/pairs/{a}-{b}", "scalar", t, value=d)
        if pairs:
            cols.add("plots/separation/horizontal", "scalar", t, value=float(horiz.min()))
            cols.add("plots/separation/3d", "scalar", t, value=float(full.min()))
            cols.add("plots/separation/commanded", "scalar", t, value=sim.setup.separation_m)
        if t >= self._next_flush_t:
            self._flush(t)

    def _flush(self, t: float) -> None:
        self.messages += self._columns.flush(self.rr, self.stream)
        self._next_flush_t = t + self.flush_period_s

    def _log_readings(self, sim: Simulation, i: int, readings: list) -> None:
        rr = self.rr
        for scan in sn.laser_scans(readings):
            k = self._scan_count[i]
            self._scan_count[i] = k + 1
            if k % self.scan_every:
                continue
            pts = sn.scan_returns(scan, sim.states[i], every=self.beam_every)
            self._log(f"world/scans/{i}", rr.Points3D(pts.astype(np.float32)))
        for sighting in sn.sightings(readings):
            self._log(
                "world/fugitive",
                rr.Points3D(
                    [np.asarray(sighting.position, dtype=np.float64)],
                    colors=[(255, 0, 0)],
                    radii=2.0,
                    labels=["fugitive"],
                ),
            )
            self._log(f"log/{i}", rr.TextLog("sighted the fugitive", level="WARN"))

    def _log_modes(self, sim: Simulation, t: float) -> None:
        rr = self.rr
        for i, agent in enumerate(sim.agents):
            # A fly stand-in keeps what its agent reported (``reported``).
            trs = getattr(agent, "transitions", None) or getattr(agent, "reported", None) or []
            for tr in trs[self._transitions[i] :]:
                self._time(tr.t)
                self._log(f"modes/{i}", rr.StateChange(state=[str(tr.target.value)]))
                src = "start" if tr.source is None else tr.source.value
                self._log(f"log/{i}", rr.TextLog(f"{src} -> {tr.target.value}: {tr.reason}"))
            self._transitions[i] = len(trs)
        self._time(t)

    def _log_plans(self, sim: Simulation, t: float) -> None:
        # Only the brains this loop holds (in fly, each agent process logs its own).
        for i, agent in enumerate(sim.agents):
            if getattr(agent, "height_map", None) is None:
                continue
            if self._maps[i] is None:
                self._maps[i] = AircraftMapLog(
                    self.stream,
                    i,
                    ground_m=float(sim.world.ground_m),
                    map_period_s=self.map_period_s,
                )
            self.messages += self._maps[i].plan(t, agent, float(sim.states[i].position[2]))

    def _log_team(self, sim: Simulation, t: float) -> None:
        rr = self.rr
        agents = sim.agents
        source = next((a for a in agents if getattr(a, "buildings", None) is not None), None)
        searched: set[int] = set()
        claims: dict[int, int | None] = {}
        for i, a in enumerate(agents):
            searched |= set(getattr(a, "searched", None) or ())
            claims[i] = getattr(a, "claim", None)
        for i, c in claims.items():
            if c != self._claims.get(i) and c is not None:
                self._log(f"log/{i}", rr.TextLog(f"claims building {c}"))
        for b in sorted(searched - self._searched):
            self._log("log/team", rr.TextLog(f"building {b} searched: empty"))
        if source is not None:
            boxes = sn.building_boxes(source.buildings)
            key = (
                len(boxes),
                frozenset(searched),
                tuple(sorted((k, v) for k, v in claims.items() if v is not None)),
            )
            if key != self._buildings_key:
                self._buildings_key = key
                claimed = {c for c in claims.values() if c is not None}
                z0 = float(sim.world.ground_m)
                centres, halves, quats, colours, labels = [], [], [], [], []
                for b in boxes:
                    h = b.height_m
                    centres.append([b.center_xy[0], b.center_xy[1], z0 + 0.5 * h])
                    halves.append([0.5 * b.length_m, 0.5 * b.width_m, 0.5 * h])
                    quats.append(rr.Quaternion(xyzw=sn.yaw_quaternion(b.heading_rad)))
                    status = (
                        "searched"
                        if b.id in searched
                        else ("claimed" if b.id in claimed else "unsearched")
                    )
                    colours.append(_STATUS_RGB[status])
                    labels.append(f"B{b.id} {status}")
                self._log(
                    "world/buildings",
                    rr.Boxes3D(
                        centers=centres,
                        half_sizes=halves,
                        quaternions=quats,
                        colors=colours,
                        labels=labels,
                    )
                    if boxes
                    else rr.Clear(recursive=False),
                )
        self._searched, self._claims = searched, claims
        team_cov = sim.recorder.coverage_curve[-1][1] if sim.recorder.coverage_curve else None
        if team_cov is not None:
            self._log("plots/coverage/team", rr.Scalars(float(team_cov)))
        counters = getattr(sim.network, "counters", None)
        for i, a in enumerate(agents):
            ac = getattr(a, "counters", None)
            if counters is not None and i < len(counters):
                c = counters[i]
                self._log(f"plots/radio/sent_bytes/{i}", rr.Scalars(float(c.sent_bytes)))
                self._log(
                    f"plots/radio/dropped_frames/{i}",
                    rr.Scalars(float(c.dropped_frames + c.lost_frames)),
                )
            if ac is not None:
                # One point per terrain update the aircraft sent, at its own time.
                log = ac.terrain_log
                for tt, cells, nbytes in log[self._terrain_seen.get(i, 0) :]:
                    self._columns.add(f"plots/radio/cells_per_terrain_update/{i}", "scalar",
                                      tt, value=float(cells))  # fmt: skip
                    self._columns.add(f"plots/radio/bytes_per_terrain_update/{i}", "scalar",
                                      tt, value=float(nbytes))  # fmt: skip
                self._terrain_seen[i] = len(log)
                self._log(
                    f"plots/radio/terrain_cells_received/{i}",
                    rr.Scalars(float(ac.terrain_cells_received)),
                )
                refused = ac.refused_unsigned + ac.refused_bad_signature + ac.refused_replay
                self._log(f"plots/radio/refused_frames/{i}", rr.Scalars(float(refused)))
