"""Scenario samplers for training: a fixed scenario, a user's generator, and a curriculum.

A sampler is any picklable callable ``sampler(rng, progress) -> Scenario``: ``rng`` is the
world copy's ``numpy.random.Generator`` (seeded through ``VecEnv.seed``) and ``progress``
is the fraction of training done, in [0, 1]. Samplers travel to the worker processes, so
they are plain frozen dataclasses.

Training scenario seeds are drawn from [``seed_offset``, ``seed_offset`` + 2**30), with
``seed_offset`` = 10**6 by default; held-out evaluation uses seeds below 10**6, which the
training therefore never sees.
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from abc_env.scenarios.crossing import CROSSING_LAYOUTS, crossing_scenario
from abc_env.scenarios.random_maps import TRAINING_SEED_OFFSET, random_scenario
from abc_env.scenarios.scenario import Scenario

__all__ = [
    "TRAINING_SEED_OFFSET",
    "Curriculum",
    "FixedScenario",
    "GeneratedScenario",
    "ScenarioSampler",
]


class ScenarioSampler(Protocol):
    """What :class:`abc_env.train.envs.vec_env.SlotVecEnv` asks of a sampler."""

    def __call__(self, rng: np.random.Generator, progress: float) -> Scenario:
        """Draw the next episode's scenario at training progress in [0, 1]."""


@dataclass(frozen=True)
class FixedScenario:
    """Always the same scenario (``train-rl --scenario``: training on one map).

    Attributes:
        scenario: the scenario played in every episode.
    """

    scenario: Scenario

    def __call__(self, rng: np.random.Generator, progress: float) -> Scenario:
        """Return the fixed scenario."""
        return self.scenario


@dataclass(frozen=True)
class GeneratedScenario:
    """A new map every episode from a user's generator (``train-rl --scenario mod:func``).

    ``func(seed)`` is called with an int seed in [``TRAINING_SEED_OFFSET``,
    ``TRAINING_SEED_OFFSET`` + 2**30) drawn from the copy's generator and must return a
    :class:`Scenario` of at most ``max_robots`` robots.

    Attributes:
        target: ``"module:function"`` (the module found on the import path, the current
            directory included).
        max_robots: the most robots a drawn map may have (the VecEnv's slots per copy).

    Raises:
        ValueError: naming the target, for one that cannot be imported or called, or a
            draw that is not a Scenario or has more than ``max_robots`` robots.
    """

    target: str
    max_robots: int

    def draw(self, seed: int) -> Scenario:
        """The map of ``seed``."""
        function = load_generator(self.target)
        try:
            scenario = function(seed)
        except Exception as error:
            raise ValueError(
                f"--scenario {self.target}: {self.target}({seed}) failed: {error}"
            ) from error
        if not isinstance(scenario, Scenario):
            raise ValueError(
                f"--scenario {self.target}: {self.target}({seed}) returned a "
                f"{type(scenario).__name__}, not an abc_env Scenario"
            )
        if scenario.n_robots > self.max_robots:
            raise ValueError(
                f"--scenario {self.target}: {self.target}({seed}) has {scenario.n_robots} "
                f"robots, more than the {self.max_robots} of its seed-{TRAINING_SEED_OFFSET} "
                "map (the training slots): return at most that many"
            )
        return scenario

    def __call__(self, rng: np.random.Generator, progress: float) -> Scenario:
        """A map of a seed drawn from ``rng``."""
        return self.draw(TRAINING_SEED_OFFSET + int(rng.integers(2**30)))


def load_generator(target: str) -> Callable[[int], Scenario]:
    """The function ``"module:function"`` names (the current directory on the path).

    Raises:
        ValueError: naming the target, for a malformed name or one that cannot be imported.
    """
    module_name, _, name = target.partition(":")
    if not module_name or not name:
        raise ValueError(f"--scenario {target!r}: expected module:function")
    if "" not in sys.path and os.getcwd() not in sys.path:
        sys.path.insert(0, os.getcwd())
    try:
        function = getattr(importlib.import_module(module_name), name)
    except (ImportError, AttributeError) as error:
        raise ValueError(f"--scenario {target}: cannot import it ({error})") from None
    if not callable(function):
        raise ValueError(f"--scenario {target}: {name} is not callable")
    return function


