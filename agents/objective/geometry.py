"""Geometry tables of the heading objective: static edges, vertices and parked discs.

:func:`static_geometry` builds (and caches per scenario) the obstacle edges, walls and
vertices a :class:`abc_env.agents.objective.heading.HeadingObjective` culls against;
:func:`static_tables` adds the parked robots and the per-item constants the compiled
constructor (:mod:`agents.objective.setup_kernels`) gathers from; :func:`as_complex`
turns (..., 2) points into complex numbers, the objective's 2-D vectors.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from abc_env.world import geometry

__all__ = ["StaticTables", "as_complex", "static_geometry", "static_tables"]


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


class StaticTables(NamedTuple):
    """What a step's culling gathers from, built once per scenario and parked robots.

    Items are the obstacle edges and walls, then the parked discs (zero-length edges),
    then a dummy that index -1 reads; points are the obstacle vertices, then the parked
    discs' centres, then a dummy. Every array is read-only.

    Attributes:
        edges: (E, 2, 2) obstacle edges then walls; vertices: (V, 2) obstacle vertices.
        tail: (S + 1,) complex start of each item (dummy 0).
        along: (S + 1,) complex item vector (0 for discs and the dummy).
        along_inverse: (S + 1,) complex ``conj(along) / |along|^2`` (0 where zero-length).
        offset: (S + 1,) the radius of a parked disc, 0 for edges and the dummy.
        point: (V + K + 1,) complex points (dummy 0).
        threshold: (V + K + 1,) r for vertices, a + r for parked discs, 0 for the dummy.
        edge_x, edge_y: (E,) each edge's vector.
    """

    edges: np.ndarray
    vertices: np.ndarray
    tail: np.ndarray
    along: np.ndarray
    along_inverse: np.ndarray
    offset: np.ndarray
    point: np.ndarray
    threshold: np.ndarray
    edge_x: np.ndarray
    edge_y: np.ndarray


_TABLES_CACHE: dict[tuple, tuple[Any, StaticTables]] = {}


def static_tables(
    obstacles: tuple[np.ndarray, ...],
    bounds: tuple[float, float, float, float],
    parked: np.ndarray,
    a: float,
    r: float,
) -> StaticTables:
    """The :class:`StaticTables` of a scenario's geometry with ``parked`` (K, 2) discs.

    Cached (like :func:`static_geometry`) per obstacle tuple, bounds, parked positions
    and radii, so the steps between two arrivals share one table.
    """
    edges, vertices = static_geometry(obstacles, bounds)
    key = (id(edges), parked.tobytes(), a, r)
    entry = _TABLES_CACHE.get(key)
    if entry is not None and entry[0] is edges:
        return entry[1]
    discs = np.repeat(parked[:, None, :], 2, axis=1)  # zero-length edges
    segments = np.concatenate([edges, discs, np.zeros((1, 2, 2))])
    offset = np.concatenate([np.zeros(len(edges)), np.full(len(parked), a), [0.0]])
    along = as_complex(segments[:, 1] - segments[:, 0])
    length2 = along.real**2 + along.imag**2
    points = np.concatenate([vertices, parked, np.zeros((1, 2))])
    threshold = np.concatenate([np.full(len(vertices), r), np.full(len(parked), a + r), [0]])
    vectors = edges[:, 1] - edges[:, 0]
    tables = StaticTables(
        edges,
        vertices,
        as_complex(segments[:, 0]),
        along,
        np.conj(along) / np.where(length2 > 0, length2, np.inf),
        offset,
        as_complex(points),
        threshold,
        vectors[:, 0].copy(),
        vectors[:, 1].copy(),
    )
    for array in tables:
        array.setflags(write=False)
    if len(_TABLES_CACHE) >= _GEOMETRY_CACHE_SIZE:
        _TABLES_CACHE.pop(next(iter(_TABLES_CACHE)))  # the oldest entry
    _TABLES_CACHE[key] = (edges, tables)
    return tables
