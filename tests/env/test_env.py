import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test, render_test
from pettingzoo.utils import parallel_to_aec

import abc_env
from abc_env import Scenario

SCENARIOS = [("paper_o2", 3), ("paper_o4", 6), ("paper_o10", 10)]


def heading_to_goal(view, index):
    delta = view.goals[index] - view.positions[index]
    return np.array([np.arctan2(delta[1], delta[0])], dtype=np.float32)


def corridor(**changes):
    kwargs = dict(
        width=200.0, height=60.0, starts=[[20.0, 30.0]], goals=[[100.0, 30.0]], max_steps=20
    )
    kwargs.update(changes)
    return Scenario(**kwargs)


@pytest.mark.parametrize(("name", "n"), SCENARIOS)
def test_pettingzoo_parallel_api(name, n):
    parallel_api_test(abc_env.parallel_env(name, n), num_cycles=300)


@pytest.mark.parametrize(("name", "n"), SCENARIOS)
def test_pettingzoo_parallel_seed(name, n):
    parallel_seed_test(lambda: abc_env.parallel_env(name, n), num_cycles=100)


@pytest.mark.parametrize(("name", "n"), SCENARIOS)
def test_pettingzoo_aec_api(name, n):
    api_test(parallel_to_aec(abc_env.parallel_env(name, n)), num_cycles=100)
    api_test(abc_env.env(name, n), num_cycles=50)


@pytest.mark.parametrize(("name", "n"), SCENARIOS[:2])
def test_pettingzoo_render(name, n):
    render_test(lambda render_mode=None: abc_env.env(name, n, render_mode=render_mode))


@pytest.mark.parametrize(("name", "n"), SCENARIOS)
def test_gymnasium_check_env_on_centralized(name, n):
    env = gymnasium.make("abc_env/MultiRobot-v0", scenario=name, n_robots=n)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*symmetric and normalized space.*")
        check_env(env.unwrapped)
    assert env.action_space.shape == (n,)
    assert env.observation_space.shape == (
        n * env.unwrapped.parallel_env.observation_space("robot_0").shape[0],
    )


def rollout(seed, steps=300, name="paper_o8"):
    env = abc_env.parallel_env(name)
    observations, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    record = [np.stack([observations[a] for a in env.possible_agents])]
    for _ in range(steps):
        if not env.agents:
            observations, _ = env.reset(seed=seed)
        actions = {a: rng.uniform(-np.pi, np.pi, 1).astype(np.float32) for a in env.agents}
        observations, rewards, _, _, _infos = env.step(actions)
        record.append(np.concatenate([observations[a] for a in sorted(observations)]))
        record.append(np.array([rewards[a] for a in sorted(rewards)]))
        record.append(env.world_view().positions.ravel())
    return record


def test_full_rollout_is_bit_for_bit_deterministic():
    first, second = rollout(7), rollout(7)
    assert len(first) == len(second) == 901
    for a, b in zip(first, second, strict=True):
        assert a.tobytes() == b.tobytes()
    other = rollout(8, steps=20)
    assert any(a.tobytes() != b.tobytes() for a, b in zip(first[:61], other, strict=True))


def test_spaces_are_documented_shapes():
    env = abc_env.parallel_env("paper_o4", 6, lidar_rays=8, k_nearest=3)
    obs, infos = env.reset(seed=0)
    assert env.observation_space("robot_0").shape == (5 + 8 + 12,)
    assert env.action_space("robot_5") == gymnasium.spaces.Box(-np.pi, np.pi, (1,), np.float32)
    assert set(obs) == set(env.possible_agents) == {f"robot_{i}" for i in range(6)}
    for agent, o in obs.items():
        assert o.dtype == np.float32
        assert env.observation_space(agent).contains(o)
    state = env.state()
    assert state.shape == (42,) and env.state_space.contains(state)
    info = infos["robot_0"]
    assert tuple(info) == abc_env.envs.infos.FLAT_INFO_KEYS  # flat numeric infos (v1)
    assert {"contacts_robot", "contacts_obstacle", "contacts_wall"} <= set(info)


def test_observation_contents_goal_vector_and_lidar():
    scenario = corridor()
    env = abc_env.parallel_env(scenario, lidar_rays=4, lidar_range=100.0, k_nearest=0)
    obs, _ = env.reset()
    o = obs["robot_0"]
    np.testing.assert_allclose(o[0:3], [1.0, 0.0, 80.0 / 100.0], atol=1e-6)
    # rays at 0, 90, 180, 270 degrees: walls at 180-6, 30-6, 20-6, 30-6 from the rim
    np.testing.assert_allclose(o[5:9], [1.0, 24.0 / 100, 14.0 / 100, 24.0 / 100], atol=1e-6)
    obs, *_ = env.step({"robot_0": np.array([0.0], np.float32)})
    np.testing.assert_allclose(obs["robot_0"][3:5], [1.0, 0.0], atol=1e-6)  # 12 units/s / 12


