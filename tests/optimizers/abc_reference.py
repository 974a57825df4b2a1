"""Reference oracles: ABC's phases on numpy, run from the same draws (and box helpers).

The runtime runs the compiled steps (:mod:`abc_env.agents.optimizers.engine.kernels`,
:mod:`~abc_env.agents.optimizers.engine.abc_kernels`). These are the numpy versions they were
written from, kept here to check them: every number is drawn from the generator in the
runtime's order and each element's arithmetic is the same IEEE operations in the same
order, so the oracle tests compare results exactly (tolerance 0: same bits).
:func:`abc_minimize` stands in for ``ArtificialBeeColony.minimize``
(:mod:`optimizer_reference` has the others).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from abc_env.agents.optimizers.abc import ArtificialBeeColony
from abc_env.agents.optimizers.abc_colony import abc_fitness, colony_stats, rank_fitness
from abc_env.agents.optimizers.base import (
    Budget,
    OptimizeResult,
    SearchBox,
    initial_population,
    run_limit,
)

FITNESS = {"paper": abc_fitness, "rank": rank_fitness}
"""The onlooker fitness rules by name (the compiled phases compute them inline)."""


def fold(box: SearchBox, x: np.ndarray) -> np.ndarray:
    """``x`` (points less than a few widths outside a shared-bounds box) back in, in place.

    Periodic (centred) boxes subtract ``width * rint(x / width)``; other boxes clip.
    """
    lower, upper, width = box.shared_bounds
    if box.periodic:
        turns = np.multiply(x, 1.0 / width)
        np.rint(turns, out=turns)
        turns *= width
        x -= turns
    else:
        np.minimum(x, upper, out=x)
        np.maximum(x, lower, out=x)
    return x


def arc(box: SearchBox, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a - b`` for points in a shared-bounds box, the shortest signed arc when periodic."""
    delta = np.subtract(a, b)
    if box.periodic:
        width = box.shared_bounds[2]
        turns = np.multiply(delta, 1.0 / width)
        np.rint(turns, out=turns)
        turns *= width
        delta -= turns
    return delta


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
    step = arc(box, x_ij, x_kj)  # |u (x_ij - x_kj)| <= one width: one fold suffices
    step *= u
    step += x_ij
    return fold(box, step)


