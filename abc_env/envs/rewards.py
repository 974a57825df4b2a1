"""Per-robot rewards: potential-based progress, contact penalty, arrival bonus, time cost."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

__all__ = ["REWARD_TERMS", "RewardWeights", "reward_terms"]

REWARD_TERMS: tuple[str, ...] = ("progress", "contact", "arrival", "time")
"""Names of the reward terms, in the order of the rows :func:`reward_terms` returns."""


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the reward terms (each reported separately in ``infos``).

    Attributes:
        progress: weight of the potential-based progress term
            ``(d_before - d_after) / (v_i dt)``: the goal distance covered, in units of a
            full step, so a full step straight at the goal earns ``progress``. With the
            potential ``-d / (v dt)`` and no discount it changes no optimal policy.
        contact: penalty for a step in which the robot touched anything.
        arrival: bonus on the step the robot arrives.
        time: cost of every step a robot is still moving.
    """

    progress: float = 1.0
    contact: float = 1.0
    arrival: float = 10.0
    time: float = 0.01

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not np.isfinite(value) or value < 0:
                raise ValueError(
                    f"reward_weights.{f.name}: expected a finite number >= 0, got {value!r}"
                )


def reward_terms(
    weights: RewardWeights,
    distance_before: np.ndarray,
    distance_after: np.ndarray,
    step_lengths: np.ndarray,
    touching: np.ndarray,
    arrived_now: np.ndarray,
) -> np.ndarray:
    """Weighted reward terms of the robots that moved this step.

    Args:
        weights: the term weights.
        distance_before: (m,) distance to goal before the step, world units.
        distance_after: (m,) distance to goal after the step, world units.
        step_lengths: (m,) full step length ``v_i dt``, world units.
        touching: (m,) bool, touched anything this step.
        arrived_now: (m,) bool, arrived this step.

    Returns:
        (4, m) float64, rows in :data:`REWARD_TERMS` order; the reward is their sum.
    """
    terms = np.empty((len(REWARD_TERMS), len(step_lengths)))
    terms[0] = (distance_before - distance_after) * (weights.progress / step_lengths)
    terms[1] = touching
    terms[1] *= -weights.contact
    terms[2] = arrived_now
    terms[2] *= weights.arrival
    terms[3] = -weights.time
    return terms
