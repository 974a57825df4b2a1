"""The goal-take rule [recon]: a robot that can reach its goal this step takes it.

The paper's objective (eq. 5-7) scores a step by the distance left plus penalties for
teammates closer than two radii and for nearness to obstacles, parked robots included.
A few units from a goal beside a parked robot, the obstacle term ``C_obs / clearance``
can outweigh the distance left, and the optimizer keeps the robot hovering off its goal
for ever (two robots with goals 16 units apart never finish, where greedy takes 17
steps). The rule, applied to the optimizer's headings: each robot whose goal is within
its step, taken in index order, heads straight at it when the plan stays feasible
(swept robot-robot separation, obstacles, walls, parked robots); otherwise it keeps the
optimizer's heading. The planners apply it to every step's plan (decomposition to each
group's); ``take_goals=False``
(:class:`~abc_env.agents.planning.config.PlannerConfig`) is the paper's objective alone.
"""

from __future__ import annotations

import numpy as np

from abc_env.agents.objective.heading import HeadingObjective

__all__ = ["feasible", "take_reachable_goals"]


def feasible(objective: HeadingObjective, headings: np.ndarray) -> bool:
    """Whether ``headings`` ((D,), as sent: rounded to float32) violate no constraint."""
    sent = headings[None, :].astype(np.float32).astype(np.float64)
    return bool(objective.terms(sent).violation[0] <= 0)


def take_reachable_goals(objective: HeadingObjective, headings: np.ndarray) -> np.ndarray:
    """``headings`` with every robot that can finish this step heading at its goal.

    Args:
        objective: this step's objective (its robots, goals and step lengths).
        headings: (D,) headings the optimizer chose, radians.

    Returns:
        (D,) headings of ``headings``' dtype: robot i's replaced by its goal direction
        where its goal is within its step and the plan with it stays feasible.
    """
    to_goal = objective.goals - objective.starts
    reachable = np.flatnonzero(objective.step_lengths >= np.hypot(to_goal[:, 0], to_goal[:, 1]))
    direct = objective.goal_directions()
    headings = headings.copy()
    for robot in reachable.tolist():
        trial = headings.copy()
        trial[robot] = direct[robot]
        if feasible(objective, trial):
            headings = trial
    return headings
