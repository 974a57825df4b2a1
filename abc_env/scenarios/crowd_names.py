"""Built-in names of the crowd scenes: ``circle_n64``, ``blocks_100``, ``corridor_n8``...

A name is a scene of :mod:`abc_env.scenarios.crowds` at its defaults and a size (and, for
``dense``, a seed); the env, ``load_scenario`` and ``evaluate-agents --scenario`` take it
wherever they take a built-in map's name:

=====================  ==========================================================
``circle_n{N}``        :func:`~abc_env.scenarios.crowds.antipodal_circle` of N robots
``blocks_{N}``         :func:`~abc_env.scenarios.crowds.group_swap`, N = 4 g^2 robots
``corridor_n{N}``      :func:`~abc_env.scenarios.crowds.corridor_swap` of N robots
``doorway_n{N}``       :func:`~abc_env.scenarios.crowds.doorway` of N robots
``dense_n{N}_s{S}``    :func:`~abc_env.scenarios.crowds.dense_crossing` of N robots, seed S
=====================  ==========================================================

Each scene's name is the name its generator gives the scenario, so a record names the
scene it came from.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable

from abc_env.scenarios import crowds
from abc_env.scenarios.scenario import Scenario

__all__ = ["CROWD_NAME_PATTERNS", "crowd_scenario"]


def _blocks(n_robots: int) -> Scenario:
    group = math.isqrt(n_robots // 4)
    if 4 * group * group != n_robots:
        raise ValueError(
            f"scenario: blocks_{n_robots}: a group swap has 4 g^2 robots (blocks_4, blocks_16, "
            f"blocks_36, blocks_64, blocks_100, ...), got {n_robots}"
        )
    return crowds.group_swap(group)


_SCENES: dict[str, Callable[..., Scenario]] = {
    "circle_n{N}": crowds.antipodal_circle,
    "blocks_{N}": _blocks,
    "corridor_n{N}": crowds.corridor_swap,
    "doorway_n{N}": crowds.doorway,
    "dense_n{N}_s{SEED}": crowds.dense_crossing,
}
"""Name pattern -> the generator its numbers are passed to, in order."""

CROWD_NAME_PATTERNS: tuple[str, ...] = tuple(_SCENES)
"""The name patterns of the crowd scenes, as error messages and docs list them."""

_MATCHERS = {re.compile(re.sub(r"\{[A-Z]+\}", r"(\\d+)", p)): make for p, make in _SCENES.items()}


def crowd_scenario(name: str) -> Scenario | None:
    """The crowd scene ``name`` stands for, or None when it matches no pattern.

    Raises:
        ValueError: naming the scenario for a size the scene cannot have (a circle of
            one robot, ``blocks_`` of a count that is not 4 g^2), from the generator.
    """
    for pattern, make in _MATCHERS.items():
        match = pattern.fullmatch(name)
        if match is None:
            continue
        try:
            return make(*(int(number) for number in match.groups()))
        except ValueError as error:
            message = str(error)
            raise ValueError(
                message if message.startswith("scenario:") else f"scenario: {name}: {message}"
            ) from None
    return None
