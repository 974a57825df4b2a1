"""Compiled per-step precomputation of the heading objective (numba, optional).

:class:`abc_env.agents.objective.heading.HeadingObjective` is built once per planning step. Its
numpy construction (start-to-edge distances, the culling of
:func:`~agents.objective_geometry.cull`, the gathers of the kept edges, points and
crossing edges, the teammate pairs) is ~60 small numpy calls whose fixed cost dwarfs the
arithmetic on a few robots and ~30 edges. These kernels do the same arithmetic as loops,
element by element in numpy's order and with no fast-math, so every array they fill is
bit-identical to the numpy one (a test compares the two on many random views):

* :func:`point_segment_distance` and ``np.linalg.norm`` of a 2-vector are
  ``sqrt(dx*dx + dy*dy)`` of the same differences (einsum's two-term dot equals
  ``x0*y0 + x1*y1`` up to the sign of a zero, which the clipped t then squares away);
* ``as_complex`` ``x + 1j*y`` is ``(x + (0*y - 0), 0 + (0 + y))`` (numpy promotes both
  operands to complex);
* ``conj(w) / s2`` (complex / real) is numpy's Smith division by ``s2 + 0j``.

The one piece left to numpy is the teammate pairs' ``np.abs`` of a complex gap (numpy's
SIMD modulus differs from ``hypot`` in the last bit): :func:`team_candidates` keeps a
superset of the pairs by a squared test with a relative slack, numpy then applies the
exact test to those. Install with ``pip install -e ".[fast]"``; ``ABC_ENV_NO_NUMBA=1``
selects numpy.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from abc_env.envs.observation_kernels import import_numba
from abc_env.world.view import WorldView

__all__ = ["KERNELS", "Kernels", "compiled_view_arrays"]

_SUPERSET = 1.0 + 1e-9
"""Relative slack of the squared teammate test: far above the few-ulp error of either."""


class Kernels(NamedTuple):
    """The compiled functions (each one's contract is the comment at its top)."""

    view_arrays: Any
    static_blocks: Any
    team_candidates: Any


# Module-level functions (not closures made by a factory), so numba's disk cache finds
# them again in a new process.
_numba = import_numba()
KERNELS: Kernels | None = None
"""The compiled kernels, or None when numba is missing or ``ABC_ENV_NO_NUMBA`` is set."""

if _numba is not None:
    from abc_env.agents.objective.exact_kernels import segment_distance

    @_numba.njit(cache=True, fastmath=False)
    def view_arrays(positions, goals, speeds, dt, arrived):  # pragma: no cover - compiled
        # The moving robots' indices (ascending), starts p, goals g, step lengths
        # s = min(v dt, |g - p|) (WorldView.step_lengths), the complex g - p (as_complex),
        # and the parked robots' positions, all float64 copies.
        n = len(positions)
        d = 0
        for i in range(n):
            if not arrived[i]:
                d += 1
        moving = np.empty(d, dtype=np.int64)
        p = np.empty((d, 2))
        g = np.empty((d, 2))
        s = np.empty(d)
        to_goal = np.empty(d, dtype=np.complex128)
        parked = np.empty((n - d, 2))
        m = k = 0
        for i in range(n):
            if arrived[i]:
                parked[k, 0], parked[k, 1] = positions[i, 0], positions[i, 1]
                k += 1
                continue
            moving[m] = i
            px, py, gx, gy = positions[i, 0], positions[i, 1], goals[i, 0], goals[i, 1]
            p[m, 0], p[m, 1], g[m, 0], g[m, 1] = px, py, gx, gy
            rx, ry = gx - px, gy - py
            s[m] = min(speeds[i] * dt, np.sqrt(rx * rx + ry * ry))
            to_goal[m] = complex(rx + (0.0 * ry - 0.0), 0.0 + (0.0 + ry))
            m += 1
        return moving, p, g, s, to_goal, parked

    @_numba.njit(cache=True, fastmath=False)
    def static_blocks(p, s, edges, vertices, parked, tail, along, along_inverse, offset,
                      point, threshold, edge_x, edge_y, a, r, reach_slack, slack, far):  # fmt: skip
        # HeadingObjective._build_static in one pass: distances, cull's selections (the
        # comparisons of objective_geometry.cull, per robot) and the gathered arrays; then the
        # number of kept parked discs with offset > 0 and of kept real points.
        d, e, k, v = len(p), len(edges), len(parked), len(vertices)
        dummy_item, dummy_point = len(tail) - 1, len(point) - 1
        edge_robot = np.empty(d * (e + k + 1), dtype=np.int64)
        edge_item = np.empty(d * (e + k + 1), dtype=np.int64)
        edge_starts = np.empty(d, dtype=np.int64)
        point_robot = np.empty(d * (v + k + 1), dtype=np.int64)
        point_item = np.empty(d * (v + k + 1), dtype=np.int64)
        point_starts = np.empty(d, dtype=np.int64)
        cross_robot = np.empty(d * e, dtype=np.int64)
        cross_edge = np.empty(d * e, dtype=np.int64)
        edge_distance = np.empty(e)
        disc_distance = np.empty(k)
        m = n_points = c = 0
        for i in range(d):
            px, py, si = p[i, 0], p[i, 1], s[i]
            edge_starts[i], point_starts[i] = m, n_points
            clearance = np.inf
            for j in range(e):
                edge_distance[j] = segment_distance(
                    px, py, edges[j, 0, 0], edges[j, 0, 1], edges[j, 1, 0], edges[j, 1, 1]
                )
            for j in range(k):
                dx, dy = px - parked[j, 0], py - parked[j, 1]
                disc_distance[j] = np.sqrt(dx * dx + dy * dy)
            for j in range(e):
                clearance = min(clearance, edge_distance[j])
                if edge_distance[j] - offset[j] - si <= reach_slack:
                    edge_robot[m], edge_item[m] = i, j
                    m += 1
            for j in range(k):
                clearance = min(clearance, disc_distance[j] - a)
                if disc_distance[j] - offset[e + j] - si <= reach_slack:
                    edge_robot[m], edge_item[m] = i, e + j
                    m += 1
            edge_robot[m], edge_item[m] = i, dummy_item
            m += 1
            for j in range(v):
                dx, dy = px - vertices[j, 0], py - vertices[j, 1]
                if np.sqrt(dx * dx + dy * dy) <= si + threshold[j] + slack:
                    point_robot[n_points], point_item[n_points] = i, j
                    n_points += 1
            for j in range(k):
                if disc_distance[j] <= si + threshold[v + j] + slack:
                    point_robot[n_points], point_item[n_points] = i, v + j
                    n_points += 1
            point_robot[n_points], point_item[n_points] = i, dummy_point
            n_points += 1
            if si >= 2.0 * r or clearance < r:
                for j in range(e):
                    if edge_distance[j] <= si + r + slack:
                        cross_robot[c], cross_edge[c] = i, j
                        c += 1
        return _gathered(p, s, edges, tail, along, along_inverse, offset, point, threshold,
                         edge_x, edge_y, far, edge_robot[:m], edge_item[:m], edge_starts,
                         point_robot[:n_points], point_item[:n_points], point_starts,
                         cross_robot[:c], cross_edge[:c])  # fmt: skip

    @_numba.njit(cache=True, fastmath=False)
    def _gathered(p, s, edges, tail, along, along_inverse, offset, point, threshold, edge_x,
                  edge_y, far, edge_robot, edge_item, edge_starts, point_robot, point_item,
                  point_starts, cross_robot, cross_edge):  # fmt: skip  # pragma: no cover
        # The gathers of _build_static after the culling (origin = as_complex(p)).
        m, n_points, c = len(edge_item), len(point_item), len(cross_edge)
        dummy_item, dummy_point = len(tail) - 1, len(point) - 1
        origin = np.empty(len(p), dtype=np.complex128)
        for i in range(len(p)):
            origin[i] = complex(p[i, 0] + (0.0 * p[i, 1] - 0.0), 0.0 + (0.0 + p[i, 1]))
        edge_w = np.empty(m, dtype=np.complex128)
        edge_e = np.empty(m, dtype=np.complex128)
        edge_ce = np.empty(m, dtype=np.complex128)
        edge_offset = np.empty(m)
        discs = 0
        for slot in range(m):
            o, j = origin[edge_robot[slot]], edge_item[slot]
            if j == dummy_item:  # np.where(real, tail, origin + FAR) - origin
                edge_w[slot] = complex((o.real + far) - o.real, (o.imag + 0.0) - o.imag)
            else:
                edge_w[slot] = complex(tail[j].real - o.real, tail[j].imag - o.imag)
            edge_e[slot], edge_ce[slot], edge_offset[slot] = along[j], along_inverse[j], offset[j]
            if offset[j] > 0:
                discs += 1
        point_w = np.empty(n_points, dtype=np.complex128)
        point_cw = np.empty(n_points, dtype=np.complex128)
        point_threshold = np.empty(n_points)
        points = 0
        for slot in range(n_points):
            i, j = point_robot[slot], point_item[slot]
            if j == dummy_point:
                wr, wi = far, 0.0
            else:
                wr, wi = point[j].real - origin[i].real, point[j].imag - origin[i].imag
                points += 1
            point_w[slot] = complex(wr, wi)
            s2 = s[i] * s[i]
            divisor = s2 if s2 > 0 else np.inf
            ratio = 0.0 / divisor  # numpy's complex division by (divisor + 0j)
            scale = 1.0 / (divisor + 0.0 * ratio)
            point_cw[slot] = complex((wr + (-wi) * ratio) * scale, ((-wi) - wr * ratio) * scale)
            point_threshold[slot] = threshold[j]
        cross_wx, cross_wy = np.empty(c), np.empty(c)
        cross_ex, cross_ey, cross_we = np.empty(c), np.empty(c), np.empty(c)
        for slot in range(c):
            i, j = cross_robot[slot], cross_edge[slot]
            wx, wy = edges[j, 0, 0] - p[i, 0], edges[j, 0, 1] - p[i, 1]
            cross_wx[slot], cross_wy[slot] = wx, wy
            cross_ex[slot], cross_ey[slot] = edge_x[j], edge_y[j]
            cross_we[slot] = wx * edge_y[j] - wy * edge_x[j]
        return (edge_robot, edge_w, edge_e, edge_ce, edge_offset, edge_starts, point_robot,
                point_w, point_cw, point_threshold, point_starts, cross_robot, cross_wx,
                cross_wy, cross_ex, cross_ey, cross_we, discs, points)  # fmt: skip

    @_numba.njit(cache=True, fastmath=False)
    def team_candidates(p, s, diameter, margin, slack):  # pragma: no cover - compiled
        # The pairs i < j (row-major, as np.triu_indices) that may satisfy the exact test
        # |gap| <= s_i + s_j + diameter + margin + slack (added in that order),
        # by |gap|^2 <= (bound * _SUPERSET)^2: a superset. Returns the pairs' indices, the
        # complex gaps as_complex(p_i - p_j) and the bounds.
        d = len(p)
        first = np.empty(d * (d - 1) // 2, dtype=np.int64)
        second = np.empty(d * (d - 1) // 2, dtype=np.int64)
        gap = np.empty(d * (d - 1) // 2, dtype=np.complex128)
        bound = np.empty(d * (d - 1) // 2)
        m = 0
        for i in range(d):
            for j in range(i + 1, d):
                dx, dy = p[i, 0] - p[j, 0], p[i, 1] - p[j, 1]
                limit = s[i] + s[j] + diameter + margin + slack
                wide = limit * _SUPERSET
                if dx * dx + dy * dy <= wide * wide:
                    first[m], second[m], bound[m] = i, j, limit
                    gap[m] = complex(dx + (0.0 * dy - 0.0), 0.0 + (0.0 + dy))
                    m += 1
        return first[:m], second[:m], gap[:m], bound[:m]

    KERNELS = Kernels(view_arrays, static_blocks, team_candidates)


def compiled_view_arrays(view: WorldView) -> tuple[np.ndarray, ...] | None:
    """The moving robots' arrays and the parked positions in one compiled pass, or None.

    Returns:
        ``(moving, p, goals, s, to_goal, parked)`` as the numpy path of
        :class:`~agents.objective.HeadingObjective` builds them ((D,) int64, (D, 2),
        (D, 2), (D,), (D,) complex, (K, 2)); None without the kernels, or for a view whose
        arrays are not float64 (n, 2) positions and goals, float64 speeds, bool arrived.
    """
    positions, goals, speeds, arrived = view.positions, view.goals, view.speeds, view.arrived
    if KERNELS is None or not (
        positions.dtype == goals.dtype == speeds.dtype == np.float64
        and arrived.dtype == np.bool_
        and positions.shape[1:] == goals.shape[1:] == (2,)
    ):
        return None
    return KERNELS.view_arrays(positions, goals, speeds, float(view.dt), arrived)
