"""ORCA (optimal reciprocal collision avoidance, RVO2) as an agent: the rival at swarm scale.

Beyond the paper: van den Berg, Guy, Lin, Manocha, "Reciprocal n-body collision avoidance",
ISRR 2009, through ``pyrvo`` (Python bindings of the RVO2 library; ``pip install
'abc_env[orca]'``). Every step a fresh ``pyrvo.RVOSimulator`` is built from the
:class:`~abc_env.world_view.WorldView` (the env's physics stays the truth; RVO2 never
integrates a position that the env uses):

- every moving robot is an RVO2 agent at its position, with its velocity over the last
  step (the displacement between the last two views / dt), its own maximum speed, radius
  ``a + radius_margin`` and a preferred velocity toward its goal of length
  ``min(v, distance / dt)`` (so the last step stops on the goal);
- every obstacle is an RVO2 polygon in counter-clockwise order (RVO2 handles concave
  polygons itself: each vertex carries its own convexity); the world's walls are four
  boxes around it; a robot parked on its goal is a static octagon circumscribing its disc
  (RVO2 agents would expect it to take half of every avoidance);
- one ``do_step`` gives every robot its new velocity.

**Preferred velocity** (``preferred_velocity``): ``"euclidean"`` heads straight at the
goal; ``"geodesic"`` (default) heads down the geodesic distance field of
:mod:`abc_env.agents.geodesic` (the direction of steepest descent of the shortest
obstacle-free path length, by central differences one grid spacing wide). ORCA is a
local method: in front of a concave obstacle the straight preference pushes the robot
into the pocket, where ORCA's obstacle constraints hold it at rest (a deadlock, see
tests/test_orca.py); the geodesic preference leads around it. Within two grid spacings of
the goal, or where the field is flat, the geodesic preference falls back to the straight
one **[recon]**.

**Action modes.** :class:`ORCAPolicy` (``orca``) acts in the env's ``"velocity"`` mode:
heading = the direction of RVO2's new velocity, speed fraction = its length / v.
:class:`ORCAHeadingPolicy` (``orca-heading``) acts in the paper's heading mode: it steers
along the new velocity's direction at full speed (a robot whose new velocity is zero
heads at its preferred direction), so it keeps ORCA's directions but not its speeds.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pyrvo

from abc_env import geometry
from abc_env.agents.checks import check_int, check_real
from abc_env.agents.geodesic import GeodesicField, geodesic_field
from abc_env.scenario import Scenario
from abc_env.world_view import WorldView

__all__ = ["PREFERRED_VELOCITIES", "ORCAHeadingPolicy", "ORCAPolicy"]

PREFERRED_VELOCITIES: tuple[str, ...] = ("euclidean", "geodesic")
"""Sources of every robot's preferred velocity."""

_WALL_THICKNESS = 50.0  # world units; the walls are boxes this thick around the world
_STILL = 1e-9  # world units per second: a new velocity shorter than this is no direction


