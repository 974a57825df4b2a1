"""Play abc_env through RLlib's ``ParallelPettingZooEnv`` (the ``marl`` extra).

RLlib's multi-agent env reduces the per-robot flags to ``"__all__"``: the episode ends when
every robot is terminated (arrived) or truncated; at ``max_cycles`` every robot still in
the step reads ``truncated``, so ``truncateds["__all__"]`` ends it. The env is registered
with RLlib under a name for its algorithms' configs (``config.environment("abc_env")``).

Run::

    python examples/rllib_pettingzoo.py --robots 4 --max-cycles 60
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np
import pettingzoo
from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
from ray.tune.registry import register_env

import abc_env  # noqa: F401  (registers abc_env/MultiRobot-v2 with PettingZoo)


def make_env(config: dict[str, Any]) -> ParallelPettingZooEnv:
    """An RLlib multi-agent env; ``config`` holds the env's keyword arguments."""
    return ParallelPettingZooEnv(pettingzoo.make("parallel", "abc_env/MultiRobot-v2", **config))


def main(argv: list[str] | None = None) -> None:
    """Play one episode of random headings and print how it ended."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="paper_o4")
    parser.add_argument("--robots", type=int, default=4)
    parser.add_argument("--max-cycles", type=int, default=60)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    register_env("abc_env", make_env)  # for PPOConfig().environment("abc_env", env_config=...)
    env = make_env(
        {"scenario": args.scenario, "n_robots": args.robots, "max_cycles": args.max_cycles}
    )
    rng = np.random.default_rng(args.seed)
    obs, _ = env.reset(seed=args.seed)
    done: set[str] = set()
    returns: dict[str, float] = dict.fromkeys(obs, 0.0)
    steps = 0
    while True:  # actions for the robots not done yet, as RLlib's env runners send them
        actions = {
            a: rng.uniform(-np.pi, np.pi, 1).astype(np.float32) for a in obs if a not in done
        }
        obs, rewards, terminateds, truncateds, _ = env.step(actions)
        steps += 1
        for agent, reward in rewards.items():
            returns[agent] += reward
        done |= {a for a in terminateds if a != "__all__" and (terminateds[a] or truncateds[a])}
        if terminateds["__all__"] or truncateds["__all__"]:
            break
    print(f"steps: {steps}")
    print(f"episode return per robot: {[round(r, 3) for r in returns.values()]}")
    print(f"terminated: {terminateds}")
    print(f"truncated: {truncateds}")


if __name__ == "__main__":
    main()
