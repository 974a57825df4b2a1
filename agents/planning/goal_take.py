"""The goal-take rule [recon]: a robot that can reach its goal this step takes it.

The paper's objective (eq. 5-7) scores a step by the distance left plus penalties for
teammates closer than two radii and for nearness to obstacles, parked robots included.
A few units from a goal beside a parked robot, the obstacle term ``C_obs / clearance``
can outweigh the distance left, and the optimizer keeps the robot hovering off its goal
for ever (two robots with goals 16 units apart never finish, where greedy takes 17
steps). The rule, applied after the optimizer's run: each robot whose goal is within
its step, taken in index order, heads straight at it when that adds nothing to the
plan's constraint violation (swept robot-robot separation, obstacles, walls, parked
robots); otherwise it keeps the optimizer's heading. ``take_goals=False``
(:class:`~abc_env.agents.planning.config.PlannerConfig`) is the paper's objective alone.
"""

from __future__ import annotations

import numpy as np

from abc_env.agents.objective.heading import HeadingObjective

__all__ = ["goal_directions", "take_reachable_goals"]


def goal_directions(objective: HeadingObjective) -> np.ndarray:
    """(D,) each moving robot's heading straight at its goal, radians."""
    to_goal = objective.goals - objective.starts
    return np.arctan2(to_goal[:, 1], to_goal[:, 0])


def _violation(objective: HeadingObjective, plan: np.ndarray) -> float:
    """The plan's total constraint violation, world units, as the env will apply it."""
    return float(objective.terms(plan.astype(np.float64)[None]).violation[0])


def take_reachable_goals(objective: HeadingObjective, headings: np.ndarray) -> np.ndarray:
    """``headings`` with every robot that can finish this step heading at its goal.

    Args:
        objective: this step's objective (its robots, goals and step lengths).
        headings: (D,) float32 headings the optimizer chose, radians.

    Returns:
        (D,) float32 headings: robot i's replaced by its goal direction where its goal
        is within its step and the replacement does not raise the plan's violation.
    """
    distance = np.hypot(*(objective.goals - objective.starts).T)
    reachable = np.flatnonzero(distance <= objective.step_lengths)
    if not len(reachable):
        return headings
    direct = goal_directions(objective).astype(np.float32)
    plan = np.array(headings, dtype=np.float32)
    violation = None
    for robot in reachable:
        if plan[robot] == direct[robot]:
            continue
        if violation is None:
            violation = _violation(objective, plan)
        trial = plan.copy()
        trial[robot] = direct[robot]
        trial_violation = _violation(objective, trial)
        if trial_violation <= violation:
            plan, violation = trial, trial_violation
    return plan
