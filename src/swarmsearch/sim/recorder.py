"""The recorder: what the simulation remembers for results and figures.

It reads the truth trajectory and the agents' public state; agents never see it
(Mesa's split: reporters own the logging, the model does not know about them).
Histories are appended to lists and stacked into arrays at the end.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit
from numpy.typing import NDArray

from swarmsearch.agent import Agent, Mode
from swarmsearch.planning.aimpoint import MappingPlan
from swarmsearch.vehicles.state import State

TRAJECTORY_COLUMNS = ("t", "aircraft", "x", "y", "z", "vx", "vy", "vz", "yaw", "mode")


@dataclass
class VoronoiSnapshot:
    """One moment of mapping, for the paper's Figs. 3-4: what the agent planned on."""

    t: float
    aircraft: int
    plan: MappingPlan
    observed: NDArray[np.bool_]
    position_xy: NDArray[np.float64]


@njit(cache=True)
def _pair_distances(xyz, i, j):
    # Horizontal and 3D distance of each pair (i[k], j[k]) of rows of xyz (N, 3), m:
    # numpy's np.hypot(dx, dy) and np.sqrt((d * d).sum(axis=1)) (a left-to-right sum of
    # three), as one loop; the per-step numpy calls on a handful of pairs cost more
    # than the arithmetic.
    n = i.shape[0]
    d = np.empty(n)
    d3 = np.empty(n)
    for k in range(n):
        dx = xyz[i[k], 0] - xyz[j[k], 0]
        dy = xyz[i[k], 1] - xyz[j[k], 1]
        dz = xyz[i[k], 2] - xyz[j[k], 2]
        d[k] = np.hypot(dx, dy)
        d3[k] = np.sqrt(dx * dx + dy * dy + dz * dz)
    return d, d3


@dataclass
class Recorder:
    """Trajectories, coverage and mode history of a run.

    Attributes
    ----------
    n_aircraft : int
    snapshot_coverage : float
        The Voronoi snapshot is taken at the first plan whose team coverage reaches this.
    """

    n_aircraft: int
    snapshot_coverage: float = 0.35
    rows: list[tuple] = field(default_factory=list)
    coverage_curve: list[tuple[float, float]] = field(default_factory=list)
    distance_flown_m: NDArray[np.float64] = field(init=False)
    snapshot: VoronoiSnapshot | None = None
    separation_m: float = 22.86
    min_separation_m: float = float("inf")
    time_below_separation_s: float = 0.0
    min_separation_3d_m: float = float("inf")
    time_below_separation_3d_s: float = 0.0
    separation_rows: list[tuple] = field(default_factory=list)
    _last_xyz: list[NDArray[np.float64] | None] = field(init=False)
    _sep_step: int = 0
    _pairs: dict[int, tuple[NDArray[np.int64], NDArray[np.int64]]] = field(
        init=False, default_factory=dict
    )

    def __post_init__(self) -> None:
        self.distance_flown_m = np.zeros(self.n_aircraft)
        self._last_xyz = [None] * self.n_aircraft

    def record_motion(self, states: list[State]) -> None:
        """Accumulate distance flown (called every dynamics step)."""
        for i, s in enumerate(states):
            last = self._last_xyz[i]
            if last is not None:
                self.distance_flown_m[i] += float(np.linalg.norm(s.position - last))
            self._last_xyz[i] = s.position

    def record_separation(
        self, t: float, states: list[State], dt: float, airborne: list[bool] | None = None
    ) -> None:
        """Track the closest pair's distance (every step) and sample all pairs.

        Two measures: the horizontal distance (the paper's Fig. 14, and what the
        separation rule keeps when the link works) and the 3D distance, which also
        counts the vertical separation of the altitude layers a silent link sends the
        aircraft to (two aircraft a layer apart are separated whatever their
        horizontal positions). The sampled rows are horizontal.

        ``airborne`` (optional, one flag per aircraft): an aircraft that has left the
        airspace (landed by its failsafe) is in no pair; its sampled distances are nan.
        """
        n = len(states)
        if n < 2:
            return
        xyz = np.array([s.position for s in states])
        pairs = self._pairs.get(n)
        if pairs is None:  # the same pairs every step: numpy builds them in 0.1 ms
            pairs = self._pairs[n] = np.triu_indices(n, 1)
        i, j = pairs
        d, d3s = _pair_distances(xyz, i, j)
        if airborne is not None and not all(airborne):
            up = np.asarray(airborne, dtype=bool)
            both = up[i] & up[j]
            d = np.where(both, d, np.nan)
            if not both.any():
                return
            dmin = float(np.nanmin(d))
            d3 = float(d3s[both].min())
        else:
            dmin = float(d.min())
            d3 = float(d3s.min())
        self.min_separation_m = min(self.min_separation_m, dmin)
        if dmin < self.separation_m:
            self.time_below_separation_s += dt
        self.min_separation_3d_m = min(self.min_separation_3d_m, d3)
        if d3 < self.separation_m:
            self.time_below_separation_3d_s += dt
        self._sep_step += 1
        if self._sep_step % 5 == 1:
            self.separation_rows.append((t, *d.tolist()))

    def record_states(self, t: float, states: list[State], agents: list[Agent]) -> None:
        """Append one trajectory row per aircraft."""
        for i, (s, a) in enumerate(zip(states, agents, strict=True)):
            p, v = s.position, s.velocity
            self.rows.append((t, i, p[0], p[1], p[2], v[0], v[1], v[2], s.yaw, a.mode.value))

    def record_plan(self, t: float, agents: list[Agent]) -> float:
        """Append the team's coverage (union of own-ship observed masks); returns it."""
        observed = agents[0].observed_area().copy()
        for a in agents[1:]:
            observed |= a.observed_area()
        fraction = float(observed.mean())
        self.coverage_curve.append((t, fraction))
        if self.snapshot is None and fraction >= self.snapshot_coverage:
            for a in agents:
                plan = a.last_plan
                if a.mode is Mode.MAP and plan is not None and len(plan.nodes_xy) > 0:
                    assert a.estimate is not None
                    self.snapshot = VoronoiSnapshot(
                        t, a.id, plan, a.observed_area().copy(), a.estimate.position[:2].copy()
                    )
                    break
        return fraction

    def trajectory_array(self) -> NDArray[np.float64]:
        """Trajectory as an (n, 9) float array (the mode column left out)."""
        if not self.rows:
            return np.zeros((0, 9))
        return np.array([r[:9] for r in self.rows], dtype=float)

    def trajectory_modes(self) -> list[str]:
        return [r[9] for r in self.rows]
