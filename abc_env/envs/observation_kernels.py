"""The observations' compiled kernels (numba): the lidar and the nearest robots.

:class:`abc_env.envs.observations.ObservationModel` builds the per-scenario tables (ray
directions, edge cross products, reach radii) and calls these loops over robots, rays
and edges once per step.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

__all__ = ["compiled_lidar", "compiled_neighbours", "import_numba"]


def import_numba() -> Any:
    """The numba module (a core dependency; kept for the callers of release 0.2)."""
    return numba


@numba.njit(cache=True, fastmath=False)
def compiled_lidar(
    positions,
    directions,
    far_wall,
    inverse_direction,
    edge_back,
    edge_inverse_cross,
    edge_vectors,
    a_cross_s,
    a_cross_d,
    edge_middles,
    edge_reach_squared,
    robot_reach_squared,
    radius,
    lidar_range,
):
    """(n, R) float64 free distance from each robot's rim along each ray, world units.

    The first facing obstacle edge, wall or other robot's disc along ray k from robot i,
    minus the radius, clipped to ``[0, lidar_range]`` (:meth:`ObservationModel.lidar`),
    from the model's per-scenario tables; ``positions`` (n, 2) float64.
    """
    n, rays, edges = len(positions), len(directions), len(edge_vectors)
    out = np.empty((n, rays))
    for i in range(n):
        x, y = positions[i, 0], positions[i, 1]
        for k in range(rays):
            out[i, k] = min(
                (far_wall[k, 0] - x) * inverse_direction[k, 0],
                (far_wall[k, 1] - y) * inverse_direction[k, 1],
            )
        for e in range(edges):
            gx, gy = edge_middles[e, 0] - x, edge_middles[e, 1] - y
            if gx * gx + gy * gy > edge_reach_squared[e]:
                continue
            t_numerator = a_cross_s[e] - (edge_vectors[e, 1] * x - edge_vectors[e, 0] * y)
            for k in range(rays):
                if edge_back[e, k]:
                    continue
                inverse = edge_inverse_cross[e, k]
                t = t_numerator * inverse
                u = (a_cross_d[e, k] - (directions[k, 1] * x - directions[k, 0] * y)) * inverse
                if t >= 0.0 and u >= 0.0 and u <= 1.0 and t < out[i, k]:
                    out[i, k] = t
        for j in range(n):
            dx, dy = positions[j, 0] - x, positions[j, 1] - y
            gap = dx * dx + dy * dy
            if gap > robot_reach_squared or gap <= radius * radius:
                continue
            for k in range(rays):
                along = dx * directions[k, 0] + dy * directions[k, 1]
                discriminant = along * along - gap + radius * radius
                if discriminant < 0.0:
                    continue
                t = along - np.sqrt(discriminant)
                if t >= 0.0 and t < out[i, k]:
                    out[i, k] = t
        for k in range(rays):
            out[i, k] = min(max(out[i, k] - radius, 0.0), lidar_range)
    return out


@numba.njit(cache=True, fastmath=False)
def compiled_neighbours(positions, velocities, k, length_scale, speed_scale):
    """The k nearest other robots of each robot: their (n, 4k) block and (n, k) indices.

    Nearest first, ties to the lower index (a stable argsort of squared distances);
    each robot's row holds ``(dx, dy) / length_scale, (dvx, dvy) / speed_scale`` per
    neighbour, zeros and index -1 where fewer than k others exist.
    """
    n = len(positions)
    out = np.zeros((n, 4 * k))
    nearest = np.full((n, k), -1, dtype=np.int64)
    best = np.empty(k, dtype=np.int64)
    best_gap = np.empty(k)
    for i in range(n):
        count = 0
        for j in range(n):
            if j == i:
                continue
            dx, dy = positions[j, 0] - positions[i, 0], positions[j, 1] - positions[i, 1]
            gap = dx * dx + dy * dy
            if count == k and gap >= best_gap[k - 1]:
                continue
            slot = count if count < k else k - 1
            while slot > 0 and best_gap[slot - 1] > gap:
                best_gap[slot], best[slot] = best_gap[slot - 1], best[slot - 1]
                slot -= 1
            best_gap[slot], best[slot] = gap, j
            if count < k:
                count += 1
        for m in range(count):
            j = best[m]
            nearest[i, m] = j
            out[i, 4 * m] = (positions[j, 0] - positions[i, 0]) / length_scale
            out[i, 4 * m + 1] = (positions[j, 1] - positions[i, 1]) / length_scale
            out[i, 4 * m + 2] = (velocities[j, 0] - velocities[i, 0]) / speed_scale
            out[i, 4 * m + 3] = (velocities[j, 1] - velocities[i, 1]) / speed_scale
    return out, nearest
