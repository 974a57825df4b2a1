"""Artificial bee colony (ABC), vectorized over the colony.

D. Karaboga, B. Basturk, "A powerful and efficient algorithm for numerical function
optimization: artificial bee colony (ABC) algorithm", J. Global Optimization 39 (2007)
459-471; as used by P. Bhattacharjee et al., "Multi-robot path-planning using artificial
bee colony optimization algorithm", NaBIC 2011 (eq. 8-9; reconstructed in docs/model.md,
section "ABC").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from abc_env.agents import optimizer_kernels
from abc_env.agents.checks import check_int
from abc_env.agents.search import (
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

__all__ = [
    "FITNESS_RULES",
    "LIMIT",
    "SCOUT_RULES",
    "ABCConfig",
    "ArtificialBeeColony",
    "abc_fitness",
    "rank_fitness",
]

LIMIT = 10
"""Default trials before a source is abandoned [recon]: the paper gives no ``limit``.
Karaboga's usual ``Np x D`` (300 with 50 sources and 6 robots) is never reached in the
~19.5 cycles a step gets at the default budget, so scouts never flew (0.000 per step
measured). Measured on paper_o4 with 6 robots, uniform start, 2,000 evaluations, 3 seeds x
12 steps: with the limit out of reach the trial counts at the end of a step have median 1,
90th percentile 5, 99th 12, max 21 (the most-tried source reaches 11.5 on average); with
``scouts="all"`` limit 5 flies 27.8 scouts per step (a near-random restart), 10 flies 2.9,
15 flies 0.6, 20 none. 10, about half the cycles of a step, is the default."""


SCOUT_RULES: tuple[str, ...] = ("all", "one")
"""Scout rules: ``"all"`` replaces every source over ``limit`` each cycle (the paper's
loop, the default); ``"one"`` only the most-tried one (Karaboga's code) [recon]."""

FITNESS_RULES: tuple[str, ...] = ("paper", "rank")
"""Onlooker fitness: ``"paper"`` is eq. 8, ``1/(1+f)`` (the default); ``"rank"`` is
linear ranking, ``(Np - r) / Np`` for the source of rank r (0 = best) [recon]."""


@dataclass(frozen=True)
class ABCConfig:
    """The parameters of :class:`ArtificialBeeColony`, validated on construction.

    Attributes:
        n_sources: Np, number of food sources (= employed bees = onlookers), >= 2
            (default :data:`agents.search.POPULATION`) [recon].
        limit: trials before a source is abandoned, >= 1 (default :data:`LIMIT`);
            None means Karaboga's ``Np * D`` [recon].
        budget: objective evaluations per call of :meth:`ArtificialBeeColony.minimize`,
            >= n_sources (default :data:`agents.search.BUDGET`) [recon].
        scouts: a key of :data:`SCOUT_RULES` (default ``"all"``, the paper's loop).
        fitness: a key of :data:`FITNESS_RULES` (default ``"paper"``, eq. 8).

    Raises:
        ValueError: naming the field and value, for a non-integer or too small one or
            an unknown rule.
    """

    n_sources: int = POPULATION
    limit: int | None = LIMIT
    budget: int = BUDGET
    scouts: str = "all"
    fitness: str = "paper"

    def __post_init__(self) -> None:
        object.__setattr__(self, "n_sources", check_int("n_sources", self.n_sources, minimum=2))
        if self.limit is not None:
            object.__setattr__(self, "limit", check_int("limit", self.limit, minimum=1))
        object.__setattr__(
            self, "budget", check_int("budget", self.budget, minimum=self.n_sources)
        )
        for name, rules in (("scouts", SCOUT_RULES), ("fitness", FITNESS_RULES)):
            if getattr(self, name) not in rules:
                raise ValueError(
                    f"{name}: expected one of {', '.join(rules)}, got {getattr(self, name)!r}"
                )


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


_FITNESS = {"paper": abc_fitness, "rank": rank_fitness}


class ArtificialBeeColony:
    """ABC after Karaboga & Basturk (2007) and NaBIC 2011 eq. 8-9.

    Each cycle has three phases over ``n_sources`` food sources (Np employed bees and Np
    onlookers):

    1. Employed bees: each source i makes one neighbour by changing one random
       dimension j with a random partner k != i, ``v_ij = x_ij + u (x_ij - x_kj)``,
       ``u ~ U[-1, 1]`` (eq. 9); greedy selection; a failure adds 1 to i's trial count.
    2. Onlookers: each of Np onlookers picks a source by roulette on
       ``p_i = fit_i / sum fit`` with ``fit = 1/(1+f)`` (f >= 0) or ``1+|f|`` (eq. 8;
       ``fitness="rank"``: :func:`rank_fitness` [recon]) and makes a neighbour of it by
       eq. 9.
    3. Scouts: every source whose trial count exceeds ``limit`` is replaced by a
       uniform random one (``scouts="all"``, the paper's loop; ``scouts="one"``: only
       the most-tried one, as in Karaboga's code) [recon: the rule option and the
       default ``limit``, :data:`LIMIT`]. Each scout costs one evaluation.

    After each run :attr:`last_stats` holds ``scouts_per_step`` (scouts flown),
    ``selection_pressure`` (the best-to-worst onlooker fitness ratio across the colony,
    the median over the run's onlooker phases; near 1 means a nearly uniform roulette;
    huge while an infeasible source, f ~ 1e9, remains, as after a scout) and
    ``selection_pressure_median`` (best-to-median, blind to a few such outliers; 1.044
    on paper_o4 with 6 robots and the warm start, ~4e4 from a uniform start, where most
    sources stay infeasible; seeds 0-2, docs/model.md, "ABC").

    Synchronous versus Karaboga's sequential order: Karaboga updates the bees one after
    another, so bee i may copy from a partner k that bee k updated earlier in the same
    phase, and two onlookers on the same source see each other's result. Here each
    phase makes all its neighbours from the population as it was at the start of the
    phase and scores them in **one** objective call (Np rows), because the objective is
    vectorized over candidates and one call of Np rows costs far less than Np calls.
    Consequences: partners are the phase-start sources; when several onlookers pick the
    same source, its best neighbour is kept if it beats the source (trials reset to 0),
    otherwise the source's trial count grows by the number of onlookers that failed.
    The budget is counted in rows scored; a phase that would overrun it is cut short
    (only its first bees act), so the colony spends exactly ``budget`` evaluations.

    On a periodic box (headings) eq. 9 uses the shortest signed arc for
    ``x_ij - x_kj`` and wraps ``v`` into (-pi, pi] [recon].

    Args:
        config: the parameters (default ``ABCConfig()``).
        **overrides: fields of :class:`ABCConfig` replacing those of ``config``.

    Attributes:
        config: the validated parameters; ``n_sources``, ``limit``, ``budget``,
            ``scouts`` and ``fitness`` read them.
        last_stats: what the last :meth:`minimize` measured (empty before the first).

    Raises:
        ValueError: naming the parameter and value, for a non-integer or too small one.
    """

    def __init__(self, config: ABCConfig | None = None, **overrides: Any) -> None:
        self.config = configured(ABCConfig, config, overrides)
        self.n_sources = self.config.n_sources
        self.limit = self.config.limit
        self.budget = self.config.budget
        self.scouts = self.config.scouts
        self.fitness = self.config.fitness
        self.last_stats: dict[str, float] = {}

    @property
    def size(self) -> int:
        """Candidates per objective call (the population)."""
        return self.n_sources

    def __repr__(self) -> str:
        return (
            f"ArtificialBeeColony(n_sources={self.n_sources}, limit={self.limit}, "
            f"budget={self.budget}, scouts={self.scouts!r}, fitness={self.fitness!r})"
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
            initial: (m, D) warm-start sources placed first (m <= n_sources), or None.
            budget: evaluations for this run (default: the ``budget`` attribute).
            iterations: run exactly this many cycles instead, uncapped (the
                equal-iterations protocol [recon], :data:`agents.search.EQUAL_ITERATIONS`):
                ``Np + iterations * 2 Np`` evaluations plus one per scout. Not with
                ``budget``.

        Returns:
            The best vector seen, its cost and the evaluations used (== budget, or the
            count above).
        """
        n, dim = self.n_sources, box.dim
        limit = n * dim if self.limit is None else self.limit
        evaluations, iterations = run_limit(self.budget, budget, iterations, n)
        counter = Budget(objective, evaluations, track_best=False)
        colony = _Colony(initial_population(box, n, rng, initial), counter, _FITNESS[self.fitness],
                         box)  # fmt: skip
        # Every cycle's random numbers at once (an upper bound of cycles), so a cycle
        # costs few numpy calls (or compiled ones, agents.optimizer_kernels); scouts draw
        # theirs when they fly. Eq. 9 changes one element x_ij per bee: the numpy path
        # works on flat indices i * D + j into the sources.
        cycles = -(-counter.remaining // (2 * n)) if iterations is None else iterations
        partner = rng.integers(n - 1, size=(cycles, 2, n))
        column = rng.integers(dim, size=(cycles, 2, n))
        u = rng.uniform(-1.0, 1.0, size=(cycles, 2, n))
        spin = rng.random((cycles, n))
        rows = np.arange(n)
        employed_k = partner[:, 0] + (partner[:, 0] >= rows)  # (cycles, n): partner k != i
        if colony.compiled is None:
            target = rows * dim + column  # (cycles, 2, n): where each bee's x_ij goes
            employed_k = employed_k * dim + column[:, 0]
        for cycle in range(cycles):
            if colony.compiled is None:
                colony.employed(box, target[cycle, 0], employed_k[cycle], u[cycle, 0],
                                column[cycle, 0])  # fmt: skip
            else:
                colony.employed_compiled(employed_k[cycle], column[cycle, 0], u[cycle, 0])
            if counter.remaining == 0:
                break
            if colony.compiled is None:
                colony.onlookers(box, spin[cycle], partner[cycle, 1], column[cycle, 1],
                                 u[cycle, 1], target[cycle, 1])  # fmt: skip
            else:
                colony.onlookers_compiled(spin[cycle], partner[cycle, 1], column[cycle, 1],
                                          u[cycle, 1])  # fmt: skip
            colony.scout(box, rng, limit, every=self.scouts == "all")
            if counter.remaining == 0:
                break
        self.last_stats = colony.stats()
        return colony.result()

    @staticmethod
    def _step(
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


class _Colony:
    """The food sources of one :meth:`ArtificialBeeColony.minimize` run and its phases.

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
        step = ArtificialBeeColony._step(box, self.flat[target[:count]],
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
        step = ArtificialBeeColony._step(box, x_ij, flat[(draw + (draw >= chosen)) * dim + j],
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
