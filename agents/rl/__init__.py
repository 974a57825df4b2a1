"""RL inference: ``RLPolicy`` plays a trained stable-baselines3 (or MAPPO / IPPO) model.

Needs torch (the ``rl`` extra) only when ``RLPolicy`` is used; re-exported here.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["RLPolicy"]


def __getattr__(name: str) -> Any:
    if name == "RLPolicy":
        return importlib.import_module("abc_env.agents.rl.policy").RLPolicy
    raise AttributeError(f"module 'abc_env.agents.rl' has no attribute {name!r}")
