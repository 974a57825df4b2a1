"""Reference numpy implementation of the heading objective, the compiled kernels' oracle.

:class:`NumpyObjective` is a :class:`~abc_env.agents.objective.heading.HeadingObjective`
whose per-step arrays are rebuilt by numpy (start-to-edge distances, the culling of
:func:`cull`, the gathers, the teammate pairs) and whose costs, terms and per-robot
costs are whole-population numpy expressions of the model in the class docstring of
``HeadingObjective``: what the compiled kernels of ``setup_kernels`` and
``evaluate_kernels`` replaced.
"""

from __future__ import annotations

import functools
from typing import Any, NamedTuple

import numpy as np

from abc_env.agents.objective.geometry import StaticTables, as_complex, static_tables
from abc_env.agents.objective.heading import _FAR, _SLACK, HeadingObjective, ObjectiveTerms
from abc_env.world import geometry
from abc_env.world.view import WorldView

_row_sum = functools.partial(np.add.reduce, axis=1)


def ragged(keep: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flatten per-robot selections ((n, M) bool), each closed by a dummy slot (index -1).

    Returns ``(robot, item, starts)``: each slot's robot and item (-1 for the dummy), and
    each robot's first slot; slots run robot by robot, items ascending, the dummy last.
    """
    n, m = keep.shape
    closed = np.ones((n, m + 1), dtype=bool)
    closed[:, :m] = keep
    robot, item = np.nonzero(closed)
    item[item == m] = -1
    starts = np.zeros(n, dtype=np.int64)
    np.cumsum(closed.sum(axis=1)[:-1], out=starts[1:])
    return robot, item, starts


class Culled(NamedTuple):
    """What one step keeps per robot (see :func:`cull`), each an int64 array."""

    edge_robot: np.ndarray
    edge_item: np.ndarray
    edge_starts: np.ndarray
    point_robot: np.ndarray
    point_item: np.ndarray
    point_starts: np.ndarray
    cross_robot: np.ndarray
    cross_edge: np.ndarray


def cull(edge_distance, disc_distance, vertex_distance, s, tables: StaticTables, a, r, reach,
         slack) -> Culled:  # fmt: skip
    """Per robot, the items, points and crossing edges a step can reach.

    An item (edge at distance d, or parked disc at centre distance d, offset a) is kept
    when ``d - offset - s <= reach + slack``; a point when ``d <= s + threshold + slack``;
    a robot needs the crossing test when ``s >= 2r`` or its start is within r of an edge
    or disc rim, and then gets every edge with ``d <= s + r + slack``.
    """
    keep = np.concatenate([edge_distance, disc_distance], axis=1) - tables.offset[:-1]
    keep -= s[:, None]
    edges = ragged(keep <= reach + slack)
    point_distance = np.concatenate([vertex_distance, disc_distance], axis=1)
    points = ragged(point_distance <= s[:, None] + tables.threshold[:-1] + slack)
    start_clearance = np.minimum(
        edge_distance.min(axis=1, initial=np.inf),
        (disc_distance - a).min(axis=1, initial=np.inf),
    )
    needs = (s >= 2.0 * r) | (start_clearance < r)
    cross = np.nonzero(needs[:, None] & (edge_distance <= s[:, None] + r + slack))
    return Culled(*edges, *points, *cross)


class NumpyObjective(HeadingObjective):
    """:class:`HeadingObjective` with its arrays rebuilt and its scores computed by numpy."""

    def __init__(self, view: WorldView, **options: Any) -> None:
        super().__init__(view, **options)
        self.moving = view.moving
        p = np.ascontiguousarray(view.positions[self.moving], dtype=np.float64)
        goals = np.ascontiguousarray(view.goals[self.moving], dtype=np.float64)
        s = np.ascontiguousarray(view.step_lengths[self.moving], dtype=np.float64)
        for array in (p, goals, s):
            array.setflags(write=False)
        self.starts, self.goals, self.step_lengths = p, goals, s
        self._to_goal = as_complex(goals - p)
        parked = np.asarray(view.positions[view.arrived], dtype=np.float64).reshape(-1, 2)
        self._numpy_static(view, p, s, parked, self.radius, self.clearance)
        first, second = np.triu_indices(self.dim, k=1)
        gap = as_complex(p[first] - p[second])
        reach = max(self.margin, self.team_margin)
        near = np.abs(gap) <= s[first] + s[second] + 2.0 * self.radius + reach + _SLACK
        self._team_i, self._team_j, self._team_g = first[near], second[near], gap[near]
        self._kernel_arrays = None

    def _numpy_static(self, view, p, s, parked, a, r) -> None:
        tables = static_tables(view.obstacles, view.bounds, parked, a, r)
        edges, vertices = tables.edges, tables.vertices
        if self.dim:
            edge_distance = geometry.point_segment_distance(
                p[:, None, :], edges[None, :, 0], edges[None, :, 1]
            )
        else:
            edge_distance = np.zeros((0, len(edges)))
        disc_distance = geometry.norms(p[:, None, :] - parked[None, :, :])
        vertex_distance = geometry.norms(p[:, None, :] - vertices[None, :, :])
        origin = as_complex(p)
        reach = self.obstacle_range + a
        culled = cull(edge_distance, disc_distance, vertex_distance, s, tables, a, r, reach,
                      _SLACK)  # fmt: skip
        robot, item, self._edge_starts = culled[:3]
        real = item >= 0
        self._edge_robot = robot
        self._edge_w = np.where(real, tables.tail[item], origin[robot] + _FAR) - origin[robot]
        self._edge_e = tables.along[item]
        self._edge_ce = tables.along_inverse[item]
        self._edge_offset = tables.offset[item]
        self._has_discs = bool(len(parked)) and bool(np.any(self._edge_offset > 0))
        robot, item, self._point_starts = culled[3:6]
        real = item >= 0
        w = np.where(real, tables.point[item] - origin[robot], _FAR)
        s2 = s[robot] ** 2
        self._point_robot = robot
        self._point_w = w
        self._point_cw = np.conj(w) / np.where(s2 > 0, s2, np.inf)
        self._point_threshold = tables.threshold[item]
        self._has_points = bool(real.any())
        cross_robot, cross_edge = culled[6:]
        self._cross_robot = cross_robot
        self._cross_wx = edges[cross_edge, 0, 0] - p[cross_robot, 0]
        self._cross_wy = edges[cross_edge, 0, 1] - p[cross_robot, 1]
        self._cross_ex, self._cross_ey = tables.edge_x[cross_edge], tables.edge_y[cross_edge]
        self._cross_we = self._cross_wx * self._cross_ey - self._cross_wy * self._cross_ex

    # -- scores, whole populations at once --------------------------------------------

    def _numpy_moves(self, thetas: np.ndarray) -> np.ndarray:
        moves = np.empty(thetas.shape, dtype=np.complex128)
        np.multiply(np.cos(thetas), self.step_lengths, out=moves.real)
        np.multiply(np.sin(thetas), self.step_lengths, out=moves.imag)
        return moves

    def _goal(self, moves: np.ndarray) -> np.ndarray:
        distance = np.abs(self._to_goal - moves)
        if self._field is not None:
            distance += self._field.residual(moves.real, moves.imag)
        return distance

    def _clearance(self, moves: np.ndarray) -> np.ndarray:
        q = moves[:, self._edge_robot]
        q -= self._edge_w
        t = np.clip((q * self._edge_ce).real, 0.0, 1.0)
        q -= t * self._edge_e
        distance = np.abs(q)
        if self._has_discs:
            distance -= self._edge_offset
        return np.minimum.reduceat(distance, self._edge_starts, axis=1)

    def _point_depth(self, moves: np.ndarray) -> np.ndarray:
        z = moves[:, self._point_robot]
        t = np.clip((z * self._point_cw).real, 0.0, 1.0)
        depth = np.maximum(self._point_threshold - np.abs(self._point_w - z * t), 0.0)
        return np.add.reduceat(depth, self._point_starts, axis=1)

    def _cross_depth(self, moves: np.ndarray) -> np.ndarray:
        px, py = moves.real[:, self._cross_robot], moves.imag[:, self._cross_robot]
        denominator = px * self._cross_ey - py * self._cross_ex
        along_e = self._cross_wx * py - self._cross_wy * px
        sign = np.sign(denominator)
        tau, sigma, size = self._cross_we * sign, along_e * sign, np.abs(denominator)
        crossed = (size > 0) & (tau >= 0) & (tau <= size) & (sigma >= 0) & (sigma <= size)
        depth = np.zeros(moves.shape)
        np.add.at(depth.T, self._cross_robot, (crossed * self.clearance).T)
        return depth

    def _static_depth(self, moves: np.ndarray, clearance: np.ndarray) -> np.ndarray:
        depth = np.maximum(self.clearance - clearance, 0.0)
        if self._has_points:
            depth += self._point_depth(moves)
        if len(self._cross_robot):
            depth += self._cross_depth(moves)
        return depth

    def _team(self, moves: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        v = moves[:, self._team_i] - moves[:, self._team_j]
        overlap = np.minimum(np.abs(v + self._team_g) - self.team_distance, 0.0)
        team = self.c_team * _row_sum(overlap * overlap)
        gap = self._team_g
        depth = geometry.swept_violation(
            gap.real, gap.imag, v.real, v.imag, 2.0 * self.radius + self.margin
        )
        return team, _row_sum(depth)

    def _obstacle(self, clearance: np.ndarray) -> np.ndarray:
        d_obs = np.maximum(np.minimum(clearance - self.radius, self.obstacle_range), self.eps)
        return self.c_obs / d_obs

    def terms(self, thetas: np.ndarray) -> ObjectiveTerms:
        thetas = self._checked(thetas)
        moves = self._numpy_moves(thetas)
        goal = _row_sum(self._goal(moves))
        clearance = self._clearance(moves)
        obstacle = _row_sum(self._obstacle(clearance))
        if len(self._team_i):
            team, swept = self._team(moves)
        else:
            team, swept = np.zeros(len(thetas)), np.zeros(len(thetas))
        violation = _row_sum(self._static_depth(moves, clearance)) + swept
        infeasible = np.where(violation > 0.0, self.penalty + violation, 0.0)
        return ObjectiveTerms(goal, team, obstacle, violation, infeasible)

    def evaluate(self, thetas: np.ndarray) -> np.ndarray:
        return self.terms(thetas).total

    __call__ = evaluate

    def robot_costs_and_violation(self, thetas: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        moves = self._numpy_moves(self._checked(thetas))
        clearance = self._clearance(moves)
        depth = self._static_depth(moves, clearance)
        own = self._goal(moves) + self._obstacle(clearance)
        return own + np.where(depth > 0.0, self.penalty + depth, 0.0), depth

    def displacements(self, thetas: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        thetas = self._checked(thetas)
        return self.step_lengths * np.cos(thetas), self.step_lengths * np.sin(thetas)
