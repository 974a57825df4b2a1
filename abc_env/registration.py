"""Registers the envs with Gymnasium and PettingZoo (on ``import abc_env``).

=========================================  ===================================================
id                                         what
=========================================  ===================================================
``abc_env/MultiRobot-v1``                  flat numeric infos (the default; ``MultiRobotEnv``)
``abc_env/MultiRobot-v0``                  the first release's nested infos
                                           (``info_layout="nested"``)
``abc_env/MultiRobotNeighbourGoals-v1``    v1 with ``observation="neighbour_goals"``: the
                                           K nearest robots' goal directions observed too
=========================================  ===================================================

The default observation has not changed since v0, so the neighbours' goals are an option
with an id of its own rather than a new version of ``MultiRobot``.

Each id is registered three times: Gymnasium (``gymnasium.make(id, ...)``: the centralized
single-agent :class:`~abc_env.envs.centralized.CentralizedEnv`), and PettingZoo's parallel and
AEC registries (``pettingzoo.make("parallel" | "aec", id, max_cycles=k, ...)``, PettingZoo
1.28+; ``max_cycles`` replaces the scenario's ``max_steps``). Keyword arguments go to
:class:`~abc_env.envs.parallel.MultiRobotEnv` (``scenario``, ``n_robots``, ...).
"""

from __future__ import annotations

from typing import Any

import gymnasium
import pettingzoo

ENV_ID = "abc_env/MultiRobot-v1"
"""The current id (flat infos)."""

ENV_ID_V0 = "abc_env/MultiRobot-v0"
"""The first release's id (nested infos)."""

ENV_ID_NEIGHBOUR_GOALS = "abc_env/MultiRobotNeighbourGoals-v1"
"""v1 whose observation adds the nearest robots' goal directions."""

ENV_KWARGS: dict[str, dict[str, Any]] = {
    ENV_ID: {"info_layout": "flat"},
    ENV_ID_V0: {"info_layout": "nested"},
    ENV_ID_NEIGHBOUR_GOALS: {"info_layout": "flat", "observation": "neighbour_goals"},
}
"""The keyword arguments each id fixes."""

__all__ = ["ENV_ID", "ENV_ID_NEIGHBOUR_GOALS", "ENV_ID_V0", "ENV_KWARGS", "register_envs"]

_ENTRY_POINTS = {
    "parallel": "abc_env.envs.parallel:parallel_env",
    "aec": "abc_env.envs.parallel:env",
}


def register_envs() -> None:
    """Register every id of :data:`ENV_KWARGS` with Gymnasium and PettingZoo (idempotent).

    PettingZoo before 1.28 has no registry; then only Gymnasium's ids are registered.
    """
    for env_id, kwargs in ENV_KWARGS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id, entry_point="abc_env.envs.centralized:CentralizedEnv", kwargs=kwargs
            )
    if getattr(pettingzoo, "register", None) is None:
        return
    from pettingzoo.env_registry.registration import aec_registry, parallel_registry

    registries = {"parallel": parallel_registry, "aec": aec_registry}
    for env_id, kwargs in ENV_KWARGS.items():
        for env_type, entry_point in _ENTRY_POINTS.items():
            if env_id not in registries[env_type]:
                pettingzoo.register(env_type, env_id, entry_point=entry_point, kwargs=kwargs)
