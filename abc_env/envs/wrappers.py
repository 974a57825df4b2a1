"""PettingZoo wrappers for libraries that step every agent of a fixed group.

TorchRL's ``PettingZooWrapper(use_mask=True)`` (and BenchMARL on top of it) passes an
action for every agent of a group on every step, arrived ones included, and masks their
outputs; :class:`~abc_env.envs.parallel.MultiRobotEnv` rejects an action for an arrived robot
(``ValueError``, see its "Bad input"). :class:`IgnoreArrivedActions` drops those actions
before the env sees them.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from pettingzoo import ParallelEnv
from pettingzoo.utils.wrappers import BaseParallelWrapper

__all__ = ["IgnoreArrivedActions"]


class IgnoreArrivedActions(BaseParallelWrapper):
    """Drop actions of agents that have left ``env.agents``; pass everything else on.

    Actions of unknown agents still reach the env, which rejects them; a live agent
    without an action is still an error.

    Args:
        env: a PettingZoo parallel env, e.g. ``abc_env.parallel_env(...)``.
    """

    def __init__(self, env: ParallelEnv) -> None:
        super().__init__(env)
        self.metadata = env.metadata

    def step(
        self, actions: Mapping[str, Any]
    ) -> tuple[
        dict[str, Any],
        dict[str, float],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        """Step with the actions of the live (and of unknown) agents only."""
        live = set(self.env.agents)
        known = set(self.env.possible_agents)
        return self.env.step(
            {
                agent: action
                for agent, action in actions.items()
                if agent in live or agent not in known
            }
        )