class Colony:
    """The food sources of one ABC run and its phases, on numpy (the compiled phases' oracle).

    :meth:`run` drives the cycles with one objective call per phase: the scouts a
    cycle flies are scored in the same call as the next cycle's employed bees (their
    rows first). Between two calls one step does the work: :meth:`employed_done`
    (selection, then the onlookers' roulette and candidates) and :meth:`onlookers_done`
    (selection, the scouts' choice, then the next employed candidates).

    Args:
        sources: (n, D) initial sources (modified in place as the colony improves).
        counter: the run's evaluation budget (scores the initial sources now).
        fitness: ``(n,) costs -> (n,)`` onlooker fitness (eq. 8 or ranking).
        box: the search box.
    """

    def __init__(
        self,
        sources: np.ndarray,
        counter: Budget,
        fitness: Callable[[np.ndarray], np.ndarray],
        box: SearchBox | None = None,
    ) -> None:
        self.n = n = len(sources)
        self.dim = dim = sources.shape[1]
        self.counter = counter
        self.sources = sources
        self.costs = counter(sources)
        self.trials = np.zeros(n, dtype=np.int64)
        self.batch = np.empty((2 * n, dim))  # a call's rows: scouts, then candidates
        self.chosen = np.empty(n, dtype=np.int64)
        self.worn = np.empty(n, dtype=np.int64)  # the scouts of the last cycle
        self.kept_cost = np.full(1, np.inf)  # the best source a scout threw away
        self.kept_x = np.zeros(dim)
        self.fitness = fitness
        self.scouted = 0
        self.wheels = np.empty((0, n))  # the fitness of every onlooker phase
        self.phases = 0
        self._draws: tuple[np.ndarray, ...] = ()
        self._box = box
        self._limit, self._every = 0, True  # the run's scout rule, set by run

    def run(
        self,
        box: SearchBox,
        rng: np.random.Generator,
        cycles: int,
        limit: int,
        every: bool,
    ) -> None:
        """Run up to ``cycles`` cycles, or until the budget is spent.

        Every cycle's random numbers are drawn first (partners, dimensions, eq. 9
        factors, roulette spins); scouts draw their rows when they fly.

        Args:
            box: the search box.
            rng: the only source of randomness.
            cycles: cycles to run at most.
            limit: the trial count a source must exceed to be abandoned.
            every: replace every such source (the paper's loop); else only the
                most-tried one (Karaboga's code).
        """
        n, counter, batch = self.n, self.counter, self.batch
        self._box, self._limit, self._every = box, limit, every
        self._draw(rng, cycles)
        self.wheels = np.empty((cycles, n))
        count = min(n, counter.remaining) if cycles else 0
        self.build_employed(batch, 0, count, 0)
        scouts = 0  # rows of scouts at the head of the next call
        for cycle in range(cycles):
            scored = counter(batch[: scouts + count])
            onlook = min(n, counter.limit - counter.used)
            self.employed_done(scored, scouts, count, onlook, cycle)
            if onlook == 0:
                break
            self.phases += 1
            scored = counter(batch[:onlook])
            room = counter.limit - counter.used
            following = cycle + 1 < cycles
            scouts = self.onlookers_done(scored, onlook, room, following, cycle + 1)
            count = min(n, room - scouts) if following else 0
            if scouts:
                batch[:scouts] = box.uniform(rng, scouts)
                self.scouted += scouts
                self.build_employed(batch, scouts, count, cycle + 1)  # the scouts' sources too
                if count == 0:
                    self.costs[self.worn[:scouts]] = counter(batch[:scouts])
                    break
            elif count == 0:
                break

    def _draw(self, rng: np.random.Generator, cycles: int) -> None:
        """Every cycle's random numbers; on numpy, eq. 9's flat indices i * D + j."""
        n, dim = self.n, self.dim
        partner = rng.integers(n - 1, size=(cycles, 2, n))
        column = rng.integers(dim, size=(cycles, 2, n))
        u = rng.uniform(-1.0, 1.0, size=(cycles, 2, n))
        spin = rng.random((cycles, n))
        rows = np.arange(n)
        employed_k = partner[:, 0] + (partner[:, 0] >= rows)  # (cycles, n): partner k != i
        target = rows * dim + column  # (cycles, 2, n): where each bee's x_ij goes
        employed_k = employed_k * dim + column[:, 0]
        self._draws = (employed_k, column, u, spin, partner, target)

    def build_employed(self, batch: np.ndarray, scouts: int, count: int, cycle: int) -> None:
        """Scouts' rows to their sources, then the employed bees' neighbours (numpy).

        ``batch[:scouts]`` become the sources ``worn[:scouts]``; rows
        ``[scouts:scouts + count]`` get the employed bees' eq. 9 neighbours of ``cycle``.
        """
        if scouts:
            self.sources[self.worn[:scouts]] = batch[:scouts]
        if count == 0:
            return
        employed_k, column, u = self._draws[:3]
        target = self._draws[5][cycle, 0, :count]
        assert self._box is not None  # set by start, before any phase
        step = eq9_step(self._box, self.sources.reshape(-1)[target],
                        self.sources.reshape(-1)[employed_k[cycle, :count]], u[cycle, 0, :count],
                        column[cycle, 0, :count])  # fmt: skip
        out = batch[scouts : scouts + count]
        np.copyto(out, self.sources[:count])
        out.reshape(-1)[target] = step

    def employed_done(
        self, scored: np.ndarray, scouts: int, count: int, onlook: int, cycle: int
    ) -> None:
        """Scouts' costs, employed selection, then the onlookers' rows (numpy).

        The first ``count`` bees are selected; ``onlook`` onlookers' rows follow.

        Args:
            scored: (scouts + count,) the costs of the batch's rows: the scouts' new
                sources, then the employed bees' neighbours.
            scouts: scouts at the head of the batch (their sources are ``worn``).
            count: employed bees that acted (a cut-short phase: the first only).
            onlook: onlookers to send out next (0: none, the budget is spent).
            cycle: the cycle, which picks the onlookers' draws.
        """
        sources, costs, trials = self.sources, self.costs, self.trials
        if scouts:
            costs[self.worn[:scouts]] = scored[:scouts]
        candidates, candidate_costs = self.batch[scouts : scouts + count], scored[scouts:]
        better = candidate_costs < costs[:count]
        np.copyto(sources[:count], candidates, where=better[:, None])
        np.copyto(costs[:count], candidate_costs, where=better)
        trials[:count] += 1
        np.putmask(trials[:count], better, 0)
        if onlook:
            self._onlookers(onlook, cycle)

    def _onlookers(self, count: int, cycle: int) -> None:
        """Rows [:count] of the batch: roulette on the fitness, eq. 9 (numpy)."""
        n, dim, sources = self.n, self.dim, self.sources
        column, u, spin, partner, target = self._draws[1:]
        flat = sources.reshape(-1)
        fitness = self.fitness(self.costs)
        self.wheels[cycle] = fitness
        wheel = np.cumsum(fitness)
        chosen = np.searchsorted(wheel, spin[cycle, :count] * wheel[-1], side="right")
        np.minimum(chosen, n - 1, out=chosen)
        draw, j = partner[cycle, 1, :count], column[cycle, 1, :count]
        x_ij = flat[chosen * dim + j]
        assert self._box is not None  # set by start, before any phase
        step = eq9_step(self._box, x_ij, flat[(draw + (draw >= chosen)) * dim + j],
                        u[cycle, 1, :count], j)  # fmt: skip
        np.take(sources, chosen, axis=0, out=self.batch[:count])
        self.batch.reshape(-1)[target[cycle, 1, :count]] = step
        self.chosen[:count] = chosen

    def onlookers_done(
        self, candidate_costs: np.ndarray, count: int, room: int, following: bool, cycle: int
    ) -> int:
        """Onlooker selection, the scouts' choice, then the next cycle's employed rows (numpy).

        Each picked source keeps its best neighbour if that beats it; the trial count
        grows by the onlookers that picked it (then resets for a winner). The scouts
        chosen (:meth:`_choose_scouts`, with the run's ``limit`` and ``every``) land in
        ``worn``; without scouts and with a ``following`` cycle, the batch gets that
        cycle's employed candidates.

        Args:
            candidate_costs: (count,) the costs of the onlookers' rows of the batch.
            count: onlookers that acted.
            room: evaluations left in the budget.
            following: whether another cycle follows.
            cycle: the following cycle.

        Returns:
            The scouts chosen (their rows are drawn and scored by :meth:`run`).
        """
        n, sources, costs, trials = self.n, self.sources, self.costs, self.trials
        chosen, candidates = self.chosen[:count], self.batch[:count]
        best_of = costs.copy()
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
        scouts = self._choose_scouts(self._limit, self._every, room)
        if scouts == 0 and following:
            self.build_employed(self.batch, 0, min(n, room), cycle)
        return scouts

    def _choose_scouts(self, limit: int, every: bool, room: int) -> int:
        """Sources over ``limit`` trials (most-tried first, at most ``room``) to ``worn``.

        The best of them is kept (:meth:`result` may return it) and their trial counts
        reset. Returns how many.
        """
        trials = self.trials
        if every:
            worn = np.flatnonzero(trials > limit)
            worn = worn[np.argsort(-trials[worn], kind="stable")]
        else:
            most = int(trials.argmax())
            worn = np.array([most] if trials[most] > limit else [], dtype=np.int64)
        worn = worn[:room]
        for index in worn.tolist():  # the best source thrown away, before any is replaced
            if self.costs[index] < self.kept_cost[0]:
                self.kept_cost[0] = self.costs[index]
                self.kept_x[:] = self.sources[index]
        trials[worn] = 0
        self.worn[: len(worn)] = worn
        return len(worn)

    def scout(self, box: SearchBox, rng: np.random.Generator, limit: int, every: bool) -> None:
        """Scouts on their own: sources over ``limit`` replaced uniformly, then scored.

        A budget running out stops the scouts early (most-tried first).
        """
        scouts = self._choose_scouts(limit, every, self.counter.remaining)
        if scouts:
            worn = self.worn[:scouts]
            self.sources[worn] = box.uniform(rng, scouts)
            self.costs[worn] = self.counter(self.sources[worn])
            self.scouted += scouts

    def stats(self) -> dict[str, float]:
        """As ``ArtificialBeeColony.last_stats``."""
        return colony_stats(self.wheels, self.phases, self.scouted)

    def result(self) -> OptimizeResult:
        """The best source, or the best one a scout threw away if that was better."""
        used = self.counter.used
        if self.kept_cost[0] < self.costs.min():
            return OptimizeResult(x=self.kept_x.copy(), cost=float(self.kept_cost[0]),
                                  evaluations=used)  # fmt: skip
        return OptimizeResult.best_of(self.sources, self.costs, used)


def abc_minimize(
    colony: ArtificialBeeColony,
    objective: Callable[[np.ndarray], np.ndarray],
    box: SearchBox,
    rng: np.random.Generator,
    initial: np.ndarray | None = None,
    budget: int | None = None,
    iterations: int | None = None,
) -> OptimizeResult:
    """``colony.minimize`` on numpy (sets ``colony.last_stats`` too)."""
    config = colony.config
    n, dim = config.population, box.dim
    limit = n * dim if config.limit is None else config.limit
    evaluations, iterations = run_limit(config.budget, budget, iterations, n)
    counter = Budget(objective, evaluations)
    state = Colony(initial_population(box, n, rng, initial), counter, FITNESS[config.fitness],
                   box)  # fmt: skip
    cycles = -(-counter.remaining // (2 * n)) if iterations is None else iterations
    state.run(box, rng, cycles, limit, every=config.scouts == "all")
    colony.last_stats = state.stats()
    return state.result()
