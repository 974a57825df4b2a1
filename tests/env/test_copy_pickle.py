"""pickle, copy.copy and copy.deepcopy of the three env kinds continue bit for bit."""

import copy
import pickle

import gymnasium
import numpy as np
import pytest

import abc_env
from abc_env import Scenario
from abc_env.envs.centralized import CentralizedEnv

# Robots 0 and 1 drive head-on into each other, robot 2 into the top wall for its first
# steps, robot 3 parks on its goal in two steps and robot 0 then meets it on its way.
SCENARIO = Scenario(
    width=200.0, height=100.0,
    starts=[[20.0, 50.0], [110.0, 52.0], [60.0, 85.0], [160.0, 50.0]],
    goals=[[185.0, 52.0], [15.0, 50.0], [150.0, 90.0], [170.0, 50.0]],
    obstacles=([[80.0, 10.0], [95.0, 10.0], [95.0, 30.0], [80.0, 30.0]],),
    max_steps=60,
)  # fmt: skip
HEADING_NOISE = 0.25  # radians, drawn from the env's own np_random
COPY_POINTS = ["before reset", "after reset", 5, 13]  # 5, 13: steps into the episode
COPIES = {
    "pickle": lambda env: pickle.loads(pickle.dumps(env)),
    "copy": copy.copy,
    "deepcopy": copy.deepcopy,
}


def headings(parallel, rng):
    """(n,) headings: to the goal plus noise from ``rng``; robot 2 up early on."""
    view = parallel.world_view()
    offset = view.goals - view.positions
    theta = np.arctan2(offset[:, 1], offset[:, 0]) + rng.normal(0.0, HEADING_NOISE, len(offset))
    if view.step < 12:
        theta[2] = np.pi / 2
    return theta


