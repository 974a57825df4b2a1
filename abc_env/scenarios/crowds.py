"""The crowd-navigation field's classic scenes, as deterministic scenario generators.

* :func:`antipodal_circle`: N robots evenly on a circle, each bound for the opposite
  point, so all of them meet in the centre (the scene of the RVO2 and ORCA papers);
* :func:`group_swap`: four g x g groups in the corners of a square, each bound for the
  opposite corner, past four square blocks around the centre (RVO2's Blocks example),
  so the groups must pass through the gaps between the blocks.

Sizes are scaled from RVO2's examples to this env's robots (radius ``a``, speed 12):
starts and goals keep three radii apart, the blocks leave gaps of ten radii along the
axes. Every size and spacing is a keyword argument **[recon]** (the paper has no such
scenes).
"""

from __future__ import annotations

import math

import numpy as np

from abc_env.scenarios.scenario import Scenario

__all__ = ["antipodal_circle", "group_swap"]


def _episode_steps(longest: float, speed: float) -> int:
    """Steps allowed: three times the longest straight path, plus 50."""
    return math.ceil(3.0 * longest / speed) + 50


def antipodal_circle(
    n_robots: int,
    *,
    robot_radius: float = 6.0,
    speed: float = 12.0,
    spacing: float = 4.0,
    margin: float = 40.0,
) -> Scenario:
    """``n_robots`` evenly on a circle, each going to the diametrically opposite point.

    Args:
        n_robots: robots, >= 2.
        robot_radius: world units.
        speed: world units per step.
        spacing: neighbours' distance along the circle, in robot radii (>= 3); the
            circle's radius follows (at least 100 units).
        margin: free space between the circle and the walls, world units.

    Raises:
        ValueError: for fewer than two robots or a spacing below three radii.
    """
    if n_robots < 2:
        raise ValueError(f"n_robots: an antipodal circle needs >= 2, got {n_robots}")
    if spacing < 3.0:
        raise ValueError(f"spacing: must be >= 3 robot radii, got {spacing}")
    radius = max(100.0, n_robots * spacing * robot_radius / (2.0 * math.pi))
    side = 2.0 * (radius + margin)
    angles = 2.0 * math.pi * np.arange(n_robots) / n_robots
    ring = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    centre = np.array([side / 2.0, side / 2.0])
    return Scenario(
        width=side,
        height=side,
        starts=np.round(centre + radius * ring, 6),
        goals=np.round(centre - radius * ring, 6),
        obstacles=(),
        robot_radius=robot_radius,
        speed=speed,
        max_steps=_episode_steps(2.0 * radius, speed),
        name=f"circle_n{n_robots}",
    )


def group_swap(
    group: int = 5,
    *,
    robot_radius: float = 6.0,
    speed: float = 12.0,
    spacing: float = 3.0,
    gap: float = 10.0,
    block: float = 15.0,
) -> Scenario:
    """Four ``group`` x ``group`` groups swap corners past four blocks round the centre.

    Args:
        group: robots per side of each square group (4 group**2 robots), >= 1.
        robot_radius: world units.
        speed: world units per step.
        spacing: distance between neighbours in a group, in robot radii (>= 3).
        gap: width of the gaps between the blocks along the axes, in robot radii.
        block: side of each square block, in robot radii.

    Raises:
        ValueError: for a group below 1 or a spacing below three radii.
    """
    if group < 1:
        raise ValueError(f"group: must be >= 1, got {group}")
    if spacing < 3.0:
        raise ValueError(f"spacing: must be >= 3 robot radii, got {spacing}")
    a = robot_radius
    inner, outer = gap * a / 2.0, gap * a / 2.0 + block * a  # a block's extent from centre
    first = outer + 4.0 * a  # the group's nearest robot, clear of the blocks
    offsets = first + spacing * a * np.arange(group)
    half = float(offsets[-1]) + 4.0 * a
    centre = np.array([half, half])
    starts, goals = [], []
    for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
        for dx in offsets:
            for dy in offsets:
                start = centre + np.array([sx * dx, sy * dy])
                starts.append(start)
                goals.append(2.0 * centre - start)
    blocks = tuple(
        centre + np.array([[sx * inner, sy * inner], [sx * outer, sy * inner],
                           [sx * outer, sy * outer], [sx * inner, sy * outer]])
        for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1))
    )  # fmt: skip
    return Scenario(
        width=2.0 * half,
        height=2.0 * half,
        starts=np.array(starts),
        goals=np.array(goals),
        obstacles=blocks,
        robot_radius=robot_radius,
        speed=speed,
        max_steps=_episode_steps(2.0 * math.sqrt(2.0) * float(offsets[-1]), speed),
        name=f"blocks_{4 * group * group}",
    )
