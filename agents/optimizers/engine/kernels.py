"""The compiled steps of the optimizers (numba): DE, PSO and random search; ABC's imported.

Every optimizer step between two objective calls (select with the costs just scored, make
the next candidates) is one compiled call: ``kernel(*bound, clock, costs) -> rows``, where
``bound`` holds the run's arrays and constants, ``clock`` the run's counts (the fields
``CLOCK_*``, and ABC's ``ABC_*`` in :mod:`~abc_env.agents.optimizers.engine.abc_kernels`) and
``costs`` the costs of the rows the last call asked for (none on the first call). A kernel
returns the rows of its batch to score next, 0 at the end of the run, -1 for costs of
another length than asked, or ``DRAWS_DUE``
(:mod:`~abc_env.agents.optimizers.engine.kernel_base` has the clock and the box arithmetic the
steps share). The loops that call the kernels are
:func:`abc_env.agents.optimizers.engine.loop.drive` and the fused loops of
:mod:`~abc_env.agents.optimizers.engine.fused_loop`.

Every random number is drawn from the run's numpy Generator, by the optimizer before the
run or by the loop when a kernel returns ``DRAWS_DUE``; the kernels only compute (no
fast-math: each element's arithmetic is numpy's, in numpy's order).

Boxes covered: every dimension shares one pair of bounds, and a periodic box is centred
(the headings' (-pi, pi]); :func:`box_constants` raises for any other.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numba
import numpy as np

from abc_env.agents.optimizers.engine.abc_kernels import abc_scored
from abc_env.agents.optimizers.engine.kernel_base import (
    CLOCK_DRAWS,
    CLOCK_LIMIT,
    CLOCK_ROWS,
    CLOCK_USED,
    arc,
    box_constants,
    bring_in,
    clock_ask,
    clock_draw,
    clock_next,
    clock_take,
    least,
)

__all__ = ["KERNELS", "STRATEGIES", "Kernels", "box_constants"]

RANDOM_DRAWN = 6
"""Random search's field of the clock: 1 while its batch holds fresh draws to map."""

STRATEGIES: tuple[str, ...] = ("rand/1/bin", "best/1/bin", "current-to-best/1/bin")
"""DE's mutations, by their index in :func:`de_generation` (``strategy``)."""


class Kernels(NamedTuple):
    """The compiled functions a run calls from Python (contracts: the comment at each top)."""

    abc_scored: Any
    de_generation: Any
    de_distinct: Any
    pso_generation: Any
    random_generation: Any


# -- DE: greedy selection, then the next trials by the strategy, binomial crossover.


@numba.njit(cache=True, fastmath=False)
def de_generation(
    members,
    costs,
    trials,
    picks,
    uniforms,
    genes,
    strategy,
    crossover,
    factor,
    periodic,
    lower,
    upper,
    width,
    inverse,
    clock,
    trial_costs,
):
    # Greedy one-to-one selection of the trials just scored (a trial as good as its target
    # replaces it); then, before the run's last selection, the next trials: the mutant of
    # STRATEGIES[strategy] where uniform < crossover or at the forced gene, the target's
    # gene elsewhere, every gene brought in. rand/1: x_r1 + F arc(x_r2, x_r3); best/1:
    # x_best + F arc(x_r1, x_r2); current-to-best/1: x_i + F (arc(x_best, x_i) +
    # arc(x_r1, x_r2)); best: the first member of least cost. others, uniform and forced
    # are the generation's rows of picks (G, n, k), uniforms (G, n, D) and genes (G, n).
    count = clock_take(clock, trial_costs)
    for i in range(count):
        if trial_costs[i] <= costs[i]:
            members[i, :] = trials[i, :]
            costs[i] = trial_costs[i]
    generation = clock_next(clock, count)
    if generation < 0:
        return min(count, 0)
    n, dim = members.shape
    others, uniform, forced = picks[generation], uniforms[generation], genes[generation]
    best = 0 if strategy == 0 else least(costs, n)  # rand/1 needs no best
    for i in range(n):
        r1, r2 = others[i, 0], others[i, 1]
        for d in range(dim):
            if uniform[i, d] < crossover or d == forced[i]:
                if strategy == 0:
                    value = (
                        arc(members[r2, d], members[others[i, 2], d], periodic, width, inverse)
                        * factor
                        + members[r1, d]
                    )
                elif strategy == 1:
                    value = arc(members[r1, d], members[r2, d], periodic, width, inverse)
                    value = value * factor + members[best, d]
                else:
                    x = members[i, d]
                    value = arc(members[best, d], x, periodic, width, inverse)
                    value = value + arc(members[r1, d], members[r2, d], periodic, width, inverse)
                    value = value * factor + x
            else:
                value = members[i, d]
            trials[i, d] = bring_in(value, periodic, lower, upper, width, inverse)
    return clock_ask(clock, n)


