"""Geodesic goal distance: the length of the shortest obstacle-free path to each goal.

Beyond the paper (docs/model.md, section "Objective", ``goal_metric="geodesic"``): the one-step
Euclidean goal term of NaBIC 2011 has local minima in front of concave obstacles; the
obstacle-free path length has none but the goal. It is precomputed once per scenario as
a distance field per goal on a regular grid and read back by bilinear interpolation.

Method. Grid nodes every ``spacing`` units cover the world; a node is blocked when its
centre is closer than the robot radius ``a`` to an obstacle or a wall (the robot's
configuration space). Each node links to its 32 neighbours (offsets (1, 0), (1, 1),
(2, 1), (3, 1), (3, 2) and their symmetries: a grid path is at most 1.3% longer than
the straight line; 16 neighbours, 2.7%) with Euclidean weights; links that enter or run
inside blocked nodes cost ``blocked_factor`` times more and no link leaves a blocked node
for a free one, so free nodes get the free-space path length and blocked nodes a steep
continuation of it that keeps the interpolation near obstacle rims well behaved. One
shortest-path run per goal (the compiled bucket-queue Dijkstra of
:mod:`agents.fields.dijkstra`) from a super-source linked to the free nodes within two
spacings of the goal by their exact distance gives every field. What is stored and
interpolated is the *residual* ``F(x) - ||x - g||``, so the planner's goal term is
``||p' - g|| + residual(p')``: exact near the goal (a goal-aligned last step still
lands on it) and the grid's error only in the detour.

The fields know the obstacles only: robots that park on their goals during an episode
are not in them (the objective's feasibility and obstacle terms see those).
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any, Protocol

import numpy as np

from abc_env.agents.fields.dijkstra import compiled_bilinear, compiled_blocked, compiled_fields
from abc_env.agents.validation import check_real
from abc_env.scenarios.scenario import Scenario

__all__ = [
    "DISC_SIDES",
    "NEIGHBOURHOODS",
    "GeodesicField",
    "GeodesicSource",
    "disc_polygon",
    "geodesic_field",
]

DISC_SIDES = 16
"""A disc of :class:`GeodesicField`'s ``discs`` is the regular 16-gon inscribed in it."""


def disc_polygon(scenario: Scenario) -> np.ndarray:
    """(16, 2) the robot-radius disc of ``scenario`` as an inscribed 16-gon, centred at 0."""
    angles = 2.0 * np.pi * np.arange(DISC_SIDES) / DISC_SIDES
    return scenario.robot_radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)


def _points(name: str, points: Any, minimum: int) -> np.ndarray:
    """``points`` as an (m, 2) finite float64 array with m >= ``minimum``.

    Raises:
        ValueError: naming ``name`` and the shape or the values.
    """
    array = np.asarray(points, dtype=np.float64)
    if array.ndim != 2 or array.shape[1] != 2 or len(array) < minimum:
        raise ValueError(
            f"{name}: expected ({'m' if minimum else 'K'}, 2) points with at "
            f"least {minimum}, got shape {array.shape}"
        )
    if not np.isfinite(array).all():
        raise ValueError(f"{name}: non-finite coordinates {array.tolist()}")
    return array


_HALF_16 = [(1, 0), (0, 1), (1, 1), (1, -1), (2, 1), (1, 2), (2, -1), (1, -2)]
_HALF_32 = [*_HALF_16, (3, 1), (1, 3), (3, -1), (1, -3), (3, 2), (2, 3), (3, -2), (2, -3)]
NEIGHBOURHOODS: dict[int, np.ndarray] = {
    16: np.array(_HALF_16, dtype=np.int64),
    32: np.array(_HALF_32, dtype=np.int64),
}
"""Grid link offsets by neighbourhood size (half of them; links go both ways)."""


class GeodesicSource(Protocol):
    """What a :class:`~abc_env.agents.objective.heading.HeadingObjective` reads a field through.

    A :class:`GeodesicField`, or a view of one through other robot indices.
    """

    def for_robots(self, robots: np.ndarray, goals: np.ndarray, origins: np.ndarray) -> _Lookup:
        """See :meth:`GeodesicField.for_robots`."""
        ...


