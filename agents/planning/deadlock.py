"""Deadlock detection and escape for the decomposed planner (beyond the paper).

The one-step objective (:class:`agents.objective.HeadingObjective`) has local minima that
the geodesic goal term does not remove, because the distance fields know the obstacles
only (:mod:`abc_env.agents.fields.geodesic`):

* a narrow passage, e.g. between an obstacle and a robot parked on its goal, that the
  field routes through: the obstacle term ``C_obs / d_obs`` of squeezing through costs
  more than one step of progress, so the robot steps back and forth in front of it;
* a passage that a parked robot closes: the field leads into it and no feasible move
  makes progress.

[recon, beyond the paper; docs/model.md, "Reconstruction choices"] A robot is *stuck*
when its best geodesic distance to its goal has not dropped by ``deadlock_tolerance``
for ``deadlock_patience`` steps; it then *escapes* for ``deadlock_hold`` steps: its
group's obstacle weight is multiplied by ``deadlock_obstacle_scale`` (the hard
feasibility constraints stay, so no contact is allowed), and its goal term reads a
distance field of its own goal built with every parked robot as an obstacle (a disc of
radius a, so the field avoids passages that parked robots close), settled only as far
as it is read (:class:`LazyGoalField`, with numba). Used by
:func:`~abc_env.agents.planning.decomposition.decomposed_headings` only: the paper's
planner never sees it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from abc_env.agents.fields.dijkstra import GoalRun, compiled_fields
from abc_env.agents.fields.geodesic import GeodesicField
from abc_env.agents.objective.heading import HeadingObjective
from abc_env.agents.validation import check_int, check_real
from abc_env.scenarios.scenario import Scenario

__all__ = ["DeadlockConfig", "DeadlockMonitor", "EscapeField", "LazyGoalField", "parked_field"]


@dataclass(frozen=True)
class DeadlockConfig:
    """When a robot counts as stuck and how it escapes [recon, beyond the paper].

    Attributes:
        deadlock_patience: steps without progress before a robot is stuck, >= 1
            (default 8); 0 turns the rule off.
        deadlock_tolerance: the drop of the best geodesic distance that counts as
            progress, world units, >= 0 (default 1).
        deadlock_hold: steps a stuck robot keeps escaping, >= 1 (default 12: about the
            steps a squeeze through a narrow passage takes at speed 12).
        deadlock_obstacle_scale: factor on ``c_obs`` in the group of an escaping robot,
            in [0, 1] (default 0.05: the obstacle term no longer outweighs a step of
            progress in a passage a few units wide).
        deadlock_replan: build the escaping robot's own field with the parked robots as
            obstacles (default True).

    Raises:
        ValueError: naming the field and value.
    """

    deadlock_patience: int = 8
    deadlock_tolerance: float = 1.0
    deadlock_hold: int = 12
    deadlock_obstacle_scale: float = 0.05
    deadlock_replan: bool = True

    def __post_init__(self) -> None:
        check = {
            "deadlock_patience": check_int("deadlock_patience", self.deadlock_patience, minimum=0),
            "deadlock_tolerance": check_real(
                "deadlock_tolerance", self.deadlock_tolerance, low=0.0
            ),
            "deadlock_hold": check_int("deadlock_hold", self.deadlock_hold, minimum=1),
            "deadlock_obstacle_scale": check_real(
                "deadlock_obstacle_scale", self.deadlock_obstacle_scale, low=0.0, high=1.0
            ),
        }
        if not isinstance(self.deadlock_replan, bool | np.bool_):
            raise ValueError(
                f"deadlock_replan: expected True or False, got {self.deadlock_replan!r}"
            )
        check["deadlock_replan"] = bool(self.deadlock_replan)
        for name, value in check.items():
            object.__setattr__(self, name, value)


class EscapeField:
    """A geodesic field whose reads for some robots come from their own fields.

    Args:
        base: the scenario's :class:`~abc_env.agents.fields.geodesic.GeodesicField`.
        own: robot index -> a one-goal field of that robot's goal.
    """

    def __init__(self, base: Any, own: dict[int, GeodesicField]) -> None:
        self.base, self._own = base, own

    def for_robots(self, robots: np.ndarray, goals: np.ndarray, origins: np.ndarray) -> Any:
        """As :meth:`GeodesicField.for_robots`, robots with their own field read it."""
        base = self.base.for_robots(robots, goals, origins)
        columns = [
            (k, int(r)) for k, r in enumerate(np.asarray(robots).tolist()) if int(r) in self._own
        ]
        if not columns:
            return base
        own = [
            (
                k,
                self._own[r].for_robots(
                    np.zeros(1, np.int64), goals[k : k + 1], origins[k : k + 1]
                ),
            )
            for k, r in columns
        ]
        return _MixedLookup(base, own)


class _MixedLookup:
    """Residual reads: the base lookup's, with some columns from other lookups."""

    def __init__(self, base: Any, own: list[tuple[int, Any]]) -> None:
        self._base, self._own = base, own

    def residual(self, dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
        out = self._base.residual(dx, dy)
        for k, lookup in self._own:
            out[:, k] = lookup.residual(dx[:, k : k + 1], dy[:, k : k + 1])[:, 0]
        return out


class LazyGoalField(GeodesicField):
    """A one-goal :class:`~abc_env.agents.fields.geodesic.GeodesicField`, settled as read.

    The same grid, blocked nodes and sources as the eager field, and the same Dijkstra
    (:class:`abc_env.agents.fields.dijkstra.GoalRun`, numba), run only until the nodes of the cells
    read so far are settled: an escaping robot reads its own field near its path, and a
    settled node's distance is final, so every read is the read of the eager field
    (tests compare them). ``residual_grids`` completes the run.
    """

    def _solve(
        self,
        nodes: np.ndarray,
        sources: np.ndarray,
        source_distances: np.ndarray,
        source_starts: np.ndarray,
        far: float,
    ) -> None:
        if self.solver != "compiled" or len(self.goals) != 1:
            raise ValueError("LazyGoalField: needs the compiled solver and exactly one goal")
        self.run = GoalRun(
            self.blocked,
            *self._links(),
            self.blocked_factor,
            self.spacing,
            sources,
            source_distances,
            self.goals[0],
            self.xs,
            self.ys,
            far,
        )

    def __getattr__(self, name: str) -> Any:
        # The eager field's grids, on first use: the run completed.
        if name in ("residual_grids", "_flat"):
            self.residual_grids = self.run.grid()[None]
            self._flat = np.ascontiguousarray(self.residual_grids.ravel())
            return getattr(self, name)
        raise AttributeError(name)

    def _lookup(self, robots: np.ndarray, origins: np.ndarray) -> Any:
        return _LazyLookup(self, origins)


class _LazyLookup:
    """The bilinear reads of a :class:`~abc_env.agents.fields.geodesic.GeodesicField`, lazily."""

    def __init__(self, field: LazyGoalField, origins: np.ndarray) -> None:
        self._run, self._frame = field.run, field.frame(origins)

    def residual(self, dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
        """(P, D) residual at ``origins + (dx, dy)`` ((P, D) each, world units)."""
        return self._run.read(*self._frame, dx, dy)


def parked_field(scenario: Scenario, robot: int, parked: np.ndarray, spacing: float) -> Any:
    """The distance field of ``robot``'s goal with the ``parked`` (m, 2) robots as obstacles.

    One goal's field on the scenario's grid, the parked robots blocking as robot-sized
    16-gons (:func:`abc_env.agents.fields.geodesic.disc_polygon`), each polygon tested on its own
    window of the grid. With numba it is a :class:`LazyGoalField`, settled as far as
    it is read; without, the whole field.
    """
    goal = scenario.goals[robot : robot + 1]
    kind = LazyGoalField if compiled_fields is not None else GeodesicField
    return kind(scenario, spacing=spacing, goals=goal, discs=parked.reshape(-1, 2))


class DeadlockMonitor:
    """Per-episode progress record of every robot; says who escapes this step.

    Args:
        config: the rule's settings.
        spacing: grid step of the escape fields, world units.
    """

    def __init__(self, config: DeadlockConfig, spacing: float) -> None:
        self.config, self.spacing = config, spacing
        self._best: dict[int, float] = {}
        self._since: dict[int, int] = {}
        self._until: dict[int, int] = {}
        self._own: dict[int, GeodesicField] = {}
        self.step = 0
        self.stuck_events = 0

    def update(self, objective: HeadingObjective, field: Any) -> tuple[np.ndarray, Any]:
        """Record this step's distances; return who escapes and the field to read.

        Args:
            objective: this step's full objective (robots ``objective.moving``).
            field: the scenario's geodesic field (or None: Euclidean goal distance).

        Returns:
            ``(escaping, field)``: (D,) bool per moving robot, and ``field`` with the
            escaping robots' own fields (an :class:`EscapeField`) when any were built.
        """
        self.step += 1
        escaping = np.zeros(objective.dim, dtype=bool)
        if self.config.deadlock_patience == 0:
            return escaping, field
        robots = objective.moving.tolist()
        present = {r: f for r, f in self._own.items() if r in set(robots)}
        if field is not None and present:
            field = EscapeField(field, present)
        distance = self._distances(objective, field)
        view = objective.view
        for k, robot in enumerate(robots):
            if distance[k] < self._best.get(robot, np.inf) - self.config.deadlock_tolerance:
                self._best[robot], self._since[robot] = float(distance[k]), self.step
            elif self.step - self._since[robot] >= self.config.deadlock_patience:
                if self._until.get(robot, 0) <= self.step:
                    self.stuck_events += 1
                    if self.config.deadlock_replan and field is not None:
                        parked = view.positions[view.arrived]
                        self._own[robot] = parked_field(view.scenario, robot, parked, self.spacing)
                        self._best[robot] = np.inf  # progress is read on the new field
                self._until[robot] = self.step + self.config.deadlock_hold
                self._since[robot] = self.step  # patience again before the next escape
            escaping[k] = self._until.get(robot, 0) > self.step
        present = {r: f for r, f in self._own.items() if r in set(robots)}
        if field is not None and present:
            field = EscapeField(getattr(field, "base", field), present)
        return escaping, field

    @staticmethod
    def _distances(objective: HeadingObjective, field: Any) -> np.ndarray:
        """(D,) each moving robot's goal distance now: geodesic, or straight without a field."""
        straight = np.linalg.norm(objective.goals - objective.starts, axis=1)
        if field is None:
            return straight
        lookup = field.for_robots(objective.moving, objective.goals, objective.starts)
        zeros = np.zeros((1, objective.dim))
        return straight + lookup.residual(zeros, zeros.copy())[0]
