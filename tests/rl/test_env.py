"""The mission as a PettingZoo ParallelEnv: PettingZoo's own API test, determinism for a
seed, and observations that hold only what each aircraft knows."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from pettingzoo.test import parallel_api_test

from swarmsearch.agent.modes import Mode
from swarmsearch.rl.env import SwarmSearchEnv
from swarmsearch.rl.external import ExternalStrategy
from swarmsearch.sim.runspec import RunSpec


def make_env(max_time_s: float = 40.0, aircraft: int = 2) -> SwarmSearchEnv:
    return SwarmSearchEnv(RunSpec(scenario="tiny", aircraft=aircraft, max_time_s=max_time_s))


def test_pettingzoos_parallel_api_test_passes():
    env = make_env(max_time_s=30.0)
    parallel_api_test(env, num_cycles=40)  # 30 s: truncated at cycle 30, inside the 40


def fixed_episode(seed: int, steps: int = 15):
    env = make_env()
    obs, _ = env.reset(seed=seed)
    lo, hi = env._area_bounds()
    corners = [lo + 0.2 * (hi - lo), hi - 0.2 * (hi - lo)]
    trace = []
    for k in range(steps):
        actions = {
            a: {"aimpoint": corners[(k // 5 + n) % 2], "building": 0}
            for n, a in enumerate(env.agents)
        }
        obs, rew, term, trunc, _ = env.step(actions)
        trace.append((obs, rew, term, trunc))
    states = [s.position.copy() for s in env.sim.states]
    return trace, states, env


def test_an_episode_with_fixed_actions_is_deterministic_for_a_seed():
    a, pos_a, _ = fixed_episode(seed=3)
    b, pos_b, _ = fixed_episode(seed=3)
    for (oa, ra, ta, ua), (ob, rb, tb, ub) in zip(a, b, strict=True):
        assert ra == rb and ta == tb and ua == ub
        for name in oa:
            for key in oa[name]:
                np.testing.assert_array_equal(oa[name][key], ob[name][key])
    np.testing.assert_array_equal(pos_a, pos_b)


def test_the_actions_are_the_aimpoints_flown():
    trace, _, env = fixed_episode(seed=0, steps=5)  # the first corner throughout
    lo, hi = env._area_bounds()
    target = lo + 0.2 * (hi - lo)
    agent = env.sim.agents[0]
    assert isinstance(agent.mapping, ExternalStrategy) and agent.mapping.plans >= 5
    if agent.mode is Mode.MAP:  # the aircraft's announced aimpoint is the action, clipped
        np.testing.assert_allclose(agent._map_area.aimpoint, target, atol=1e-9)
    rewards = [r["aircraft_0"] for _, r, _, _ in trace]
    assert rewards == [-1.0] * 5  # -1 per simulated second, nobody found yet


def test_observations_hold_the_agents_own_maps_not_the_truth():
    trace, _, env = fixed_episode(seed=1, steps=10)
    sim = env.sim
    last = trace[-1][0]
    for i, name in enumerate(env.possible_agents):
        o = last[name]
        agent = sim.agents[i]
        seen = agent.observed_area()
        assert env.observation_space(name).contains(o)
        np.testing.assert_array_equal(o["observed"], seen.astype(np.int8))
        own = np.where(seen, np.nan_to_num(agent.area_heights()), 0.0).astype(np.float32)
        np.testing.assert_array_equal(o["height"], own)
        assert 0 < seen.sum() < seen.size  # mapping under way: some cells unknown
        # Not the truth: the world's surface over the same cells differs where unobserved.
        rows, cols = np.nonzero(~seen)
        xy = agent.area_grid.cell_to_world(rows, cols).reshape(-1, 2)
        truth = sim.world.surface_height(xy)
        assert np.any(np.abs(truth - o["height"][rows, cols]) > 0.5)
        # The pose is the navigation estimate, the teammate table what was heard.
        np.testing.assert_allclose(o["pose"][:3], agent.estimate.position, rtol=1e-6)
        j = 1 - i
        ship = agent.team[j]
        assert o["teammates"][j, 0] == 1.0
        np.testing.assert_allclose(o["teammates"][j, 1:3], ship.position[:2], rtol=1e-6)


def test_the_random_policy_example_runs_episodes_to_their_end(capsys):
    from swarmsearch.rl.random_policy import main

    assert main(["--episodes", "2", "--max-time", "20", "--aircraft", "1"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 2 and all("over 20 steps (20 s)" in line for line in lines)


def search_order(choice: int) -> tuple[list[int], list[int]]:
    """One aircraft, nobody hiding: its search order when it always asks for row
    ``choice - 1`` of its building list (0: its own rule), and the list's ids."""
    env = SwarmSearchEnv(RunSpec(scenario="tiny", aircraft=1, fugitive="none", max_time_s=600.0))
    env.reset(seed=0)
    lo, hi = env._area_bounds()
    rng = np.random.default_rng(0)  # random aimpoints map the tiny town (the same in both)
    while env.agents:
        aim = rng.uniform(lo, hi)
        env.step({"aircraft_0": {"aimpoint": aim, "building": choice}})
    mission = env.sim.agents[0].mission
    assert mission.buildings, "the tiny town has buildings"
    return list(mission.search_order), [b.id for b in mission.buildings]


def test_the_building_action_picks_the_next_place_to_search():
    own, ids = search_order(0)
    assert sorted(own) == sorted(ids)  # searched everything, then LOITER
    last = len(ids)  # ask for the last row first, then (once searched) the own rule
    assert own[0] != ids[last - 1]  # the own rule would start elsewhere
    asked, _ = search_order(last)
    assert asked[0] == ids[last - 1]
    assert sorted(asked) == sorted(ids)