def assert_same(a, b, where="record"):
    """Exact equality of nested dicts, lists, tuples and arrays (dtype included)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and list(a) == list(b), where
        for key in a:
            assert_same(a[key], b[key], f"{where}[{key!r}]")
    elif isinstance(a, (list, tuple)):
        assert type(a) is type(b) and len(a) == len(b), where
        for k, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{where}[{k}]")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype, where
        np.testing.assert_array_equal(a, b, err_msg=where, strict=True)
    else:
        assert type(a) is type(b) and a == b, f"{where}: {a!r} != {b!r}"


def world_record(parallel):
    world = parallel._world
    return {
        "positions": world.positions.copy(),
        "arrived": world.arrived.copy(),
        "open_contacts": world._open_contacts.copy(),
        "steps": parallel.steps,
        "rng": parallel.np_random.bit_generator.state,
    }


# --- the parallel env -------------------------------------------------------------------


def parallel_play(env, steps, seed=None):
    """Records of ``steps`` steps (resetting with ``seed`` first when given)."""
    records = []
    if seed is not None:
        records.append(env.reset(seed=seed))
    for _ in range(steps):
        if not env.agents:
            break
        theta = headings(env, env.np_random)
        actions = {a: np.array([theta[env.agent_index(a)]], np.float32) for a in env.agents}
        records.append((env.step(actions), world_record(env)))
    return records


def parallel_at(point):
    """A parallel env at ``point``: before reset, after reset or ``k`` steps in."""
    env = abc_env.parallel_env(SCENARIO)
    if point != "before reset":
        env.reset(seed=7)
        parallel_play(env, 0 if point == "after reset" else point)
    return env


def test_the_copies_are_made_with_contacts_in_progress_and_parked_robots():
    for point in COPY_POINTS[2:]:
        env = parallel_at(point)
        assert env._world._open_contacts.any() and env._world.arrived.any() and env.agents
        begun = sum(env.contacts.values())
        parallel_play(env, 60)
        assert (sum(env.contacts.values()) > begun).sum() >= 1  # contacts after the copy


@pytest.mark.parametrize("how", list(COPIES))
@pytest.mark.parametrize("point", COPY_POINTS)
def test_parallel_copy_continues_bit_for_bit_and_leaves_the_original(how, point):
    seed = 7 if point == "before reset" else None
    reference = parallel_play(parallel_at(point), 60, seed)
    original = parallel_at(point)
    duplicate = COPIES[how](original)
    assert duplicate is not original and (duplicate._world is not original._world
                                          or point == "before reset")  # fmt: skip
    assert_same(parallel_play(duplicate, 60, seed), reference, "copy")
    assert_same(parallel_play(original, 60, seed), reference, "original")


# --- the AEC env ------------------------------------------------------------------------


def aec_play(env, moves, seed=None):
    """Records of ``moves`` agent turns (``last()`` and the world after each)."""
    if seed is not None:
        env.reset(seed=seed)
    parallel = env.unwrapped
    records = []
    for _ in range(moves):
        if not env.agents:
            break
        agent = env.agent_selection
        observation, reward, termination, truncation, info = env.last()
        if termination or truncation:
            action = None
        else:
            theta = headings(parallel, parallel.np_random)[parallel.agent_index(agent)]
            action = np.array([theta], np.float32)
        env.step(action)
        records.append((agent, observation, reward, termination, truncation, info,
                        world_record(parallel)))  # fmt: skip
    return records


def aec_at(point):
    env = abc_env.env(SCENARIO)
    if point != "before reset":
        env.reset(seed=7)
        aec_play(env, 0 if point == "after reset" else point)
    return env


@pytest.mark.parametrize("how", list(COPIES))
@pytest.mark.parametrize("point", ["before reset", "after reset", 17, 42])  # mid-cycle turns
def test_aec_copy_continues_bit_for_bit_and_leaves_the_original(how, point):
    seed = 7 if point == "before reset" else None
    reference = aec_play(aec_at(point), 200, seed)
    original = aec_at(point)
    duplicate = COPIES[how](original)
    assert_same(aec_play(duplicate, 200, seed), reference, "copy")
    assert_same(aec_play(original, 200, seed), reference, "original")


# --- the Gymnasium centralized env ------------------------------------------------------


def centralized_play(env, steps, seed=None):
    records = []
    if seed is not None:
        records.append(env.reset(seed=seed))
    inner = env.unwrapped
    for _ in range(steps):
        theta = headings(inner.parallel_env, inner.np_random).astype(np.float32)
        observation, reward, terminated, truncated, info = env.step(theta)
        records.append(
            (
                observation,
                reward,
                terminated,
                truncated,
                info,
                world_record(inner.parallel_env),
                inner.np_random.bit_generator.state,
            )
        )
        if terminated or truncated:
            break
    return records


def centralized_at(point, made):
    if made:
        env = gymnasium.make("abc_env/MultiRobot-v0", scenario=SCENARIO)
    else:
        env = CentralizedEnv(SCENARIO)
    if point != "before reset":
        env.reset(seed=7)
        centralized_play(env, 0 if point == "after reset" else point)
    return env


CENTRALIZED_COPIES = [
    (made, how)
    for made in (False, True)
    for how in COPIES
    if not (made and how == "copy")  # gymnasium's wrappers copy.copy shallowly: see below
]


@pytest.mark.parametrize(("made", "how"), CENTRALIZED_COPIES)
@pytest.mark.parametrize("point", COPY_POINTS)
def test_centralized_copy_continues_bit_for_bit_and_leaves_the_original(how, point, made):
    seed = 7 if point == "before reset" else None
    reference = centralized_play(centralized_at(point, made), 60, seed)
    original = centralized_at(point, made)
    duplicate = COPIES[how](original)
    assert_same(centralized_play(duplicate, 60, seed), reference, "copy")
    assert_same(centralized_play(original, 60, seed), reference, "original")


def test_copy_copy_of_a_gymnasium_made_env_is_gymnasium_shallow_copy():
    """Documented limit: gymnasium's own wrappers share the env inside on copy.copy."""
    original = centralized_at(5, made=True)
    assert copy.copy(original).unwrapped is original.unwrapped
    assert copy.deepcopy(original).unwrapped is not original.unwrapped


def test_a_copied_rendering_env_draws_its_own_frames():
    env = abc_env.parallel_env(SCENARIO, render_mode="rgb_array")
    env.reset(seed=7)
    parallel_play(env, 5)
    frame = env.render()
    duplicate = pickle.loads(pickle.dumps(env))
    assert duplicate._renderer is None and env._renderer is not None
    assert duplicate.render().shape == frame.shape
