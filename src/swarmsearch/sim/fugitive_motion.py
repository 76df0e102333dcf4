"""A fugitive who moves (``--fugitive-moves``): the truth side of his running.

The paper's fugitive stays in one building; this one may run to another when nobody
can see him go (issue 15 item 4; docs/fugitive.md). The rules, all on the truth:

- **When he decides.** While hidden in a building he decides to run at the times of
  a Poisson process of rate ``FugitiveSpec.move_rate_per_s`` (the waits drawn from his
  own motion stream, so the same seed gives the same run).
- **Where to.** A building drawn uniformly among the others whose centre lies within
  ``move_range_m`` of his own building's centre (the nearest other one if none), and a
  truth raster cell inside it, as his first hiding spot was drawn.
- **Only unseen.** He goes only if no aircraft is within his surrender radius
  (horizontally: it would flush him out) and no aircraft sees the start of his path:
  the first point of it in the open, ``eye_height_m`` above the ground. Otherwise he
  stays and waits for his next decision.
- **How.** He runs at ``speed_mps`` on the ground along the straight line from his
  spot to the new one, through any building in the way as if through its doors (under
  a roof nobody sees him).
- **Seen only in the open.** An aircraft sees him when its sensor is within the
  sensor's range (the laser's ``max_range_m``, 200 ft) of the point ``eye_height_m``
  above the ground where he stands and a ray from the sensor to that point meets no
  truth surface on the way (:func:`~swarmsearch.sensors.raycast.cast_rays` over the
  truth DSM). Under a roof or a tree's crown the point is below the surface and the
  ray stops short: he is hidden. The sensor is taken as looking all round (the
  aircraft's operator or a camera would look for a running man; the laser's fan alone
  would not). The first aircraft that sees him finds him (``found_by``); every
  aircraft that sees him gets a :class:`~swarmsearch.sensors.readings.Sighting`, at
  most one per ``sighting_period_s``, placed with its navigation estimate.
- **Inside a building** he is found as the paper's fugitive (an aircraft in SEARCH
  within his surrender radius, :meth:`~swarmsearch.sim.fugitive.Fugitive.
  surrender_check`), only while he is not running.
- **After he is found** the same rules hold (he runs again if nobody sees him go), and
  the run goes on ``hold_s`` after the find: the share of that time in which an
  aircraft kept him in sight (saw him in the open, or hovered within his surrender
  radius while he hid) is the result's ``in_sight_fraction``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from swarmsearch.agent import Agent
from swarmsearch.sensors.dsm_bounds import surface_bounds
from swarmsearch.sensors.raycast import cast_rays
from swarmsearch.sensors.readings import Sighting
from swarmsearch.sim.navigation import NavigationEstimator
from swarmsearch.vehicles.state import State
from swarmsearch.world import World
from swarmsearch.world.raster import NO_BUILDING

__all__ = ["EYE_HEIGHT_M", "FugitiveMotion", "hiding_spot"]

EYE_HEIGHT_M = 1.5
"""The point of him an aircraft must see, m above the ground (a standing man's chest)."""

_LOS_TOLERANCE_M = 0.25
"""A ray that stops this close short of him still sees him (the DSM's cell rounding)."""


def hiding_spot(world: World, building: int, rng: np.random.Generator) -> tuple[float, float]:
    """A truth raster cell inside ``building`` drawn from ``rng``, world ENU m.

    A building too small to reach a raster cell centre gives its centroid (no draw).
    """
    rows, cols = np.nonzero(world.building_id == building)
    if len(rows) == 0:
        b = world.scenario.buildings[building]
        return float(b.centroid[0]), float(b.centroid[1])
    k = int(rng.integers(len(rows)))
    x, y = world.grid.cell_to_world(rows[k], cols[k])
    return float(x), float(y)


class FugitiveMotion:
    """The running of one run's fugitive (see the module docstring for the rules).

    Parameters
    ----------
    fugitive : Fugitive
        The fugitive whose position and building this moves (``fugitive.xy``,
        ``fugitive.building``) and whose find it records.
    rng : numpy.random.Generator
        His motion stream (the run's, :class:`~swarmsearch.sim.build.Streams`).
    sensor_range_m : float
        How far an aircraft's sensor sees him, m.
    eye_height_m : float
        The height above the ground of the point that must be seen, m.
    sighting_period_s : float
        At most one sighting per aircraft this often while it sees him, s.

    Attributes
    ----------
    running : bool
        Whether he is on his way between buildings now.
    moves, refused : int
        Runs started, and decisions given up because an aircraft could see him go.
    time_in_open_s : float
        Time spent in the open (no building over him), s.
    found_how : str or None
        ``"open"`` (seen running) or ``"inside"`` (flushed out of a building).
    path : list of dict
        His buildings and when he reached them: ``{"t", "building"}``, the first at 0.
    """

    def __init__(
        self,
        fugitive: Any,
        rng: np.random.Generator,
        *,
        sensor_range_m: float,
        eye_height_m: float = EYE_HEIGHT_M,
        sighting_period_s: float = 1.0,
    ) -> None:
        self.fugitive = fugitive
        self.world: World = fugitive.world
        spec = self.world.scenario.fugitive
        self.speed_mps = spec.speed_mps
        self.rate_per_s = spec.move_rate_per_s
        self.range_m = spec.move_range_m
        self.hold_s = spec.hold_s
        self.rng = rng
        self.sensor_range_m = float(sensor_range_m)
        self.eye_height_m = float(eye_height_m)
        self.sighting_period_s = float(sighting_period_s)
        self._bounds = surface_bounds(self.world.dsm)
        self.running = False
        self._from = np.zeros(2)
        self._to = np.zeros(2)
        self._length = 0.0
        self._done_m = 0.0
        self._target: int | None = None
        self._target_xy: tuple[float, float] | None = None
        self._last_sighting: dict[int, float] = {}
        self.next_decision_t = self._wait(0.0)
        self.moves = 0
        self.refused = 0
        self.time_in_open_s = 0.0
        self.sightings = 0
        self.found_how: str | None = None
        self.path: list[dict[str, Any]] = (
            [] if fugitive.building is None else [{"t": 0.0, "building": fugitive.building}]
        )
        self._hold_steps = 0
        self._in_sight_steps = 0

    # -- the rules ------------------------------------------------------------------
    def _wait(self, t: float) -> float:
        """The next decision time after ``t`` (s): an exponential wait of his rate."""
        if self.rate_per_s <= 0.0:
            return math.inf
        return t + float(self.rng.exponential(1.0 / self.rate_per_s))

    def destination(self) -> int | None:
        """The building he would run to now, drawn from his stream (None: no other)."""
        b = self.fugitive.building
        buildings = self.world.scenario.buildings
        others = [k for k in range(len(buildings)) if k != b]
        if b is None or not others:
            return None
        c = np.asarray(buildings[b].centroid, dtype=float)
        dist = {k: float(np.hypot(*(np.asarray(buildings[k].centroid) - c))) for k in others}
        near = [k for k in others if dist[k] <= self.range_m]
        if not near:
            return min(others, key=lambda k: (dist[k], k))
        return near[int(self.rng.integers(len(near)))]

    def exit_point(self, start: np.ndarray, end: np.ndarray) -> np.ndarray:
        """The first point of the straight path ``start`` -> ``end`` (m) in the open."""
        length = float(np.hypot(*(end - start)))
        step = 0.5 * self.world.grid.resolution
        n = max(2, math.ceil(length / step) + 1)
        s = np.linspace(0.0, 1.0, n)
        pts = start[None, :] + s[:, None] * (end - start)[None, :]
        open_ = self.world.building_at(pts) == NO_BUILDING
        k = int(np.argmax(open_)) if open_.any() else n // 2
        return pts[k]

    def seen_by(
        self, xy: np.ndarray, states: Sequence[State], agents: Sequence[Agent]
    ) -> list[int]:
        """The aircraft whose sensor sees the point ``eye_height_m`` over ``xy`` (m).

        Within the sensor's range and with a clear ray over the truth DSM; index order.
        """
        ground = float(self.world.ground_height(xy))
        target = np.array([xy[0], xy[1], ground + self.eye_height_m])
        out = []
        for i, (s, a) in enumerate(zip(states, agents, strict=True)):
            if not getattr(a, "alive", True):
                continue
            d = target - s.position
            dist = float(np.linalg.norm(d))
            if dist > self.sensor_range_m:
                continue
            if dist < 1e-6:
                out.append(i)
                continue
            hit = cast_rays(
                self.world.dsm,
                self.world.grid,
                s.position,
                (d / dist)[None, :],
                dist + 1.0,
                outside_height=self.world.ground_m,
                bounds=self._bounds,
            )[0]
            if math.isnan(hit) or hit >= dist - _LOS_TOLERANCE_M:
                out.append(i)
        return out

    def _near(
        self, xy: tuple[float, float], states: Sequence[State], agents: Sequence[Agent]
    ) -> bool:
        """Whether an aircraft is within his surrender radius of ``xy``, horizontally."""
        r = self.fugitive.radius_m
        return any(
            getattr(a, "alive", True)
            and math.hypot(s.position[0] - xy[0], s.position[1] - xy[1]) <= r
            for s, a in zip(states, agents, strict=True)
        )

    def _decide(self, t: float, states: Sequence[State], agents: Sequence[Agent]) -> None:
        """A decision time: run to another building if nobody can see him go."""
        f = self.fugitive
        self.next_decision_t = self._wait(t)
        target = self.destination()
        if target is None or f.xy is None:
            return
        spot = hiding_spot(self.world, target, self.rng)
        start, end = np.array(f.xy, dtype=float), np.array(spot, dtype=float)
        if self._near(f.xy, states, agents) or self.seen_by(
            self.exit_point(start, end), states, agents
        ):
            self.refused += 1
            return
        self.running = True
        self.moves += 1
        self._from, self._to = start, end
        self._length = float(np.hypot(*(end - start)))
        self._done_m = 0.0
        self._target, self._target_xy = target, spot

    # -- the step -------------------------------------------------------------------
    def step(
        self,
        t: float,
        dt: float,
        states: Sequence[State],
        agents: Sequence[Agent],
        navigators: Sequence[NavigationEstimator],
    ) -> list[tuple[int, Sighting]]:
        """Advance him one step of ``dt`` s to time ``t``; the sightings it gives.

        Returns ``(aircraft index, sighting)`` pairs for the aircraft's agents.
        """
        f = self.fugitive
        if f.xy is None:
            return []
        out: list[tuple[int, Sighting]] = []
        seen: list[int] = []
        if self.running:
            self._done_m = min(self._length, self._done_m + self.speed_mps * dt)
            if self._done_m >= self._length:
                # Arrived: hidden again, in the new building.
                self.running = False
                f.xy, f.building = self._target_xy, self._target
                self.path.append({"t": t, "building": self._target})
                self.next_decision_t = max(self.next_decision_t, self._wait(t))
            else:
                u = self._done_m / self._length if self._length > 0 else 1.0
                xy = self._from + u * (self._to - self._from)
                f.xy = (float(xy[0]), float(xy[1]))
                if int(self.world.building_at(xy)) == NO_BUILDING:
                    self.time_in_open_s += dt
                    seen = self.seen_by(xy, states, agents)
                    out = self._sightings(t, xy, seen, navigators)
        elif t >= self.next_decision_t:
            self._decide(t, states, agents)
        if f.found_time_s is not None:
            self._hold_steps += 1
            if seen or (not self.running and self._near(f.xy, states, agents)):
                self._in_sight_steps += 1
        return out

    def _sightings(
        self, t: float, xy: np.ndarray, seen: list[int], navigators: Sequence[NavigationEstimator]
    ) -> list[tuple[int, Sighting]]:
        f = self.fugitive
        out = []
        for i in seen:
            if f.found_by is None:
                f.found_time_s, f.found_by = t, i
                self.found_how = "open"
            if t - self._last_sighting.get(i, -math.inf) >= self.sighting_period_s - 1e-9:
                self._last_sighting[i] = t
                ground = float(self.world.ground_height(xy))
                where = navigators[i].place(np.array([xy[0], xy[1], ground]))
                out.append((i, Sighting(t, where)))
                self.sightings += 1
        return out

    # -- the run's end ---------------------------------------------------------------
    def hold_over(self, t: float) -> bool:
        """Whether the run may end at ``t`` (s): not found, or held ``hold_s`` since."""
        found = self.fugitive.found_time_s
        return found is None or t >= found + self.hold_s - 1e-9

    def to_dict(self) -> dict[str, Any]:
        """The ``fugitive.moving`` block of ``result.json``."""
        f = self.fugitive
        if f.found_by is not None and self.found_how is None:
            self.found_how = "inside"
        return {
            "speed_mps": self.speed_mps,
            "move_rate_per_s": self.rate_per_s,
            "move_range_m": self.range_m,
            "sensor_range_m": self.sensor_range_m,
            "hold_s": self.hold_s,
            "moves": self.moves,
            "refused_seen": self.refused,
            "time_in_open_s": self.time_in_open_s,
            "sightings": self.sightings,
            "found": f.found_by is not None,
            "found_how": self.found_how,
            "found_time_s": f.found_time_s,
            "running_at_end": self.running,
            "path": list(self.path),
            "in_sight_fraction": (
                self._in_sight_steps / self._hold_steps if self._hold_steps else None
            ),
        }
