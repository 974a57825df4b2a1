import numpy as np

import abc_env
from abc_env import Scenario
from abc_env.envs.centralized import CentralizedEnv

WIDE = Scenario(
    width=300.0,
    height=100.0,
    starts=[[20.0, 50.0], [280.0, 50.0]],
    goals=[[280.0, 80.0], [20.0, 20.0]],
    name="wide",
)


def test_the_renderer_follows_a_map_switch_at_reset():
    env = abc_env.parallel_env("paper_o4", n_robots=2, render_mode="rgb_array", render_scale=0.5)
    env.reset(seed=0)
    assert env.render().shape == (240, 320, 3)
    env.reset(options={"scenario": WIDE})
    frame = env.render()
    assert frame.shape == (50, 150, 3)  # 300 x 100 at half a pixel per unit
    assert env._renderer.scenario is WIDE
    # the second robot's start, drawn in its colour, is on the new map's right edge
    x, y = round(280 * 0.5), round((100 - 50) * 0.5)
    assert not np.array_equal(frame[y, x], [255, 255, 255])
    env.reset(options={"scenario": abc_env.load_scenario("paper_o4", n_robots=2)})
    assert env.render().shape == (240, 320, 3)
    env.close()


def test_the_centralized_env_renders_the_new_map_too():
    env = CentralizedEnv("paper_o4", n_robots=2, render_mode="rgb_array")
    env.reset(seed=0)
    assert env.render().shape == (480, 640, 3)
    env.reset(options={"scenario": WIDE})
    assert env.render().shape == (100, 300, 3)