class ORCAPolicy:
    """Every robot's next velocity from RVO2's ORCA, sent in the ``"velocity"`` action mode.

    Args:
        time_horizon: seconds ahead within which robots avoid each other, > 0.
        obstacle_time_horizon: seconds ahead within which robots avoid obstacles, > 0.
        neighbour_distance: robots farther than this are not considered, world units, > 0.
        max_neighbours: robots considered per robot, >= 1.
        preferred_velocity: ``"geodesic"`` (default) or ``"euclidean"`` (see the module).
        radius_margin: added to the robot radius in RVO2, world units, >= 0 (absorbs
            RVO2's single-precision arithmetic; **[recon]**).
        field_spacing: grid step of the geodesic field, world units, > 0.

    Attributes:
        action_mode: ``"velocity"`` (read by the evaluator when it builds the env).
        last_evaluations: always 0 (no objective is minimized).
        last_velocities: (n, 2) float64 RVO2's new velocity per robot (0 for parked
            robots), world units per second, from the last :meth:`act`.
    """

    action_mode = "velocity"

    def __init__(
        self,
        time_horizon: float = 5.0,
        obstacle_time_horizon: float = 2.0,
        neighbour_distance: float = 100.0,
        max_neighbours: int = 10,
        preferred_velocity: str = "geodesic",
        radius_margin: float = 0.5,
        field_spacing: float = 2.0,
    ) -> None:
        self.time_horizon = check_real("time_horizon", time_horizon, low=0.0, low_open=True)
        self.obstacle_time_horizon = check_real(
            "obstacle_time_horizon", obstacle_time_horizon, low=0.0, low_open=True
        )
        self.neighbour_distance = check_real(
            "neighbour_distance", neighbour_distance, low=0.0, low_open=True
        )
        self.max_neighbours = check_int("max_neighbours", max_neighbours, minimum=1)
        if preferred_velocity not in PREFERRED_VELOCITIES:
            raise ValueError(
                f"preferred_velocity: expected one of {list(PREFERRED_VELOCITIES)}, "
                f"got {preferred_velocity!r}"
            )
        self.preferred_velocity = preferred_velocity
        self.radius_margin = check_real("radius_margin", radius_margin, low=0.0)
        self.field_spacing = check_real("field_spacing", field_spacing, low=0.0, low_open=True)
        self.last_evaluations = 0
        self.last_velocities = np.zeros((0, 2))
        self._field: GeodesicField | None = None
        self._previous: np.ndarray | None = None

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(time_horizon={self.time_horizon}, "
            f"obstacle_time_horizon={self.obstacle_time_horizon}, "
            f"neighbour_distance={self.neighbour_distance}, "
            f"max_neighbours={self.max_neighbours}, "
            f"preferred_velocity={self.preferred_velocity!r})"
        )

    def reset(self, scenario: Scenario, seed: int | None) -> None:
        """Start an episode; builds (or takes from the cache) the geodesic field.

        ORCA is deterministic: ``seed`` is accepted and unused.
        """
        if not isinstance(scenario, Scenario):
            raise ValueError(f"scenario: expected a Scenario, got {type(scenario).__name__}")
        self._field = None
        if self.preferred_velocity == "geodesic":
            self._field = geodesic_field(scenario, self.field_spacing)
        self._previous = None

    def act(self, observations: dict[str, np.ndarray], view: WorldView) -> dict[str, np.ndarray]:
        """Return ``{agent: array([theta, fraction], float32)}`` for every moving robot.

        Args:
            observations: the env's observations (unused: the policy reads ``view``).
            view: this step's world snapshot.
        """
        velocities, _ = self._new_velocities(view)
        moving = view.moving
        speeds = np.hypot(velocities[moving, 0], velocities[moving, 1])
        theta = np.arctan2(velocities[moving, 1], velocities[moving, 0])
        # RVO2 caps |v| at the robot's speed in single precision: a hair above 1 is 1.
        fractions = np.minimum(speeds / view.speeds[moving], 1.0)
        return {
            view.agents[i]: np.array([t, f], dtype=np.float32)
            for i, t, f in zip(moving.tolist(), theta.tolist(), fractions.tolist(), strict=True)
        }

    # -- RVO2 ------------------------------------------------------------------------

    def _new_velocities(self, view: WorldView) -> tuple[np.ndarray, np.ndarray]:
        """(n, 2) RVO2's new velocities and (n, 2) preferred velocities (0 when parked)."""
        if not isinstance(view, WorldView):
            raise ValueError(f"view: expected a WorldView, got {type(view).__name__}")
        if self._previous is None or len(self._previous) != view.n_robots:
            self._previous = np.array(view.positions)
        current = (view.positions - self._previous) / view.dt
        self._previous = np.array(view.positions)
        moving = view.moving
        preferred = np.zeros((view.n_robots, 2))
        preferred[moving] = self._preferred(view, moving)
        simulator = self._simulator(view)
        for i in moving.tolist():
            agent = simulator.add_agent(
                (float(view.positions[i, 0]), float(view.positions[i, 1])),
                self.neighbour_distance, self.max_neighbours, self.time_horizon,
                self.obstacle_time_horizon, view.radius + self.radius_margin,
                float(view.speeds[i]), (float(current[i, 0]), float(current[i, 1])),
            )  # fmt: skip
            simulator.set_agent_pref_velocity(
                agent, (float(preferred[i, 0]), float(preferred[i, 1]))
            )
        simulator.do_step()
        velocities = np.zeros((view.n_robots, 2))
        for agent, i in enumerate(moving.tolist()):
            new = simulator.get_agent_velocity(agent)
            velocities[i] = (new.x, new.y)
        self.last_velocities = velocities
        self.last_evaluations = 0
        return velocities, preferred

    def _simulator(self, view: WorldView) -> Any:
        """A fresh RVO2 simulator holding the obstacles, the walls and the parked robots."""
        simulator = pyrvo.RVOSimulator()
        simulator.set_time_step(float(view.dt))
        for polygon in _obstacle_polygons(view):
            simulator.add_obstacle([(float(x), float(y)) for x, y in polygon])
        simulator.process_obstacles()
        return simulator

    def _preferred(self, view: WorldView, moving: np.ndarray) -> np.ndarray:
        """(D, 2) preferred velocities of the moving robots, world units per second."""
        positions = view.positions[moving]
        offset = view.goals[moving] - positions
        distance = np.hypot(offset[:, 0], offset[:, 1])
        length = np.minimum(view.speeds[moving], distance / view.dt)
        direction = offset / np.maximum(distance, 1e-12)[:, None]
        if self._field is not None and moving.size:
            descent = _descent(self._field, moving, view.goals[moving], positions)
            use = (distance > 2.0 * self._field.spacing) & np.isfinite(descent).all(axis=1)
            direction[use] = descent[use]
        return direction * length[:, None]


