import warnings

import gymnasium
import numpy as np
import pytest
import torch
from gymnasium import spaces
from stable_baselines3.common.env_checker import check_env
from stable_baselines3.common.vec_env import VecCheckNan

import abc_env
from abc_env.agents.rl.policy import EgocentricFeatures
from abc_env.scenarios.scenario import Scenario
from abc_env.train.envs.curriculum import Curriculum, FixedScenario
from abc_env.train.envs.vec_env import ProximityShaping, SlotVecEnv
from abc_env.train.sb3.masking import MaskedRolloutBuffer, MaskedVecNormalize

# Robot 0 is 5 steps from its goal (60 units at speed 12), robot 1 is 14 steps away;
# with max_steps = 8 robot 0 arrives and robot 1 is truncated. Slot 2 never has a robot.
TINY = Scenario(
    width=200.0,
    height=200.0,
    starts=[[20.0, 20.0], [180.0, 20.0]],
    goals=[[20.0, 80.0], [180.0, 180.0]],
    max_steps=8,
    name="tiny",
)
SMALL_CURRICULUM = Curriculum(
    robots_min=2, robots_max=3, obstacles_min=0, obstacles_max=2, warmup=0.0, max_steps=12
)


@pytest.fixture
def tiny_env():
    venv = SlotVecEnv(FixedScenario(TINY), n_copies=2, max_robots=3)
    yield venv
    venv.close()


def straight(venv):
    return np.zeros((venv.num_envs, 1), dtype=np.float32)


def test_check_env_on_the_centralized_env():
    env = gymnasium.make("abc_env/MultiRobot-v0", scenario=TINY)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any SB3 complaint fails the test...
        # ...but the headings' Box(-pi, pi) is the env's contract (RL rescales it)
        warnings.filterwarnings("ignore", message="We recommend you to use a symmetric")
        check_env(env.unwrapped, warn=True)
    env.close()


def test_slots_spaces_and_reset(tiny_env):
    venv = tiny_env
    assert venv.num_envs == 6
    assert venv.observation_space == spaces.Box(-np.inf, np.inf, (EgocentricFeatures().dim,))
    assert venv.action_space == spaces.Box(-1.0, 1.0, (1,))
    obs = venv.reset()
    assert obs.shape == (6, EgocentricFeatures().dim)
    assert obs.dtype == np.float32
    live = [info["slot_live"] for info in venv.reset_infos]
    assert live == [True, True, False, True, True, False]
    assert np.all(obs[[2, 5]] == 0.0)
    # distance feature: robot 0 is 60 units from its goal, robot 1 is 160 (lidar range 120)
    np.testing.assert_allclose(obs[[0, 1], 0], [60 / 120, 160 / 120], rtol=1e-6)
    assert venv.get_attr("render_mode") == [None] * 6
    assert venv.env_is_wrapped(gymnasium.Wrapper) == [False] * 6
    assert venv.get_attr("possible_agents", indices=[0, 4]) == [["robot_0", "robot_1"]] * 2


def test_arrival_idle_slots_and_truncation(tiny_env):
    venv = tiny_env
    first = venv.reset()
    history = []
    for _ in range(TINY.max_steps):
        obs, rewards, dones, infos = venv.step(straight(venv))
        assert obs.shape == (6, venv.observation_space.shape[0])
        assert rewards.shape == (6,) and rewards.dtype == np.float32
        assert dones.shape == (6,) and dones.dtype == bool
        assert len(infos) == 6
        history.append((obs, rewards, dones, infos))
    # slot 0: robot_0 arrives on step 5 (index 4): a terminal, non-truncated transition
    obs, rewards, dones, infos = history[4]
    assert dones[0] and infos[0]["slot_acted"]
    assert infos[0]["TimeLimit.truncated"] is False
    assert infos[0]["is_success"] is True
    assert infos[0]["episode"]["l"] == 5
    assert rewards[0] > 10.0  # progress + arrival bonus
    terminal = infos[0]["terminal_observation"]
    assert venv.observation_space.contains(terminal)
    assert terminal[0] == pytest.approx(0.0, abs=1e-6)  # on its goal
    for step in range(4):
        assert not history[step][2][0]
    # afterwards slot 0 is idle: done, no reward, no episode record, not trained on
    for _obs, rewards, dones, infos in history[5:]:
        assert dones[0] and rewards[0] == 0.0
        assert infos[0]["slot_acted"] is False and "episode" not in infos[0]
    # slot 1: robot_1 is cut off at max_steps: truncated, with its terminal observation
    obs, rewards, dones, infos = history[-1]
    assert dones[1] and infos[1]["TimeLimit.truncated"] is True
    assert infos[1]["is_success"] is False
    assert infos[1]["episode"]["l"] == TINY.max_steps
    assert infos[1]["terminal_observation"][0] == pytest.approx((160 - 8 * 12) / 120, rel=1e-5)
    assert not any(history[s][2][1] for s in range(TINY.max_steps - 1))
    # the copy has started its next episode: every slot returns the new first obs
    np.testing.assert_allclose(obs, first, atol=1e-6)
    assert [info["slot_live"] for info in infos] == [True, True, False] * 2
    # slot 2 has no robot: idle from the start
    assert all(h[2][2] and h[3][2]["slot_acted"] is False for h in history)


def test_offsets_steer_relative_to_the_goal(tiny_env):
    venv = tiny_env
    venv.reset()
    actions = straight(venv)
    actions[0] = 1.0  # a half turn away from the goal
    obs, rewards, _, _ = venv.step(actions)
    assert rewards[0] == pytest.approx(-1.0 - 0.01, abs=1e-4)  # full step away
    assert rewards[3] == pytest.approx(1.0 - 0.01, abs=1e-4)  # the other copy went straight
    assert obs[0, 0] == pytest.approx(72 / 120, rel=1e-5)


