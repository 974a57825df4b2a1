"""The options the planners share beyond their optimizer's and objective's.

:class:`PlannerConfig` (the warm start, the comparison protocol, decomposition, the
goal-take rule) is one of every planner's ``config_types``; each field is an
``evaluate-agents --set`` option.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from abc_env.agents.optimizers.base import EQUAL_EVALUATIONS, EQUAL_ITERATIONS, PROTOCOLS
from abc_env.agents.validation import check_int

__all__ = ["DECOMPOSE", "PlannerConfig"]

DECOMPOSE: tuple[str, ...] = ("auto", "on", "off")
"""Values of :attr:`PlannerConfig.decompose`."""


@dataclass(frozen=True)
class PlannerConfig:
    """The warm start and the comparison protocol shared by the three planners.

    Attributes:
        warm_start: seed the initial population with good guesses (default True;
            False gives the paper's uniform random start), see :class:`SwarmPlanner`.
        scan: headings per robot in the warm-start scan, >= 1; None (default) means 64,
            or ``budget - population`` if that is smaller (ignored without warm start).
        protocol: what the planners share per step [recon], one of
            :data:`~abc_env.agents.optimizers.base.PROTOCOLS`: ``"equal-evaluations"``
            (default) spends exactly the optimizer's ``budget`` evaluations per step;
            ``"equal-iterations"`` runs ``iterations`` generations/cycles per step and
            counts the evaluations they take (no cap).
        iterations: the optimizer's iterations (generations, ABC's cycles) per step under
            ``"equal-iterations"``, >= 1; None (default) means
            :func:`~abc_env.agents.optimizers.base.protocol_iterations` of the optimizer's
            budget and population (19 at the defaults 2,000 and 50), the same count for
            every optimizer [recon]. Only with ``"equal-iterations"``.
        decompose: split each step into the groups of robots that can interact
            (:mod:`~abc_env.agents.planning.decomposition`, beyond the paper [recon]), one of
            :data:`DECOMPOSE`: ``"auto"`` (default: with ``goal_metric="geodesic"``
            only, so the paper's planner is unchanged), ``"on"`` or ``"off"``.
        take_goals: a robot that can reach its goal this step, where the plan stays
            feasible with it, heads straight at it (default True [recon]:
            the paper's objective can hold a robot a few units off its goal, where the
            obstacle term against a parked neighbour outweighs the distance left;
            :mod:`~abc_env.agents.planning.goal_take`). False: the paper's objective
            alone (decomposition, beyond the paper, applies the rule to each group
            either way, as it always has).
        horizon: steps of look-ahead H, an int >= 1 (default 1: the paper's one-step
            objective, bit for bit) [recon, beyond the paper]. With H > 1 the optimizer
            chooses H headings per moving robot, the objective scores the H-step rollout
            (:class:`~abc_env.agents.objective.horizon.HorizonObjective`), the planner
            applies the first heading and warm-starts the next step from the plan
            shifted by one; the budget stays evaluations per step.

    Raises:
        ValueError: naming the field and value.
    """

    warm_start: bool = True
    scan: int | None = None
    protocol: str = EQUAL_EVALUATIONS
    iterations: int | None = None
    decompose: str = "auto"
    take_goals: bool = True
    horizon: int = 1

    def __post_init__(self) -> None:
        object.__setattr__(self, "horizon", check_int("horizon", self.horizon, minimum=1))
        if not isinstance(self.take_goals, bool | np.bool_):
            raise ValueError(f"take_goals: expected True or False, got {self.take_goals!r}")
        object.__setattr__(self, "take_goals", bool(self.take_goals))
        if self.decompose not in DECOMPOSE:
            raise ValueError(f"decompose: expected one of {DECOMPOSE}, got {self.decompose!r}")
        if not isinstance(self.warm_start, bool | np.bool_):
            raise ValueError(f"warm_start: expected True or False, got {self.warm_start!r}")
        object.__setattr__(self, "warm_start", bool(self.warm_start))
        if self.scan is not None:
            object.__setattr__(self, "scan", check_int("scan", self.scan, minimum=1))
        if self.protocol not in PROTOCOLS:
            raise ValueError(
                f"protocol: expected one of {', '.join(PROTOCOLS)}, got {self.protocol!r}"
            )
        if self.iterations is not None:
            iterations = check_int("iterations", self.iterations, minimum=1)
            if self.protocol != EQUAL_ITERATIONS:
                raise ValueError(
                    f"iterations: only with protocol={EQUAL_ITERATIONS!r}, got {iterations} "
                    f"with protocol={self.protocol!r}"
                )
            object.__setattr__(self, "iterations", iterations)
