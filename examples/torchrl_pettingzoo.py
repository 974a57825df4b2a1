"""Play abc_env through TorchRL's PettingZoo wrapper (the ``marl`` extra).

TorchRL (and BenchMARL, built on it) groups the robots into one ``"robot"`` group of
shape (n,); ``use_mask=True`` masks robots that have arrived, ``done_on_any=False`` ends
the episode when every robot is done (arrived, or truncated at ``max_cycles``). The env's
infos are flat numbers (``abc_env/MultiRobot-v2``), so TorchRL specs them as tensors
under ``("robot", "info", key)``. TorchRL passes an action for every robot of the group,
arrived ones included: :class:`abc_env.envs.wrappers.IgnoreArrivedActions` drops those.

Run::

    python examples/torchrl_pettingzoo.py --robots 4 --max-cycles 60
"""

from __future__ import annotations

import argparse

import pettingzoo
import torch
from torchrl.envs.libs.pettingzoo import PettingZooWrapper

import abc_env  # noqa: F401  (registers abc_env/MultiRobot-v2 with PettingZoo)
from abc_env.envs.wrappers import IgnoreArrivedActions


def make_env(scenario: str, robots: int, max_cycles: int) -> PettingZooWrapper:
    """A TorchRL env around ``pettingzoo.make("parallel", "abc_env/MultiRobot-v2", ...)``."""
    parallel = pettingzoo.make(
        "parallel", "abc_env/MultiRobot-v2", scenario=scenario, n_robots=robots,
        max_cycles=max_cycles,
    )  # fmt: skip
    return PettingZooWrapper(IgnoreArrivedActions(parallel), use_mask=True, done_on_any=False)


def main(argv: list[str] | None = None) -> None:
    """Roll out one episode of random headings and print what TorchRL saw."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="paper_o4")
    parser.add_argument("--robots", type=int, default=4)
    parser.add_argument("--max-cycles", type=int, default=60)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    torch.manual_seed(args.seed)
    env = make_env(args.scenario, args.robots, args.max_cycles)
    env.set_seed(args.seed)
    rollout = env.rollout(args.max_cycles + 1)  # random actions; stops at "done"
    final = rollout[-1]["next"]
    returns = rollout["next", "robot", "reward"].sum(0).flatten()
    print(f"steps: {rollout.shape[0]}")
    print(f"episode return per robot: {[round(r, 3) for r in returns.tolist()]}")
    print(f"arrived: {final['robot', 'info', 'arrived'].tolist()}")
    print(
        f"done: {bool(final['done'].item())}, "
        f"truncated: {final['robot', 'truncated'].flatten().tolist()}"
    )


if __name__ == "__main__":
    main()
