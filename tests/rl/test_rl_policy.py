import copy
import json
import math
import pickle

import numpy as np
import pytest

import abc_env
from abc_env.agents import RLPolicy
from abc_env.agents.rl.policy import (
    DEFAULT_MODEL,
    EgocentricFeatures,
    NumpyActor,
    ObservationNormalizer,
    offsets_to_headings,
    sidecar_path,
)
from abc_env.evaluation import evaluate
from abc_env.policy import Policy


@pytest.fixture(scope="module")
def shipped():
    return RLPolicy()


def test_shipped_model_is_small_and_described():
    assert DEFAULT_MODEL.is_file()
    assert DEFAULT_MODEL.stat().st_size < 5 * 2**20
    meta = json.loads(sidecar_path(DEFAULT_MODEL).read_text())
    assert meta["algorithm"] == "PPO"
    assert meta["timesteps"] > 100_000
    assert meta["train_config"]["robots_min"] == 2 and meta["train_config"]["robots_max"] == 10


def test_builtin_maps_include_the_long_maps():
    assert {f"long_o{k}" for k in (2, 4, 5, 6, 8, 10)} <= set(abc_env.BUILTIN_SCENARIOS)


def play(policy, name, n_robots, steps=5):
    """Headings the policy picks over ``steps`` steps on a fresh env, (steps, live) rows."""
    env = abc_env.parallel_env(name, n_robots, **policy.env_kwargs)
    observations, _ = env.reset(seed=0)
    policy.reset(env.unwrapped.scenario, seed=0)
    chosen = []
    for _ in range(steps):
        actions = policy.act({a: observations[a] for a in env.agents}, env.unwrapped.world_view())
        assert set(actions) == set(env.agents)
        for heading in actions.values():
            assert heading.shape == (1,) and heading.dtype == np.float32
            assert -math.pi <= heading[0] <= math.pi
        chosen.append(np.concatenate([actions[a] for a in sorted(actions)]))
        observations, *_ = env.step(actions)
    env.close()
    return chosen


@pytest.mark.parametrize("n_robots", [6, 10])
@pytest.mark.parametrize("name", abc_env.BUILTIN_SCENARIOS)
def test_shipped_model_acts_on_every_builtin_map(shipped, name, n_robots):
    assert isinstance(shipped, Policy)
    first = play(shipped, name, n_robots)
    again = play(RLPolicy(), name, n_robots)  # a fresh load acts the same, bit for bit
    assert len(first) == len(again) == 5
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a, b)


def test_deterministic_by_default_and_seeded_when_sampling(shipped):
    env = abc_env.parallel_env("paper_o4", 6)
    observations, _ = env.reset(seed=1)
    view = env.unwrapped.world_view()
    a, b = shipped.act(observations, view), shipped.act(observations, view)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    sampler = RLPolicy(deterministic=False)
    draws = []
    for seed in (5, 5, 6):
        sampler.reset(env.unwrapped.scenario, seed)
        draws.append(np.concatenate(list(sampler.act(observations, view).values())))
    np.testing.assert_array_equal(draws[0], draws[1])
    assert not np.array_equal(draws[0], draws[2])


def test_acts_only_for_the_agents_it_is_given(shipped):
    env = abc_env.parallel_env("paper_o6", 10)
    observations, _ = env.reset(seed=0)
    some = {k: observations[k] for k in ("robot_2", "robot_7")}
    assert set(shipped.act(some, env.unwrapped.world_view())) == {"robot_2", "robot_7"}
    assert shipped.act({}, env.unwrapped.world_view()) == {}


def test_copies_and_pickles_for_the_evaluator(shipped):
    for clone in (copy.deepcopy(shipped), pickle.loads(pickle.dumps(shipped))):
        env = abc_env.parallel_env("paper_o2", 4)
        observations, _ = env.reset(seed=0)
        view = env.unwrapped.world_view()
        a, b = clone.act(observations, view), shipped.act(observations, view)
        assert all(np.array_equal(a[k], b[k]) for k in a)


