"""One planning step split into the groups of robots that can interact (beyond the paper).

Robots i and j can come within ``2a + margin`` of each other during a step only if
``||p_i - p_j|| <= s_i + s_j + 2a + margin`` (s: their step lengths): the objective's own
pair culling (:class:`agents.objective.HeadingObjective`). The connected components of
that interaction graph split the objective exactly: no teammate term or swept-disc
constraint links two components (parked robots and obstacles are static in every
component's objective), so each component's headings are optimized on their own
[recon, beyond the paper; docs/model.md, "Reconstruction choices"]:

* a robot with no neighbour takes its best heading on its own: a scan of ``scan``
  headings from the goal direction, refined by a second scan of ``scan // 4`` headings
  within one scan step of the best (its cost is :meth:`HeadingObjective.robot_costs`);
* a group of two or more runs the planner's optimizer on its own small objective with
  the planner's warm start (:func:`~abc_env.agents.planning.warm_start.warm_rows`) and
  ``min(budget, max(floor, robot_budget * m))`` evaluations for m robots;
* each group draws from its own random stream, seeded by one draw of the planner's
  stream per step and the group's first robot, so a group's headings do not depend on
  the robots outside it;
* a robot whose step reaches its goal lands on it if that keeps its group feasible
  (:func:`_arrive`);
* a group whose optimizer ends infeasible runs again with twice the evaluations, up to
  :data:`REPAIR_ROUNDS` times (:func:`_optimize_group`);
* with a planning horizon H > 1 (``GroupSearch.horizon``, beyond the paper) the
  interaction graph uses each robot's reach over the horizon, ``H s_i``, and a group
  runs its optimizer on its own :class:`~abc_env.agents.objective.horizon.HorizonObjective`
  warm-started by :func:`~abc_env.agents.planning.horizon_plans.horizon_warm_rows`; its
  repair reruns while the applied (first) step is infeasible; a robot alone keeps the
  one-step scan, its plan completed towards its goal;
* the robots the planner's deadlock rule finds stuck
  (:mod:`~abc_env.agents.planning.deadlock`) escape: their groups' ``c_obs`` is scaled
  down and their goal term reads their own fields.

Used by :class:`~abc_env.agents.planning.planners.SwarmPlanner` when ``decompose`` is on
(``"auto"``: with the geodesic goal metric); the paper's planner (``goal_metric="euclidean"``) never
decomposes.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from abc_env.agents.objective.heading import HeadingObjective
from abc_env.agents.objective.horizon import HorizonObjective, make_objective, one_step
from abc_env.agents.optimizers.base import headings_box
from abc_env.agents.planning.goal_take import feasible, take_reachable_goals
from abc_env.agents.planning.horizon_plans import horizon_warm_rows
from abc_env.agents.planning.warm_start import warm_rows
from abc_env.world.view import WorldView

__all__ = [
    "REPAIR_ROUNDS",
    "ROBOT_BUDGET",
    "DecomposedStep",
    "GroupSearch",
    "decomposed_headings",
    "interaction_groups",
]

ROBOT_BUDGET = 200
"""Evaluations per robot of a group, capped at the planner's budget [recon]: the share
a robot gets at the paper's scale (budget 2,000 over 10 robots)."""

REPAIR_ROUNDS = 2
"""Reruns of a group whose optimizer ended infeasible, each with twice the evaluations
[recon] (:func:`_optimize_group`)."""

_SLACK = 1e-9  # as the objective's culling: keep anything within reach plus this


def interaction_groups(
    starts: np.ndarray, step_lengths: np.ndarray, reach: float
) -> list[np.ndarray]:
    """The connected components of the interaction graph of the moving robots.

    Args:
        starts: (D, 2) positions, world units.
        step_lengths: (D,) this step's move lengths, world units.
        reach: ``2a + margin``, world units.

    Returns:
        The groups, each an ascending (m,) int64 array of column indices, ordered by
        their first member; together they partition ``range(D)``.
    """
    d = len(starts)
    first, second = np.triu_indices(d, k=1)
    gap = np.linalg.norm(starts[first] - starts[second], axis=1)
    near = gap <= step_lengths[first] + step_lengths[second] + reach + _SLACK
    graph = coo_matrix((np.ones(int(near.sum())), (first[near], second[near])), shape=(d, d))
    _, labels = connected_components(graph, directed=False)
    order = np.argsort(labels, kind="stable")
    bounds = np.flatnonzero(np.diff(labels[order])) + 1
    groups = np.split(order, bounds)
    return sorted(groups, key=lambda group: int(group[0]))


