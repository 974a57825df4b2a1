"""The one-step heading objective of the centralized planners, vectorized over candidates.

Bhattacharjee, Rakshit, Goswami, Konar, Nagar, "Multi-robot path-planning using
artificial bee colony optimization algorithm", NaBIC 2011, eq. 1-7 as reconstructed in
docs/model.md, section "Objective". A candidate is one heading per moving robot; :meth:`evaluate`
scores a whole population ``(P, D)`` in one numpy pass, with no Python loop over
candidates or robots, or, with numba, in the compiled loops of
:mod:`agents.evaluate_kernels` that give the same costs bit for bit.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from abc_env.agents.fields.geodesic import GeodesicSource, geodesic_field
from abc_env.agents.objective.config import GOAL_METRICS, ObjectiveConfig
from abc_env.agents.objective.evaluate_kernels import ARRAYS, EVALUATE
from abc_env.agents.objective.geometry import as_complex, cull, pairs, static_tables
from abc_env.agents.objective.setup_kernels import KERNELS, compiled_view_arrays
from abc_env.agents.optimizers.base import configured
from abc_env.world import geometry
from abc_env.world.view import WorldView

__all__ = ["GOAL_METRICS", "HeadingObjective", "ObjectiveConfig", "ObjectiveTerms"]

_FAR = 1e6  # a dummy segment this far away: every robot's reduction has one entry
_SLACK = 1e-9  # culling keeps anything within reach plus this, world units
_NO_RESIDUAL = np.zeros((0, 0))  # the compiled costs' residual without a field
_NO_FIELD = (False, np.zeros(1), 1, 1.0, np.zeros(1), np.zeros(1), np.zeros(1, np.int64), 0.0, 0.0)
"""The fused loop's field argument without a field (the types of a ``_Lookup``'s)."""


@dataclass(frozen=True)
class ObjectiveTerms:
    """The objective split into its terms, each (P,) float64.

    Attributes:
        goal: sum over robots of the distance to the goal after the move.
        team: ``C_team * sum_{i<j} min(0, d_ij - 2a)^2`` on the new positions.
        obstacle: ``C_obs * sum_i 1 / max(d_obs_i, eps)``.
        violation: total violation depth (world units), 0 for a feasible candidate.
        infeasible: ``penalty + violation`` where violation > 0, else 0.
    """

    goal: np.ndarray
    team: np.ndarray
    obstacle: np.ndarray
    violation: np.ndarray
    infeasible: np.ndarray

    @property
    def total(self) -> np.ndarray:
        """(P,) float64, the objective value: the sum of the terms."""
        return self.goal + self.team + self.obstacle + self.infeasible


class HeadingObjective:
    """NaBIC 2011 eq. 5-7 for one planning step, built from a :class:`WorldView`.

    For headings ``theta`` (radians) of the D robots still moving (``view.moving``,
    ascending), robot i moves ``s_i = min(v_i dt, ||g_i - p_i||)`` exactly as the env
    does (eq. 1-4, ``view.step_lengths``) to ``p_i' = p_i + s_i (cos theta_i, sin
    theta_i)``, and the cost is ::

        f = SUM_i G(p_i')                                          goal term   [paper]
          + C_team * SUM_{i<j} min(0, ||p_i' - p_j'|| - 2a)^2     teammates   [paper; recon]
          + C_obs  * SUM_i 1 / max(d_obs(p_i'), eps)               obstacles   [paper; recon]
          + (penalty + depth) if the move is infeasible, else 0               [recon]

    * ``G`` is ``||p' - g||`` (``goal_metric="euclidean"``, the paper) or the length of
      the shortest obstacle-free path to the goal (``"geodesic"``, beyond the paper; see
      :mod:`agents.geodesic`).
    * ``d_obs(p')`` [recon] is the clearance from the disc's centre to the nearest
      obstacle polygon, wall or parked robot (a disc of radius a), minus a, capped at
      ``obstacle_range`` (a sensing range: beyond it the term is the constant
      ``C_obs / obstacle_range``; pass ``inf`` for the uncapped term). The cap lets
      each step keep only the obstacle edges within reach of each robot, exactly.
    * A move is infeasible [recon] when the segment p -> p' comes closer than
      ``r = a + margin`` to an obstacle polygon or a wall (the world shrunk by r), or
      closer than ``a + r`` to a parked robot, or when two moving robots, both moving
      linearly over the step as in the env, come closer than ``2a + margin`` at any time
      of the step (so the soft teammate term, which sees only the end positions, cannot
      trade a small overlap for progress). ``depth`` sums how far each such constraint
      is violated (world units), so the optimizer still gets a slope out of it; the
      cost stays finite (never NaN or inf).

    The options (weights, goal metric, margin, cap, floor, penalty) are the fields of
    :class:`~agents.objective_config.ObjectiveConfig`, declared and validated there.

    Exactness of the segment test: with p outside every grown obstacle and ``s < 2r``
    the segment touches a grown polygon iff p' is within r of one of its edges or a
    vertex is within r of the segment, so only those two cheap tests run; a robot
    with ``s >= 2r`` (or one already within r of something) also gets an exact
    segment-edge crossing test.

    Args:
        view: the world snapshot of this step.
        config: the options (default ``ObjectiveConfig()``).
        geodesic: a precomputed :class:`agents.geodesic.GeodesicField` for the view's
            scenario (``"geodesic"`` only; default: the cached one for
            ``view.scenario``, built on first use).
        **overrides: fields of :class:`ObjectiveConfig` replacing those of ``config``
            (e.g. ``c_team=100``).

    Attributes:
        config: the validated options; ``c_team``, ``c_obs``, ``goal_metric``,
            ``margin``, ``obstacle_range``, ``eps`` and ``penalty`` read them.
        moving: (D,) int64 indices of the moving robots, the columns of a candidate.
        dim: D.
        starts: (D, 2) float64 positions p, world units.
        goals: (D, 2) float64 goals g, world units.
        step_lengths: (D,) float64 step lengths s, world units.
        radius: robot radius a; clearance: r = a + margin, world units.

    Raises:
        ValueError: naming the parameter and value.
    """

    def __init__(
        self,
        view: WorldView,
        config: ObjectiveConfig | None = None,
        *,
        geodesic: GeodesicSource | None = None,
        **overrides: Any,
    ) -> None:
        if not isinstance(view, WorldView):
            raise ValueError(f"view: expected a WorldView, got {type(view).__name__}")
        self.config = config = configured(ObjectiveConfig, config, overrides)
        self.c_team, self.c_obs = config.c_team, config.c_obs
        self.goal_metric = goal_metric = config.goal_metric
        self.margin, self.obstacle_range = config.margin, config.obstacle_range
        self.eps, self.penalty = config.eps, config.penalty
        self.view = view
        self.radius = a = float(view.radius)
        self.clearance = r = a + self.margin
        compiled = compiled_view_arrays(view)
        if compiled is not None:
            self.moving, p, goals, s, self._to_goal, parked = compiled
        else:
            self.moving = view.moving
            p = np.ascontiguousarray(view.positions[self.moving], dtype=np.float64)
            goals = np.ascontiguousarray(view.goals[self.moving], dtype=np.float64)
            s = np.ascontiguousarray(view.step_lengths[self.moving], dtype=np.float64)
            self._to_goal = as_complex(goals - p)  # (D,) complex
            parked = np.asarray(view.positions[view.arrived], dtype=np.float64).reshape(-1, 2)
        self.starts, self.goals, self.step_lengths = p, goals, s
        for array in (p, goals, s):
            array.setflags(write=False)
        self.dim = d = len(self.moving)
        self._field = None
        if goal_metric == "geodesic" and d:
            field = geodesic
            if field is None:
                field = geodesic_field(view.scenario, spacing=config.field_spacing)
            self._field = field.for_robots(self.moving, goals, p)
        self._build_static(view, p, s, parked, a, r)
        self._build_team(p, s, a)
        self._kernel_arrays: tuple[Any, ...] | None = None

    # -- per-step precomputation ---------------------------------------------------
    # Points and moves are complex numbers x + iy: one numpy call per vector operation.

    def _build_static(
        self, view: WorldView, p: np.ndarray, s: np.ndarray, parked: np.ndarray, a: float, r: float
    ) -> None:
        """Keep, per robot, the edges, vertices and parked discs it can reach this step."""
        d = self.dim
        tables = static_tables(view.obstacles, view.bounds, parked, a, r)
        edges, vertices = tables.edges, tables.vertices
        reach = self.obstacle_range + a  # an edge farther than s + reach leaves d_obs capped
        if KERNELS is not None:  # the same arrays, in one compiled pass
            (self._edge_robot, self._edge_w, self._edge_e, self._edge_ce, self._edge_offset,
             self._edge_starts, self._point_robot, self._point_w, self._point_cw,
             self._point_threshold, self._point_starts, self._cross_robot, self._cross_wx,
             self._cross_wy, self._cross_ex, self._cross_ey, self._cross_we, discs,
             points) = KERNELS.static_blocks(
                p, s, edges, vertices, parked, tables.tail, tables.along, tables.along_inverse,
                tables.offset, tables.point, tables.threshold, tables.edge_x, tables.edge_y, a,
                r, reach + _SLACK, _SLACK, _FAR)  # fmt: skip
            self._has_discs, self._has_points = discs > 0, points > 0
            return
        if d:
            edge_distance = geometry.point_segment_distance(
                p[:, None, :], edges[None, :, 0], edges[None, :, 1]
            )  # (D, E)
        else:
            edge_distance = np.zeros((0, len(edges)))
        disc_distance = geometry.norms(p[:, None, :] - parked[None, :, :])  # (D, K)
        vertex_distance = geometry.norms(p[:, None, :] - vertices[None, :, :])
        origin = as_complex(p)
        culled = cull(edge_distance, disc_distance, vertex_distance, s, tables, a, r, reach,
                      _SLACK)  # fmt: skip
        # Clearance block: per robot, the edges and parked discs within reach and a far
        # dummy. A disc is a zero-length edge whose distance is offset by its radius.
        robot, item, self._edge_starts = culled[:3]
        real = item >= 0
        self._edge_robot = robot
        self._edge_w = np.where(real, tables.tail[item], origin[robot] + _FAR) - origin[robot]
        self._edge_e = tables.along[item]
        self._edge_ce = tables.along_inverse[item]
        self._edge_offset = tables.offset[item]
        self._has_discs = bool(len(parked)) and bool(np.any(self._edge_offset > 0))
        # Point block for the segment test: vertices (threshold r) and parked discs
        # (threshold a + r) the segment can come within threshold of, plus dummies.
        robot, item, self._point_starts = culled[3:6]
        real = item >= 0
        w = np.where(real, tables.point[item] - origin[robot], _FAR)
        s2 = s[robot] ** 2
        self._point_robot = robot
        self._point_w = w
        self._point_cw = np.conj(w) / np.where(s2 > 0, s2, np.inf)  # Re(z cw) = t along
        self._point_threshold = tables.threshold[item]
        self._has_points = bool(real.any())
        # Crossing block: robots whose step can jump an edge unseen by the two tests.
        cross_robot, cross_edge = culled[6:]
        self._cross_robot = cross_robot
        self._cross_wx = edges[cross_edge, 0, 0] - p[cross_robot, 0]
        self._cross_wy = edges[cross_edge, 0, 1] - p[cross_robot, 1]
        self._cross_ex, self._cross_ey = tables.edge_x[cross_edge], tables.edge_y[cross_edge]
        self._cross_we = self._cross_wx * self._cross_ey - self._cross_wy * self._cross_ex

    def _build_team(self, p: np.ndarray, s: np.ndarray, a: float) -> None:
        """Keep the pairs of moving robots that can come within 2a + margin this step."""
        if KERNELS is not None:  # a superset of the pairs, then numpy's exact test
            first, second, gap, bound = KERNELS.team_candidates(p, s, 2.0 * a, self.margin,
                                                                _SLACK)  # fmt: skip
            near = np.abs(gap) <= bound
        else:
            first, second = pairs(self.dim)
            gap = as_complex(p[first] - p[second])
            near = np.abs(gap) <= s[first] + s[second] + 2.0 * a + self.margin + _SLACK
        self._team_i, self._team_j = first[near], second[near]
        self._team_g = gap[near]

    # -- evaluation -----------------------------------------------------------------

    def _checked(self, thetas: np.ndarray) -> np.ndarray:
        thetas = np.asarray(thetas, dtype=np.float64)
        if thetas.ndim != 2 or thetas.shape[1] != self.dim:
            raise ValueError(f"thetas: expected shape (P, {self.dim}), got {thetas.shape}")
        return thetas

    def _moves(self, thetas: np.ndarray) -> np.ndarray:
        """(P, D) complex moves ``s_i exp(i theta_i)``, world units (thetas unchecked)."""
        moves = np.empty(thetas.shape, dtype=np.complex128)
        np.multiply(np.cos(thetas), self.step_lengths, out=moves.real)
        np.multiply(np.sin(thetas), self.step_lengths, out=moves.imag)
        return moves

    def displacements(self, thetas: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(P, D) x and y moves ``s_i (cos theta_i, sin theta_i)``, world units."""
        thetas = self._checked(thetas)
        if EVALUATE is not None:  # the same values, compiled
            return EVALUATE.displacements(thetas, self.step_lengths)
        return self.step_lengths * np.cos(thetas), self.step_lengths * np.sin(thetas)

    def next_positions(self, thetas: np.ndarray) -> np.ndarray:
        """(P, D, 2) positions after the move in free space (eq. 1-4), world units."""
        dx, dy = self.displacements(thetas)
        positions = np.empty((*dx.shape, 2))  # starts + (dx, dy), filled per coordinate
        np.add(self.starts[:, 0], dx, out=positions[..., 0])
        np.add(self.starts[:, 1], dy, out=positions[..., 1])
        return positions

    def _goal(self, moves: np.ndarray) -> np.ndarray:
        """(P, D) goal distance G(p') of each robot."""
        distance = np.abs(self._to_goal - moves)
        if self._field is not None:
            distance += self._field.residual(moves.real, moves.imag)
        return distance

    def _clearance(self, moves: np.ndarray) -> np.ndarray:
        """(P, D) distance from p' to the nearest kept edge, wall or parked disc rim."""
        q = moves[:, self._edge_robot]
        q -= self._edge_w
        t = (q * self._edge_ce).real  # position along the edge, clipped to [0, 1]
        np.minimum(t, 1.0, out=t)
        np.maximum(t, 0.0, out=t)
        q -= t * self._edge_e
        distance = np.abs(q)
        if self._has_discs:
            distance -= self._edge_offset
        return np.minimum.reduceat(distance, self._edge_starts, axis=1)

    def _point_depth(self, moves: np.ndarray, per_robot: bool) -> np.ndarray:
        """How far kept vertices and parked discs intrude on the segments.

        Returns (P, D) per robot if ``per_robot``, else (P,) summed.
        """
        z = moves[:, self._point_robot]
        t = (z * self._point_cw).real  # closest point along the segment, in [0, 1]
        np.minimum(t, 1.0, out=t)
        np.maximum(t, 0.0, out=t)
        z *= t
        np.subtract(self._point_w, z, out=z)
        depth = self._point_threshold - np.abs(z)
        np.maximum(depth, 0.0, out=depth)
        if per_robot:
            return np.add.reduceat(depth, self._point_starts, axis=1)
        return _row_sum(depth)

    def _cross_depth(self, moves: np.ndarray) -> np.ndarray:
        """(P, D) r for every kept edge the segment crosses (robots that need the test)."""
        px, py = moves.real[:, self._cross_robot], moves.imag[:, self._cross_robot]
        denominator = px * self._cross_ey - py * self._cross_ex  # cross(d, e)
        along_d = self._cross_we  # cross(w, e) = tau * denominator
        along_e = self._cross_wx * py - self._cross_wy * px  # cross(w, d) = sigma * denom
        sign = np.sign(denominator)
        tau, sigma, size = along_d * sign, along_e * sign, np.abs(denominator)
        crossed = (size > 0) & (tau >= 0) & (tau <= size) & (sigma >= 0) & (sigma <= size)
        depth = np.zeros(moves.shape)
        np.add.at(depth.T, self._cross_robot, (crossed * self.clearance).T)
        return depth

    def _static_depth(self, moves: np.ndarray, clearance: np.ndarray) -> np.ndarray:
        """(P, D) violation depth of each robot against obstacles, walls, parked robots."""
        depth = np.maximum(self.clearance - clearance, 0.0)
        if self._has_points:
            depth += self._point_depth(moves, per_robot=True)
        if len(self._cross_robot):
            depth += self._cross_depth(moves)
        return depth

    def _team(self, moves: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(P,) teammate term and (P,) swept-separation violation depth."""
        v = moves[:, self._team_i] - moves[:, self._team_j]  # relative move of each pair
        overlap = np.abs(v + self._team_g)
        overlap -= 2.0 * self.radius
        np.minimum(overlap, 0.0, out=overlap)
        np.square(overlap, out=overlap)
        team = _row_sum(overlap)
        team *= self.c_team
        # Closest approach over the step, both robots moving linearly.
        gap = self._team_g
        depth = geometry.swept_violation(
            gap.real, gap.imag, v.real, v.imag, 2.0 * self.radius + self.margin
        )
        return team, _row_sum(depth)

    def _obstacle(self, clearance: np.ndarray) -> np.ndarray:
        """(P, D) per-robot obstacle term C_obs / max(d_obs, eps)."""
        d_obs = clearance - self.radius
        np.minimum(d_obs, self.obstacle_range, out=d_obs)
        np.maximum(d_obs, self.eps, out=d_obs)
        return np.divide(self.c_obs, d_obs, out=d_obs)

    def terms(self, thetas: np.ndarray) -> ObjectiveTerms:
        """Score ``thetas`` ((P, D) radians) term by term; see the class docstring."""
        thetas = self._checked(thetas)
        moves = self._moves(thetas)
        goal = self._goal(moves).sum(axis=1)
        clearance = self._clearance(moves)
        obstacle = self._obstacle(clearance).sum(axis=1)
        if len(self._team_i):
            team, swept = self._team(moves)
        else:
            team, swept = np.zeros(len(thetas)), np.zeros(len(thetas))
        violation = self._static_depth(moves, clearance).sum(axis=1) + swept
        infeasible = np.where(violation > 0.0, self.penalty + violation, 0.0)
        if not np.isfinite(goal).all():
            raise ValueError("thetas: headings must be finite")
        return ObjectiveTerms(goal, team, obstacle, violation, infeasible)

    def evaluate(self, thetas: np.ndarray) -> np.ndarray:
        """(P,) float64 costs of ``thetas`` ((P, D) headings, radians), finite always.

        The same value as ``terms(thetas).total``, on a path with fewer numpy calls.

        Raises:
            ValueError: for a wrong shape or non-finite headings.
        """
        thetas = self._checked(thetas)
        cost = self._compiled_costs(thetas) if EVALUATE is not None else self._numpy_costs(thetas)
        if not math.isfinite(cost.sum()):
            raise ValueError("thetas: headings must be finite")
        return cost

    def _compiled_costs(self, thetas: np.ndarray) -> np.ndarray:
        """(P,) :meth:`evaluate`'s costs by :mod:`agents.evaluate_kernels` (the same values)."""
        assert EVALUATE is not None  # evaluate calls this only then
        return EVALUATE.costs(*self._compiled_moves(thetas), self._kernel_arguments())

    def _compiled_moves(self, thetas: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(P, D) complex moves (compiled) and the field's (P, D) residual at them, or (0, 0)."""
        assert EVALUATE is not None  # the compiled paths call this only then
        moves = EVALUATE.moves(thetas, self.step_lengths)
        if self._field is None:
            return moves, _NO_RESIDUAL
        return moves, self._field.residual(moves.real, moves.imag)

    def fused_arguments(self) -> tuple[np.ndarray, tuple[Any, ...], tuple[Any, ...]] | None:
        """What :mod:`agents.fused_loop` scores this objective with, or None.

        ``(step_lengths, field, arguments)`` for ``evaluate_kernels.score``: the
        compiled evaluate in one call, with the field read by ``compiled_bilinear``.
        None where :meth:`evaluate` is not exactly that: a subclass (it may score
        otherwise), no compiled evaluate, or a field read another way (numpy's reader,
        an escaping robot's own field).
        """
        if type(self) is not HeadingObjective or EVALUATE is None:
            return None
        field: tuple[Any, ...] = _NO_FIELD
        if self._field is not None:
            read = getattr(self._field, "compiled_read", None)
            arrays = None if read is None else read()
            if arrays is None:
                return None
            field = (True, *arrays)
        return self.step_lengths, field, self._kernel_arguments()

    def _kernel_arguments(self) -> tuple[Any, ...]:
        """The kernels' ``arrays`` argument (:data:`agents.evaluate_kernels.ARRAYS`)."""
        if self._kernel_arrays is None:  # made once: the arrays do not change
            self._kernel_arrays = tuple(getattr(self, name) for name in ARRAYS)
        return self._kernel_arrays

    def _numpy_costs(self, thetas: np.ndarray) -> np.ndarray:
        """(P,) :meth:`evaluate`'s costs in numpy (headings checked, not yet for finiteness)."""
        moves = self._moves(thetas)
        cost = _row_sum(self._goal(moves))
        clearance = self._clearance(moves)
        violation = np.subtract(self.clearance, clearance)
        np.maximum(violation, 0.0, out=violation)
        violation = _row_sum(violation)
        cost += _row_sum(self._obstacle(clearance))
        if self._has_points:
            violation += self._point_depth(moves, per_robot=False)
        if len(self._cross_robot):
            violation += _row_sum(self._cross_depth(moves))
        if len(self._team_i):
            team, swept = self._team(moves)
            cost += team
            violation += swept
        cost += violation
        cost += (violation > 0.0) * self.penalty
        return cost

    __call__ = evaluate

    def robot_costs(self, thetas: np.ndarray) -> np.ndarray:
        """(P, D) the part of the cost each robot pays alone (teammates ignored).

        Goal term plus obstacle term plus ``penalty + depth`` where the robot's own
        segment is infeasible (obstacles, walls, parked robots). Column i depends only
        on ``thetas[:, i]``, so a scan of headings optimizes every robot at once.
        """
        return self.robot_costs_and_violation(thetas)[0]

    def robot_costs_and_violation(self, thetas: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`robot_costs` and :meth:`static_violation` of ``thetas`` in one pass.

        Returns:
            ``(costs, violation)``, both (P, D).
        """
        thetas = self._checked(thetas)
        if EVALUATE is not None:  # the same values, compiled
            return EVALUATE.robot_costs(*self._compiled_moves(thetas), self._kernel_arguments())
        moves = self._moves(thetas)
        clearance = self._clearance(moves)
        depth = self._static_depth(moves, clearance)
        own = self._goal(moves) + self._obstacle(clearance)
        return own + np.where(depth > 0.0, self.penalty + depth, 0.0), depth

    def static_violation(self, thetas: np.ndarray) -> np.ndarray:
        """(P, D) each robot's violation depth against obstacles, walls, parked robots."""
        moves = self._moves(self._checked(thetas))
        return self._static_depth(moves, self._clearance(moves))


_row_sum = functools.partial(np.add.reduce, axis=1)
"""(P, M) -> (P,) row sums, without ndarray.sum's Python-level wrapper."""
