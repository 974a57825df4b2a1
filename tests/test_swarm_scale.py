"""Swarm scale: the step decomposition into interaction groups, and ABC at 30-100 robots."""

import dataclasses

import numpy as np
import pytest

import abc_env
from abc_env.agents.decomposition import interaction_groups
from abc_env.agents.planners import ABCPlanner
from abc_env.random_scenarios import random_scenario


def run_episode(planner, scenario, seed):
    """Play one episode; return (arrived (n,), total contacts)."""
    env = abc_env.parallel_env(scenario=scenario)
    observations, _ = env.reset(seed=seed)
    world = env.unwrapped
    planner.reset(world.scenario, seed)
    while env.agents:
        observations, *_ = env.step(planner.act(observations, world.world_view()))
    contacts = sum(int(count.sum()) for count in world.contacts.values())
    return np.array(world.world_view().arrived), contacts


def components_by_search(starts, lengths, reach):
    """Reference: connected components by depth-first search over the pair test."""
    d = len(starts)
    label = -np.ones(d, dtype=int)
    for root in range(d):
        if label[root] >= 0:
            continue
        label[root], stack = root, [root]
        while stack:
            i = stack.pop()
            for j in range(d):
                gap = np.linalg.norm(starts[i] - starts[j])
                if label[j] < 0 and gap <= lengths[i] + lengths[j] + reach:
                    label[j] = root
                    stack.append(j)
    return sorted(sorted(np.flatnonzero(label == r).tolist()) for r in set(label.tolist()))


@pytest.mark.parametrize("seed", range(5))
def test_groups_are_the_connected_components_of_the_interaction_graph(seed):
    rng = np.random.default_rng(seed)
    starts = rng.uniform(0.0, 300.0, size=(60, 2))
    lengths = rng.uniform(0.0, 12.0, size=60)
    groups = interaction_groups(starts, lengths, 12.1)
    assert [g.tolist() for g in groups] == components_by_search(starts, lengths, 12.1)
    assert np.array_equal(np.sort(np.concatenate(groups)), np.arange(60))
    assert any(len(g) > 1 for g in groups) and any(len(g) == 1 for g in groups)


def test_a_group_s_headings_do_not_depend_on_robots_outside_it():
    scenario = random_scenario(40, 4, 1, width=400, height=300, min_start_goal_distance=100.0)
    env = abc_env.parallel_env(scenario=scenario)
    observations, _ = env.reset(seed=0)
    view = env.unwrapped.world_view()
    reach = 2.0 * view.radius + 0.1
    lengths = view.step_lengths
    groups = interaction_groups(view.positions, lengths, reach)
    group = next(g for g in groups if len(g) > 1)
    # move every robot outside the group by a little, keeping the groups as they were
    moved = view.positions.copy()
    outside = np.setdiff1d(np.arange(view.n_robots), group)
    moved[outside] += np.random.default_rng(0).uniform(-0.5, 0.5, size=(len(outside), 2))
    other = dataclasses.replace(view, positions=moved)
    moved_groups = interaction_groups(moved, other.step_lengths, reach)
    assert any(np.array_equal(g, group) for g in moved_groups)
    headings = []
    for v in (view, other):
        planner = ABCPlanner(goal_metric="geodesic")
        planner.reset(scenario, 0)
        actions = planner.act(observations, v)
        headings.append(np.array([actions[v.agents[i]][0] for i in group]))
    np.testing.assert_array_equal(headings[0], headings[1])
    assert not np.array_equal(moved[outside], view.positions[outside])


def test_decompose_is_on_with_geodesic_only_and_validated():
    assert not ABCPlanner().decompose  # the paper's planner: one search over all headings
    assert ABCPlanner(goal_metric="geodesic").decompose
    assert not ABCPlanner(goal_metric="geodesic", decompose="off").decompose
    assert ABCPlanner(decompose="on").decompose
    with pytest.raises(ValueError, match="decompose"):
        ABCPlanner(decompose="yes")


@pytest.mark.parametrize("seed", [0, 1])
def test_geodesic_abc_thirty_robots_home_without_contact(seed):
    scenario = random_scenario(30, 8, seed, width=800, height=600, max_steps=300)
    arrived, contacts = run_episode(ABCPlanner(goal_metric="geodesic"), scenario, seed)
    assert arrived.all() and contacts == 0


@pytest.mark.slow
@pytest.mark.parametrize("seed", [2, 3])
def test_geodesic_abc_hundred_robots_home_without_contact(seed):
    scenario = random_scenario(100, 12, seed, width=1280, height=960, max_steps=400)
    arrived, contacts = run_episode(ABCPlanner(goal_metric="geodesic"), scenario, seed)
    assert arrived.all() and contacts == 0
