"""Reference implementations of the geodesic fields: scipy's Dijkstra and numpy reads.

What :mod:`abc_env.agents.fields.dijkstra`'s compiled kernels replaced, kept as oracles:

* :func:`scipy_residual_grids`: a field's residual grids by one
  ``scipy.sparse.csgraph.dijkstra`` call on the explicit sparse grid graph;
* :func:`numpy_blocked`: the obstacle mask, polygon by polygon on its grown bounding box;
* :func:`numpy_residual`: a lookup's bilinear read as whole-array numpy operations.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from abc_env.agents.fields.geodesic import NEIGHBOURHOODS, GeodesicField
from abc_env.scenarios.scenario import Scenario
from abc_env.world import geometry


def scipy_residual_grids(field: GeodesicField) -> np.ndarray:
    """(n, ny, nx) ``field.residual_grids`` computed by scipy from the field's grid."""
    ny, nx = field.shape
    count = ny * nx
    gx, gy = np.meshgrid(field.xs, field.ys)
    nodes = np.stack([gx.ravel(), gy.ravel()], axis=1)
    sources, source_distances, source_starts = field._sources(nodes)
    blocked = field.blocked.ravel()
    ii, jj = np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij")
    tails, heads, weights = [], [], []
    half = NEIGHBOURHOODS[field.neighbours]
    for di, dj in np.concatenate([half, -half]):
        ok = (ii + di >= 0) & (ii + di < ny) & (jj + dj >= 0) & (jj + dj < nx)
        u = (ii * nx + jj)[ok]
        v = ((ii + di) * nx + jj + dj)[ok]
        allowed = ~(blocked[u] & ~blocked[v])  # never from blocked back to free
        u, v = u[allowed], v[allowed]
        length = field.spacing * float(np.hypot(di, dj))
        tails.append(u)
        heads.append(v)
        weights.append(length * np.where(blocked[v], field.blocked_factor, 1.0))
    n = len(field.goals)
    tails.append(count + np.repeat(np.arange(n), np.diff(source_starts)))
    heads.append(sources)
    weights.append(source_distances)
    graph = csr_matrix(
        (np.concatenate(weights), (np.concatenate(tails), np.concatenate(heads))),
        shape=(count + n, count + n),
    )
    distances = dijkstra(graph, directed=True, indices=np.arange(count, count + n))[:, :count]
    far = 10.0 * (field.xs[-1] - field.xs[0] + field.ys[-1] - field.ys[0])
    distances[~np.isfinite(distances)] = far
    straight = np.linalg.norm(nodes[None] - field.goals[:, None], axis=-1)
    return (distances - straight).reshape(-1, *field.shape)


def numpy_blocked(
    scenario: Scenario, obstacles: tuple[np.ndarray, ...], xs: np.ndarray, ys: np.ndarray
) -> np.ndarray:
    """(ny, nx) ``GeodesicField._blocked`` by numpy, each polygon on its grown box."""
    a = scenario.robot_radius
    xmin, ymin, xmax, ymax = scenario.bounds
    x, y = np.meshgrid(xs, ys)  # (ny, nx)
    blocked = (x < xmin + a) | (x > xmax - a) | (y < ymin + a) | (y > ymax - a)
    for polygon in obstacles:
        lo, hi = polygon.min(axis=0) - a, polygon.max(axis=0) + a
        j0, j1 = np.searchsorted(xs, lo[0], "left"), np.searchsorted(xs, hi[0], "right")
        i0, i1 = np.searchsorted(ys, lo[1], "left"), np.searchsorted(ys, hi[1], "right")
        if j0 >= j1 or i0 >= i1:
            continue
        window = np.stack([x[i0:i1, j0:j1].ravel(), y[i0:i1, j0:j1].ravel()], axis=1)
        near = geometry.point_polygon_distance(window, polygon) < a
        blocked[i0:i1, j0:j1] |= near.reshape(i1 - i0, j1 - j0)
    return blocked


def numpy_residual(lookup: object, dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
    """(P, D) ``lookup.residual(dx, dy)`` of a field's lookup by numpy."""
    flat, nx, scale, base_x, base_y, offset, top_x, top_y = lookup.compiled_read()  # type: ignore[attr-defined]
    gx = np.clip(dx * scale + base_x, 0.0, top_x)
    gy = np.clip(dy * scale + base_y, 0.0, top_y)
    ix, iy = gx.astype(np.intp), gy.astype(np.intp)
    fx, fy = gx - ix, gy - iy
    index = iy * nx + ix + offset
    r00, r10 = flat[index], flat[index + 1]
    r01, r11 = flat[index + nx], flat[index + nx + 1]
    r10 = r10 - r00
    r11 = r11 - r01
    r01 = r01 - r00
    r11 = r11 - r10
    return r00 + r10 * fx + (r01 + r11 * fx) * fy
