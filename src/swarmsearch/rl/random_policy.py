"""Evaluate a random policy on the environment: the short example of docs/rl.md.

``python -m swarmsearch.rl.random_policy --episodes 3 --max-time 120`` flies each
episode with uniformly random aimpoints (the action spaces' own ``sample``) and prints
each episode's return, length and how it ended; a learner replaces
:func:`random_policy` with its own.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from swarmsearch.rl.env import SwarmSearchEnv
from swarmsearch.sim.runspec import RunSpec

__all__ = ["evaluate", "main", "random_policy"]

Policy = Callable[[SwarmSearchEnv, dict[str, Any]], dict[str, np.ndarray]]


def random_policy(env: SwarmSearchEnv, obs: dict[str, Any]) -> dict[str, np.ndarray]:
    """A uniformly random aimpoint for every live agent (the action spaces' samples)."""
    return {a: env.action_space(a).sample() for a in env.agents}


def evaluate(env: SwarmSearchEnv, policy: Policy, *, episodes: int, seed: int = 0) -> list[dict]:
    """Run ``episodes`` episodes (seeds ``seed``, ``seed + 1``, ...) of ``policy``.

    Returns
    -------
    list of dict
        Per episode: ``seed``, ``return`` (the team reward summed over steps, as any one
        agent got it), ``steps``, ``t`` (simulated s), ``modes`` (each aircraft's final
        mode) and ``found`` (whether the fugitive was found).
    """
    out = []
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        for i, a in enumerate(env.possible_agents):
            env.action_space(a).seed(seed + k + 1000 * i)  # the random actions repeat too
        total, steps = 0.0, 0
        while env.agents:
            obs, rew, _, _, _ = env.step(policy(env, obs))
            total += max(rew.values())
            steps += 1
        sim = env.sim
        assert sim is not None
        out.append(
            {
                "seed": seed + k,
                "return": total,
                "steps": steps,
                "t": sim.t,
                "modes": [agent.mode.value for agent in sim.agents],
                "found": sim.found_by is not None,
            }
        )
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """The example's command line (``--episodes``, ``--max-time``, ``--aircraft``, ...)."""
    p = argparse.ArgumentParser(prog="python -m swarmsearch.rl.random_policy")
    p.add_argument("--scenario", default="tiny")
    p.add_argument("--aircraft", type=int, default=2)
    p.add_argument("--episodes", type=int, default=3)
    p.add_argument("--max-time", type=float, default=120.0, metavar="S")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    spec = RunSpec(scenario=args.scenario, aircraft=args.aircraft, max_time_s=args.max_time)
    env = SwarmSearchEnv(spec)
    for ep in evaluate(env, random_policy, episodes=args.episodes, seed=args.seed):
        print(
            f"seed {ep['seed']}: return {ep['return']:.0f} over {ep['steps']} steps "
            f"({ep['t']:.0f} s), modes {', '.join(ep['modes'])}, "
            f"{'found' if ep['found'] else 'not found'}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
