"""The mission as a PettingZoo ``ParallelEnv``: one agent per aircraft (docs/rl.md).

Each environment step is one plan period of the aircraft (``1 / plan_rate_hz`` s of
simulated time, 1 s by default): the actions are set, then the real simulation
(:func:`~swarmsearch.sim.build.build_simulation`) runs ``sim.step()`` for one plan
period, whose first dynamics step is every aircraft's plan tick, where the action is
used. So an action is taken at the aircraft's next decision, and the observation
returned is the state just before the decision after it.

Agents ``"aircraft_0"``, ``"aircraft_1"``, ...; for each:

Observation (a ``gymnasium.spaces.Dict``; only what that aircraft's agent knows, never
the truth):

- ``"observed"``: its observed mask of the search area, int8 (R, C), 1 = observed
  (row 0 south);
- ``"height"``: its own top-surface map over the area, float32 (R, C), m, 0 where
  unobserved (the agent's :meth:`~swarmsearch.agent.agent.Agent.area_heights`);
- ``"pose"``: its navigation estimate (x, y, z, yaw), float32 (4,), m and rad (before
  the first estimate, at t = 0: the scenario's take-off pose, a mission input);
- ``"velocity"``: its estimated velocity, float32 (3,), m/s;
- ``"mode"``: its mode's index in :class:`~swarmsearch.agent.modes.Mode` (MAP = 0);
- ``"teammates"``: float32 (N, 5), row ``j`` what it last heard from aircraft ``j``
  (its own row zeros): heard (0/1), x, y (m, its last state report), the report's
  age (s, capped at the time limit) and still mapping (0/1);
- ``"buildings"``: float32 (B, 4), row ``k`` its own list's ``k``-th hiding place
  (its detection or the list it received; ``B = max_buildings``): known (0/1), x, y
  (m, the centre) and searched (0/1); all zeros before the list exists;
- ``"messages"``: messages received so far, float32 (1,);
- ``"time"``: simulated time, float32 (1,), s.

Action (a ``gymnasium.spaces.Dict``):

- ``"aimpoint"``: ``Box`` (2,) float32, world (x, y) in m over the search area
  (clipped into it), handed to the aircraft through an
  :class:`~swarmsearch.rl.external.ExternalStrategy`; used while the aircraft maps
  (mode MAP);
- ``"building"``: ``Discrete(B + 1)``: 0 leaves the choice of the next place to search
  to the aircraft's own rule (the paper's greedy-with-exceptions); ``k >= 1`` asks for
  row ``k - 1`` of the observation's ``"buildings"``. Used when the aircraft chooses
  (mode SELECT_NEXT); a place it may not take (no such row, already searched, or
  legitimately claimed by another aircraft) is left to the own rule.

The end of mapping (the shared end rule), the building detection, the stand-offs, the
perimeter loops and the separation stay the aircraft's own.

Reward (the same for every agent: a team reward): ``-period_s`` per step (-1 per
simulated second) and ``+found_bonus`` on the step the fugitive is found.

Termination: an agent is *terminated* when its aircraft reaches a terminal mode
(CORRAL: found him; LOITER: searched everything); all are *truncated* when the
simulated time reaches ``max_time_s``. Finished agents leave :attr:`agents`; their
aircraft go on flying by their own rules while the others finish.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from swarmsearch.agent.modes import Mode
from swarmsearch.rl.external import ExternalStrategy
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec
from swarmsearch.sim.simulation import Simulation

__all__ = ["SwarmSearchEnv"]

_MODES = list(Mode)


class SwarmSearchEnv(ParallelEnv):
    """The search mission, one agent per aircraft, on the real simulation.

    Parameters
    ----------
    spec : RunSpec, optional
        The mission (default ``RunSpec(scenario="tiny", aircraft=2, max_time_s=300)``);
        its ``seed`` is the default seed, replaced by ``reset(seed=...)``; its
        ``strategy`` is irrelevant (the agents choose the aimpoints).
    found_bonus : float, keyword-only
        Reward to every agent on the step the fugitive is found (default 100).
    max_buildings : int, keyword-only
        ``B``: rows of the ``"buildings"`` observation and choices of the
        ``"building"`` action (default 32; places beyond are left to the own rule).
    """

    metadata: ClassVar[dict[str, Any]] = {"name": "swarmsearch_v0", "render_modes": []}

    def __init__(
        self, spec: RunSpec | None = None, *, found_bonus: float = 100.0, max_buildings: int = 32
    ) -> None:
        self.spec = RunSpec(scenario="tiny", aircraft=2, max_time_s=300.0) if spec is None else spec
        if not isinstance(self.spec, RunSpec):
            raise ValueError(f"spec must be a RunSpec, got {type(self.spec).__name__}")
        self.found_bonus = float(found_bonus)
        if not (isinstance(max_buildings, int) and max_buildings >= 1):
            raise ValueError(f"max_buildings must be an int >= 1, got {max_buildings!r}")
        self.max_buildings = max_buildings
        self.render_mode = None
        # One build fixes the team, the area and the plan period (the spaces).
        probe = build_simulation(self.spec)
        self._n = len(probe.agents)
        self.possible_agents = [f"aircraft_{i}" for i in range(self._n)]
        self.agents: list[str] = []
        first = probe.agents[0]
        self._area = first.area_grid
        self.period_s = 1.0 / first.config.plan_rate_hz
        self._steps_per_period = max(1, round(self.period_s / probe.config.dt_s))
        self.max_time_s = float(self.spec.max_time_s)
        self._seed = self.spec.seed
        self.sim: Simulation | None = None
        self._external: list[ExternalStrategy] = []
        self._building: list[int] = []  # each aircraft's "building" action (0: own rule)
        self._found = False

    # -- spaces (one object per agent, as PettingZoo asks) -----------------------------
    @functools.cache  # noqa: B019 - one env, a handful of agents
    def observation_space(self, agent: str) -> spaces.Dict:
        rows, cols = self._area.shape
        big = np.float32(np.finfo(np.float32).max)
        return spaces.Dict(
            {
                "observed": spaces.Box(0, 1, (rows, cols), np.int8),
                "height": spaces.Box(-big, big, (rows, cols), np.float32),
                "pose": spaces.Box(-big, big, (4,), np.float32),
                "velocity": spaces.Box(-big, big, (3,), np.float32),
                "mode": spaces.Discrete(len(_MODES)),
                "teammates": spaces.Box(-big, big, (self._n, 5), np.float32),
                "buildings": spaces.Box(-big, big, (self.max_buildings, 4), np.float32),
                "messages": spaces.Box(0, big, (1,), np.float32),
                "time": spaces.Box(0, big, (1,), np.float32),
            }
        )

    @functools.cache  # noqa: B019
    def action_space(self, agent: str) -> spaces.Dict:
        lo, hi = self._area_bounds()
        return spaces.Dict(
            {
                "aimpoint": spaces.Box(
                    lo.astype(np.float32), hi.astype(np.float32), (2,), np.float32
                ),
                "building": spaces.Discrete(self.max_buildings + 1),
            }
        )

    def _area_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The search area's (x, y) extent, m: the aimpoints' range."""
        g = self._area
        lo = np.asarray(g.origin, dtype=float)
        return lo, lo + np.asarray(g.shape[::-1], dtype=float) * g.resolution

    # -- the episode -------------------------------------------------------------------
    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, dict[str, Any]], dict[str, dict[str, Any]]]:
        """A fresh mission at t = 0 (seed: the run seed, kept for later resets)."""
        if seed is not None:
            self._seed = int(seed)
        spec = dataclasses.replace(self.spec, seed=self._seed)
        self.sim = build_simulation(spec)
        self._external = []
        self._building = [0] * self._n
        for i, agent in enumerate(self.sim.agents):
            ext = ExternalStrategy(agent.area_grid, agent.config.aimpoint)
            agent.use_mapping_planner(ext)
            agent.use_search_chooser(functools.partial(self._choose_building, i))
            self._external.append(ext)
        self._found = False
        self.agents = list(self.possible_agents)
        obs = {a: self._observe(i) for i, a in enumerate(self.possible_agents)}
        return obs, {a: self._info(i) for i, a in enumerate(self.possible_agents)}

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """Set the live agents' aimpoints, fly one plan period, report."""
        sim = self.sim
        if sim is None:
            raise RuntimeError("call reset() before step()")
        live = list(self.agents)
        for name, action in actions.items():
            if name in live:
                i = self.possible_agents.index(name)
                self._external[i].set_target(action["aimpoint"])
                self._building[i] = int(action["building"])
        for _ in range(self._steps_per_period):
            if sim.t >= self.max_time_s - 1e-9:
                break
            sim.step()
        found_now = sim.found_by is not None and not self._found
        self._found |= found_now
        reward = -self.period_s + (self.found_bonus if found_now else 0.0)
        out_of_time = sim.t >= self.max_time_s - 1e-9
        obs, rew, term, trunc, info = {}, {}, {}, {}, {}
        for name in live:
            i = self.possible_agents.index(name)
            obs[name] = self._observe(i)
            rew[name] = reward
            term[name] = bool(sim.agents[i].mode.terminal)
            trunc[name] = out_of_time and not term[name]
            info[name] = self._info(i)
        self.agents = [a for a in live if not (term[a] or trunc[a])]
        return obs, rew, term, trunc, info

    def close(self) -> None:
        self.sim = None

    def _choose_building(
        self, i: int, t: float, buildings: list[Any], searched: set[int]
    ) -> int | None:
        """Aircraft ``i``'s search choice from its ``"building"`` action (None: own rule)."""
        k = self._building[i] - 1
        return buildings[k].id if 0 <= k < len(buildings) else None

    # -- what one agent knows ----------------------------------------------------------
    def _observe(self, i: int) -> dict[str, Any]:
        sim = self.sim
        assert sim is not None
        agent = sim.agents[i]
        observed = agent.observed_area()
        heights = np.where(observed, np.nan_to_num(agent.area_heights()), 0.0)
        est = agent.estimate
        if est is None:  # t = 0: the take-off pose the mission gives it
            start = sim.world.scenario.aircraft[i]
            pose = [*start.position, start.heading_rad]
            velocity = [0.0, 0.0, 0.0]
        else:
            pose = [*est.position, est.yaw]
            velocity = list(est.velocity)
        mates = np.zeros((self._n, 5), np.float32)
        for ship in agent.team:
            j = ship.aircraft_id
            if j == i or not 0 <= j < self._n or ship.position is None:
                continue
            age = sim.t - (ship.state_t if ship.state_t is not None else ship.heard_t)
            mates[j] = (1.0, ship.position[0], ship.position[1],
                        min(max(age, 0.0), self.max_time_s), float(ship.mapping))  # fmt: skip
        places = np.zeros((self.max_buildings, 4), np.float32)
        mission = agent.mission
        for k, b in enumerate((mission.buildings or [])[: self.max_buildings]):
            places[k] = (1.0, b.center_xy[0], b.center_xy[1], float(b.id in mission.searched))
        return {
            "observed": observed.astype(np.int8),
            "height": heights.astype(np.float32),
            "pose": np.asarray(pose, np.float32),
            "velocity": np.asarray(velocity, np.float32),
            "mode": _MODES.index(agent.mode),
            "teammates": mates,
            "buildings": places,
            "messages": np.array([agent.counters.messages_received], np.float32),
            "time": np.array([sim.t], np.float32),
        }

    def _info(self, i: int) -> dict[str, Any]:
        sim = self.sim
        assert sim is not None
        agent = sim.agents[i]
        return {
            "t": sim.t,
            "mode": agent.mode.value,
            "coverage": float(np.mean(agent.observed_area())),
            "plans": self._external[i].plans if self._external else 0,
        }
