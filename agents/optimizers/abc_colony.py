"""The food sources of one ABC run and its phases (employed bees, onlookers, scouts).

:class:`Colony` holds the state of one
:meth:`abc_env.agents.optimizers.abc.ArtificialBeeColony.minimize` run; :func:`eq9_step` is
the paper's eq. 9 on the chosen elements; :func:`abc_fitness` (eq. 8) and
:func:`rank_fitness` are the onlooker fitness rules. See
:mod:`abc_env.agents.optimizers.abc` for the algorithm and its references.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np

from abc_env.agents.optimizers import kernels as optimizer_kernels
from abc_env.agents.optimizers import loop as optimizer_loop
from abc_env.agents.optimizers.base import (
    Budget,
    OptimizeResult,
    SearchBox,
)

__all__ = ["FITNESS", "Colony", "abc_fitness", "eq9_step", "rank_fitness", "sorted_median"]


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


def sorted_median(rows: np.ndarray) -> np.ndarray:
    """(m, k) rows sorted ascending -> (m,) medians, the values ``np.median(axis=1)`` gives.

    The middle element, or the mean of the two middle ones (``(a + b) / 2``, as
    ``np.median``'s mean of two), without ``np.median``'s partition and checks.
    """
    k = rows.shape[1]
    if k % 2:
        return rows[:, k // 2].copy()
    return (rows[:, k // 2 - 1] + rows[:, k // 2]) / 2.0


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

    :meth:`run` drives the cycles with one objective call per phase: the scouts a
    cycle flies are scored in the same call as the next cycle's employed bees (their
    rows first; the objective scores each row on its own, so the costs are those of
    separate calls). Between two calls one step does the work: :meth:`employed_done`
    (selection, then the onlookers' roulette and candidates) and :meth:`onlookers_done`
    (selection, the scouts' choice, then the next employed candidates). The steps run on
    numpy or, when numba is installed and the box is one the kernels cover, on the
    compiled kernels of :mod:`agents.optimizer_kernels`, with bit-identical results.

    Args:
        sources: (n, D) initial sources (modified in place as the colony improves).
        counter: the run's evaluation budget (scores the initial sources now).
        fitness: ``(n,) costs -> (n,)`` onlooker fitness (eq. 8 or ranking).
        box: the search box (decides whether the compiled steps apply; None: numpy).

    Attributes:
        compiled: the box's constants for the kernels, or None for the numpy steps.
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
        kernels = optimizer_kernels.KERNELS
        self.compiled = None
        if kernels is not None and box is not None and fitness in (abc_fitness, rank_fitness):
            self.compiled = optimizer_kernels.box_constants(box)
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
        if self.compiled is not None and optimizer_kernels.KERNELS is not None:
            if cycles:
                self._run_compiled(rng, cycles)
            return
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

    def _run_compiled(self, rng: np.random.Generator, cycles: int) -> None:
        """:meth:`run`'s loop on the compiled kernels (``optimizer_kernels.abc_scored``).

        The same phases with bit-identical results: the kernels keep the loop's counts
        in the run's clock, so between two objective calls only one compiled call runs;
        the scouts' rows are drawn from ``rng`` when the kernel asks for them.
        """
        kernels = optimizer_kernels.KERNELS
        assert kernels is not None  # run checked both
        assert self.compiled is not None
        column, u, spin, partner = self._draws
        sources, worn, batch = self.sources, self.worn, self.batch
        bound = (sources, self.costs, self.trials, self.wheels, self.fitness is rank_fitness,
                 spin, partner, column, u, self.chosen, batch, worn, self.kept_cost,
                 self.kept_x, self._limit, self._every, *self.compiled)  # fmt: skip
        place = functools.partial(kernels.abc_scouts_placed, sources, partner, column, u, worn,
                                  *self.compiled, batch)  # fmt: skip
        clock = optimizer_loop.drive(kernels.abc_scored, bound, self.counter, batch, cycles,
                                     rng, place)  # fmt: skip
        self.scouted += int(clock[optimizer_kernels.ABC_SCOUTED])
        self.phases = int(clock[optimizer_kernels.ABC_PHASES])

    def _draw(self, rng: np.random.Generator, cycles: int) -> None:
        """Every cycle's random numbers; on numpy, eq. 9's flat indices i * D + j."""
        n, dim = self.n, self.dim
        partner = rng.integers(n - 1, size=(cycles, 2, n))
        column = rng.integers(dim, size=(cycles, 2, n))
        u = rng.uniform(-1.0, 1.0, size=(cycles, 2, n))
        spin = rng.random((cycles, n))
        if self.compiled is not None:  # the kernels map the partners themselves
            self._draws = (column, u, spin, partner)
            return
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

        Args:
            box: the search box.
            rng: draws the new sources (one row each, most-tried source first).
            limit: the trial count a source must exceed to be abandoned.
            every: replace every such source (the paper's loop); else only the
                most-tried one (Karaboga's code). A budget running out stops the
                scouts early (most-tried first).
        """
        scouts = self._choose_scouts(limit, every, self.counter.remaining)
        if scouts:
            worn = self.worn[:scouts]
            self.sources[worn] = box.uniform(rng, scouts)
            self.costs[worn] = self.counter(self.sources[worn])
            self.scouted += scouts

    def stats(self) -> dict[str, float]:
        """Scouts flown; the best-to-worst and best-to-median fitness ratios (medians)."""
        worst = median = np.nan
        if self.phases:
            wheels = self.wheels[: self.phases]  # (phases, n), sorted ascending in place
            wheels.sort(axis=1)
            best = wheels[:, -1]
            pressure = np.empty((2, self.phases))  # best-to-worst, best-to-median
            np.divide(best, wheels[:, 0], out=pressure[0])
            np.divide(best, sorted_median(wheels), out=pressure[1])
            pressure.sort(axis=1)
            worst, median = sorted_median(pressure)
        return {
            "scouts_per_step": float(self.scouted),
            "selection_pressure": float(worst),
            "selection_pressure_median": float(median),
        }

    def result(self) -> OptimizeResult:
        """The best source, or the best one a scout threw away if that was better."""
        used = self.counter.used
        if self.kept_cost[0] < self.costs.min():
            return OptimizeResult(x=self.kept_x.copy(), cost=float(self.kept_cost[0]),
                                  evaluations=used)  # fmt: skip
        return OptimizeResult.best_of(self.sources, self.costs, used)
