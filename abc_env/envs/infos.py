"""Per-agent infos of :class:`~abc_env.envs.parallel.MultiRobotEnv`, flat or nested.

The flat layout (the default since ``abc_env/MultiRobot-v1``) is one mapping of numbers
with fixed keys (:data:`FLAT_INFO_KEYS`), the same keys for every agent and every step,
so MARL wrappers that build a tensor spec from the infos (TorchRL's
``PettingZooWrapper``, BenchMARL) can read them. The nested layout is the first
release's (``abc_env/MultiRobot-v0``): a ``position`` array and ``contacts`` /
``reward_terms`` dicts.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from abc_env.envs.rewards import REWARD_TERMS
from abc_env.world.physics import CONTACT_KINDS

__all__ = ["FLAT_INFO_KEYS", "INFO_LAYOUTS", "agent_infos", "check_info_layout"]

INFO_LAYOUTS: tuple[str, ...] = ("flat", "nested")
"""The info layouts :class:`~abc_env.envs.parallel.MultiRobotEnv` can produce."""

FLAT_INFO_KEYS: tuple[str, ...] = (
    "x",
    "y",
    "path_length",
    "arrived",
    *(f"contacts_{kind}" for kind in CONTACT_KINDS),
    *(f"reward_{term}" for term in REWARD_TERMS),
)
"""Keys of every flat info, in order: position (world units), path length (world units so
far), ``arrived`` (bool), contacts begun so far per kind (int), this step's weighted reward
terms (float)."""


def check_info_layout(layout: str) -> str:
    """Return ``layout`` if it is one of :data:`INFO_LAYOUTS`, else raise ``ValueError``."""
    if layout not in INFO_LAYOUTS:
        raise ValueError(f"info_layout: {layout!r} is not one of {list(INFO_LAYOUTS)}")
    return layout


def agent_infos(
    layout: str,
    agents: list[str],
    positions: np.ndarray,
    path_lengths: np.ndarray,
    contacts: np.ndarray,
    arrived: np.ndarray,
    terms: np.ndarray,
) -> dict[str, dict[str, Any]]:
    """The infos of ``agents`` (m of them), one dict per agent.

    Args:
        layout: ``"flat"`` or ``"nested"`` (see the module docstring).
        agents: the m agent names.
        positions: (m, 2) float64 positions, world units.
        path_lengths: (m,) float64 distance travelled since reset, world units.
        contacts: (m, len(CONTACT_KINDS)) int contacts begun since reset, per kind.
        arrived: (m,) bool.
        terms: (len(REWARD_TERMS), m) float64 weighted reward terms of this step.

    Returns:
        ``{agent: info}``; flat infos hold exactly :data:`FLAT_INFO_KEYS`.
    """
    path_list = path_lengths.tolist()
    contact_list = contacts.tolist()
    arrived_list = arrived.tolist()
    terms_by_robot = terms.T.tolist()
    if layout == "nested":
        return {
            agent: {
                "position": positions[k],
                "path_length": path_list[k],
                "contacts": dict(zip(CONTACT_KINDS, contact_list[k], strict=True)),
                "arrived": arrived_list[k],
                "reward_terms": dict(zip(REWARD_TERMS, terms_by_robot[k], strict=True)),
            }
            for k, agent in enumerate(agents)
        }
    position_list = positions.tolist()
    return {
        agent: dict(
            zip(
                FLAT_INFO_KEYS,
                [
                    *position_list[k],
                    path_list[k],
                    arrived_list[k],
                    *contact_list[k],
                    *terms_by_robot[k],
                ],
                strict=True,
            )
        )
        for k, agent in enumerate(agents)
    }
