"""RVO2 simulators kept across steps, in step with the env (the ORCA agent's engine).

:class:`EpisodeSimulator` keeps one ``pyrvo.RVOSimulator`` from one change of the obstacle
set to the next, instead of building one every step:

- at construction (the policy's ``reset``) the scenario's obstacles and the four walls are
  added as counter-clockwise polygons, RVO2's obstacle tree is built (``process_obstacles``)
  and every robot becomes an RVO2 agent;
- every step the moving robots' positions, velocities (the env's, measured by the policy),
  preferred velocities and maximum speeds are written into their agents, one ``do_step``
  gives their new velocities, and RVO2's own integration of the positions is overwritten
  on the next step (the env's physics stays the truth);
- a robot that parks on its goal becomes a static octagon circumscribing its disc (an RVO2
  agent would expect it to take half of every avoidance). RVO2 cannot take an obstacle
  once its tree is built (``processObstacles`` splits edges in place and appends the
  pieces to the obstacle list, and RVO2 documents obstacles added afterwards as not
  accounted for), nor remove an agent, so on a step where robots parked the simulator is
  built again: obstacles, walls, every parked robot's octagon in index order, one agent
  per moving robot. Those are the only steps that pay for RVO2's obstacle tree
  (quadratic in the number of obstacle edges, ~0.37 s for 2327 vertices here).

Equivalence to a simulator built afresh for the same state (what the agent did before:
the moving robots as agents in index order, the same polygons in the same order, see
:attr:`EpisodeSimulator.polygons`): RVO2 keeps no state between steps that enters
``computeNewVelocity`` other than what is written here (position, velocity, preferred
velocity, maximum speed; neighbours and ORCA lines are recomputed every step). What it
does keep is the order of its agent k-d tree, re-sorted in place every step; the neighbour
query is exact and its result sorted by distance, so the neighbours, hence the ORCA lines
and the new velocities, are the same unless two neighbours are at exactly the same
single-precision distance (tests/planning/test_orca_simulator.py checks equality step by step).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pyrvo

from abc_env.scenarios.scenario import Scenario
from abc_env.world import geometry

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
            (float(position[0]), float(position[1])),
            self.neighbour_distance,
            self.max_neighbours,
            self.time_horizon,
            self.obstacle_time_horizon,
            self.radius,
            float(max_speed),
            (0.0, 0.0),
        )


class EpisodeSimulator:
    """The RVO2 simulator of one episode of ``scenario``, rebuilt when robots park.

    Args:
        scenario: the scenario being played (obstacles, bounds, starts, goals, speeds).
        settings: RVO2's agent settings.

    Attributes:
        parked: (n,) bool, robots whose octagon is among :attr:`polygons`.
        builds: simulators built so far this episode (1 + steps on which robots parked).
    """

    def __init__(self, scenario: Scenario, settings: AgentSettings) -> None:
        self.settings = settings
        self.radius = float(scenario.robot_radius)
        self._static = obstacle_polygons(scenario.obstacles, scenario.bounds)
        self._goals = np.array(scenario.goals, dtype=np.float64)
        self._speeds = np.array(scenario.speeds, dtype=np.float64)
        self.parked = np.zeros(scenario.n_robots, dtype=bool)
        self.builds = 0
        self._build(np.array(scenario.starts, dtype=np.float64))

    @property
    def n_robots(self) -> int:
        """Number of robots n."""
        return len(self.parked)

    @property
    def polygons(self) -> list[np.ndarray]:
        """Every polygon RVO2 avoids, in the order given, counter-clockwise.

        Obstacles, walls, then the parked robots' octagons in index order; (k, 2) float64.
        """
        parked = np.flatnonzero(self.parked).tolist()
        return [*self._static, *(octagon(self._goals[i], self.radius) for i in parked)]

    def park(self, robots: np.ndarray, positions: np.ndarray) -> None:
        """Turn ``robots`` ((k,) int, not yet parked) into octagons on their goals.

        Builds the simulator again (once) if ``robots`` is not empty; ``positions``
        ((n, 2) world units) are every robot's current positions.
        """
        robots = np.asarray(robots, dtype=np.intp)
        if robots.size == 0:
            return
        if self.parked[robots].any():
            raise ValueError(f"robots: {robots[self.parked[robots]].tolist()} already parked")
        self.parked[robots] = True
        self._build(positions)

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
            moving: (D,) int indices of the moving robots: every robot not parked.
            positions: (D, 2) their positions, world units.
            velocities: (D, 2) their velocities over the last step, world units per second.
            preferred: (D, 2) their preferred velocities, world units per second.
            max_speeds: (D,) their speed limits this step, world units per second.
            dt: the step, seconds (RVO2's time step).

        Returns:
            (D, 2) float64 new velocities, world units per second.
        """
        if not np.array_equal(moving, self._agents):
            raise ValueError("moving: must be exactly the robots not parked, ascending")
        simulator = self._simulator
        simulator.set_time_step(float(dt))
        rows = zip(
            positions.tolist(),
            velocities.tolist(),
            preferred.tolist(),
            max_speeds.tolist(),
            strict=True,
        )
        for agent, (position, velocity, wish, limit) in enumerate(rows):
            simulator.set_agent_position(agent, tuple(position))
            simulator.set_agent_velocity(agent, tuple(velocity))
            simulator.set_agent_pref_velocity(agent, tuple(wish))
            simulator.set_agent_max_speed(agent, limit)
        simulator.do_step()
        new = np.zeros((len(moving), 2))
        for agent in range(len(moving)):
            velocity = simulator.get_agent_velocity(agent)
            new[agent] = (velocity.x, velocity.y)
        return new

    def _build(self, positions: np.ndarray) -> None:
        """A fresh simulator: every polygon, one agent per moving robot (at rest)."""
        simulator = pyrvo.RVOSimulator()
        simulator.set_time_step(1.0)
        for polygon in self.polygons:
            simulator.add_obstacle([(float(x), float(y)) for x, y in polygon])
        simulator.process_obstacles()
        self._agents = np.flatnonzero(~self.parked)
        for i in self._agents.tolist():
            self.settings.add_agent(simulator, positions[i], self._speeds[i])
        self._simulator = simulator
        self.builds += 1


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
    walls = (
        (xmin - t, ymin - t, xmax + t, ymin),
        (xmin - t, ymax, xmax + t, ymax + t),
        (xmin - t, ymin, xmin, ymax),
        (xmax, ymin, xmax + t, ymax),
    )
    for x0, y0, x1, y1 in walls:
        polygons.append(np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1)]))
    return polygons
