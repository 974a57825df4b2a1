"""Reference numpy observations: the lidar and nearest-robot blocks as array operations.

The numpy implementation the compiled kernels of :mod:`abc_env.envs.observation_kernels`
replaced, kept as an oracle: :func:`oracle_observations` computes what
:class:`~abc_env.envs.observations.ObservationModel` returns, from the model's own
per-scenario tables, with whole-array numpy calls instead of loops.
"""

from __future__ import annotations

import numpy as np

from abc_env.envs.observations import ObservationModel


def _offsets(positions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(n, n) x and y offsets from robot i to robot j, and their squared lengths."""
    offset_x = positions[None, :, 0] - positions[:, None, 0]
    offset_y = positions[None, :, 1] - positions[:, None, 1]
    return offset_x, offset_y, offset_x * offset_x + offset_y * offset_y


def _lower_by_robot(nearest: np.ndarray, near: np.ndarray, hits: np.ndarray) -> None:
    """Lower ``nearest`` ((n, R)) to the smallest of each robot's rows of ``hits``.

    ``hits`` ((P, R)) has one row per True of ``near`` ((n, m)), in ``np.nonzero``
    order, so each robot's rows are contiguous; misses are lifted by 1e30.
    """
    counts = near.sum(axis=1)
    seen = counts > 0
    starts = (np.cumsum(counts) - counts)[seen]
    nearest[seen] = np.minimum(nearest[seen], np.minimum.reduceat(hits, starts, axis=0))


def oracle_lidar(model: ObservationModel, positions: np.ndarray) -> np.ndarray:
    """(n, R) :meth:`ObservationModel.lidar` by numpy, world units."""
    offset_x, offset_y, gap = _offsets(positions)
    radius = model.scenario.robot_radius
    d = model.ray_directions
    x, y = positions[:, 0], positions[:, 1]
    nearest = np.minimum(
        (model._far_wall[:, 0] - x[:, None]) * model._inverse_direction[:, 0],
        (model._far_wall[:, 1] - y[:, None]) * model._inverse_direction[:, 1],
    )  # (n, R): the walls
    gap_x = model._edge_middles[:, 0] - x[:, None]
    gap_y = model._edge_middles[:, 1] - y[:, None]
    near = gap_x * gap_x + gap_y * gap_y <= model._edge_reach_squared  # (n, E)
    robot, edge = np.nonzero(near)
    if len(robot):
        s = model._edge_vectors[edge]
        p_cross_s = s[:, 1] * x[robot] - s[:, 0] * y[robot]
        p_cross_d = d[:, 1] * x[:, None] - d[:, 0] * y[:, None]  # (n, R)
        inverse = model._edge_inverse_cross[edge]  # (P, R)
        t = (model._a_cross_s[edge] - p_cross_s)[:, None] * inverse
        u = (model._a_cross_d[edge] - p_cross_d[robot]) * inverse
        miss = (t < 0.0) | (u < 0.0) | (u > 1.0) | model._edge_back[edge]
        _lower_by_robot(nearest, near, np.maximum(t, 0.0) + miss * 1e30)
    near = (gap <= model._robot_reach_squared) & (gap > radius * radius)  # not itself
    robot, other = np.nonzero(near)
    if len(robot):
        dx, dy = offset_x[robot, other][:, None], offset_y[robot, other][:, None]
        along = dx * d[:, 0] + dy * d[:, 1]
        discriminant = along * along - gap[robot, other][:, None] + radius * radius
        t = along - np.sqrt(np.maximum(discriminant, 0.0))  # (P, R)
        miss = (discriminant < 0.0) | (t < 0.0)
        _lower_by_robot(nearest, near, np.maximum(t, 0.0) + miss * 1e30)
    return np.clip(nearest - radius, 0.0, model.lidar_range)


def oracle_observations(
    model: ObservationModel, positions: np.ndarray, velocities: np.ndarray
) -> np.ndarray:
    """(n, obs_dim) float32 ``model(positions, velocities)`` by numpy."""
    n = len(positions)
    out = np.zeros((n, model.dim), dtype=np.float64)
    to_goal = model.scenario.goals - positions
    distance = np.sqrt(to_goal[:, 0] ** 2 + to_goal[:, 1] ** 2)
    safe = np.where(distance > 0.0, distance, 1.0)
    goal_directions = np.where(distance[:, None] > 0.0, to_goal / safe[:, None], 0.0)
    out[:, 0:2] = goal_directions
    out[:, 2] = distance / model.lidar_range
    out[:, 3:5] = velocities / model.speed_scale
    r, k = model.lidar_rays, min(model.k_nearest, n - 1)
    out[:, 5 : 5 + r] = oracle_lidar(model, positions) / model.lidar_range
    if k > 0:
        offset_x, offset_y, gap = _offsets(positions)
        np.fill_diagonal(gap, np.inf)
        nearest = np.argsort(gap, axis=1, kind="stable")[:, :k]  # (n, k)
        rows = np.arange(n)[:, None]
        block = out[:, 5 + r : 5 + r + 4 * k].reshape(n, k, 4)  # a view
        block[..., 0] = offset_x[rows, nearest] / model.lidar_range
        block[..., 1] = offset_y[rows, nearest] / model.lidar_range
        block[..., 2:] = (velocities[nearest] - velocities[:, None, :]) / model.speed_scale
        if model.neighbour_goals:
            start = model.base_dim
            out[:, start : start + 2 * k] = goal_directions[nearest].reshape(n, 2 * k)
    return out.astype(np.float32)
