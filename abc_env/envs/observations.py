"""Per-robot observations: goal, own velocity, lidar, nearest teammates (and their goals).

:class:`ObservationModel` precomputes everything that depends only on the scenario
(ray directions, the obstacle and wall segments, ray/segment denominators) and then
computes all n observations per step, the lidar and the nearest robots by the compiled
loops of :mod:`abc_env.envs.observation_kernels`.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from abc_env.envs.observation_kernels import compiled_lidar, compiled_neighbours
from abc_env.scenarios.scenario import Scenario
from abc_env.world import geometry

__all__ = ["OBSERVATION_LAYOUTS", "ObservationModel"]

OBSERVATION_LAYOUTS = ("base", "neighbour_goals")
"""The observation layouts: ``"base"`` (the default, the first release's) and
``"neighbour_goals"`` (``"base"`` followed by the K nearest robots' goal directions)."""


class ObservationModel:
    """Computes the (n, obs_dim) float32 observations of every robot.

    Layout of one robot's observation (lengths are divided by ``lidar_range``,
    velocities by the scenario's largest speed):

    ========================  ==================================================
    index                     content
    ========================  ==================================================
    0, 1                      unit vector from the robot to its goal (0, 0 on it)
    2                         distance to the goal / lidar_range
    3, 4                      own velocity over the last step / max speed
    5 .. 5+R-1                lidar: free distance from the robot's rim to the
                              first obstacle, wall or robot along world-frame
                              angle 2 pi k / R, / lidar_range, clipped to [0, 1]
    5+R .. 5+R+4K-1           for each of the K nearest other robots (nearest
                              first; parked ones included): relative position
                              (dx, dy) / lidar_range and relative velocity
                              (dvx, dvy) / max speed; zeros where fewer exist
    5+R+4K .. 5+R+6K-1        only with ``observation="neighbour_goals"``: for
                              the same K robots in the same order, the unit
                              vector (gx, gy) from that robot to its own goal,
                              world frame like (dx, dy) ((0, 0) for a robot on
                              its goal, e.g. parked); zeros where fewer exist
    ========================  ==================================================

    The ``"neighbour_goals"`` observation begins with the whole ``"base"`` one, so a
    policy trained on ``"base"`` can read the first ``5 + R + 4K`` entries.

    Args:
        scenario: the scenario (its obstacles and world box are precomputed).
        lidar_rays: number of rays R, >= 1.
        lidar_range: the lidar's reach beyond the robot's rim, world units, > 0.
        k_nearest: number K of nearest robots observed, >= 0.
        observation: the layout, one of :data:`OBSERVATION_LAYOUTS`.
    """

    def __init__(
        self,
        scenario: Scenario,
        lidar_rays: int = 16,
        lidar_range: float = 120.0,
        k_nearest: int = 4,
        observation: str = "base",
    ) -> None:
        if isinstance(lidar_rays, bool) or not isinstance(lidar_rays, int) or lidar_rays < 1:
            raise ValueError(f"lidar_rays: expected an integer >= 1, got {lidar_rays!r}")
        if not np.isfinite(lidar_range) or lidar_range <= 0:
            raise ValueError(f"lidar_range: expected a finite number > 0, got {lidar_range!r}")
        if isinstance(k_nearest, bool) or not isinstance(k_nearest, int) or k_nearest < 0:
            raise ValueError(f"k_nearest: expected an integer >= 0, got {k_nearest!r}")
        if observation not in OBSERVATION_LAYOUTS:
            raise ValueError(
                f"observation: expected one of {OBSERVATION_LAYOUTS}, got {observation!r}"
            )
        self.scenario = scenario
        self.lidar_rays = lidar_rays
        self.lidar_range = float(lidar_range)
        self.k_nearest = k_nearest
        self.observation = observation
        self.neighbour_goals = observation == "neighbour_goals"
        self.speed_scale = float(scenario.speeds.max())
        angles = 2.0 * np.pi * np.arange(lidar_rays) / lidar_rays
        self.ray_directions = np.stack([np.cos(angles), np.sin(angles)], axis=1)  # (R, 2)
        # Ray k from p hits edge e = (a, a + s) at p + t d_k where, with 2-D cross
        # products, t = (a - p) x s / (d_k x s) and u = (a - p) x d_k / (d_k x s) in
        # [0, 1]. Everything but the p terms is fixed per scenario: precompute it.
        # A ray from outside a simple polygon first crosses an edge it enters through,
        # one whose outward normal faces the ray, so the others are masked out.
        counter_clockwise = [
            p if geometry.signed_area(p) > 0 else p[::-1] for p in scenario.obstacles
        ]
        edges = geometry.polygon_edges(counter_clockwise)  # (E, 2, 2)
        a, s = edges[:, 0], edges[:, 1] - edges[:, 0]
        d = self.ray_directions
        cross = s[:, None, 1] * d[None, :, 0] - s[:, None, 0] * d[None, :, 1]  # (E, R)
        facing = cross < -1e-12  # outward normal (s_y, -s_x) . d < 0
        self._edge_back = ~facing
        self._edge_inverse_cross = 1.0 / np.where(facing, cross, -1.0)  # (E, R)
        self._edge_vectors = s  # (E, 2)
        self._a_cross_s = a[:, 0] * s[:, 1] - a[:, 1] * s[:, 0]  # (E,)
        self._a_cross_d = a[:, None, 0] * d[None, :, 1] - a[:, None, 1] * d[None, :, 0]  # (E, R)
        # An edge can be seen only by robots within lidar range + radius + half its
        # length of its midpoint, robots only by robots within range + two radii.
        middles = a + 0.5 * s
        self._edge_middles = middles  # (E, 2)
        half = 0.5 * np.hypot(s[:, 0], s[:, 1])
        radius = scenario.robot_radius
        self._edge_reach_squared = (self.lidar_range + radius + half) ** 2  # (E,)
        self._robot_reach_squared = (self.lidar_range + 2.0 * radius) ** 2
        # Walls: the distance along ray k to the box side it points at; a zero
        # component has an infinite inverse and a positive gap, so that side is at inf.
        flat = np.abs(d) < 1e-15
        self._inverse_direction = np.where(flat, np.inf, 1.0 / np.where(flat, 1.0, d))  # (R, 2)
        box = np.array([scenario.width, scenario.height])
        self._far_wall = np.where(d > 0, box, np.where(flat, box + 1.0, 0.0))  # (R, 2)
        self.base_dim = 5 + lidar_rays + 4 * k_nearest
        self.dim = self.base_dim + (2 * k_nearest if self.neighbour_goals else 0)
        # Finite bounds that no observation can leave: lengths within the world's
        # diagonal; a pushed robot moves at most its pusher's step plus the overlap
        # the solver undoes, well under twice the top speed.
        reach = float(np.hypot(scenario.width, scenario.height)) / self.lidar_range
        low = np.empty(self.dim, dtype=np.float32)
        high = np.empty(self.dim, dtype=np.float32)
        low[0:3], high[0:3] = (-1.0, -1.0, 0.0), (1.0, 1.0, reach)
        low[3:5], high[3:5] = -2.0, 2.0
        low[5 : 5 + lidar_rays], high[5 : 5 + lidar_rays] = 0.0, 1.0
        neighbours_low = np.tile([-reach, -reach, -4.0, -4.0], k_nearest)
        low[5 + lidar_rays : self.base_dim] = neighbours_low
        high[5 + lidar_rays : self.base_dim] = -neighbours_low
        low[self.base_dim :], high[self.base_dim :] = -1.0, 1.0  # goal unit vectors
        self.space = spaces.Box(low, high, dtype=np.float32)

    def lidar(self, positions: np.ndarray) -> np.ndarray:
        """(n, R) float64 free distance from each robot's rim along each ray, world units.

        Rays see obstacle edges, the world's walls and every other robot's disc; a reading
        is capped at ``lidar_range``.
        """
        return compiled_lidar(
            positions,
            self.ray_directions,
            self._far_wall,
            self._inverse_direction,
            self._edge_back,
            self._edge_inverse_cross,
            self._edge_vectors,
            self._a_cross_s,
            self._a_cross_d,
            self._edge_middles,
            self._edge_reach_squared,
            self._robot_reach_squared,
            self.scenario.robot_radius,
            self.lidar_range,
        )

    def __call__(self, positions: np.ndarray, velocities: np.ndarray) -> np.ndarray:
        """Observations of all robots.

        Args:
            positions: (n, 2) float64 robot centres, world units.
            velocities: (n, 2) float64 velocities over the last step, world units / s.

        Returns:
            (n, obs_dim) float32, laid out as in the class docstring.
        """
        n = len(positions)
        out = np.zeros((n, self.dim), dtype=np.float64)
        to_goal = self.scenario.goals - positions
        distance = np.sqrt(to_goal[:, 0] ** 2 + to_goal[:, 1] ** 2)
        safe = np.where(distance > 0.0, distance, 1.0)
        goal_directions = np.where(distance[:, None] > 0.0, to_goal / safe[:, None], 0.0)
        out[:, 0:2] = goal_directions
        out[:, 2] = distance / self.lidar_range
        out[:, 3:5] = velocities / self.speed_scale
        r = self.lidar_rays
        k = min(self.k_nearest, n - 1)
        out[:, 5 : 5 + r] = self.lidar(positions) / self.lidar_range
        if k > 0:
            out[:, 5 + r : 5 + r + 4 * k], nearest = compiled_neighbours(
                positions, velocities, k, self.lidar_range, self.speed_scale
            )
        if self.neighbour_goals and k > 0:  # k < n, so every index is a robot's
            start = self.base_dim
            out[:, start : start + 2 * k] = goal_directions[nearest].reshape(n, 2 * k)
        return out.astype(np.float32)
