"""Agents for abc_env: swarm-optimizer planners (ABC, DE, PSO), a greedy baseline, RL.

Every agent implements :class:`abc_env.policy.Policy`. Names are imported lazily so
that ``import abc_env.agents`` needs neither torch nor stable-baselines3 unless ``RLPolicy`` is
used (those come with the ``rl`` extra).
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["ABCPlanner", "DEPlanner", "GreedyPolicy", "HeadingObjective", "PSOPlanner", "RLPolicy"]

_HOMES = {
    "ABCPlanner": "abc_env.agents.planning.planners",
    "DEPlanner": "abc_env.agents.planning.planners",
    "PSOPlanner": "abc_env.agents.planning.planners",
    "GreedyPolicy": "abc_env.agents.baselines.greedy",
    "HeadingObjective": "abc_env.agents.objective.heading",
    "RLPolicy": "abc_env.agents.rl.policy",
}


def __getattr__(name: str) -> Any:
    if name in _HOMES:
        return getattr(importlib.import_module(_HOMES[name]), name)
    raise AttributeError(f"module 'abc_env.agents' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
