"""The food sources of one ABC run and its phases (employed bees, onlookers, scouts).

:class:`Colony` holds the state of one :meth:`abc_env.agents.abc.ArtificialBeeColony.minimize`
run; :func:`eq9_step` is the paper's eq. 9 on the chosen elements; :func:`abc_fitness`
(eq. 8) and :func:`rank_fitness` are the onlooker fitness rules. See
:mod:`abc_env.agents.abc` for the algorithm and its references.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from abc_env.agents import optimizer_kernels
from abc_env.agents.search import (
    Budget,
    OptimizeResult,
    SearchBox,
)

__all__ = ["FITNESS", "Colony", "abc_fitness", "eq9_step", "rank_fitness"]


def abc_fitness(costs: np.ndarray) -> np.ndarray:
    """Karaboga's fitness, NaBIC 2011 eq. 8: ``1/(1+f)`` for f >= 0, else ``1+|f|``.

    Args:
        costs: (N,) objective values.

    Returns:
        (N,) positive fitness, larger is better.
    """
    costs = np.asarray(costs, dtype=np.float64)
    if costs.size and costs.min() >= 0.0:  # the usual case, in fewer numpy calls
        return 1.0 / (1.0 + costs)
    return np.where(costs >= 0.0, 1.0 / (1.0 + np.abs(costs)), 1.0 + np.abs(costs))


def rank_fitness(costs: np.ndarray) -> np.ndarray:
    """Linear-ranking fitness [recon]: ``(N - r) / N`` for the cost of rank r (0 = best).

    The best source gets 1, the worst 1/N, whatever the spread of the costs (eq. 8's
    ``1/(1+f)`` is nearly flat for f ~ 4,000 with a spread of ~100). Ties rank by index.

    Args:
        costs: (N,) objective values.

    Returns:
        (N,) positive fitness, larger is better.
    """
    costs = np.asarray(costs, dtype=np.float64)
    n = len(costs)
    fitness = np.empty(n)
    fitness[np.argsort(costs, kind="stable")] = np.arange(n, 0, -1) / n
    return fitness


FITNESS = {"paper": abc_fitness, "rank": rank_fitness}


def eq9_step(
    box: SearchBox, x_ij: np.ndarray, x_kj: np.ndarray, u: np.ndarray, column: np.ndarray
) -> np.ndarray:
    """Eq. 9 on the chosen elements: ``x_ij + u (x_ij - x_kj)``, brought into the box.

    Args:
        box: the search box.
        x_ij: (m,) the elements changed.
        x_kj: (m,) the partners' elements.
        u: (m,) factors in [-1, 1].
        column: (m,) the dimension j of each element.
    """
    if not box.uniform_bounds:  # per-dimension bounds: gather each element's
        step = box.difference(x_ij, x_kj, column)
        step *= u
        step += x_ij
        return box.project(step, column)
    step = box.arc(x_ij, x_kj)  # |u (x_ij - x_kj)| <= one width: one fold suffices
    step *= u
    step += x_ij
    return box.fold(step)


class Colony:
    """The food sources of one ABC run (``ArtificialBeeColony.minimize``) and its phases.

    The phases run on numpy (:meth:`employed`, :meth:`onlookers`) or, when numba is
    installed and the box is one the kernels cover, on the compiled kernels of
    :mod:`agents.optimizer_kernels` (:meth:`employed_compiled`,
    :meth:`onlookers_compiled`), with bit-identical results.

    Args:
        sources: (n, D) initial sources (modified in place as the colony improves).
        counter: the run's evaluation budget (scores the initial sources now).
        fitness: ``(n,) costs -> (n,)`` onlooker fitness (eq. 8 or ranking).
        box: the search box (decides whether the compiled phases apply; None: numpy).

    Attributes:
        compiled: the box's constants for the kernels, or None for the numpy phases.
    """

    def __init__(
        self,
        sources: np.ndarray,
        counter: Budget,
        fitness: Callable[[np.ndarray], np.ndarray],
        box: SearchBox | None = None,
    ) -> None:
        self.n = n = len(sources)
        self.dim = sources.shape[1]
        self.counter = counter
        self.sources = sources
        self.flat = sources.reshape(-1)
        self.costs = counter(sources)
        self.trials = np.zeros(n, dtype=np.int64)
        self.candidates = np.empty_like(sources)
        self.candidate_flat = self.candidates.reshape(-1)
        self.best_of = np.empty(n)
        self.kept: tuple[float, np.ndarray | None] = (np.inf, None)  # best scouted-out source
        self.fitness = fitness
        self.scouted = 0
        self.wheels: list[np.ndarray] = []  # the fitness of every onlooker phase
        kernels = optimizer_kernels.KERNELS
        self.compiled = None
        if kernels is not None and box is not None:
            self.compiled = optimizer_kernels.box_constants(box)
        self.chosen = np.empty(n, dtype=np.int64)
        self.most_trials: int | None = None  # the compiled phases' largest trial count

    def employed_compiled(self, partner: np.ndarray, column: np.ndarray, u: np.ndarray) -> None:
        """:meth:`employed` on the compiled kernels.

        Args:
            partner: (n,) each bee's partner source k != i.
            column: (n,) the dimension j.
            u: (n,) eq. 9 factors.
        """
        kernels = optimizer_kernels.KERNELS
        assert kernels is not None  # only called when compiled
        assert self.compiled is not None
        count = min(self.n, self.counter.remaining)
        kernels.abc_employed(self.sources, self.candidates, count, partner, column, u,
                             *self.compiled)  # fmt: skip
        candidate_costs = self.counter(self.candidates[:count])
        kernels.abc_select_employed(self.sources, self.costs, self.trials, self.candidates,
                                    candidate_costs, count)  # fmt: skip

    def onlookers_compiled(
        self, spin: np.ndarray, draw: np.ndarray, j: np.ndarray, u: np.ndarray
    ) -> None:
        """:meth:`onlookers` on the compiled kernels (arguments as there, no ``target``)."""
        kernels = optimizer_kernels.KERNELS
        assert kernels is not None  # only called when compiled
        assert self.compiled is not None
        count = min(self.n, self.counter.remaining)
        paper = self.fitness is abc_fitness  # eq. 8 is computed in the kernel
        fitness = np.empty(self.n) if paper else self.fitness(self.costs)
        self.wheels.append(fitness)
        kernels.abc_onlookers(self.sources, self.costs, self.candidates, self.chosen, fitness,
                              paper, spin, draw, j, u, count, *self.compiled)  # fmt: skip
        candidate_costs = self.counter(self.candidates[:count])
        self.most_trials = kernels.abc_select_onlookers(
            self.sources, self.costs, self.trials, self.candidates, candidate_costs,
            self.chosen, count,
        )  # fmt: skip

    def employed(
        self,
        box: SearchBox,
        target: np.ndarray,
        partner: np.ndarray,
        u: np.ndarray,
        column: np.ndarray,
    ) -> None:
        """Employed bees (a cut-short phase: the first ``count`` bees only).

        Args:
            box: the search box.
            target: (n,) flat index i * D + j of each bee's changed element.
            partner: (n,) flat index k * D + j of its partner's element.
            u: (n,) eq. 9 factors.
            column: (n,) the dimension j.
        """
        count = min(self.n, self.counter.remaining)
        sources, costs, trials = self.sources, self.costs, self.trials
        step = eq9_step(box, self.flat[target[:count]],
                                         self.flat[partner[:count]], u[:count],
                                         column[:count])  # fmt: skip
        np.copyto(self.candidates, sources)
        self.candidate_flat[target[:count]] = step
        candidate_costs = self.counter(self.candidates[:count])
        better = candidate_costs < costs[:count]
        np.copyto(sources[:count], self.candidates[:count], where=better[:, None])
        np.copyto(costs[:count], candidate_costs, where=better)
        trials[:count] += 1
        np.putmask(trials[:count], better, 0)

    def onlookers(
        self,
        box: SearchBox,
        spin: np.ndarray,
        draw: np.ndarray,
        j: np.ndarray,
        u: np.ndarray,
        target: np.ndarray,
    ) -> None:
        """Onlookers: roulette on eq. 8 fitness, all picks from the post-employed state.

        Args:
            box: the search box.
            spin: (n,) uniform draws of the roulette.
            draw: (n,) partner draws in [0, n - 1) (mapped past the chosen source).
            j: (n,) the dimension changed.
            u: (n,) eq. 9 factors.
            target: (n,) flat index bee * D + j where each onlooker's element goes.
        """
        n, dim = self.n, self.dim
        sources, costs, trials, flat = self.sources, self.costs, self.trials, self.flat
        count = min(n, self.counter.remaining)
        fitness = self.fitness(costs)
        self.wheels.append(fitness)
        wheel = np.cumsum(fitness)
        chosen = np.searchsorted(wheel, spin[:count] * wheel[-1], side="right")
        np.minimum(chosen, n - 1, out=chosen)
        draw, j = draw[:count], j[:count]
        x_ij = flat[chosen * dim + j]
        step = eq9_step(box, x_ij, flat[(draw + (draw >= chosen)) * dim + j],
                                         u[:count], j)  # fmt: skip
        candidates = self.candidates
        np.take(sources, chosen, axis=0, out=candidates[:count])
        self.candidate_flat[target[:count]] = step
        candidate_costs = self.counter(candidates[:count])
        # Each picked source keeps its best neighbour if that beats it; the trial
        # count grows by the onlookers that picked it (then resets for a winner).
        best_of = self.best_of
        np.copyto(best_of, costs)
        np.minimum.at(best_of, chosen, candidate_costs)
        won = best_of < costs
        trials += np.bincount(chosen, minlength=n)
        if won.any():
            hit = candidate_costs == best_of[chosen]
            hit &= won[chosen]
            bees = np.flatnonzero(hit)[::-1]  # on a tie the first bee writes last
            sources[chosen[bees]] = candidates[bees]
            costs[chosen[bees]] = candidate_costs[bees]
            np.putmask(trials, won, 0)

    def scout(self, box: SearchBox, rng: np.random.Generator, limit: int, every: bool) -> None:
        """Scouts: sources over ``limit`` trials replaced uniformly at random.

        Args:
            box: the search box.
            rng: draws the new sources (one row each, most-tried source first).
            limit: the trial count a source must exceed to be abandoned.
            every: replace every such source (the paper's loop); else only the
                most-tried one (Karaboga's code). A budget running out stops the
                scouts early (most-tried first).
        """
        if self.most_trials is not None and self.most_trials <= limit:
            return  # known from the compiled onlooker phase: no source is exhausted
        if every:
            worn = np.flatnonzero(self.trials > limit)
            worn = worn[np.argsort(-self.trials[worn], kind="stable")]
        else:
            most = int(self.trials.argmax())
            worn = np.array([most] if self.trials[most] > limit else [], dtype=np.int64)
        worn = worn[: self.counter.remaining]
        if not len(worn):
            return
        for index in worn.tolist():  # the best source thrown away, before any is replaced
            if self.costs[index] < self.kept[0]:
                self.kept = (float(self.costs[index]), self.sources[index].copy())
        # One row each, most-tried first: the same draws as one call per scout, and the
        # objective scores each row on its own, so one call scores them all.
        self.sources[worn] = box.uniform(rng, len(worn))
        self.costs[worn] = self.counter(self.sources[worn])
        self.trials[worn] = 0
        self.scouted += len(worn)
        self.most_trials = None

    def stats(self) -> dict[str, float]:
        """Scouts flown; the best-to-worst and best-to-median fitness ratios (medians)."""
        worst = median = np.nan
        if self.wheels:
            wheels = np.array(self.wheels)  # (phases, n)
            best = wheels.max(axis=1)
            pressure = np.stack([best / wheels.min(axis=1), best / np.median(wheels, axis=1)])
            worst, median = np.median(pressure, axis=1)
        return {
            "scouts_per_step": float(self.scouted),
            "selection_pressure": float(worst),
            "selection_pressure_median": float(median),
        }

    def result(self) -> OptimizeResult:
        """The best source, or the best one a scout threw away if that was better."""
        best = int(self.costs.argmin())
        cost, x = self.kept
        if x is not None and cost < self.costs[best]:
            return OptimizeResult(x=x, cost=cost, evaluations=self.counter.used)
        return OptimizeResult(
            x=self.sources[best].copy(), cost=float(self.costs[best]),
            evaluations=self.counter.used,
        )  # fmt: skip