class _FieldSubset:
    """A geodesic field read through the robot indices of a sub-view."""

    def __init__(self, field: Any, robots: np.ndarray) -> None:
        self._field, self._robots = field, robots

    def for_robots(self, robots: np.ndarray, goals: np.ndarray, origins: np.ndarray) -> Any:
        return self._field.for_robots(self._robots[robots], goals, origins)


def _sub_objective(
    objective: HeadingObjective,
    columns: np.ndarray,
    field: Any,
    obstacle_scale: float = 1.0,
    horizon: int = 1,
) -> HeadingObjective | HorizonObjective:
    """The objective of the moving robots ``columns`` alone (parked robots kept).

    ``obstacle_scale`` multiplies ``c_obs`` (an escaping robot's group,
    :mod:`~abc_env.agents.planning.deadlock`); ``horizon`` > 1 gives the group's
    :class:`HorizonObjective`.
    """
    view = objective.view
    robots = objective.moving[columns]
    parked = np.flatnonzero(view.arrived)
    keep = np.concatenate([robots, parked])
    sub = WorldView(
        positions=view.positions[keep],
        goals=view.goals[keep],
        arrived=np.concatenate([np.zeros(len(robots), bool), np.ones(len(parked), bool)]),
        radius=view.radius,
        speeds=view.speeds[keep],
        obstacles=view.obstacles,
        bounds=view.bounds,
        step=view.step,
        agents=tuple(view.agents[i] for i in keep),
        scenario=view.scenario,
        dt=view.dt,
    )
    subset = None if field is None else _FieldSubset(field, keep)
    config = objective.config
    if obstacle_scale != 1.0:
        config = dataclasses.replace(config, c_obs=config.c_obs * obstacle_scale)
    return make_objective(sub, config, horizon=horizon, geodesic=subset)


@dataclass
class DecomposedStep:
    """The result of :func:`decomposed_headings`.

    Attributes:
        headings: (D,) float64 headings of the moving robots, radians.
        evaluations: candidate rows scored over all groups (a group's row has m columns).
        cost: the full objective of ``headings``.
        groups: the interaction groups (column indices), as :func:`interaction_groups`.
        plans: (D, H) float64 each robot's plan (its first column ``headings`` before
            the goal-take rule), radians.
    """

    headings: np.ndarray
    evaluations: int
    cost: float
    groups: list[np.ndarray]
    plans: np.ndarray


@dataclass(frozen=True)
class GroupSearch:
    """What a decomposed step takes from its planner, passed explicitly.

    Attributes:
        optimizer: ``minimize(objective, box, rng, initial, budget=, iterations=)`` and
            ``size`` (its population), as :class:`~abc_env.agents.optimizers.optimizer.Optimizer`.
        scan: warm-start scan headings per robot, >= 1.
        budget: the planner's evaluations per step (a group's cap).
        iterations: the optimizer's iterations per group run under equal iterations, or
            None (equal evaluations: each group gets its share of ``budget``).
        seed: this step's seed (one draw of the planner's stream); each group's stream
            is seeded with it and the group's first robot.
        horizon: the planning horizon H >= 1 (default 1, the paper's one step) [recon].
    """

    optimizer: Any
    scan: int
    budget: int
    iterations: int | None
    seed: int
    horizon: int = 1


