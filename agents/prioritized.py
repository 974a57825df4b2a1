"""Prioritized choice of headings: robots pick one after another, avoiding those before.

Shared by :class:`agents.greedy.GreedyPolicy` (pick the smallest turn away from the goal
direction) and the planners' warm start (pick the cheapest heading on one's own). The
feasibility test is the objective's own: a robot's move must be statically feasible
(:meth:`HeadingObjective.static_violation`) and keep ``2a + margin`` from the moves of
the robots that chose before it, over the whole step
(:func:`abc_env.geometry.swept_violation`).
"""

from __future__ import annotations

import numpy as np

from abc_env import geometry
from abc_env.agents.objective import HeadingObjective

__all__ = ["prioritized_headings"]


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
    """
    candidates = np.asarray(candidates, dtype=np.float64)
    scores = np.asarray(scores, dtype=np.float64)
    if candidates.shape != scores.shape or candidates.ndim != 2:
        raise ValueError(
            f"scores: expected the shape of candidates {candidates.shape}, got {scores.shape}"
        )
    dx, dy = objective.displacements(candidates)  # (K, D)
    if static is None:
        static = objective.static_violation(candidates)
    starts, lengths = objective.starts, objective.step_lengths
    reach = 2.0 * objective.radius + objective.margin
    columns = np.arange(objective.dim)
    # Robot j < i can meet robot i only if their starts are within both steps + reach.
    gaps = starts[:, None, :] - starts[None, :, :]  # gaps[i, j] = p_i - p_j
    near = np.hypot(gaps[..., 0], gaps[..., 1]) <= lengths[:, None] + lengths[None, :] + reach
    near = np.tril(near, k=-1)
    # A robot with no such predecessor chooses on its own: all of them at once.
    feasible = static <= 0.0
    picks = np.where(
        feasible.any(axis=0),
        np.argmin(np.where(feasible, scores, np.inf), axis=0),
        np.argmin(static, axis=0),
    )
    chosen = candidates[picks, columns]
    move_x, move_y = dx[picks, columns], dy[picks, columns]
    for i in np.flatnonzero(near.any(axis=1)).tolist():
        j = np.flatnonzero(near[i])
        gx, gy = gaps[i, j, 0], gaps[i, j, 1]
        vx = dx[:, i : i + 1] - move_x[j]  # (K, m) relative moves
        vy = dy[:, i : i + 1] - move_y[j]
        depth = static[:, i] + geometry.swept_violation(gx, gy, vx, vy, reach).sum(axis=1)
        ok = depth <= 0.0
        if ok.any():
            pick = int(np.argmin(np.where(ok, scores[:, i], np.inf)))
        else:
            pick = int(np.argmin(depth))
        chosen[i] = candidates[pick, i]
        move_x[i], move_y[i] = dx[pick, i], dy[pick, i]
    return chosen