class GeodesicField:
    """Per-goal shortest-path distance fields of one scenario on a regular grid.

    Args:
        scenario: the map (obstacles, bounds, radius) and the goals.
        spacing: grid step, world units, > 0 (default 2).
        neighbours: links per node, a key of :data:`NEIGHBOURHOODS` (default 32).
        blocked_factor: cost multiplier of links into or inside blocked nodes, >= 1.
        goals: (m, 2) the goals to build fields for, world units (default: the
            scenario's); field k belongs to ``goals[k]``.
        discs: (K, 2) centres of robot-sized discs that block like obstacles (each the
            :func:`disc_polygon` around it; default none): the robots parked on their
            goals, for :mod:`abc_env.agents.planning.deadlock`'s escape fields.

    Attributes:
        residual_grids: (n, ny, nx) float64, ``F_i(node) - ||node - g_i||`` per goal.
        xs: (nx,) node x coordinates; ys: (ny,) node y coordinates, world units.
        solver: the solver that built the fields, always ``"compiled"``
            (:data:`agents.fields.dijkstra.compiled_fields`).
    """

    solver = "compiled"

    def __init__(
        self,
        scenario: Scenario,
        spacing: float = 2.0,
        neighbours: int = 32,
        blocked_factor: float = 4.0,
        *,
        goals: np.ndarray | None = None,
        discs: np.ndarray | None = None,
    ) -> None:
        if not isinstance(scenario, Scenario):
            raise ValueError(f"scenario: expected a Scenario, got {type(scenario).__name__}")
        goals = scenario.goals if goals is None else _points("goals", goals, minimum=1)
        discs = np.zeros((0, 2)) if discs is None else _points("discs", discs, minimum=0)
        if neighbours not in NEIGHBOURHOODS:
            raise ValueError(
                f"neighbours: expected one of {sorted(NEIGHBOURHOODS)}, got {neighbours!r}"
            )
        self.neighbours = int(neighbours)
        self.spacing = h = check_real("spacing", spacing, low=0.0, low_open=True)
        self.blocked_factor = check_real("blocked_factor", blocked_factor, low=1.0)
        self.goals = np.array(goals, dtype=np.float64)
        xmin, ymin, xmax, ymax = scenario.bounds
        nx = int(np.ceil((xmax - xmin) / h)) + 1
        ny = int(np.ceil((ymax - ymin) / h)) + 1
        self.xs = xmin + h * np.arange(nx)
        self.ys = ymin + h * np.arange(ny)
        self.shape = (ny, nx)
        gx, gy = np.meshgrid(self.xs, self.ys)  # (ny, nx)
        nodes = np.stack([gx.ravel(), gy.ravel()], axis=1)
        obstacles = (*scenario.obstacles, *(centre + disc_polygon(scenario) for centre in discs))
        self.blocked = self._blocked(scenario, obstacles, self.xs, self.ys)
        sources, source_distances, source_starts = self._sources(nodes)
        xmin, ymin = self.xs[0], self.ys[0]
        far = 10.0 * (self.xs[-1] - xmin + self.ys[-1] - ymin)  # walled-off nodes: finite
        self._solve(nodes, sources, source_distances, source_starts, far)

    def _links(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The grid's link offsets (rows, columns) and weights, both ways, world units."""
        half = NEIGHBOURHOODS[self.neighbours]
        offsets = np.concatenate([half, -half])
        weights = np.array([self.spacing * float(np.hypot(di, dj)) for di, dj in offsets])
        return offsets[:, 0].copy(), offsets[:, 1].copy(), weights

    def _solve(
        self,
        nodes: np.ndarray,
        sources: np.ndarray,
        source_distances: np.ndarray,
        source_starts: np.ndarray,
        far: float,
    ) -> None:
        """Every goal's field: ``residual_grids`` (see :meth:`_sources` for the sources)."""
        self.residual_grids = compiled_fields(
            self.blocked,
            *self._links(),
            self.blocked_factor,
            self.spacing,
            sources,
            source_distances,
            source_starts,
            self.goals,
            self.xs,
            self.ys,
            far,
        )
        self._flat = np.ascontiguousarray(self.residual_grids.ravel())

    @staticmethod
    def _blocked(
        scenario: Scenario, obstacles: tuple[np.ndarray, ...], xs: np.ndarray, ys: np.ndarray
    ) -> np.ndarray:
        """(ny, nx) bool: the nodes closer than the robot radius to an obstacle or a wall.

        Each polygon is tested (:data:`agents.fields.dijkstra.compiled_blocked`) on the
        nodes of its bounding box grown by the radius only: an escape field of
        :mod:`agents.planning.deadlock` has a polygon per parked robot.
        """
        a = scenario.robot_radius
        xmin, ymin, xmax, ymax = scenario.bounds
        x, y = np.meshgrid(xs, ys)  # (ny, nx)
        blocked = (x < xmin + a) | (x > xmax - a) | (y < ymin + a) | (y > ymax - a)
        if not obstacles:
            return blocked
        vertices = np.concatenate(obstacles).astype(np.float64)
        starts = np.cumsum([0, *(len(polygon) for polygon in obstacles)]).astype(np.int64)
        return compiled_blocked(blocked, xs, ys, vertices, starts, float(a))

    def _sources(self, nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each goal's first nodes and their exact distances, concatenated goal by goal.

        Goal k's super-source links to the free nodes within two spacings of it (or, if
        none, to the 4 nearest nodes), by their exact distance.

        Returns:
            ``(nodes, distances, starts)``: (S,) int64 flat node indices, (S,) float64
            distances (>= 1e-12: csgraph drops zero weights), (n + 1,) int64 where each
            goal's run starts (and the end).
        """
        free = ~self.blocked.ravel()
        ny, nx = self.shape
        h = self.spacing
        chosen, lengths, starts = [], [], [0]
        for goal in self.goals:
            # the nodes within two spacings lie in a 7 x 7 window of the grid
            i0 = int(np.clip(np.floor((goal[1] - self.ys[0]) / h) - 2, 0, max(ny - 6, 0)))
            j0 = int(np.clip(np.floor((goal[0] - self.xs[0]) / h) - 2, 0, max(nx - 6, 0)))
            rows, cols = np.meshgrid(
                np.arange(i0, min(i0 + 6, ny)), np.arange(j0, min(j0 + 6, nx)), indexing="ij"
            )
            window = (rows * nx + cols).ravel()
            distance = np.linalg.norm(nodes[window] - goal, axis=1)
            inside = (distance <= 2.0 * h) & free[window]
            if inside.any():
                near, near_distance = window[inside], distance[inside]
            else:
                distance = np.linalg.norm(nodes - goal, axis=1)
                near = np.argsort(distance)[:4]
                near_distance = distance[near]
            chosen.append(near)
            lengths.append(np.maximum(near_distance, 1e-12))
            starts.append(starts[-1] + near.size)
        return (
            np.concatenate(chosen).astype(np.int64),
            np.concatenate(lengths),
            np.array(starts, dtype=np.int64),
        )

    def distance(self, points: np.ndarray, robot: int) -> np.ndarray:
        """(m,) interpolated path length from (m, 2) ``points`` to robot ``robot``'s goal."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        lookup = self.for_robots(np.array([robot]), self.goals[[robot]], np.zeros((1, 2)))
        straight = np.linalg.norm(points - self.goals[robot], axis=1)
        return straight + lookup.residual(points[:, :1], points[:, 1:])[:, 0]

    def for_robots(self, robots: np.ndarray, goals: np.ndarray, origins: np.ndarray) -> _Lookup:
        """A residual reader for robots ``robots`` ((D,)) moving from ``origins`` ((D, 2)).

        Raises:
            ValueError: if ``goals`` ((D, 2)) are not these robots' goals in this field.
        """
        robots = np.asarray(robots, dtype=np.int64)
        if robots.size and (robots.min() < 0 or robots.max() >= len(self.goals)):
            raise ValueError(f"robots: indices must be in [0, {len(self.goals)}), got {robots}")
        gap = np.abs(self.goals[robots] - goals)  # as np.allclose(atol=1e-9), ~10x cheaper
        if not gap.max(initial=0.0) <= 1e-9:
            raise ValueError("goals: the view's goals differ from this field's scenario goals")
        return self._lookup(robots, np.asarray(origins, dtype=np.float64))

    def _lookup(self, robots: np.ndarray, origins: np.ndarray) -> Any:
        """:meth:`for_robots`' reader, its arguments checked."""
        return _Lookup(self, robots, origins)

    def frame(self, origins: np.ndarray) -> tuple[float, np.ndarray, np.ndarray, float, float]:
        """A reader's grid frame: ``(1 / spacing, base_x, base_y, top_x, top_y)``.

        ``base``: the (D,) ``origins`` ((D, 2), world units) in grid units; ``top``: the
        largest grid coordinate a read is clipped to (the cell index stays <= n - 2).
        """
        ny, nx = self.shape
        h = self.spacing
        base_x = (origins[:, 0] - self.xs[0]) / h
        base_y = (origins[:, 1] - self.ys[0]) / h
        return 1.0 / h, base_x, base_y, nx - 1 - 1e-9, ny - 1 - 1e-9


class _Lookup:
    """Bilinear reads of the residual fields for displacements from fixed origins."""

    def __init__(self, field: GeodesicField, robots: np.ndarray, origins: np.ndarray) -> None:
        ny, nx = field.shape
        self._flat = field._flat
        self._nx = nx
        self._scale, self._base_x, self._base_y, self._top_x, self._top_y = field.frame(origins)
        self._offset = robots * (ny * nx)

    def compiled_read(self) -> tuple[Any, ...]:
        """``compiled_bilinear``'s arguments before ``dx, dy, out``."""
        return (
            self._flat,
            self._nx,
            self._scale,
            self._base_x,
            self._base_y,
            self._offset,
            self._top_x,
            self._top_y,
        )

    def residual(self, dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
        """(P, D) residual at ``origins + (dx, dy)`` ((P, D) each, world units).

        The bilinear read of :data:`agents.fields.dijkstra.compiled_bilinear`.
        """
        out = np.empty(np.shape(dx))
        return compiled_bilinear(
            self._flat,
            self._nx,
            self._scale,
            self._base_x,
            self._base_y,
            self._offset,
            self._top_x,
            self._top_y,
            dx,
            dy,
            out,
        )


@lru_cache(maxsize=8)
def _cached(scenario: Scenario, spacing: float) -> GeodesicField:
    return GeodesicField(scenario, spacing=spacing)


def geodesic_field(scenario: Scenario, spacing: float = 2.0) -> GeodesicField:
    """The :class:`GeodesicField` of ``scenario``, built once and cached (8 maps)."""
    return _cached(scenario, float(spacing))
