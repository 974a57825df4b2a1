"""Procedural resets: ``scenario="random"`` / ``"crossing"`` draw a map per reset seed."""

import gymnasium
import numpy as np
import pytest

import abc_env
from abc_env.scenarios.crossing import crossing_scenario
from abc_env.scenarios.random_maps import random_scenario


def _obstacles(env):
    return [o.tolist() for o in env.unwrapped.scenario.obstacles]


def test_the_reset_seed_draws_the_map():
    env = abc_env.parallel_env(scenario="random", n_robots=6, n_obstacles=4)
    env.reset(seed=5)
    assert env.scenario == random_scenario(6, 4, seed=5)
    five = _obstacles(env)
    env.reset(seed=6)
    assert _obstacles(env) != five
    env.reset(seed=5)
    assert _obstacles(env) == five  # same seed, same map
    space = env.observation_space("robot_0")
    following = _unseeded_maps(env, 3)  # reset() without a seed: the generator's next maps
    assert env.observation_space("robot_0") == space
    assert following[0] != following[1] != following[2]
    again = abc_env.parallel_env(scenario="random", n_robots=6, n_obstacles=4)
    again.reset(seed=5)
    assert _unseeded_maps(again, 3) == following


def _unseeded_maps(env, count):
    maps = []
    for _ in range(count):
        env.reset()
        maps.append(_obstacles(env))
    return maps


def test_crossing_aec_and_gymnasium_envs_draw_too():
    options = {"layout": "swap", "width": 500.0}
    aec = abc_env.env(scenario="crossing", n_robots=4, n_obstacles=2, scenario_options=options)
    aec.reset(seed=3)
    assert aec.unwrapped.scenario == crossing_scenario("swap", 4, 2, 3, width=500.0)
    central = gymnasium.make(abc_env.ENV_ID, scenario="random", n_robots=3, n_obstacles=1)
    first, _ = central.reset(seed=1)
    second, _ = central.reset(seed=2)
    assert not np.array_equal(first, second)
    assert np.array_equal(central.reset(seed=1)[0], first)


def test_bad_procedural_arguments_name_the_field():
    with pytest.raises(ValueError, match="n_robots: scenario='random' needs an integer >= 1"):
        abc_env.parallel_env(scenario="random")
    with pytest.raises(ValueError, match="n_obstacles, scenario_options: only for a procedural"):
        abc_env.parallel_env(scenario="paper_o4", n_obstacles=3)
    with pytest.raises(ValueError, match="layout"):
        abc_env.parallel_env(scenario="crossing", n_robots=4, scenario_options={"layout": "x"})
