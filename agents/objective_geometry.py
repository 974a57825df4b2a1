"""Geometry helpers of the heading objective: static edges and vertices, ragged selections.

:func:`static_geometry` builds (and caches per scenario) the obstacle edges, walls and
vertices a :class:`abc_env.agents.objective.HeadingObjective` culls against;
:func:`ragged` flattens per-robot selections for ``ufunc.reduceat``; :func:`as_complex`
turns (..., 2) points into complex numbers, the objective's 2-D vectors.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from abc_env import geometry

__all__ = ["as_complex", "ragged", "static_geometry"]


def ragged(keep: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flatten per-robot selections, each closed by a dummy slot (index -1).

    Args:
        keep: (n, M) bool, which of the M items each robot keeps.

    Returns:
        ``(robot, item, starts)``: (S,) robot of each slot, (S,) item index (-1 for the
        dummy), and (n,) the first slot of each robot, for ``ufunc.reduceat``; slots
        run robot by robot, items ascending, the dummy last.
    """
    n, m = keep.shape
    closed = np.ones((n, m + 1), dtype=bool)
    closed[:, :m] = keep
    robot, item = np.nonzero(closed)
    item[item == m] = -1
    starts = np.zeros(n, dtype=np.int64)
    np.cumsum(closed.sum(axis=1)[:-1], out=starts[1:])
    return robot, item, starts


_GEOMETRY_CACHE: dict[int, tuple[Any, tuple, np.ndarray, np.ndarray]] = {}
_GEOMETRY_CACHE_SIZE = 16


def static_geometry(
    obstacles: tuple[np.ndarray, ...], bounds: tuple[float, float, float, float]
) -> tuple[np.ndarray, np.ndarray]:
    """(E, 2, 2) obstacle edges then the four walls, and (V, 2) obstacle vertices.

    A scenario's views share one tuple of read-only polygons, so for such a tuple the
    arrays are built once per bounds and reused at every step (read-only). The cache
    holds the tuple itself, so its id cannot be reused by another object while the
    entry lives; anything else (a list, writable polygons) is built afresh.
    """
    key = id(obstacles)
    entry = _GEOMETRY_CACHE.get(key)
    if entry is not None and entry[0] is obstacles and entry[1] == tuple(bounds):
        return entry[2], entry[3]
    cacheable = isinstance(obstacles, tuple) and not any(
        np.asarray(polygon).flags.writeable for polygon in obstacles
    )
    xmin, ymin, xmax, ymax = bounds
    corners = np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]], float)
    walls = np.stack([corners, np.roll(corners, -1, axis=0)], axis=1)
    edges = np.concatenate([geometry.polygon_edges(list(obstacles)), walls])
    vertices = np.concatenate(list(obstacles)) if obstacles else np.zeros((0, 2))
    for array in (edges, vertices):
        array.setflags(write=False)
    if cacheable:
        if len(_GEOMETRY_CACHE) >= _GEOMETRY_CACHE_SIZE:
            _GEOMETRY_CACHE.pop(next(iter(_GEOMETRY_CACHE)))  # the oldest entry
        _GEOMETRY_CACHE[key] = (obstacles, tuple(bounds), edges, vertices)
    return edges, vertices


def as_complex(points: np.ndarray) -> np.ndarray:
    """(..., 2) real points as (...,) complex ``x + iy``."""
    points = np.asarray(points, dtype=np.float64)
    return points[..., 0] + 1j * points[..., 1]
