"""Compiled bookkeeping of the ABC, DE and PSO loops (numba, optional).

An optimizer step between two objective calls (make the candidates by eq. 9, a DE
mutation and crossover, or a PSO move; then greedy selection) is a few dozen small numpy
calls whose fixed cost (~1-2 us each) rivals the arithmetic on a 50 x 10 population.
These kernels do the same arithmetic as loops, in the same order per element and with
no fast-math, so they give bit-identical populations (a test compares the two paths
on several seeds and objectives). Every random number is still drawn by the callers
from their numpy Generator, exactly as on the numpy path; the kernels only compute.
Between two objective calls one kernel call runs (:func:`agents.optimizer_loop.drive`),
keeping the loop's counts in the run's clock.

They cover boxes whose dimensions share one pair of bounds and that either clip or wrap
around a centred interval (the headings' (-pi, pi]); the optimizers use numpy for any
other box. Install with ``pip install -e ".[fast]"``; ``ABC_ENV_NO_NUMBA=1`` selects
numpy.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from abc_env.envs.observation_kernels import import_numba

__all__ = ["CLOCK_SIZE", "KERNELS", "SCOUTS_DUE", "Kernels", "box_constants"]


class Kernels(NamedTuple):
    """The compiled functions (each one's contract is the comment at its top)."""

    abc_scored: Any
    abc_scouts_placed: Any
    de_generation: Any
    de_distinct: Any
    pso_generation: Any


# The clock's layout is declared here, beside the kernels that read it: numba freezes
# these globals into its cached machine code, which it recompiles when this file changes.
CLOCK_CALL, CLOCK_USED, CLOCK_ROWS, CLOCK_LIMIT, CLOCK_CALLS = range(5)
"""The fields of a run's clock, a (:data:`CLOCK_SIZE`,) int64 array its kernel keeps between
objective calls: the generation of the next candidates (DE, PSO; ABC counts its first call
there), the evaluations used, the rows asked to be scored next, the evaluations allowed
and the generations (or ABC's cycles) of the run."""

ABC_PHASE, ABC_CYCLE, ABC_SCOUTS, ABC_COUNT, ABC_PHASES, ABC_SCOUTED = range(5, 11)
"""ABC's fields of the clock: the phase whose rows are asked for (:data:`ABC_EMPLOYED`,
:data:`ABC_ONLOOKERS` or :data:`ABC_LAST_SCOUTS`), its cycle, the scouts' rows at the head
of the batch, the employed bees' rows after them, the onlooker phases run and the scouts
flown."""

ABC_EMPLOYED, ABC_ONLOOKERS, ABC_LAST_SCOUTS = range(3)
CLOCK_SIZE = 11
SCOUTS_DUE = -2
"""What an ABC kernel returns when scouts fly: the driver
(:func:`agents.optimizer_loop.drive`) draws ``rng.random`` into the first
``clock[ABC_SCOUTS]`` rows of the batch and calls the placing kernel, which maps them into
the box (as ``rng.uniform`` would have drawn them) and returns the rows to score."""


def box_constants(box: Any) -> tuple[bool, float, float, float, float] | None:
    """``(periodic, lower, upper, width, 1 / width)`` of a box the kernels cover, else None.

    Args:
        box: an :class:`agents.search.SearchBox`.
    """
    if not box.uniform_bounds or (box.periodic and not box._centred):
        return None
    lower, upper, width = box._same
    return bool(box.periodic), lower, upper, width, 1.0 / width


# The kernels are module-level functions, not closures made by a factory: numba's disk
# cache finds a module-level function again in a new process, while a closure over
# another compiled function is compiled afresh in every process (1-2 s).
_numba = import_numba()
KERNELS: Kernels | None = None
"""The compiled kernels, or None when numba is missing or ``ABC_ENV_NO_NUMBA`` is set."""

if _numba is not None:
    # -- One element's box arithmetic: ``bring_in``, ``arc``, ``eq9`` (inlined).

    @_numba.njit(cache=True, fastmath=False, inline="always")
    def bring_in(x, periodic, lower, upper, width, inverse):
        # SearchBox.fold of one value: subtract whole turns (centred periodic) or clip.
        if periodic:
            return x - np.rint(x * inverse) * width
        return max(min(x, upper), lower)

    @_numba.njit(cache=True, fastmath=False, inline="always")
    def arc(a, b, periodic, width, inverse):
        # SearchBox.arc of one pair: a - b, as the shortest signed arc when periodic.
        delta = a - b
        if periodic:
            delta = delta - np.rint(delta * inverse) * width
        return delta

    @_numba.njit(cache=True, fastmath=False, inline="always")
    def eq9(x, partner, u, periodic, lower, upper, width, inverse):
        # ArtificialBeeColony._step of one element: x + u (x - partner), brought in.
        return bring_in(arc(x, partner, periodic, width, inverse) * u + x,
                        periodic, lower, upper, width, inverse)  # fmt: skip

    # -- A run's clock (CLOCK_* fields): the rows scored, and the rows asked next.

    @_numba.njit(cache=True, fastmath=False, inline="always")
    def clock_take(clock, scored):
        # The rows the last call asked for, now scored: counted, and returned (-1 if the
        # costs scored are not that many; the driver raises).
        rows = clock[CLOCK_ROWS]
        if len(scored) != rows:
            return -1
        clock[CLOCK_USED] += rows
        return rows

    @_numba.njit(cache=True, fastmath=False, inline="always")
    def clock_ask(clock, n):
        # Ask for up to n rows, as many as the budget has left; returns how many.
        rows = min(n, clock[CLOCK_LIMIT] - clock[CLOCK_USED])
        clock[CLOCK_ROWS] = rows
        return rows

    # -- ABC's phases (abc_scored below runs them in turn): the employed bees' candidates.

    @_numba.njit(cache=True, fastmath=False)
    def abc_employed(sources, draws, columns, factors, worn, periodic, lower, upper, width,
                     inverse, batch, scouts, count, cycle):  # fmt: skip
        # The scouts' new sources batch[:scouts] go to sources[worn[:scouts]]; then rows
        # [scouts:scouts + count] of batch: source i with element column[i] moved by
        # eq. 9 towards/away from source k = draw[i] mapped past i; draw, column and u
        # are the cycle's rows of draws, columns and factors (cycles, 2, n; the employed
        # bees' half 0). Called by abc_scored and abc_scouts_placed.
        dim = sources.shape[1]
        for a in range(scouts):
            sources[worn[a], :] = batch[a, :]
        draw, column, u = draws[cycle, 0], columns[cycle, 0], factors[cycle, 0]
        for i in range(count):
            row = scouts + i
            for d in range(dim):
                batch[row, d] = sources[i, d]
            j, k = column[i], draw[i] + (draw[i] >= i)
            batch[row, j] = eq9(sources[i, j], sources[k, j], u[i], periodic, lower, upper,
                                width, inverse)  # fmt: skip

    # -- The employed phase's selection, then the onlookers' roulette and candidates.

    @_numba.njit(cache=True, fastmath=False)
    def abc_employed_done(sources, costs, trials, wheels, rank, spins, draws, columns, factors,
                          chosen, out, worn, periodic, lower, upper, width, inverse, scored,
                          scouts, count, onlook, cycle):  # fmt: skip
        # The call scored out[:scouts + count]: the scouts' costs scored[:scouts] go to
        # costs[worn[:scouts]]; then greedy selection of the first count bees against
        # their neighbours out[scouts + i] (costs scored[scouts + i]): a strictly better
        # neighbour replaces its source (trials reset), otherwise the trial count grows
        # by one. Then, for
        # onlook > 0 onlookers: fitness filled with agents.abc_colony.abc_fitness(costs)
        # (eq. 8) or rank_fitness (rank), the roulette on its cumulative sum (np.cumsum,
        # np.searchsorted side="right"), and rows [:onlook] of out made by eq. 9 on the
        # chosen source with partner draw (mapped past it). fitness, spin, draw, column
        # and u are the cycle's rows of wheels, spins (cycles, n), draws, columns and
        # factors (cycles, 2, n; the onlookers' half 1).
        fitness, spin, draw = wheels[cycle], spins[cycle], draws[cycle, 1]
        column, u = columns[cycle, 1], factors[cycle, 1]
        for a in range(scouts):
            costs[worn[a]] = scored[a]
        for i in range(count):
            if scored[scouts + i] < costs[i]:
                sources[i, :] = out[scouts + i, :]
                costs[i] = scored[scouts + i]
                trials[i] = 0
            else:
                trials[i] += 1
        if onlook == 0:
            return
        n, dim = sources.shape
        if rank:
            order = np.argsort(costs, kind="mergesort")  # stable, as kind="stable"
            for r in range(n):
                fitness[order[r]] = (n - r) / n
        else:
            for i in range(n):
                c = costs[i]
                fitness[i] = 1.0 / (1.0 + c) if c >= 0.0 else 1.0 + abs(c)
        wheel = np.empty(n)
        total = 0.0
        for i in range(n):
            total += fitness[i]
            wheel[i] = total
        for b in range(onlook):
            value = spin[b] * wheel[n - 1]
            low, high = 0, n  # the first index whose wheel exceeds value
            while low < high:
                middle = (low + high) // 2
                if wheel[middle] <= value:
                    low = middle + 1
                else:
                    high = middle
            c = min(low, n - 1)
            chosen[b] = c
            k = draw[b] + (draw[b] >= c)
            for d in range(dim):
                out[b, d] = sources[c, d]
            j = column[b]
            out[b, j] = eq9(sources[c, j], sources[k, j], u[b], periodic, lower, upper,
                            width, inverse)  # fmt: skip

    # -- The onlookers' selection, the scouts' choice, then the next employed candidates.

    @_numba.njit(cache=True, fastmath=False)
    def abc_onlookers_done(sources, costs, trials, candidates, chosen, limit, every, worn,
                           kept_cost, kept_x, draws, columns, factors, periodic, lower,
                           upper, width, inverse, candidate_costs, count, room, following,
                           cycle):  # fmt: skip
        # Each picked source keeps its best onlooker (the first bee on a tie) if that
        # beats it (trials reset); else its trials grow by the onlookers that picked it.
        # Scouts: the sources over limit trials (every: all, most-tried first, ties by
        # index; else the first most-tried one), at most room, go to worn[:w]; the best
        # of them (cost below kept_cost[0]) to kept_cost/kept_x; their trials reset.
        # Without scouts and with a following cycle, candidates[:min(n, room)] become
        # its employed bees' (abc_employed of that cycle). Returns w.
        n = len(costs)
        best = costs.copy()
        winner = np.full(n, -1)
        for b in range(count):
            c = chosen[b]
            trials[c] += 1
            if candidate_costs[b] < best[c]:
                best[c] = candidate_costs[b]
                winner[c] = b
        most = 0
        for c in range(n):
            if winner[c] >= 0:
                sources[c, :] = candidates[winner[c], :]
                costs[c] = best[c]
                trials[c] = 0
            if trials[c] > trials[most]:
                most = c
        w = 0
        if trials[most] > limit:
            if every:
                for c in range(n):
                    if trials[c] > limit:
                        slot = w  # insertion keeping trials descending, ties in order
                        while slot > 0 and trials[worn[slot - 1]] < trials[c]:
                            worn[slot] = worn[slot - 1]
                            slot -= 1
                        worn[slot] = c
                        w += 1
            else:
                worn[0] = most
                w = 1
            w = min(w, room)
            for a in range(w):
                c = worn[a]
                if costs[c] < kept_cost[0]:
                    kept_cost[0] = costs[c]
                    kept_x[:] = sources[c, :]
            for a in range(w):
                trials[worn[a]] = 0
        if w == 0 and following:
            abc_employed(sources, draws, columns, factors, worn, periodic, lower, upper,
                         width, inverse, candidates, 0, min(n, room), cycle)  # fmt: skip
        return w

    # -- ABC's run: the phases in turn, one call between two objective calls.

    @_numba.njit(cache=True, fastmath=False)
    def abc_scored(sources, costs, trials, wheels, rank, spins, draws, columns, factors, chosen,
                   batch, worn, kept_cost, kept_x, limit, every, periodic, lower, upper, width,
                   inverse, clock, scored):  # fmt: skip
        # agents.abc_colony.Colony.run's loop between two objective calls: scored holds the
        # costs of the rows of batch the clock asked for, of the phase clock[ABC_PHASE].
        # The employed bees' (and the scouts' at their head): abc_employed_done, then the
        # onlookers' rows; the onlookers': abc_onlookers_done, then the next cycle's
        # employed rows, or SCOUTS_DUE (abc_scouts_placed follows once they are drawn);
        # the last scouts': their costs. The first call (clock[CLOCK_CALL] 0, nothing
        # scored) makes the first cycle's employed rows. Returns the rows to score next,
        # 0 at the end of the run, -1 for costs of another length.
        n = len(costs)
        rows = clock_take(clock, scored)
        if rows < 0:
            return -1
        phase, cycle = clock[ABC_PHASE], clock[ABC_CYCLE]
        if clock[CLOCK_CALL] == 0:
            clock[CLOCK_CALL] = 1
            count = clock_ask(clock, n)
            clock[ABC_COUNT] = count
            abc_employed(sources, draws, columns, factors, worn, periodic, lower, upper, width,
                         inverse, batch, 0, count, 0)  # fmt: skip
            return count
        if phase == ABC_EMPLOYED:
            onlook = clock_ask(clock, n)
            abc_employed_done(sources, costs, trials, wheels, rank, spins, draws, columns,
                              factors, chosen, batch, worn, periodic, lower, upper, width,
                              inverse, scored, clock[ABC_SCOUTS], clock[ABC_COUNT], onlook,
                              cycle)  # fmt: skip
            if onlook == 0:
                return 0
            clock[ABC_PHASES] += 1
            clock[ABC_PHASE] = ABC_ONLOOKERS
            return onlook
        if phase == ABC_LAST_SCOUTS:
            for a in range(rows):
                costs[worn[a]] = scored[a]
            return 0
        room = clock[CLOCK_LIMIT] - clock[CLOCK_USED]
        following = cycle + 1 < clock[CLOCK_CALLS]
        scouts = abc_onlookers_done(sources, costs, trials, batch, chosen, limit, every, worn,
                                    kept_cost, kept_x, draws, columns, factors, periodic,
                                    lower, upper, width, inverse, scored, rows, room,
                                    following, cycle + 1)  # fmt: skip
        count = min(n, room - scouts) if following else 0
        clock[ABC_CYCLE], clock[ABC_SCOUTS], clock[ABC_COUNT] = cycle + 1, scouts, count
        if scouts:
            clock[ABC_SCOUTED] += scouts
            return SCOUTS_DUE
        clock[ABC_PHASE] = ABC_EMPLOYED
        clock[CLOCK_ROWS] = count
        return count

    @_numba.njit(cache=True, fastmath=False)
    def abc_scouts_placed(sources, draws, columns, factors, worn, periodic, lower, upper, width,
                          inverse, batch, clock):  # fmt: skip
        # After abc_scored returned SCOUTS_DUE and rng.random was drawn into
        # batch[:clock[ABC_SCOUTS]]: each value u becomes lower + width * u (the value
        # rng.uniform(lower, upper) makes of the same draw), the rows become their
        # sources and the employed rows of the cycle follow them (abc_employed); with
        # none (the run's last rows), only the scouts are scored. Returns the rows to
        # score.
        scouts, count = clock[ABC_SCOUTS], clock[ABC_COUNT]
        for a in range(scouts):
            for d in range(batch.shape[1]):
                batch[a, d] = lower + width * batch[a, d]
        abc_employed(sources, draws, columns, factors, worn, periodic, lower, upper, width,
                     inverse, batch, scouts, count, clock[ABC_CYCLE])  # fmt: skip
        clock[ABC_PHASE] = ABC_EMPLOYED if count else ABC_LAST_SCOUTS
        clock[CLOCK_ROWS] = scouts + count
        return scouts + count

    # -- DE/rand/1/bin trials, greedy selection, and the distinct partners' mapping.

    @_numba.njit(cache=True, fastmath=False)
    def de_generation(members, costs, trials, picks, uniforms, genes, crossover, factor,
                      periodic, lower, upper, width, inverse, clock, trial_costs):  # fmt: skip
        # Greedy one-to-one selection of the trials just scored (trial_costs: the rows of
        # trials the clock asked for; a trial as good as its target replaces it); then,
        # before the run's last selection, the next trials by DE/rand/1/bin: the mutant
        # x_r1 + F (x_r2 - x_r3) where uniform < crossover or at the forced gene, the
        # target's gene elsewhere; every gene brought in. others, uniform and forced are
        # the generation's rows of picks, uniforms and genes. Returns the rows to score.
        count = clock_take(clock, trial_costs)
        for i in range(count):
            if trial_costs[i] <= costs[i]:
                members[i, :] = trials[i, :]
                costs[i] = trial_costs[i]
        generation = clock[CLOCK_CALL]
        clock[CLOCK_CALL] = generation + 1
        if count < 0 or generation == clock[CLOCK_CALLS]:
            return count if count < 0 else 0
        n, dim = members.shape
        others, uniform, forced = picks[generation], uniforms[generation], genes[generation]
        for i in range(n):
            r1, r2, r3 = others[i, 0], others[i, 1], others[i, 2]
            for d in range(dim):
                if uniform[i, d] < crossover or d == forced[i]:
                    value = arc(members[r2, d], members[r3, d], periodic, width, inverse)
                    value = value * factor + members[r1, d]
                else:
                    value = members[i, d]
                trials[i, d] = bring_in(value, periodic, lower, upper, width, inverse)
        return clock_ask(clock, n)

    @_numba.njit(cache=True, fastmath=False)
    def de_distinct(draws, picks):
        # agents.de._distinct_others after its draws: pick m of member i is draws[m]
        # (uniform over the n - 1 - m members left) mapped past i and the earlier picks,
        # in ascending order (each step past one moves the pick up by one).
        count, rounds, n = draws.shape
        excluded = np.empty(count + 1, dtype=np.int64)
        for r in range(rounds):
            for i in range(n):
                excluded[0] = i
                for m in range(count):
                    pick = draws[m, r, i]
                    for e in range(m + 1):
                        if pick >= excluded[e]:
                            pick += 1
                    picks[r, i, m] = pick
                    slot = m + 1  # insert, keeping excluded[: m + 2] sorted
                    while slot > 0 and excluded[slot - 1] > pick:
                        excluded[slot] = excluded[slot - 1]
                        slot -= 1
                    excluded[slot] = pick

    # -- The PSO move and the personal bests' update.

    @_numba.njit(cache=True, fastmath=False)
    def pso_generation(positions, velocities, best_positions, best_costs, draws, cognitive,
                       social, inertia, clamp, periodic, lower, upper, width, inverse, clock,
                       costs):  # fmt: skip
        # A particle's personal best moves to its position where that is strictly better
        # (costs: the rows of positions the clock asked for); then, before the run's last
        # selection, v = w v + (r1 c1) arc(pbest, x) + (r2 c2) arc(gbest, x), clamped,
        # and x += v brought in; r1, r2 = pulls[0], pulls[1], pulls = draws[iteration];
        # gbest is the first particle of least best cost (argmin). Returns the rows to
        # score.
        count = clock_take(clock, costs)
        for i in range(count):
            if costs[i] < best_costs[i]:
                best_positions[i, :] = positions[i, :]
                best_costs[i] = costs[i]
        iteration = clock[CLOCK_CALL]
        clock[CLOCK_CALL] = iteration + 1
        if count < 0 or iteration == clock[CLOCK_CALLS]:
            return count if count < 0 else 0
        n, dim = positions.shape
        pulls = draws[iteration]
        leader = 0
        for i in range(1, n):
            if best_costs[i] < best_costs[leader]:
                leader = i
        for i in range(n):
            for d in range(dim):
                x = positions[i, d]
                v = velocities[i, d] * inertia
                pull = pulls[0, i, d] * cognitive
                v = v + arc(best_positions[i, d], x, periodic, width, inverse) * pull
                pull = pulls[1, i, d] * social
                v = v + arc(best_positions[leader, d], x, periodic, width, inverse) * pull
                v = max(min(v, clamp[d]), -clamp[d])
                velocities[i, d] = v
                positions[i, d] = bring_in(x + v, periodic, lower, upper, width, inverse)
        return clock_ask(clock, n)

    KERNELS = Kernels(abc_scored, abc_scouts_placed, de_generation, de_distinct,
                      pso_generation)  # fmt: skip
