"""Reference oracles: DE, PSO and random search on numpy, run from the same draws.

As :mod:`abc_reference` for ABC: the numpy versions of the compiled steps, each element's
arithmetic the same IEEE operations in the same order and every number drawn in the
runtime's order, so the oracle tests compare results exactly (tolerance 0: same bits).
:func:`reference_minimize` stands in for any optimizer's ``minimize``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from abc_reference import abc_minimize, arc, fold

from abc_env.agents.optimizers.abc import ArtificialBeeColony
from abc_env.agents.optimizers.base import (
    Budget,
    OptimizeResult,
    SearchBox,
    initial_population,
    run_limit,
)
from abc_env.agents.optimizers.de import MUTATIONS, DifferentialEvolution
from abc_env.agents.optimizers.pso import ParticleSwarm
from abc_env.agents.optimizers.random_search import RandomSearch

Objective = Callable[[np.ndarray], np.ndarray]


def distinct_others(rng: np.random.Generator, rounds: int, n: int, count: int) -> np.ndarray:
    """``agents.optimizers.de.distinct_others`` on numpy: the same draws, mapped."""
    picks = np.empty((rounds, n, count), dtype=np.int64)
    excluded = np.broadcast_to(np.arange(n)[None, :, None], (rounds, n, 1))
    for m in range(count):
        pick = rng.integers(n - 1 - m, size=(rounds, n))
        for e in range(m + 1):  # excluded sorted ascending along its last axis
            pick += pick >= excluded[:, :, e]
        picks[:, :, m] = pick
        excluded = np.sort(np.concatenate([excluded, pick[:, :, None]], axis=2), axis=2)
    return picks


def _mutants(strategy: str, members: np.ndarray, costs: np.ndarray, factor: float,
             box: SearchBox, r: np.ndarray) -> np.ndarray:  # fmt: skip
    """The (n, D) mutants of ``strategy`` from the partners ``r`` (n, k)."""
    if strategy == "rand/1/bin":
        mutants = arc(box, members[r[:, 1]], members[r[:, 2]])
        mutants *= factor
        mutants += members[r[:, 0]]
    elif strategy == "best/1/bin":
        mutants = arc(box, members[r[:, 0]], members[r[:, 1]])
        mutants *= factor
        mutants += members[int(costs.argmin())]
    else:  # current-to-best/1/bin
        mutants = arc(box, members[int(costs.argmin())][None, :], members)
        mutants += arc(box, members[r[:, 0]], members[r[:, 1]])
        mutants *= factor
        mutants += members
    return mutants


def de_minimize(de: DifferentialEvolution, objective: Objective, box: SearchBox,
                rng: np.random.Generator, initial: np.ndarray | None = None,
                budget: int | None = None, iterations: int | None = None) -> OptimizeResult:  # fmt: skip
    """``de.minimize`` on numpy."""
    config = de.config
    n, dim = config.population, box.dim
    evaluations, iterations = run_limit(config.budget, budget, iterations, n)
    counter = Budget(objective, evaluations)
    members = initial_population(box, n, rng, initial)
    costs = counter(members)
    generations = -(-counter.remaining // n) if iterations is None else iterations
    others = distinct_others(rng, generations, n, MUTATIONS[config.strategy])
    uniform = rng.random((generations, n, dim))
    forced = rng.integers(dim, size=(generations, n))
    cross = uniform < config.crossover
    cross[np.arange(generations)[:, None], np.arange(n)[None, :], forced] = True
    parent = ~cross  # where a trial keeps its target's gene
    for generation in range(generations):
        count = min(n, counter.remaining)
        trials = _mutants(config.strategy, members, costs, config.factor, box,
                          others[generation])  # fmt: skip
        np.copyto(trials, members, where=parent[generation])
        trials = fold(box, trials)
        trial_costs = counter(trials[:count])
        keep = trial_costs <= costs[:count]  # a trial as good as its target replaces it
        np.copyto(members[:count], trials[:count], where=keep[:, None])
        np.copyto(costs[:count], trial_costs, where=keep)
    de.last_stats = {}
    return OptimizeResult.best_of(members, costs, counter.used)


def pso_minimize(pso: ParticleSwarm, objective: Objective, box: SearchBox,
                 rng: np.random.Generator, initial: np.ndarray | None = None,
                 budget: int | None = None, iterations: int | None = None) -> OptimizeResult:  # fmt: skip
    """``pso.minimize`` on numpy."""
    config = pso.config
    n, dim = config.population, box.dim
    evaluations, iterations = run_limit(config.budget, budget, iterations, n)
    counter = Budget(objective, evaluations)
    clamp = config.v_max * box.width
    positions = initial_population(box, n, rng, initial)
    velocities = rng.uniform(-clamp[0], clamp[0], size=(n, dim))
    best_positions = positions.copy()
    best_costs = counter(positions).copy()
    if iterations is None:
        iterations = -(-counter.remaining // n)
    pulls = rng.random((iterations, 2, n, dim))
    pulls[:, 0] *= config.cognitive
    pulls[:, 1] *= config.social
    for iteration in range(iterations):
        count = min(n, counter.remaining)
        leader = best_positions[int(best_costs.argmin())]
        velocities *= config.inertia
        pull = arc(box, best_positions, positions)
        pull *= pulls[iteration, 0]
        velocities += pull
        pull = arc(box, leader, positions)
        pull *= pulls[iteration, 1]
        velocities += pull
        np.minimum(velocities, clamp, out=velocities)
        np.maximum(velocities, -clamp, out=velocities)
        positions += velocities
        fold(box, positions)
        costs = counter(positions[:count])
        improved = costs < best_costs[:count]
        np.copyto(best_positions[:count], positions[:count], where=improved[:, None])
        np.copyto(best_costs[:count], costs, where=improved)
    pso.last_stats = {}
    return OptimizeResult.best_of(best_positions, best_costs, counter.used)


def random_minimize(search: RandomSearch, objective: Objective, box: SearchBox,
                    rng: np.random.Generator, initial: np.ndarray | None = None,
                    budget: int | None = None, iterations: int | None = None) -> OptimizeResult:  # fmt: skip
    """``search.minimize`` on numpy: the initial population, then uniform rows."""
    config = search.config
    n = config.population
    evaluations, iterations = run_limit(config.budget, budget, iterations, n)
    counter = Budget(objective, evaluations)
    rows = [initial_population(box, n, rng, initial)]
    costs = [counter(rows[0])]
    if iterations is None:
        iterations = -(-counter.remaining // n)
    for _ in range(iterations):
        rows.append(box.uniform(rng, min(n, counter.remaining)))
        costs.append(counter(rows[-1]))
    search.last_stats = {}
    return OptimizeResult.best_of(np.concatenate(rows), np.concatenate(costs), counter.used)


REFERENCES: dict[type, Callable[..., OptimizeResult]] = {
    ArtificialBeeColony: abc_minimize,
    DifferentialEvolution: de_minimize,
    ParticleSwarm: pso_minimize,
    RandomSearch: random_minimize,
}
"""Optimizer type -> its numpy reference, ``(optimizer, objective, box, rng, ...)``."""


def reference_minimize(optimizer: Any, *arguments: Any, **options: Any) -> OptimizeResult:
    """``optimizer.minimize(*arguments, **options)`` run by its numpy reference."""
    return REFERENCES[type(optimizer)](optimizer, *arguments, **options)
