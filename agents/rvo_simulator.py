"""One RVO2 simulator per episode, kept in step with the env (the ORCA agent's engine).

:class:`EpisodeSimulator` holds one ``pyrvo.RVOSimulator`` for a whole episode:

- at construction (the policy's ``reset``) the scenario's obstacles and the four walls are
  added as counter-clockwise polygons and RVO2's obstacle tree is built once
  (``process_obstacles``); every robot becomes RVO2 agent ``i``;
- every step the moving robots' positions, velocities (the env's, measured by the policy),
  preferred velocities and maximum speeds are written into their agents, one ``do_step``
  gives their new velocities, and RVO2's own integration of the positions is overwritten
  on the next step (the env's physics stays the truth);
- a robot that parks on its goal becomes a static octagon circumscribing its disc (an RVO2
  agent would expect it to take half of every avoidance), appended to the obstacles; the
  tree is built again only on the steps where some robot parked. Its agent is moved far
  outside the world with maximum speed 0 and no neighbours, so no moving agent sees it
  (RVO2 cannot remove an agent).

Equivalence to a simulator built afresh for the same state (the moving robots as agents,
the same polygons in the same order, see :attr:`EpisodeSimulator.polygons`): RVO2 keeps no
state between steps that enters ``computeNewVelocity`` other than what is written here
(position, velocity, preferred velocity, maximum speed; neighbours and ORCA lines are
recomputed each step). What it does keep is the order of its agent k-d tree, which is
re-sorted in place every step; the neighbour query is exact and its result is sorted by
distance, so the neighbours, hence the ORCA lines and the new velocities, are the same
unless two neighbours are at exactly the same single-precision distance
(tests/test_orca_simulator.py checks equality step by step).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pyrvo

from abc_env import geometry
from abc_env.scenario import Scenario

__all__ = ["AgentSettings", "EpisodeSimulator", "obstacle_polygons", "octagon"]

WALL_THICKNESS = 50.0
"""World units; the walls are boxes this thick around the world (as in the env's physics)."""


@dataclass(frozen=True)
class AgentSettings:
    """RVO2's per-agent settings shared by every robot.

    Attributes:
        neighbour_distance: robots farther than this are not considered, world units.
        max_neighbours: robots considered per robot.
        time_horizon: seconds ahead within which robots avoid each other.
        obstacle_time_horizon: seconds ahead within which robots avoid obstacles.
        radius: the disc RVO2 keeps clear, world units (robot radius plus a margin).
    """

    neighbour_distance: float
    max_neighbours: int
    time_horizon: float
    obstacle_time_horizon: float
    radius: float

    def add_agent(self, simulator: Any, position: np.ndarray, max_speed: float) -> int:
        """Add one agent at rest at ``position`` ((2,) world units); return its id."""
        return simulator.add_agent(
            (float(position[0]), float(position[1])), self.neighbour_distance,
            self.max_neighbours, self.time_horizon, self.obstacle_time_horizon, self.radius,
            float(max_speed), (0.0, 0.0),
        )  # fmt: skip


class EpisodeSimulator:
    """One ``pyrvo.RVOSimulator`` holding one episode of ``scenario``.

    Args:
        scenario: the scenario being played (obstacles, bounds, starts, speeds).
        settings: RVO2's agent settings.

    Attributes:
        polygons: every polygon given to RVO2 so far, in the order given (obstacles,
            walls, then parked robots' octagons in parking order), (k, 2) float64 each,
            counter-clockwise.
        parked: (n,) bool, robots whose octagon is among :attr:`polygons`.
    """

    def __init__(self, scenario: Scenario, settings: AgentSettings) -> None:
        self.settings = settings
        self.radius = float(scenario.robot_radius)
        self.polygons = obstacle_polygons(scenario.obstacles, scenario.bounds)
        self._simulator = pyrvo.RVOSimulator()
        self._simulator.set_time_step(1.0)
        for polygon in self.polygons:
            self._add_polygon(polygon)
        self._simulator.process_obstacles()
        for start, speed in zip(scenario.starts, scenario.speeds, strict=True):
            settings.add_agent(self._simulator, start, float(speed))
        self.parked = np.zeros(scenario.n_robots, dtype=bool)
        xmin, ymin, xmax, ymax = scenario.bounds
        # Far enough that no moving agent's neighbour query (neighbour_distance) reaches.
        self._away = np.array([xmin, ymin]) - 10.0 * (
            settings.neighbour_distance + np.hypot(xmax - xmin, ymax - ymin)
        )

    @property
    def n_robots(self) -> int:
        """Number of robots n (one RVO2 agent each)."""
        return len(self.parked)

    def park(self, robots: np.ndarray, goals: np.ndarray) -> None:
        """Turn ``robots`` ((k,) int, not yet parked) into octagons at ``goals`` ((k, 2)).

        Rebuilds RVO2's obstacle tree once if ``robots`` is not empty.
        """
        robots = np.asarray(robots, dtype=np.intp)
        if robots.size == 0:
            return
        for i, goal in zip(robots.tolist(), np.asarray(goals), strict=True):
            polygon = octagon(goal, self.radius)
            self.polygons.append(polygon)
            self._add_polygon(polygon)
            self._simulator.set_agent_position(i, (float(self._away[0]), float(self._away[1])))
            self._simulator.set_agent_velocity(i, (0.0, 0.0))
            self._simulator.set_agent_pref_velocity(i, (0.0, 0.0))
            self._simulator.set_agent_max_speed(i, 0.0)
            self._simulator.set_agent_max_neighbors(i, 0)
            self.parked[i] = True
        self._simulator.process_obstacles()

    def new_velocities(
        self,
        moving: np.ndarray,
        positions: np.ndarray,
        velocities: np.ndarray,
        preferred: np.ndarray,
        max_speeds: np.ndarray,
        dt: float,
    ) -> np.ndarray:
        """RVO2's new velocity of every moving robot after one ``do_step``.

        Args:
            moving: (D,) int indices of the moving (not parked) robots.
            positions: (D, 2) their positions, world units.
            velocities: (D, 2) their velocities over the last step, world units per second.
            preferred: (D, 2) their preferred velocities, world units per second.
            max_speeds: (D,) their speed limits this step, world units per second.
            dt: the step, seconds (RVO2's time step).

        Returns:
            (D, 2) float64 new velocities, world units per second.
        """
        if self.parked[moving].any():
            raise ValueError("moving: contains parked robots")
        simulator = self._simulator
        simulator.set_time_step(float(dt))
        rows = zip(moving.tolist(), positions.tolist(), velocities.tolist(),
                   preferred.tolist(), max_speeds.tolist(), strict=True)  # fmt: skip
        for i, position, velocity, wish, limit in rows:
            simulator.set_agent_position(i, tuple(position))
            simulator.set_agent_velocity(i, tuple(velocity))
            simulator.set_agent_pref_velocity(i, tuple(wish))
            simulator.set_agent_max_speed(i, limit)
        simulator.do_step()
        new = np.zeros((len(moving), 2))
        for row, i in enumerate(moving.tolist()):
            velocity = simulator.get_agent_velocity(i)
            new[row] = (velocity.x, velocity.y)
        return new

    def _add_polygon(self, polygon: np.ndarray) -> None:
        self._simulator.add_obstacle([(float(x), float(y)) for x, y in polygon])


def octagon(centre: np.ndarray, radius: float) -> np.ndarray:
    """(8, 2) counter-clockwise octagon circumscribing the disc of ``radius`` at ``centre``."""
    angles = np.pi / 8 + np.arange(8) * np.pi / 4
    outer = radius / np.cos(np.pi / 8)
    return np.asarray(centre, dtype=np.float64) + outer * np.stack(
        [np.cos(angles), np.sin(angles)], axis=1
    )


def obstacle_polygons(
    obstacles: tuple[np.ndarray, ...], bounds: tuple[float, float, float, float]
) -> list[np.ndarray]:
    """The obstacles (made counter-clockwise) and the four wall boxes, (k, 2) float64 each."""
    polygons = []
    for polygon in obstacles:
        vertices = np.asarray(polygon, dtype=np.float64)
        polygons.append(vertices if geometry.signed_area(vertices) > 0 else vertices[::-1])
    xmin, ymin, xmax, ymax = bounds
    t = WALL_THICKNESS
    walls = ((xmin - t, ymin - t, xmax + t, ymin), (xmin - t, ymax, xmax + t, ymax + t),
             (xmin - t, ymin, xmin, ymax), (xmax, ymin, xmax + t, ymax))  # fmt: skip
    for x0, y0, x1, y1 in walls:
        polygons.append(np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1)]))
    return polygons
