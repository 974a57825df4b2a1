"""The heading objective's evaluation as compiled loops (numba, optional).

:meth:`agents.objective.HeadingObjective.evaluate` is ~40 numpy calls per population,
whose fixed cost (~50 us a call) is most of a small group's score. The kernels of
:data:`EVALUATE` do the same arithmetic candidate by candidate: every numpy operation on
every element, in numpy's order, without fast-math, with numpy's row sums (pairwise, or
left to right over the blocks numpy gathers in Fortran order) and its SIMD complex modulus
and product (:mod:`agents.exact_kernels`), so the same costs bit for bit (tests compare
the two on many random views). ``benchmarks/bench_planners.py``'s objective line: 0.86
against 2.51 us per candidate at 10 robots; ``bench_scale.py``'s: 4.35 against 9.0 at 100.

They are used only where this numpy's complex loops, ``cos`` and ``sin`` are the
kernels' (:func:`agents.exact_kernels.numpy_matches_the_twins`), with numba installed and
``ABC_ENV_NO_NUMBA`` unset.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from abc_env.envs.observation_kernels import import_numba

__all__ = ["ARRAYS", "EVALUATE", "Evaluate"]

ARRAYS = (
    "_to_goal", "_edge_robot", "_edge_w", "_edge_e", "_edge_ce", "_edge_offset",
    "_edge_starts", "_has_discs", "_has_points", "_point_robot", "_point_w", "_point_cw",
    "_point_threshold", "_point_starts", "_cross_robot", "_cross_wx", "_cross_wy",
    "_cross_ex", "_cross_ey", "_cross_we", "_team_i", "_team_j", "_team_g", "clearance",
    "radius", "obstacle_range", "eps", "c_obs", "c_team", "margin", "penalty",
)  # fmt: skip
"""The attributes of a :class:`~agents.objective.HeadingObjective` the kernels read, in
the order of their ``arrays`` argument."""

_numba = import_numba()


class Evaluate(NamedTuple):
    """The compiled kernels (each one's contract is the comment at its top).

    ``moves`` and ``costs`` are :meth:`HeadingObjective.evaluate` in two calls (the
    field read between them); ``score`` is the whole of it in one, the field read
    being the compiled one (:mod:`agents.fused_loop` calls it); ``robot_costs`` is
    :meth:`HeadingObjective.robot_costs_and_violation` after ``moves``;
    ``displacements`` is :meth:`HeadingObjective.displacements`.
    """

    moves: Any
    costs: Any
    score: Any
    robot_costs: Any
    displacements: Any


EVALUATE: Evaluate | None = None
"""The kernels, or None (no numba, ``ABC_ENV_NO_NUMBA``, or numpy not computing as they do)."""

if _numba is not None:
    from abc_env.agents.fields.dijkstra import compiled_bilinear
    from abc_env.agents.objective.exact_kernels import (
        modulus,
        numpy_matches_the_twins,
        pairwise_sum,
        product_real,
        swept_violation,
    )

    _read_field: Any = compiled_bilinear  # set whenever numba is (Optional to mypy)

    @_numba.njit(cache=True, fastmath=False)
    def _moves(thetas, lengths):  # pragma: no cover - compiled
        # HeadingObjective._moves: (P, D) complex s_d (cos theta, sin theta).
        rows, dim = thetas.shape
        out = np.empty((rows, dim), dtype=np.complex128)
        for p in range(rows):
            for d in range(dim):
                out[p, d] = complex(np.cos(thetas[p, d]) * lengths[d],
                                    np.sin(thetas[p, d]) * lengths[d])  # fmt: skip
        return out

    @_numba.njit(cache=True, fastmath=False)
    def _displacements(thetas, lengths):  # pragma: no cover - compiled
        # HeadingObjective.displacements: (P, D) s_d cos theta and s_d sin theta.
        rows, dim = thetas.shape
        dx, dy = np.empty((rows, dim)), np.empty((rows, dim))
        for p in range(rows):
            for d in range(dim):
                dx[p, d] = lengths[d] * np.cos(thetas[p, d])
                dy[p, d] = lengths[d] * np.sin(thetas[p, d])
        return dx, dy

    @_numba.njit(cache=True, fastmath=False)
    def _clearance(mx, my, lo, hi, w, e, ce, offset, has_discs):  # pragma: no cover
        # HeadingObjective._clearance of one move over its edges lo:hi.
        nearest = np.inf
        for k in range(lo, hi):
            qx, qy = mx - w[k].real, my - w[k].imag
            t = product_real(qx, qy, ce[k].real, ce[k].imag)
            t = max(min(t, 1.0), 0.0)  # np.minimum, then np.maximum
            qx -= t * e[k].real
            qy -= t * e[k].imag
            distance = modulus(qx, qy)
            if has_discs:
                distance -= offset[k]
            nearest = min(nearest, distance)
        return nearest

    @_numba.njit(cache=True, fastmath=False)
    def _ends(starts, count):  # pragma: no cover - compiled
        # Where each segment of a reduceat with ``starts`` ends (the last at ``count``).
        ends = np.empty(len(starts), np.int64)
        if len(starts):
            ends[:-1] = starts[1:]
            ends[-1] = count
        return ends

    @_numba.njit(cache=True, fastmath=False)
    def _point_depths(moves, p, robot, cw, w, threshold, out):  # pragma: no cover
        # HeadingObjective._point_depth's (before its sums) for candidate p, into ``out``.
        for k in range(len(robot)):
            z = moves[p, robot[k]]
            t = product_real(z.real, z.imag, cw[k].real, cw[k].imag)
            t = max(min(t, 1.0), 0.0)  # np.minimum, then np.maximum
            gap = modulus(w[k].real - z.real * t, w[k].imag - z.imag * t)
            out[k] = max(threshold[k] - gap, 0.0)

    @_numba.njit(cache=True, fastmath=False)
    def _crossed(moves, p, robot, wx, wy, ex, ey, we, clearance, out):  # pragma: no cover
        # HeadingObjective._cross_depth's row for candidate p: ``out`` (D,) zeros, then
        # np.add.at's accumulation in the entries' order.
        for k in range(len(robot)):
            z = moves[p, robot[k]]
            denominator = z.real * ey[k] - z.imag * ex[k]  # cross(d, e)
            along_e = wx[k] * z.imag - wy[k] * z.real  # cross(w, d)
            sign = np.sign(denominator)
            tau, sigma, size = we[k] * sign, along_e * sign, abs(denominator)
            if size > 0 and 0 <= tau <= size and 0 <= sigma <= size:
                out[robot[k]] += clearance
            else:
                out[robot[k]] += 0.0

    @_numba.njit(cache=True, fastmath=False)
    def _total(row, n, gathered):  # pragma: no cover - compiled
        # np.add.reduce(axis=1) of one row of n values. A block of P > 1 rows gathered
        # from the moves by column (moves[:, index]) is Fortran-ordered, and numpy sums it
        # column after column: left to right. Otherwise (one row, or C order) pairwise.
        if not gathered or n == 0:
            return pairwise_sum(row, 0, n)
        total = row[0]
        for k in range(1, n):
            total += row[k]
        return total

    @_numba.njit(cache=True, fastmath=False)
    def _costs(moves, residual, arrays):  # pragma: no cover - compiled
        # HeadingObjective.evaluate of the (P, D) moves, residual (P, D) or (0, 0) for
        # none, ``arrays`` the objective's (ARRAYS): each term's numpy operations in
        # order, and its row sums in numpy's order (pairwise over the robots; over the
        # gathered points and pairs, _total).
        (
            to_goal,
            edge_robot,
            edge_w,
            edge_e,
            edge_ce,
            edge_offset,
            edge_starts,
            has_discs,
            has_points,
            point_robot,
            point_w,
            point_cw,
            point_threshold,
            _,
            cross_robot,
            cross_wx,
            cross_wy,
            cross_ex,
            cross_ey,
            cross_we,
            team_i,
            team_j,
            team_g,
            clearance,
            radius,
            obstacle_range,
            eps,
            c_obs,
            c_team,
            margin,
            penalty,
        ) = arrays
        rows, dim = moves.shape
        gathered = rows > 1
        out = np.empty(rows)
        edges, crosses, pairs = len(edge_robot), len(cross_robot), len(team_i)
        points = len(point_robot) if has_points else 0
        row_goal, row_violation, row_obstacle = np.empty(dim), np.empty(dim), np.empty(dim)
        row_cross, row_point = np.empty(dim), np.empty(points)
        row_team, row_swept = np.empty(pairs), np.empty(pairs)
        ends = _ends(edge_starts, edges)  # robot d's edges: edge_starts[d]:ends[d]
        reach = 2.0 * radius + margin
        for p in range(rows):
            for d in range(dim):
                mx, my = moves[p, d].real, moves[p, d].imag
                goal = modulus(to_goal[d].real - mx, to_goal[d].imag - my)
                if residual.shape[0]:
                    goal += residual[p, d]
                row_goal[d] = goal
                near = _clearance(mx, my, edge_starts[d], ends[d], edge_w, edge_e, edge_ce,
                                  edge_offset, has_discs)  # fmt: skip
                row_violation[d] = max(clearance - near, 0.0)
                d_obs = max(min(near - radius, obstacle_range), eps)
                row_obstacle[d] = c_obs / d_obs
                row_cross[d] = 0.0
            cost = pairwise_sum(row_goal, 0, dim)
            violation = pairwise_sum(row_violation, 0, dim)
            cost += pairwise_sum(row_obstacle, 0, dim)
            if points:
                _point_depths(moves, p, point_robot, point_cw, point_w, point_threshold,
                              row_point)  # fmt: skip
                violation += _total(row_point, points, gathered)
            if crosses:
                _crossed(moves, p, cross_robot, cross_wx, cross_wy, cross_ex, cross_ey,
                         cross_we, clearance, row_cross)  # fmt: skip
                violation += pairwise_sum(row_cross, 0, dim)
            if pairs:
                for k in range(pairs):
                    vx = moves[p, team_i[k]].real - moves[p, team_j[k]].real
                    vy = moves[p, team_i[k]].imag - moves[p, team_j[k]].imag
                    overlap = min(modulus(vx + team_g[k].real, vy + team_g[k].imag)
                                  - 2.0 * radius, 0.0)  # fmt: skip
                    row_team[k] = overlap * overlap
                    row_swept[k] = swept_violation(team_g[k].real, team_g[k].imag, vx, vy,
                                                   reach)  # fmt: skip
                team = _total(row_team, pairs, gathered)
                team *= c_team
                cost += team
                violation += _total(row_swept, pairs, gathered)
            cost += violation
            cost += (violation > 0.0) * penalty
            out[p] = cost
        return out

    @_numba.njit(cache=True, fastmath=False)
    def _robot_costs(moves, residual, arrays):  # pragma: no cover - compiled
        # HeadingObjective.robot_costs_and_violation of the (P, D) moves: (own, depth),
        # each (P, D). A robot's kept points are summed as np.add.reduceat sums a
        # segment: its first value, plus the pairwise sum of the rest.
        (
            to_goal,
            edge_robot,
            edge_w,
            edge_e,
            edge_ce,
            edge_offset,
            edge_starts,
            has_discs,
            has_points,
            point_robot,
            point_w,
            point_cw,
            point_threshold,
            point_starts,
            cross_robot,
            cross_wx,
            cross_wy,
            cross_ex,
            cross_ey,
            cross_we,
            _,
            _,
            _,
            clearance,
            radius,
            obstacle_range,
            eps,
            c_obs,
            _,
            _,
            penalty,
        ) = arrays
        rows, dim = moves.shape
        own, depth = np.empty((rows, dim)), np.empty((rows, dim))
        edges, points, crosses = len(edge_robot), len(point_robot), len(cross_robot)
        ends = _ends(edge_starts, edges)  # robot d's edges: edge_starts[d]:ends[d]
        point_ends = _ends(point_starts, points)
        row_point, crossed = np.empty(points), np.empty(dim)
        for p in range(rows):
            if has_points:
                _point_depths(moves, p, point_robot, point_cw, point_w, point_threshold,
                              row_point)  # fmt: skip
            for d in range(dim):
                mx, my = moves[p, d].real, moves[p, d].imag
                goal = modulus(to_goal[d].real - mx, to_goal[d].imag - my)
                if residual.shape[0]:
                    goal += residual[p, d]
                near = _clearance(mx, my, edge_starts[d], ends[d], edge_w, edge_e, edge_ce,
                                  edge_offset, has_discs)  # fmt: skip
                violation = max(clearance - near, 0.0)
                if has_points:
                    first, count = point_starts[d], point_ends[d] - point_starts[d]
                    violation += row_point[first] + pairwise_sum(row_point, first + 1,
                                                                 count - 1)  # fmt: skip
                depth[p, d] = violation
                d_obs = max(min(near - radius, obstacle_range), eps)
                own[p, d] = goal + c_obs / d_obs
            if crosses:
                crossed[:] = 0.0
                _crossed(moves, p, cross_robot, cross_wx, cross_wy, cross_ex, cross_ey,
                         cross_we, clearance, crossed)  # fmt: skip
                for d in range(dim):
                    depth[p, d] += crossed[d]
            for d in range(dim):
                if depth[p, d] > 0.0:
                    own[p, d] += penalty + depth[p, d]
                else:
                    own[p, d] += 0.0
        return own, depth

    @_numba.njit(cache=True, fastmath=False)
    def _score(batch, rows, lengths, field, arguments):  # pragma: no cover - compiled
        # HeadingObjective.evaluate of batch[:rows] (its costs, and whether their sum is
        # finite: evaluate's test). ``field``: (read?, then GeodesicField._Lookup's
        # arrays and constants for compiled_bilinear); ``arguments``: the objective's
        # ARRAYS.
        moves = _moves(batch[:rows], lengths)
        if field[0]:
            residual = _read_field(field[1], field[2], field[3], field[4], field[5], field[6],
                                 field[7], field[8], moves.real, moves.imag,
                                 np.empty(moves.shape))  # fmt: skip
        else:
            residual = np.empty((0, 0))
        costs = _costs(moves, residual, arguments)
        return costs, math.isfinite(pairwise_sum(costs, 0, rows))  # cost.sum()

    if numpy_matches_the_twins():
        EVALUATE = Evaluate(_moves, _costs, _score, _robot_costs, _displacements)
