"""The planners' objective.

The paper's per-step cost of every robot's heading, its configuration, its geometry and
its compiled kernels. ``HeadingObjective`` and ``ObjectiveConfig`` are re-exported here.
Imports :mod:`abc_env.agents.fields` for the geodesic goal metric; never the optimizers
or the planners.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["HeadingObjective", "ObjectiveConfig"]

_HOMES = {
    "HeadingObjective": "abc_env.agents.objective.heading",
    "ObjectiveConfig": "abc_env.agents.objective.config",
}


def __getattr__(name: str) -> Any:
    if name in _HOMES:
        return getattr(importlib.import_module(_HOMES[name]), name)
    raise AttributeError(f"module 'abc_env.agents.objective' has no attribute {name!r}")
