"""Differential evolution (DE/rand/1/bin by default), vectorized over the population.

R. Storn, K. Price, "Differential evolution - a simple and efficient heuristic for global
optimization over continuous spaces", J. Global Optimization 11 (1997) 341-359; the DE
baseline of Bhattacharjee et al., NaBIC 2011. The paper states none of DE's parameters:
rand/1/bin, F = 0.5, CR = 0.9, the population and the budget are the textbook settings
[recon] (docs/model.md, section "DE and PSO").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from abc_env.agents.optimizers import kernels as optimizer_kernels
from abc_env.agents.optimizers import loop as optimizer_loop
from abc_env.agents.optimizers.base import (
    BUDGET,
    POPULATION,
    Budget,
    Objective,
    OptimizeResult,
    SearchBox,
    configured,
    initial_population,
    run_limit,
)
from abc_env.agents.validation import check_int, check_real

__all__ = ["MUTATIONS", "DEConfig", "DifferentialEvolution"]


def _distinct_others(rng: np.random.Generator, rounds: int, n: int, count: int) -> np.ndarray:
    """(rounds, n, count) indices: row i holds ``count`` distinct members, none equal to i.

    Sampling without replacement, one pick at a time: pick m is uniform over the
    ``n - 1 - m`` members left, mapped past the ones excluded so far (i and the earlier
    picks, in ascending order). A few numpy calls on (rounds, n) arrays in all.
    """
    picks = np.empty((rounds, n, count), dtype=np.int64)
    if optimizer_kernels.KERNELS is not None:  # the same draws, mapped by compiled loops
        draws = np.empty((count, rounds, n), dtype=np.int64)
        for m in range(count):
            draws[m] = rng.integers(n - 1 - m, size=(rounds, n))
        optimizer_kernels.KERNELS.de_distinct(draws, picks)
        return picks
    excluded = np.broadcast_to(np.arange(n)[None, :, None], (rounds, n, 1))
    for m in range(count):
        pick = rng.integers(n - 1 - m, size=(rounds, n))
        for e in range(m + 1):  # excluded sorted ascending along its last axis
            pick += pick >= excluded[:, :, e]
        picks[:, :, m] = pick
        excluded = np.sort(np.concatenate([excluded, pick[:, :, None]], axis=2), axis=2)
    return picks


def _rand_1(
    population: np.ndarray,
    costs: np.ndarray,
    factor: float,
    box: SearchBox,
    r: np.ndarray,
) -> np.ndarray:
    """DE/rand/1: ``x_r1 + F (x_r2 - x_r3)`` with r1, r2, r3 distinct and != i."""
    mutants = box.arc(population[r[:, 1]], population[r[:, 2]])
    mutants *= factor
    mutants += population[r[:, 0]]
    return mutants


def _best_1(
    population: np.ndarray,
    costs: np.ndarray,
    factor: float,
    box: SearchBox,
    r: np.ndarray,
) -> np.ndarray:
    """DE/best/1: ``x_best + F (x_r1 - x_r2)`` with r1, r2 distinct and != i."""
    mutants = box.arc(population[r[:, 0]], population[r[:, 1]])
    mutants *= factor
    mutants += population[int(costs.argmin())]
    return mutants


def _current_to_best_1(
    population: np.ndarray,
    costs: np.ndarray,
    factor: float,
    box: SearchBox,
    r: np.ndarray,
) -> np.ndarray:
    """DE/current-to-best/1: ``x_i + F (x_best - x_i) + F (x_r1 - x_r2)``."""
    mutants = box.arc(population[int(costs.argmin())][None, :], population)
    mutants += box.arc(population[r[:, 0]], population[r[:, 1]])
    mutants *= factor
    mutants += population
    return mutants


Mutation = Callable[[np.ndarray, np.ndarray, float, SearchBox, np.ndarray], np.ndarray]

MUTATIONS: dict[str, tuple[Mutation, int, int]] = {
    "rand/1/bin": (_rand_1, 3, 1),
    "best/1/bin": (_best_1, 2, 1),
    "current-to-best/1/bin": (_current_to_best_1, 2, 2),
}
"""Mutation strategies by name: ``(f, k, reach)``. ``f(population, costs, F, box, r)``
makes the (N, D) mutants (a new array) from ``r``, (N, k) distinct member indices != i
per row (the population must exceed k); on a periodic box a mutant lies within
``reach * F`` half-widths of a point in the box (differences are shortest arcs), so
for ``reach * F <= 2`` one fold (:meth:`SearchBox.fold`) brings it back exactly."""


@dataclass(frozen=True)
class DEConfig:
    """The parameters of :class:`DifferentialEvolution`, validated on construction.

    Attributes:
        population: members, > the strategy's k (>= 4 for rand/1, 3 for the best-based
            strategies); default :data:`agents.search.POPULATION`, as ABC's Np [recon].
        factor: F, differential weight in (0, 2] (default 0.5, the textbook value)
            [recon].
        crossover: CR, crossover probability in [0, 1] (default 0.9, the textbook
            value) [recon].
        budget: objective evaluations per :meth:`DifferentialEvolution.minimize`,
            >= population (default :data:`agents.search.BUDGET`, as ABC: the
            equal-evaluations rule) [recon].
        strategy: a key of :data:`MUTATIONS` (default rand/1/bin) [recon].

    Raises:
        ValueError: naming the field and value.
    """

    population: int = POPULATION
    factor: float = 0.5
    crossover: float = 0.9
    budget: int = BUDGET
    strategy: str = "rand/1/bin"

    def __post_init__(self) -> None:
        if self.strategy not in MUTATIONS:
            raise ValueError(f"strategy: unknown {self.strategy!r} (known: {sorted(MUTATIONS)})")
        smallest = MUTATIONS[self.strategy][1] + 1
        population = check_int("population", self.population, minimum=smallest)
        checked = {
            "population": population,
            "factor": check_real("factor", self.factor, low=0.0, high=2.0, low_open=True),
            "crossover": check_real("crossover", self.crossover, low=0.0, high=1.0),
        }
        checked["budget"] = check_int("budget", self.budget, minimum=population)
        for name, value in checked.items():
            object.__setattr__(self, name, value)


class DifferentialEvolution:
    """Differential evolution with binomial crossover and greedy one-to-one selection.

    Each generation makes one trial vector per member from the whole current
    population (the classic synchronous DE), scores all of them in one objective
    call, and keeps a trial that is no worse than its target. Mutations are looked up
    by name in :data:`MUTATIONS`. On a periodic box differences are shortest signed
    arcs and trials wrap into (-pi, pi] [recon].

    The last generation is cut short to land on the budget exactly.

    Args:
        config: the parameters (default ``DEConfig()``).
        **overrides: fields of :class:`DEConfig` replacing those of ``config``.

    Attributes:
        config: the validated parameters; ``population``, ``factor``, ``crossover``,
            ``budget`` and ``strategy`` read them.

    Raises:
        ValueError: naming the parameter and value.
    """

    def __init__(self, config: DEConfig | None = None, **overrides: Any) -> None:
        self.config = configured(DEConfig, config, overrides)
        self.population = self.config.population
        self.factor = self.config.factor
        self.crossover = self.config.crossover
        self.budget = self.config.budget
        self.strategy = self.config.strategy

    @property
    def size(self) -> int:
        """Candidates per objective call (the population)."""
        return self.population

    def __repr__(self) -> str:
        return (
            f"DifferentialEvolution(population={self.population}, factor={self.factor}, "
            f"crossover={self.crossover}, budget={self.budget}, strategy={self.strategy!r})"
        )

    def minimize(
        self,
        objective: Objective,
        box: SearchBox,
        rng: np.random.Generator,
        initial: np.ndarray | None = None,
        budget: int | None = None,
        iterations: int | None = None,
    ) -> OptimizeResult:
        """Minimize ``objective`` over ``box`` with exactly ``budget`` evaluations.

        Args:
            objective: ``(P, D) -> (P,)`` population objective.
            box: the search box (periodic for headings).
            rng: the only source of randomness.
            initial: (m, D) warm-start members placed first (m <= population), or None.
            budget: evaluations for this run (default: the ``budget`` attribute).
            iterations: run exactly this many generations instead, uncapped (the
                equal-iterations protocol [recon], :data:`agents.search.EQUAL_ITERATIONS`):
                ``(iterations + 1) * population`` evaluations. Not with ``budget``.

        Returns:
            The best vector seen, its cost and the evaluations used.
        """
        mutate, picks, reach = MUTATIONS[self.strategy]
        n, dim = self.population, box.dim
        evaluations, iterations = run_limit(self.budget, budget, iterations, n)
        counter = Budget(objective, evaluations, track_best=False)
        members = initial_population(box, n, rng, initial)
        costs = counter(members)
        # Every generation's random numbers at once, so a generation costs few calls.
        generations = -(-counter.remaining // n) if iterations is None else iterations
        others = _distinct_others(rng, generations, n, picks)
        uniform = rng.random((generations, n, dim))  # crossover where < CR
        forced = rng.integers(dim, size=(generations, n))  # one gene from the mutant
        folds = reach * self.factor <= 2.0 or not box.periodic
        kernels = optimizer_kernels.KERNELS
        compiled = None if kernels is None else optimizer_kernels.box_constants(box)
        if kernels is not None and compiled is not None and mutate is _rand_1 and folds:
            # The same arithmetic, compiled: one call between two objective calls (the
            # run's arrays and constants bound once).
            trials = np.empty_like(members)
            bound = (members, costs, trials, others, uniform, forced, self.crossover,
                     self.factor, *compiled)  # fmt: skip
            if generations:
                optimizer_loop.drive(kernels.de_generation, bound, counter, trials,
                                     generations)  # fmt: skip
        else:
            self._generations(members, costs, counter, box, others, uniform, forced)
        # Members only ever improve, so the best member is the best row seen.
        return OptimizeResult.best_of(members, costs, counter.used)

    def _generations(
        self,
        members: np.ndarray,
        costs: np.ndarray,
        counter: Budget,
        box: SearchBox,
        others: np.ndarray,
        uniform: np.ndarray,
        forced: np.ndarray,
    ) -> None:
        """The generations on numpy (any strategy and box), ``members``/``costs`` in place.

        Args:
            members: (n, D) the population.
            costs: (n,) its costs.
            counter: the run's budget.
            box: the search box.
            others: (G, n, k) distinct member indices != i per generation.
            uniform: (G, n, D) crossover draws (crossover where < CR).
            forced: (G, n) the gene each trial takes from its mutant.
        """
        mutate, _, reach = MUTATIONS[self.strategy]
        n = len(members)
        generations = len(others)
        cross = uniform < self.crossover
        cross[np.arange(generations)[:, None], np.arange(n)[None, :], forced] = True
        parent = ~cross  # where a trial keeps its target's gene
        folds = reach * self.factor <= 2.0 or not box.periodic
        bring_in = box.fold if folds else box.project
        for generation in range(generations):
            count = min(n, counter.remaining)
            trials = mutate(members, costs, self.factor, box, others[generation])
            np.copyto(trials, members, where=parent[generation])
            trials = bring_in(trials)
            trial_costs = counter(trials[:count])
            # Greedy one-to-one selection; a trial as good as its target replaces it.
            keep = trial_costs <= costs[:count]
            np.copyto(members[:count], trials[:count], where=keep[:, None])
            np.copyto(costs[:count], trial_costs, where=keep)
