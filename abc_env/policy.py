"""The Policy protocol: what the evaluator asks of every agent (planner or learned)."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from abc_env.scenarios.scenario import Scenario
from abc_env.world.view import WorldView

__all__ = ["Policy"]


@runtime_checkable
class Policy(Protocol):
    """A centralized controller that gives every live robot its heading each step.

    The evaluator (:mod:`abc_env.evaluation`) knows agents only through this protocol,
    so no base class is needed. Two optional members are read when present:

    * ``action_mode`` (class attribute, default ``"heading"``): ``"velocity"`` for a
      policy that sends ``[heading, speed fraction]``; the evaluator builds the env in
      that action mode (see :class:`abc_env.envs.parallel.MultiRobotEnv`).
    * ``step_stats() -> Mapping[str, float | None]``, called after every ``act``: numbers
      the policy reports about its last step (e.g. a planner's scouts per step); the
      evaluator averages each name over the steps into the record's ``step_stats``.
    """

    def reset(self, scenario: Scenario, seed: int | None) -> None:
        """Prepare for a new episode on ``scenario``; all randomness comes from ``seed``."""

    def act(self, observations: dict[str, np.ndarray], view: WorldView) -> dict[str, np.ndarray]:
        """Return ``{agent: array([theta])}`` (float32 radians) for every live agent.

        In ``"velocity"`` action mode each value is ``array([theta, fraction])`` with
        the speed fraction in [0, 1].

        Args:
            observations: the env's per-agent observations for the live agents.
            view: the frozen world snapshot from ``env.unwrapped.world_view()``.
        """
