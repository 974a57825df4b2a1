"""Artificial bee colony (ABC), vectorized over the colony.

D. Karaboga, B. Basturk, "A powerful and efficient algorithm for numerical function
optimization: artificial bee colony (ABC) algorithm", J. Global Optimization 39 (2007)
459-471; as used by P. Bhattacharjee et al., "Multi-robot path-planning using artificial
bee colony optimization algorithm", NaBIC 2011 (eq. 8-9; reconstructed in docs/model.md,
section "ABC").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from abc_env.agents.optimizers.abc_colony import FITNESS, Colony, abc_fitness, rank_fitness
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
from abc_env.agents.validation import check_int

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
        object.__setattr__(self, "budget", check_int("budget", self.budget, minimum=self.n_sources))
        for name, rules in (("scouts", SCOUT_RULES), ("fitness", FITNESS_RULES)):
            if getattr(self, name) not in rules:
                raise ValueError(
                    f"{name}: expected one of {', '.join(rules)}, got {getattr(self, name)!r}"
                )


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
       default ``limit``, :data:`LIMIT`]. Each scout costs one evaluation; its row is
       scored in the same objective call as the next cycle's employed bees.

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
        colony = Colony(initial_population(box, n, rng, initial), counter, FITNESS[self.fitness],
                         box)  # fmt: skip
        # Every cycle's random numbers are drawn at once (an upper bound of cycles), so a
        # cycle costs few numpy calls (or compiled ones, agents.optimizer_kernels).
        cycles = -(-counter.remaining // (2 * n)) if iterations is None else iterations
        colony.run(box, rng, cycles, limit, every=self.scouts == "all")
        self.last_stats = colony.stats()
        return colony.result()
