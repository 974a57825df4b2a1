"""WorldView: the frozen snapshot of the world that planners read each step."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from abc_env.scenarios.scenario import Scenario

__all__ = ["WorldView"]


@dataclass(frozen=True, eq=False)
class WorldView:
    """What a centralized planner sees at one step (all arrays read-only copies).

    Attributes:
        positions: (n, 2) float64, every robot's position, world units.
        goals: (n, 2) float64, every robot's goal, world units.
        arrived: (n,) bool, robots parked on their goals (static discs to avoid).
        radius: robot radius a, world units.
        speeds: (n,) float64, world units per second; one step is ``dt`` = 1 s.
        obstacles: tuple of (k, 2) float64 polygons, world units.
        bounds: (xmin, ymin, xmax, ymax) of the world, world units.
        step: steps taken since reset.
        agents: the n agent names, ``robot_0 .. robot_{n-1}``, index-aligned with arrays.
        scenario: the scenario being played (for planners that precompute per map).
        dt: the step duration, seconds.
    """

    positions: np.ndarray
    goals: np.ndarray
    arrived: np.ndarray
    radius: float
    speeds: np.ndarray
    obstacles: tuple[np.ndarray, ...]
    bounds: tuple[float, float, float, float]
    step: int
    agents: tuple[str, ...]
    scenario: Scenario
    dt: float = 1.0

    @classmethod
    def of_scenario(
        cls,
        scenario: Scenario,
        positions: np.ndarray,
        arrived: np.ndarray,
        *,
        step: int = 0,
        agents: tuple[str, ...] | None = None,
        dt: float = 1.0,
    ) -> WorldView:
        """The view of ``scenario`` with its robots at ``positions`` ((n, 2)), ``arrived`` ((n,)).

        Goals, radius, speeds, obstacles and bounds are the scenario's; ``agents``
        defaults to ``robot_0 .. robot_{n-1}``. The arrays are taken as given (the caller
        passes read-only copies).
        """
        if agents is None:
            agents = tuple(f"robot_{i}" for i in range(scenario.n_robots))
        return cls(
            positions=positions,
            goals=scenario.goals,
            arrived=arrived,
            radius=scenario.robot_radius,
            speeds=scenario.speeds,
            obstacles=scenario.obstacles,
            bounds=scenario.bounds,
            step=step,
            agents=agents,
            scenario=scenario,
            dt=dt,
        )

    @property
    def n_robots(self) -> int:
        """Number of robots n, arrived ones included."""
        return len(self.positions)

    @property
    def moving(self) -> np.ndarray:
        """(D,) int64 indices of the robots still moving, ascending."""
        return np.flatnonzero(~self.arrived)

    @property
    def step_lengths(self) -> np.ndarray:
        """(n,) float64: how far each robot moves this step, ``min(v dt, |g - p|)``."""
        remaining = np.linalg.norm(self.goals - self.positions, axis=1)
        return np.minimum(self.speeds * self.dt, remaining)