def test_under_evaluate_with_two_runs(shipped):
    results = evaluate({"rl": shipped}, ["paper_o4"], runs=2, seed=0)
    assert len(results.records) == 2
    assert [r["seed"] for r in results.records] == [0, 1]
    (row,) = results.aggregates()
    assert row["policy"] == "rl" and row["runs"] == 2
    assert 0.0 <= row["success_rate"] <= 1.0
    assert row["plan_ms"] > 0.0


def test_offsets_are_relative_to_the_goal_bearing():
    bearings = np.array([0.0, 0.5, -3.0, 3.0])
    np.testing.assert_allclose(offsets_to_headings(np.zeros(4), bearings), bearings, atol=1e-6)
    turned = offsets_to_headings(np.ones(4), bearings)
    np.testing.assert_allclose(np.cos(turned), -np.cos(bearings), atol=1e-6)
    assert np.all((turned >= -math.pi) & (turned <= math.pi))
    np.testing.assert_array_equal(offsets_to_headings([5.0], [0.0]), offsets_to_headings([1], [0]))


def rotate(vectors, angle):
    c, s = math.cos(angle), math.sin(angle)
    return vectors @ np.array([[c, s], [-s, c]])


def test_features_do_not_change_when_the_world_turns():
    features = EgocentricFeatures(lidar_rays=8, k_nearest=2)
    rng = np.random.default_rng(0)
    goal = rng.normal(size=2)
    goal /= np.linalg.norm(goal)
    velocity, lidar, neighbours = rng.normal(size=2), rng.uniform(size=8), rng.normal(size=(4, 2))

    def observation(angle, shift):
        return np.concatenate([
            rotate(goal, angle), [0.7], rotate(velocity, angle),
            np.roll(lidar, shift), rotate(neighbours, angle).ravel(),
        ])[None]  # fmt: skip

    base, bearing = features(observation(0.0, 0))
    turned, turned_bearing = features(observation(2 * math.pi * 3 / 8, 3))  # three rays on
    np.testing.assert_allclose(turned, base, atol=1e-5)
    assert turned_bearing[0] == pytest.approx(
        math.remainder(bearing[0] + 2 * math.pi * 3 / 8, 2 * math.pi)
    )
    assert base[0, 0] == pytest.approx(0.7)
    # ray 0 of the features looks at the goal: the world lidar interpolated at the bearing
    position = (bearing[0] % (2 * math.pi)) / (2 * math.pi / 8)
    low = int(position)
    expected = (1 - (position - low)) * lidar[low] + (position - low) * lidar[(low + 1) % 8]
    assert base[0, 3] == pytest.approx(expected, rel=1e-5)
    with pytest.raises(ValueError, match="lidar_rays=8"):
        features(np.zeros((1, 10)))


def test_neighbour_goal_features_turn_with_the_world():
    features = EgocentricFeatures(lidar_rays=8, k_nearest=2, neighbour_goals=True)
    assert (features.raw_dim, features.dim) == (5 + 8 + 12, 3 + 8 + 12)
    rng = np.random.default_rng(3)
    goal = np.array([0.6, 0.8])
    velocity, neighbours, goals = (
        rng.normal(size=2),
        rng.normal(size=(4, 2)),
        rng.normal(size=(2, 2)),
    )

    def observation(angle):
        return np.concatenate([rotate(goal, angle), [0.7], rotate(velocity, angle),
                               np.zeros(8), rotate(neighbours, angle).ravel(),
                               rotate(goals, angle).ravel()])[None]  # fmt: skip

    base, _ = features(observation(0.0))
    turned, _ = features(observation(1.234))
    np.testing.assert_allclose(turned[:, 11:], base[:, 11:], atol=1e-5)  # neighbours, goals
    # in the goal frame +x points at this robot's goal: (0.6, 0.8) rotated by -bearing
    bearing = math.atan2(0.8, 0.6)
    expected = rotate(goals, -bearing).ravel()
    np.testing.assert_allclose(base[0, 3 + 8 + 8 :], expected, atol=1e-6)
    plain = EgocentricFeatures(lidar_rays=8, k_nearest=2)
    np.testing.assert_array_equal(
        plain(observation(0.5)[:, : plain.raw_dim])[0],
        features(observation(0.5))[0][:, : plain.dim],
    )