@dataclass(frozen=True)
class Curriculum:
    """Random scenarios whose robot and obstacle counts grow during training.

    At training progress ``p`` the upper bounds rise linearly from the ``start_*`` values
    to the ``*_max`` values over the first ``warmup`` fraction of training; each episode
    draws its counts uniformly between the minimum and the current upper bound.

    Each field is also a ``train-rl`` flag (``--robots-max``...); its docstring is the
    flag's help.
    """

    robots_min: int = 2
    """Fewest robots in a training episode."""
    robots_max: int = 10
    """Most robots in a training episode once warmed up; also the slots per world copy."""
    obstacles_min: int = 0
    """Fewest obstacles in a training episode."""
    obstacles_max: int = 10
    """Most obstacles in a training episode once warmed up."""
    start_robots_max: int = 4
    """Upper bound on robots at the start of training."""
    start_obstacles_max: int = 3
    """Upper bound on obstacles at the start of training."""
    warmup: float = 0.3
    """Fraction of training over which the bounds rise to their maxima, in [0, 1]."""
    seed_offset: int = TRAINING_SEED_OFFSET
    """Scenario seeds are drawn from [seed_offset, seed_offset + 2**30) (held-out: below)."""
    max_steps: int = 300
    """Episode length limit of the training scenarios, steps."""
    crossing_share: float = 0.0
    """Share of episodes drawn as crossings (antipodal swaps, two groups changing sides)."""

    def __post_init__(self) -> None:
        if not 1 <= self.robots_min <= self.robots_max:
            raise ValueError(
                f"robots: need 1 <= min <= max, got {self.robots_min}, {self.robots_max}"
            )
        if not 0 <= self.obstacles_min <= self.obstacles_max:
            raise ValueError(
                f"obstacles: need 0 <= min <= max, got {self.obstacles_min}, {self.obstacles_max}"
            )
        if not 0.0 <= self.warmup <= 1.0:
            raise ValueError(f"warmup: must be in [0, 1], got {self.warmup}")
        if not 0.0 <= self.crossing_share <= 1.0:
            raise ValueError(f"crossing_share: must be in [0, 1], got {self.crossing_share}")

    def bounds(self, progress: float) -> tuple[int, int]:
        """Current upper bounds (robots, obstacles) at training progress in [0, 1]."""
        ramp = 1.0 if self.warmup == 0 else min(1.0, max(0.0, progress) / self.warmup)

        def grow(start: int, low: int, high: int) -> int:
            start = min(max(start, low), high)
            return round(start + ramp * (high - start))

        return (
            grow(self.start_robots_max, self.robots_min, self.robots_max),
            grow(self.start_obstacles_max, self.obstacles_min, self.obstacles_max),
        )

    def __call__(self, rng: np.random.Generator, progress: float) -> Scenario:
        """Draw a random scenario; retries with a new seed if one cannot be placed.

        With ``crossing_share`` > 0 a share of the episodes are
        :func:`abc_env.scenarios.crossing.crossing_scenario` layouts, drawn uniformly; at 0
        the generator is consumed exactly as before the option existed.
        """
        robots_high, obstacles_high = self.bounds(progress)
        for _ in range(100):
            n_robots = int(rng.integers(self.robots_min, robots_high + 1))
            n_obstacles = int(rng.integers(self.obstacles_min, obstacles_high + 1))
            seed = self.seed_offset + int(rng.integers(2**30))
            layout = None
            if self.crossing_share > 0 and rng.random() < self.crossing_share:
                layout = CROSSING_LAYOUTS[int(rng.integers(len(CROSSING_LAYOUTS)))]
            try:
                if layout is None:
                    return random_scenario(n_robots, n_obstacles, seed, max_steps=self.max_steps)
                return crossing_scenario(
                    layout, n_robots, n_obstacles, seed, max_steps=self.max_steps
                )
            except ValueError:
                continue
        raise RuntimeError("Curriculum: 100 random scenarios in a row could not be placed")
