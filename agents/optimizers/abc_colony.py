"""ABC's onlooker fitness rules and the statistics of a run.

:func:`abc_fitness` (eq. 8) and :func:`rank_fitness` are the onlooker fitness rules (the
compiled phases, :mod:`~abc_env.agents.optimizers.engine.abc_kernels`, compute the same numbers);
:func:`colony_stats` reads a run's roulette wheels. See
:mod:`abc_env.agents.optimizers.abc` for the algorithm and its references.
"""

from __future__ import annotations

import numpy as np

__all__ = ["abc_fitness", "colony_stats", "rank_fitness", "sorted_median"]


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


def sorted_median(rows: np.ndarray) -> np.ndarray:
    """(m, k) rows sorted ascending -> (m,) medians, the values ``np.median(axis=1)`` gives.

    The middle element, or the mean of the two middle ones (``(a + b) / 2``, as
    ``np.median``'s mean of two), without ``np.median``'s partition and checks.
    """
    k = rows.shape[1]
    if k % 2:
        return rows[:, k // 2].copy()
    return (rows[:, k // 2 - 1] + rows[:, k // 2]) / 2.0


def colony_stats(wheels: np.ndarray, phases: int, scouted: int) -> dict[str, float]:
    """Scouts flown; the best-to-worst and best-to-median fitness ratios (medians).

    Args:
        wheels: (cycles, n) the onlookers' fitness of each onlooker phase (its first
            ``phases`` rows filled; sorted in place).
        phases: the onlooker phases run.
        scouted: the scouts flown.

    Returns:
        ``scouts_per_step``, ``selection_pressure`` (the median over the phases of the
        best-to-worst fitness ratio) and ``selection_pressure_median`` (of best to
        median); NaN without an onlooker phase.
    """
    worst = median = np.nan
    if phases:
        rows = wheels[:phases]
        rows.sort(axis=1)
        best = rows[:, -1]
        pressure = np.empty((2, phases))  # best-to-worst, best-to-median
        np.divide(best, rows[:, 0], out=pressure[0])
        np.divide(best, sorted_median(rows), out=pressure[1])
        pressure.sort(axis=1)
        worst, median = sorted_median(pressure)
    return {
        "scouts_per_step": float(scouted),
        "selection_pressure": float(worst),
        "selection_pressure_median": float(median),
    }
