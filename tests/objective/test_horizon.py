"""The H-step rollout objective: H = 1 is today's objective; the rollout is the env's."""

from __future__ import annotations

import numpy as np
import pytest

import abc_env
from abc_env.agents.objective.config import ObjectiveConfig
from abc_env.agents.objective.heading import HeadingObjective
from abc_env.agents.objective.horizon import HorizonObjective, make_objective
from abc_env.agents.planning.config import PlannerConfig
from abc_env.scenarios.scenario import Scenario


def _views(scenario, n_robots, steps, seed=1):
    """Views of an episode in which every robot heads at its goal."""
    env = abc_env.parallel_env(scenario=scenario, n_robots=n_robots)
    env.reset(seed=seed)
    views = []
    for _ in range(steps):
        view = env.unwrapped.world_view()
        views.append(view)
        to_goal = view.goals - view.positions
        heading = np.arctan2(to_goal[:, 1], to_goal[:, 0])
        env.step({view.agents[i]: np.array([heading[i]], np.float32) for i in view.moving})
        if not env.agents:
            break
    return views


@pytest.mark.parametrize("metric", ["euclidean", "geodesic"])
def test_horizon_one_is_todays_objective_bit_for_bit(metric):
    rng = np.random.default_rng(0)
    config = ObjectiveConfig(goal_metric=metric)
    for view in _views("paper_o4", 10, 24)[::4]:
        today = HeadingObjective(view, config)
        planned = make_objective(view, config, horizon=1)
        thetas = rng.uniform(-np.pi, np.pi, (64, today.dim))
        assert type(planned) is HeadingObjective
        assert np.array_equal(planned.evaluate(thetas), today.evaluate(thetas))


@pytest.mark.parametrize("metric", ["euclidean", "geodesic"])
def test_rollout_kernel_at_one_step_equals_the_heading_objective(metric):
    # The compiled rollout at H = 1 scores as the one-step kernels do (to rounding),
    # infeasible exactly where they are.
    rng = np.random.default_rng(1)
    config = ObjectiveConfig(goal_metric=metric)
    for view in _views("paper_o4", 10, 30)[::5]:
        today = HeadingObjective(view, config)
        rollout = HorizonObjective(view, config, horizon=1)
        thetas = rng.uniform(-np.pi, np.pi, (200, today.dim))
        a, b = today.terms(thetas), rollout.terms(thetas)
        assert np.array_equal(a.violation > 0, b.violation > 0)
        for name in ("goal", "obstacle", "team"):
            assert np.allclose(getattr(a, name), getattr(b, name), rtol=1e-9, atol=1e-9)


def _open_scenario():
    """Four robots in free space; robot 0 starts 20 units from its goal (it arrives)."""
    starts = np.array([[100.0, 100.0], [300.0, 100.0], [100.0, 300.0], [300.0, 300.0]])
    goals = np.array([[120.0, 100.0], [200.0, 200.0], [300.0, 400.0], [420.0, 300.0]])
    return Scenario(
        width=500.0,
        height=500.0,
        starts=starts,
        goals=goals,
        obstacles=(),
        robot_radius=6.0,
        speed=12.0,
        max_steps=100,
        name="open_four",
    )


@pytest.mark.parametrize("horizon", [2, 4, 8])
def test_rollout_positions_are_the_envs_in_free_space(horizon):
    scenario = _open_scenario()
    env = abc_env.parallel_env(scenario=scenario)
    env.reset(seed=0)
    view = env.unwrapped.world_view()
    objective = HorizonObjective(view, horizon=horizon)
    rng = np.random.default_rng(horizon)
    plan = rng.uniform(-np.pi, np.pi, (horizon, objective.robots))
    plan[:, 0] = 0.0  # robot 0 heads at its goal 20 units east: arrives at sub-step 1
    plan = plan.astype(np.float32).astype(np.float64)
    predicted = objective.rollout(plan.reshape(1, -1))[0]  # (H + 1, D, 2)
    for h in range(horizon):
        actions = {
            view.agents[i]: np.array([plan[h, k]], np.float32)
            for k, i in enumerate(objective.moving.tolist())
            if view.agents[i] in env.agents
        }
        env.step(actions)
        positions = env.unwrapped.world_view().positions
        assert np.allclose(positions, predicted[h + 1], atol=1e-6), h
    assert env.unwrapped.world_view().arrived[0]


def test_feasibility_of_every_sub_step_counts():
    # Two robots whose second sub-steps meet head on: feasible at H = 1, not at H = 2.
    starts = np.array([[100.0, 200.0], [150.0, 200.0]])
    scenario = Scenario(
        width=400.0,
        height=400.0,
        starts=starts,
        goals=starts[::-1].copy(),
        obstacles=(),
        robot_radius=6.0,
        speed=12.0,
        max_steps=50,
        name="head_on",
    )
    env = abc_env.parallel_env(scenario=scenario)
    env.reset(seed=0)
    view = env.unwrapped.world_view()
    straight = np.array([[0.0, np.pi, 0.0, np.pi]])
    one = HorizonObjective(view, horizon=1).terms(straight[:, :2])
    two = HorizonObjective(view, horizon=2).terms(straight)
    assert one.violation[0] == 0.0 and two.violation[0] > 0.0


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_bad_horizon_names_the_field(bad):
    env = abc_env.parallel_env(scenario="paper_o4", n_robots=3)
    env.reset(seed=0)
    view = env.unwrapped.world_view()
    with pytest.raises(ValueError, match="horizon"):
        HorizonObjective(view, horizon=bad)
    with pytest.raises(ValueError, match="horizon"):
        PlannerConfig(horizon=bad)
