"""Prioritized choice of headings: robots pick one after another, avoiding those before.

Shared by :class:`abc_env.agents.baselines.greedy.GreedyPolicy` (pick the smallest turn away from
the goal
direction) and the planners' warm start (pick the cheapest heading on one's own). The
feasibility test is the objective's own: a robot's move must be statically feasible
(:meth:`HeadingObjective.static_violation`) and keep ``2a + margin`` from the moves of
the robots that chose before it, over the whole step
(:func:`abc_env.world.geometry.swept_violation`).

The choice runs as one compiled loop (:data:`_KERNEL`), without fast-math, summing each
candidate's violations pairwise and breaking argmin ties at the first minimum
(``tests/objective/prioritized_oracle.py`` is its numpy reference).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from abc_env.agents.arithmetic import pairwise_sum, swept_violation
from abc_env.agents.objective.heading import HeadingObjective

__all__ = ["prioritized_headings", "warm_rows"]


def warm_rows(objective: HeadingObjective, scan: int, previous: np.ndarray) -> np.ndarray:
    """(4, D) a planner's warm-start rows: direct, alone, prioritized, previous.

    Row 0 heads every robot straight at its goal; row 1 takes each robot's cheapest of
    ``scan`` evenly spaced headings from the goal direction on its own
    (:meth:`HeadingObjective.robot_costs_and_violation`, ``scan`` evaluations); row 2
    chooses among the same headings robot by robot (:func:`prioritized_headings`); row 3
    is ``previous``, (D,) last step's headings, radians.
    """
    direct = objective.goal_directions()
    offsets = 2.0 * np.pi * np.arange(scan) / scan
    headings = direct[None, :] + offsets[:, None]
    own, static = objective.robot_costs_and_violation(headings)
    alone = headings[np.argmin(own, axis=0), np.arange(objective.dim)]
    ordered = prioritized_headings(objective, headings, own, static)
    return np.stack([direct, alone, ordered, previous])


def prioritized_headings(
    objective: HeadingObjective,
    candidates: np.ndarray,
    scores: np.ndarray,
    static: np.ndarray | None = None,
) -> np.ndarray:
    """Choose one heading per moving robot, robot by robot in ``objective.moving`` order.

    Robot i takes the lowest-scoring candidate of its column that is feasible given the
    robots already decided; if none is, the one that violates least.

    Args:
        objective: this step's objective (its view, step lengths and feasibility test).
        candidates: (K, D) headings to choose from, radians; column i is robot i's.
        scores: (K, D) preference of each candidate, lower is better.
        static: (K, D) ``objective.static_violation(candidates)`` if already known
            (computed here otherwise).

    Returns:
        (D,) float64 chosen headings, radians.

    Raises:
        ValueError: for no candidate rows, or scores or static not of the candidates'
            shape (K, ``objective.dim``).
    """
    candidates = np.asarray(candidates, dtype=np.float64)
    scores = np.asarray(scores, dtype=np.float64)
    if candidates.shape != scores.shape or candidates.ndim != 2:
        raise ValueError(
            f"scores: expected the shape of candidates {candidates.shape}, got {scores.shape}"
        )
    if candidates.shape[0] == 0:
        raise ValueError("candidates: expected at least one candidate row, got shape (0, D)")
    dx, dy = objective.displacements(candidates)  # (K, D)
    if static is None:
        static = objective.static_violation(candidates)
    static = np.asarray(static, dtype=np.float64)
    if static.shape != candidates.shape:
        raise ValueError(
            f"static: expected the shape of candidates {candidates.shape}, got {static.shape}"
        )
    reach = 2.0 * objective.radius + objective.margin
    return _KERNEL(
        candidates, scores, static, dx, dy, objective.starts, objective.step_lengths, reach
    )


# -- The compiled choice. Module-level functions, not closures made by a factory, so that
# numba's disk cache serves them to a new process.
@numba.njit(cache=True, fastmath=False)
def _argmin(values, masked_by):
    # np.argmin(np.where(masked_by <= 0, values, inf)) when masked_by is given (its
    # length), else np.argmin(values): the first minimum, the first NaN if any.
    best, best_value = 0, np.inf
    for k in range(len(values)):
        value = values[k] if masked_by is None or masked_by[k] <= 0.0 else np.inf
        if math.isnan(value):
            return k
        if k == 0 or value < best_value:
            best, best_value = k, value
    return best


@numba.njit(cache=True, fastmath=False)
def _choose(candidates, scores, static, dx, dy, starts, lengths, reach):
    # The numpy choice in one pass over robots in order: robot i's near predecessors
    # (hypot of the start gap <= s_i + s_j + reach), then its pick; a robot with none
    # takes the numpy code's first, vectorized pick (the same argmin on its column).
    count, dim = candidates.shape
    chosen = np.empty(dim)
    move_x, move_y = np.empty(dim), np.empty(dim)
    near = np.empty(dim, dtype=np.int64)
    depth = np.empty(count)
    violations = np.empty(max(dim - 1, 1))
    for i in range(dim):
        m = 0
        for j in range(i):
            gx, gy = starts[i, 0] - starts[j, 0], starts[i, 1] - starts[j, 1]
            if math.hypot(gx, gy) <= lengths[i] + lengths[j] + reach:
                near[m] = j
                m += 1
        if m == 0:
            depth[:] = static[:, i]
        else:
            for k in range(count):
                for n in range(m):
                    j = near[n]
                    violations[n] = swept_violation(
                        starts[i, 0] - starts[j, 0],
                        starts[i, 1] - starts[j, 1],
                        dx[k, i] - move_x[j],
                        dy[k, i] - move_y[j],
                        reach,
                    )
                total = 0.0
                total += pairwise_sum(violations, 0, m)
                depth[k] = static[k, i] + total
        feasible = False
        for k in range(count):
            feasible = feasible or depth[k] <= 0.0
        pick = _argmin(scores[:, i], depth) if feasible else _argmin(depth, None)
        chosen[i] = candidates[pick, i]
        move_x[i], move_y[i] = dx[pick, i], dy[pick, i]
    return chosen


_KERNEL = _choose
"""The compiled :func:`prioritized_headings` loop."""