class ORCAHeadingPolicy(ORCAPolicy):
    """ORCA in the paper's heading mode: along RVO2's new velocity at full speed.

    The same arguments and attributes as :class:`ORCAPolicy`; ``action_mode`` is
    ``"heading"``. A robot whose new velocity is (nearly) zero heads at its preferred
    velocity's direction.
    """

    action_mode = "heading"

    def act(self, observations: dict[str, np.ndarray], view: WorldView) -> dict[str, np.ndarray]:
        """Return ``{agent: array([theta], float32)}`` for every moving robot."""
        velocities, preferred = self._new_velocities(view)
        moving = view.moving
        chosen = velocities[moving]
        still = np.hypot(chosen[:, 0], chosen[:, 1]) < _STILL
        chosen[still] = preferred[moving][still]
        theta = np.arctan2(chosen[:, 1], chosen[:, 0])
        return {
            view.agents[i]: np.array([t], dtype=np.float32)
            for i, t in zip(moving.tolist(), theta.tolist(), strict=True)
        }


def _descent(
    field: GeodesicField, robots: np.ndarray, goals: np.ndarray, positions: np.ndarray
) -> np.ndarray:
    """(D, 2) unit steepest-descent directions of each robot's path length (NaN if flat)."""
    h = field.spacing
    lookup = field.for_robots(robots, goals, positions)
    dx = np.array([[h], [-h], [0.0], [0.0]]) * np.ones((1, len(robots)))
    dy = np.array([[0.0], [0.0], [h], [-h]]) * np.ones((1, len(robots)))
    residual = lookup.residual(dx.copy(), dy.copy())  # (4, D)
    offset = positions - goals
    straight = np.hypot(offset[:, 0], offset[:, 1])
    straight_gradient = offset / np.maximum(straight, 1e-12)[:, None]
    gradient = np.stack(
        [(residual[0] - residual[1]) / (2 * h), (residual[2] - residual[3]) / (2 * h)], axis=1
    ) + straight_gradient
    norm = np.hypot(gradient[:, 0], gradient[:, 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        descent = -gradient / norm[:, None]
    descent[norm < 1e-6] = np.nan
    return descent


def _octagon(centre: np.ndarray, radius: float) -> np.ndarray:
    """(8, 2) counter-clockwise octagon circumscribing the disc of ``radius`` at ``centre``."""
    angles = np.pi / 8 + np.arange(8) * np.pi / 4
    outer = radius / np.cos(np.pi / 8)
    return centre + outer * np.stack([np.cos(angles), np.sin(angles)], axis=1)


def _obstacle_polygons(view: WorldView) -> list[np.ndarray]:
    """Every polygon RVO2 must avoid, counter-clockwise: obstacles, walls, parked robots."""
    polygons = []
    for polygon in view.obstacles:
        vertices = np.asarray(polygon, dtype=np.float64)
        polygons.append(vertices if geometry.signed_area(vertices) > 0 else vertices[::-1])
    xmin, ymin, xmax, ymax = view.bounds
    t = _WALL_THICKNESS
    walls = ((xmin - t, ymin - t, xmax + t, ymin), (xmin - t, ymax, xmax + t, ymax + t),
             (xmin - t, ymin, xmin, ymax), (xmax, ymin, xmax + t, ymax))  # fmt: skip
    for x0, y0, x1, y1 in walls:
        polygons.append(np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1)]))
    for i in np.flatnonzero(view.arrived).tolist():
        polygons.append(_octagon(view.goals[i], view.radius))
    return polygons