def _alone(objective: HeadingObjective, scan: int, previous: np.ndarray) -> tuple[np.ndarray, int]:
    """(m,) each robot's best heading on its own: a scan, then a finer scan near the best."""
    direct = objective.goal_directions()
    offsets = 2.0 * np.pi * np.arange(scan) / scan
    headings = np.concatenate([direct[None, :] + offsets[:, None], previous[None, :]])
    costs = objective.robot_costs(headings)
    best = headings[np.argmin(costs, axis=0), np.arange(objective.dim)]
    fine = max(scan // 4, 1)
    near = (np.arange(1, fine + 1) - (fine + 1) / 2.0) * (4.0 * np.pi / scan / (fine + 1))
    refined = np.concatenate([best[None, :], best[None, :] + near[:, None]])
    costs = objective.robot_costs(refined)
    return refined[np.argmin(costs, axis=0), np.arange(objective.dim)], len(headings) + fine


def _optimize_group(
    search: GroupSearch,
    sub: HeadingObjective | HorizonObjective,
    rng: np.random.Generator,
    initial: np.ndarray,
    budget: int,
) -> tuple[np.ndarray, int]:
    """(m,) a group's headings and the evaluations spent, repaired if infeasible.

    [recon] A group's share of the budget can leave its optimizer on an infeasible
    vector (a contact) when a feasible one exists: then it runs again, from its best
    and the warm rows, with twice the evaluations, up to :data:`REPAIR_ROUNDS` times
    (under equal iterations: twice the iterations); the first feasible result, or the
    cheapest, is kept.
    """
    optimizer = search.optimizer
    box = headings_box(sub.dim)
    best_x: np.ndarray | None = None
    best_cost, used = np.inf, 0
    for round_ in range(REPAIR_ROUNDS + 1):
        if search.iterations is None:
            result = optimizer.minimize(sub.evaluate, box, rng, initial, budget=budget * 2**round_)
        else:
            result = optimizer.minimize(
                sub.evaluate, box, rng, initial, iterations=search.iterations * 2**round_
            )
        used += result.evaluations
        if best_x is None or result.cost < best_cost:
            best_x, best_cost = result.x, result.cost
        if feasible(one_step(sub), best_x[: one_step(sub).dim]):
            break
        initial = np.concatenate([best_x[None, :], initial])
    assert best_x is not None  # the loop runs at least once
    return best_x, used


def decomposed_headings(
    search: GroupSearch,
    objective: HeadingObjective,
    field: Any,
    previous: np.ndarray,
    robot_budget: int = ROBOT_BUDGET,
    escaping: np.ndarray | None = None,
    obstacle_scale: float = 1.0,
    plans: np.ndarray | None = None,
) -> DecomposedStep:
    """Optimize each interaction group of ``objective``'s robots on its own.

    Args:
        search: the planner's optimizer, scan, budget, iterations and this step's seed.
        objective: this step's full objective.
        field: the geodesic field of the scenario, or None (Euclidean goal term).
        previous: (D,) last step's headings (goal direction for robots without one).
        robot_budget: evaluations per robot of a group, >= 1 [recon].
        escaping: (D,) bool, the robots escaping a deadlock
            (:mod:`~abc_env.agents.planning.deadlock`); their groups' ``c_obs`` is
            multiplied by ``obstacle_scale`` [recon].
        obstacle_scale: that factor, in [0, 1].
        plans: (D, H) last step's plans (``search.horizon`` > 1 only; default:
            ``previous`` repeated).

    Returns:
        The headings, the evaluations spent and the groups.
    """
    reach = 2.0 * objective.radius + objective.margin
    horizon = search.horizon
    groups = interaction_groups(objective.starts, horizon * objective.step_lengths, reach)
    headings = np.empty(objective.dim)
    if plans is None:
        plans = np.repeat(previous[:, None], horizon, axis=1)
    chosen = np.empty((objective.dim, horizon))
    if escaping is None:
        escaping = np.zeros(objective.dim, dtype=bool)
    singles = np.concatenate([g for g in groups if len(g) == 1] or [np.zeros(0, np.int64)])
    evaluations = 0
    scan = search.scan
    for batch, scale in (
        (singles[~escaping[singles]], 1.0),
        (singles[escaping[singles]], obstacle_scale),
    ):
        if batch.size:
            sub = _sub_objective(objective, batch, field, scale)
            assert isinstance(sub, HeadingObjective)  # one step: horizon 1
            alone, used = _alone(sub, scan, previous[batch])
            chosen[batch, 0] = alone
            headings[batch] = take_reachable_goals(sub, alone)
            if horizon > 1:
                ahead = _sub_objective(objective, batch, field, scale, horizon)
                assert isinstance(ahead, HorizonObjective)
                chosen[batch] = ahead.completed(alone[None, :])[0].reshape(horizon, -1).T
            evaluations += used
    optimizer = search.optimizer
    floor = optimizer.size + scan + 2 * optimizer.size  # a population, the scan, one cycle
    for group in (g for g in groups if len(g) > 1):
        scale = obstacle_scale if escaping[group].any() else 1.0
        sub = _sub_objective(objective, group, field, scale, horizon)
        rng = np.random.default_rng([search.seed, int(objective.moving[group[0]])])
        if isinstance(sub, HorizonObjective):
            initial, warm = horizon_warm_rows(sub, scan, previous[group], plans[group])
        else:
            initial, warm = warm_rows(sub, scan, previous[group]), scan
        budget = min(search.budget, max(floor + warm - scan, robot_budget * len(group))) - warm
        x, used = _optimize_group(search, sub, rng, initial, budget)
        chosen[group] = x.reshape(horizon, len(group)).T
        headings[group] = take_reachable_goals(one_step(sub), x[: len(group)])
        evaluations += used + warm
    cost = float(objective.evaluate(headings[None, :].astype(np.float32).astype(np.float64))[0])
    return DecomposedStep(
        headings=headings, evaluations=evaluations, cost=cost, groups=groups, plans=chosen
    )