def run(venv, steps, seed):
    venv.seed(seed)
    out = [venv.reset()]
    rng = np.random.default_rng(123)
    for _ in range(steps):
        obs, rewards, dones, _ = venv.step(rng.uniform(-1, 1, (venv.num_envs, 1)))
        out += [obs, rewards, dones]
    return out


def test_seeding_reproduces_and_differs():
    def make(workers):
        return SlotVecEnv(SMALL_CURRICULUM, n_copies=2, max_robots=3, n_workers=workers)

    venv = make(0)
    try:
        assert venv.seed(5) == [5, 6, 7, 8, 9, 10]
        a = run(venv, 30, seed=5)
        b = run(venv, 30, seed=5)
        c = run(venv, 30, seed=6)
    finally:
        venv.close()
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    assert not all(np.array_equal(x, y) for x, y in zip(a, c, strict=True))
    remote = make(2)  # subprocess workers step the same worlds
    try:
        d = run(remote, 30, seed=5)
    finally:
        remote.close()
    for x, y in zip(a, d, strict=True):
        np.testing.assert_array_equal(x, y)


def test_vec_env_under_sb3_wrappers():
    venv = SlotVecEnv(SMALL_CURRICULUM, n_copies=2, max_robots=3)
    wrapped = MaskedVecNormalize(VecCheckNan(venv, raise_exception=True), gamma=0.99)
    try:
        wrapped.seed(0)
        wrapped.reset()
        live_rows = sum(info["slot_live"] for info in venv.reset_infos)
        assert wrapped.obs_rms.count == pytest.approx(1e-4 + live_rows)
        count = wrapped.obs_rms.count
        for _ in range(40):
            obs, rewards, _dones, infos = wrapped.step(np.zeros((6, 1), dtype=np.float32))
            live = sum(info["slot_live"] for info in infos)
            assert wrapped.obs_rms.count == pytest.approx(count + live)
            count = wrapped.obs_rms.count
            assert np.isfinite(obs).all() and np.isfinite(rewards).all()
    finally:
        wrapped.close()


def test_masked_buffer_yields_only_valid_entries():
    space = spaces.Box(-np.inf, np.inf, (2,), dtype=np.float32)
    action = spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)
    buffer = MaskedRolloutBuffer(4, space, action, device="cpu", n_envs=3, seed=0)
    for step in range(4):
        obs = np.array([[step, env] for env in range(3)], dtype=np.float32)
        buffer.add(obs, np.zeros((3, 1)), np.zeros(3), np.zeros(3), torch.zeros(3), torch.zeros(3))
    buffer.valid[:, 1] = False  # env 1 idle throughout
    buffer.valid[2, 0] = False
    buffer.compute_returns_and_advantage(torch.zeros(3), np.zeros(3, dtype=bool))
    seen = np.concatenate([batch.observations.numpy() for batch in buffer.get(batch_size=3)])
    assert len(seen) == 7
    assert not np.any(seen[:, 1] == 1)
    assert not np.any((seen[:, 0] == 2) & (seen[:, 1] == 0))


def test_rejects_scenarios_with_more_robots_than_slots():
    with pytest.raises(ValueError, match="max_robots"):
        SlotVecEnv(FixedScenario(TINY), n_copies=1, max_robots=1).reset()


def test_rejects_an_env_of_another_layout():
    with pytest.raises(ValueError, match="features expect"):
        SlotVecEnv(FixedScenario(TINY), env_kwargs={"lidar_rays": 8}, max_robots=2,
                   features=EgocentricFeatures(16, 4))  # fmt: skip


def test_curriculum_bounds_grow_and_stay_in_range():
    curriculum = Curriculum(warmup=0.5)
    assert curriculum.bounds(0.0) == (4, 3)
    assert curriculum.bounds(0.25) == (7, 6)
    assert curriculum.bounds(0.5) == curriculum.bounds(1.0) == (10, 10)
    rng = np.random.default_rng(0)
    drawn = [curriculum(rng, 0.0) for _ in range(5)]
    assert all(2 <= s.n_robots <= 4 and len(s.obstacles) <= 3 for s in drawn)
    assert all(int(s.name.rsplit("_s", 1)[1]) >= 10**6 for s in drawn)
    assert abc_env.random_scenario  # the curriculum's generator


def test_proximity_shaping_penalizes_closeness_in_training_only():
    close = Scenario(width=200.0, height=200.0, starts=[[50.0, 100.0], [68.0, 100.0]],
                     goals=[[50.0, 20.0], [68.0, 20.0]], max_steps=5)  # fmt: skip
    shaping = ProximityShaping(weight=2.0, margin=12.0)
    plain = SlotVecEnv(FixedScenario(close), n_copies=1, max_robots=2)
    shaped = SlotVecEnv(FixedScenario(close), n_copies=1, max_robots=2, shaping=shaping)
    try:
        plain.reset()
        shaped.reset()
        _, r_plain, _, _ = plain.step(np.zeros((2, 1), np.float32))  # both drive side by side
        _, r_shaped, _, _ = shaped.step(np.zeros((2, 1), np.float32))
    finally:
        plain.close()
        shaped.close()
    # centres stay 18 apart: clearance 6 of the 12-unit margin -> half the weight
    np.testing.assert_allclose(r_plain - r_shaped, [1.0, 1.0], atol=1e-5)
    shaped_view = abc_env.parallel_env(scenario=close)
    shaped_view.reset(seed=0)
    np.testing.assert_allclose(shaping(shaped_view.unwrapped.world_view(), np.array([0, 1])),
                               [1.0, 1.0])  # fmt: skip
    assert ProximityShaping()(shaped_view.unwrapped.world_view(), np.array([0])).tolist() == [0.0]