@numba.njit(cache=True, fastmath=False)
def de_distinct(draws, picks):  # pragma: no cover - compiled
    # picks[r, i, :] = count distinct members != i: pick m of member i is draws[m, r, i]
    # (uniform over the n - 1 - m members left) mapped past i and the earlier picks, in
    # ascending order (each step past one moves the pick up by one).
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


# -- PSO: the personal bests' update, then the move.


@numba.njit(cache=True, fastmath=False)
def pso_generation(
    positions,
    velocities,
    best_positions,
    best_costs,
    draws,
    cognitive,
    social,
    inertia,
    clamp,
    periodic,
    lower,
    upper,
    width,
    inverse,
    clock,
    costs,
):  # pragma: no cover - compiled
    # A particle's personal best moves to its position where that is strictly better
    # (costs: the rows of positions the clock asked for); then, before the run's last
    # selection, v = w v + (r1 c1) arc(pbest, x) + (r2 c2) arc(gbest, x), clamped to
    # +-clamp[d], and x += v brought in; r1, r2 = pulls[0], pulls[1] of pulls =
    # draws[iteration] (iterations, 2, n, D); gbest: the first particle of least best cost.
    count = clock_take(clock, costs)
    for i in range(count):
        if costs[i] < best_costs[i]:
            best_positions[i, :] = positions[i, :]
            best_costs[i] = costs[i]
    iteration = clock_next(clock, count)
    if iteration < 0:
        return min(count, 0)
    n, dim = positions.shape
    pulls = draws[iteration]
    leader = least(best_costs, n)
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


# -- Random search: keep the best row scored, then ask for fresh uniform rows.


@numba.njit(cache=True, fastmath=False)
def random_generation(
    batch, best_x, best_cost, periodic, lower, upper, width, inverse, clock, costs
):  # pragma: no cover - compiled
    # After DRAWS_DUE (clock[RANDOM_DRAWN]): each draw u of batch[:rows] becomes
    # lower + width * u (rng.uniform(lower, upper)'s value of the same draw) and the rows
    # are asked to be scored. Otherwise the first row of least cost among those scored
    # replaces best_x[0] (cost best_cost[0]) if strictly better; then, before the run's
    # last iteration ends, min(n, budget left) fresh rows are asked for as DRAWS_DUE.
    if clock[RANDOM_DRAWN]:
        clock[RANDOM_DRAWN] = 0
        rows = clock[CLOCK_DRAWS]
        for i in range(rows):
            for d in range(batch.shape[1]):
                batch[i, d] = lower + width * batch[i, d]
        clock[CLOCK_ROWS] = rows
        return rows
    count = clock_take(clock, costs)
    for i in range(count):
        if costs[i] < best_cost[0]:
            best_cost[0] = costs[i]
            best_x[0, :] = batch[i, :]
    iteration = clock_next(clock, count)
    if iteration < 0:
        return min(count, 0)
    rows = min(len(batch), clock[CLOCK_LIMIT] - clock[CLOCK_USED])
    if rows == 0:
        return 0
    clock[RANDOM_DRAWN] = 1
    return clock_draw(clock, rows)


KERNELS = Kernels(abc_scored, de_generation, de_distinct, pso_generation, random_generation)
"""The compiled steps the optimizers run (numba is a dependency: always available)."""