def test_neighbours_are_nearest_first_and_zero_padded():
    scenario = Scenario(
        width=300.0,
        height=300.0,
        starts=[[100.0, 100.0], [130.0, 100.0], [100.0, 160.0]],
        goals=[[250.0, 250.0], [250.0, 50.0], [50.0, 250.0]],
    )
    env = abc_env.parallel_env(scenario, lidar_rays=4, lidar_range=100.0, k_nearest=3)
    obs, _ = env.reset()
    block = obs["robot_0"][9:].reshape(3, 4)
    np.testing.assert_allclose(block[0], [0.3, 0.0, 0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(block[1], [0.0, 0.6, 0.0, 0.0], atol=1e-6)
    np.testing.assert_array_equal(block[2], 0.0)


def test_arrival_terminates_parks_and_removes_agent():
    env = abc_env.parallel_env(corridor(goals=[[50.0, 30.0]]))
    env.reset()
    total = 0.0
    for step in range(3):
        _obs, rewards, terminations, truncations, infos = env.step({"robot_0": np.array([0.0])})
        total += rewards["robot_0"]
        if step < 2:
            assert env.agents == ["robot_0"] and not terminations["robot_0"]
    # 30 units at 12 units/s: 12, 12, 6 -> arrives on step 3, exactly on the goal
    assert terminations == {"robot_0": True} and truncations == {"robot_0": False}
    assert env.agents == []
    info = infos["robot_0"]
    assert info["arrived"] and info["reward_arrival"] == 10.0
    assert (info["x"], info["y"]) == (50.0, 30.0)
    assert info["path_length"] == pytest.approx(30.0, abs=1e-9)
    assert total == pytest.approx(30.0 / 12.0 + 10.0 - 3 * 0.01)
    view = env.world_view()
    assert view.arrived.tolist() == [True] and view.step == 3
    with pytest.raises(ValueError, match="episode is over"):
        env.step({})


def test_arrived_agent_stays_as_an_obstacle_and_rejects_actions():
    scenario = Scenario(
        width=200.0,
        height=60.0,
        starts=[[20.0, 30.0], [100.0, 30.0]],
        goals=[[40.0, 30.0], [180.0, 30.0]],
    )
    env = abc_env.parallel_env(scenario)
    env.reset()
    env.step({"robot_0": np.array([0.0]), "robot_1": np.array([np.pi])})
    _, _, term, _, _ = env.step({"robot_0": np.array([0.0]), "robot_1": np.array([np.pi])})
    assert term["robot_0"] and env.agents == ["robot_1"]
    with pytest.raises(ValueError, match=r"actions\['robot_0'\]: this agent already arrived"):
        env.step({"robot_0": np.array([0.0]), "robot_1": np.array([np.pi])})
    for _ in range(5):  # drive robot_1 into the parked robot_0
        *_, infos = env.step({"robot_1": np.array([np.pi])})
    assert infos["robot_1"]["contacts_robot"] >= 1
    gap = np.linalg.norm(env.world_view().positions[1] - env.world_view().positions[0])
    assert gap >= 12.0 - 0.5
    np.testing.assert_array_equal(env.world_view().positions[0], [40.0, 30.0])


def test_truncation_at_max_steps():
    env = abc_env.parallel_env(corridor(max_steps=4))
    env.reset()
    for _step in range(4):
        _, _, term, trunc, _ = env.step({"robot_0": np.array([np.pi / 2])})
    assert trunc == {"robot_0": True} and term == {"robot_0": False}
    assert env.agents == []


def test_wrapping_headings_outside_the_box():
    env = abc_env.parallel_env(corridor())
    env.reset()
    env.step({"robot_0": np.array([2 * np.pi])})
    np.testing.assert_allclose(env.world_view().positions[0], [32.0, 30.0], atol=1e-9)


def snapshot(env):
    view = env.world_view()
    return (view.positions.tobytes(), view.step, env.agents[:], env.path_lengths.tobytes())


@pytest.mark.parametrize(
    ("actions", "pattern"),
    [
        ({"robot_0": np.array([0.0]), "robot_9": np.array([0.0])}, r"unknown agent 'robot_9'"),
        ({"robot_0": np.array([0.0]), "bob": np.array([0.0])}, r"unknown agent 'bob'"),
        ({"robot_0": np.array([0.0])}, r"no action for live agent\(s\) \['robot_1'\]"),
        (
            {"robot_0": np.array([0.0, 1.0]), "robot_1": np.array([0.0])},
            r"actions\['robot_0'\]: expected shape \(1,\), got shape \(2,\)",
        ),
        ({"robot_0": np.array([[0.0]]), "robot_1": np.array([0.0])}, r"got shape \(1, 1\)"),
        (
            {"robot_0": np.array([np.nan]), "robot_1": np.array([0.0])},
            r"actions\['robot_0'\]: heading must be finite, got nan",
        ),
        ({"robot_0": np.array([0.0]), "robot_1": np.array([np.inf])}, r"actions\['robot_1'\].*inf"),
        (
            {"robot_0": "north", "robot_1": np.array([0.0])},
            r"actions\['robot_0'\]: expected a heading",
        ),
        ([0.0, 0.0], r"actions: expected a dict"),
    ],
)
def test_bad_actions_raise_and_leave_state_unchanged(actions, pattern):
    env = abc_env.parallel_env("paper_o4", 2)
    env.reset(seed=0)
    env.step({"robot_0": np.array([0.3]), "robot_1": np.array([-0.3])})
    before = snapshot(env)
    with pytest.raises(ValueError, match=pattern):
        env.step(actions)
    assert snapshot(env) == before


def test_step_before_reset_and_bad_constructor_arguments():
    env = abc_env.parallel_env("paper_o4", 2)
    with pytest.raises(ValueError, match=r"before reset"):
        env.step({"robot_0": np.array([0.0]), "robot_1": np.array([0.0])})
    with pytest.raises(ValueError, match=r"world_view: call env\.reset"):
        env.world_view()
    with pytest.raises(ValueError, match="unknown agent 'robot_7'"):
        env.observation_space("robot_7")
    with pytest.raises(ValueError, match="render_mode"):
        abc_env.parallel_env("paper_o4", render_mode="ansi")
    with pytest.raises(ValueError, match="lidar_rays"):
        abc_env.parallel_env("paper_o4", lidar_rays=0)
    with pytest.raises(ValueError, match="paper_o2"):
        abc_env.parallel_env("no_such_map")


def test_centralized_env_rejects_bad_actions_and_sums_rewards():
    env = gymnasium.make("abc_env/MultiRobot-v0", scenario="paper_o4", n_robots=3)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action: expected shape \(3,\)"):
        env.unwrapped.step(np.zeros(2, np.float32))
    with pytest.raises(ValueError, match=r"action\[1\]: heading must be finite"):
        env.unwrapped.step(np.array([0.0, np.nan, 0.0], np.float32))
    _, reward, terminated, truncated, info = env.step(np.zeros(3, np.float32))
    assert reward == pytest.approx(info["rewards"].sum())
    assert not terminated and not truncated


def test_centralized_episode_terminates_when_all_arrive():
    env = gymnasium.make("abc_env/MultiRobot-v0", scenario=corridor(goals=[[44.0, 30.0]]))
    env.reset(seed=0)
    _, _, terminated, truncated, _ = env.step(np.zeros(1, np.float32))
    assert not terminated
    _, _, terminated, truncated, info = env.step(np.zeros(1, np.float32))
    assert terminated and not truncated and info["arrived"].all()


def test_reset_with_another_scenario_of_the_same_size():
    env = abc_env.parallel_env("paper_o4", 3)
    other = abc_env.random_scenario(3, 2, seed=5)
    env.reset(options={"scenario": other})
    np.testing.assert_array_equal(env.world_view().positions, other.starts)
    with pytest.raises(ValueError, match=r"options\['scenario'\]: has 4 robots"):
        env.reset(options={"scenario": abc_env.random_scenario(4, 2, seed=5)})


def test_rgb_array_frames():
    env = abc_env.parallel_env("paper_o4", 6, render_mode="rgb_array", render_scale=0.5)
    env.reset()
    frame = env.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    assert (frame < 200).any()  # obstacles and robots are drawn
    env.step({a: np.array([0.0], np.float32) for a in env.agents})
    assert not np.array_equal(env.render(), frame)
    env.close()


def test_a_fresh_pymunk_space_per_reset():
    env = abc_env.parallel_env("paper_o4", 2)
    env.reset()
    first = env.unwrapped._world
    env.reset()
    assert env.unwrapped._world is not first
