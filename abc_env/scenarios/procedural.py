"""Procedural scenarios: a generator name the env draws a new map from at every reset.

``parallel_env(scenario="random", n_robots=6, n_obstacles=4)`` draws
``random_scenario(6, 4, seed=s)`` at ``reset(seed=s)`` (same seed, same map), and at a
``reset()`` without a seed the next map from the env's own generator (seeded by the last
seeded reset), as MPE and VMAS users expect. ``"crossing"`` draws
:func:`~abc_env.scenarios.crossing.crossing_scenario` (``layout`` among the options,
default ``"antipodal"``). Every map of one generator has the same size and robot count,
so the env's spaces never change.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from abc_env.scenarios.crossing import CROSSING_LAYOUTS, crossing_scenario
from abc_env.scenarios.random_maps import random_scenario
from abc_env.scenarios.scenario import Scenario

__all__ = ["PROCEDURAL", "ScenarioGenerator", "scenario_generator"]

PROCEDURAL: tuple[str, ...] = ("random", "crossing")
"""Scenario names that are generators, not maps."""

_SEED_LIMIT = 2**31 - 1
"""Map seeds drawn by a ``reset()`` without a seed are below this."""


@dataclass(frozen=True)
class ScenarioGenerator:
    """Draws the maps of one procedural scenario.

    Attributes:
        name: ``"random"`` or ``"crossing"``.
        n_robots: robots of every map, >= 1.
        n_obstacles: obstacles of every map, >= 0.
        options: keyword arguments of the generator (``width``, ``speed``, ...;
            ``layout`` for ``"crossing"``).
    """

    name: str
    n_robots: int
    n_obstacles: int
    options: tuple[tuple[str, Any], ...] = ()

    def draw(self, seed: int) -> Scenario:
        """The map of ``seed``.

        Raises:
            ValueError: the generator's own message (naming the option) for bad options.
        """
        options = dict(self.options)
        if self.name == "random":
            return random_scenario(self.n_robots, self.n_obstacles, int(seed), **options)
        layout = options.pop("layout", CROSSING_LAYOUTS[0])
        return crossing_scenario(layout, self.n_robots, self.n_obstacles, int(seed), **options)

    def for_reset(self, seed: int | None, rng: np.random.Generator) -> Scenario:
        """The map of a reset: ``seed``'s, or one drawn from ``rng`` without a seed."""
        return self.draw(int(rng.integers(_SEED_LIMIT)) if seed is None else seed)


def scenario_generator(
    name: Any,
    n_robots: int | None,
    n_obstacles: int | None,
    options: Mapping[str, Any] | None,
) -> ScenarioGenerator | None:
    """The generator ``name`` stands for, or None when it is a map (name, path, Scenario).

    The generator's own checks (its options, a world too small) run when a map is
    drawn: the env draws map 0 at construction, so bad options fail there.

    Raises:
        ValueError: for a generator without ``n_robots``, a bad count, or options given
            for a map.
    """
    if not (isinstance(name, str) and name in PROCEDURAL):
        if n_obstacles is not None or options:
            raise ValueError(
                f"n_obstacles, scenario_options: only for a procedural scenario "
                f"({', '.join(PROCEDURAL)}), got scenario={name!r}"
            )
        return None
    for field, value, least in (("n_robots", n_robots, 1), ("n_obstacles", n_obstacles, 0)):
        if value is None and field == "n_obstacles":
            continue
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
            raise ValueError(
                f"{field}: scenario={name!r} needs an integer >= {least}, got {value!r}"
            )
    assert n_robots is not None  # checked above
    return ScenarioGenerator(
        name, int(n_robots), int(n_obstacles or 0), tuple(sorted((options or {}).items()))
    )
