"""The prioritized choice in numpy: the reference the compiled loop is compared with.

The compiled :func:`abc_env.agents.planning.warm_start.prioritized_headings` must choose
the same headings, bit for bit (the same IEEE operations in the same order).
"""

from __future__ import annotations

import numpy as np

from abc_env.agents.objective.heading import HeadingObjective
from abc_env.world import geometry


def numpy_choice(
    objective: HeadingObjective,
    candidates: np.ndarray,
    scores: np.ndarray,
    static: np.ndarray | None = None,
) -> np.ndarray:
    """(D,) the headings ``prioritized_headings`` chooses, computed in numpy."""
    candidates = np.asarray(candidates, dtype=np.float64)
    scores = np.asarray(scores, dtype=np.float64)
    dx, dy = objective.displacements(candidates)
    if static is None:
        static = objective.static_violation(candidates)
    static = np.asarray(static, dtype=np.float64)
    reach = 2.0 * objective.radius + objective.margin
    return _numpy_choice(objective, candidates, scores, static, dx, dy, reach)


def _numpy_choice(
    objective: HeadingObjective,
    candidates: np.ndarray,
    scores: np.ndarray,
    static: np.ndarray,
    dx: np.ndarray,
    dy: np.ndarray,
    reach: float,
) -> np.ndarray:
    """:func:`prioritized_headings` in numpy (``dx, dy``: (K, D) the candidates' moves)."""
    starts, lengths = objective.starts, objective.step_lengths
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