def test_normalizer_round_trips():
    normalizer = ObservationNormalizer(np.array([1.0, -2.0]), np.array([4.0, 0.25]), clip=3.0)
    again = ObservationNormalizer.from_dict(json.loads(json.dumps(normalizer.to_dict())))
    x = np.array([[3.0, -2.5], [100.0, 0.0]])
    np.testing.assert_allclose(again(x), [[1.0, -1.0], [3.0, 3.0]], atol=1e-6)


def test_missing_model_is_reported(tmp_path):
    with pytest.raises(FileNotFoundError, match="no model"):
        RLPolicy(tmp_path / "nothing.zip")
    (tmp_path / "m.zip").write_bytes(b"")
    with pytest.raises(FileNotFoundError, match="sidecar"):
        RLPolicy(tmp_path / "m.zip")


def test_shield_only_turns_when_robots_would_touch(shipped):
    # two robots 36 units apart head on, a third far away, a fourth parked between them
    scenario = abc_env.Scenario(
        width=400.0, height=200.0, starts=[[100, 100], [160, 100], [350, 150], [130, 118]],
        goals=[[300, 100], [20, 100], [350, 50], [130, 118.5]], max_steps=60,
    )  # fmt: skip
    env = abc_env.parallel_env(scenario=scenario)
    env.reset(seed=0)
    first = [0.0, np.pi, -np.pi / 2, np.pi / 2]
    env.step({a: np.array([h], np.float32) for a, h in zip(env.agents, first, strict=True)})
    view = env.unwrapped.world_view()
    assert view.arrived.tolist() == [False, False, False, True]
    names = ["robot_0", "robot_1", "robot_2"]
    toward = np.arctan2(*(view.positions[[1, 0]] - view.positions[[0, 1]]).T[::-1])
    wanted = np.array([toward[0], toward[1], -np.pi / 2], dtype=np.float32)
    shielded = RLPolicy(shield=True)._shielded(names, wanted, view)
    assert shielded[0] == pytest.approx(wanted[0], abs=1e-6)  # robot 0 decides first
    assert shielded[2] == pytest.approx(wanted[2], abs=1e-6)  # robot 2 is far from all
    assert abs(math.remainder(shielded[1] - wanted[1], 2 * math.pi)) > 0.1  # robot 1 turns
    step = 12.0 * np.stack([np.cos(shielded), np.sin(shielded)], axis=1)
    for tau in np.linspace(0, 1, 21):  # the decided moves never bring two discs together
        p = view.positions[:3] + tau * step
        assert np.linalg.norm(p[0] - p[1]) >= 12.0
        assert np.linalg.norm(p[:3] - view.positions[3], axis=1).min() >= 12.0


def test_shielded_policy_plays_an_episode():
    shielded = RLPolicy(shield=True)
    results = evaluate({"rl-shield": shielded}, ["paper_o4"], runs=1, seed=0)
    assert results.records[0]["contacts_robot"] == 0


def test_numpy_actor_matches_the_torch_policy():
    import torch

    from abc_env.agents.rl.actor import load_torch_policy

    policy = load_torch_policy(DEFAULT_MODEL, "cpu")
    batch = np.random.default_rng(0).normal(size=(7, policy.observation_space.shape[0]))
    with torch.no_grad():
        expected = policy._predict(torch.as_tensor(batch, dtype=torch.float32), True).numpy()
    np.testing.assert_allclose(NumpyActor.from_policy(policy)(batch), expected, atol=1e-5)
